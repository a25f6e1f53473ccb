"""The experiment's run loop at compiled speed: many physics steps per Python call.

:func:`hla_mj.experiments.runner.run_experiment` hands the stepping of a run to
:class:`CompiledLoop` when the vehicle's forces are the compiled kernel's (MuJoCo's
control callback in native code). One call of :func:`_run_block` (numba) then runs,
without Python between the steps:

* the experiment's inputs (the ``ctrl`` schedule, one row a step), the flight control
  system (:func:`hla_mj.control.fcs._update_py`, the FCS itself, compiled) at its
  sample instants with its reference schedules, and ``mj_step`` itself (MuJoCo's C
  function by symbol, :mod:`hla_mj.simulation.stepping`);
* after each step: MuJoCo's warnings and the time going back (divergence), the
  physical range (:func:`hla_mj.simulation.limits._inside_py`, the one range test), the
  control limits' counters, the sling going taut or slack, the turbulence field's
  rows generated ahead;
* at each recorded sample: ``mj_forward`` (the loads of the sampled state, as the
  recorder has always taken them), every recorded channel computed from that
  evaluation's outputs (the kernel's ``mjData.userdata``, the state, the wind by the
  step's own :func:`~hla_mj.atmosphere.field.wind_at`) by
  :func:`_sources`, and the stop conditions;
* after each step, moored: the mast load (the coupling's constraint rows, ``efc_force``,
  read through the ``mjData`` struct: :func:`~hla_mj.simulation.constraint_loads.mast_load`, :meth:`Airship.mast_force` row for
  row), its peak, and the weak link's release (``mjData.eq_active`` off, the forces again);
  near the ground: the ground's force on the container (``qfrc_constraint`` on its vertical
  dof, where only its ground contacts act: :func:`_ground_only`) and the lift-off and
  touch-down it shows (:meth:`EventRunner.after_step`'s rules);
* the flight control system's hook-load feed-forward (the sling's pull on the hull through
  the tendon Jacobian, :meth:`Airship.hook_load`).

It returns to Python only for what needs Python: a commanded event's time, a user's
Python controller at its own sample instants (``CONTROL``: the steps between run
compiled), a channel only Python computes (a user's controller's own channels: then
after each sample), a condition event, a divergence or stop (reported by Python in the
words of the Python loop), the turbulence field to be extended, and a full buffer of
rows (every 256 samples: progress and streaming).

Runs that need Python between the steps (a video, a user's Python controller with
reference schedules, the reference force path) keep the step-at-a-time loop of the
runner; both give the same channels (tested to 1e-9).

Numba keys the cache of :func:`_run_block` on this file alone, not on the compiled
functions it calls from :mod:`hla_mj.control.fcs`, :mod:`hla_mj.simulation.limits` and
:mod:`hla_mj.atmosphere.field` (hla_mj's cache locator also keys it on the physics
sources, :mod:`hla_mj.core.compiled`): a change in fcs or limits must come with a change here
(:data:`_CALLEES_VERSION`).
"""
from __future__ import annotations

import math
import time

import mujoco
import numpy as np
from numba import njit

from hla_mj.atmosphere.field import MAX_DISTURBANCES, wind_at  # the step's own wind (see _wind_ned)
from hla_mj.control.fcs import _I as _FCS_SLOTS
from hla_mj.control.fcs import _compiled as _fcs_compiled
from hla_mj.core import units
from hla_mj.simulation import kernel_layout as _kl
from hla_mj.simulation.constraint_loads import add_to_station_loads, mast_load
from hla_mj.simulation.limits import compiled_inside, layout
from hla_mj.simulation.stepping import (
    as_voidptr,
    mj_forward_c,
    mj_kinematics_c,
    mj_step_c,
    monotonic_s,
    time_view,
)

__all__ = ["CompiledLoop", "eligible", "COMPILED_SOURCES"]

#: Bumped with a change of a compiled callee (see the module notes).
_CALLEES_VERSION = 7

_fcs_measure, _fcs_update = _fcs_compiled()
# the FCS internals' slots of its commands and of the hook-load feed-forward (control.fcs)
_FCS_CMD, _FCS_FF = _FCS_SLOTS["command"][0], _FCS_SLOTS["load_feedforward"][0]
_inside = compiled_inside()

#: Catalogue sources computed by :func:`_sources` (the others are Python's).
COMPILED_SOURCES = ("flight_state", "nav", "ctrl", "controls", "clipped", "point_air", "point_force",
                    "point_moment", "point_wind", "rotor", "prop", "power", "totals", "accel", "cables",
                    "payload_loads", "payload_state", "sling_state", "mj", "controller", "point_aero",
                    "load_power", "cable_geometry", "rotor_hub", "prop_hub", "hull_stations", "hull_strips",
                    "energy_state", "mooring", "work")
# ids of the computed blocks in the offsets array
(S_FLIGHT, S_NAV, S_CTRL, S_AIR, S_WIND, S_POWER, S_TOTALS, S_ACCEL, S_CABLE_LEN, S_PAYLOAD, S_MJ,
 S_SLING, S_AERO, S_LPOWER, S_CABGEO, S_MOOR, S_WORK, S_N) = range(18)

# slots of MA, the mast's and the ground's constants and state: the mast watched (moored: its
# peak load), the weak link on, the coupling's equality id, its break load (N), the peak load (N)
# and its time, broken in this call (1/0), the break's time and load; the payload's ground
# contact watched (lift-off / touch-down), the container's vertical dof, its weight (N), the
# lift-off debounce (s), on the ground, rested, left at (nan: not), the ground's force on the
# container available (ground contact on)
(M_ON, M_WATCH, M_EQ, M_BREAK, M_PEAK, M_TPEAK, M_BROKE, M_TBREAK, M_LBREAK, G_WATCH, G_DOF, G_WEIGHT,
 G_DEBOUNCE, G_ON, G_RESTED, G_TOFF, G_FORCE_ON, MA_SIZE) = range(18)
# codes of the detected events in ev[:, 1]
EV_SLACK, EV_TAUT, EV_LIFTOFF, EV_TOUCHDOWN = range(4)
_EV_NAMES = ("sling_slack", "sling_taut", "liftoff", "touchdown")

# slots of the per-ship constants P
P_HULL_ID, P_HULL_FREE, P_HULL_DOF, P_PAY_ID, P_PAY_DOF, P_PAY_FREE, P_NPTS, P_NCAB = range(8)
P_CG, P_R_FIXED, P_R_FLU, P_PTS_B, P_CAB_ID, P_CAB_REST, P_PAY_HALF, P_HOOK = 8, 11, 20, 56, 92, 96, 100, 103
P_ROTORS, P_NQ, P_NV, P_WIND_ON, P_SLING, P_RHO, P_HSITE, P_PSITE, P_SIZE = 106, 107, 108, 109, 110, 111, 112, 116, 120

# slots of UI, the kernel outputs' positions in mjData.userdata (doubles): of each
# component point's air velocity, force and moment, the limit flags, the cable tensions, the
# buoyancy, the wind status and the turbulence rows asked for; then rotor 1..4's and
# propeller 1..4's power; then each component's load power and work (hla_mj.simulation.work)
UI_VREL, UI_FORCE, UI_MOMENT, UI_CLIPPED, UI_CABLE, UI_BUOY, UI_STATUS, UI_GRID, UI_POWER = range(9)
UI_LPOWER, UI_WORK = UI_POWER + 8, UI_POWER + 9
UI_SIZE = UI_WORK + 1


# ---------------------------------------------------------------------------- the kernel's layout
# The one place that knows where the kernel writes its outputs and keeps its wind.
def _output_index() -> dict:
    """First double of each kernel output in ``mjData.userdata``."""
    return {"vrel": _kl.U_VREL, "force": _kl.U_FORCE, "moment": _kl.U_MOMENT, "controls": _kl.U_CONTROLS,
            "clipped": _kl.U_CLIPPED, "cable": _kl.U_CABLE_T, "payload_force": _kl.U_PAY_F,
            "payload_moment": _kl.U_PAY_M, "buoyancy": _kl.U_BUOY, "status": _kl.U_STATUS,
            "grid": _kl.U_GRID_TOP}


def _unit_index(kind: str, field: str, i: int) -> int:
    """The double of rotor/propeller ``i``'s output ``field`` (a RotorLoads / PropellerLoads
    name), derived from the outputs' record (:func:`hla_mj.simulation.kernel_layout.userdata_index`)."""
    return _kl.userdata_index("rotor" if kind == "rotor" else "propeller", i, field)


def _grid_rows(nat, k: int) -> float:
    """Rows of disturbance ``k``'s turbulence field the kernel has now."""
    return float(nat.block.wind.disturbances[k]["rows"])


# exit codes of _run_block
DONE, SAMPLE, DIVERGED, OUT_OF_RANGE, STOPPED, GRID, STATUS, EVENT_TIME, FULL, CONTROL = range(10)

_FT = 1.0 / units.FT
_DEG = 1.0 / units.DEG


@njit(cache=True, error_model="numpy")
def _hull_frame(P, xmat, qvel, R):
    """The hull's rotation (row-major, FLU -> world) into R; returns (v_o, w) (world, body FLU)."""
    if P[P_HULL_FREE] != 0.0:
        h = int(P[P_HULL_ID])
        a = int(P[P_HULL_DOF])
        for k in range(9):
            R[k] = xmat[9 * h + k]
        return qvel[a], qvel[a + 1], qvel[a + 2], qvel[a + 3], qvel[a + 4], qvel[a + 5]
    for k in range(9):
        R[k] = P[P_R_FIXED + k]
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def _wind_ned(B, U, t, pts, groups, g0, n, xpos, h, R, out, tmp, Rn):
    """The wind field at ``n`` points (NED, m) -> out (NED, m/s): the step's own
    :func:`hla_mj.atmosphere.field.wind_at` on the block's wind record, its report in the
    outputs (status, then the turbulence rows asked for)."""
    hx, hy, hz = xpos[3 * h], xpos[3 * h + 1], xpos[3 * h + 2]
    Rn2 = np.empty((3, 3))
    for i in range(3):
        fi = 1.0 if i == 0 else -1.0
        for j in range(3):
            fj = 1.0 if j == 0 else -1.0
            Rn[3 * i + j] = R[3 * j + i] * fj * fi
            Rn2[i, j] = Rn[3 * i + j]
    P2 = np.empty((n, 3))
    O2 = np.empty((n, 3))
    for i in range(n):
        for k in range(3):
            P2[i, k] = pts[3 * i + k]
    c = np.array([hx, -hy, -hz])
    wind_at(B.wind, U[_kl.U_STATUS:_kl.U_STATUS + 1 + MAX_DISTURBANCES], t, P2, groups, g0, n, c, Rn2,
            O2, np.empty((4, 3)), np.empty(3), np.empty(4))
    for i in range(n):
        for k in range(3):
            out[3 * i + k] = O2[i, k]


@njit(cache=True, error_model="numpy")
def _sources(src, off, gdst, gsrc, P, UI, B, U, t, qpos, qvel, qacc, xpos, xmat, ctrl, ten_len, ctl_vec,
             ctl_ref, W, ten_vel, site_xpos, dp, MA, eqa, qfrc_c, CL):
    """Every compiled source of one sample into ``src`` (SI, or the flight state's paper
    units as :meth:`Airship.flight_state` gives them), from the last evaluation's outputs
    ``U`` and the state. ``off[id]`` is where block ``id`` starts (-1: not wanted);
    ``gdst/gsrc`` gather single values (``gsrc`` >= 0: ``U[gsrc]``; <= -2: slot ``-2 - gsrc`` of
    the controller's internals ``ctl_vec`` followed by its references ``ctl_ref``; -1: zero).
    ``W`` is scratch (>= 200)."""
    ni = ctl_vec.size
    for i in range(gdst.size):
        g = gsrc[i]
        if g >= 0:
            src[gdst[i]] = U[g]
        elif g == -1:
            src[gdst[i]] = 0.0
        else:
            j = -2 - g
            src[gdst[i]] = ctl_vec[j] if j < ni else ctl_ref[j - ni]
    R = W[0:9]
    vo0, vo1, vo2, w0, w1, w2 = _hull_frame(P, xmat, qvel, R)
    h = int(P[P_HULL_ID])
    cg0, cg1, cg2 = P[P_CG], P[P_CG + 1], P[P_CG + 2]
    wind_on = P[P_WIND_ON] != 0.0
    tmp = W[9:24]
    Rn = W[24:33]
    pts = W[33:69]
    wnd = W[69:105]
    o = off[S_FLIGHT]
    if o >= 0:
        # Airship.flight_state, term by term
        c0 = w1 * cg2 - w2 * cg1
        c1 = w2 * cg0 - w0 * cg2
        c2 = w0 * cg1 - w1 * cg0
        v0 = (vo0 * R[0] + vo1 * R[3] + vo2 * R[6]) + c0
        v1 = -((vo0 * R[1] + vo1 * R[4] + vo2 * R[7]) + c1)
        v2 = -((vo0 * R[2] + vo1 * R[5] + vo2 * R[8]) + c2)
        x0 = xpos[3 * h] + (R[0] * cg0 + R[1] * cg1 + R[2] * cg2)
        x1 = xpos[3 * h + 1] + (R[3] * cg0 + R[4] * cg1 + R[5] * cg2)
        x2 = xpos[3 * h + 2] + (R[6] * cg0 + R[7] * cg1 + R[8] * cg2)
        a0 = v0
        a1 = v1
        a2 = v2
        if wind_on:
            pts[0], pts[1], pts[2] = x0, -x1, -x2
            _wind_ned(B, U, t, pts, B.point_group, 0, 1, xpos, h, R, wnd, tmp, Rn)
            e0, e1, e2 = wnd[0], -wnd[1], -wnd[2]
            a0 -= e0 * R[0] + e1 * R[3] + e2 * R[6]
            a1 -= -(e0 * R[1] + e1 * R[4] + e2 * R[7])
            a2 -= -(e0 * R[2] + e1 * R[5] + e2 * R[8])
        f0, f1, f2 = v0, -v1, -v2
        vn2 = -(R[6] * f0 + R[7] * f1 + R[8] * f2)
        src[o] = t
        src[o + 1] = v0 * _FT
        src[o + 2] = v1 * _FT
        src[o + 3] = v2 * _FT
        src[o + 4] = w0 * _DEG
        src[o + 5] = -w1 * _DEG
        src[o + 6] = -w2 * _DEG
        # euler_from_R(S R S)
        s20 = -R[6]
        src[o + 7] = np.arctan2(R[7], R[8]) * _DEG
        src[o + 8] = -np.arcsin(min(max(s20, -1.0), 1.0)) * _DEG
        src[o + 9] = np.arctan2(-R[3], R[0]) * _DEG
        src[o + 10] = x2 * _FT
        src[o + 11] = -vn2 * _FT
        src[o + 12] = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2) * _FT
        src[o + 13] = math.degrees(math.atan2(a2, a0)) if (a0 != 0.0 or a2 != 0.0) else 0.0
        src[o + 14] = math.degrees(math.atan2(a1, a0)) if (a0 != 0.0 or a1 != 0.0) else 0.0
    o = off[S_NAV]
    if o >= 0:
        c0 = w1 * cg2 - w2 * cg1
        c1 = w2 * cg0 - w0 * cg2
        c2 = w0 * cg1 - w1 * cg0
        src[o] = xpos[3 * h] + (R[0] * cg0 + R[1] * cg1 + R[2] * cg2)
        src[o + 1] = -(xpos[3 * h + 1] + (R[3] * cg0 + R[4] * cg1 + R[5] * cg2))
        src[o + 2] = -(xpos[3 * h + 2] + (R[6] * cg0 + R[7] * cg1 + R[8] * cg2))
        src[o + 3] = vo0 + (R[0] * c0 + R[1] * c1 + R[2] * c2)
        src[o + 4] = -(vo1 + (R[3] * c0 + R[4] * c1 + R[5] * c2))
        src[o + 5] = -(vo2 + (R[6] * c0 + R[7] * c1 + R[8] * c2))
        src[o + 6] = math.hypot(src[o + 3], src[o + 4])
    o = off[S_CTRL]
    if o >= 0:
        # the ctrl channels only: the state actuators after them (drive train, flapping) have
        # a ctrl entry each but no channel
        for i in range(min(ctrl.shape[0], _kl.N_CTRL)):
            src[o + i] = ctrl[i]
    npt = int(P[P_NPTS])
    o = off[S_AIR]
    if o >= 0:
        for i in range(npt):
            x, y, z = U[UI[UI_VREL] + 3 * i], U[UI[UI_VREL] + 3 * i + 1], U[UI[UI_VREL] + 3 * i + 2]
            src[o + 3 * i] = x
            src[o + 3 * i + 1] = y
            src[o + 3 * i + 2] = z
            src[o + 3 * npt + i] = math.sqrt(x * x + y * y + z * z)
            src[o + 4 * npt + i] = np.arctan2(z, x)
            src[o + 5 * npt + i] = np.arctan2(y, x)
    o = off[S_WIND]
    if o >= 0:
        if not wind_on:
            for i in range(3 * npt):
                src[o + i] = 0.0
        else:
            for i in range(npt):
                rx, ry, rz = P[P_R_FLU + 3 * i], P[P_R_FLU + 3 * i + 1], P[P_R_FLU + 3 * i + 2]
                pts[3 * i] = xpos[3 * h] + (rx * R[0] + ry * R[1] + rz * R[2])
                pts[3 * i + 1] = -(xpos[3 * h + 1] + (rx * R[3] + ry * R[4] + rz * R[5]))
                pts[3 * i + 2] = -(xpos[3 * h + 2] + (rx * R[6] + ry * R[7] + rz * R[8]))
            _wind_ned(B, U, t, pts, B.point_group, 0, npt, xpos, h, R, wnd, tmp, Rn)
            for i in range(3 * npt):
                src[o + i] = wnd[i]
    o = off[S_POWER]
    if o >= 0:
        tot = 0.0
        for i in range(4):
            pw = (U[UI[UI_POWER + i]] + U[UI[UI_POWER + 4 + i]]) if P[P_ROTORS] != 0.0 else 0.0
            src[o + i] = pw
            tot += pw
        src[o + 4] = tot
    o = off[S_TOTALS]
    if o >= 0:
        F0 = F1 = F2 = M0 = M1 = M2 = 0.0
        for i in range(npt):
            f0 = UI[UI_FORCE] + 3 * i
            m0 = UI[UI_MOMENT] + 3 * i
            fx, fy, fz = U[f0], U[f0 + 1], U[f0 + 2]
            px, py, pz = P[P_PTS_B + 3 * i], P[P_PTS_B + 3 * i + 1], P[P_PTS_B + 3 * i + 2]
            F0 += fx
            F1 += fy
            F2 += fz
            M0 += (py * fz - pz * fy) + U[m0]
            M1 += (pz * fx - px * fz) + U[m0 + 1]
            M2 += (px * fy - py * fx) + U[m0 + 2]
        src[o], src[o + 1], src[o + 2] = F0, F1, F2
        src[o + 3], src[o + 4], src[o + 5] = M0, M1, M2
        src[o + 6] = U[UI[UI_BUOY]]
    o = off[S_ACCEL]
    if o >= 0:
        a = int(P[P_HULL_DOF])
        q0, q1, q2 = qacc[a], qacc[a + 1], qacc[a + 2]
        src[o] = q0 * R[0] + q1 * R[3] + q2 * R[6]
        src[o + 1] = -(q0 * R[1] + q1 * R[4] + q2 * R[7])
        src[o + 2] = -(q0 * R[2] + q1 * R[5] + q2 * R[8])
        src[o + 3] = qacc[a + 3]
        src[o + 4] = -qacc[a + 4]
        src[o + 5] = -qacc[a + 5]
    nc = int(P[P_NCAB])
    o = off[S_CABLE_LEN]
    if o >= 0:
        for i in range(nc):
            L = ten_len[int(P[P_CAB_ID + i])]
            src[o + i] = L
            src[o + nc + i] = L - P[P_CAB_REST + i]
    o = off[S_PAYLOAD]
    if o >= 0:
        p = int(P[P_PAY_ID])
        b = int(P[P_PAY_DOF])
        Rp = W[105:114]
        for k in range(9):
            Rp[k] = xmat[9 * p + k]
        vx, vy, vz = qvel[b], qvel[b + 1], qvel[b + 2]
        src[o] = vx * Rp[0] + vy * Rp[3] + vz * Rp[6]
        src[o + 1] = -(vx * Rp[1] + vy * Rp[4] + vz * Rp[7])
        src[o + 2] = -(vx * Rp[2] + vy * Rp[5] + vz * Rp[8])
        src[o + 3] = qvel[b + 3]
        src[o + 4] = -qvel[b + 4]
        src[o + 5] = -qvel[b + 5]
        src[o + 6] = np.arctan2(Rp[7], Rp[8])
        src[o + 7] = -np.arcsin(min(max(-Rp[6], -1.0), 1.0))
        src[o + 8] = np.arctan2(-Rp[3], Rp[0])
        dx = xpos[3 * p] - xpos[3 * h]
        dy = xpos[3 * p + 1] - xpos[3 * h + 1]
        dz = xpos[3 * p + 2] - xpos[3 * h + 2]
        src[o + 9] = dx * R[0] + dy * R[3] + dz * R[6]
        src[o + 10] = -(dx * R[1] + dy * R[4] + dz * R[7])
        src[o + 11] = -(dx * R[2] + dy * R[5] + dz * R[8])
        zc = xpos[3 * p + 2]
        src[o + 12] = zc
        lo = math.inf
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                for sz in (-1.0, 1.0):
                    z = zc + (sx * P[P_PAY_HALF] * Rp[6] + sy * P[P_PAY_HALF + 1] * Rp[7]
                              + sz * P[P_PAY_HALF + 2] * Rp[8])
                    lo = min(lo, z)
        src[o + 13] = lo
        hk0 = xpos[3 * h] + (R[0] * P[P_HOOK] + R[1] * P[P_HOOK + 1] + R[2] * P[P_HOOK + 2])
        hk1 = xpos[3 * h + 1] + (R[3] * P[P_HOOK] + R[4] * P[P_HOOK + 1] + R[5] * P[P_HOOK + 2])
        src[o + 14] = math.hypot(hk0 - xpos[3 * p], hk1 - xpos[3 * p + 1])
    o = off[S_AERO]
    if o >= 0:
        rho = P[P_RHO]
        for i in range(npt):
            vx, vy, vz = U[UI[UI_VREL] + 3 * i], U[UI[UI_VREL] + 3 * i + 1], U[UI[UI_VREL] + 3 * i + 2]
            f0 = UI[UI_FORCE] + 3 * i
            fx, fy, fz = U[f0], U[f0 + 1], U[f0 + 2]
            V = math.sqrt(vx * vx + vy * vy + vz * vz)
            src[o + i] = 0.5 * rho * V * V
            if V <= 0.0:
                src[o + npt + i] = 0.0
                src[o + 2 * npt + i] = 0.0
                src[o + 3 * npt + i] = -fz
                continue
            x0, x1, x2 = vx / V, vy / V, vz / V
            a = math.atan2(vz, vx)
            z0, z2 = -math.sin(a), math.cos(a)
            y0, y1, y2 = -z2 * x1, z2 * x0 - z0 * x2, z0 * x1       # z_w x x_w (z_w[1] = 0)
            src[o + npt + i] = -(fx * x0 + fy * x1 + fz * x2)
            src[o + 2 * npt + i] = fx * y0 + fy * y1 + fz * y2
            src[o + 3 * npt + i] = -(fx * z0 + fz * z2)
    o = off[S_LPOWER]
    if o >= 0:
        # the evaluation's own (hla_mj.simulation.work.component_powers), and their sum
        tot = 0.0
        for i in range(npt):
            pw = U[UI[UI_LPOWER] + i]
            src[o + i] = pw
            tot += pw
        src[o + npt] = tot
    o = off[S_WORK]
    if o >= 0:
        # the step's integrals (hla_mj.simulation.work.integrate_work): the points', then a
        # slung container's and the sling's (slots W_PAYLOAD, W_SLING), and their sum
        tot = 0.0
        for i in range(npt):
            src[o + i] = U[UI[UI_WORK] + i]
            tot += src[o + i]
        n = npt
        if P[P_PAY_FREE] != 0.0:
            for j in (_kl.W_PAYLOAD, _kl.W_SLING):
                src[o + n] = U[UI[UI_WORK] + j]
                tot += src[o + n]
                n += 1
        src[o + n] = tot
    o = off[S_CABGEO]
    if o >= 0:
        for i in range(nc):
            src[o + i] = ten_vel[int(P[P_CAB_ID + i])]
            hs, ps = int(P[P_HSITE + i]), int(P[P_PSITE + i])
            d0 = site_xpos[3 * ps] - site_xpos[3 * hs]
            d1 = -(site_xpos[3 * ps + 1] - site_xpos[3 * hs + 1])
            d2 = -(site_xpos[3 * ps + 2] - site_xpos[3 * hs + 2])
            n = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            src[o + nc + 3 * i] = d0 / n
            src[o + nc + 3 * i + 1] = d1 / n
            src[o + nc + 3 * i + 2] = d2 / n
    o = off[S_SLING]
    if o >= 0:
        # attached, taut (a cable carries load), the ground's force on the container: the
        # constraint force on its vertical dof, which only its ground contacts act on (checked
        # at set-up, CompiledLoop._ground_only); world z is the ground plane's normal
        att = P[P_SLING]
        taut = 0.0
        for i in range(nc):
            if U[UI[UI_CABLE] + i] > 0.0:
                taut = 1.0
        src[o] = att
        src[o + 1] = taut * att
        src[o + 2] = qfrc_c[int(MA[G_DOF])] if MA[G_FORCE_ON] != 0.0 else 0.0
    o = off[S_MOOR]
    if o >= 0:
        # the ship's force on the masthead, NED, its magnitude, the coupling on
        F = W[114:117]
        mast_load(dp, CL, eqa, F)
        src[o], src[o + 1], src[o + 2] = F[0], -F[1], -F[2]
        src[o + 3] = math.sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
        src[o + 4] = 1.0 if eqa[int(MA[M_EQ])] != 0 else 0.0
    o = off[S_MJ]
    if o >= 0:
        nq, nv = int(P[P_NQ]), int(P[P_NV])
        for i in range(nq):
            src[o + i] = qpos[i]
        for i in range(nv):
            src[o + nq + i] = qvel[i]
            src[o + nq + nv + i] = qacc[i]


@njit(cache=True, error_model="numpy")
def _ref_schedules(t, rs, rcols, ref, ref0):
    """The reference schedules at time t (EventRunner.before_step): per variable the sum
    of its steps and ramps, added to the trim reference. ``rs`` rows: column, type
    (0 step, 1 ramp), start, change, duration."""
    for c in range(rcols.size):
        col = rcols[c]
        acc = 0.0
        for i in range(rs.shape[0]):
            if int(rs[i, 0]) != col:
                continue
            s = t - rs[i, 2]
            if s < 0.0:
                v = 0.0
            elif rs[i, 1] == 0.0 or rs[i, 4] <= 0.0:
                v = rs[i, 3]
            else:
                v = rs[i, 3] * min(s / rs[i, 4], 1.0)
            acc += v
        ref[col] = acc + ref0[col]


@njit(cache=True, error_model="numpy")
def _run_block(mp, dp, K, k_end, sched, pilot_tab, fc, fargs, rs, rcols, tv, qpos, qvel, qacc, xpos,
               xmat, ctrl, ten_len, U, warn, lay, clip, rows, nrow, cidx, cscale, stops, row0,
               off, gdst, gsrc, P, UI, B, src, W, ev, grid, ten_vel, site_xpos, ts, MA, eqa, qfrc_c, ten_J, CL,
               on_hull, outs):
    """Step from ``K[0]`` up to ``k_end``; returns an exit code (``DONE`` ...).

    ``K``: [0] the next step, [1] its decimation, [2] the FCS on (1/0), [3] its steps per
    sample, [4] return after each sample (1/0), [5] the sling attached, [6] the sling taut
    now, [7] the stop condition hit, [8] the turbulence index to extend, [9] a sample needs
    ``mj_forward`` (else ``mj_kinematics``, as the recorder; 2: with the hull's station loads
    on, ``B.hull_stations.on``), [10] the step of the first
    row of ``sched`` and ``pilot_tab`` (a block of the schedule: ``k_end`` stays within it). ``W[199]`` receives the time
    before the last step, ``W[198]`` adds the time spent recording (s: each sample's evaluation,
    channels and row; ``ts`` the clock's scratch). ``fc``: [0] the FCS's
    next sample time, [1] its sample time, [2] the next commanded event's time, [3] the FCS's
    hook-load feed-forward on (1/0), [4] the hook load at trim (N), [5] its heave force
    derivative (N/rad); ``ten_J`` is ``mjData.ten_J`` (dense, flat).
    ``rows[nrow[0]:]`` receive samples up to ``rows.shape[0]``.
    ``K[2] == 2``: a Python controller, called (exit ``CONTROL``) before each step ``k`` with
    ``k % K[3] == 0`` not yet done (``K[11]``: the last step it was called for); its commands are
    ``ctrl[0:6]``, held. ``MA`` (``M_*``, ``G_*``): the mast's weak link and peak load and the
    payload's ground contact (lift-off, touch-down) after each step, as ``Airship.step``,
    ``_MooringWatch`` and ``EventRunner.after_step`` do; ``eqa`` is ``mjData.eq_active``,
    ``qfrc_c`` ``mjData.qfrc_constraint``.
    """
    dofs, qadrs, bounds, s_pitch, c_roll, t_max = lay
    nw = warn.size
    wbefore = np.empty(nw, dtype=np.int64)
    nc = int(P[P_NCAB])
    T = U[UI[UI_CABLE]:UI[UI_CABLE] + nc]
    dec = K[1]
    ctl_on = K[2] == 1
    ctl_py = K[2] == 2
    eq = int(MA[M_EQ])
    F = np.empty(3)
    n_ctl = K[3]
    k_off = K[10]                   # the step of sched's first row (a block of the schedule)
    ntb = grid.shape[0]
    mp_ = as_voidptr(mp)
    dp_ = as_voidptr(dp)
    while K[0] < k_end:
        k = K[0]
        t = tv[0]
        if t + 1e-9 >= fc[2]:
            return EVENT_TIME
        W[199] = t
        if ctl_on:
            if rcols.size:
                _ref_schedules(t, rs, rcols, fargs[5], fargs[6])
            for i in range(6, ctrl.shape[0]):
                ctrl[i] = sched[k - k_off, i]
            if k % n_ctl == 0:
                if t + 1e-9 >= fc[0]:
                    pil = fargs[13]
                    for i in range(6):
                        pil[i] = pilot_tab[k - k_off, i]
                    v = U[UI[UI_VREL]:UI[UI_VREL] + 3]
                    va = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
                    _fcs_update(t, qpos, qvel, va, fargs[0], fargs[1], fargs[2], fargs[3], fargs[4],
                                fargs[5], fargs[6], fargs[7], fargs[8], fargs[9], fargs[10], fargs[11],
                                fargs[12], fargs[13], fargs[14])
                    if fc[3] != 0.0:
                        # the hook-load feed-forward (FlightControlSystem._update): the sling's
                        # vertical pull on the hull (Airship.hook_load) from trim, per heave force
                        hook = 0.0
                        if K[5] != 0:
                            nv = int(P[P_NV])
                            col = int(P[P_HULL_DOF]) + 2
                            for i in range(nc):
                                hook += T[i] * ten_J[int(P[P_CAB_ID + i]) * nv + col]
                        ff = (hook - fc[4]) / fc[5]
                        fargs[11][_FCS_FF] = ff
                        fargs[11][_FCS_CMD + 2] += ff
                    st = fc[1]
                    if st > 0.0:
                        fc[0] = max(fc[0] + st, t + 0.5 * st) if math.isfinite(fc[0]) else t + st
                    else:
                        fc[0] = t
                for i in range(6):
                    ctrl[i] = fargs[11][_FCS_CMD + i]
        elif ctl_py:
            if rcols.size:
                _ref_schedules(t, rs, rcols, fargs[5], fargs[6])
            for i in range(6, ctrl.shape[0]):
                ctrl[i] = sched[k - k_off, i]
            if k % n_ctl == 0 and K[11] != k:
                K[11] = k
                return CONTROL
        else:
            for i in range(ctrl.shape[0]):
                ctrl[i] = sched[k - k_off, i]
        for i in range(nw):
            wbefore[i] = warn[i]
        mj_step_c(mp_, dp_)
        K[0] = k + 1
        if U[UI[UI_STATUS]] != 0.0:
            return STATUS
        for i in range(nw):
            if warn[i] != wbefore[i]:
                return DIVERGED
        if tv[0] < t:
            return DIVERGED
        need_grid = -1
        for g in range(ntb):
            kk = int(grid[g, 0])
            if U[UI[UI_GRID] + kk] + grid[g, 2] > grid[g, 1]:
                need_grid = kk
        moored = MA[M_ON] != 0.0 and eqa[eq] != 0
        load = mast_load(dp, CL, eqa, F) if moored else 0.0
        if moored and MA[M_WATCH] != 0.0 and load > MA[M_BREAK]:
            # the weak link parts (Airship.step: release_mooring, then the forces again)
            eqa[eq] = 0
            mj_forward_c(mp_, dp_)
            MA[M_BROKE], MA[M_TBREAK], MA[M_LBREAK] = 1.0, tv[0], load
        if not _inside(qpos, qvel, T, dofs, qadrs, bounds, s_pitch, c_roll, t_max):
            return OUT_OF_RANGE
        if MA[G_WATCH] != 0.0:
            # EventRunner.after_step: lift-off (off the ground for the debounce, logged when it
            # left, after resting with a tenth of the weight) and touch-down (1 % of it)
            fg = qfrc_c[int(MA[G_DOF])]
            wt = MA[G_WEIGHT]
            code = -1
            t_ev = tv[0]
            if MA[G_ON] != 0.0:
                if fg > 0.1 * wt:
                    MA[G_RESTED] = 1.0
                if fg > 0.0:
                    MA[G_TOFF] = np.nan
                elif MA[G_RESTED] != 0.0:
                    if math.isnan(MA[G_TOFF]):
                        MA[G_TOFF] = tv[0]
                    if tv[0] - MA[G_TOFF] >= MA[G_DEBOUNCE] - 1e-9:
                        MA[G_ON] = 0.0
                        code = EV_LIFTOFF
                        t_ev = MA[G_TOFF]
            elif fg > 0.01 * wt:
                MA[G_ON] = 1.0
                MA[G_TOFF] = np.nan
                code = EV_TOUCHDOWN
            if code >= 0:
                n = int(ev[0, 0])
                if n + 1 < ev.shape[0]:
                    ev[n + 1, 0] = t_ev
                    ev[n + 1, 1] = code
                    ev[0, 0] = n + 1
        if nc > 0:
            taut = 0
            if K[5] != 0:
                for i in range(nc):
                    if T[i] > 0.0:
                        taut = 1
            if taut != K[6]:
                K[6] = taut
                n = int(ev[0, 0])
                if n + 1 < ev.shape[0]:
                    ev[n + 1, 0] = tv[0]
                    ev[n + 1, 1] = EV_TAUT if taut else EV_SLACK
                    ev[0, 0] = n + 1
        if MA[M_ON] != 0.0:             # _MooringWatch.update: the peak while coupled
            if eqa[eq] == 0:
                MA[M_ON] = 0.0
            elif load > MA[M_PEAK]:
                MA[M_PEAK], MA[M_TPEAK] = load, tv[0]
        for i in range(16):
            if U[UI[UI_CLIPPED] + i] != 0.0:
                clip[0, i] += 1.0
                if math.isnan(clip[1, i]):
                    clip[1, i] = tv[0]
        if (k + 1) % dec == 0:
            t_rec = monotonic_s(ts)
            if K[9] == 2:               # the hull's station loads too: the step computes them now
                B.hull_stations.on = 1.0
                mj_forward_c(mp_, dp_)
                B.hull_stations.on = 0.0
                add_to_station_loads(mp, dp, CL, eqa, on_hull, site_xpos, qacc, qfrc_c, xmat, xpos, B, outs)
            elif K[9] != 0:
                mj_forward_c(mp_, dp_)
            else:
                mj_kinematics_c(mp_, dp_)
            r = nrow[0]
            _sources(src, off, gdst, gsrc, P, UI, B, U, tv[0], qpos, qvel, qacc, xpos, xmat, ctrl, ten_len,
                     fargs[11], fargs[5], W, ten_vel, site_xpos, dp, MA, eqa, qfrc_c, CL)
            row = rows[r]
            for j in range(cidx.size):
                row[j] = src[cidx[j]] * cscale[j]
            nrow[0] = r + 1
            W[198] += monotonic_s(ts) - t_rec
            for i in range(stops.shape[0]):
                j = int(stops[i, 0])
                x = abs(row[j]) if stops[i, 2] == 0.0 else abs(row[j] - row0[j])
                if x > stops[i, 1]:
                    K[7] = i
                    return STOPPED
            if K[4] != 0:
                return SAMPLE
            if nrow[0] >= rows.shape[0]:
                return FULL
        if need_grid >= 0:
            K[8] = need_grid
            return GRID
    return DONE


def eligible(ship, ctl, capture, events) -> str | None:
    """None if the run can use the compiled loop; else why not (the runner's own loop then)."""
    from hla_mj.control.fcs import FlightControlSystem
    from hla_mj.simulation.stepping import compiled_ready
    if not compiled_ready(ship):
        return "the reference force path"
    if capture is not None:
        return "a video"
    if ship.mooring is not None or getattr(ship, "ground_contact", False):
        try:
            ship.constraint_reader()
        except RuntimeError as e:
            return f"the constraint forces ({e})"
    if getattr(ship, "ground_contact", False) and ship.has_payload_body:
        why = _ground_only(ship)
        if why is not None:
            return f"the payload's ground contact ({why})"
    if ctl is not None and type(ctl) is not FlightControlSystem and events.references \
            and not _reference_arrays(ctl):
        return "a Python controller with reference schedules"
    return None


def _ground_only(ship) -> str | None:
    """None if the container's degrees of freedom feel no constraint but its contacts with
    the ground plane (so ``qfrc_constraint`` on its vertical dof is the ground's normal force on
    it, :meth:`Airship.payload_ground_force`); else what else acts on them."""
    m = ship.model
    body = ship.payload_id
    g0 = ship.ground_geom
    if g0 < 0 or ship.container_geom < 0:
        return "no ground plane or container geom"
    if m.geom_type[g0] != mujoco.mjtGeom.mjGEOM_PLANE or m.geom_bodyid[g0] != 0 \
            or not np.array_equal(m.geom_quat[g0], [1.0, 0.0, 0.0, 0.0]):
        return "the ground is not the level world plane"
    mine = np.flatnonzero(m.geom_bodyid == body)
    for g in mine:
        for h in range(m.ngeom):
            if h == g0 or m.geom_bodyid[h] == body:
                continue
            if (m.geom_contype[g] & m.geom_conaffinity[h]) or (m.geom_contype[h] & m.geom_conaffinity[g]):
                return f"geom {h} may touch the container"
    for i in range(m.npair):
        if m.pair_geom1[i] in mine or m.pair_geom2[i] in mine:
            return "an explicit contact pair on the container"
    for i in range(m.neq):
        if body in (m.eq_obj1id[i], m.eq_obj2id[i]):
            return "an equality constraint on the container"
    dofs = np.flatnonzero(m.dof_bodyid == body)
    if np.any(m.dof_frictionloss[dofs] != 0.0) or np.any(m.jnt_limited[m.dof_jntid[dofs]]):
        return "joint friction or limits on the container"
    if m.ntendon and (np.any(m.tendon_limited) or np.any(m.tendon_frictionloss != 0.0)):
        return "a tendon constraint"
    if m.nflex:
        return "flexes"
    return None


def _reference_arrays(ctl) -> bool:
    """Whether a controller holds its references as the FCS does (``reference``, ``_ref0``
    arrays the compiled reference schedules write, as ``set_reference(relative=True)``)."""
    from hla_mj.control.fcs import FlightControlSystem
    return isinstance(ctl, FlightControlSystem)


class CompiledLoop:
    """The compiled loop of one run (see the module notes): its arrays, bound to a ship,
    the recorder's channels, the controller and the events.

    Parameters
    ----------
    ship : Airship
    recorder : hla_mj.experiments.recorder.Recorder
    sched : InputSchedule or ndarray (n_steps, nu)
        ``ctrl`` a step: an :class:`~hla_mj.experiments.signals.InputSchedule` gives it a
        block at a time (the loop stops at each block's end for the next).
    pilot : ndarray (n_steps, 6) or None
        The FCS's feed-forward a step (None with an InputSchedule).
    ctl : FlightControlSystem or None
    n_ctl : int
        Physics steps per FCS sample.
    dec : int
        Physics steps per recorded sample.
    events : hla_mj.experiments.events.EventRunner
    stops : list of (column, limit, kind)
        kind 0: |x| > limit; 1: |x - trim row| > limit.
    """

    BLOCK_ROWS = 256

    def __init__(self, ship, recorder, sched, pilot, ctl, n_ctl, dec, events, stops):
        m, d = ship.model, ship.data
        self.ship, self.recorder, self.events = ship, recorder, events
        cat = recorder.catalogue
        if pilot is None:               # an InputSchedule: one block at a time
            self.inputs = sched
            self.sched = np.zeros((0, m.nu))
            self.pilot = np.zeros((0, 6))
        else:
            self.inputs = None
            self.sched = np.ascontiguousarray(sched)
            self.pilot = np.ascontiguousarray(pilot)
        self.ctl = ctl
        self.tv = time_view(d)
        self.lay = layout(ship)
        self.warn = d.warning.number
        self.clip = np.zeros((2, 16))
        self.clip[1] = np.nan
        # the compiled sources and where each recorded channel's value is
        names = recorder.names
        chans = [cat.channels[n] for n in names]
        from hla_mj.control.fcs import FlightControlSystem
        #: a Python controller: called between the compiled steps at its own samples
        self.py_ctl = ctl is not None and type(ctl) is not FlightControlSystem
        fcs_slots = {}
        if ctl is not None and not self.py_ctl:
            fcs_slots = {n: (slot, sc) for n, slot, sc in ctl.channel_slots()}
        sizes: dict[str, int] = {}
        for c in cat.channels.values():
            sizes[c.source] = max(sizes.get(c.source, 0), c.index + 1)
        wanted = [s for s in dict.fromkeys(c.source for c in chans)]
        self.python_sources = [s for s in wanted if s not in COMPILED_SOURCES
                               or (s == "controller" and (ctl is None or self.py_ctl))]
        base, at = {}, 0
        for s in wanted:
            if s in self.python_sources:
                continue
            base[s] = at
            at += sizes[s]
        self.src = np.zeros(max(at, 1))
        off = np.full(S_N, -1, dtype=np.int64)
        for s, i in (("flight_state", S_FLIGHT), ("nav", S_NAV), ("ctrl", S_CTRL), ("point_air", S_AIR),
                     ("point_wind", S_WIND), ("power", S_POWER), ("totals", S_TOTALS), ("accel", S_ACCEL),
                     ("payload_state", S_PAYLOAD), ("mj", S_MJ), ("sling_state", S_SLING),
                     ("point_aero", S_AERO), ("load_power", S_LPOWER), ("cable_geometry", S_CABGEO),
                     ("mooring", S_MOOR), ("work", S_WORK)):
            if s in base:
                off[i] = base[s]
        if "cables" in base:
            off[S_CABLE_LEN] = base["cables"] + len(ship.cable_ids)
        self.off = off
        gd, gs = [], []
        npt = len(ship.points_b)
        rot_on = ship.enable["rotors"]
        pay_on = ship.payload_free and ship.enable["aero"] and ship.payload_aero

        def gather(source, uidx):
            if source in base:
                for i, u in enumerate(uidx):
                    gd.append(base[source] + i)
                    gs.append(int(u))
        ui = _output_index()
        gather("controls", [ui["controls"] + i for i in range(16)])
        gather("clipped", [ui["clipped"] + i for i in range(16)])
        gather("point_force", [ui["force"] + i for i in range(3 * npt)])
        gather("point_moment", [ui["moment"] + i for i in range(3 * npt)])
        from hla_mj.experiments.recorder import _ROTOR_FIELDS
        from hla_mj.forces.propeller import PropellerLoads
        from hla_mj.forces.rotor import RotorLoads
        for src_name, kind, cls in (("rotor", "rotor", RotorLoads), ("prop", "propeller", PropellerLoads)):
            fl = [f for f in cls._fields if f in _ROTOR_FIELDS]
            gather(src_name, [_unit_index(kind, f, i) if rot_on else -1 for f in fl for i in range(4)])
        for kind, rec in (("rotor", "rotor"), ("prop", "propeller")):
            gather(f"{kind}_hub",
                   [(_kl.userdata_index(rec, i // 3, "force_b") + i % 3 if rot_on else -1) for i in range(12)]
                   + [(_kl.userdata_index(rec, i // 3, "moment_b") + i % 3 if rot_on else -1) for i in range(12)])
        gather("cables", [ui["cable"] + i for i in range(len(ship.cable_ids))])
        if ship.hull_free:
            from hla_mj.forces.hull_stations import COMPONENTS, QUANTITIES
            st = ship._forces.block.hull_stations
            n, ns = int(st.count), int(ship._hull_p.strip_count)
            u0, cuts = _kl.userdata_index("hull_stations"), _kl.OUTPUT.fields["hull_stations"][0].shape[1]
            gather("hull_stations", [u0 + (c * cuts + k) * 6 + q for c in range(len(COMPONENTS))
                                     for k in range(n) for q in range(len(QUANTITIES))])
            gather("hull_strips", [_kl.userdata_index("hull_strips") + i for i in range(2 * ns)]
                   + [_kl.userdata_index("hull_bays") + i for i in range(3 * (n - 1))]
                   + [_kl.userdata_index("hull_relief") + 6 + i for i in range(6)])
            gather("energy_state", [_kl.userdata_index("energy") + i for i in range(9)])
        gather("payload_loads", [(ui["payload_force"] + i if pay_on else -1) for i in range(3)]
               + [(ui["payload_moment"] + i if pay_on else -1) for i in range(3)])
        self.UI = np.zeros(UI_SIZE, dtype=np.int64)
        for k, j in (("vrel", UI_VREL), ("force", UI_FORCE), ("moment", UI_MOMENT), ("clipped", UI_CLIPPED),
                     ("cable", UI_CABLE), ("buoyancy", UI_BUOY), ("status", UI_STATUS), ("grid", UI_GRID)):
            self.UI[j] = ui[k]
        self.UI[UI_LPOWER] = _kl.userdata_index("load_power")
        self.UI[UI_WORK] = _kl.userdata_index("work")
        for i in range(4):
            self.UI[UI_POWER + i] = _unit_index("rotor", "power", i)
            self.UI[UI_POWER + 4 + i] = _unit_index("propeller", "power", i)
        if "controller" in base:
            for i, n in enumerate([c.name for c in cat.channels.values() if c.source == "controller"]):
                slot, _ = fcs_slots[n]
                gd.append(base["controller"] + i)
                gs.append(-2 - slot)
        self.gdst = np.array(gd, dtype=np.int64)
        self.gsrc = np.array(gs, dtype=np.int64)
        # per recorded column: where in src (or -1: Python's) and the scale
        cidx, csc = [], []
        for c in chans:
            if c.source in base:
                cidx.append(base[c.source] + c.index)
                sc = c.scale
                if c.source == "controller":
                    sc = fcs_slots[c.name][1]
                csc.append(sc)
            else:
                cidx.append(0)
                csc.append(0.0)
        self.cidx = np.array(cidx, dtype=np.int64)
        #: the recorded columns only Python computes
        self.py_col = np.array([c.source not in base for c in chans], dtype=bool)
        self.cscale = np.array(csc, dtype=float)
        self.py_cols = [(cat.sources[s].fn, np.array([j for j, c in enumerate(chans) if c.source == s]),
                         np.array([c.index for c in chans if c.source == s]),
                         np.array([c.scale for c in chans if c.source == s])) for s in self.python_sources]
        self.per_sample = bool(self.py_cols) or any(e.at is None for e in events.pending)
        # constants
        P = np.zeros(P_SIZE)
        P[P_HULL_ID], P[P_HULL_FREE], P[P_HULL_DOF] = ship.hull_id, ship.hull_free, ship.hull_dof
        P[P_PAY_ID], P[P_PAY_DOF], P[P_PAY_FREE] = ship.payload_id, ship.payload_dof, ship.payload_free
        P[P_NPTS] = npt
        P[P_NCAB] = len(ship.cable_ids) if ship.payload_free else 0
        P[P_CG:P_CG + 3] = ship.cg_flu
        if ship._R_fixed is not None:
            P[P_R_FIXED:P_R_FIXED + 9] = ship._R_fixed.ravel()
        P[P_R_FLU:P_R_FLU + 3 * npt] = ship._r_flu.ravel()
        P[P_PTS_B:P_PTS_B + 3 * npt] = ship.points_b.ravel()
        if len(ship.cable_ids):
            nc = len(ship.cable_ids)
            P[P_CAB_ID:P_CAB_ID + nc] = ship.cable_ids
            P[P_CAB_REST:P_CAB_REST + nc] = np.broadcast_to(ship.vehicle.payload.sling.rest_length, nc)
        if ship.has_payload_body:
            P[P_PAY_HALF:P_PAY_HALF + 3] = ship.vehicle.payload.size * 0.5
            P[P_HOOK:P_HOOK + 3] = np.mean(ship.vehicle.payload.sling.hull_points_b, axis=0) * np.array(
                [1.0, -1.0, -1.0])
        P[P_ROTORS] = rot_on
        P[P_RHO] = ship.vehicle.rho
        if ship.payload_free:
            for i, c in enumerate(ship.vehicle.payload.sling.names):
                P[P_HSITE + i] = m.site(f"hull_{c}").id
                P[P_PSITE + i] = m.site(f"payload_{c}").id
        P[P_NQ], P[P_NV] = m.nq, m.nv
        self.P = P
        self.W = np.zeros(200)
        self._ts = np.zeros(2, dtype=np.int64)
        self.K = np.zeros(12, dtype=np.int64)
        self.K[1] = dec
        self.K[2] = 0 if ctl is None else (2 if self.py_ctl else 1)
        self.K[11] = -1
        self.K[3] = n_ctl
        self.K[4] = self.per_sample
        self.K[9] = 2 if recorder.stations else recorder.needs_forward
        self.fc = np.array([-math.inf, 0.0, math.inf, 0.0, 0.0, 1.0])
        if ctl is not None and not self.py_ctl:
            self.fargs = ctl.compiled_args()
            self.fc[1] = ctl.sample_time
            self.fc[3:6] = ctl.load_feedforward_args()
        else:
            z = np.zeros(1)
            zi = np.zeros(0, dtype=np.int64)
            ref, ref0 = (ctl.reference, ctl._ref0) if _reference_arrays(ctl) else (z, z)
            self.fargs = (z, z, np.zeros((1, 1)), z, z, ref, ref0, z, zi, z, z, np.zeros(66), z, np.zeros(6), z)
        refs = events.references
        self.rs = np.array([[["u", "v", "w", "phi", "theta", "psi", "north", "east", "h"].index(r.variable),
                             0.0 if r.type == "step" else 1.0, r.start, r.change, r.duration] for r in refs],
                           dtype=float).reshape(-1, 5)
        self.rcols = np.array(list(dict.fromkeys(int(c) for c in self.rs[:, 0])), dtype=np.int64)
        # a stop on a Python column is Python's (the runner checks it after the sample)
        self.stops = np.array([[j, math.inf if self.py_col[j] else lim, kind] for j, lim, kind in stops],
                              dtype=float).reshape(-1, 3)
        self.ev = np.zeros((64, 2))
        self.MA = self._mast_and_ground(events)
        if ship.mooring is not None or getattr(ship, "ground_contact", False):
            self.creader = ship.constraint_reader()
        else:                           # no constraint can act: nothing to read
            from hla_mj.simulation.constraint_loads import ConstraintReader
            self.creader = ConstraintReader(ship, read=False)
        self._turb_grid()

    def _mast_and_ground(self, events) -> np.ndarray:
        """The ``MA`` array: the mast's weak link and peak (as ``Airship.step`` and the runner's
        ``_MooringWatch``), the payload's ground contact (as ``EventRunner.after_step``)."""
        s = self.ship
        MA = np.zeros(MA_SIZE)
        MA[G_TOFF] = math.nan
        if s.mooring is not None:
            MA[M_EQ] = s._eq_id
            MA[M_BREAK] = s.mooring.break_load
            if s.moored:
                MA[M_ON] = 1.0
                MA[M_WATCH] = float(s.weak_link)
                MA[M_PEAK], MA[M_TPEAK] = float(np.linalg.norm(s.mast_force())), float(s.data.time)
        if getattr(s, "ground_contact", False) and s.has_payload_body and s.container_geom >= 0:
            MA[G_FORCE_ON] = 1.0
            MA[G_DOF] = s.payload_dof + 2
        MA[G_WATCH] = float(bool(events._watch_ground))
        MA[G_WEIGHT] = events._weight
        MA[G_DEBOUNCE] = events.debounce
        return MA

    def _turb_grid(self) -> None:
        """Per turbulence field: its index, rows generated and the margin kept ahead."""
        nat = self.ship._native
        rows = [[k, _grid_rows(nat, k), nat.GRID_MARGIN] for k, _ in nat._turb]
        self.grid = np.array(rows, dtype=float).reshape(-1, 3)

    def taut_state(self, attached: bool, taut: bool) -> None:
        self.K[5] = attached
        self.K[6] = taut

    def run(self, k_end: int, rows: np.ndarray, nrow: np.ndarray, row0: np.ndarray, t_event: float) -> int:
        """One call of the compiled loop (see :func:`_run_block`); returns its exit code."""
        s, d = self.ship, self.ship.data
        if self.inputs is not None:
            if not self.K[10] <= self.K[0] < self.K[10] + self.sched.shape[0]:   # the next block
                ctrl, pil = self.inputs.rows(int(self.K[0]))
                self.sched, self.pilot = np.ascontiguousarray(ctrl), np.ascontiguousarray(pil)
                self.K[10] = self.K[0]
            k_end = min(k_end, int(self.K[10]) + self.sched.shape[0])
        self.fc[2] = t_event
        if self.ctl is not None and not self.py_ctl:
            self.fc[0] = self.ctl._t_next
        self.K[5] = s.sling_attached if s.payload_free else 0
        self.P[P_WIND_ON] = not s.wind.is_calm
        self.P[P_SLING] = bool(s.sling_attached) if s.payload_free else 0.0
        self.K[6] = bool(self.events._taut)
        ev_r, MA = self.events, self.MA
        MA[G_ON], MA[G_RESTED] = float(ev_r._on_ground), float(ev_r._rested)
        MA[G_TOFF] = math.nan if ev_r._t_off is None else ev_r._t_off
        MA[M_BROKE] = 0.0
        self.warn_before = d.warning.number.copy()
        code = _run_block(s.model._address, d._address, self.K, k_end, self.sched, self.pilot, self.fc,
                          self.fargs, self.rs, self.rcols, self.tv, d.qpos, d.qvel, d.qacc,
                          d.xpos.reshape(-1), d.xmat.reshape(-1), d.ctrl, d.ten_length, d.userdata,
                          self.warn, self.lay, self.clip, rows, nrow, self.cidx, self.cscale, self.stops,
                          row0, self.off, self.gdst, self.gsrc, self.P, self.UI, s._native.block, self.src, self.W,
                          self.ev, self.grid, d.ten_velocity, d.site_xpos.reshape(-1), self._ts, MA, d.eq_active,
                          d.qfrc_constraint, d.ten_J.reshape(-1), self.creader.L, self.creader.on_hull,
                          self.creader.outs)
        if self.ctl is not None and not self.py_ctl:
            self.ctl._t_next = float(self.fc[0])
        n = int(self.ev[0, 0])
        for i in range(1, n + 1):
            c = int(self.ev[i, 1])
            ev_r._record(self.ev[i, 0], _EV_NAMES[c])
            if c in (EV_TAUT, EV_SLACK):
                ev_r._taut = c == EV_TAUT
        self.ev[0, 0] = 0
        ev_r._on_ground, ev_r._rested = bool(MA[G_ON]), bool(MA[G_RESTED])
        ev_r._t_off = None if math.isnan(MA[G_TOFF]) else float(MA[G_TOFF])
        if MA[M_BROKE] != 0.0:
            s.break_event = {"time_s": float(MA[M_TBREAK]), "load_N": float(MA[M_LBREAK])}
        if code == GRID:
            s._native.after_step()
            self._turb_grid()
        elif code == STATUS:
            s._native.after_step()          # raises the kernel's turbulence error
        mujoco.mj_kinematics(s.model, d)
        return code

    def fill_python(self, row: np.ndarray) -> None:
        """The Python sources' columns of the sample just taken."""
        t0 = time.perf_counter()
        for fn, dst, idx, sc in self.py_cols:
            row[dst] = np.asarray(fn(self.ship), dtype=float)[idx] * sc
        self.W[198] += time.perf_counter() - t0

    def pilot_row(self) -> np.ndarray:
        """The scheduled feed-forward of the step about to be taken (a Python controller's)."""
        return self.pilot[int(self.K[0] - self.K[10])]

    def mooring_peak(self) -> tuple[float, float]:
        """The mast load's peak over the steps so far, N, and its time, s."""
        return float(self.MA[M_PEAK]), float(self.MA[M_TPEAK])

    @property
    def recording_s(self) -> float:
        """Wall time spent recording so far, s (samples' evaluations, channels, rows)."""
        return float(self.W[198])

    @property
    def t_before_failure(self) -> float:
        return float(self.W[199])

    @property
    def step(self) -> int:
        return int(self.K[0])
