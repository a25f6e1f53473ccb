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

from dataclasses import dataclass, field, replace
from typing import Iterable, Sequence

import mujoco
import numpy as np

from hla_mj.core import units
from hla_mj.core.frames import S, euler_from_R
from hla_mj.vehicle.mjcf import CTRL_NAMES

__all__ = ["continuous_jacobians", "linearize", "LinearModel", "state_map", "HULL_STATES",
           "PAYLOAD_STATES", "FLIGHT_STATES", "LONGITUDINAL_STATES", "LATERAL_STATES",
           "PAYLOAD_LONGITUDINAL_STATES", "PAYLOAD_LATERAL_STATES", "INPUT_GROUPS",
           "STATE_UNITS", "component_jacobians", "augmented_mass_inverse", "state_names",
           "state_map_jacobian", "COMPONENTS", "apply_operating_point"]

_FLIP = np.array([1.0, -1.0, -1.0])

#: Hull (vehicle) states, in order.
HULL_STATES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "x", "y", "h")
#: Slung-payload states, in order.
PAYLOAD_STATES = ("u_p", "v_p", "w_p", "p_p", "q_p", "r_p", "phi_p", "theta_p", "psi_p",
                  "x_p", "y_p", "z_p")
#: The nine flight-dynamics states of the vehicle (no position).
FLIGHT_STATES = HULL_STATES[:9]
LONGITUDINAL_STATES = ("u", "w", "q", "theta")
LATERAL_STATES = ("v", "p", "r", "phi", "psi")
PAYLOAD_LONGITUDINAL_STATES = ("u_p", "w_p", "q_p", "theta_p", "x_p", "z_p")
PAYLOAD_LATERAL_STATES = ("v_p", "p_p", "r_p", "phi_p", "psi_p", "y_p")
#: Input groups (names of ``ctrl`` channels).
INPUT_GROUPS = {"commands": CTRL_NAMES[0:6], "controls": CTRL_NAMES[6:22],
                "gusts": CTRL_NAMES[22:28], "all": CTRL_NAMES}

_KIND = {"u": "vel", "v": "vel", "w": "vel", "p": "rate", "q": "rate", "r": "rate",
         "phi": "ang", "theta": "ang", "psi": "ang", "x": "pos", "y": "pos", "h": "pos"}
#: SI unit of each state.
STATE_UNITS = {s + suf: {"vel": "m/s", "rate": "rad/s", "ang": "rad", "pos": "m"}[_KIND[s]]
               for s in _KIND for suf in ("", "_p")}
STATE_UNITS.pop("h_p")
STATE_UNITS["z_p"] = "m"
_PAPER_SCALE = {"m/s": 1.0 / units.FT, "rad/s": 1.0 / units.DEG, "rad": 1.0 / units.DEG,
                "m": 1.0 / units.FT}
_PAPER_UNIT = {"m/s": "ft/s", "rad/s": "deg/s", "rad": "deg", "m": "ft"}


def continuous_jacobians(model: mujoco.MjModel, data: mujoco.MjData, eps: float = 1e-6,
                         dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time ``A`` (2nv x 2nv) and ``B`` (2nv x nu) at the current state.

    States are MuJoCo's tangent-space positions (free joints: 3 world
    positions and 3 rotation-vector components in the body frame) and
    velocities ``qvel``; inputs are ``ctrl``.

    Parameters
    ----------
    model, data : MuJoCo model and data at the operating point.
    eps : float
        Finite-difference perturbation (centred differences).
    dt : float, optional
        Step used for differencing (default: the model's timestep). The
        result does not depend on it beyond finite-difference rounding.
    """
    if model.na:
        raise NotImplementedError("activation states are not supported by this linearization")
    nv, nu = model.nv, model.nu
    saved_int, saved_dt = model.opt.integrator, model.opt.timestep
    state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
    state = np.zeros(mujoco.mj_stateSize(model, state_spec))
    mujoco.mj_getState(model, data, state, state_spec)
    Ad = np.zeros((2 * nv, 2 * nv))
    Bd = np.zeros((2 * nv, nu))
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
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :nv] = Ad[nv:, :nv] / h
    A[nv:, nv:] = (Ad[nv:, nv:] - np.eye(nv)) / h
    B = np.zeros((2 * nv, nu))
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
    """``G = dy/d(dq, qvel)`` at the ship's current state (n x 2nv), centred differences."""
    names = state_names(ship)
    return tangent_jacobian(ship.model, ship.data, lambda q, v: state_map(ship, q, v),
                            _angle_rows(names), eps)


# --------------------------------------------------------------------------- the model
def _resolve_inputs(inputs) -> tuple[str, ...]:
    if isinstance(inputs, str):
        inputs = (inputs,)
    out: list[str] = []
    for it in inputs:
        if it in INPUT_GROUPS:
            out += INPUT_GROUPS[it]
        elif it in CTRL_NAMES:
            out.append(it)
        else:
            raise ValueError(f"inputs: {it!r} is neither an input group {list(INPUT_GROUPS)} "
                             f"nor a ctrl channel of hla_mj.vehicle.mjcf.CTRL_NAMES")
    return tuple(dict.fromkeys(out))


@dataclass
class LinearModel:
    """A continuous-time linear model in the paper's states (SI unless converted).

    Attributes
    ----------
    A_full : ndarray (n, n)
        System matrix of all states of the configuration (``all_states``).
    B_full : ndarray (n, 28)
        Input matrix of all ``ctrl`` channels (``hla_mj.vehicle.mjcf.CTRL_NAMES``).
    all_states : tuple of str
    states : tuple of str
        The selection this model presents (``A``, ``B``, ``ss``).
    inputs : tuple of str
        The selected inputs.
    config : str
    airspeed : float
        Trim airspeed of the vehicle c.g. (payload-only: of the payload), m/s.
    cg_b : ndarray (3,)
        Vehicle c.g. from the hull c.v., body axes FRD, m.
    units : {"SI", "paper"}
    operating_point : OperatingPoint or None
    tangent : (A_mj, B_mj, G)
        MuJoCo tangent-space matrices and the change of coordinates.
    timestep : float
        Step of the finite differencing, s.
    ref_length : float
        Half the hull length, m (scales translations for mode naming).
    payload_ref_length : float
        Sling drop (hull attach points to payload c.g., vertical), m.
    """
    A_full: np.ndarray
    B_full: np.ndarray
    all_states: tuple
    states: tuple
    inputs: tuple
    config: str
    airspeed: float
    cg_b: np.ndarray
    units: str = "SI"
    operating_point: object = None
    tangent: tuple = field(default=None, repr=False)
    timestep: float = float("nan")
    ref_length: float = 36.6
    payload_ref_length: float = 10.0

    # selections --------------------------------------------------------------
    def _idx(self, names: Iterable[str]) -> list[int]:
        missing = [n for n in names if n not in self.all_states]
        if missing:
            raise ValueError(f"states: {missing} not in this model's states {list(self.all_states)}")
        return [self.all_states.index(n) for n in names]

    @property
    def A(self) -> np.ndarray:
        """System matrix of the selected states (n_s x n_s)."""
        i = self._idx(self.states)
        return self.A_full[np.ix_(i, i)]

    @property
    def B(self) -> np.ndarray:
        """Input matrix of the selected states and inputs (n_s x n_i)."""
        i = self._idx(self.states)
        j = [CTRL_NAMES.index(n) for n in self.inputs]
        return self.B_full[np.ix_(i, j)]

    def submodel(self, states: Sequence[str] | None = None, inputs=None) -> "LinearModel":
        """The same model presenting other states (a truncation) and inputs."""
        st = tuple(states) if states is not None else self.states
        self._idx(st)
        inp = _resolve_inputs(inputs) if inputs is not None else self.inputs
        return replace(self, states=st, inputs=inp)

    def system(self, states: Sequence[str] | None = None, inputs=None,
               outputs: Sequence[str] | None = None) -> "control.StateSpace":
        """A ``control.StateSpace`` of chosen states, inputs and outputs (default: states).

        Parameters
        ----------
        states : sequence of str, optional
            State names (default: this model's selection). A subset is a
            truncation: couplings to the dropped states are ignored.
        inputs : str or sequence of str, optional
            Input group(s) (``"commands"``, ``"controls"``, ``"gusts"``,
            ``"all"``) or ``ctrl`` channel names.
        outputs : sequence of str, optional
            Output states (``C`` picks them; ``D = 0``).
        """
        import control
        sub = self.submodel(states, inputs)
        A, B = sub.A, sub.B
        outs = tuple(outputs) if outputs is not None else sub.states
        C = np.zeros((len(outs), len(sub.states)))
        for k, o in enumerate(outs):
            if o not in sub.states:
                raise ValueError(f"outputs: {o!r} is not a state of the system {list(sub.states)}")
            C[k, sub.states.index(o)] = 1.0
        D = np.zeros((len(outs), len(sub.inputs)))
        return control.ss(A, B, C, D, states=list(sub.states), inputs=list(sub.inputs),
                          outputs=list(outs))

    @property
    def ss(self):
        """The selected states and inputs as a ``control.StateSpace`` (outputs = states)."""
        return self.system()

    @property
    def commands(self):
        """Selected states driven by the six mixer commands (rad)."""
        return self.system(inputs="commands")

    @property
    def controls(self):
        """Selected states driven by the 16 direct LPU controls (rad)."""
        return self.system(inputs="controls")

    @property
    def gusts(self):
        """Selected states driven by the gusts at hull and tail (m/s, body axes)."""
        return self.system(inputs="gusts")

    def _decoupled(self, hull: tuple, payload: tuple) -> tuple:
        st = tuple(s for s in hull if s in self.all_states)
        st += tuple(s for s in payload if s in self.all_states)
        return st

    @property
    def longitudinal_states(self) -> tuple:
        return self._decoupled(LONGITUDINAL_STATES, PAYLOAD_LONGITUDINAL_STATES)

    @property
    def lateral_states(self) -> tuple:
        return self._decoupled(LATERAL_STATES, PAYLOAD_LATERAL_STATES)

    def longitudinal(self, inputs=None, outputs=None):
        """Decoupled 3-DOF longitudinal model (u, w, q, theta; slung: with the payload's)."""
        return self.system(self.longitudinal_states, inputs, outputs)

    def lateral(self, inputs=None, outputs=None):
        """Decoupled lateral-directional model (v, p, r, phi, psi; slung: with the payload's)."""
        return self.system(self.lateral_states, inputs, outputs)

    def _states_for(self, model: str, names: Sequence[str]) -> tuple:
        if model == "full":
            st = self.states
        elif model == "longitudinal":
            st = self.longitudinal_states
        elif model == "lateral":
            st = self.lateral_states
        else:
            raise ValueError(f"model: {model!r} is not 'full', 'longitudinal' or 'lateral'")
        for n in names:
            if n not in st:
                raise ValueError(f"{n!r} is not a state of the {model} model")
        return st

    def transfer_function(self, output: str, input: str, model: str = "full"):
        """SISO ``control.TransferFunction`` from one input to one state.

        Parameters
        ----------
        output : str
            State name (e.g. ``"theta"``).
        input : str
            ``ctrl`` channel (e.g. ``"cmd_surge"``, ``"gust_tail_w"``).
        model : {"full", "longitudinal", "lateral"}
        """
        import warnings

        import control
        st = self._states_for(model, [output])
        sys = self.system(st, (input,), (output,))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")       # scipy's BadCoefficients on ~1e-17 leading terms
            G = control.ss2tf(sys)
        num = np.atleast_1d(np.asarray(G.num[0][0], dtype=float))
        den = np.atleast_1d(np.asarray(G.den[0][0], dtype=float))
        big = max(np.max(np.abs(num)), 1e-300)
        nz = np.flatnonzero(np.abs(num) > 1e-10 * big)
        num = num[nz[0]:] if nz.size else np.zeros(1)
        return control.tf(num, den, inputs=[input], outputs=[output])

    def frequency_response(self, output: str, input: str, omega: np.ndarray,
                           model: str = "full") -> tuple[np.ndarray, np.ndarray]:
        """Magnitude (output unit per input unit) and phase (rad) at ``omega`` (rad/s)."""
        import control
        st = self._states_for(model, [output])
        fr = control.frequency_response(self.system(st, (input,), (output,)), np.asarray(omega))
        return np.squeeze(fr.magnitude), np.squeeze(fr.phase)

    def step_response(self, output: str, input: str, T: np.ndarray, model: str = "full",
                      amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Response of one state to a step of one input (``control.forced_response``).

        Parameters
        ----------
        output, input : str
            State name and ``ctrl`` channel.
        T : array (nt,)
            Times, s, from 0.
        model : {"full", "longitudinal", "lateral"}
        amplitude : float
            Step size in the input's unit (rad or m/s; deg or ft/s in paper units).

        Returns
        -------
        t, y : arrays (nt,)
            Times (s) and the change of the state (its unit).
        """
        import control
        st = self._states_for(model, [output])
        T = np.asarray(T, dtype=float)
        r = control.forced_response(self.system(st, (input,), (output,)), T=T,
                                    U=np.full(len(T), float(amplitude)))
        return np.asarray(r.time), np.squeeze(r.outputs)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the selected system matrix, 1/s."""
        return np.linalg.eigvals(self.A)

    def in_paper_units(self) -> "LinearModel":
        """The same model in ft/s, deg/s, deg, ft (states) and deg, ft/s (inputs)."""
        if self.units == "paper":
            return self
        d = np.array([_PAPER_SCALE[STATE_UNITS[s]] for s in self.all_states])
        e = np.array([1.0 / units.FT if n.startswith("gust") else 1.0 / units.DEG for n in CTRL_NAMES])
        A = (d[:, None] * self.A_full) / d[None, :]
        B = (d[:, None] * self.B_full) / e[None, :]
        return replace(self, A_full=A, B_full=B, units="paper")

    def state_unit(self, name: str) -> str:
        """Unit of a state in this model's unit system."""
        u = STATE_UNITS[name]
        return u if self.units == "SI" else _PAPER_UNIT[u]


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
        Input group(s) or ``ctrl`` channel names (default all 28).
    eps : float
        Finite-difference perturbation of MuJoCo's FD (rad, m, m/s).
    dt : float, optional
        Step used by the finite differencing (default the model's).

    Returns
    -------
    LinearModel
        Holds ``control.StateSpace`` views (``ss``, ``commands``,
        ``controls``, ``gusts``, ``longitudinal()``, ``lateral()``).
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
    A_mj, B_mj = continuous_jacobians(m, d, eps=eps, dt=dt)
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


def apply_operating_point(operating_point, ship) -> None:
    """``operating_point.apply(ship)``, with the air stream of a held hull restored.

    In the ``payload-only`` configuration the hull is fixed and
    :func:`hla_mj.analysis.trim.trim` makes the flight speed a wind past it;
    ``OperatingPoint.apply`` restores only the condition's own wind, so the
    payload would hang in still air. This puts the trim's air stream back
    (the same expression as the trim's).
    """
    operating_point.apply(ship)
    if not ship.hull_free:
        from hla_mj.core.frames import R_from_euler
        from hla_mj.atmosphere.wind import WindField
        c = operating_point.condition
        R_eb = R_from_euler(c.phi, c.theta, c.psi)
        uv0 = np.array([c.speed, c.speed * np.tan(c.sideslip), 0.0])
        ship.set_wind(WindField(c.wind().steady_e - uv0 @ R_eb.T))
        mujoco.mj_forward(ship.model, ship.data)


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
    mass-matrix) terms. The parts add up to ``lin.A_full`` exactly.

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
    nv = m.nv
    mujoco.mj_forward(m, d)
    Minv = augmented_mass_inverse(ship)
    q0, v0 = d.qpos.copy(), d.qvel.copy()
    J = {k: np.zeros((nv, 2 * nv)) for k in COMPONENTS}
    try:
        for j in range(2 * nv):
            res = []
            for sgn in (1.0, -1.0):
                d.qpos[:] = q0
                d.qvel[:] = v0
                if j < nv:
                    dq = np.zeros(nv)
                    dq[j] = sgn * eps
                    mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
                else:
                    d.qvel[j - nv] += sgn * eps
                mujoco.mj_forward(m, d)
                res.append(_group_forces(ship))
            for k in COMPONENTS:
                J[k][:, j] = (res[0][k] - res[1][k]) / (2 * eps)
    finally:
        d.qpos[:] = q0
        d.qvel[:] = v0
        mujoco.mj_forward(m, d)
    G = lin.tangent[2]
    H = np.linalg.inv(G)
    out = {}
    total = np.zeros_like(lin.A_full)
    for k in COMPONENTS:
        if not np.any(J[k]):
            continue
        At = np.zeros((2 * nv, 2 * nv))
        At[nv:, :] = Minv @ J[k]
        out[k] = G @ At @ H
        total += out[k]
    out["inertia, gravity, buoyancy"] = lin.A_full - total
    return out
