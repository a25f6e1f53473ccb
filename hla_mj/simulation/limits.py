"""The physical range of a simulation: what counts as divergence.

A run has diverged when its state leaves a stated physical range (speeds,
vertical speed, body rates, attitude, cable tensions), turns non-finite, or
MuJoCo raises a warning of any kind during a step (bad accelerations, which
also reset the state, among them). The bounds are far outside anything this
class of vehicle flies (maximum speed ~150 ft/s, rates of a few deg/s), so a
run that meets them is numerically broken, not merely violent; a user's own,
tighter bounds are the experiment's ``[stop]`` conditions.

:func:`out_of_range` is the one check; :class:`hla_mj.simulation.airship.Airship`
calls it after every physics step (whatever computes the step), and the
experiment runner reports its result with the time, so the kept data stop at
the last sample inside the range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hla_mj.core import units

__all__ = ["FlightLimits", "DEFAULT_LIMITS", "out_of_range", "describe", "new_mujoco_warnings", "compiled_inside",
           "layout"]


@dataclass(frozen=True)
class FlightLimits:
    """Bounds of the physical range (paper units; absolute values).

    Attributes
    ----------
    speed_ft_s : float
        Hull speed over the ground, ft/s (the vehicle's maximum is ~150).
    vertical_speed_ft_s : float
        Hull climb or sink rate, ft/s.
    rate_deg_s : float
        Each hull body rate p, q, r, deg/s.
    roll_deg, pitch_deg : float
        Hull roll and pitch attitude, deg (a capsized hull, or the 3-2-1 angles'
        singularity at 90 deg pitch).
    payload_speed_ft_s : float
        Speed of a free (slung) payload over the ground, ft/s.
    payload_rate_deg_s : float
        Each body rate of a free payload, deg/s (its fastest mode, the pitch
        vibration at ~17 rad/s, reaches it only at ~1.8 rad amplitude).
    cable_tension_weights : float
        Each cable's tension in payload weights (the static share is 1/4).
    """
    speed_ft_s: float = 400.0
    vertical_speed_ft_s: float = 150.0
    rate_deg_s: float = 180.0
    roll_deg: float = 90.0
    pitch_deg: float = 89.0
    payload_speed_ft_s: float = 400.0
    payload_rate_deg_s: float = 1800.0
    cable_tension_weights: float = 10.0


DEFAULT_LIMITS = FlightLimits()


def _free_body(m, d, body: int, dof: int, prefix: str, speed: float, rate: float, out: dict,
               vertical: float | None = None, attitude: tuple | None = None) -> None:
    v = d.qvel[dof:dof + 3]                       # world frame (z up), m/s
    w = d.qvel[dof + 3:dof + 6]                   # body frame, rad/s
    sp = float(np.linalg.norm(v)) / units.FT
    if not sp <= speed:
        out[f"{prefix}speed_ft_s"] = (sp, speed)
    if vertical is not None and not abs(v[2]) / units.FT <= vertical:
        out[f"{prefix}hdot_ft_s"] = (float(v[2] / units.FT), vertical)
    for name, val in zip("pqr", w * np.array([1.0, -1.0, -1.0])):
        r = float(math.degrees(val))
        if not abs(r) <= rate:
            out[f"{prefix}{name}_deg_s"] = (r, rate)
    if attitude is not None:
        qa = int(m.jnt_qposadr[m.body_jntadr[body]])
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, d.qpos[qa + 3:qa + 7])
        phi = math.degrees(math.atan2(R[7], R[8]))
        theta = math.degrees(math.asin(min(1.0, max(-1.0, R[6]))))
        if not abs(phi) <= attitude[0]:
            out[f"{prefix}phi_deg"] = (phi, attitude[0])
        if not abs(theta) <= attitude[1]:
            out[f"{prefix}theta_deg"] = (theta, attitude[1])


def _layout(ship, limits: FlightLimits) -> tuple:
    """Indices and SI bounds of the quick check, computed once a ship and limits."""
    key = (id(ship.model), limits)
    c = getattr(ship, "_limits_layout", None)
    if c is not None and c[0] == key:
        return c[1]
    m = ship.model
    rows = []
    if ship.hull_free:
        rows.append((ship.hull_dof, int(m.jnt_qposadr[m.body_jntadr[ship.hull_id]]),
                     (limits.speed_ft_s * units.FT) ** 2, limits.vertical_speed_ft_s * units.FT,
                     math.radians(limits.rate_deg_s)))
    if ship.payload_free:
        rows.append((ship.payload_dof, -1, (limits.payload_speed_ft_s * units.FT) ** 2, math.inf,
                     math.radians(limits.payload_rate_deg_s)))
    r = np.array(rows, dtype=float).reshape(-1, 5)
    lay = (r[:, 0].astype(np.int64), r[:, 1].astype(np.int64), np.ascontiguousarray(r[:, 2:5]),
           math.sin(math.radians(limits.pitch_deg)), math.cos(math.radians(limits.roll_deg)),
           limits.cable_tension_weights * ship.vehicle.payload.mass * ship.vehicle.g)
    ship._limits_layout = (key, lay)
    return lay


def _inside_py(qpos, qvel, tension, dofs, qadrs, bounds, s_pitch, c_roll, t_max):   # pragma: no cover
    """Compiled quick test: every bound holds (NaN fails every comparison)."""
    for i in range(qvel.size):
        if not np.isfinite(qvel[i]):
            return False
    for i in range(qpos.size):
        if not np.isfinite(qpos[i]):
            return False
    for b in range(dofs.size):
        a = dofs[b]
        vx, vy, vz = qvel[a], qvel[a + 1], qvel[a + 2]
        if not (vx * vx + vy * vy + vz * vz <= bounds[b, 0] and abs(vz) <= bounds[b, 1]):
            return False
        for j in range(3):
            if not abs(qvel[a + 3 + j]) <= bounds[b, 2]:
                return False
        qa = qadrs[b]
        if qa >= 0:
            w, x, y, z = qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]
            n2 = w * w + x * x + y * y + z * z
            r20 = 2.0 * (x * z - w * y) / n2            # sin(theta) (z-up world, FLU body)
            r22 = 1.0 - 2.0 * (x * x + y * y) / n2      # cos(phi) cos(theta)
            if not (abs(r20) <= s_pitch and r22 >= c_roll * np.sqrt(max(0.0, 1.0 - r20 * r20)) - 1e-12):
                return False
    for i in range(tension.size):
        if not abs(tension[i]) <= t_max:
            return False
    return True


_NO_TENSION = np.zeros(0)


_COMPILED: list = []


def compiled_inside():
    """:func:`_inside_py` compiled by numba (cached per machine) at the first use: a process
    that never steps (``hla-mj trim``, ``info``) does not import numba. The one range test,
    called per step by :meth:`Airship.step` and by the compiled run loop
    (:mod:`hla_mj.experiments.run_loop`)."""
    if not _COMPILED:
        from numba import njit
        _COMPILED.append(njit(cache=True)(_inside_py))
    return _COMPILED[0]


def layout(ship, limits: FlightLimits = DEFAULT_LIMITS) -> tuple:
    """The arguments of the compiled range test after ``qpos, qvel, tension`` (indices and
    SI bounds for ``ship`` and ``limits``)."""
    return _layout(ship, limits)


def _inside(ship, limits: FlightLimits) -> bool:
    """The quick test, about a microsecond a step; the detailed report only when it fails."""
    dofs, qadrs, bounds, s_pitch, c_roll, t_max = _layout(ship, limits)
    T = ship.loads.cable_tension if (ship.payload_free and ship.loads is not None) else None
    T = _NO_TENSION if T is None else np.asarray(T, dtype=float)
    return bool(compiled_inside()(ship.data.qpos, ship.data.qvel, T, dofs, qadrs, bounds, s_pitch, c_roll, t_max))


def out_of_range(ship, limits: FlightLimits = DEFAULT_LIMITS) -> dict[str, tuple[float, float]]:
    """The variables of ``ship``'s current state outside ``limits``.

    Returns
    -------
    dict
        ``{name_with_unit: (value, bound)}`` (empty when inside the range);
        ``qpos``/``qvel`` count their non-finite entries.
    """
    if _inside(ship, limits):
        return {}
    m, d = ship.model, ship.data
    out: dict[str, tuple[float, float]] = {}
    for name in ("qpos", "qvel"):
        a = getattr(d, name)
        nbad = int(a.size - np.count_nonzero(np.isfinite(a)))
        if nbad:
            out[f"{name}_non_finite"] = (float(nbad), 0.0)
    if ship.hull_free:
        _free_body(m, d, ship.hull_id, ship.hull_dof, "", limits.speed_ft_s, limits.rate_deg_s, out,
                   vertical=limits.vertical_speed_ft_s, attitude=(limits.roll_deg, limits.pitch_deg))
    if ship.payload_free:
        _free_body(m, d, ship.payload_id, ship.payload_dof, "payload_", limits.payload_speed_ft_s,
                   limits.payload_rate_deg_s, out)
        T = ship.loads.cable_tension if ship.loads is not None else None
        if T is not None:
            w = ship.vehicle.payload.mass * ship.vehicle.g
            for i, t in enumerate(np.asarray(T, dtype=float)):
                if not abs(t) <= limits.cable_tension_weights * w:
                    name = ship.vehicle.payload.sling.names[i]
                    out[f"cable_{name}_tension_lb"] = (float(t / units.LBF),
                                                       limits.cable_tension_weights * w / units.LBF)
    return out


def describe(bad: dict[str, tuple[float, float]]) -> str:
    """``"w_ft_s = 312 (|bound| 150), ..."`` for a message."""
    return ", ".join(f"{k} = {v:.4g} (limit |{b:g}|)" if not k.endswith("non_finite") else
                     f"{int(v)} non-finite {k.split('_')[0]} entries" for k, (v, b) in bad.items())


def new_mujoco_warnings(d, before: np.ndarray) -> list[str]:
    """Names of the MuJoCo warnings whose counts grew since ``before``
    (``d.warning.number`` copied before the step)."""
    now = d.warning.number
    out = []
    for i in np.flatnonzero(now != before):
        try:
            out.append(mujoco.mjtWarning(int(i)).name)
        except ValueError:  # pragma: no cover
            out.append(str(int(i)))
    return out
