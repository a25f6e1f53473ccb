"""Numerical linearization on ``mujoco.mjd_transitionFD``, in the paper's states.

Continuous time
---------------
MuJoCo's finite-differenced transition matrices are those of one physics
step. With the semi-implicit Euler integrator a step is

    v' = v + dt a(q, v, u),    q' = q (+) dt v'

so the velocity rows of the transition matrices hold dt times the
continuous-time derivatives ``da/dq``, ``da/dv`` and ``da/du`` evaluated at
the operating point itself. :func:`continuous_jacobians` inverts this map
exactly (the "equivalent" of a matrix logarithm for this integrator): the
continuous-time system ``d(dq, v)/dt = [[0, I], [da/dq, da/dv]] (dq, v) +
[[0], [da/du]] du`` it returns does not depend on the timestep, whatever
integrator the simulation itself uses (RK4 by default; MuJoCo's finite
differencing does not support RK4, so the step used for linearization is an
Euler step of the same model). ``d(dq)/dt = v`` holds exactly at a trim
with zero angular velocity (straight flight), which is what :func:`trim`
produces. A matrix logarithm of the Euler transition matrix would *not* be
right here: that matrix is not ``expm(A dt)`` but ``I + A dt`` plus the
position update, so ``logm(Ad) / dt`` differs from ``A`` by O(dt); the
exact inversion has no such error. The roots depend on the timestep only
through finite-difference rounding (tested: halving or quartering it moves
no root by 1 %).

The callbacks run on every perturbation, and all model forces are in
``qfrc_passive`` (never ``xfrc_applied``, which finite differencing holds
fixed), so the matrices contain every force, the added mass included.

The paper's states
------------------
:func:`linearize` changes coordinates from MuJoCo's tangent space to the
paper's flight-dynamics states (all SI; perturbations from the operating
point):

=============  ==============================================================
``u v w``      velocity of the vehicle c.g. (hull and LPUs, with the payload
               when rigid), hull body axes x fwd, y right, z down, m/s
``p q r``      hull body rates, rad/s
``phi theta    hull Euler angles (3-2-1, FRD body to NED earth), rad
psi``
``x y h``      c.g. position north and east, m, and altitude (up), m
``u_p v_p      slung payload (configs ``slung`` and ``payload-only``):
w_p``          velocity of its c.g. in its own body axes (x fwd, y right,
               z down; hung 3 deg nose down), m/s
``p_p q_p      payload body rates, rad/s
r_p``
``phi_p        payload Euler angles, rad
theta_p
psi_p``
``x_p y_p      payload c.g. relative to the hull c.v., hull body axes (FRD),
z_p``          m: the sling's stretch and swing coordinates
=============  ==============================================================

The change of coordinates is the Jacobian ``G = dy/dx`` of the nonlinear map
from MuJoCo's state to these states (centred differences of the map
itself, with MuJoCo's own ``mj_integratePos`` for the rotation
perturbations, so that MuJoCo's world-axis free-joint velocity and
body-axis rotation vector are converted consistently: effectively
``dv_b = R^T dv_w - dphi x v0``); then ``A = G A_mj G^-1`` and
``B = G B_mj``. Inputs are the ``ctrl`` channels: six mixer commands
(rad), 16 direct LPU controls (rad), gusts at the hull (u, v, w) and at the
tail (u, v, w), body axes, m/s (air velocity: a positive ``gust_tail_w`` is
a downdraft on the tail).

Decoupled models
----------------
:meth:`LinearModel.longitudinal` (u, w, q, theta) and
:meth:`LinearModel.lateral` (v, p, r, phi, psi) are sub-blocks of the full
matrix, as the paper compares (coupling terms dropped). With a slung
payload the payload's longitudinal (u_p, w_p, q_p, theta_p, x_p, z_p) and
lateral (v_p, p_p, r_p, phi_p, psi_p, y_p) states join them.
"""
from __future__ import annotations

from typing import Sequence

import mujoco
import numpy as np

from hla_mj.analysis.linear_model import (
    _KIND,
    HULL_STATES,
    PAYLOAD_STATES,
    STATE_UNITS,
    LinearModel,
    _resolve_inputs,
)
from hla_mj.core import units
from hla_mj.core.frames import S, euler_from_R
from hla_mj.simulation.operating_point import apply_operating_point
from hla_mj.simulation.work import work_block
from hla_mj.vehicle.mjcf import CTRL_NAMES

__all__ = ["continuous_jacobians", "linearize", "state_map", "component_jacobians", "augmented_mass_inverse", "state_names", "state_map_jacobian", "COMPONENTS", "OperatingPointWarning", "EQUILIBRIUM_TOL"]

_FLIP = np.array([1.0, -1.0, -1.0])


STATE_UNITS.pop("h_p")
STATE_UNITS["z_p"] = "m"


def continuous_jacobians(model: mujoco.MjModel, data: mujoco.MjData, eps: float = 1e-6,
                         dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time ``A`` (2nv + na square) and ``B`` (2nv + na x nu) at the current state.

    States are MuJoCo's tangent-space positions (free joints: 3 world
    positions and 3 rotation-vector components in the body frame), velocities
    ``qvel`` and activations ``act`` (the drive trains' states, [drive_train]
    enabled); inputs are ``ctrl``. An Euler step advances the activations as
    ``act + dt act_dot`` with ``act_dot`` of the state before the step (as the
    velocities), so their rows invert the same way.

    Parameters
    ----------
    model, data : MuJoCo model and data at the operating point.
    eps : float
        Finite-difference perturbation (centred differences).
    dt : float, optional
        Step used for differencing (default: the model's timestep). The
        result does not depend on it beyond finite-difference rounding.
    """
    nv, nu, na = model.nv, model.nu, model.na
    saved_int, saved_dt = model.opt.integrator, model.opt.timestep
    state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
    state = np.zeros(mujoco.mj_stateSize(model, state_spec))
    mujoco.mj_getState(model, data, state, state_spec)
    # the components' work is no MuJoCo state: the differencing's steps leave it as it was
    work = work_block(data)
    kept = data.userdata[work].copy()
    n = 2 * nv + na
    Ad = np.zeros((n, n))
    Bd = np.zeros((n, nu))
    try:
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        if dt is not None:
            model.opt.timestep = dt
        h = model.opt.timestep
        mujoco.mjd_transitionFD(model, data, eps, True, Ad, Bd, None, None)
    finally:
        model.opt.integrator = saved_int
        model.opt.timestep = saved_dt
        mujoco.mj_setState(model, data, state, state_spec)
        mujoco.mj_forward(model, data)
        data.userdata[work] = kept
    A = np.zeros((n, n))
    A[:nv, nv:2 * nv] = np.eye(nv)
    A[nv:, :nv] = Ad[nv:, :nv] / h
    A[nv:, nv:] = (Ad[nv:, nv:] - np.eye(n - nv)) / h
    B = np.zeros((n, nu))
    B[nv:, :] = Bd[nv:, :] / h
    return A, B


# --------------------------------------------------------------------------- state map
def _quat_mat(quat: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return R.reshape(3, 3)


def state_names(ship) -> tuple[str, ...]:
    """All paper states of a ship's configuration, in order."""
    names: tuple[str, ...] = ()
    if ship.hull_free:
        names += HULL_STATES
    if ship.payload_free:
        names += PAYLOAD_STATES
    m = ship.model
    # the activations (drive trains, flapping): named by their actuators (vehicle.mjcf)
    names += tuple(m.actuator(i).name.removeprefix("state_") for i in range(m.nu) if m.actuator_dyntype[i])
    return names


def state_map(ship, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """The paper's states (SI, see the module doc) of a MuJoCo state.

    Parameters
    ----------
    ship : Airship
    qpos : array (nq,)
    qvel : array (nv,)

    Returns
    -------
    y : array (n,)
        In the order of ``state_names(ship)`` (12 hull states, then 12
        payload states when the payload is slung).
    """
    m = ship.model
    out = []
    if ship.hull_free:
        qa = m.jnt_qposadr[m.body_jntadr[ship.hull_id]]
        a = ship.hull_dof
        x_o = qpos[qa:qa + 3]
        R = _quat_mat(qpos[qa + 3:qa + 7])
        v_o, w_flu = qvel[a:a + 3], qvel[a + 3:a + 6]
        v_cg = (R.T @ v_o + np.cross(w_flu, ship.cg_flu)) * _FLIP
        eul = euler_from_R(S @ R @ S)
        x_cg = x_o + R @ ship.cg_flu                 # world (NWU)
        out += [v_cg, w_flu * _FLIP, eul, [x_cg[0], -x_cg[1], x_cg[2]]]
    else:
        x_o = ship.data.xpos[ship.hull_id].copy()
        R = ship.data.xmat[ship.hull_id].reshape(3, 3).copy()
    if ship.payload_free:
        pa = m.jnt_qposadr[m.body_jntadr[ship.payload_id]]
        b = ship.payload_dof
        xp = qpos[pa:pa + 3]
        Rp = _quat_mat(qpos[pa + 3:pa + 7])
        vp_b = (Rp.T @ qvel[b:b + 3]) * _FLIP
        wp_b = qvel[b + 3:b + 6] * _FLIP
        eul_p = euler_from_R(S @ Rp @ S)
        rel = (R.T @ (xp - x_o)) * _FLIP
        out += [vp_b, wp_b, eul_p, rel]
    return np.concatenate([np.asarray(o, dtype=float) for o in out])


def _angle_rows(names: Sequence[str]) -> np.ndarray:
    return np.array([_KIND.get(n.removesuffix("_p"), "") == "ang" for n in names])


def tangent_jacobian(model: mujoco.MjModel, data: mujoco.MjData, fn, angle_rows: np.ndarray,
                     eps: float = 1e-6) -> np.ndarray:
    """``d fn(qpos, qvel) / d(dq, qvel)`` (n x 2nv) by centred differences in MuJoCo's
    tangent coordinates (``mj_integratePos`` for rotations, as :func:`continuous_jacobians`).

    ``angle_rows`` (bool, n) marks outputs that are angles, wrapped to (-pi, pi] before
    differencing.
    """
    nv = model.nv
    q0, v0 = data.qpos.copy(), data.qvel.copy()
    qp = np.zeros(model.nq)
    J = None
    for j in range(2 * nv):
        cols = []
        for sgn in (1.0, -1.0):
            qp[:] = q0
            vp = v0.copy()
            if j < nv:
                dq = np.zeros(nv)
                dq[j] = sgn * eps
                mujoco.mj_integratePos(model, qp, dq, 1.0)
            else:
                vp[j - nv] += sgn * eps
            cols.append(np.array(fn(qp, vp), dtype=float))
        diff = cols[0] - cols[1]
        diff[angle_rows] = (diff[angle_rows] + np.pi) % (2 * np.pi) - np.pi
        if J is None:
            J = np.zeros((diff.size, 2 * nv))
        J[:, j] = diff / (2 * eps)
    return J


def state_map_jacobian(ship, eps: float = 1e-6) -> np.ndarray:
    """``G = dy/d(dq, qvel, act)`` at the ship's current state, centred differences; the
    activations (the drive trains' states) are paper states as they are (identity)."""
    names = state_names(ship)
    na = ship.model.na
    G = tangent_jacobian(ship.model, ship.data, lambda q, v: state_map(ship, q, v),
                         _angle_rows(names[:len(names) - na]), eps)
    if na:
        n = G.shape[0]
        G = np.block([[G, np.zeros((n, na))], [np.zeros((na, G.shape[1])), np.eye(na)]])
    return G






#: Largest generalized acceleration (m/s^2, rad/s^2) of a point linearize takes as an
#: equilibrium without a warning: 1000 times the trim's tolerance (1e-7).
EQUILIBRIUM_TOL = 1e-4


class OperatingPointWarning(UserWarning):
    """The point a linear model stands on is not a converged equilibrium (modes about it
    describe no steady flight), or holds a control at its limit."""


def _warn_if_not_equilibrium(point, d) -> None:
    import warnings
    acc = float(np.max(np.abs(d.qacc), initial=0.0))
    if point is not None and not getattr(point, "converged", True):
        warnings.warn("linearize: the operating point's trim did not converge (max residual "
                      f"{getattr(point, 'max_residual', float('nan')):.3g}); its modes describe no steady flight",
                      OperatingPointWarning, stacklevel=3)
    elif not acc <= EQUILIBRIUM_TOL:
        i = int(np.argmax(np.abs(d.qacc)))
        warnings.warn(f"linearize: the ship is not at an equilibrium (|acceleration| {acc:.3g} in degree of "
                      f"freedom {i}, more than {EQUILIBRIUM_TOL:g}); trim it first (hla_mj.analysis.trim.trim) "
                      f"and pass the operating point", OperatingPointWarning, stacklevel=3)
    margin = getattr(point, "limit_margin", None)
    if margin is not None and np.any(np.asarray(margin) <= 0.0):
        from hla_mj.forces.mixer import CONTROL_NAMES
        at = [CONTROL_NAMES[i] for i in np.flatnonzero(np.asarray(margin) <= 0.0)]
        warnings.warn(f"linearize: the operating point holds {', '.join(at)} at its limit; the linear model "
                      f"does not see the saturation", OperatingPointWarning, stacklevel=3)


def linearize(operating_point=None, ship=None, *, states="all", inputs="all", eps: float = 1e-6,
              dt: float | None = None) -> LinearModel:
    """Linearize a ship about an operating point, in the paper's states.

    Parameters
    ----------
    operating_point : OperatingPoint, optional
        From :func:`hla_mj.analysis.trim.trim`; applied to ``ship`` first. ``None``:
        linearize about the ship's current state (it should be an
        equilibrium: accelerations zero).
    ship : Airship
        The vehicle the point belongs to (same configuration).
    states : "all", "flight" or sequence of str
        ``"all"``: every state of the configuration (hull 12, payload 12);
        ``"flight"``: without the hull position x, y, h (exact: nothing
        depends on position in calm or uniform air); or names (a subset is a
        truncation).
    inputs : str or sequence of str
        Input group(s) or ``ctrl`` channel names (default all 39: the 27 control points of
        ``INPUT_GROUPS["control_points"]``, the 6 commands and the 6 gust channels).
    eps : float
        Finite-difference perturbation of MuJoCo's FD (rad, m, m/s).
    dt : float, optional
        Step used by the finite differencing (default the model's).

    Returns
    -------
    LinearModel
        Holds ``control.StateSpace`` views (``ss``, ``commands``,
        ``controls``, ``gusts``, ``longitudinal()``, ``lateral()``).

    Warns
    -----
    OperatingPointWarning
        The point is not an equilibrium (an untrimmed ship: a generalized acceleration
        above :data:`EQUILIBRIUM_TOL`, or a trim that did not converge), or it holds a
        control at its limit.
    """
    if ship is None:
        raise TypeError("linearize needs the ship the operating point belongs to")
    if operating_point is not None:
        if operating_point.config != ship.config:
            raise ValueError(f"operating point is for config {operating_point.config!r}, "
                             f"ship is {ship.config!r}")
        apply_operating_point(operating_point, ship)
    m, d = ship.model, ship.data
    mujoco.mj_forward(m, d)
    _warn_if_not_equilibrium(operating_point, d)
    A_mj, B_mj = continuous_jacobians(m, d, eps=eps, dt=dt)
    # B's columns are the ctrl channels (by name): the drive trains' state actuators carry
    # no input
    B_mj = B_mj[:, [i for i in range(m.nu) if m.actuator(i).name in CTRL_NAMES]]
    G = state_map_jacobian(ship)
    H = np.linalg.inv(G)
    A = G @ A_mj @ H
    B = G @ B_mj
    names = state_names(ship)
    if isinstance(states, str):
        if states == "all":
            sel = names
        elif states == "flight":
            sel = tuple(n for n in names if n not in ("x", "y", "h"))
        else:
            raise ValueError(f"states: {states!r} is not 'all', 'flight' or a list of names")
    else:
        sel = tuple(states)
    airspeed = _airspeed(ship)
    cg_b = ship.cg_flu * _FLIP
    v = ship.vehicle
    drop = float(v.payload.cg_b[2] - np.mean(v.payload.sling.hull_points_b[:, 2]))
    lm = LinearModel(A, B, names, sel, _resolve_inputs(inputs), ship.config, airspeed, cg_b,
                     operating_point=operating_point, tangent=(A_mj, B_mj, G),
                     timestep=float(dt if dt is not None else m.opt.timestep),
                     ref_length=0.5 * float(v.hull_length), payload_ref_length=max(drop, 1.0))
    lm._idx(sel)
    return lm




def _airspeed(ship) -> float:
    if ship.hull_free:
        return float(ship.flight_state()["airspeed_ft_s"] * units.FT)
    # payload-only: the hull is held, the air moves past it
    return float(np.linalg.norm(ship.wind.steady_e)) if hasattr(ship.wind, "steady_e") else 0.0


# --------------------------------------------------------------------------- components
#: Component groups of :func:`component_jacobians`.
COMPONENTS = ("hull", "tail", "rotors", "propellers", "parasite drag", "payload aero", "cables")


def augmented_mass_inverse(ship) -> np.ndarray:
    """``(M + M_added)^-1`` (nv x nv) at the current state, measured.

    MuJoCo's acceleration responds to a generalized force ``qfrc_applied``
    through the mass matrix augmented by the hull's added mass (that is how
    :class:`hla_mj.simulation.airship.Airship` solves it), so unit columns of
    ``qfrc_applied`` give the inverse exactly (the map is linear).
    """
    m, d = ship.model, ship.data
    nv = m.nv
    saved = d.qfrc_applied.copy()
    mujoco.mj_forward(m, d)
    a0 = d.qacc.copy()
    Minv = np.zeros((nv, nv))
    try:
        for j in range(nv):
            d.qfrc_applied[:] = saved
            d.qfrc_applied[j] += 1.0
            mujoco.mj_forward(m, d)
            Minv[:, j] = d.qacc - a0
    finally:
        d.qfrc_applied[:] = saved
        mujoco.mj_forward(m, d)
    return Minv


def _group_forces(ship) -> dict[str, np.ndarray]:
    """Generalized force (nv,) of each component group after a forward pass."""
    m, d = ship.model, ship.data
    nv = m.nv
    L = ship.loads
    out = {k: np.zeros(nv) for k in COMPONENTS}
    if ship.hull_free:
        a = ship.hull_dof
        R = d.xmat[ship.hull_id].reshape(3, 3)
        r = ship.points_b
        groups = ship.point_groups

        def put(name, idx, F_b, M_b):
            F_flu = np.atleast_2d(F_b) * _FLIP
            M_flu = np.atleast_2d(M_b) * _FLIP
            r_flu = np.atleast_2d(r[idx]) * _FLIP
            out[name][a:a + 3] += R @ F_flu.sum(0)
            out[name][a + 3:a + 6] += (np.cross(r_flu, F_flu) + M_flu).sum(0)

        rot = [i for i, g in enumerate(groups) if g == "rotor"]
        prp = [i for i, g in enumerate(groups) if g == "propeller"]
        tl = [i for i, g in enumerate(groups) if g == "tail"]
        put("hull", [0], L.force_b[0], L.moment_b[0])
        put("tail", tl, L.force_b[tl], L.moment_b[tl])
        if ship.enable["rotors"] and L.rotor is not None:
            put("rotors", rot, L.rotor.force_b, L.rotor.moment_b)
            put("propellers", prp, L.propeller.force_b, L.propeller.moment_b)
            put("parasite drag", prp, L.force_b[prp] - L.propeller.force_b,
                L.moment_b[prp] - L.propeller.moment_b)
        else:
            put("parasite drag", prp, L.force_b[prp], L.moment_b[prp])
        pay = [i for i, g in enumerate(groups) if g == "payload"]
        if pay:
            put("payload aero", pay, L.force_b[pay], L.moment_b[pay])
    if ship.payload_free:
        b = ship.payload_dof
        if ship.enable["aero"] and L.payload_force_b is not None:
            Rp = d.xmat[ship.payload_id].reshape(3, 3)
            out["payload aero"][b:b + 3] += Rp @ (np.asarray(L.payload_force_b) * _FLIP)
            out["payload aero"][b + 3:b + 6] += np.asarray(L.payload_moment_b) * _FLIP
        if L.cable_tension is not None:
            ids = ship.cable_ids
            J = d.ten_J.reshape(m.ntendon, nv)[ids]
            out["cables"] -= np.asarray(L.cable_tension) @ J
    return out


def component_jacobians(lin: LinearModel, ship, eps: float = 1e-6) -> dict[str, np.ndarray]:
    """Each component's share of the system matrix, in the paper's states.

    ``A_k = G [[0, 0], [(M + M_added)^-1 dQ_k/dq, (M + M_added)^-1 dQ_k/dv]] G^-1``
    with ``Q_k`` the generalized force of component ``k`` (hull with its
    apparent-mass velocity terms, tail, rotors, propellers, parasite drag,
    payload aerodynamics, cables), differenced at the operating point. The
    remainder ``"inertia, gravity, buoyancy" = A - sum(A_k)`` holds the
    kinematics, gravity and buoyancy and the inertial (Coriolis,
    mass-matrix) terms. With rotor states (MuJoCo activations: [drive_train], [rotor]
    flapping) the components' forces are differenced in them too, and their own rows
    (the states' dynamics) are the part ``"rotor states"``. The parts add up to
    ``lin.A_full`` exactly.

    Parameters
    ----------
    lin : LinearModel
        From :func:`linearize` on ``ship`` (SI).
    ship : Airship
        At the operating point of ``lin`` (re-applied if ``lin`` has one).

    Returns
    -------
    dict
        Component name -> (n, n) matrix over ``lin.all_states``.
    """
    if lin.units != "SI":
        raise ValueError("component_jacobians needs the SI model")
    if lin.operating_point is not None:
        apply_operating_point(lin.operating_point, ship)
    m, d = ship.model, ship.data
    nv, na = m.nv, m.na
    n = 2 * nv + na
    mujoco.mj_forward(m, d)
    Minv = augmented_mass_inverse(ship)
    q0, v0, a0 = d.qpos.copy(), d.qvel.copy(), d.act.copy()
    J = {k: np.zeros((nv, n)) for k in COMPONENTS}
    try:
        for j in range(n):
            res = []
            for sgn in (1.0, -1.0):
                d.qpos[:] = q0
                d.qvel[:] = v0
                d.act[:] = a0
                if j < nv:
                    dq = np.zeros(nv)
                    dq[j] = sgn * eps
                    mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
                elif j < 2 * nv:
                    d.qvel[j - nv] += sgn * eps
                else:
                    d.act[j - 2 * nv] += sgn * eps
                mujoco.mj_forward(m, d)
                res.append(_group_forces(ship))
            for k in COMPONENTS:
                J[k][:, j] = (res[0][k] - res[1][k]) / (2 * eps)
    finally:
        d.qpos[:] = q0
        d.qvel[:] = v0
        d.act[:] = a0
        mujoco.mj_forward(m, d)
    G = lin.tangent[2]
    H = np.linalg.inv(G)
    out = {}
    total = np.zeros_like(lin.A_full)
    for k in COMPONENTS:
        if not np.any(J[k]):
            continue
        At = np.zeros((n, n))
        At[nv:2 * nv, :] = Minv @ J[k]
        out[k] = G @ At @ H
        total += out[k]
    if na:
        At = np.zeros((n, n))
        At[2 * nv:, :] = lin.tangent[0][2 * nv:, :]
        out["rotor states"] = G @ At @ H
        total += out["rotor states"]
    out["inertia, gravity, buoyancy"] = lin.A_full - total
    return out
