"""The flight control system: six loops upstream of the mixer box (the paper's Fig. 3).

The paper's flight control system "exercises control over all 6 deg of hull
motion freedom": one loop per acceleration command point of the mixer
(surge, sway, heave, roll, pitch, yaw). :class:`FlightControlSystem`
implements them, reading sensor values from the simulation and writing the
six mixer commands ``data.ctrl[0:6]`` (rad).

Loops
-----
The pitch loop is the paper's pattern (Sec. II, Flight Control Loops,
Fig. 3): feedback of pitch attitude and body-axis pitch rate, proportional
and integral paths in the forward loop::

    e      = theta_ref - theta
    y      = sat_out( Kp e - Kd q + I )          (loop output, rad)
    dI/dt  = Ki e  (input removed while held),   I = sat_int(I)

The integrator is initialised from the trim (``I(0)`` = the trim command of
the channel), so the loop engages without a transient and holds zero
steady-state attitude error. The output has a user-set limit and the
integral term a separate one (the proportional-plus-rate signal can always
act). On reaching either limit the integrator input is removed until it
changes sign, then restored (the paper's rule; precisely: a hold flag
remembers the limit last reached, +1 upper or -1 lower, and the input is
removed while the flag is set; the flag clears as soon as the input's sign
is opposite to it, i.e. the input no longer drives into that limit).
Roll (phi, p) and yaw
(psi, r; the heading error wrapped to +-180 deg) are alike:
attitude-command / attitude-hold.

Surge, sway and heave hold the trimmed body-axis velocities u, v, w at the
velocity sensor with the same proportional + integral structure (no rate
path); positive heave commands upward acceleration, so its error is
``w - w_ref``. With ``position_hold`` (hover station keeping) the position
error of the sensor point, rotated into the heading frame (forward, right,
down), adds a velocity command ``clip(Kx e_pos, +-limit)``.

Altitude hold (``altitude_hold``, at any speed): the altitude error ``e_h = h_ref - h``
of the velocity sensor point drives two paths, scheduled against airspeed
(``[loops.heave] altitude_gain_ft_s_per_ft``, ``[loops.pitch] altitude_gain_deg_per_ft``,
designed by ``scripts/design_altitude.py``):

* heave: a climb-rate command ``clip(Kh_heave e_h, +-limit)`` added to the body-axis
  ``w`` reference (in place of the position-hold gain ``Kx``; the heave loop itself is
  unchanged), the path that acts in hover;
* pitch: a pitch-attitude offset ``clip(Kh_pitch e_h, +-limit)`` added to the ``theta``
  reference, the path that acts in forward flight: with ``w`` held, the flight path
  follows the attitude (``h' = u sin(theta) - w cos(theta)`` at wings level), so the
  altitude loop through pitch has the kinematic gain ``u Kh_pitch`` and, behind the
  pitch loop's integrator, no steady altitude error.

A body-axis ``w`` hold alone climbs whenever the pitch attitude moves (0.33 deg at
100 ft/s is 0.57 ft/s). Feeding the earth-frame climb rate into the heave loop instead
was tried and rejected: at 100 ft/s it destabilised the closed loop for every heave gain
(heave and pitch couple through the hull's Munk moment), as did altitude through heave
alone beyond about a tenth of the hover position gain.

Gains and limits are scheduled against the measured airspeed (linear
interpolation in tables, held at the end values). Crossfeeds between
channels add ``X (y - y_trim)`` to the commands (``X[j, i]``: command of
channel j per unit loop output of channel i; e.g. roll into yaw for
turning flight). A pilot (or experiment) feed-forward is added last.

Sensors
-------
Three sensors with a location (hull body axes FRD from the c.v.) and an
orientation (roll, pitch, yaw of the sensor axes relative to the hull's):
the attitude sensor measures the Euler angles of its own axes, the rate
sensor the angular velocity in its axes, the velocity sensor the velocity
of its point ``v_o + omega x r`` in its axes (and, for position hold, the
position of that point). The hull is rigid, so the attitude and rate
sensors' locations do not change what they measure (only their
orientation does). The airspeed for the schedules is that of the hull c.v.
relative to the air, from the last force evaluation (an air-data sensor,
gusts included).

Timing
------
:meth:`FlightControlSystem.step` is called before each physics step (or at
each sample instant); it updates at its own sample time (default every
call: every physics step) and holds the commands in between (zero-order
hold).

Closed loop
-----------
:func:`closed_loop_system` interconnects the linear plant of
:func:`hla_mj.analysis.linearize.linearize` with the linear controller (the same
sensor functions, differenced; the integrators as states) using
``control.interconnect`` and returns the closed-loop ``StateSpace`` and its
roots in the paper's notation (``1/T`` for real roots, ``[zeta, omega]``
for oscillatory pairs). :func:`closed_loop_modes` names the closed-loop
roots after the open-loop modes of :func:`hla_mj.analysis.modes.modes` they move
from as the loop gain rises from 0 to 1 (a root locus), and
:func:`closed_loop_analysis` does trim, closed loop and named modes in one
call with the JSON of ``hla-mj modes`` (for its ``--closed-loop`` flag).
:func:`closed_loop_matrix` is the same closed loop by direct algebra, for
design loops (``scripts/design_gains.py``).

Units: SI inside (rad, m/s, m); the controller file
(``models/<vehicle>/controller.toml``) is in the paper's units with the unit
in every key; see :func:`load_controller`.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Mapping

import mujoco
import numpy as np

from hla_mj.control.controller_file import CHANNELS, MEASUREMENTS, REFERENCES, FCSParams, load_controller
from hla_mj.core import units
from hla_mj.core.validation import ParameterError

__all__ = ["FlightControlSystem", "controller_matrices"]


_FLIP = np.array([1.0, -1.0, -1.0])
_VEL_SIGN = np.array([1.0, 1.0, -1.0])  # heave: positive command = upward (-w)


# ----------------------------------------------------------------------------- sensors
class _Geometry:
    """Index and sensor geometry of one ship (MuJoCo FLU axes inside)."""

    def __init__(self, ship, params: FCSParams):
        if not ship.hull_free:
            raise ValueError("the flight control system needs a free hull (not 'payload-only')")
        m = ship.model
        self.qa = int(m.jnt_qposadr[m.body_jntadr[ship.hull_id]])
        self.a = int(ship.hull_dof)
        s = params.sensors
        self.R_att = s["attitude"].R                # sensor -> body (FRD)
        self.R_rate_T = s["rate"].R.T
        self.R_vel_T = s["velocity"].R.T
        pv = s["velocity"].position_b
        self.r_vel = (ship.cg_flu * _FLIP) if pv is None else np.asarray(pv, dtype=float)  # FRD
        self.R_buf = np.zeros(9)
        #: everything above as one array (the compiled sensors read it; slots _G_*)
        self.packed = np.concatenate([[self.qa, self.a], np.asarray(self.R_att, float).ravel(),
                                      np.asarray(self.R_rate_T, float).ravel(),
                                      np.asarray(self.R_vel_T, float).ravel(), self.r_vel])


def _measure(g: _Geometry, qpos: np.ndarray, qvel: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Sensor values (12,) in :data:`MEASUREMENTS` order, SI (the compiled :func:`_measure_py`)."""
    _compiled()[0](g.packed, qpos, qvel, out, g.R_buf)
    return out


#: Slots of a :class:`_Geometry`'s packed array (the compiled update reads it).
_G_QA, _G_A, _G_R_ATT, _G_R_RATE_T, _G_R_VEL_T, _G_R_VEL, _G_SIZE = 0, 1, 2, 11, 20, 29, 32
#: Slots of the internals' flat array (the views of ``FlightControlSystem.internals``).
_I = {"error": (0, 6), "proportional": (6, 6), "integrator": (12, 6), "output": (18, 6),
      "command": (24, 6), "hold": (30, 6), "output_saturated": (36, 6), "integrator_limited": (42, 6),
      "velocity_command": (48, 3), "measurement": (51, 12), "airspeed": (63, 1), "time": (64, 1),
      "load_feedforward": (65, 1), "altitude_pitch_offset": (66, 1)}
_I_SIZE = 67
#: Number of measurements (:data:`MEASUREMENTS`).
NM = len(MEASUREMENTS)
#: Slots of the settings array: position hold (0/1), integration interval (s), number of
#: reference steps applied so far, altitude hold (0/1).
_C_HOLD, _C_DT, _C_STEP, _C_ALT = 0, 1, 2, 3


def _quat2mat_py(q, R):        # pragma: no cover (compiled)
    """MuJoCo's ``mju_quat2Mat`` (row-major), term by term."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    if q0 == 1.0 and q1 == 0.0 and q2 == 0.0 and q3 == 0.0:
        for k in range(9):
            R[k] = 0.0
        R[0] = R[4] = R[8] = 1.0
        return
    q00, q01, q02, q03 = q0 * q0, q0 * q1, q0 * q2, q0 * q3
    q11, q12, q13 = q1 * q1, q1 * q2, q1 * q3
    q22, q23, q33 = q2 * q2, q2 * q3, q3 * q3
    R[0] = q00 + q11 - q22 - q33
    R[4] = q00 - q11 + q22 - q33
    R[8] = q00 - q11 - q22 + q33
    R[1] = 2.0 * (q12 - q03)
    R[2] = 2.0 * (q13 + q02)
    R[3] = 2.0 * (q12 + q03)
    R[5] = 2.0 * (q23 - q01)
    R[6] = 2.0 * (q13 - q02)
    R[7] = 2.0 * (q23 + q01)


def _measure_py(G, qpos, qvel, out, Rb):        # pragma: no cover (compiled)
    """The three sensors of one state (see the module notes) into ``out`` (12,)."""
    qa, a = int(G[_G_QA]), int(G[_G_A])
    _quat2mat_c(qpos[qa + 3:qa + 7], Rb)
    # R: body FRD -> NED (S R_mj S elementwise)
    R = np.empty((3, 3))
    for i in range(3):
        fi = 1.0 if i == 0 else -1.0
        for j in range(3):
            fj = 1.0 if j == 0 else -1.0
            R[i, j] = Rb[3 * i + j] * fi * fj
    w0, w1, w2 = qvel[a + 3], -qvel[a + 4], -qvel[a + 5]
    u0, u1, u2 = qvel[a], -qvel[a + 1], -qvel[a + 2]
    vo = np.empty(3)
    for j in range(3):
        vo[j] = u0 * R[0, j] + u1 * R[1, j] + u2 * R[2, j]
    r0, r1, r2 = G[_G_R_VEL], G[_G_R_VEL + 1], G[_G_R_VEL + 2]
    vp = np.empty(3)
    vp[0] = vo[0] + (w1 * r2 - w2 * r1)
    vp[1] = vo[1] + (w2 * r0 - w0 * r2)
    vp[2] = vo[2] + (w0 * r1 - w1 * r0)
    Rs = np.empty((3, 3))                           # attitude-sensor axes -> NED
    for i in range(3):
        for j in range(3):
            Rs[i, j] = R[i, 0] * G[_G_R_ATT + j] + R[i, 1] * G[_G_R_ATT + 3 + j] + R[i, 2] * G[_G_R_ATT + 6 + j]
    out[0] = math.atan2(Rs[2, 1], Rs[2, 2])
    out[1] = -math.asin(max(-1.0, min(1.0, Rs[2, 0])))
    out[2] = math.atan2(Rs[1, 0], Rs[0, 0])
    w = (w0, w1, w2)
    for i in range(3):
        out[3 + i] = (G[_G_R_RATE_T + 3 * i] * w[0] + G[_G_R_RATE_T + 3 * i + 1] * w[1]
                      + G[_G_R_RATE_T + 3 * i + 2] * w[2])
        out[6 + i] = (G[_G_R_VEL_T + 3 * i] * vp[0] + G[_G_R_VEL_T + 3 * i + 1] * vp[1]
                      + G[_G_R_VEL_T + 3 * i + 2] * vp[2])
    x0 = qpos[qa] + (R[0, 0] * r0 + R[0, 1] * r1 + R[0, 2] * r2)     # NED position of the sensor point
    x1 = -qpos[qa + 1] + (R[1, 0] * r0 + R[1, 1] * r1 + R[1, 2] * r2)
    x2 = -qpos[qa + 2] + (R[2, 0] * r0 + R[2, 1] * r1 + R[2, 2] * r2)
    out[9] = x0
    out[10] = x1
    out[11] = -x2
    return out


def _sign(x):        # pragma: no cover (compiled)
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _update_py(t, qpos, qvel, va, G, bp, table, en, C, ref, ref0, st_t, st_idx, st_val, st_rel,
               I, y0, pilot, Rb):        # pragma: no cover (compiled)
    """One update of the six loops at time ``t`` (s), airspeed ``va`` (m/s): the paper's
    Fig. 3 pattern (see the module notes), into the internals ``I``.

    ``G`` the sensor geometry, ``bp``/``table`` the schedule (airspeeds, packed rows),
    ``en`` the loops closed (1/0), ``C`` the settings (:data:`_C_HOLD` ...), ``ref``/``ref0``
    the references now and at trim, ``st_*`` the scheduled reference steps (time order),
    ``y0`` the trim commands, ``pilot`` the feed-forward, ``Rb`` scratch (9).
    """
    i = int(C[_C_STEP])
    while i < st_t.size and st_t[i] <= t + 1e-9:
        j = st_idx[i]
        ref[j] = st_val[i] + (ref0[j] if st_rel[i] != 0.0 else 0.0)
        i += 1
    C[_C_STEP] = i
    m = I[51:63]
    _measure_c(G, qpos, qvel, m, Rb)
    I[63] = va
    # the schedule row at the airspeed (controller_file._interp_rows)
    n = bp.size
    nc = table.shape[1]
    row = np.empty(nc)
    if n == 1 or va <= bp[0]:
        row[:] = table[0]
    elif va >= bp[n - 1]:
        row[:] = table[n - 1]
    else:
        k = np.searchsorted(bp, va) - 1
        f = (va - bp[k]) / (bp[k + 1] - bp[k])
        for c in range(nc):
            row[c] = table[k, c] * (1.0 - f) + table[k + 1, c] * f
    vc = I[48:51]
    for c in range(3):
        vc[c] = ref[c]
    alt = C[_C_ALT] != 0.0
    if C[_C_HOLD] != 0.0 or alt:
        dn, de, dh = ref[6] - m[9], ref[7] - m[10], ref[8] - m[11]
        co, si = math.cos(m[2]), math.sin(m[2])
        pe = (co * dn + si * de, co * de - si * dn, -dh)
        for c in range(3):
            if C[_C_HOLD] != 0.0 or c == 2:
                vlim = row[48 + c]
                k = row[54 + c] if (alt and c == 2) else row[18 + c]   # altitude hold: Kh
                vc[c] += min(max(k * pe[c], -vlim), vlim)
    e = I[0:6]
    e[0] = vc[0] - m[6]
    e[1] = vc[1] - m[7]
    e[2] = -(vc[2] - m[8])          # heave: positive command = upward (-w)
    for c in range(3):
        e[3 + c] = ref[3 + c] - m[c]
    if alt:                         # altitude hold's pitch path: an attitude offset
        th = row[58] * (ref[8] - m[11])
        if row[52] > 0.0:
            th = min(max(th, -row[52]), row[52])
        I[66] = th
        e[4] += th
    e[5] = (e[5] + math.pi) % (2.0 * math.pi) - math.pi
    dt_i = C[_C_DT]
    for c in range(6):
        P = row[c] * e[c]
        if c >= 3:
            P -= row[6 + c] * m[c]
        I[6 + c] = P
        Iv = I[12 + c]
        raw = P + Iv
        y = min(max(raw, row[24 + c]), row[30 + c])
        sat = _sign_c(raw - y)
        I[36 + c] = sat
        # the paper's rule: on a limit the integrator input is removed until it changes sign
        inp = row[12 + c] * e[c] * en[c]
        hold = sat if sat != 0.0 else I[30 + c]
        if _sign_c(inp) == -hold:
            hold = 0.0
        if hold == 0.0:
            Iv += inp * dt_i
        Ic = min(max(Iv, row[36 + c]), row[42 + c])
        lim = _sign_c(Iv - Ic)
        I[42 + c] = lim
        if lim != 0.0:
            hold = lim
        I[30 + c] = hold
        I[12 + c] = Ic
        I[18 + c] = y if en[c] != 0.0 else y0[c]
    for c in range(6):
        acc = 0.0
        for j in range(6):
            acc += row[60 + 6 * c + j] * (I[18 + j] - y0[j])
        I[24 + c] = I[18 + c] + acc + pilot[c]
    I[64] = t


_COMPILED: list = []
#: The compiled functions the compiled code calls by these names (bound by :func:`_compiled`).
_quat2mat_c = _sign_c = _measure_c = None


def _compiled():
    """(measure, update) compiled by numba (cached per machine) at the first use: the one
    implementation of the sensors and the loops, called from Python by
    :class:`FlightControlSystem` and from the compiled run loop
    (:mod:`hla_mj.experiments.run_loop`) alike. A process that never flies the FCS does
    not import numba."""
    if not _COMPILED:
        from numba import njit
        g = globals()
        jit = njit(cache=True, error_model="numpy")
        g["_quat2mat_c"] = jit(_quat2mat_py)
        g["_sign_c"] = jit(_sign)
        g["_measure_c"] = jit(_measure_py)
        _COMPILED[:] = [g["_measure_c"], jit(_update_py)]
    return _COMPILED


# ----------------------------------------------------------------------------- the controller
class FlightControlSystem:
    """Six loops upstream of the mixer (the paper's Fig. 3 pattern in every axis).

    Parameters
    ----------
    params : FCSParams, str or Path, optional
        Parameters or a controller file; default the ``controller.toml``
        beside the ship's (or the built-in) vehicle file.
    ship : Airship, optional
        The vehicle to fly (also settable by :meth:`reset`).
    position_hold : bool, optional
        Override the file's station-keeping setting.
    altitude_hold : bool, optional
        Override the file's altitude-hold setting (altitude through the heave and pitch
        loops; see the module notes).
    sample_time : float, optional
        Override the file's update interval, s (0: every call).

    Attributes
    ----------
    params : FCSParams
    sample_time : float
        Update interval, s (0: every call). The experiment runner reads it.
    reference : ndarray (9,)
        Current references, SI, :data:`REFERENCES` order (set from the trim by
        :meth:`reset`; change with :meth:`set_reference` or
        :meth:`add_reference_step`).
    internals : dict of ndarray
        Current values, SI, updated in place at every update: ``error`` (6;
        rad or m/s), ``proportional`` (6; the Kp e - Kd rate signal, rad),
        ``integrator`` (6, rad), ``output`` (6, loop outputs after the limit,
        rad), ``command`` (6, written to ``ctrl[0:6]``, rad), ``hold`` (6; +1
        / -1 integrator input removed at an upper / lower limit, 0 active),
        ``output_saturated`` (6; +1 / -1 / 0), ``integrator_limited`` (6;
        +1 / -1 / 0), ``velocity_command`` (3, m/s, including the position
        loops and the altitude hold), ``measurement`` (12, :data:`MEASUREMENTS`),
        ``altitude_pitch_offset`` (1, rad, the altitude hold's pitch path), ``reference``
        (9), ``airspeed`` (1, m/s), ``time`` (1, s, of the last update).

    Examples
    --------
    >>> from hla_mj import Airship, units
    >>> from hla_mj.analysis.trim import trim
    >>> from hla_mj.control.fcs import FlightControlSystem
    >>> ship = Airship(config="unloaded")
    >>> op = trim(ship, speed=44 * units.FT); op.apply(ship)
    >>> fcs = FlightControlSystem(ship=ship); fcs.reset(op)
    >>> fcs.add_reference_step(5.0, theta=2 * units.DEG, relative=True)
    >>> for _ in range(1000):                         # doctest: +SKIP
    ...     fcs.step(ship); ship.step()
    """

    def __init__(self, params: FCSParams | str | Path | None = None, ship=None, *,
                 position_hold: bool | None = None, sample_time: float | None = None,
                 load_feedforward: bool = False, altitude_hold: bool | None = None):
        if params is None:
            params = load_controller(vehicle=ship.vehicle if ship is not None else None)
        elif isinstance(params, (str, Path)):
            params = load_controller(params)
        if position_hold is not None:
            params = params.with_changes(position_hold=bool(position_hold))
        if altitude_hold is not None:
            params = params.with_changes(altitude_hold=bool(altitude_hold))
        if sample_time is not None:
            if not sample_time >= 0.0:
                raise ParameterError(f"sample_time: expected >= 0 s, got {sample_time!r}")
            params = params.with_changes(sample_time=float(sample_time))
        self.params = params
        self.sample_time = float(params.sample_time)
        self._table = params.packed()
        self._bp = np.asarray(params.airspeed, dtype=float)
        self._en = np.asarray(params.enabled, dtype=bool)
        self._en_f = self._en.astype(float)
        self.ship = None
        self._geo = None
        self.reference = np.zeros(9)
        self._ref0 = np.zeros(9)
        self._steps: list[tuple[float, np.ndarray, np.ndarray, bool]] = []
        #: the internals as one array (the compiled update writes it); ``internals`` are views
        self._state = np.zeros(_I_SIZE)
        self.internals: dict[str, np.ndarray] = {k: self._state[a:a + n] for k, (a, n) in _I.items()}
        self.internals["reference"] = self.reference
        #: position hold, integration interval, reference steps applied, altitude hold (_C_*)
        self._settings = np.zeros(4)
        self._steps_packed = (np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
        self._y0 = np.zeros(6)
        self._t_next = -math.inf
        self._dt = 0.0
        self._pilot = np.zeros(6)
        #: Hook-load feed-forward into the heave loop (see :meth:`_load_feedforward`).
        self.load_feedforward = bool(load_feedforward)
        self._hook0 = 0.0
        self._dF_dheave = 0.0
        if ship is not None:
            self.bind(ship)

    # ------------------------------------------------------------------ set-up
    def bind(self, ship) -> None:
        """Attach to a ship (its indices and c.g. for the sensors)."""
        self.ship = ship
        self._geo = _Geometry(ship, self.params)
        self._dt = float(ship.model.opt.timestep)
        self._settings[_C_HOLD] = float(bool(self.params.position_hold))
        self._settings[_C_ALT] = float(bool(self.params.altitude_hold))
        self._settings[_C_DT] = max(self.sample_time, self._dt)   # a step longer than the sample

    def measure(self, ship=None, qpos: np.ndarray | None = None, qvel: np.ndarray | None = None
                ) -> np.ndarray:
        """Sensor values (12,), SI, :data:`MEASUREMENTS` order, of a state (default the ship's)."""
        ship = ship if ship is not None else self.ship
        g = self._geo if (ship is self.ship and self._geo is not None) else _Geometry(ship, self.params)
        d = ship.data
        return _measure(g, d.qpos if qpos is None else qpos, d.qvel if qvel is None else qvel,
                        np.zeros(NM))

    def gains(self, airspeed: float) -> dict:
        """Scheduled gains and limits at an airspeed (m/s), SI (see :meth:`FCSParams.at`)."""
        return self.params.at(airspeed)

    def reset(self, *args, **kw) -> None:
        """Initialise at an operating point: references and integrators from the trim.

        Accepts ``reset(operating_point)``, ``reset(ship, operating_point)``
        (the experiment runner's order), ``reset(operating_point, ship)`` or
        keywords ``operating_point=``, ``ship=``. Without an operating point
        the ship's current state and commands are the trim. The ship is not
        moved: apply the point to it first (``op.apply(ship)``).

        The references become the sensor readings at the trim (so every
        error is exactly zero there, whatever the sensor location and
        orientation), each integrator the channel's trim command (so the
        output equals the trim command), the hold flags are cleared and
        the scheduled reference steps rewound.
        """
        op, ship = kw.pop("operating_point", None), kw.pop("ship", None)
        if kw:
            raise TypeError(f"reset: unexpected keyword(s) {sorted(kw)}")
        for a in args:
            if hasattr(a, "model") and hasattr(a, "data"):
                ship = a
            elif hasattr(a, "commands") and hasattr(a, "qpos"):
                op = a
            elif a is not None:
                raise TypeError(f"reset: expected an Airship or an OperatingPoint, got {type(a).__name__}")
        if ship is not None and ship is not self.ship:
            self.bind(ship)
        if self.ship is None:
            raise ValueError("reset: no ship (pass it, or give it to the constructor)")
        d = self.ship.data
        trim_cmd = np.array(op.commands if op is not None else d.ctrl[0:6], dtype=float)
        I = self.internals
        _measure(self._geo, d.qpos, d.qvel, I["measurement"])
        m = I["measurement"]
        self._ref0[:] = np.concatenate([m[6:9], m[0:3], m[9:12]])
        self.reference[:] = self._ref0
        self._settings[_C_STEP] = 0.0
        I["airspeed"][0] = self._airspeed()
        I["load_feedforward"][0] = 0.0
        if self.load_feedforward:
            self._hook0, self._dF_dheave = self.ship.hook_load(), self._heave_force_derivative(trim_cmd[2])
        s = self.params.at(I["airspeed"][0])
        lo, hi = s["int_lo"], s["int_hi"]
        out = (trim_cmd < lo - 1e-12) | (trim_cmd > hi + 1e-12)
        out_o = (trim_cmd < s["out_lo"] - 1e-12) | (trim_cmd > s["out_hi"] + 1e-12)
        for j in np.flatnonzero((out | out_o) & self._en):
            warnings.warn(f"fcs: the trim {CHANNELS[j]} command {trim_cmd[j] / units.DEG:.2f} deg is "
                          f"outside the {'integrator' if out[j] else 'output'} limits of the loop at "
                          f"{I['airspeed'][0] / units.FT:.1f} ft/s: the loop will not hold the trim",
                          stacklevel=2)
        I["integrator"][:] = np.clip(trim_cmd, lo, hi)
        I["integrator"][~self._en] = trim_cmd[~self._en]
        self._y0[:] = trim_cmd
        for k in ("error", "proportional", "hold", "output_saturated", "integrator_limited"):
            I[k][:] = 0.0
        I["output"][:] = trim_cmd
        I["command"][:] = trim_cmd
        I["velocity_command"][:] = self.reference[0:3]
        I["time"][0] = d.time
        self._pilot[:] = 0.0
        self._t_next = -math.inf

    def _airspeed(self) -> float:
        v = self.ship.loads.v_rel_b[0]
        return math.sqrt(float(v @ v))

    # ------------------------------------------------------------------ commands
    def _ref_index(self, kw: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        bad = [k for k in kw if k not in REFERENCES]
        if bad:
            raise ParameterError(f"reference: {bad} not in {list(REFERENCES)}")
        idx = np.array([REFERENCES.index(k) for k in kw], dtype=int)
        return idx, np.array([float(v) for v in kw.values()])

    def set_reference(self, relative: bool = False, **values: float) -> None:
        """Set references now (SI: m/s, rad, m); ``relative``: as changes from the trim values."""
        idx, val = self._ref_index(values)
        self.reference[idx] = val + (self._ref0[idx] if relative else 0.0)

    def add_reference_step(self, t: float, relative: bool = False, **values: float) -> None:
        """Schedule a reference step at time ``t`` (s) (SI values; ``relative`` to the trim).

        Example: ``fcs.add_reference_step(5.0, theta=math.radians(2), relative=True)``.
        """
        idx, val = self._ref_index(values)
        self._steps.append((float(t), idx, val, bool(relative)))
        self._steps.sort(key=lambda s: s[0])
        self._pack_steps()

    def clear_reference_steps(self) -> None:
        """Forget the scheduled reference steps."""
        self._steps.clear()
        self._settings[_C_STEP] = 0.0
        self._pack_steps()

    def _pack_steps(self) -> None:
        """The scheduled steps as arrays, one entry a variable (time order kept)."""
        ent = [(t, int(i), float(v), float(rel)) for t, idx, val, rel in self._steps for i, v in zip(idx, val)]
        self._steps_packed = (np.array([e[0] for e in ent], dtype=float),
                              np.array([e[1] for e in ent], dtype=np.int64),
                              np.array([e[2] for e in ent], dtype=float), np.array([e[3] for e in ent], dtype=float))

    # ------------------------------------------------------------------ the loop
    def step(self, ship=None, t: float | None = None, pilot: np.ndarray | None = None) -> None:
        """Update (if a sample is due) and write the six commands to ``ship.data.ctrl[0:6]``.

        Parameters
        ----------
        ship : Airship, optional
            Default the bound ship.
        t : float, optional
            Time, s (default ``ship.data.time``).
        pilot : array (6,), optional
            Feed-forward commands added to the loop outputs (rad, deltas from
            trim; the experiment runner's scheduled command inputs), held
            with the commands.

        Notes
        -----
        Called before each physics step (``mj_step``); updates when the
        sample time has elapsed since the last update (every call when it
        is 0) and otherwise re-writes the held commands (zero-order hold).
        A few dozen array operations; no Python loop over channels.
        """
        if ship is not None and ship is not self.ship:
            self.bind(ship)
        ship = self.ship
        d = ship.data
        if t is None:
            t = d.time
        if t + 1e-9 >= self._t_next:
            if pilot is not None:
                self._pilot[:] = pilot
            self._update(t)
            if self.sample_time > 0.0:          # on the sample grid from the first update
                self._t_next = max(self._t_next + self.sample_time, t + 0.5 * self.sample_time) \
                    if math.isfinite(self._t_next) else t + self.sample_time
            else:
                self._t_next = t
        d.ctrl[0:6] = self.internals["command"]

    def _update(self, t: float) -> None:
        """The compiled update (:func:`_update_py`), then the hook-load feed-forward."""
        I = self.internals
        d = self.ship.data
        st_t, st_i, st_v, st_r = self._steps_packed
        _compiled()[1](t, d.qpos, d.qvel, self._airspeed(), self._geo.packed, self._bp, self._table,
                       self._en_f, self._settings, self.reference, self._ref0, st_t, st_i, st_v, st_r,
                       self._state, self._y0, self._pilot, self._geo.R_buf)
        if self.load_feedforward and self._dF_dheave > 0.0:
            ff = (self.ship.hook_load() - self._hook0) / self._dF_dheave
            I["load_feedforward"][0] = ff
            I["command"][2] += ff

    def compiled_args(self) -> tuple:
        """What the compiled run loop (:mod:`hla_mj.experiments.run_loop`) passes to the
        compiled update after ``t, qpos, qvel, airspeed`` (the controller's own arrays,
        updated in place); the hook-load feed-forward's constants are
        :meth:`load_feedforward_args`."""
        st_t, st_i, st_v, st_r = self._steps_packed
        return (self._geo.packed, self._bp, self._table, self._en_f, self._settings, self.reference,
                self._ref0, st_t, st_i, st_v, st_r, self._state, self._y0, self._pilot, self._geo.R_buf)

    def load_feedforward_args(self) -> tuple:
        """(on, hook load at trim N, heave force derivative N/rad) of the hook-load feed-forward
        that :meth:`_update` adds after the compiled update (the compiled run loop adds the same)."""
        on = self.load_feedforward and self._dF_dheave > 0.0
        return (1.0 if on else 0.0, float(self._hook0) if on else 0.0, float(self._dF_dheave) if on else 1.0)

    def _heave_force_derivative(self, heave_cmd: float, eps: float = 0.5 * units.DEG) -> float:
        """Upward rotor and propeller force per heave command at the ship's state, N/rad.

        The hook-load feed-forward (``load_feedforward``): a load cell at the
        hook measures the sling's vertical pull on the hull, and the heave
        command moves at once by ``(load - load at trim) / (dF/d heave)``, as
        heavy-lift flight control systems do at pick-up, set-down and release,
        instead of waiting for the heave loop's integrator: a release hands a
        heave loop sized for 50,300 lb of net thrust 10,300 lb in an instant.
        The derivative is taken once, at the trim, by centred differences on
        the force models (the ship's state is restored).
        """
        ship = self.ship
        m, d = ship.model, ship.data
        c0 = d.ctrl[2]
        fz = []
        for dc in (eps, -eps):
            d.ctrl[2] = heave_cmd + dc
            mujoco.mj_forward(m, d)
            R = d.xmat[ship.hull_id].reshape(3, 3)
            F = (ship.loads.force_b[3:11].sum(0)) * _FLIP         # rotors and propellers, hull FLU
            fz.append(float((R @ F)[2]))                          # world up
        d.ctrl[2] = c0
        mujoco.mj_forward(m, d)
        return (fz[0] - fz[1]) / (2.0 * eps)

    # ------------------------------------------------------------------ recording
    def channel_slots(self) -> list[tuple[str, int, float]]:
        """The internals as channels: ``(name_with_unit, slot, scale)``, the slot in the
        internals' flat array followed by the references (``_I_SIZE + i``), the scale from SI
        to the paper unit of the name. :meth:`channels` and the compiled recorder read them."""
        deg, fts = 1.0 / units.DEG, 1.0 / units.FT
        out = []
        for j, ch in enumerate(CHANNELS):
            eu, es = ("ft_s", fts) if j < 3 else ("deg", deg)
            out.append((f"fcs_{ch}_error_{eu}", _I["error"][0] + j, es))
            for k in ("proportional", "integrator", "output", "command"):
                out.append((f"fcs_{ch}_{k}_deg", _I[k][0] + j, deg))
            for k in ("hold", "output_saturated", "integrator_limited"):
                out.append((f"fcs_{ch}_{k}_nd", _I[k][0] + j, 1.0))
        for i, r in enumerate(REFERENCES):
            u, sc = (("ft_s", fts) if i < 3 else ("deg", deg) if i < 6 else ("ft", fts))
            out.append((f"fcs_ref_{r}_{u}", _I_SIZE + i, sc))
        for i, r in enumerate(MEASUREMENTS):
            u, sc = (("deg", deg) if i < 3 else ("deg_s", deg) if i < 6 else ("ft_s", fts) if i < 9
                     else ("ft", fts) if i < 12 else ("ft_s", fts))
            out.append((f"fcs_meas_{r}_{u}", _I["measurement"][0] + i, sc))
        out.append(("fcs_airspeed_ft_s", _I["airspeed"][0], fts))
        if self.load_feedforward:
            out.append(("fcs_heave_load_feedforward_deg", _I["load_feedforward"][0], deg))
        if self.params.altitude_hold:
            out.append(("fcs_altitude_pitch_offset_deg", _I["altitude_pitch_offset"][0], deg))
        return out

    def channels(self) -> dict:
        """Internals as recorder channels ``{name_with_unit: callable() -> float}`` (paper units)."""
        def reader(slot: int, sc: float):
            if slot >= _I_SIZE:
                return lambda: float(self.reference[slot - _I_SIZE] * sc)
            return lambda: float(self._state[slot] * sc)
        return {n: reader(slot, sc) for n, slot, sc in self.channel_slots()}

    # ------------------------------------------------------------------ linear controller
    def linear_controller(self, ship, operating_point=None):
        """The linear controller at an operating point (limits inactive), SI.

        Inputs: measurement deviations ``m_<name>`` (12, :data:`MEASUREMENTS`),
        reference deviations ``ref_<name>`` (9, :data:`REFERENCES`) and the
        feed-forward ``pilot_<channel>`` (6, rad); outputs the command
        deviations ``cmd_<channel>`` (6, rad); states the integrators
        ``i_<channel>`` (rad). Gains are the schedule at the operating
        point's measured airspeed (as :meth:`reset` reads it); the heading
        frame of the position loops is the trim heading (the schedule's and
        the frame's derivatives multiply errors that are zero at trim).

        Parameters
        ----------
        ship : Airship
            At the operating point (or give ``operating_point``).
        operating_point : OperatingPoint, optional
            Applied to ``ship`` first.

        Returns
        -------
        control.StateSpace
        """
        import control
        if operating_point is not None:
            from hla_mj.simulation.operating_point import apply_operating_point
            apply_operating_point(operating_point, ship)
        psi0, va = self._trim_heading_airspeed(ship)
        A, B, C, D = controller_matrices(self.params.at(va), self._en, self.params.position_hold, psi0,
                                         self.params.altitude_hold)
        return control.ss(A, B, C, D, states=[f"i_{c}" for c in CHANNELS],
                          inputs=[f"m_{n}" for n in MEASUREMENTS] + [f"ref_{n}" for n in REFERENCES]
                          + [f"pilot_{c}" for c in CHANNELS],
                          outputs=[f"cmd_{c}" for c in CHANNELS], name="fcs")

    def _trim_heading_airspeed(self, ship) -> tuple[float, float]:
        g = _Geometry(ship, self.params)
        m0 = _measure(g, ship.data.qpos, ship.data.qvel, np.zeros(NM))
        mujoco.mj_forward(ship.model, ship.data)
        return float(m0[2]), float(np.linalg.norm(ship.loads.v_rel_b[0]))


def controller_matrices(s: Mapping[str, np.ndarray], enabled: np.ndarray | None = None,
                        position_hold: bool = False, psi0: float = 0.0, altitude_hold: bool = False):
    """State-space matrices of the linear controller for scheduled values ``s`` (SI).

    Parameters
    ----------
    s : dict
        As :meth:`FCSParams.at` returns: ``kp kd ki kx`` (6,) and ``crossfeed`` (6, 6).
    enabled : array (6,) of bool, optional
    position_hold : bool
    psi0 : float
        Trim heading of the attitude sensor, rad (frame of the position errors).
    altitude_hold : bool
        The altitude hold's heave and pitch paths (gains ``kh`` of ``s``).

    Returns
    -------
    A (6, 6), B (6, 27), C (6, 6), D (6, 27)
        States the integrator deviations; inputs measurements (12),
        references (9), pilot (6); outputs the command deviations (rad).
    """
    en = np.ones(6) if enabled is None else np.asarray(enabled, dtype=float)
    kp, kd, ki, kx = (np.asarray(s[k], dtype=float) * en for k in ("kp", "kd", "ki", "kx"))
    if not position_hold:
        kx = np.zeros(6)
    if altitude_hold:                        # the altitude hold's paths (limits inactive)
        kx[2] = float(np.asarray(s["kh"])[2]) * en[2]
    X = np.asarray(s["crossfeed"], dtype=float)
    c, sn = math.cos(psi0), math.sin(psi0)
    H = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, -1.0]])   # (north, east, h) -> fwd, right, down
    Er = np.zeros((6, 9))                    # error e = Er ref - Em m
    Em = np.zeros((6, NM))
    for j in range(3):
        Er[j, j] = _VEL_SIGN[j]
        Em[j, 6 + j] = _VEL_SIGN[j]
        Er[j, 6:9] = _VEL_SIGN[j] * kx[j] * H[j]
        Em[j, 9:12] = _VEL_SIGN[j] * kx[j] * H[j]
        Er[3 + j, 3 + j] = 1.0
        Em[3 + j, j] = 1.0
    if altitude_hold:                        # e_theta += Kh_pitch (h_ref - h)
        kh4 = float(np.asarray(s["kh"])[4]) * en[4]
        Er[4, 8] = kh4
        Em[4, 11] = kh4
    Rf = np.zeros((6, NM))                   # body-rate feedback
    Rf[3:6, 3:6] = np.diag(kd[3:6])
    M = np.eye(6) + X
    A = np.zeros((6, 6))
    B = np.hstack([-ki[:, None] * Em, ki[:, None] * Er, np.zeros((6, 6))])
    C = M
    D = np.hstack([M @ (-(kp[:, None] * Em) - Rf), M @ (kp[:, None] * Er), np.eye(6)])
    return A, B, C, D


