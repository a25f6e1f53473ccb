"""Hull geometry: the meridian profile of the example hull and its integrals."""
from __future__ import annotations

import numpy as np

__all__ = ["hull_radius", "hull_volume", "hull_profile_integrals", "profile_exponent_for_volume",
           "thin_shell_radii_of_gyration", "hull_surface_area"]


def hull_radius(s: np.ndarray, length: float, diameter: float, exponent: float) -> np.ndarray:
    """Hull radius at distance ``s`` aft of the nose (any unit, consistent).

    Profile ``r = R (1 - |2 s / L - 1|^n)^(1/n)``, fore-aft symmetric about
    mid-length (the c.v.); ``n = 2`` is the ellipsoid.

    Parameters
    ----------
    s : array_like
        Station measured aft from the nose, 0 <= s <= L.
    length, diameter : float
        Hull length L and maximum diameter D.
    exponent : float
        Profile exponent n (> 1).
    """
    xi = np.abs(2.0 * np.asarray(s, dtype=float) / length - 1.0)
    return 0.5 * diameter * np.clip(1.0 - xi ** exponent, 0.0, None) ** (1.0 / exponent)


def hull_volume(length: float, diameter: float, exponent: float, n: int = 4001) -> float:
    """Volume of the hull profile by Simpson-like quadrature (same units cubed)."""
    s = np.linspace(0.0, length, n)
    r = hull_radius(s, length, diameter, exponent)
    return float(np.trapezoid(np.pi * r * r, s))


def hull_profile_integrals(length: float, diameter: float, exponent: float,
                           n: int = 401) -> dict:
    """Stations and section data for strip integrations of the hull.

    Returns a dict with ``x`` (stations measured forward of the c.v., so the
    nose is at +L/2), ``r`` radius, ``dx`` quadrature weights, ``area``
    section area and ``dSdx`` its derivative along +x (forward).
    """
    s = np.linspace(0.0, length, n)
    r = hull_radius(s, length, diameter, exponent)
    x = 0.5 * length - s
    w = np.full(n, length / (n - 1))
    w[0] *= 0.5
    w[-1] *= 0.5
    area = np.pi * r * r
    dSdx = np.gradient(area, x)
    return {"x": x, "r": r, "dx": w, "area": area, "dSdx": dSdx}


def profile_exponent_for_volume(length: float, diameter: float, volume: float,
                                lo: float = 1.5, hi: float = 6.0) -> float:
    """The profile exponent ``n`` whose hull of ``length`` and ``diameter`` holds ``volume``.

    Solves ``hull_volume(L, D, n) = V`` (the quadrature of :func:`hull_volume`, so the
    loader's volume check passes exactly) by Brent's method on ``[lo, hi]``; the volume
    grows monotonically with ``n`` (from the ellipsoid's ``pi L D^2 / 6`` at ``n = 2``
    towards the cylinder's ``pi L D^2 / 4``).

    Parameters
    ----------
    length, diameter : float
        Hull length L and maximum diameter D (any unit, consistent).
    volume : float
        Wanted volume, the same unit cubed.
    lo, hi : float
        Bracket of accepted exponents.

    Raises
    ------
    ValueError
        When no exponent in ``[lo, hi]`` gives the volume; the message gives the
        volumes the bracket's ends give.
    """
    from scipy.optimize import brentq
    v_lo, v_hi = hull_volume(length, diameter, lo), hull_volume(length, diameter, hi)
    if not v_lo <= volume <= v_hi:
        raise ValueError(f"no profile exponent in [{lo:g}, {hi:g}] gives this volume with this length "
                         f"and diameter: the profile holds {v_lo:.6g} (n = {lo:g}) to {v_hi:.6g} (n = {hi:g})")
    return float(brentq(lambda n: hull_volume(length, diameter, n) - volume, lo, hi, xtol=1e-10))


def hull_surface_area(length: float, diameter: float, exponent: float, n: int = 4001) -> float:
    """Wetted area of the hull's surface of revolution (meridian profile of :func:`hull_radius`),
    by the same ring integration as :func:`thin_shell_radii_of_gyration`; unit of ``length``
    squared. Closed-form check: a sphere (``exponent`` 2, ``diameter == length``) gives pi D^2."""
    return float(_shell_rings(length, diameter, exponent, n)[2].sum())


def _shell_rings(length: float, diameter: float, exponent: float, n: int):
    """The surface of revolution as ``n - 1`` rings: mean radius, station from the c.v.
    (forward +), area of each."""
    s = np.linspace(0.0, length, n)
    r = hull_radius(s, length, diameter, exponent)
    dl = np.hypot(np.diff(s), np.diff(r))               # meridian arc elements (finite at the ends)
    rm = 0.5 * (r[1:] + r[:-1])
    xm = 0.5 * length - 0.5 * (s[1:] + s[:-1])
    return rm, xm, 2.0 * np.pi * rm * dl


def thin_shell_radii_of_gyration(length: float, diameter: float, exponent: float,
                                 n: int = 4001) -> tuple[float, float, float]:
    """Radii of gyration of the hull as a thin shell of uniform areal density.

    The envelope's mass is spread over its surface of revolution (meridian profile of
    :func:`hull_radius`); a ring of radius ``r`` at ``x`` from the c.v. contributes
    ``r^2`` to the roll and ``x^2 + r^2 / 2`` to the pitch and yaw moments per unit
    mass. Returned about the c.v. (the shell's centroid).

    Returns
    -------
    (k_x, k_y, k_z) : tuple of float
        Same unit as ``length``; ``k_y == k_z``.
    """
    rm, xm, dA = _shell_rings(length, diameter, exponent, n)
    a = dA.sum()
    kx2 = float((rm * rm * dA).sum() / a)
    ky2 = float(((xm * xm + 0.5 * rm * rm) * dA).sum() / a)
    return float(np.sqrt(kx2)), float(np.sqrt(ky2)), float(np.sqrt(ky2))
