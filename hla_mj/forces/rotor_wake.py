"""The rotor wake as a prescribed, momentum-theory wake (interference model, issue 27).

Each rotor's wake is a contracting tube of air moving down through the disc,
skewed aft (downwind) by the airspeed. Plain numba functions (``@njit``):
callable from Python and from compiled code; ``NUMBA_DISABLE_JIT=1`` runs them
as Python. SI throughout; positions and velocities in the paper's body axes
(x forward, y right, z down) with the rotor shaft along -z.

Model
-----
*Development along the wake* (uniformly loaded actuator disc; its wake a
semi-infinite cylindrical vortex sheet of the disc's radius, whose induced
velocity on its axis at distance ``s`` downstream of the disc is, with ``v_i``
the induced velocity at the disc: the vortex theory of the actuator disc, Johnson,
*Helicopter Theory*, 1980; Leishman, *Principles of Helicopter Aerodynamics*,
2006, the rotor-wake chapters)::

    v(s) = v_i g(s),   g(s) = 1 + s / sqrt(s^2 + R^2)

``g`` rises from 1 at the disc to Glauert's momentum-theory 2 in the far wake
(and falls to 0 far upstream for ``s < 0``). The tube contracts by continuity
(the mass flow ``rho pi r^2 v`` is the disc's ``rho pi R^2 v_i``)::

    r(s) = R / sqrt(g(s))          (far wake: R / sqrt(2))

*Skew* (Glauert; Heyson & Katzoff, NACA TR 1319, 1957: the skewed-cylinder
wake of a uniformly loaded disc in forward flight, whose induced velocity is
along the disc normal): a wake element leaves the disc and moves with the air
past the airframe, ``-v_rel`` (``v_rel`` the hub's velocity relative to the
air), plus its induced velocity ``v(s)`` along +z (down, the disc normal). Its
centreline at depth ``zeta`` below the disc is the integral::

    dx/dzeta = -v_rel_x / w_d,   dy/dzeta = -v_rel_y / w_d,
    w_d(zeta) = -v_rel_z + v_i g(s(zeta))       (the wake's descent rate)
    ds/dzeta = sqrt(1 + (dx/dzeta)^2 + (dy/dzeta)^2)

taken with :data:`CENTRELINE_STEPS` midpoint steps. At the disc its angle to
the disc normal is Glauert's wake skew angle ``chi = atan(mu / lambda)``
(``mu`` the in-plane airspeed, ``lambda`` the total inflow, both over the tip
speed); it steepens toward ``atan(V_h / (V_z + 2 v_i))`` as the induced
velocity develops: the curved wake of Heyson & Katzoff's figures. A skewed
tube made by translating the horizontal disc has horizontal sections that are
circles, here of radius ``r(s)``, centred on the centreline.

*Velocity inside.* The air inside the tube moves down at ``v_i g(s)`` (along
the disc normal, Heyson & Katzoff), zero outside; the edge is smoothed over
:data:`EDGE_FRACTION` of the local radius by a C1 cubic, so forces built on it
are smooth for the linearization. Above the disc plane (``zeta < 0``) the
function returns zero: the inflow the disc draws from above is the rotor's own
business (its momentum theory), not an interference velocity.

Neglected, and why: the wake's self-induced roll-up and the ground effect (the
paper's vehicle flies out of ground effect), the swirl (a few per cent of
``v_i`` for these lightly loaded discs), the disc's TPP tilt in the wake's
geometry (a few degrees), and the wake's mixing with the outer flow (its
momentum is kept: the far wake carries the thrust).

Download
--------
A surface element of plan area ``dA`` facing up in the wake at velocity ``v``
takes the download ``1/2 rho C_d v^2 dA`` (the element's cross-flow drag in the
wake). The wake-area-fraction estimate of a body filling the fraction
``A_b / A_w`` of the wake at the depth where the wake's velocity is ``v``:
the momentum flux through that section is ``rho A_w v^2 = T v / (2 v_i)``, so::

    D / T = C_d (A_b / A_w) v / (4 v_i)         (far wake: C_d (A_b / A_w) / 2)

(:func:`download_fraction_estimate`). :func:`download_on_elements` sums the
element loads; the tests check it against the estimate.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["CENTRELINE_STEPS", "EDGE_FRACTION", "MAX_WAKE_ELEMENTS", "WAKE", "LPU_PLAN",
           "wake_development", "wake_centre", "wake_velocity_about", "wake_velocity_at",
           "wake_download_loads", "wake_elements", "lpu_plan_elements", "download_on_elements", "download_fraction_estimate",
           "hover_induced_velocity", "wake_skew_at_disc"]

#: Midpoint steps of the centreline integral (to any depth). 32 reach 1e-4 of
#: the wake's drift at 10 radii depth against 2000 steps.
CENTRELINE_STEPS = 32
#: Width of the wake's smoothed edge, as a fraction of the local radius.
EDGE_FRACTION = 0.1
#: Smallest descent rate of a wake element (m/s): a climb faster than the
#: induced velocity would carry the wake up; the wake then never reaches
#: anything below the disc (depths need more than 1e6 s).
_MIN_DESCENT = 1e-6

_jit = njit(cache=True, error_model="numpy")

#: Download elements the compiled step's wake model carries at most (the hull's top,
#: 40 x 12, and each LPU's nacelle and strut, 2 x 24).
MAX_WAKE_ELEMENTS = 768
#: The step's download elements (:func:`wake_elements`): centres (paper body axes from the
#: c.v., m), sorted by depth ``z`` so that elements at one depth share one centreline, and
#: each element's ``C_d`` times plan area (m^2).
WAKE = np.dtype([("n", np.int64), ("element_b", np.float64, (MAX_WAKE_ELEMENTS, 3)),
                 ("cda", np.float64, MAX_WAKE_ELEMENTS)], align=True)

#: Plan view of each LPU's own structure under its rotor (the vehicle file has no such
#: geometry; assumed, heavy-lift helicopter practice): a nacelle 20 x 6 ft centred under
#: the hub at the LPU c.g. height (engine, gearbox, propeller shaft: the 9,000 lb unit),
#: and an outrigger strut 3 ft wide from the hull's side to the nacelle at the same height.
#: Drag coefficient normal to the wake 1.0 (Hoerner, Fluid-Dynamic Drag ch. 3: rounded
#: boxes 0.8 to 1.2), as the helicopter fuselage-download estimates use.
LPU_PLAN = {"nacelle_length_ft": 20.0, "nacelle_width_ft": 6.0, "strut_width_ft": 3.0, "cd": 1.0}


@_jit
def hover_induced_velocity(thrust, rho, radius):
    """Momentum-theory induced velocity at the disc in hover, ``sqrt(T / (2 rho A))``, m/s
    (``thrust`` N, ``rho`` kg/m^3, ``radius`` m; the magnitude for a negative thrust)."""
    return math.sqrt(abs(thrust) / (2.0 * rho * math.pi * radius * radius))


@_jit
def wake_development(s, radius):
    """``(g, r / R)`` of the wake at distance ``s`` (m) downstream of the disc of
    ``radius`` (m): the velocity over ``v_i`` and the contracted radius over ``R``."""
    g = 1.0 + s / math.sqrt(s * s + radius * radius)
    return g, 1.0 / math.sqrt(g)


@_jit
def wake_centre(depth, v_rel_x, v_rel_y, v_rel_z, v_i, radius):
    """Centreline of the wake at ``depth`` (m, > 0) below the disc.

    Parameters
    ----------
    depth : float
        Depth below the disc plane along body z, m.
    v_rel_x, v_rel_y, v_rel_z : float
        Hub velocity relative to the air, body axes, m/s.
    v_i : float
        Induced velocity at the disc, m/s (> 0).
    radius : float
        Disc radius, m.

    Returns
    -------
    (dx, dy, s) : tuple of float
        The centre's offset from the hub in body x and y, m, and the distance
        along the centreline from the disc, m.
    """
    n = CENTRELINE_STEPS
    h = depth / n
    dx = 0.0
    dy = 0.0
    s = 0.0
    for _ in range(n):
        # the midpoint's distance along the wake: s so far plus half a step at the
        # previous slope (a predictor; the slope changes slowly with s)
        g0 = 1.0 + s / math.sqrt(s * s + radius * radius)
        wd = max(-v_rel_z + v_i * g0, _MIN_DESCENT)
        sx = -v_rel_x / wd
        sy = -v_rel_y / wd
        s_m = s + 0.5 * h * math.sqrt(1.0 + sx * sx + sy * sy)
        g = 1.0 + s_m / math.sqrt(s_m * s_m + radius * radius)
        wd = max(-v_rel_z + v_i * g, _MIN_DESCENT)
        sx = -v_rel_x / wd
        sy = -v_rel_y / wd
        dx += sx * h
        dy += sy * h
        s += h * math.sqrt(1.0 + sx * sx + sy * sy)
    return dx, dy, s


@_jit
def wake_velocity_about(px, py, cx, cy, s, v_i, radius):
    """Downward wake velocity (m/s) at the point ``(px, py)`` of a wake section whose centre
    is ``(cx, cy)`` (m, body axes) at the distance ``s`` (m) along the centreline from the
    disc (:func:`wake_centre`): ``v_i g(s)`` inside the contracted radius, 0 outside, the
    edge smoothed over :data:`EDGE_FRACTION` of the local radius."""
    g = 1.0 + s / math.sqrt(s * s + radius * radius)
    rw = radius / math.sqrt(g)
    ex = px - cx
    ey = py - cy
    d = math.sqrt(ex * ex + ey * ey)
    edge = EDGE_FRACTION * rw
    t = (d - (rw - 0.5 * edge)) / edge
    if t <= 0.0:
        w = 1.0
    elif t >= 1.0:
        return 0.0
    else:
        w = 1.0 - t * t * (3.0 - 2.0 * t)
    return w * v_i * g


@_jit
def wake_velocity_at(px, py, pz, hx, hy, hz, v_rel_x, v_rel_y, v_rel_z, v_i, radius):
    """Downward wake velocity (m/s, along body +z) at the point ``p`` from the rotor at ``h``.

    Points (m, body axes) above the disc plane, or outside the tube, get 0; the
    edge is smoothed over :data:`EDGE_FRACTION` of the local radius. ``v_i`` is
    the rotor's induced velocity at the disc (m/s, >= 0), ``v_rel`` the hub's
    velocity relative to the air (m/s).
    """
    depth = pz - hz
    if depth <= 0.0 or v_i <= 0.0:
        return 0.0
    dx, dy, s = wake_centre(depth, v_rel_x, v_rel_y, v_rel_z, v_i, radius)
    return wake_velocity_about(px, py, hx + dx, hy + dy, s, v_i, radius)


@_jit
def download_on_elements(ex, ey, ez, area, cd, rho, hx, hy, hz, v_rel_x, v_rel_y, v_rel_z,
                         v_i, radius, out):
    """Download of up-facing surface elements in one rotor's wake.

    Parameters
    ----------
    ex, ey, ez : 1-d arrays
        Element centres, body axes, m.
    area : 1-d array
        Element plan areas (projected on the disc plane), m^2.
    cd : float
        Drag coefficient of an element normal to the wake.
    rho : float
        Air density, kg/m^3.
    hx, hy, hz, v_rel_x, v_rel_y, v_rel_z, v_i, radius : float
        The rotor, as in :func:`wake_velocity_at`.
    out : 1-d array
        Per element, the download (N, along +z, down) is written here.

    Returns
    -------
    total : float
        Sum of the elements' downloads, N.
    """
    total = 0.0
    for k in range(ex.shape[0]):
        v = wake_velocity_at(ex[k], ey[k], ez[k], hx, hy, hz, v_rel_x, v_rel_y, v_rel_z, v_i,
                             radius)
        f = 0.5 * rho * cd * v * v * area[k]
        out[k] = f
        total += f
    return total


@_jit
def wake_download_loads(W, rho, hx, hy, hz, v_rel_x, v_rel_y, v_rel_z, v_i, radius, F, M):
    """The download of one rotor's wake on the elements of ``W`` (a :data:`WAKE` record),
    added to the force ``F`` (N, along +z, down) and its moment ``M`` (N m) about the
    origin of the elements' axes (the c.v.), paper body axes; returns the total (N).

    Each element takes ``1/2 rho C_d v^2 dA`` (the module notes), the wake as in
    :func:`wake_velocity_at` (hub ``h`` and its velocity relative to the air ``v_rel``, m
    and m/s; ``v_i`` the rotor's induced velocity, m/s; ``radius`` m). The elements are
    sorted by depth: one centreline per depth (the same sum as :func:`download_on_elements`).
    """
    total = 0.0
    if v_i <= 0.0:
        return total
    z_prev = math.nan
    cx = cy = s = 0.0
    for k in range(W.n):
        ex, ey, ez = W.element_b[k, 0], W.element_b[k, 1], W.element_b[k, 2]
        depth = ez - hz
        if depth <= 0.0:
            continue
        if ez != z_prev:
            dx, dy, s = wake_centre(depth, v_rel_x, v_rel_y, v_rel_z, v_i, radius)
            cx, cy = hx + dx, hy + dy
            z_prev = ez
        v = wake_velocity_about(ex, ey, cx, cy, s, v_i, radius)
        if v == 0.0:
            continue
        f = 0.5 * rho * W.cda[k] * v * v
        F[2] += f
        M[0] += ey * f                                 # r x (0, 0, f)
        M[1] -= ex * f
        total += f
    return total


def wake_elements(X, Y, Z, cda, out=None):
    """The :data:`WAKE` record of the elements ``(X, Y, Z)`` (m, paper body axes from the
    c.v.) with ``C_d dA`` ``cda`` (m^2), sorted by depth (set-up)."""
    X, Y, Z, cda = (np.asarray(a, dtype=float).ravel() for a in (X, Y, Z, cda))
    n = X.size
    if n > MAX_WAKE_ELEMENTS:
        raise ValueError(f"wake download elements: {n}, at most {MAX_WAKE_ELEMENTS}")
    rec = np.zeros((), WAKE) if out is None else out
    order = np.argsort(Z, kind="stable")
    rec["n"] = n
    rec["element_b"][:] = 0.0
    rec["cda"][:] = 0.0
    rec["element_b"][:n] = np.stack([X, Y, Z], axis=1)[order]
    rec["cda"][:n] = cda[order]
    return rec


def lpu_plan_elements(vehicle, i, n=24):
    """Plan elements ``(x, y, z, area)`` (m, m^2; body axes from the c.v.) of LPU ``i``'s nacelle
    and outrigger strut (:data:`LPU_PLAN`), ``n`` along each (``vehicle`` a
    :class:`~hla_mj.vehicle.definition.Vehicle`)."""
    from hla_mj.core import units
    from hla_mj.core.geometry import hull_radius
    ft = units.FT
    c = vehicle.lpu.cg_b[i]
    Ln, Wn, Ws = (LPU_PLAN[k] * ft for k in ("nacelle_length_ft", "nacelle_width_ft", "strut_width_ft"))
    u = (np.arange(n) + 0.5) / n - 0.5
    xs, ys = c[0] + u * Ln, np.full(n, c[1])
    an = np.full(n, Ln * Wn / n)
    # the strut: from the hull's side at the LPU's height to the nacelle's inner side
    L, D, e = vehicle.hull_length, vehicle.hull_diameter, vehicle.hull_profile_exponent
    r = float(hull_radius(0.5 * L - c[0], L, D, e))
    y_in = math.sqrt(max(r * r - c[2] * c[2], 0.0)) * math.copysign(1.0, c[1])
    y_out = c[1] - math.copysign(0.5 * Wn, c[1])
    yt = y_in + (np.arange(n) + 0.5) / n * (y_out - y_in)
    at = np.full(n, abs(y_out - y_in) * Ws / n)
    X = np.concatenate([xs, np.full(n, c[0])])
    Y = np.concatenate([ys, yt])
    Z = np.full(2 * n, c[2])
    return X, Y, Z, np.concatenate([an, at])


def download_fraction_estimate(cd, blocked_fraction, velocity_ratio):
    """Wake-area-fraction estimate of the download over the thrust,
    ``C_d (A_b / A_w) (v / v_i) / 4`` (module notes)."""
    return cd * blocked_fraction * velocity_ratio / 4.0


def wake_skew_at_disc(v_rel_x, v_rel_y, v_rel_z, v_i):
    """The wake's angle to the disc normal at the disc, rad: ``atan(V_h / (v_i - V_z))``,
    Glauert's ``atan(mu / lambda)`` with ``lambda = lambda_i + lambda_c``."""
    return math.atan2(math.hypot(v_rel_x, v_rel_y), max(-v_rel_z + v_i, 0.0))


def hull_top_elements(length, diameter, exponent, n_x=40, n_y=12):
    """Up-facing plan elements of the hull's upper surface (for :func:`download_on_elements`).

    The hull's top (``z = -sqrt(r^2 - y^2)``, body axes from the c.v.) cut
    into ``n_x`` stations along the length and ``n_y`` across each section's
    width, midpoint rule; returns ``(x, y, z, plan_area)`` arrays (m, m^2).
    Their plan areas sum to the hull's planform area (to the quadrature).
    """
    from hla_mj.core.geometry import hull_radius
    ds = length / n_x
    s = (np.arange(n_x) + 0.5) * ds
    r = hull_radius(s, length, diameter, exponent)
    u = (np.arange(n_y) + 0.5) / n_y * 2.0 - 1.0      # across the width, -1..1
    X = np.repeat(0.5 * length - s, n_y)
    R = np.repeat(r, n_y)
    Y = R * np.tile(u, n_x)
    Z = -np.sqrt(np.maximum(R * R - Y * Y, 0.0))
    A = np.repeat(2.0 * r / n_y * ds, n_y)
    return X, Y, Z, A
