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
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from hla_mj.core import units
from hla_mj.core.frames import R_from_euler
from hla_mj.forces.mixer import COMMANDS
from hla_mj.vehicle.mjcf import CTRL_NAMES
from hla_mj.core.validation import (ParameterError, get_bool, get_float, get_str, get_table)

__all__ = ["CHANNELS", "REFERENCES", "MEASUREMENTS", "SensorDef", "FCSParams",
           "FlightControlSystem", "load_controller", "default_controller_path",
           "closed_loop_system", "ClosedLoop", "root_table", "pendulum_fraction",
           "sensor_jacobian", "CONTROLLER_FILE", "controller_matrices", "LinearPlant",
           "linear_plant", "closed_loop_matrix", "controller_from_dict", "LOOP_VARIABLE",
           "match_payload_modes", "closed_loop_modes", "closed_loop_analysis", "ClosedLoopAnalysis"]

#: Loop channels, in the order of the mixer commands (``data.ctrl[0:6]``).
CHANNELS = COMMANDS
#: References (SI): body velocities u v w (m/s) at the velocity sensor, attitude phi theta
#: psi (rad), position north, east (m) and altitude h (m, up) of the velocity sensor point.
REFERENCES = ("u", "v", "w", "phi", "theta", "psi", "north", "east", "h")
#: Measurements (SI), as :meth:`FlightControlSystem.measure` returns them.
MEASUREMENTS = ("phi", "theta", "psi", "p", "q", "r", "u", "v", "w", "north", "east", "h")
#: Default controller file name, beside the vehicle file.
CONTROLLER_FILE = "controller.toml"

_FLIP = np.array([1.0, -1.0, -1.0])
_SS = np.outer(_FLIP, _FLIP)            # S R S elementwise
_VEL_SIGN = np.array([1.0, 1.0, -1.0])  # heave: positive command = upward (-w)
_ATT = slice(3, 6)
_VEL = slice(0, 3)
#: Scheduled quantities (n_breakpoints, 6) in SI, in the order of the packed table.
_SCHED = ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim")
_NS = len(_SCHED)
CTRL_INDEX = {n: i for i, n in enumerate(CTRL_NAMES)}


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class SensorDef:
    """A sensor on the hull.

    Attributes
    ----------
    position_b : ndarray (3,) or None
        Location, hull body axes (x fwd, y right, z down) from the hull c.v.,
        m; ``None``: at the vehicle c.g. of the configuration.
    orientation : ndarray (3,)
        Roll, pitch, yaw of the sensor axes relative to the hull body axes,
        rad (3-2-1).
    """
    position_b: np.ndarray | None = None
    orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def R(self) -> np.ndarray:
        """Sensor axes -> hull body axes (3, 3)."""
        return R_from_euler(*self.orientation)


@dataclass(frozen=True)
class FCSParams:
    """Controller parameters, SI.

    Attributes
    ----------
    airspeed : ndarray (n,)
        Schedule breakpoints, m/s (increasing).
    kp : ndarray (n, 6)
        Proportional gain on the error: attitude channels rad/rad, velocity
        channels rad/(m/s).
    kd : ndarray (n, 6)
        Body-rate gain (roll, pitch, yaw), rad/(rad/s); zero for surge, sway, heave.
    ki : ndarray (n, 6)
        Integral gain: attitude channels 1/s, velocity channels rad/m.
    kx : ndarray (n, 6)
        Position gain of surge, sway, heave (velocity command per position
        error), 1/s; zero for the attitude channels.
    out_lo, out_hi : ndarray (n, 6)
        Loop output limits, rad (absolute command values).
    int_lo, int_hi : ndarray (n, 6)
        Integral-term limits, rad (absolute).
    vlim : ndarray (n, 6)
        Limit on the velocity command from the position error, m/s (surge,
        sway, heave; unused for the attitude channels).
    crossfeed : ndarray (n, 6, 6)
        ``X[j, i]``: command j per unit loop output i (deviation from trim).
    enabled : ndarray (6,) of bool
        Loops closed (an open loop holds its trim command).
    sample_time : float
        Update interval, s; 0: every call (every physics step).
    position_hold : bool
        Hover station keeping: position loops around surge, sway, heave.
    sensors : dict
        ``"attitude"``, ``"rate"``, ``"velocity"``: :class:`SensorDef`.
    source : dict
        Where each loop's numbers came from (channel -> text), and ``"file"``.
    design : dict
        The design record written by ``scripts/design_gains.py`` (paper units).
    """
    airspeed: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    kx: np.ndarray
    out_lo: np.ndarray
    out_hi: np.ndarray
    int_lo: np.ndarray
    int_hi: np.ndarray
    vlim: np.ndarray
    crossfeed: np.ndarray
    enabled: np.ndarray = field(default_factory=lambda: np.ones(6, dtype=bool))
    sample_time: float = 0.0
    position_hold: bool = False
    sensors: Mapping[str, SensorDef] = field(default_factory=lambda: {
        "attitude": SensorDef(np.zeros(3)), "rate": SensorDef(np.zeros(3)), "velocity": SensorDef(None)})
    source: Mapping[str, str] = field(default_factory=dict)
    design: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.airspeed)
        if n < 1 or np.any(np.diff(self.airspeed) <= 0):
            raise ParameterError("schedule airspeeds: expected one or more increasing values")
        for k in _SCHED:
            a = getattr(self, k)
            if a.shape != (n, 6):
                raise ParameterError(f"{k}: expected shape ({n}, 6), got {a.shape}")
        if self.crossfeed.shape != (n, 6, 6):
            raise ParameterError(f"crossfeed: expected shape ({n}, 6, 6), got {self.crossfeed.shape}")
        if np.any(self.out_lo > self.out_hi) or np.any(self.int_lo > self.int_hi):
            raise ParameterError("limits: a lower limit is above its upper limit")

    def packed(self) -> np.ndarray:
        """The scheduled values as one table (n, 9 * 6 + 36) for one interpolation."""
        n = len(self.airspeed)
        return np.concatenate([getattr(self, k) for k in _SCHED] + [self.crossfeed.reshape(n, 36)],
                              axis=1)

    def at(self, airspeed: float) -> dict:
        """Scheduled values at an airspeed (m/s): dict of (6,) arrays and ``crossfeed`` (6, 6)."""
        row = _interp_rows(self.airspeed, self.packed(), airspeed)
        out = {k: row[6 * i:6 * i + 6] for i, k in enumerate(_SCHED)}
        out["crossfeed"] = row[6 * _NS:].reshape(6, 6)
        return out

    def with_changes(self, **kw) -> "FCSParams":
        """A copy with fields replaced (e.g. ``position_hold=True``, ``sample_time=0.1``)."""
        return replace(self, **kw)


def _interp_rows(x: np.ndarray, T: np.ndarray, xq: float) -> np.ndarray:
    """Row of table ``T`` (n, m) linearly interpolated at ``xq``, clamped at the ends."""
    n = len(x)
    if n == 1 or xq <= x[0]:
        return T[0].copy()
    if xq >= x[-1]:
        return T[-1].copy()
    i = int(np.searchsorted(x, xq)) - 1
    f = (xq - x[i]) / (x[i + 1] - x[i])
    return T[i] * (1.0 - f) + T[i + 1] * f


# ----------------------------------------------------------------------------- file
def default_controller_path(vehicle=None) -> Path:
    """The controller file beside a vehicle file (default: the built-in BQR)."""
    if vehicle is None:
        from hla_mj.vehicle.definition import default_vehicle_path
        return default_vehicle_path().parent / CONTROLLER_FILE
    return Path(vehicle.path).parent / CONTROLLER_FILE


_ATT_KEYS = {"kp": ("attitude_gain_deg_per_deg", 1.0, 0.0, 100.0),
             "kd": ("rate_gain_deg_per_deg_per_s", 1.0, 0.0, 1000.0),
             "ki": ("integral_gain_deg_per_deg_s", 1.0, 0.0, 100.0)}
_VEL_KEYS = {"kp": ("velocity_gain_deg_per_ft_s", units.DEG / units.FT, 0.0, 100.0),
             "ki": ("integral_gain_deg_per_ft", units.DEG / units.FT, 0.0, 100.0),
             "kx": ("position_gain_ft_s_per_ft", 1.0, 0.0, 10.0),
             "vlim": ("position_velocity_limit_ft_s", units.FT, 0.0, 100.0)}
#: Loop variable of each channel (for messages and recording names).
LOOP_VARIABLE = dict(zip(CHANNELS, ("u", "v", "w", "phi", "theta", "psi")))


def _schedule(d: Mapping, key: str, path: str, n: int, lo: float, hi: float, default=None) -> np.ndarray:
    """A scheduled number: one value (constant) or a list of one per breakpoint."""
    full = f"{path}.{key}"
    if key not in d:
        if default is None:
            raise ParameterError(f"{full}: missing (a number in [{lo:g}, {hi:g}], or a list of {n})")
        return np.full(n, float(default))
    v = d[key]
    if isinstance(v, (list, tuple)):
        if len(v) != n:
            raise ParameterError(f"{full}: expected {n} values (one per schedule airspeed), got {len(v)}")
        return np.array([get_float({f"{key}[{i}]": x}, f"{key}[{i}]", path, lo, hi)
                         for i, x in enumerate(v)])
    return np.full(n, get_float(d, key, path, lo, hi))


def _limits(d: Mapping, key: str, path: str, n: int, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """``[lo, hi]`` or one ``[lo, hi]`` per breakpoint, deg."""
    full = f"{path}.{key}"
    if key not in d:
        raise ParameterError(f"{full}: missing ([low, high] in deg, or one pair per schedule airspeed)")
    v = d[key]
    pairs = v if (isinstance(v, list) and v and isinstance(v[0], list)) else [v] * n
    if len(pairs) != n or any(not isinstance(p, list) or len(p) != 2 for p in pairs):
        raise ParameterError(f"{full}: expected [low, high] or {n} pairs [low, high], got {v!r}")
    a = np.array([[get_float({"x": x}, "x", f"{full}[{i}]", lo, hi) for x in p] for i, p in enumerate(pairs)])
    if np.any(a[:, 0] > a[:, 1]):
        raise ParameterError(f"{full}: low above high")
    return a[:, 0] * units.DEG, a[:, 1] * units.DEG


def _sensor(d: Mapping, path: str, default_at_cg: bool) -> SensorDef:
    pos = d.get("position_ft", "cg" if default_at_cg else [0.0, 0.0, 0.0])
    if isinstance(pos, str):
        if pos != "cg":
            raise ParameterError(f"{path}.position_ft: expected [x, y, z] (ft) or \"cg\", got {pos!r}")
        p = None
    else:
        if not isinstance(pos, list) or len(pos) != 3:
            raise ParameterError(f"{path}.position_ft: expected [x, y, z] (ft) or \"cg\", got {pos!r}")
        p = np.array([get_float({"x": x}, "x", f"{path}.position_ft[{i}]", -1000.0, 1000.0)
                      for i, x in enumerate(pos)]) * units.FT
    o = d.get("orientation_deg", [0.0, 0.0, 0.0])
    if not isinstance(o, list) or len(o) != 3:
        raise ParameterError(f"{path}.orientation_deg: expected [roll, pitch, yaw] (deg), got {o!r}")
    ang = np.array([get_float({"x": x}, "x", f"{path}.orientation_deg[{i}]", -180.0, 180.0)
                    for i, x in enumerate(o)]) * units.DEG
    return SensorDef(p, ang)


def load_controller(path: str | Path | None = None, vehicle=None) -> FCSParams:
    """Read a controller file (paper units, unit in every key) into :class:`FCSParams`.

    Parameters
    ----------
    path : path, optional
        Default: ``controller.toml`` beside the vehicle file
        (:func:`default_controller_path`).
    vehicle : Vehicle, optional
        Whose folder holds the default file.

    Raises
    ------
    ParameterError
        Naming the field and the accepted range.
    FileNotFoundError

    Notes
    -----
    File layout (``models/bqr/controller.toml`` is the example)::

        [controller]
        sample_time_s = 0.0            # 0: every physics step
        position_hold = false          # hover station keeping
        schedule_airspeed_ft_s = [0.0, 44.0, 100.0]

        [sensors.attitude]             # also [sensors.rate], [sensors.velocity]
        position_ft = [0.0, 0.0, 0.0]  # hull axes from the c.v.; "cg": vehicle c.g.
        orientation_deg = [0.0, 0.0, 0.0]   # roll, pitch, yaw relative to the hull

        [loops.pitch]                  # roll, yaw alike
        attitude_gain_deg_per_deg = [..]     # one value, or one per schedule airspeed
        rate_gain_deg_per_deg_per_s = [..]   # deg of command per deg/s of rate
        integral_gain_deg_per_deg_s = [..]   # deg of command per deg s of error
        output_limits_deg = [-6.0, 6.0]      # or one [low, high] per airspeed
        integrator_limits_deg = [-3.0, 3.0]
        source = "..."

        [loops.surge]                  # sway, heave alike
        velocity_gain_deg_per_ft_s = [..]
        integral_gain_deg_per_ft = [..]      # deg of command per ft of velocity error integral
        position_gain_ft_s_per_ft = [..]     # position hold only
        position_velocity_limit_ft_s = 5.0
        output_limits_deg = [..]
        integrator_limits_deg = [..]

        [crossfeed]                    # optional
        roll_to_yaw_deg_per_deg = [..] # command of yaw per deg of roll-loop output

        [design]                       # the design record (informative)
    """
    p = Path(path) if path is not None else default_controller_path(vehicle)
    with open(p, "rb") as f:
        raw = tomllib.load(f)
    return controller_from_dict(raw, str(p))


def controller_from_dict(raw: Mapping[str, Any], where: str = "<dict>") -> FCSParams:
    """:class:`FCSParams` from the tables of a controller file (see :func:`load_controller`)."""
    c = get_table(raw, "controller", "")
    bp_raw = c.get("schedule_airspeed_ft_s", [0.0])
    if not isinstance(bp_raw, list) or not bp_raw:
        raise ParameterError("controller.schedule_airspeed_ft_s: expected a list of airspeeds (ft/s)")
    bp = np.array([get_float({"x": x}, "x", f"controller.schedule_airspeed_ft_s[{i}]", 0.0, 500.0)
                   for i, x in enumerate(bp_raw)])
    if np.any(np.diff(bp) <= 0):
        raise ParameterError("controller.schedule_airspeed_ft_s: must increase")
    n = len(bp)
    ts = get_float(c, "sample_time_s", "controller", 0.0, 10.0, default=0.0)
    ph = get_bool(c, "position_hold", "controller", default=False)
    loops = get_table(raw, "loops", "")
    T = {k: np.zeros((n, 6)) for k in _SCHED}
    enabled = np.ones(6, dtype=bool)
    source = {"file": where}
    for j, ch in enumerate(CHANNELS):
        path = f"loops.{ch}"
        t = get_table(loops, ch, "loops")
        enabled[j] = get_bool(t, "enabled", path, default=True)
        keys = _ATT_KEYS if j >= 3 else _VEL_KEYS
        for k, (key, scale, lo, hi) in keys.items():
            dflt = 0.0 if k in ("kx", "vlim") else None
            T[k][:, j] = _schedule(t, key, path, n, lo, hi, default=dflt) * scale
        T["out_lo"][:, j], T["out_hi"][:, j] = _limits(t, "output_limits_deg", path, n, -90.0, 90.0)
        T["int_lo"][:, j], T["int_hi"][:, j] = _limits(t, "integrator_limits_deg", path, n, -90.0, 90.0)
        if "source" in t:
            source[ch] = get_str(t, "source", path)
        known = {v[0] for v in keys.values()} | {"enabled", "output_limits_deg", "integrator_limits_deg",
                                                 "source"}
        extra = set(t) - known
        if extra:
            raise ParameterError(f"{path}: unknown key(s) {sorted(extra)}; accepted {sorted(known)}")
    X = np.zeros((n, 6, 6))
    for key, v in dict(raw.get("crossfeed", {})).items():
        if key == "source":
            continue
        parts = key.removesuffix("_deg_per_deg").split("_to_")
        if not key.endswith("_deg_per_deg") or len(parts) != 2 or parts[0] not in CHANNELS \
                or parts[1] not in CHANNELS or parts[0] == parts[1]:
            raise ParameterError(f"crossfeed.{key}: expected <from>_to_<to>_deg_per_deg with channels "
                                 f"{list(CHANNELS)}")
        X[:, CHANNELS.index(parts[1]), CHANNELS.index(parts[0])] = _schedule(
            raw["crossfeed"], key, "crossfeed", n, -10.0, 10.0)
    sens = dict(raw.get("sensors", {}))
    sensors = {name: _sensor(dict(sens.get(name, {})), f"sensors.{name}", name == "velocity")
               for name in ("attitude", "rate", "velocity")}
    extra = set(sens) - set(sensors)
    if extra:
        raise ParameterError(f"sensors: unknown sensor(s) {sorted(extra)}; accepted {sorted(sensors)}")
    return FCSParams(bp * units.FT, *(T[k] for k in _SCHED), X, enabled, ts, ph, sensors, source,
                     dict(raw.get("design", {})))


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


def _measure(g: _Geometry, qpos: np.ndarray, qvel: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Sensor values (12,) in :data:`MEASUREMENTS` order, SI."""
    qa, a = g.qa, g.a
    mujoco.mju_quat2Mat(g.R_buf, qpos[qa + 3:qa + 7])
    R = g.R_buf.reshape(3, 3) * _SS                 # body FRD -> NED
    w = qvel[a + 3:a + 6] * _FLIP                   # body rates FRD
    vo = (qvel[a:a + 3] * _FLIP) @ R                # origin velocity, body FRD
    r = g.r_vel
    vp = vo + np.array([w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]])
    Rs = R @ g.R_att                                # attitude-sensor axes -> NED
    out[0] = math.atan2(Rs[2, 1], Rs[2, 2])
    out[1] = -math.asin(max(-1.0, min(1.0, Rs[2, 0])))
    out[2] = math.atan2(Rs[1, 0], Rs[0, 0])
    out[3:6] = g.R_rate_T @ w
    out[6:9] = g.R_vel_T @ vp
    x = qpos[qa:qa + 3] * _FLIP + R @ r             # NED position of the sensor point
    out[9] = x[0]
    out[10] = x[1]
    out[11] = -x[2]
    return out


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
        loops), ``measurement`` (12, :data:`MEASUREMENTS`), ``reference``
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
                 position_hold: bool | None = None, sample_time: float | None = None):
        if params is None:
            params = load_controller(vehicle=ship.vehicle if ship is not None else None)
        elif isinstance(params, (str, Path)):
            params = load_controller(params)
        if position_hold is not None:
            params = params.with_changes(position_hold=bool(position_hold))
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
        self._i_step = 0
        z6 = lambda: np.zeros(6)  # noqa: E731
        self.internals: dict[str, np.ndarray] = {
            "error": z6(), "proportional": z6(), "integrator": z6(), "output": z6(),
            "command": z6(), "hold": z6(), "output_saturated": z6(), "integrator_limited": z6(),
            "velocity_command": np.zeros(3), "measurement": np.zeros(12), "reference": self.reference,
            "airspeed": np.zeros(1), "time": np.zeros(1)}
        self._y0 = np.zeros(6)
        self._t_next = -math.inf
        self._dt = 0.0
        self._pilot = np.zeros(6)
        if ship is not None:
            self.bind(ship)

    # ------------------------------------------------------------------ set-up
    def bind(self, ship) -> None:
        """Attach to a ship (its indices and c.g. for the sensors)."""
        self.ship = ship
        self._geo = _Geometry(ship, self.params)
        self._dt = float(ship.model.opt.timestep)

    def measure(self, ship=None, qpos: np.ndarray | None = None, qvel: np.ndarray | None = None
                ) -> np.ndarray:
        """Sensor values (12,), SI, :data:`MEASUREMENTS` order, of a state (default the ship's)."""
        ship = ship if ship is not None else self.ship
        g = self._geo if (ship is self.ship and self._geo is not None) else _Geometry(ship, self.params)
        d = ship.data
        return _measure(g, d.qpos if qpos is None else qpos, d.qvel if qvel is None else qvel,
                        np.zeros(12))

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
        self._i_step = 0
        I["airspeed"][0] = self._airspeed()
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

    def clear_reference_steps(self) -> None:
        """Forget the scheduled reference steps."""
        self._steps.clear()
        self._i_step = 0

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
        I = self.internals
        d = self.ship.data
        while self._i_step < len(self._steps) and self._steps[self._i_step][0] <= t + 1e-9:
            _, idx, val, rel = self._steps[self._i_step]
            self.reference[idx] = val + (self._ref0[idx] if rel else 0.0)
            self._i_step += 1
        m = _measure(self._geo, d.qpos, d.qvel, I["measurement"])
        va = self._airspeed()
        I["airspeed"][0] = va
        row = _interp_rows(self._bp, self._table, va)
        kp, kd, ki, kx = row[0:6], row[6:12], row[12:18], row[18:24]
        out_lo, out_hi, int_lo, int_hi = row[24:30], row[30:36], row[36:42], row[42:48]
        vlim = row[48:51]
        X = row[54:].reshape(6, 6)
        ref = self.reference
        vc = I["velocity_command"]
        vc[:] = ref[0:3]
        if self.params.position_hold:
            dn, de, dh = ref[6] - m[9], ref[7] - m[10], ref[8] - m[11]
            c, s = math.cos(m[2]), math.sin(m[2])
            vc += np.minimum(np.maximum(kx[0:3] * np.array([c * dn + s * de, c * de - s * dn, -dh]), -vlim),
                             vlim)
        e = I["error"]
        e[_VEL] = _VEL_SIGN * (vc - m[6:9])
        e[_ATT] = ref[3:6] - m[0:3]
        e[5] = (e[5] + math.pi) % (2.0 * math.pi) - math.pi
        P = I["proportional"]
        P[:] = kp * e
        P[_ATT] -= kd[_ATT] * m[3:6]
        Iv = I["integrator"]
        raw = P + Iv
        y = np.minimum(np.maximum(raw, out_lo), out_hi)
        sat = np.sign(raw - y)
        I["output_saturated"][:] = sat
        hold = I["hold"]
        # the paper's rule: on a limit the integrator input is removed until it changes sign
        inp = ki * e * self._en_f
        np.copyto(hold, sat, where=sat != 0.0)
        hold[np.sign(inp) == -hold] = 0.0
        Iv += np.where(hold == 0.0, inp, 0.0) * (self.sample_time or self._dt)
        Ic = np.minimum(np.maximum(Iv, int_lo), int_hi)
        lim = np.sign(Iv - Ic)
        I["integrator_limited"][:] = lim
        np.copyto(hold, lim, where=lim != 0.0)
        Iv[:] = Ic
        y = np.where(self._en, y, self._y0)
        I["output"][:] = y
        I["command"][:] = y + X @ (y - self._y0) + self._pilot
        I["time"][0] = t

    # ------------------------------------------------------------------ recording
    def channels(self) -> dict:
        """Internals as recorder channels ``{name_with_unit: callable() -> float}`` (paper units)."""
        I = self.internals
        deg, fts = 1.0 / units.DEG, 1.0 / units.FT
        out = {}
        for j, ch in enumerate(CHANNELS):
            eu, es = ("ft_s", fts) if j < 3 else ("deg", deg)
            out[f"fcs_{ch}_error_{eu}"] = (lambda j=j, es=es: float(I["error"][j] * es))
            for k in ("proportional", "integrator", "output", "command"):
                out[f"fcs_{ch}_{k}_deg"] = (lambda j=j, k=k: float(I[k][j] * deg))
            for k in ("hold", "output_saturated", "integrator_limited"):
                out[f"fcs_{ch}_{k}_nd"] = (lambda j=j, k=k: float(I[k][j]))
        for i, r in enumerate(REFERENCES):
            u, sc = (("ft_s", fts) if i < 3 else ("deg", deg) if i < 6 else ("ft", fts))
            out[f"fcs_ref_{r}_{u}"] = (lambda i=i, sc=sc: float(self.reference[i] * sc))
        for i, r in enumerate(MEASUREMENTS):
            u, sc = (("deg", deg) if i < 3 else ("deg_s", deg) if i < 6 else ("ft_s", fts) if i < 9
                     else ("ft", fts))
            out[f"fcs_meas_{r}_{u}"] = (lambda i=i, sc=sc: float(I["measurement"][i] * sc))
        out["fcs_airspeed_ft_s"] = lambda: float(I["airspeed"][0] * fts)
        return out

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
            from hla_mj.analysis.linearize import apply_operating_point
            apply_operating_point(operating_point, ship)
        psi0, va = self._trim_heading_airspeed(ship)
        A, B, C, D = controller_matrices(self.params.at(va), self._en, self.params.position_hold, psi0)
        return control.ss(A, B, C, D, states=[f"i_{c}" for c in CHANNELS],
                          inputs=[f"m_{n}" for n in MEASUREMENTS] + [f"ref_{n}" for n in REFERENCES]
                          + [f"pilot_{c}" for c in CHANNELS],
                          outputs=[f"cmd_{c}" for c in CHANNELS], name="fcs")

    def _trim_heading_airspeed(self, ship) -> tuple[float, float]:
        g = _Geometry(ship, self.params)
        m0 = _measure(g, ship.data.qpos, ship.data.qvel, np.zeros(12))
        mujoco.mj_forward(ship.model, ship.data)
        return float(m0[2]), float(np.linalg.norm(ship.loads.v_rel_b[0]))


def controller_matrices(s: Mapping[str, np.ndarray], enabled: np.ndarray | None = None,
                        position_hold: bool = False, psi0: float = 0.0):
    """State-space matrices of the linear controller for scheduled values ``s`` (SI).

    Parameters
    ----------
    s : dict
        As :meth:`FCSParams.at` returns: ``kp kd ki kx`` (6,) and ``crossfeed`` (6, 6).
    enabled : array (6,) of bool, optional
    position_hold : bool
    psi0 : float
        Trim heading of the attitude sensor, rad (frame of the position errors).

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
    X = np.asarray(s["crossfeed"], dtype=float)
    c, sn = math.cos(psi0), math.sin(psi0)
    H = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, -1.0]])   # (north, east, h) -> fwd, right, down
    Er = np.zeros((6, 9))                    # error e = Er ref - Em m
    Em = np.zeros((6, 12))
    for j in range(3):
        Er[j, j] = _VEL_SIGN[j]
        Em[j, 6 + j] = _VEL_SIGN[j]
        Er[j, 6:9] = _VEL_SIGN[j] * kx[j] * H[j]
        Em[j, 9:12] = _VEL_SIGN[j] * kx[j] * H[j]
        Er[3 + j, 3 + j] = 1.0
        Em[3 + j, j] = 1.0
    Rf = np.zeros((6, 12))                   # body-rate feedback
    Rf[3:6, 3:6] = np.diag(kd[3:6])
    M = np.eye(6) + X
    A = np.zeros((6, 6))
    B = np.hstack([-ki[:, None] * Em, ki[:, None] * Er, np.zeros((6, 6))])
    C = M
    D = np.hstack([M @ (-(kp[:, None] * Em) - Rf), M @ (kp[:, None] * Er), np.eye(6)])
    return A, B, C, D


# ----------------------------------------------------------------------------- closed loop
def sensor_jacobian(fcs: FlightControlSystem, ship, eps: float = 1e-6) -> np.ndarray:
    """``dm/d(dq, qvel)`` (12 x 2nv) of the sensors at the ship's state, centred differences.

    MuJoCo tangent coordinates (``mj_integratePos`` for the rotations), as
    :func:`hla_mj.analysis.linearize.continuous_jacobians`.
    """
    from hla_mj.analysis.linearize import tangent_jacobian
    g = _Geometry(ship, fcs.params)
    buf = np.zeros(12)
    angles = np.zeros(12, dtype=bool)
    angles[0:3] = True
    return tangent_jacobian(ship.model, ship.data, lambda q, v: _measure(g, q, v, buf).copy(),
                            angles, eps)


@dataclass
class LinearPlant:
    """The open-loop plant as the controller sees it (SI, paper states).

    Attributes
    ----------
    A : ndarray (n, n)
    B : ndarray (n, 12)
        Inputs :attr:`inputs`: the six mixer commands (rad) and the six gusts (m/s).
    C : ndarray (12, n)
        Sensor values (:data:`MEASUREMENTS`) per state.
    states : tuple of str
        All paper states of the configuration (hull position included).
    inputs : tuple of str
    model : LinearModel
        From :func:`hla_mj.analysis.linearize.linearize`.
    psi0, airspeed : float
        Trim heading (rad) and measured airspeed (m/s) for the controller.
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    states: tuple
    inputs: tuple
    model: Any
    psi0: float
    airspeed: float

    @property
    def sling_drop(self) -> float:
        """Sling drop of the linear model, m (0 without a slung payload): the arm
        :func:`pendulum_fraction` turns relative attitude into motion with."""
        return float(getattr(self.model, "payload_ref_length", 0.0) or 0.0)

    def select(self, position_hold: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
        """``A, B, C, states`` without the hull position (exact) unless position hold is on."""
        keep = [i for i, n in enumerate(self.states) if position_hold or n not in ("x", "y", "h")]
        return (self.A[np.ix_(keep, keep)], self.B[keep], self.C[:, keep],
                tuple(self.states[i] for i in keep))


def linear_plant(operating_point, ship, fcs: FlightControlSystem, eps: float = 1e-6) -> LinearPlant:
    """Linearize the plant with the controller's sensors at an operating point."""
    from hla_mj.analysis.linearize import linearize, state_map_jacobian
    lm = linearize(operating_point, ship, states="all", inputs=("commands", "gusts"), eps=eps)
    G = lm.tangent[2] if getattr(lm, "tangent", None) is not None else state_map_jacobian(ship)
    Cm = sensor_jacobian(fcs, ship, eps) @ np.linalg.inv(G)
    inputs = tuple(lm.inputs)
    B = lm.B_full[:, [CTRL_INDEX[n] for n in inputs]]
    psi0, va = fcs._trim_heading_airspeed(ship)
    return LinearPlant(lm.A_full.copy(), B, Cm, tuple(lm.all_states), inputs, lm, psi0, va)


def closed_loop_matrix(plant: LinearPlant, s: Mapping[str, np.ndarray], enabled=None,
                       position_hold: bool = False, full: bool = False):
    """Closed-loop system matrix by direct algebra (fast; for design loops).

    The same system as :func:`closed_loop_system` builds with
    ``control.interconnect`` (tested): states the plant's (position dropped
    unless ``position_hold``) then the six integrators.

    Returns
    -------
    A : ndarray (n, n)
    states : tuple of str
    B_ref, C_meas : ndarray (n, 9), (12, n)
        Only with ``full``: the reference inputs (:data:`REFERENCES`, SI) and
        the sensor outputs (:data:`MEASUREMENTS`).
    """
    A, B, C, st = plant.select(position_hold)
    Ak, Bk, Ck, Dk = controller_matrices(s, enabled, position_hold, plant.psi0)
    Bc = B[:, :6]
    Dm, Bm = Dk[:, :12], Bk[:, :12]
    top = np.hstack([A + Bc @ Dm @ C, Bc @ Ck])
    bot = np.hstack([Bm @ C, Ak])
    Acl = np.vstack([top, bot])
    names = st + tuple(f"i_{c}" for c in CHANNELS)
    if not full:
        return Acl, names
    Br = np.vstack([Bc @ Dk[:, 12:21], Bk[:, 12:21]])
    Cm = np.hstack([C, np.zeros((12, 6))])
    return Acl, names, Br, Cm


@dataclass
class ClosedLoop:
    """A closed-loop linear model and its roots.

    Attributes
    ----------
    sys : control.StateSpace
        States: the plant's paper states (SI; without the hull position
        x, y, h unless position hold is on) then the integrators
        ``i_<channel>`` (rad). Inputs: ``ref_<name>`` (9, SI), ``pilot_<channel>``
        (6, rad), ``gust_*`` (6, m/s). Outputs: the plant states, the
        commands ``cmd_<channel>`` (rad) and the measurements ``m_<name>``.
    poles : ndarray
        Closed-loop eigenvalues, 1/s (sorted by real part, largest first).
    roots : list of dict
        :func:`root_table` of the poles (paper notation).
    open_loop_poles : ndarray
        The plant's eigenvalues over the same plant states, 1/s.
    plant : LinearPlant
    controller : control.StateSpace
    pendulum, open_loop_pendulum : ndarray
        :func:`pendulum_fraction` of each pole (NaN without a slung payload).
    states : tuple of str
        State names of ``sys`` (plant states, then ``i_<channel>``).
    payload_modes : list of (complex, complex or None)
        Each open-loop payload mode (pendulum, yaw, bounce of the slung
        load) and its closed-loop counterpart (:func:`match_payload_modes`).
    is_payload : ndarray of bool
        Closed-loop poles that are counterparts of payload modes (both
        roots of a pair); the others are the vehicle's (hull) modes.
    """
    sys: Any
    poles: np.ndarray
    roots: list
    open_loop_poles: np.ndarray
    plant: Any
    controller: Any
    pendulum: np.ndarray
    open_loop_pendulum: np.ndarray
    states: tuple
    payload_modes: list = field(default_factory=list)
    is_payload: np.ndarray | None = None

    def __iter__(self):
        return iter((self.sys, self.roots))

    @property
    def stable(self) -> bool:
        """All closed-loop roots in the left half plane."""
        return bool(np.all(self.poles.real < 0.0))


def root_table(poles: np.ndarray, tol: float = 1e-9) -> list[dict]:
    """Roots in the paper's notation (Table 2): ``1/T`` or ``[zeta, omega]``.

    Parameters
    ----------
    poles : array of complex, 1/s

    Returns
    -------
    list of dict
        Real roots ``{"kind": "real", "one_over_T_1_s": -s, "real_1_s": s}``
        (positive ``1/T`` is stable, as the paper's parentheses), each
        complex pair once ``{"kind": "oscillatory", "zeta_nd", "omega_rad_s",
        "real_1_s", "imag_rad_s"}``; ordered by real part, largest first.
    """
    out = []
    for s in sorted(np.asarray(poles, dtype=complex), key=lambda z: (-z.real, -z.imag)):
        if abs(s.imag) <= tol * max(1.0, abs(s)):
            out.append({"kind": "real", "one_over_T_1_s": float(-s.real), "real_1_s": float(s.real)})
        elif s.imag > 0:
            w = abs(s)
            out.append({"kind": "oscillatory", "zeta_nd": float(-s.real / w), "omega_rad_s": float(w),
                        "real_1_s": float(s.real), "imag_rad_s": float(s.imag)})
    return out


def pendulum_fraction(A: np.ndarray, states: Sequence[str], eig=None, *,
                      arm_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and the share of payload motion relative to the hull in each mode.

    For each eigenvector: ``|r| / (|r| + |v_cg| / |lambda|)`` with ``r`` the
    payload's motion relative to the hull: its c.g. position relative to the
    hull c.v. (hull axes, m; states ``x_p y_p z_p``) and, with ``arm_m``, its
    attitude relative to the hull's (``phi_p - phi`` ...) times ``arm_m``,
    ``|r|^2 = |r_p|^2 + arm_m^2 |d att|^2`` (so the payload's yaw vibration,
    a rotation on the cables with little c.g. motion, counts as payload
    motion); ``v_cg / lambda`` the hull c.g. displacement (m). Near 1: the
    payload swings, bounces or twists on its cables while the hull barely
    moves (the payload modes of Table 2 line e); near 0: payload and hull
    move together (vehicle modes). NaN without a slung payload. State names
    may carry a subsystem prefix (``plant_x_p``).

    Parameters
    ----------
    A : ndarray (n, n)
    states : sequence of str
    eig : (eigenvalues, eigenvectors), optional
        ``np.linalg.eig(A)`` if already computed.
    arm_m : float
        Length that turns relative attitude (rad) into motion (m); the sling
        drop (``LinearModel.payload_ref_length``) is natural. 0: c.g. only.

    Returns
    -------
    eigenvalues : ndarray (n,)
    fraction : ndarray (n,)
    """
    lam, V = np.linalg.eig(A) if eig is None else eig
    st = [n.split("_", 1)[1] if n.startswith(("plant_", "fcs_")) else n for n in states]
    if "x_p" not in st:
        return lam, np.full(len(lam), np.nan)
    ip = [st.index(s) for s in ("x_p", "y_p", "z_p")]
    ih = [st.index(s) for s in ("u", "v", "w")]
    rp = np.linalg.norm(V[ip, :], axis=0)
    if arm_m > 0.0:
        ia = [st.index(s) for s in ("phi_p", "theta_p", "psi_p")]
        ja = [st.index(s) for s in ("phi", "theta", "psi")]
        rp = np.sqrt(rp ** 2 + (arm_m * np.linalg.norm(V[ia, :] - V[ja, :], axis=0)) ** 2)
    dh = np.linalg.norm(V[ih, :], axis=0) / np.maximum(np.abs(lam), 1e-9)
    return lam, rp / np.maximum(rp + dh, 1e-300)


def match_payload_modes(open_loop: np.ndarray, open_fraction: np.ndarray, closed_loop: np.ndarray,
                        closed_fraction: np.ndarray, threshold: float = 0.5) -> list[tuple[int, int]]:
    """Closed-loop counterparts of the open loop's payload modes.

    The open loop's payload modes are its oscillatory roots with a
    :func:`pendulum_fraction` of at least ``threshold`` (the payload swings
    or bounces on the cables, Table 2 line e); each is matched, in order of
    frequency, to the nearest unused oscillatory closed-loop root whose
    fraction is at least ``0.6 threshold``.

    Returns
    -------
    list of (int, int)
        Index into ``open_loop`` and into ``closed_loop`` (-1: none found).
    """
    ol = np.asarray(open_loop)
    cl = np.asarray(closed_loop)
    ko = [k for k in np.flatnonzero((open_fraction >= threshold) & (ol.imag > 1e-6))]
    ko.sort(key=lambda k: abs(ol[k]))
    free = set(np.flatnonzero((closed_fraction >= 0.6 * threshold) & (cl.imag > 1e-6)).tolist())
    out = []
    for k in ko:
        if not free:
            out.append((int(k), -1))
            continue
        i = min(free, key=lambda i: abs(cl[i] - ol[k]))
        free.discard(i)
        out.append((int(k), int(i)))
    return out


def closed_loop_system(operating_point, ship, fcs: FlightControlSystem | None = None, *,
                       position_hold: bool | None = None, plant: LinearPlant | None = None,
                       eps: float = 1e-6) -> ClosedLoop:
    """The closed-loop linear model at an operating point, integrator states included.

    The plant is :func:`hla_mj.analysis.linearize.linearize` (paper states, SI) with
    the mixer commands and the gusts as inputs; the sensors are the
    controller's own sensor functions, differenced in MuJoCo's tangent space
    and mapped to the paper's states with the linearization's change of
    coordinates; the controller is :meth:`FlightControlSystem.linear_controller`;
    ``control.interconnect`` closes the loops (commands and measurements
    connected by name). Without position hold the hull position (x, y, h)
    is dropped (nothing depends on it: exact).

    Parameters
    ----------
    operating_point : OperatingPoint
        A trim of ``ship`` (applied to it).
    ship : Airship
    fcs : FlightControlSystem, optional
        Default: the controller file beside the ship's vehicle.
    position_hold : bool, optional
        Override the controller's station-keeping setting.
    plant : LinearPlant, optional
        A plant already linearized at this point with this controller's
        sensors (:func:`linear_plant`), to save the linearization.
    eps : float
        Finite-difference step of the linearization and the sensor Jacobian.

    Returns
    -------
    ClosedLoop
        Unpacks as ``sys, roots = closed_loop_system(...)``.

    Examples
    --------
    >>> cl = closed_loop_system(op, ship, fcs)          # doctest: +SKIP
    >>> cl.stable, cl.roots[0]                          # doctest: +SKIP
    """
    import control
    from hla_mj.analysis.linearize import apply_operating_point
    if fcs is None:
        fcs = FlightControlSystem(ship=ship)
    if position_hold is not None and position_hold != fcs.params.position_hold:
        fcs = FlightControlSystem(fcs.params.with_changes(position_hold=bool(position_hold)))
    if plant is None:
        plant = linear_plant(operating_point, ship, fcs, eps)
    else:
        apply_operating_point(operating_point, ship)
    A, B, Cm, st = plant.select(fcs.params.position_hold)
    inp = list(plant.inputs)
    Cs = np.vstack([np.eye(len(st)), Cm])
    P = control.ss(A, B, Cs, np.zeros((Cs.shape[0], B.shape[1])), states=list(st), inputs=inp,
                   outputs=list(st) + [f"m_{n}" for n in MEASUREMENTS], name="plant")
    Ak, Bk, Ck, Dk = controller_matrices(fcs.params.at(plant.airspeed), fcs._en,
                                         fcs.params.position_hold, plant.psi0)
    K = control.ss(Ak, Bk, Ck, Dk, states=[f"i_{c}" for c in CHANNELS],
                   inputs=[f"m_{n}" for n in MEASUREMENTS] + [f"ref_{n}" for n in REFERENCES]
                   + [f"pilot_{c}" for c in CHANNELS],
                   outputs=[f"cmd_{c}" for c in CHANNELS], name="fcs")
    gusts = [n for n in inp if n.startswith("gust")]
    sys = control.interconnect(
        [P, K], inplist=[f"ref_{n}" for n in REFERENCES] + [f"pilot_{c}" for c in CHANNELS] + gusts,
        outlist=list(st) + [f"cmd_{c}" for c in CHANNELS] + [f"m_{n}" for n in MEASUREMENTS],
        inputs=[f"ref_{n}" for n in REFERENCES] + [f"pilot_{c}" for c in CHANNELS] + gusts,
        outputs=list(st) + [f"cmd_{c}" for c in CHANNELS] + [f"m_{n}" for n in MEASUREMENTS],
        name="closed_loop")
    names = tuple(n.split("_", 1)[1] for n in sys.state_labels)     # drop the plant_/fcs_ prefix
    lam, frac = pendulum_fraction(sys.A, names, arm_m=plant.sling_drop)
    order = np.argsort(-lam.real, kind="stable")
    lam_o, frac_o = pendulum_fraction(A, st, arm_m=plant.sling_drop)
    oo = np.argsort(-lam_o.real, kind="stable")
    lam, frac, lam_o, frac_o = lam[order], frac[order], lam_o[oo], frac_o[oo]
    pairs = match_payload_modes(lam_o, frac_o, lam, frac)
    is_pay = np.zeros(len(lam), dtype=bool)
    for _, i in pairs:
        if i >= 0:
            is_pay[i] = True
            is_pay[np.argmin(np.abs(lam - np.conj(lam[i])))] = True
    return ClosedLoop(sys, lam, root_table(lam), lam_o, plant, K, frac, frac_o, names,
                      [(lam_o[k], lam[i] if i >= 0 else None) for k, i in pairs], is_pay)


# ----------------------------------------------------------------------------- named closed-loop modes
def _scaled(s: Mapping[str, np.ndarray], k: float) -> dict:
    out = {key: np.asarray(s[key], dtype=float) * k for key in ("kp", "kd", "ki", "kx")}
    out["crossfeed"] = np.asarray(s["crossfeed"], dtype=float)
    return out


def closed_loop_modes(cl: ClosedLoop, fcs: FlightControlSystem, steps: int = 80):
    """The closed-loop roots named by where they come from (a root locus in the loop gain).

    All gains are scaled by ``k`` from 0 (the open loop, whose roots
    :func:`hla_mj.analysis.modes.modes` names, plus six integrator roots at zero) to
    1 (the design); each root is followed along the locus (assignment
    between neighbouring steps), so a closed-loop root carries the name of
    the open-loop mode it moved from (``pitch``, ``sway-yaw 1``,
    ``lateral pendulum``, ...). Roots that start at zero (the integrators
    and the open loop's neutral roots: heading, and the positions with
    position hold) are named ``<channel> loop`` after the channel whose
    integrator dominates their eigenvector; a complex pair formed by two
    roots of different origins carries both names (``roll + sway loop``);
    repeated names are numbered, least stable first.

    Parameters
    ----------
    cl : ClosedLoop
        From :func:`closed_loop_system`.
    fcs : FlightControlSystem
        The controller it was built with.
    steps : int
        Points on the locus (log-spaced in k from 1e-5 to 1).

    Returns
    -------
    hla_mj.analysis.modes.ModeSet
        :class:`hla_mj.analysis.modes.Mode` objects over the closed-loop states
        (``eigenvector``, ``participation`` as for the open loop; ``group``
        that of the origin, or ``"loop"``); JSON with ``as_dicts()``.
    """
    from scipy.optimize import linear_sum_assignment
    from hla_mj.analysis import modes as _modes
    ph = fcs.params.position_hold
    _, _, _, st = cl.plant.select(ph)
    lin = cl.plant.model.submodel(states=st)
    ol_modes = _modes.modes(lin)
    s1 = fcs.params.at(cl.plant.airspeed)
    en = fcs._en

    def eig(k):
        A, _ = closed_loop_matrix(cl.plant, _scaled(s1, k), en, ph)
        return np.linalg.eigvals(A)

    lam = eig(0.0)
    n = len(lam)
    # names at k = 0: the open-loop modes (a pair's name on both roots); the rest start at zero
    names = [None] * n
    ol = [(m.eigenvalue, m) for m in ol_modes] + [(np.conj(m.eigenvalue), m) for m in ol_modes
                                                  if m.kind == "oscillatory"]
    zero_tol = 1e-5
    cand = [i for i in range(n) if abs(lam[i]) >= zero_tol]
    if ol and cand:
        D = np.array([[abs(lam[i] - e) for e, _ in ol] for i in cand])
        r, c = linear_sum_assignment(D)
        for a, b in zip(r, c):
            if D[a, b] < 1e-4 * max(1.0, abs(lam[cand[a]])):
                names[cand[a]] = ol[b][1]
    track = lam.copy()
    for k in np.concatenate([np.logspace(-5, 0, steps)]):
        nxt = eig(float(k))
        D = np.abs(track[:, None] - nxt[None, :])
        r, c = linear_sum_assignment(D)
        new = np.empty_like(track)
        new[r] = nxt[c]
        track = new
    # closed-loop eigenvectors at k = 1, in the order of `track`
    lam1, V = np.linalg.eig(cl.sys.A)
    D = np.abs(track[:, None] - lam1[None, :])
    r, c = linear_sum_assignment(D)
    vec = np.empty((len(lam1), n), dtype=complex)
    vec[:, r] = V[:, c]
    states = cl.states
    iint = [states.index(f"i_{ch}") for ch in CHANNELS]
    out, used = [], {}
    done = np.zeros(n, dtype=bool)
    for i in np.argsort(-track.real, kind="stable"):
        if done[i]:
            continue
        s = complex(track[i])
        osc = abs(s.imag) > 1e-9 * max(1.0, abs(s))
        if osc:
            j = int(np.argmin(np.abs(track - np.conj(s)) + np.where(done, np.inf, 0.0)
                              + np.where(np.arange(n) == i, np.inf, 0.0)))
            done[j] = True
            if s.imag < 0:
                s, i = np.conj(s), j
        done[i] = True
        v = vec[:, i]
        w = np.abs(v[iint])
        loop = f"{CHANNELS[int(np.argmax(w))]} loop"
        origins = [names[i]] + ([names[j]] if osc else [])
        labels = sorted({o.name if o is not None else loop for o in origins})
        name = " + ".join(labels)         # a pair formed by roots of two origins names both
        groups = {o.group for o in origins if o is not None}
        group = groups.pop() if len(groups) == 1 and None not in origins else "loop"
        used[name] = used.get(name, 0) + 1
        part = {}
        try:
            veh, pay = _modes._participation(lin, states, v, s)
            part = _modes._norm_dict({**veh, **pay})
        except Exception:  # pragma: no cover - naming helpers of another module
            pass
        m = _modes.Mode(name, s, "oscillatory" if osc else "real", group, v, states, participation=part)
        out.append(m)
    # number duplicate names in order of stability (least stable first)
    count: dict = {}
    for m in out:
        if used[m.name] > 1:
            count[m.name] = count.get(m.name, 0) + 1
            m.name = f"{m.name} ({count[m.name]})"
    return _modes.ModeSet(out, lin)


@dataclass
class ClosedLoopAnalysis:
    """Trim, closed-loop linear model and named closed-loop modes of one condition."""
    config: str
    speed_ft_s: float
    operating_point: Any
    closed_loop: ClosedLoop
    modes: Any
    controller_file: str
    position_hold: bool
    timestep_s: float

    def as_dict(self) -> dict:
        """The JSON of ``hla-mj modes`` (open loop) with the closed-loop fields added."""
        op = self.operating_point
        return {"config": self.config, "speed_ft_s": self.speed_ft_s, "timestep_s": self.timestep_s,
                "closed_loop": True, "controller_file": self.controller_file,
                "position_hold": self.position_hold, "stable": self.closed_loop.stable,
                "states": list(self.closed_loop.states),
                "trim_max_residual_accel": float(op.max_residual) if op is not None else None,
                "modes": self.modes.as_dicts(),
                "open_loop_roots": [[float(z.real), float(z.imag)] for z in self.closed_loop.open_loop_poles],
                "payload_modes": [{"open_loop": [float(a.real), float(a.imag)],
                                   "closed_loop": None if b is None else [float(b.real), float(b.imag)]}
                                  for a, b in self.closed_loop.payload_modes]}


def closed_loop_analysis(config: str = "unloaded", speed_ft_s: float = 44.0, *, vehicle=None,
                         controller: FCSParams | str | Path | None = None,
                         position_hold: bool | None = None, dt: float | None = None,
                         check_limits: bool = True, **trim_kw) -> ClosedLoopAnalysis:
    """Trim, close the loops and name the closed-loop modes (for ``hla-mj modes --closed-loop``).

    Parameters
    ----------
    config : {"unloaded", "loaded", "slung"}
    speed_ft_s : float
        Axial flight speed, ft/s.
    vehicle : Vehicle, optional
    controller : FCSParams or path, optional
        Default the ``controller.toml`` beside the vehicle file.
    position_hold : bool, optional
        Override the file's station-keeping setting.
    dt : float, optional
        Physics timestep, s (the roots do not depend on it).
    check_limits : bool
        Passed to :func:`hla_mj.analysis.trim.trim`.
    """
    from hla_mj.analysis.trim import trimmed
    with trimmed(config, speed_ft_s, vehicle=vehicle, dt=dt, check_limits=check_limits,
                 **trim_kw) as (ship, op):
        fcs = FlightControlSystem(controller, ship=ship, position_hold=position_hold)
        cl = closed_loop_system(op, ship, fcs)
        ms = closed_loop_modes(cl, fcs)
        return ClosedLoopAnalysis(config, float(speed_ft_s), op, cl, ms,
                                  str(fcs.params.source.get("file", "")), fcs.params.position_hold,
                                  float(ship.model.opt.timestep))
