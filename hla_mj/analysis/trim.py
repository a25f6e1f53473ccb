"""Trim: the operating point where the vehicle (and payload) do not accelerate.

The paper's trim "is an iterative calculation of control positions required
to null vehicle (and payload) accelerations at selected orientations,
velocities, and local wind directions". :func:`trim` does exactly that in
the MuJoCo model: the unknowns are the six mixer commands (and, slung, the
payload's position and attitude under the hull); the residuals are MuJoCo's
own accelerations ``qacc`` of the hull (and payload) at the trial state,
driven to zero by a Powell hybrid root finder with a finite-difference
Jacobian.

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
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES, MixerParams
from hla_mj.simulation.airship import Airship

__all__ = ["TrimError", "TrimCondition", "OperatingPoint", "trim", "trimmed"]

_FLIP = np.array([1.0, -1.0, -1.0])
#: Residual scaling: angular accelerations are weighted by this length (m).
_ANG_SCALE = 30.0
#: Convergence: max residual acceleration, m/s^2 (and rad/s^2 x 30 m).
TRIM_TOL = 1e-7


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
        mujoco.mj_forward(ship.model, d)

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
         check_limits: bool = True, **condition_kw) -> OperatingPoint:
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

    Raises
    ------
    TrimError
        Naming the saturating control and its excess over the limit, or
        saying that the iteration did not converge.
    """
    cond = condition if condition is not None else TrimCondition(**condition_kw)
    ship.set_wind(cond.wind())
    limited = ship.mixer
    ship.mixer = _unlimited(limited)
    try:
        return _solve(ship, cond, limited, initial_commands, tol, check_limits)
    finally:
        ship.mixer = limited


def _solve(ship: Airship, cond: TrimCondition, limited: MixerParams, initial, tol, check_limits):
    m, d = ship.model, ship.data
    u = cond.speed
    v = cond.speed * math.tan(cond.sideslip)
    # Ground velocity in body axes for the fixed attitude; climb is vertical (earth).
    from hla_mj.core.frames import R_from_euler
    R_eb = R_from_euler(cond.phi, cond.theta, cond.psi)
    vel_e = R_eb @ np.array([u, v, 0.0]) + np.array([0.0, 0.0, -cond.climb])
    vel_b = R_eb.T @ vel_e
    d.ctrl[:] = 0.0
    d.time = 0.0

    on_ground = cond.payload_on_ground
    if on_ground and not (ship.payload_free and ship.ground_contact and ship.sling_attached):
        raise TrimError("payload_on_ground: needs the slung configuration with ground contact "
                        "(Airship(config='slung', ground_contact=True)) and the sling attached")
    free_payload = ship.payload_free and not on_ground
    hull_free = ship.hull_free
    n_cmd = 6 if hull_free else 0
    n_pay = 6 if free_payload else 0
    altitude = cond.altitude
    if on_ground:
        ship.set_flight_state(u=vel_b[0], v=vel_b[1], w=vel_b[2], phi=cond.phi, theta=cond.theta,
                              psi=cond.psi, place_payload=False)
        altitude, p_pos, p_quat = ship.ground_pose(cond.sling_slack)
        ship.set_payload_pose(p_pos, p_quat)

    def set_state(x):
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
    if _converged(r, tol):
        x, r = _snap_lateral(resid, x, r, n_cmd, n_pay)
    if on_ground:
        set_state(x)
        ship.settle_payload()
        r = resid(x)
    point = _point(ship, cond, x, r, nfev, payload_trimmed=free_payload)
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
    if check_limits and hull_free:
        _check_limits(point, limited)
    point.limit_margin = np.minimum(point.controls - limited.lower, limited.upper - point.controls)
    return point


def _snap_lateral(resid, x: np.ndarray, r: np.ndarray, n_cmd: int, n_pay: int):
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
    lat = [i for i in (1, 3, 5) if i < n_cmd] + [n_cmd + i for i in (1, 3, 5) if i < n_pay]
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
        J = np.empty((len(r), n))
        for i in range(n):
            h = 1e-7 * max(1.0, abs(x[i]))
            xi = x.copy()
            xi[i] += h
            J[:, i] = (f(xi) - r) / h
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
    return OperatingPoint(
        config=ship.config, condition=cond, qpos=d.qpos.copy(), qvel=d.qvel.copy(),
        ctrl=d.ctrl.copy(), commands=d.ctrl[0:6].copy(), controls=loads.controls.copy(),
        limit_margin=np.zeros(16), power=rp + pp, residual=d.qacc.copy(),
        rotor_power=rp.copy(), propeller_power=pp.copy(), rotor_thrust=rt.copy(),
        propeller_thrust=pt.copy(), iterations=nfev, extras=extras)


def _check_limits(point: OperatingPoint, limited: MixerParams) -> None:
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
