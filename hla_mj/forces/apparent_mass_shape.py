"""Apparent (added) mass of the vehicle's bodies from their own shapes.

Every body is reduced to a 6 x 6 added-mass matrix ``M_A`` (the fluid's kinetic
energy ``T = 1/2 nu^T M_A nu``, ``nu = (u, v, w, p, q, r)``) in the paper's body axes
(x forward, y right, z down), about a point the caller names; :func:`transfer`
moves a matrix from its own point to another (the hull c.v.) and rotates it, so the
components add. Kirchhoff's equations then give every added-mass force from the one
matrix (:func:`hla_mj.forces.added_mass.kirchhoff_velocity_terms_6x6`).

Bodies
------
* **Hull (any body of revolution):** :func:`body_of_revolution_added_mass`, an
  axisymmetric potential-flow panel method (below) on the meridian the vehicle file
  defines (its length, diameter and profile exponent, or points).
* **Tail panels:** :func:`flat_plate_added_mass`, the flat plate's normal apparent
  mass, ``rho pi c^2 / 4`` per unit span in two dimensions, reduced for finite span.
* **Payload container:** :func:`box_added_mass`, tabulated coefficients for
  rectangular blocks and prisms (DNV-RP-C205, 2010, Tables A-1 and A-2).

Panel method of the body of revolution
--------------------------------------
The body's potential-flow problems separate in the azimuth ``theta``: surge
(``dphi/dn = n_x``) is axisymmetric (mode 0); heave ``dphi/dn = n_r cos(theta)``
and pitch ``dphi/dn = (r n_x - x n_r) cos(theta)`` are mode 1 (sway and yaw are the
same rotated by 90 deg). The potential of each mode is represented by ``N`` ring
sources of strength ``sigma_j cos(m theta)``, placed a fraction ``offset`` of the local
panel length inside the surface along the inward normal (the *desingularized*
boundary-integral method: Cao, Schultz & Beck, Int. J. Numer. Meth. Fluids 12, 1991),
so no influence integral is singular. The normal-velocity condition is met at the
``N`` panel midpoints of the meridian (nodes clustered at the ends by cosine spacing
in arc length); each ring's influence is its azimuthal integral by the trapezoidal
exactly (closed forms in the complete elliptic integrals near the ring, the
trapezoidal rule, exact to rounding, farther away). The added
masses are the surface integrals ``m_ij = -rho int phi_i n_j dS`` (midpoint rule on
the panels), e.g. ``m11 = -2 pi rho sum phi_1 n_x r ds``,
``m33 = -pi rho sum phi_3 n_r r ds``.

Accuracy (``tests/test_apparent_mass_shape.py``): against Lamb's closed forms, the
sphere's and the spheroids' (fineness 1 to 6) surge, heave and pitch terms agree
within 0.1 % at the default 240 panels; against capytaine's 3-D boundary-element
solution of the example hull (n = 2.5) within 0.5 % on each of m11, m33 and m55.
The terms of a body of revolution: ``m22 = m33``, ``m55 = m66``, ``m26 = -m35``
(zero when fore-aft symmetric about the reference point), roll ``m44 = 0`` (inviscid
flow cannot grip a smooth body of revolution), and no coupling of surge with the
transverse modes.
"""
from __future__ import annotations

import functools

import numpy as np

__all__ = ["HULL_METHODS", "meridian_from_profile", "body_of_revolution_added_mass", "profile_hull_added_mass",
           "hull_unit_solution", "read_meridian", "flat_plate_added_mass",
           "box_added_mass", "transfer", "rotation_6x6"]


#: Accepted ``[added_mass] method`` values and the name each is reported under.
HULL_METHODS = {
    "panel": "panel: axisymmetric ring-source panel method on the hull's own meridian",
    "spheroid": "spheroid: Lamb's prolate spheroid of the hull's fineness (1983)",
    "lamb_prolate_spheroid": "spheroid: Lamb's prolate spheroid of the hull's fineness (1983)",
}


# --------------------------------------------------------------------------------------
# Geometry of the meridian
# --------------------------------------------------------------------------------------

def meridian_from_profile(length: float, diameter: float, exponent: float,
                          n: int = 2001) -> tuple[np.ndarray, np.ndarray]:
    """Points of the meridian ``r = R (1 - |2 x / L|^n)^(1/n)``, nose (x = +L/2) to tail.

    Parameters
    ----------
    length, diameter : float
        Body length and maximum diameter (any unit, consistent).
    exponent : float
        Profile exponent (2 = ellipsoid).
    n : int
        Number of points.

    Returns
    -------
    x, r : arrays (n,)
        Axial station (forward of mid-length) and radius; ``r = 0`` at both ends.
        Spaced uniformly in the parameter ``t`` of ``x = a sgn(cos t) |cos t|^(2/n)``,
        ``r = b |sin t|^(2/n)`` (the superellipse), which clusters them at the ends.
    """
    t = np.linspace(0.0, np.pi, n)
    c, s = np.cos(t), np.sin(t)
    p = 2.0 / exponent
    x = 0.5 * length * np.sign(c) * np.abs(c) ** p
    r = 0.5 * diameter * np.abs(s) ** p
    r[0] = r[-1] = 0.0
    return x, r


def _panels(x_pts: np.ndarray, r_pts: np.ndarray, n_panels: int) -> dict:
    """Redistribute a meridian on ``n_panels`` panels, cosine-spaced in arc length."""
    x_pts = np.asarray(x_pts, dtype=float)
    r_pts = np.asarray(r_pts, dtype=float)
    if x_pts.ndim != 1 or x_pts.shape != r_pts.shape or x_pts.size < 3:
        raise ValueError("meridian: x and r must be 1-D arrays of the same length, at least 3 points")
    if np.any(r_pts < 0.0):
        raise ValueError("meridian: radii must be >= 0")
    if r_pts[0] > 1e-12 * np.max(r_pts) or r_pts[-1] > 1e-12 * np.max(r_pts):
        raise ValueError("meridian: a closed body needs r = 0 at both ends")
    seg = np.hypot(np.diff(x_pts), np.diff(r_pts))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    s_nodes = 0.5 * total * (1.0 - np.cos(np.linspace(0.0, np.pi, n_panels + 1)))
    xn = np.interp(s_nodes, s, x_pts)
    rn = np.interp(s_nodes, s, r_pts)
    # Midpoints on the curve (interpolated at the arc-length midpoint), tangents from nodes.
    s_mid = 0.5 * (s_nodes[1:] + s_nodes[:-1])
    xm = np.interp(s_mid, s, x_pts)
    rm = np.interp(s_mid, s, r_pts)
    dx, dr = np.diff(xn), np.diff(rn)
    ds = np.hypot(dx, dr)
    # Outward normal of a meridian traversed nose (+x) to tail: (n_x, n_r) = (dr, -dx) / ds.
    nx, nr = dr / ds, -dx / ds
    return {"x": xm, "r": rm, "ds": ds, "nx": nx, "nr": nr}


# --------------------------------------------------------------------------------------
# Body of revolution: desingularized ring-source method
# --------------------------------------------------------------------------------------

def _ring_influence(xc, rc, xs, rs, m: int, n_theta: int = 64):
    """Potential and its x, r derivatives at points (xc, rc, theta = 0) of unit mode-m
    ring sources (m = 0 or 1) at (xs, rs): ``phi = -1/(4 pi) int_0^2pi cos(m t) / R dt``
    with ``R^2 = A - B cos t``, ``A = dx^2 + r^2 + rs^2``, ``B = 2 r rs``.

    Where the ring is near (``B / A >= 1/2``) the integrals are the closed forms in the
    complete elliptic integrals K(k), E(k), ``k^2 = 2 B / (A + B)`` (Gradshteyn & Ryzhik
    2.571, 2.575 with ``int R dt = 4 sqrt(A + B) E``, ``cos t = (A - R^2) / B``):
    exact, and well conditioned there. Farther away the integrand is analytic in a
    strip of half-width ``acosh(A / B) >= 1.3`` and the trapezoidal rule on ``n_theta``
    points is exact to rounding (error ~ exp(-1.3 n_theta)).

    Returns arrays (N_c, N_s): phi, dphi/dx, dphi/dr.
    """
    from scipy.special import ellipe, ellipk
    dx = xc[:, None] - xs[None, :]
    r1 = np.broadcast_to(rc[:, None], dx.shape)
    r2 = np.broadcast_to(rs[None, :], dx.shape)
    A = dx * dx + r1 * r1 + r2 * r2
    B = 2.0 * r1 * r2
    near = B >= 0.5 * A
    P = np.empty(dx.shape)     # int cos(m t) / R
    Q = np.empty(dx.shape)     # int cos(m t) / R^3
    Qc = np.empty(dx.shape)    # int cos(m t) cos t / R^3
    # Near: closed forms.
    a, b = A[near], B[near]
    k2 = 2.0 * b / (a + b)
    K, E = ellipk(k2), ellipe(k2)
    sq = np.sqrt(a + b)
    p0 = 4.0 * K / sq                      # int 1/R
    q0 = 4.0 * E / ((a - b) * sq)          # int 1/R^3
    s1 = 4.0 * sq * E                      # int R
    p1 = (a * p0 - s1) / b                 # int cos t / R
    q1 = (a * q0 - p0) / b                 # int cos t / R^3
    if m == 0:
        P[near], Q[near], Qc[near] = p0, q0, q1
    else:
        q11 = (a * q1 - p1) / b            # int cos^2 t / R^3
        P[near], Q[near], Qc[near] = p1, q1, q11
    # Far: trapezoid on [0, pi] (even integrand), doubled.
    far = ~near
    if np.any(far):
        t = np.linspace(0.0, np.pi, n_theta + 1)
        w = np.full(t.size, 2.0 * np.pi / n_theta)
        w[0] *= 0.5
        w[-1] *= 0.5
        ct = np.cos(t)
        cm = np.cos(m * t)
        af, bf = A[far][:, None], B[far][:, None]
        R2 = af - bf * ct
        inv = 1.0 / np.sqrt(R2)
        inv3 = inv / R2
        P[far] = inv @ (w * cm)
        Q[far] = inv3 @ (w * cm)
        Qc[far] = inv3 @ (w * cm * ct)
    c = 1.0 / (4.0 * np.pi)
    phi = -c * P
    px = c * dx * Q
    pr = c * (r1 * Q - r2 * Qc)
    return phi, px, pr


def body_of_revolution_added_mass(x_pts: np.ndarray, r_pts: np.ndarray, rho: float = 1.0,
                                  n_panels: int = 240, n_theta: int = 64,
                                  offset: float = 3.0, x_ref: float = 0.0) -> dict:
    """Added-mass matrix of a closed body of revolution about its axis, by the
    desingularized ring-source panel method (module docstring).

    Parameters
    ----------
    x_pts, r_pts : arrays
        The meridian from one end to the other (``r = 0`` at both), any spacing; x
        forward. Units: any consistent length (the result is in rho's mass unit times
        those lengths).
    rho : float
        Fluid density.
    n_panels, n_theta : int
        Panels on the meridian and azimuthal quadrature points.
    offset : float
        Depth of each ring source inside the surface, in units of its panel's length.
    x_ref : float
        Axial station of the reference point (the matrix is about ``(x_ref, 0, 0)``).

    Returns
    -------
    dict
        ``matrix`` (6, 6) in body axes about the reference point; ``m11``, ``m33``,
        ``m55``, ``m35`` (= ``-m26``); ``volume``, ``displaced_inertia`` (the displaced
        fluid's transverse inertia ``rho int pi r^2 (x^2 + r^2/4) dx`` about the
        reference point) and the coefficients ``k1 = m11 / rho V``, ``k2 = m33 / rho V``,
        ``k_prime = m55 / I_f``.
    """
    p = _panels(x_pts, r_pts, n_panels)
    xm, rm, ds, nx, nr = p["x"], p["r"], p["ds"], p["nx"], p["nr"]
    xm = xm - x_ref
    d = offset * ds
    xs = xm - d * nx
    rs = np.maximum(rm - d * nr, 0.0)
    # Mode 0 (surge): dphi/dn = n_x.
    phi0, px0, pr0 = _ring_influence(xm, rm, xs, rs, 0, n_theta)
    A0 = nx[:, None] * px0 + nr[:, None] * pr0
    sig0 = np.linalg.solve(A0, nx)
    phi_1 = phi0 @ sig0
    # Mode 1 (heave, pitch): dphi/dn = n_r cos t and (r n_x - x n_r) cos t.
    phi1, px1, pr1 = _ring_influence(xm, rm, xs, rs, 1, n_theta)
    A1 = nx[:, None] * px1 + nr[:, None] * pr1
    n3 = nr
    n5 = rm * nx - xm * nr
    sig1 = np.linalg.solve(A1, np.stack([n3, n5], axis=1))
    phi_35 = phi1 @ sig1
    dA = rm * ds
    m11 = -rho * 2.0 * np.pi * np.sum(phi_1 * nx * dA)
    m33 = -rho * np.pi * np.sum(phi_35[:, 0] * n3 * dA)
    m55 = -rho * np.pi * np.sum(phi_35[:, 1] * n5 * dA)
    m35a = -rho * np.pi * np.sum(phi_35[:, 0] * n5 * dA)
    m35b = -rho * np.pi * np.sum(phi_35[:, 1] * n3 * dA)
    m35 = 0.5 * (m35a + m35b)
    M = np.zeros((6, 6))
    M[0, 0] = m11
    M[1, 1] = M[2, 2] = m33
    M[4, 4] = M[5, 5] = m55
    M[2, 4] = M[4, 2] = m35
    M[1, 5] = M[5, 1] = -m35
    # Displaced fluid (volume, transverse inertia about the reference point) from the
    # meridian points themselves.
    xq = np.asarray(x_pts, float) - x_ref
    rq = np.asarray(r_pts, float)
    area = np.pi * rq * rq
    vol = abs(np.trapezoid(area, xq))
    i_f = rho * abs(np.trapezoid(area * (xq * xq + 0.25 * rq * rq), xq))
    return {"matrix": M, "m11": float(m11), "m33": float(m33), "m55": float(m55), "m35": float(m35),
            "m35_asymmetry": float(abs(m35a - m35b)),
            "volume": float(vol), "displaced_inertia": float(i_f),
            "k1": float(m11 / (rho * vol)), "k2": float(m33 / (rho * vol)), "k_prime": float(m55 / i_f),
            "method": "axisymmetric desingularized ring-source panel method",
            "n_panels": int(n_panels)}


@functools.lru_cache(maxsize=32)
def profile_hull_added_mass(length: float, diameter: float, exponent: float,
                            n_panels: int = 240) -> tuple:
    """The unit-density solution of the profile hull ``r = R (1 - |2 x / L|^n)^(1/n)``
    about its c.v. (cached per geometry: a solve takes ~0.3 s).

    Returns
    -------
    matrix, volume, displaced_inertia
        (6, 6) per unit density, and the meridian's volume and transverse inertia
        ``int pi r^2 (x^2 + r^2 / 4) dx`` (read-only: shared by every caller).
    """
    x, r = meridian_from_profile(length, diameter, exponent)
    res = body_of_revolution_added_mass(x, r, rho=1.0, n_panels=n_panels)
    M = res["matrix"]
    M.setflags(write=False)
    return M, res["volume"], res["displaced_inertia"]


@functools.lru_cache(maxsize=32)
def _meridian_hull_added_mass(x: tuple, r: tuple, n_panels: int) -> tuple:
    res = body_of_revolution_added_mass(np.array(x), np.array(r), rho=1.0, n_panels=n_panels)
    M = res["matrix"]
    M.setflags(write=False)
    return M, res["volume"], res["displaced_inertia"]


def hull_unit_solution(length: float, diameter: float, exponent: float, n_panels: int = 240,
                       meridian=None) -> tuple:
    """The hull's unit-density panel solution about its c.v.: its profile's meridian
    (:func:`profile_hull_added_mass`), or the meridian given as points ``(x, r)`` (x from
    the c.v., forward positive; cached per point set). Returns ``matrix, volume,
    displaced_inertia`` as :func:`profile_hull_added_mass` does."""
    if meridian is None:
        return profile_hull_added_mass(float(length), float(diameter), float(exponent), int(n_panels))
    x, r = meridian
    return _meridian_hull_added_mass(tuple(float(v) for v in x), tuple(float(v) for v in r), int(n_panels))


def read_meridian(section, path: str, method: str, length: float, volume: float):
    """``[added_mass] meridian_x_ft`` and ``meridian_r_ft``: the hull's meridian as points
    (paper units in the file; SI returned as ``(x, r)``, or None when the file gives none).

    x from the c.v. (forward positive), monotonic from one end to the other, r >= 0 and
    zero at both ends; only with ``method = "panel"``; its length and volume within 10 % of
    ``[hull] length_ft`` and ``volume_ft3`` (the hull the rest of the model flies).

    Raises
    ------
    ParameterError
        Naming the field and what it must be.
    """
    from hla_mj.core.units import FT, FT3
    from hla_mj.core.validation import ParameterError, check_range
    kx, kr = "meridian_x_ft", "meridian_r_ft"
    if kx not in section and kr not in section:
        return None
    for a, b in ((kx, kr), (kr, kx)):
        if a not in section:
            raise ParameterError(f"{path}.{a}: missing; {path}.{b} is given (the meridian needs both)")
    if method != "panel":
        raise ParameterError(f"{path}.{kx}: a meridian given as points needs method = \"panel\", "
                             f"got {method!r}")
    xs, rs = section[kx], section[kr]
    for k, v in ((kx, xs), (kr, rs)):
        if not isinstance(v, (list, tuple)) or not 5 <= len(v) <= 2000:
            raise ParameterError(f"{path}.{k}: expected a list of 5 to 2000 numbers, got {v!r:.60}")
    if len(xs) != len(rs):
        raise ParameterError(f"{path}.{kr}: expected {len(xs)} numbers (one per {kx} point), got {len(rs)}")
    L_ft = length / FT
    x = np.array([check_range(v, f"{path}.{kx}[{i}]", -L_ft, L_ft, unit="ft") for i, v in enumerate(xs)])
    r = np.array([check_range(v, f"{path}.{kr}[{i}]", 0.0, L_ft, unit="ft") for i, v in enumerate(rs)])
    dx = np.diff(x)
    if not (np.all(dx > 0.0) or np.all(dx < 0.0)):
        raise ParameterError(f"{path}.{kx}: must run monotonically from one end of the hull to the other")
    if r[0] != 0.0 or r[-1] != 0.0:
        raise ParameterError(f"{path}.{kr}: must be 0 at both ends (a closed body), got {r[0]:g} and {r[-1]:g}")
    if r.max() <= 0.0:
        raise ParameterError(f"{path}.{kr}: every radius is 0")
    ln = abs(x[-1] - x[0])
    vol = abs(np.trapezoid(np.pi * r * r, x))
    for name, got, want, unit in (("length", ln, L_ft, "ft"), ("volume", vol, volume / FT3, "ft^3")):
        if abs(got / want - 1.0) > 0.10:
            raise ParameterError(f"{path}.{kx}: the meridian's {name} {got:.6g} {unit} is not within 10 % of "
                                 f"the hull's {want:.6g} {unit} ([hull])")
    return x * FT, r * FT


# --------------------------------------------------------------------------------------
# Flat plate (tail panels)
# --------------------------------------------------------------------------------------

def flat_plate_added_mass(span: float, chord: float, rho: float = 1.0) -> dict:
    """Normal apparent mass of a thin rectangular flat plate.

    Two dimensions: a plate of chord ``c`` moving normal to itself carries
    ``rho pi c^2 / 4`` per unit span (the circle of diameter c: Lamb, sec. 71). Finite
    span reduces it; the rectangular plate's coefficient ``C(AR)`` on ``rho pi c^2 b / 4``
    with ``c`` the shorter side, interpolated in DNV-RP-C205 (2010) Table A-2 ("flat
    rectangular plates", from Meyerhoff's potential-flow solutions): 0.579 at AR = 1
    (the square plate) to 1 as ``AR -> inf``; beyond the table, ``1 - 0.53 / AR`` (the
    table's own slope at AR = 10, which tends to 1 as the two-dimensional limit).

    Parameters
    ----------
    span, chord : float
        The plate's sides (any unit, consistent); the coefficient uses the shorter as
        ``c`` and their ratio as AR.

    Returns
    -------
    dict
        ``mass`` (normal apparent mass), ``coefficient`` C(AR), ``aspect_ratio``;
        ``inertia_span`` the apparent moment of inertia for rotation about the plate's
        mid-chord spanwise axis, ``rho pi c^4 b / 128`` times C (two-dimensional strip
        value, Lamb sec. 72; same finite-span factor).
    """
    b, c = (span, chord) if span >= chord else (chord, span)
    ar = b / c
    # DNV-RP-C205 Table A-2, flat rectangular plates: b/a and C_A on rho pi a^2 b / 4.
    tab_ar = np.array([1.0, 1.25, 1.5, 1.59, 2.0, 2.5, 3.0, 3.17, 4.0, 5.0, 6.25, 8.0, 10.0])
    tab_c = np.array([0.579, 0.642, 0.690, 0.704, 0.757, 0.801, 0.830, 0.840, 0.872, 0.897,
                      0.917, 0.934, 0.947])
    coef = float(np.interp(ar, tab_ar, tab_c)) if ar <= 10.0 else 1.0 - 0.53 / ar
    m = rho * np.pi * c * c * b / 4.0 * coef
    j = rho * np.pi * c ** 4 * b / 128.0 * coef
    return {"mass": float(m), "coefficient": coef, "aspect_ratio": float(ar), "inertia_span": float(j)}


# --------------------------------------------------------------------------------------
# Rectangular box (payload container)
# --------------------------------------------------------------------------------------

def _prism_axial_coefficient(b_over_a: float) -> float:
    """DNV-RP-C205 Table A-2, square prism ``a x a x b`` moving along b: C_A on
    ``rho a^2 b``."""
    tab_r = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 10.0])
    tab_c = np.array([0.68, 0.36, 0.24, 0.19, 0.15, 0.13, 0.11, 0.08])
    if b_over_a < 1.0:
        # Moving across its short side the prism becomes a thick plate: the cube's value
        # scaled as the square plate's with the face area (Table A-2 has no entry).
        return float(0.68 / b_over_a)
    return float(np.interp(b_over_a, tab_r, tab_c))


def _rectangle_2d_coefficient(across: float, along: float) -> float:
    """DNV-RP-C205 Table A-1, rectangular section: C_A on ``rho pi a^2 / 4`` with a the
    side across the motion, b the side along it, as a function of a / b."""
    tab_ab = np.array([0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0])
    tab_c = np.array([2.23, 1.98, 1.70, 1.51, 1.36, 1.21, 1.14])
    return float(np.interp(across / along, tab_ab, tab_c))


def _cylinder_end_factor(length_over_width: float) -> float:
    """Three-dimensional end effect of a finite prism moving across its length:
    DNV-RP-C205 Table A-2, circular cylinder of length b and diameter 2a moving across
    its axis, C_A on ``rho pi a^2 b`` against b / 2a (the 2-D value is 1); beyond the
    table ``1 - 0.36 / (b / 2a)`` (its last entry, tending to 1)."""
    if length_over_width > 9.0:
        return 1.0 - 0.36 / length_over_width
    tab = np.array([1.2, 2.5, 5.0, 9.0])
    val = np.array([0.62, 0.78, 0.90, 0.96])
    return float(np.interp(length_over_width, tab, val, left=0.62))


def box_added_mass(length: float, width: float, height: float, rho: float = 1.0) -> dict:
    """Added-mass matrix of a rectangular box about its centre, box axes (x along the
    length, y across the width, z across the height).

    Axial (x): DNV-RP-C205 Table A-2's square prism of side ``sqrt(w h)`` moving along
    its length. Transverse (y, z): the two-dimensional rectangle of Table A-1 (the
    sides across and along the motion) per unit length, times Table A-2's end factor of
    a finite cylinder of the same length / width. Rotations about y and z: strip
    theory of the same sections, ``int m'(x) x^2 dx = m' L^3 / 12`` with the same end
    factor; roll about x: the section's rotational coefficient is small for a near-square
    section and is neglected. Accuracy: the tables' (a few per cent) times the strip
    assumption; a ~10 % estimate overall. The container's figures are 1e-3 of its mass.

    Returns
    -------
    dict
        ``matrix`` (6, 6) and ``displaced`` (rho L w h).
    """
    L, w, h = float(length), float(width), float(height)
    a = np.sqrt(w * h)
    m11 = rho * a * a * L * _prism_axial_coefficient(L / a)
    f_end = _cylinder_end_factor(L / a)
    m22_per_len = rho * np.pi * h * h / 4.0 * _rectangle_2d_coefficient(h, w)   # sway: across = h
    m33_per_len = rho * np.pi * w * w / 4.0 * _rectangle_2d_coefficient(w, h)   # heave: across = w
    m22 = m22_per_len * L * f_end
    m33 = m33_per_len * L * f_end
    i66 = m22_per_len * L ** 3 / 12.0 * f_end
    i55 = m33_per_len * L ** 3 / 12.0 * f_end
    M = np.diag([m11, m22, m33, 0.0, i55, i66])
    return {"matrix": M, "displaced": rho * L * w * h,
            "method": "DNV-RP-C205 (2010) Tables A-1, A-2 (rectangular sections, prisms)"}


# --------------------------------------------------------------------------------------
# Moving a matrix
# --------------------------------------------------------------------------------------

def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation_6x6(R: np.ndarray, M: np.ndarray) -> np.ndarray:
    """A matrix given in a body's own axes, in the axes of a frame whose rotation to
    the body's axes is ``R`` (columns: the body's axes in the frame's): ``T M T^T``
    with ``T = diag(R, R)``."""
    T = np.zeros((6, 6))
    T[:3, :3] = R
    T[3:, 3:] = R
    return T @ M @ T.T


def transfer(M: np.ndarray, r: np.ndarray) -> np.ndarray:
    """A 6 x 6 added-mass matrix about point P, moved to point O, with ``r = P - O``
    (same axes). The velocity of P is ``v_P = v_O + omega x r = v_O - [r]x omega``, so
    with ``T = [[I, -[r]x], [0, I]]`` the kinetic energy gives ``M_O = T^T M_P T``."""
    T = np.eye(6)
    T[:3, 3:] = -_skew(np.asarray(r, float))
    return T.T @ M @ T
