"""Trim: the operating point where the vehicle (and payload) do not accelerate.

The paper's trim "is an iterative calculation of control positions required
to null vehicle (and payload) accelerations at selected orientations,
velocities, and local wind directions". :func:`trim` does exactly that in
the MuJoCo model: the unknowns are the six mixer commands (and, slung, the
payload's position and attitude under the hull); the residuals are MuJoCo's
own accelerations ``qacc`` of the hull (and payload) at the trial state,
driven to zero by a Powell hybrid root finder with a finite-difference
Jacobian.

Every one of the paper's 27 control points (the 16 LPU controls, the three
fin commands, the eight rotor and propeller speeds) can take part. By default
the mixer decides: the unknowns are its six commands, and each control point
moves as the mixer drives it (the vehicle file's ``[mixer]`` chooses the
subset: ``controls``, the ``fin_*_gain`` and ``rotor_speed_heave_gain``; the
example's 16-control mixer leaves the fins at zero and the speeds at rated).
``held_controls`` holds any control point's direct input at a stated value (a
schedule: fins at a deflection, a rotor at 102 % rpm). ``free_controls`` adds
control points' direct inputs as unknowns; the freedom beyond the six (or
twelve) equations goes to the weighted minimum norm of the deflections that
share the moments, each over its travel (:func:`control_travel`)::

    minimise  sum_i (d_i / s_i)^2   subject to  qacc = 0,

``d`` the deflections of the 27 control points that the roll, pitch and yaw
commands make (the rotors' differential collectives, the differential
propeller collectives and cyclics) plus the free direct inputs, ``s`` their
travel (half an LPU control's range, the fin surfaces' limit, a stated speed
band: :data:`SPEED_TRAVEL`). The force commands (surge, sway, heave: the
thrust the ship needs to fly) and the payload's pose cost nothing. This is the
weighted pseudo-inverse of control allocation (Durham, J. Guid. Control Dyn.
16(4), 1993; Bodson, JGCD 25(4), 2002; Harkegard & Glad, Automatica 41, 2005)
taken on the nonlinear trim equations: the fins (or differential rpm) take a
share of the steady moments in proportion to their effectiveness and travel,
so that the trim leaves each moment control a like share of its range for
manoeuvre. Measuring the force commands too would let the fins' small lift and
drag trade against the rotor collectives' absolute level (whose zero is only
the blade's zero-lift pitch): a tail is a moment generator, and the rotors
keep the lift and propulsion the mixer gives them. A priority ("fins first",
a daisy chain) is the same with the fins' travel made large (``travel``)
while the surfaces stay within their limits.

The mixer's limits are lifted while solving, so a trim that needs more than
a control can give is still found and then reported: :class:`TrimError`
names the saturating control and by how much it exceeds its limit. A point
that did not converge is never returned.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from hla_mj.atmosphere.wind import WindField, wind_from
from hla_mj.core import units
from hla_mj.core.validation import ParameterError
from hla_mj.forces.mixer import (
    ALL_CONTROL_NAMES,
    COMMANDS,
    CONTROL_NAMES,
    FIN_CONTROL_NAMES,
    SPEED_CONTROL_NAMES,
    MixerParams,
)
from hla_mj.simulation.airship import Airship
from hla_mj.simulation.kernel_layout import CTRL_FIN

__all__ = ["TrimError", "TrimCondition", "OperatingPoint", "trim", "trimmed", "control_travel",
           "SPEED_TRAVEL", "held_controls_from_paper"]

_FLIP = np.array([1.0, -1.0, -1.0])
#: Residual scaling: angular accelerations are weighted by this length (m).
_ANG_SCALE = 30.0
#: Convergence: max residual acceleration, m/s^2 (and rad/s^2 x 30 m).
TRIM_TOL = 1e-7
#: The rotor and propeller speed controls' travel for the minimum-norm allocation, as a
#: fraction of rated speed: a governed turboshaft drive's usual band, 95 to 105 % (Padfield,
#: Helicopter Flight Dynamics, 2007, sec. 3.2.6; Prouty, Helicopter Performance, Stability
#: and Control, 1986, ch. 1: rotors run within a few per cent of rated speed). A weight, not
#: a stop: the stops are ``[drive_train]``'s set-point range (80 to 115 % by default).
SPEED_TRAVEL = 0.05


class TrimError(RuntimeError):
    """No trim within the control limits (or the iteration failed)."""

    def __init__(self, message: str, control: str | None = None, excess_deg: float | None = None,
                 point: "OperatingPoint | None" = None):
        super().__init__(message)
        self.control = control
        self.excess_deg = excess_deg
        self.point = point


@dataclass(frozen=True)
class TrimCondition:
    """What to trim for (SI units).

    Attributes
    ----------
    speed : float
        Velocity over the ground along the nose, m/s (the airspeed in calm air).
    sideslip : float
        Ground-velocity sideslip, rad: side velocity v = speed tan(sideslip).
    climb : float
        Rate of climb, m/s (positive up).
    wind_speed : float
        Steady wind, m/s.
    wind_from : float
        Where the wind blows from relative to the nose, rad (0 headwind,
        pi/2 from the right).
    phi, theta, psi : float
        Fixed attitude, rad (default wings level, zero pitch, heading north).
    payload_on_ground : bool
        ``slung`` only: the container rests on the ground (the ship needs
        ground contact) under the hull's sling point with every cable slack;
        the trim is the ship's alone (the slack sling carries nothing), the
        container's pose is its rest on the ground.
    sling_slack : float
        With ``payload_on_ground``: how much shorter than its rest length the
        tightest cable is, m (sets the hull's height above the ground).
    altitude : float, optional
        Height of the hull c.v. above the ground plane, m (default: the
        model's initial 1000 ft; with ``payload_on_ground`` it follows from
        the sling).
    """
    speed: float = 0.0
    sideslip: float = 0.0
    climb: float = 0.0
    wind_speed: float = 0.0
    wind_from: float = 0.0
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0
    payload_on_ground: bool = False
    sling_slack: float = 0.6
    altitude: float | None = None

    def __post_init__(self):
        # A non-finite condition would give a NaN trim that no residual test catches.
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if name == "payload_on_ground" or (name == "altitude" and v is None):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(v):
                raise ParameterError(f"trim.{name}: expected a finite number (SI units), got {v!r}")

    def wind(self) -> WindField:
        return WindField(wind_from(self.wind_speed, math.degrees(self.wind_from), math.degrees(self.psi)))


@dataclass
class OperatingPoint:
    """A converged trim: everything linearization and simulation need.

    Attributes
    ----------
    config : str
    condition : TrimCondition
    qpos, qvel, ctrl : ndarray
        The MuJoCo state and inputs.
    commands : ndarray (6,)
        Mixer commands, rad (surge, sway, heave, roll, pitch, yaw).
    controls : ndarray (16,)
        The 16 LPU controls, rad.
    limit_margin : ndarray (16,)
        Distance to the nearer limit of each control, rad (>= 0).
    control_points : ndarray (27,)
        All 27 control points as applied (:data:`~hla_mj.forces.mixer.ALL_CONTROL_NAMES`):
        the 16 LPU controls and the fin commands, rad; the speeds above rated, rad/s.
    control_point_margin : ndarray (27,)
        Distance of each to its nearer limit (a fin command: of the surfaces it moves;
        the speeds: of ``[drive_train]``'s set-point range), negative beyond it.
    power : ndarray (4,)
        Shaft power per LPU (rotor + propeller), W.
    residual : ndarray (nv,)
        MuJoCo accelerations at the point (m/s^2, rad/s^2).
    """
    config: str
    condition: TrimCondition
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    commands: np.ndarray
    controls: np.ndarray
    limit_margin: np.ndarray
    power: np.ndarray
    residual: np.ndarray
    rotor_power: np.ndarray
    propeller_power: np.ndarray
    rotor_thrust: np.ndarray
    propeller_thrust: np.ndarray
    converged: bool = True
    iterations: int = 0
    extras: dict = field(default_factory=dict)
    #: Steady wind of the point, earth axes, m/s (payload-only: the flight speed
    #: as wind past the fixed hull). None: the condition's own wind.
    wind_e: np.ndarray | None = None
    control_points: np.ndarray = field(default_factory=lambda: np.zeros(27))
    control_point_margin: np.ndarray = field(default_factory=lambda: np.full(27, np.inf))
    #: MuJoCo's activations at the point: the drive trains' states ([drive_train] enabled:
    #: the shafts at their set points, the governors holding the load torques). None: none.
    act: np.ndarray | None = None

    @property
    def total_power(self) -> float:
        """Total shaft power, W."""
        return float(self.power.sum())

    @property
    def max_residual(self) -> float:
        return float(np.max(np.abs(self.residual)))

    def apply(self, ship: Airship) -> None:
        """Put ``ship`` at this operating point (state, inputs and wind)."""
        ship.set_wind(self.condition.wind() if self.wind_e is None else WindField(self.wind_e))
        d = ship.data
        d.time = 0.0
        d.qpos[:] = self.qpos
        d.qvel[:] = self.qvel
        d.ctrl[:] = self.ctrl
        d.act[:] = 0.0
        if self.act is not None and self.act.size == d.act.size:
            d.act[:] = self.act
        mujoco.mj_forward(ship.model, d)
        if self.act is None or self.act.size != d.act.size:
            ship.settle_rotor_states()

    def add_keyframe(self, spec: mujoco.MjSpec, name: str) -> None:
        """Store the point as a keyframe of an MjSpec (Menagerie style)."""
        spec.add_key(name=name, qpos=self.qpos.tolist(), qvel=self.qvel.tolist(),
                     ctrl=self.ctrl.tolist())

    def summary(self) -> dict:
        """The point in paper units; every key names its unit."""
        c = self.condition
        deg = 1.0 / units.DEG
        hp = 1.0 / units.HP
        return {
            "converged": self.converged,
            "config": self.config,
            "speed_ft_s": c.speed / units.FT,
            "sideslip_deg": c.sideslip * deg,
            "climb_ft_s": c.climb / units.FT,
            "wind_ft_s": c.wind_speed / units.FT,
            "wind_from_deg": c.wind_from * deg,
            "commands_deg": {k: float(x * deg) for k, x in zip(COMMANDS, self.commands)},
            "controls_deg": {k: float(x * deg) for k, x in zip(CONTROL_NAMES, self.controls)},
            "attitude_deg": {"phi": c.phi * deg, "theta": c.theta * deg, "psi": c.psi * deg},
            "power_hp": {"total": self.total_power * hp,
                         **{f"lpu{i + 1}": float(p * hp) for i, p in enumerate(self.power)}},
            "rotor_thrust_lb": (self.rotor_thrust / units.LBF).tolist(),
            "propeller_thrust_lb": (self.propeller_thrust / units.LBF).tolist(),
            "limit_margin_deg": {k: float(x * deg) for k, x in zip(CONTROL_NAMES, self.limit_margin)},
            "fins_deg": {k: float(x * deg) for k, x in zip(FIN_CONTROL_NAMES, self.control_points[16:19])},
            "speeds_above_rated_rpm": {k: float(x / units.RPM)
                                       for k, x in zip(SPEED_CONTROL_NAMES, self.control_points[19:])},
            "max_residual_accel": self.max_residual,
            "iterations": self.iterations,
            **self.extras,
        }


@contextmanager
def trimmed(config: str, speed_ft_s: float, *, vehicle=None, dt: float | None = None,
            check_limits: bool = True, **trim_kw):
    """A vehicle of ``config`` trimmed at ``speed_ft_s`` (ft/s), closed on exit.

    Yields ``(ship, operating_point)``; ``dt`` (s) sets the physics timestep
    first, the rest goes to :func:`trim`. The set-up shared by the modal and
    closed-loop analyses.
    """
    ship = Airship(vehicle, config=config)
    try:
        if dt is not None:
            ship.model.opt.timestep = float(dt)
        yield ship, trim(ship, speed=speed_ft_s * units.FT, check_limits=check_limits, **trim_kw)
    finally:
        ship.close()


def _unlimited(m: MixerParams) -> MixerParams:
    return replace(m, lower=np.full(16, -np.inf), upper=np.full(16, np.inf))


def _rotvec_quat(rv: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, rv / (np.linalg.norm(rv) or 1.0), float(np.linalg.norm(rv)))
    return q


def trim(ship: Airship, condition: TrimCondition | None = None, *,
         initial_commands: np.ndarray | None = None, tol: float = TRIM_TOL,
         check_limits: bool = True, free_controls=(), held_controls=None,
         travel=None, **condition_kw) -> OperatingPoint:
    """Trim ``ship`` for a condition; return the operating point.

    Parameters
    ----------
    ship : Airship
        The vehicle (any configuration). Its state is left at the trim.
    condition : TrimCondition, optional
        Or give its fields as keywords (SI: ``speed=13.4``, ``wind_speed=...``).
    initial_commands : array (6,), optional
        Start of the iteration, rad.
    tol : float
        Convergence bound on every residual acceleration (m/s^2; angular
        ones times 30 m).
    check_limits : bool
        Raise :class:`TrimError` if a control is beyond its limit (default).
    free_controls : sequence of str
        Control points (names of :data:`~hla_mj.forces.mixer.ALL_CONTROL_NAMES`) whose
        direct inputs are unknowns besides the six commands; the extra freedom goes to
        the weighted minimum norm of the 27 control deflections (module notes). Default
        none: the mixer's six commands alone (today's trim, unchanged).
    held_controls : mapping, optional
        ``{name: value}``: direct inputs held at a value (SI: rad; the speeds rad/s above
        rated), added to what the mixer gives that control point. A free control starts
        there.
    travel : mapping, optional
        ``{name: travel}`` (SI) replacing :func:`control_travel`'s weight of a control.

    Raises
    ------
    TrimError
        Naming the saturating control and its excess over the limit, or
        saying that the iteration did not converge.
    """
    cond = condition if condition is not None else TrimCondition(**condition_kw)
    ship.set_wind(cond.wind())
    limited = ship.mixer
    alloc = _Allocation(ship, limited, free_controls, held_controls, travel)
    ship.mixer = _unlimited(limited)
    try:
        return _solve(ship, cond, limited, initial_commands, tol, check_limits, alloc)
    finally:
        ship.mixer = limited


def held_controls_from_paper(values, path: str = "trim.held_controls") -> dict:
    """``{NAME_deg: x}`` (an LPU control or fin command, deg) and ``{NAME_rpm: x}`` (a rotor or
    propeller speed above rated, rpm) as :func:`trim`'s ``held_controls`` (SI), converted
    once; ``path`` names the field in errors."""
    out = {}
    if not isinstance(values, dict):
        raise ParameterError(f"{path}: expected {{NAME_deg = value, NAME_rpm = value}}, got {values!r}")
    for key, x in values.items():
        name, unit = (key[:-4], units.DEG) if key.endswith("_deg") else \
            (key[:-4], units.RPM) if key.endswith("_rpm") else (None, None)
        speed = name in SPEED_CONTROL_NAMES
        if name not in ALL_CONTROL_NAMES or speed != key.endswith("_rpm"):
            raise ParameterError(f"{path}.{key}: expected NAME_deg (an LPU control or fin) or NAME_rpm (a "
                                 f"speed above rated), NAME one of {list(ALL_CONTROL_NAMES)}")
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ParameterError(f"{path}.{key}: expected a finite number, got {x!r}")
        out[name] = float(x) * unit
    return out


def _ctrl_index(j: int) -> int:
    """``ctrl`` channel of control point ``j`` of ALL_CONTROL_NAMES (its direct input)."""
    return 6 + j if j < 16 else CTRL_FIN + (j - 16)


def control_travel(ship: Airship, mixer: MixerParams | None = None) -> np.ndarray:
    """Each control point's travel (27,), the weights of the minimum-norm allocation (SI).

    The 16 LPU controls: half their range (``(upper - lower) / 2`` of the mixer's limits);
    the fin commands: the surfaces' deflection limit (``[tail] flap_limit_deg``); the
    rotor and propeller speeds: :data:`SPEED_TRAVEL` of rated speed, rad/s.
    """
    m = mixer if mixer is not None else ship.mixer
    v = ship.vehicle
    s = np.empty(27)
    s[:16] = 0.5 * (np.asarray(m.upper) - np.asarray(m.lower))
    tail = v.components.get("tail")
    s[16:19] = getattr(tail, "flap_limit", 25.0 * units.DEG)
    s[19:23] = SPEED_TRAVEL * v.components["rotor"].omega
    s[23:27] = SPEED_TRAVEL * v.components["propeller"].omega
    return s


#: The commands whose deflections the allocation weighs: roll, pitch, yaw.
_MOMENT_COMMANDS = (3, 4, 5)


class _Allocation:
    """The trim's control points: which are free, which held, and the allocation's weights."""

    def __init__(self, ship: Airship, mixer: MixerParams, free, held, travel):
        names = list(ALL_CONTROL_NAMES)

        def index(name, what):
            if name not in names:
                raise ParameterError(f"trim.{what}: {name!r} is not a control point; accepted: {names}")
            return names.index(name)

        if isinstance(free, str):
            free = [free]
        self.free = [index(n, "free_controls") for n in free]
        if len(set(self.free)) != len(self.free):
            raise ParameterError(f"trim.free_controls: a control point named twice in {list(free)}")
        self.held = {}
        for n, x in dict(held or {}).items():
            if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(x):
                raise ParameterError(f"trim.held_controls.{n}: expected a finite number (SI), got {x!r}")
            self.held[index(n, "held_controls")] = float(x)
        s = control_travel(ship, mixer)
        for n, x in dict(travel or {}).items():
            if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)) \
                    or not (math.isfinite(x) and x > 0.0):
                raise ParameterError(f"trim.travel.{n}: expected a positive number (SI), got {x!r}")
            s[index(n, "travel")] = float(x)
        self.travel = s
        # u (27) = A_cmd commands + the direct inputs: the mixer's linear map
        self.A_cmd = np.vstack([np.asarray(mixer.matrix), np.asarray(mixer.extra_matrix)])

    def apply_held(self, ctrl: np.ndarray) -> None:
        for j, x in self.held.items():
            ctrl[_ctrl_index(j)] = x

    def matrix(self, n_cmd: int, n_pay: int) -> np.ndarray:
        """The deflections the allocation weighs, per unknown (27, n; x = commands, payload
        pose, free direct inputs): those of the moment commands (roll, pitch, yaw: the
        mixer's columns) and of the free inputs; the force commands and the pose cost
        nothing (module notes)."""
        A = np.zeros((27, n_cmd + n_pay + len(self.free)))
        for k in _MOMENT_COMMANDS:
            if k < n_cmd:
                A[:, k] = self.A_cmd[:, k]
        for k, j in enumerate(self.free):
            A[j, n_cmd + n_pay + k] = 1.0
        return A


def _solve(ship: Airship, cond: TrimCondition, limited: MixerParams, initial, tol, check_limits,
           alloc: _Allocation):
    m, d = ship.model, ship.data
    u = cond.speed
    v = cond.speed * math.tan(cond.sideslip)
    # Ground velocity in body axes for the fixed attitude; climb is vertical (earth).
    from hla_mj.core.frames import R_from_euler
    R_eb = R_from_euler(cond.phi, cond.theta, cond.psi)
    vel_e = R_eb @ np.array([u, v, 0.0]) + np.array([0.0, 0.0, -cond.climb])
    vel_b = R_eb.T @ vel_e
    d.ctrl[:] = 0.0
    alloc.apply_held(d.ctrl)
    d.time = 0.0

    on_ground = cond.payload_on_ground
    if on_ground and not (ship.payload_free and ship.ground_contact and ship.sling_attached):
        raise TrimError("payload_on_ground: needs the slung configuration with ground contact "
                        "(Airship(config='slung', ground_contact=True)) and the sling attached")
    free_payload = ship.payload_free and not on_ground
    hull_free = ship.hull_free
    n_cmd = 6 if hull_free else 0
    n_pay = 6 if free_payload else 0
    free_ctrl = [_ctrl_index(j) for j in alloc.free] if hull_free else []
    altitude = cond.altitude
    if on_ground:
        ship.set_flight_state(u=vel_b[0], v=vel_b[1], w=vel_b[2], phi=cond.phi, theta=cond.theta,
                              psi=cond.psi, place_payload=False)
        altitude, p_pos, p_quat = ship.ground_pose(cond.sling_slack)
        ship.set_payload_pose(p_pos, p_quat)

    def set_state(x):
        # the free inputs (the allocation) first: set_flight_state settles the drive trains
        # ([drive_train] enabled) at the speed control points' set points
        for k in range(len(x) - n_cmd - n_pay):
            d.ctrl[free_ctrl[k]] = x[n_cmd + n_pay + k]
        if hull_free:
            d.ctrl[0:6] = x[:6]
            ship.set_flight_state(u=vel_b[0], v=vel_b[1], w=vel_b[2], phi=cond.phi,
                                  theta=cond.theta, psi=cond.psi, altitude_m=altitude,
                                  place_payload=not on_ground)
        if free_payload:
            _set_payload_pose(ship, x[n_cmd:n_cmd + 6])
        mujoco.mj_forward(m, d)

    def resid(x):
        set_state(x)
        r = []
        if hull_free:
            a = ship.hull_dof
            r += [d.qacc[a:a + 3], _ANG_SCALE * d.qacc[a + 3:a + 6]]
        if free_payload:
            b = ship.payload_dof
            r += [d.qacc[b:b + 3], _ANG_SCALE * d.qacc[b + 3:b + 6]]
        return np.concatenate(r)

    x0 = np.zeros(n_cmd + n_pay)
    if hull_free:
        x0[:6] = initial if initial is not None else _initial_commands(ship, not on_ground)
    if not hull_free:
        ship_wind = WindField(ship.wind.steady_e - np.array([u, v, 0.0]) @ R_eb.T)
        ship.set_wind(ship_wind)
    x, r, nfev, message = _newton(resid, x0, tol)
    if not _converged(r, tol):
        # Powell's hybrid method (MINPACK hybrd), more robust far from the root; imported
        # only here (scipy.optimize costs about 0.4 s to import).
        from scipy.optimize import root
        sol = root(resid, x0, method="hybr", options={"xtol": 1e-13, "maxfev": 400 * (len(x0) + 1)})
        x, message = sol.x, sol.message
        r = resid(x)
        nfev += int(sol.nfev)
    if not _converged(r, tol) and np.all(np.isfinite(r)) and np.all(np.isfinite(x)):
        # Polish with Newton steps on a centred-difference Jacobian.
        for _ in range(8):
            J = _jac(resid, x, r)
            if not np.all(np.isfinite(J)):
                break
            x = x - np.linalg.lstsq(J, r, rcond=None)[0]
            r = resid(x)
            nfev += 2 * len(x) + 1
            if _converged(r, tol) or not np.all(np.isfinite(r)):
                break
    if free_ctrl and _converged(r, tol):
        # the six (twelve) equations' solution with the free inputs where they started; now
        # the minimum-norm allocation over the free ones too
        x0 = np.concatenate([x, [d.ctrl[c] for c in free_ctrl]])
        x, r, n_alloc, message = _min_norm(resid, x0, alloc.matrix(n_cmd, n_pay), alloc.travel, tol)
        nfev += n_alloc
    if _converged(r, tol):
        lateral = [n_cmd + n_pay + k for k, j in enumerate(alloc.free if hull_free else [])
                   if ALL_CONTROL_NAMES[j] in ("fin_rudder", "fin_aileron")]
        x, r = _snap_lateral(resid, x, r, n_cmd, n_pay, lateral)
    if on_ground:
        set_state(x)
        ship.settle_payload()
        r = resid(x)
    point = _point(ship, cond, x[:n_cmd + n_pay], r, nfev, payload_trimmed=free_payload)
    point.wind_e = ship.wind.steady_e.copy()
    if on_ground:
        point.extras["payload_on_ground"] = True
        point.extras["payload_ground_force_lb"] = ship.payload_ground_force() / units.LBF
        point.extras["hull_height_ft"] = float(altitude / units.FT)
    if not _converged(r, tol) or not (np.all(np.isfinite(x)) and np.isfinite(point.total_power)):
        point.converged = False
        what = (f"max residual acceleration {np.max(np.abs(r)):.3g} (tolerance {tol:g})"
                if np.all(np.isfinite(r)) else "non-finite residual accelerations")
        if np.all(np.isfinite(r)) and not np.isfinite(point.total_power):
            what = "non-finite power at the solution"
        raise TrimError(f"trim did not converge: {what}; {message}", point=point)
    point.limit_margin = np.minimum(point.controls - limited.lower, limited.upper - point.controls)
    point.control_point_margin = _control_point_margin(ship, point, limited)
    if free_ctrl:
        point.extras["free_controls"] = [ALL_CONTROL_NAMES[j] for j in alloc.free]
        point.extras["allocation"] = message
    if check_limits and hull_free:
        _check_limits(point, limited)
    return point


#: The allocation's step acceptance: residual accelerations up to this (m/s^2) after a step.
_NEAR = 1e-3


def _min_norm(resid, x0: np.ndarray, A: np.ndarray, travel: np.ndarray, tol: float,
              max_iter: int = 20):
    """The trim of least weighted control deflection: minimise ``|W A x|^2``,
    ``W = diag(1 / travel)``, subject to ``resid(x) = 0`` (``A x`` the deflections weighed).

    Sequential quadratic programming: the objective is quadratic in ``x`` (the mixer is
    linear), the constraint linearised with a forward-difference Jacobian at each
    iterate; each step solves the KKT system. A tiny ridge (1e-10 of the largest weight)
    picks the smallest ``x`` along directions that move no control point (the payload
    pose, a free input that duplicates a command). Returns ``(x, r, evaluations, message)``.
    """
    w = 1.0 / travel ** 2
    n = len(x0)
    H = A.T @ (w[:, None] * A)
    eps = 1e-10 * max(float(np.max(np.diag(H))), 1.0)
    H = H + eps * np.eye(n)
    x = np.array(x0, dtype=float)
    r = resid(x)
    nfev = 1
    m_r = len(r)
    message = "minimum-norm allocation: iteration limit"
    for _ in range(max_iter):
        J = _forward_jac(resid, x, r)
        nfev += n
        g = A.T @ (w * (A @ x)) + eps * x
        K = np.block([[H, J.T], [J, np.zeros((m_r, m_r))]])
        try:
            dx = np.linalg.solve(K, -np.concatenate([g, r]))[:n]
        except np.linalg.LinAlgError:
            message = "minimum-norm allocation: singular KKT system"
            break
        step = 1.0
        for _ in range(8):
            xn = x + step * dx
            rn = resid(xn)
            nfev += 1
            # accept while the constraint stays near the manifold (the objective is convex;
            # the next linearisation restores the constraint quadratically)
            if np.all(np.isfinite(rn)) and np.max(np.abs(rn)) <= max(10.0 * np.max(np.abs(r)), _NEAR):
                break
            step *= 0.5
        else:
            message = "minimum-norm allocation: no acceptable step"
            break
        x, r = xn, rn
        if _converged(r, tol) and np.max(np.abs(step * dx)) <= 1e-11 * (1.0 + np.max(np.abs(x))):
            message = "minimum-norm allocation converged"
            break
    resid(x)
    return x, r, nfev, message


def _control_point_margin(ship: Airship, point: OperatingPoint, limited: MixerParams) -> np.ndarray:
    """Distance (27,) of each control point to its nearer limit (module notes), negative
    beyond it: the fins' and speeds' as commanded (direct input plus mixer), before the
    step's clips (the surfaces' limit; the speeds' range, ``[drive_train]``)."""
    u = point.control_points.copy()
    u[16:] = point.ctrl[CTRL_FIN:CTRL_FIN + 11] + np.asarray(limited.extra_matrix) @ point.commands
    out = np.full(27, np.inf)
    out[:16] = np.minimum(u[:16] - limited.lower, limited.upper - u[:16])
    tail = ship.vehicle.components.get("tail")
    if tail is not None and getattr(tail, "fin_mixer", None) is not None:
        Kf = np.asarray(tail.fin_mixer)
        panels = Kf @ u[16:19]
        room = tail.flap_limit - np.abs(panels)
        for c in range(3):
            moved = np.abs(Kf[:, c]) > 0
            if np.any(moved):
                out[16 + c] = float(np.min(room[moved]))
    dt = ship.vehicle.components.get("drive_train")
    if dt is not None:
        lo = np.repeat(np.asarray(dt.speed_min, dtype=float), 4)
        hi = np.repeat(np.asarray(dt.speed_max, dtype=float), 4)
        out[19:] = np.minimum(u[19:] - lo, hi - u[19:])
    return out


def _snap_lateral(resid, x: np.ndarray, r: np.ndarray, n_cmd: int, n_pay: int, extra=()):
    """The trim with its lateral unknowns exactly zero, if that is as good a solution.

    A mirror-symmetric vehicle (bqr: the rotors of a side pair turn oppositely) in
    symmetric flight trims with the sway, roll and yaw commands and the payload's side
    offset, roll and yaw exactly zero. The solver leaves them at its own rounding (up to
    1e-15, different for every code that rounds differently): a seed that the unstable
    sway-yaw root grows 2e4-fold in 60 s at 44 ft/s (slung), so that two force codes
    equal to 1e-15 drift apart sideways in a longitudinal run. Zeroed when the residual
    is then no larger (a symmetric problem: the lateral residuals vanish exactly);
    otherwise (sideslip, a crosswind, an asymmetric vehicle) the solution is kept.
    """
    lat = [i for i in (1, 3, 5) if i < n_cmd] + [n_cmd + i for i in (1, 3, 5) if i < n_pay] + list(extra)
    if not np.any(x[lat]):
        return x, r
    xs = x.copy()
    xs[lat] = 0.0
    rs = resid(xs)
    if np.all(np.isfinite(rs)) and np.max(np.abs(rs)) <= np.max(np.abs(r)):
        return xs, rs
    resid(x)                       # the ship back in the solver's state
    return x, r


def _converged(r: np.ndarray, tol: float) -> bool:
    """Every residual finite and within ``tol`` (a NaN residual is a failure, not a pass)."""
    return bool(np.all(np.isfinite(r)) and np.max(np.abs(r), initial=0.0) <= tol)


def _newton(f, x0: np.ndarray, tol: float, max_iter: int = 15) -> tuple[np.ndarray, np.ndarray, int, str]:
    """Newton's method on a forward-difference Jacobian, with a halving line search.

    Run to the rounding floor, not just to ``tol``: after the residual is within
    ``tol`` it takes steps while they shrink it (quadratic convergence: one or two),
    so the root is as sharp as MINPACK's with ``xtol = 1e-13``. Returns ``(x, r,
    evaluations, message)``; the caller falls back to Powell's method when ``r`` is
    not within ``tol`` (a start far from the root).
    """
    x = np.array(x0, dtype=float)
    r = f(x)
    nfev = 1
    n = len(x)
    for _ in range(max_iter):
        if not np.all(np.isfinite(r)):
            return x, r, nfev, "Newton: non-finite residual"
        J = _forward_jac(f, x, r)
        nfev += n
        try:
            dx = np.linalg.solve(J, r) if len(r) == n else np.linalg.lstsq(J, r, rcond=None)[0]
        except np.linalg.LinAlgError:
            return x, r, nfev, "Newton: singular Jacobian"
        norm0 = np.max(np.abs(r))
        step = 1.0
        for _ in range(8):
            xn = x - step * dx
            rn = f(xn)
            nfev += 1
            if np.all(np.isfinite(rn)) and np.max(np.abs(rn)) < norm0:
                break
            step *= 0.5
        else:
            return x, r, nfev, "Newton: no step reduces the residual"
        x, r = xn, rn
        if np.max(np.abs(r)) <= tol and np.max(np.abs(step * dx)) <= 1e-12 * (1.0 + np.max(np.abs(x))):
            break
    return x, r, nfev, "Newton converged" if _converged(r, tol) else "Newton: iteration limit"


def _forward_jac(f, x: np.ndarray, fx: np.ndarray) -> np.ndarray:
    """Forward-difference Jacobian of ``f`` at ``x`` (``fx = f(x)``), steps 1e-7 relative."""
    J = np.empty((len(fx), len(x)))
    for i in range(len(x)):
        h = 1e-7 * max(1.0, abs(x[i]))
        xi = x.copy()
        xi[i] += h
        J[:, i] = (f(xi) - fx) / h
    return J


def _jac(f, x, fx, eps=1e-7):
    J = np.zeros((len(fx), len(x)))
    for i in range(len(x)):
        dx = np.zeros_like(x)
        dx[i] = eps
        J[:, i] = (f(x + dx) - f(x - dx)) / (2 * eps)
    return J


def _initial_commands(ship: Airship, payload_carried: bool = True) -> np.ndarray:
    """Heave command for the hover thrust share of the static heaviness."""
    v = ship.vehicle
    w = ship.mass_properties()["mass"] * v.g
    if ship.payload_free and payload_carried:
        w += v.payload.mass * v.g
    thrust = max((w - v.displaced_air_weight) / 4.0, 1.0)
    rp = v.components["rotor"]
    from hla_mj.forces.rotor import hover_collective
    coll = float(np.mean(hover_collective(rp, np.full(4, thrust), v.rho)))
    x = np.zeros(6)
    x[2] = coll / v.mixer.gains[2]
    return x


def _set_payload_pose(ship: Airship, xp: np.ndarray) -> None:
    """Payload pose: offset (m, hull FLU axes) and rotation vector from nominal."""
    m, d = ship.model, ship.data
    a = ship.hull_dof
    hid = ship.hull_id
    if ship.hull_free:
        qa = m.jnt_qposadr[m.body_jntadr[hid]]
        x_o = d.qpos[qa:qa + 3].copy()
        qh = d.qpos[qa + 3:qa + 7].copy()
        v_o = d.qvel[a:a + 3].copy()
    else:
        x_o = m.body_pos[hid].copy()
        qh = m.body_quat[hid].copy()
        v_o = np.zeros(3)
    Rh = np.zeros(9)
    mujoco.mju_quat2Mat(Rh, qh)
    Rh = Rh.reshape(3, 3)
    from hla_mj.vehicle.mjcf import _quat_of_pitch
    r = ship.vehicle.payload.cg_b * _FLIP + xp[:3]
    pa = m.jnt_qposadr[m.body_jntadr[ship.payload_id]]
    b = ship.payload_dof
    d.qpos[pa:pa + 3] = x_o + Rh @ r
    qrel = np.zeros(4)
    mujoco.mju_mulQuat(qrel, _rotvec_quat(xp[3:6]), np.array(_quat_of_pitch(ship.vehicle.payload.pitch)))
    qp = np.zeros(4)
    mujoco.mju_mulQuat(qp, qh, qrel)
    d.qpos[pa + 3:pa + 7] = qp
    d.qvel[b:b + 3] = v_o
    d.qvel[b + 3:b + 6] = 0.0


def _point(ship: Airship, cond: TrimCondition, x: np.ndarray, r: np.ndarray, nfev: int,
           payload_trimmed: bool = True) -> OperatingPoint:
    d = ship.data
    loads = ship.loads
    rot, prop = loads.rotor, loads.propeller
    rp = np.asarray(rot.power) if rot is not None else np.zeros(4)
    pp = np.asarray(prop.power) if prop is not None else np.zeros(4)
    rt = np.asarray(rot.thrust) if rot is not None else np.zeros(4)
    pt = np.asarray(prop.thrust) if prop is not None else np.zeros(4)
    extras = {}
    if ship.payload_free and payload_trimmed:
        extras["payload_offset_ft"] = (x[-6:-3] * _FLIP / units.FT).tolist()
        extras["payload_rotation_deg"] = (x[-3:] * _FLIP / units.DEG).tolist()
        if loads.cable_tension is not None:
            extras["cable_tension_lb"] = (np.asarray(loads.cable_tension) / units.LBF).tolist()
    extra_controls = getattr(loads, "extra_controls", None)
    points = np.concatenate([loads.controls, np.zeros(11) if extra_controls is None else extra_controls])
    return OperatingPoint(
        control_points=points,
        config=ship.config, condition=cond, qpos=d.qpos.copy(), qvel=d.qvel.copy(),
        ctrl=d.ctrl.copy(), commands=d.ctrl[0:6].copy(), controls=loads.controls.copy(),
        limit_margin=np.zeros(16), power=rp + pp, residual=d.qacc.copy(),
        rotor_power=rp.copy(), propeller_power=pp.copy(), rotor_thrust=rt.copy(),
        propeller_thrust=pt.copy(), iterations=nfev, extras=extras,
        act=d.act.copy() if d.act.size else None)


def _check_limits(point: OperatingPoint, limited: MixerParams) -> None:
    fin = point.control_point_margin[16:19]
    if np.min(fin) < -1e-9:
        c = int(np.argmin(fin))
        name = FIN_CONTROL_NAMES[c]
        raise TrimError(f"no trim within the control limits: {name} ({point.control_points[16 + c] / units.DEG:.2f}"
                        f" deg) drives a tail surface {-fin[c] / units.DEG:.2f} deg beyond its limit",
                        control=name, excess_deg=float(-fin[c] / units.DEG), point=point)
    speed = point.control_point_margin[19:]
    if np.min(speed) < -1e-9:
        c = int(np.argmin(speed))
        name = SPEED_CONTROL_NAMES[c]
        raise TrimError(f"no trim within the control limits: {name} is commanded "
                        f"{-speed[c] / units.RPM:.1f} rpm beyond its range ([drive_train] speed range)",
                        control=name, excess_deg=None, point=point)
    over_hi = point.controls - limited.upper
    over_lo = limited.lower - point.controls
    excess = np.maximum(over_hi, over_lo)
    i = int(np.argmax(excess))
    if excess[i] > 1e-9:
        bound = limited.upper[i] if over_hi[i] >= over_lo[i] else limited.lower[i]
        name = CONTROL_NAMES[i]
        raise TrimError(
            f"no trim within the control limits: {name} needs {point.controls[i] / units.DEG:.2f} deg, "
            f"beyond its limit {bound / units.DEG:.2f} deg by {excess[i] / units.DEG:.2f} deg",
            control=name, excess_deg=float(excess[i] / units.DEG), point=point)
