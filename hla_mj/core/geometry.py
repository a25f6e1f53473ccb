"""Hull geometry: the meridian profile of the example hull and its integrals."""
from __future__ import annotations

import numpy as np

__all__ = ["hull_radius", "hull_volume", "hull_profile_integrals"]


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
