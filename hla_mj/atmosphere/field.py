"""The wind models, compiled: each gust, turbulence and wind-shift model written once
(the one-minus-cosine profile, the frozen field's penetration, the four-point field, the
Dryden field's lookup, the wind shift), the records of a wind field and its
disturbances, and the sum at a vehicle's points (:func:`wind_at`) that the compiled step
and every Python caller use.

The disturbance classes (:mod:`~hla_mj.atmosphere.gusts`,
:mod:`~hla_mj.atmosphere.turbulence`, :mod:`~hla_mj.atmosphere.wind_shift`) are the
set-up: their parameters, anchoring, the turbulence's generated grid; each writes its
parameters into a :data:`DISTURBANCE` record by name (its ``pack`` method), and its
``__call__`` evaluates the models here (:func:`disturbance_wind`).
"""
from __future__ import annotations

import math

import numpy as np

from hla_mj.atmosphere.wind import GROUPS
from hla_mj.core.compiled import f64_at, jit, jit_batch, new_record
from hla_mj.core.validation import ParameterError

__all__ = ["DISTURBANCE", "WIND", "MAX_DISTURBANCES", "one_minus_cosine_at", "four_point_at",
           "penetration_at", "one_minus_cosine_gust_at", "dryden_samples_at", "dryden_at",
           "wind_shift_at", "disturbance_at", "disturbance_points", "wind_at", "pack_wind",
           "disturbance_wind", "representable"]

#: The ``kind`` of a compiled disturbance record (0: inactive, not attached yet).
KIND_ONE_MINUS_COSINE, KIND_DRYDEN, KIND_WIND_SHIFT = 1, 2, 3

_f8 = np.float64
#: One disturbance, compiled: the union of every kind's parameters, by name (each class's
#: ``pack`` writes its own). ``kind``: 0 inactive (not attached yet), then
#: :data:`~hla_mj.atmosphere.gusts.KIND_ONE_MINUS_COSINE`, ``KIND_DRYDEN``, ``KIND_WIND_SHIFT``;
#: ``spatial``: index in :data:`~hla_mj.atmosphere.gusts.SPATIAL_MODES`; ``groups``: 1 for
#: each point group of :data:`~hla_mj.atmosphere.wind.GROUPS` it applies to.
DISTURBANCE = np.dtype([
    ("kind", _f8), ("spatial", _f8), ("groups", _f8, len(GROUPS)),
    # the anchor of a frozen field (hla_mj.atmosphere.gusts.GustAnchor), the hull's size
    ("t0", _f8), ("origin_e", _f8, 3), ("axis_e", _f8, 3), ("forward_e", _f8, 3),
    ("lateral_e", _f8, 3), ("airspeed", _f8), ("wind_e", _f8, 3),
    ("hull_length", _f8), ("hull_diameter", _f8),
    # one-minus-cosine gust (and a wind shift's duration and start)
    ("peak", _f8), ("duration", _f8), ("start", _f8), ("direction_e", _f8, 3),
    # Dryden turbulence: the generated grid (address, rows x n_out, spacing dx from x0)
    ("grid", np.int64), ("rows", _f8), ("n_out", _f8), ("dx", _f8), ("x0", _f8),
    # wind shift
    ("angle", _f8), ("base_e", _f8, 3),
], align=True)
#: Disturbances a compiled wind field holds at most.
MAX_DISTURBANCES = 8
#: A wind field, compiled: the steady wind (NED, m/s), whether any wind blows, and its
#: disturbances.
WIND = np.dtype([("steady_e", _f8, 3), ("blows", _f8), ("count", _f8),
                 ("disturbances", DISTURBANCE, MAX_DISTURBANCES)], align=True)


# ---------------------------------------------------------------------------- the models
@jit
def one_minus_cosine_at(t, peak, duration, start):
    """The one-minus-cosine profile ``peak/2 (1 - cos(2 pi (t - start)/duration))`` at one
    (gust) time ``t``; zero before ``start`` and after ``start + duration``."""
    s = (t - start) / duration
    return 0.5 * peak * (1.0 - math.cos(2.0 * math.pi * s)) if 0.0 <= s <= 1.0 else 0.0


@jit_batch
def _omc_batch(t, peak, duration, start, out):
    for j in range(t.shape[0]):
        out[j] = one_minus_cosine_at(t[j], peak, duration, start)


@jit
def four_point_at(vals, length, diameter, xb, yb, out):
    """The four-point model's linear gust field at the body-axis point ``(xb, yb)`` from
    the c.v. (m) into ``out`` (3,): ``mean + G_x x + G_y y`` with ``mean`` the average of
    the four values ``vals`` (4, 3) (nose, tail, right, left), ``G_x = (nose - tail) / L``,
    ``G_y = (right - left) / D``."""
    for c in range(3):
        mean = (vals[0, c] + vals[1, c] + vals[2, c] + vals[3, c]) / 4.0
        gx = (vals[0, c] - vals[1, c]) / length
        gy = (vals[2, c] - vals[3, c]) / diameter
        out[c] = mean + xb * gx + yb * gy


@jit_batch
def _four_point_batch(vals, length, diameter, p, out):
    for j in range(p.shape[0]):
        four_point_at(vals, length, diameter, p[j, 0], p[j, 1], out[j])


@jit
def penetration_at(d, t, x, y, z):
    """Gust time ``tau`` (s) and lateral air-mass position ``eta`` (m, right of the flight
    path) of the point ``(x, y, z)`` (NED, m) at time ``t`` in a frozen field anchored by
    the record ``d`` (its ``t0``, ``origin_e``, ``wind_e``, ``axis_e``, ``airspeed``,
    ``lateral_e``: :class:`GustAnchor`): the field drifts with the steady wind, and the
    point meets its part ``tau = t0 + (r . axis) / V`` of it."""
    dt = t - d.t0
    rx = x - d.origin_e[0] - d.wind_e[0] * dt
    ry = y - d.origin_e[1] - d.wind_e[1] * dt
    rz = z - d.origin_e[2] - d.wind_e[2] * dt
    tau = d.t0 + (rx * d.axis_e[0] + ry * d.axis_e[1] + rz * d.axis_e[2]) / d.airspeed
    eta = rx * d.lateral_e[0] + ry * d.lateral_e[1] + rz * d.lateral_e[2]
    return tau, eta


@jit
def one_minus_cosine_gust_at(d, tau, out):
    """A one-minus-cosine gust's air velocity (NED, m/s) at gust time ``tau`` into ``out``
    (3,): the profile along ``direction_e``. ``d`` its record."""
    mag = one_minus_cosine_at(tau, d.peak, d.duration, d.start)
    out[0] = mag * d.direction_e[0]
    out[1] = mag * d.direction_e[1]
    out[2] = mag * d.direction_e[2]


#: What a compiled field lookup reports: 0 ok, 1 past the rows generated, 2 before the start.
FIELD_OK, FIELD_BEYOND, FIELD_BEFORE = 0, 1, 2


@jit
def dryden_samples_at(d, xi, out):
    """The generated field at along-path position ``xi`` (m) into ``out`` (n_out,): u, v,
    w [, roll gust], linear interpolation on the grid of the record ``d`` (``grid`` its
    address, ``rows`` x ``n_out``, spacing ``dx`` from ``x0``). Returns (status, the grid
    row asked for): status :data:`FIELD_BEYOND` (clamped to the last rows) or
    :data:`FIELD_BEFORE` (clamped to the first)."""
    nout = int(d.n_out)
    rows = int(d.rows)
    g = f64_at(d.grid, rows * nout)
    s = (xi - d.x0) / d.dx
    status = FIELD_OK
    if s < 0.0:
        status = FIELD_BEFORE
        s = 0.0
    i = int(math.floor(s))
    top = i + 2
    if top > rows:
        status = FIELD_BEYOND
        i = rows - 2
    f = s - i
    r0 = i * nout
    r1 = r0 + nout
    for k in range(nout):
        out[k] = g[r0 + k] * (1.0 - f) + g[r1 + k] * f
    return status, top


@jit
def dryden_at(d, tau, eta, out, tmp):
    """Dryden turbulence's air velocity (NED, m/s) at gust time ``tau`` (s) and lateral
    position ``eta`` (m) into ``out`` (3,): the frozen field at ``xi = V (tau - t0)``, u
    along the flight direction, v lateral, w down plus the roll gust's ``eta`` gradient.
    ``tmp`` (4,) scratch. Returns :func:`dryden_samples_at`'s (status, row)."""
    status, top = dryden_samples_at(d, d.airspeed * (tau - d.t0), tmp)
    gw = tmp[2]
    if int(d.n_out) == 4:
        gw = gw + eta * tmp[3]
    for k in range(3):
        out[k] = tmp[0] * d.forward_e[k] + tmp[1] * d.lateral_e[k]
    out[2] += gw
    return status, top


@jit_batch
def _samples_batch(d, xi, out):
    top = 0
    status = FIELD_OK
    for j in range(xi.shape[0]):
        st, tp = dryden_samples_at(d, xi[j], out[j])
        if st != FIELD_OK and status == FIELD_OK:
            status = st
        top = max(top, tp)
    return status, top


@jit
def wind_shift_at(d, t, out):
    """A wind shift's part of the wind (NED, m/s) at time ``t`` into ``out`` (3,): the
    steady wind ``base_e`` turned about the vertical by ``angle x``, ``x`` the linear ramp
    from 0 at ``start`` to 1 at ``start + duration``, less ``base_e``. ``d`` its record."""
    x = min(max((t - d.start) / d.duration, 0.0), 1.0)
    a = d.angle * x
    c, s = math.cos(a), math.sin(a)
    b0, b1 = d.base_e[0], d.base_e[1]
    out[0] = c * b0 - s * b1 - b0
    out[1] = s * b0 + c * b1 - b1
    out[2] = 0.0


@jit
def disturbance_at(d, tau, eta, out, samp):
    """Disturbance ``d``'s air velocity (NED, m/s) at gust time ``tau`` and lateral
    position ``eta`` into ``out`` (3,). Returns (status, grid row asked for)."""
    kind = int(d.kind)
    if kind == KIND_ONE_MINUS_COSINE:
        one_minus_cosine_gust_at(d, tau, out)
        return FIELD_OK, 0
    if kind == KIND_WIND_SHIFT:
        wind_shift_at(d, tau, out)
        return FIELD_OK, 0
    if kind == KIND_DRYDEN:
        return dryden_at(d, tau, eta, out, samp)
    out[0] = out[1] = out[2] = 0.0
    return FIELD_OK, 0


@jit
def disturbance_points(d, t, pts, groups, g0, npts, c, Rn, out, ref, val, samp):
    """Add disturbance ``d``'s air velocity at time ``t`` to ``out[j]`` for the points
    ``pts[j]`` (NED, m), ``j < npts``, of the groups ``groups[g0 + j]`` it applies to
    (a negative group: every point). ``c`` (3,) and ``Rn`` (3, 3) are the hull c.v. and
    its rotation body -> NED (for the four-point model); ``ref`` (4, 3), ``val`` (3,),
    ``samp`` (4,) scratch. Returns the worst (status, grid row)."""
    status, top = FIELD_OK, 0
    sp = int(d.spatial)
    if sp == 2:
        # four-point: nose, tail, right, left, each at its own penetration time
        L = d.hull_length
        D = d.hull_diameter
        for q in range(4):
            bx = 0.5 * L if q == 0 else (-0.5 * L if q == 1 else 0.0)
            by = 0.5 * D if q == 2 else (-0.5 * D if q == 3 else 0.0)
            tau, eta = penetration_at(d, t, c[0] + (bx * Rn[0, 0] + by * Rn[0, 1]),
                                      c[1] + (bx * Rn[1, 0] + by * Rn[1, 1]),
                                      c[2] + (bx * Rn[2, 0] + by * Rn[2, 1]))
            st, tp = disturbance_at(d, tau, eta, ref[q], samp)
            status = st if status == FIELD_OK else status
            top = max(top, tp)
    for j in range(npts):
        g = groups[g0 + j]
        if g >= 0 and d.groups[int(g)] == 0.0:
            continue
        if sp == 0:
            st, tp = disturbance_at(d, t, 0.0, val, samp)
        elif sp == 1:
            tau, eta = penetration_at(d, t, pts[j, 0], pts[j, 1], pts[j, 2])
            st, tp = disturbance_at(d, tau, eta, val, samp)
        else:
            # the linear field at the body-axis position (pts - c) @ Rn
            dx, dy, dz = pts[j, 0] - c[0], pts[j, 1] - c[1], pts[j, 2] - c[2]
            xb = dx * Rn[0, 0] + dy * Rn[1, 0] + dz * Rn[2, 0]
            yb = dx * Rn[0, 1] + dy * Rn[1, 1] + dz * Rn[2, 1]
            four_point_at(ref, d.hull_length, d.hull_diameter, xb, yb, val)
            st, tp = FIELD_OK, 0
        status = st if status == FIELD_OK else status
        top = max(top, tp)
        out[j, 0] += val[0]
        out[j, 1] += val[1]
        out[j, 2] += val[2]
    return status, top


@jit
def wind_at(w, report, t, pts, groups, g0, npts, c, Rn, out, ref, val, samp):
    """The wind field ``w`` (a :data:`WIND` record) at time ``t``: the steady wind plus
    every disturbance, at the points ``pts[j]`` (NED, m) of groups ``groups[g0 + j]``,
    ``j < npts``, into ``out[j]`` (NED, m/s). ``report[0]`` keeps the first non-zero
    status, ``report[1 + k]`` the highest grid row disturbance ``k`` was asked for."""
    for j in range(npts):
        out[j, 0] = w.steady_e[0]
        out[j, 1] = w.steady_e[1]
        out[j, 2] = w.steady_e[2]
    for k in range(int(w.count)):
        d = w.disturbances[k]
        if d.kind == 0.0:
            continue
        st, top = disturbance_points(d, t, pts, groups, g0, npts, c, Rn, out, ref, val, samp)
        if st != FIELD_OK and report[0] == 0.0:
            report[0] = st
        if top > report[1 + k]:
            report[1 + k] = top


# ---------------------------------------------------------------------------- Python side
def representable(wind) -> str | None:
    """None if the compiled step can evaluate ``wind``; else the name of what it cannot."""
    if len(wind.disturbances) > MAX_DISTURBANCES:
        return f"more than {MAX_DISTURBANCES} wind disturbances"
    for dist in wind.disturbances:
        if not callable(getattr(dist, "pack", None)):
            return f"the wind disturbance {type(dist).__name__}"
    return None


def pack_wind(wind, rec) -> list:
    """Write ``wind`` (a :class:`~hla_mj.atmosphere.wind.WindField` that
    :func:`representable` accepts) into ``rec`` (a :data:`WIND` record); returns the
    arrays the record points to (the caller keeps them alive)."""
    keep = []
    rec.disturbances[:] = np.zeros(MAX_DISTURBANCES, DISTURBANCE)
    rec.steady_e[:] = wind.steady_e
    rec.blows = 0.0 if wind.is_calm else 1.0
    rec.count = len(wind.disturbances)
    for k, dist in enumerate(wind.disturbances):
        if not dist.ready():
            continue                        # kind 0: inactive until attached
        d = rec.disturbances.view(np.recarray)[k]
        dist.pack(d)
        for gi, g in enumerate(GROUPS):
            d.groups[gi] = 1.0 if dist.applies_to is None or g in dist.applies_to else 0.0
        if getattr(dist, "_grid", None) is not None:
            keep.append(dist._grid)             # a turbulence field's grid, which d.grid points to
    return keep


@jit_batch
def _points(d, t, pts, c, Rn, out, ref, val, samp):
    groups = np.full(1, -1.0)
    status, top = FIELD_OK, 0
    for j in range(pts.shape[0]):
        st, tp = disturbance_points(d, t, pts[j:j + 1], groups, 0, 1, c, Rn, out[j:j + 1], ref, val,
                                    samp)
        status = st if status == FIELD_OK else status
        top = max(top, tp)
    return status, top


def disturbance_wind(dist, t: float, points_e, pose=None) -> np.ndarray:
    """Disturbance ``dist``'s air velocity (N, 3) NED m/s at the points (N, 3) NED m and
    time ``t`` (s), by the compiled model. ``pose``: the hull's c.v. (3,) and rotation
    body -> NED (3, 3), for the four-point model. A turbulence field is generated further
    as needed."""
    pts = np.ascontiguousarray(points_e, dtype=float).reshape(-1, 3)
    c, Rn = (np.zeros(3), np.eye(3)) if pose is None else pose
    c = np.ascontiguousarray(c, dtype=float)
    Rn = np.ascontiguousarray(Rn, dtype=float)
    rec = new_record(DISTURBANCE)
    ref, val, samp = np.zeros((4, 3)), np.zeros(3), np.zeros(4)
    while True:
        dist.pack(rec)
        out = np.zeros(pts.shape)
        status, top = _points(rec, float(t), pts, c, Rn, out, ref, val, samp)
        if status == FIELD_BEFORE:
            raise ParameterError(f"turbulence field asked for at time {float(t):.2f} s, before its start "
                                 f"{dist._x0:.1f} m")
        if status != FIELD_BEYOND:
            return out
        dist._extend(top + 1024)
