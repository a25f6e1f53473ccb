"""The flight control system's parameters: the controller file (``controller.toml``, paper
units with the unit in every key) read into SI schedules, limits and sensor placements.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.frames import R_from_euler
from hla_mj.core.validation import (
    CheckedTable,
    ParameterError,
    check_range,
    check_structure,
    get_bool,
    get_float,
    get_int,
    get_str,
    get_table,
    read_toml,
)
from hla_mj.forces.mixer import COMMANDS
from hla_mj.vehicle.mjcf import CTRL_NAMES

__all__ = ["CHANNELS", "REFERENCES", "MEASUREMENTS", "CONTROLLER_FILE", "CTRL_INDEX", "SensorDef", "FCSParams", "default_controller_path", "LOOP_VARIABLE", "load_controller", "controller_from_dict"]


#: Loop channels, in the order of the mixer commands (``data.ctrl[0:6]``).
CHANNELS = COMMANDS


#: References (SI): body velocities u v w (m/s) at the velocity sensor, attitude phi theta
#: psi (rad), position north, east (m) and altitude h (m, up) of the velocity sensor point.
REFERENCES = ("u", "v", "w", "phi", "theta", "psi", "north", "east", "h")


#: Measurements (SI), as :meth:`FlightControlSystem.measure` returns them.
MEASUREMENTS = ("phi", "theta", "psi", "p", "q", "r", "u", "v", "w", "north", "east", "h")


#: Default controller file name, beside the vehicle file.
CONTROLLER_FILE = "controller.toml"


#: Scheduled quantities (n_breakpoints, 6) in SI, in the order of the packed table.
_SCHED = ("kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim")
#: ... and the altitude-hold gains (a keyword field of :class:`FCSParams`), packed after them.
_SCHED_PACKED = _SCHED + ("kh",)


_NS = len(_SCHED_PACKED)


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
        sway, heave; also of the altitude-hold climb-rate command); pitch: the
        limit of the altitude-hold pitch-attitude offset, rad (0: none).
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
    altitude_hold : bool
        Altitude hold at any speed (see :mod:`hla_mj.control.fcs`): the altitude error
        ``h_ref - h`` of the velocity sensor point commands a climb rate through the
        heave loop (``kh[:, 2]``, 1/s, limited by ``vlim[:, 2]``, in place of the
        position gain ``kx[:, 2]``) and a pitch-attitude offset through the pitch loop
        (``kh[:, 4]``, rad/m, limited by ``vlim[:, 4]``).
    kh : ndarray (n, 6) or None
        Altitude-hold gains (heave 1/s, pitch rad/m; zero for the other channels);
        None: zeros.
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
    altitude_hold: bool = False
    kh: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.airspeed)
        if self.kh is None:
            object.__setattr__(self, "kh", np.zeros((n, 6)))
        if np.shape(self.kh) != (n, 6):
            raise ParameterError(f"kh: expected shape ({n}, 6), got {np.shape(self.kh)}")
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
        """The scheduled values as one table (n, 10 * 6 + 36) for one interpolation."""
        n = len(self.airspeed)
        return np.concatenate([getattr(self, k) for k in _SCHED_PACKED] + [self.crossfeed.reshape(n, 36)],
                              axis=1)

    def at(self, airspeed: float) -> dict:
        """Scheduled values at an airspeed (m/s): dict of (6,) arrays and ``crossfeed`` (6, 6)."""
        row = _interp_rows(self.airspeed, self.packed(), airspeed)
        out = {k: row[6 * i:6 * i + 6] for i, k in enumerate(_SCHED_PACKED)}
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
    """The controller file beside a vehicle file, else the built-in BQR's."""
    if vehicle is None:
        from hla_mj.vehicle.definition import default_vehicle_path
        return default_vehicle_path().parent / CONTROLLER_FILE
    own = Path(vehicle.path).parent / CONTROLLER_FILE
    if own.exists():
        return own
    from hla_mj.vehicle.definition import default_vehicle_path
    return default_vehicle_path().parent / CONTROLLER_FILE     # a lone vehicle file flies the BQR's gains


_ATT_KEYS = {"kp": ("attitude_gain_deg_per_deg", 1.0, 0.0, 100.0),
             "kd": ("rate_gain_deg_per_deg_per_s", 1.0, 0.0, 1000.0),
             "ki": ("integral_gain_deg_per_deg_s", 1.0, 0.0, 100.0),
             # altitude hold (pitch only: the pitch-attitude offset per ft of altitude error)
             "kh": ("altitude_gain_deg_per_ft", units.DEG / units.FT, 0.0, 10.0),
             "vlim": ("altitude_attitude_limit_deg", units.DEG, 0.0, 30.0)}


_VEL_KEYS = {"kp": ("velocity_gain_deg_per_ft_s", units.DEG / units.FT, 0.0, 100.0),
             "ki": ("integral_gain_deg_per_ft", units.DEG / units.FT, 0.0, 100.0),
             "kx": ("position_gain_ft_s_per_ft", 1.0, 0.0, 10.0),
             "vlim": ("position_velocity_limit_ft_s", units.FT, 0.0, 100.0),
             # altitude hold (heave only: climb-rate command per ft of altitude error)
             "kh": ("altitude_gain_ft_s_per_ft", 1.0, 0.0, 10.0)}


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
        return np.array([check_range(x, f"{full}[{i}]", lo, hi)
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
    a = np.array([[check_range(x, f"{full}[{i}]", lo, hi, unit="deg") for x in p] for i, p in enumerate(pairs)])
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
        p = np.array([check_range(x, f"{path}.position_ft[{i}]", -1000.0, 1000.0, unit="ft")
                      for i, x in enumerate(pos)]) * units.FT
    o = d.get("orientation_deg", [0.0, 0.0, 0.0])
    if not isinstance(o, list) or len(o) != 3:
        raise ParameterError(f"{path}.orientation_deg: expected [roll, pitch, yaw] (deg), got {o!r}")
    ang = np.array([check_range(x, f"{path}.orientation_deg[{i}]", -180.0, 180.0, unit="deg")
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
        altitude_hold = false          # altitude hold at any speed (heave and pitch)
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
    raw = read_toml(p, "controller file")
    return controller_from_dict(raw, str(p))


def controller_from_dict(raw: Mapping[str, Any], where: str = "<dict>") -> FCSParams:
    """:class:`FCSParams` from the tables of a controller file (see :func:`load_controller`).

    A key or table no reader asks for (a misspelling) raises :class:`ParameterError`
    with the closest accepted name; ``[design]`` is a free-form record.
    """
    if not isinstance(raw, Mapping):
        raise ParameterError("controller file: expected tables")
    check_structure(raw.data if isinstance(raw, CheckedTable) else raw, "")
    raw = CheckedTable(raw.data if isinstance(raw, CheckedTable) else raw, label="controller file")
    c = get_table(raw, "controller", "")
    get_int(c, "format_version", "controller", 1, 1, default=1)
    get_str(c, "source", "controller", default="")
    bp_raw = c.get("schedule_airspeed_ft_s", [0.0])
    if not isinstance(bp_raw, list) or not bp_raw:
        raise ParameterError("controller.schedule_airspeed_ft_s: expected a list of airspeeds (ft/s)")
    bp = np.array([check_range(x, f"controller.schedule_airspeed_ft_s[{i}]", 0.0, 500.0, unit="ft/s")
                   for i, x in enumerate(bp_raw)])
    if np.any(np.diff(bp) <= 0):
        raise ParameterError("controller.schedule_airspeed_ft_s: must increase")
    n = len(bp)
    ts = get_float(c, "sample_time_s", "controller", 0.0, 10.0, default=0.0)
    ph = get_bool(c, "position_hold", "controller", default=False)
    ah = get_bool(c, "altitude_hold", "controller", default=False)
    loops = get_table(raw, "loops", "")
    T = {k: np.zeros((n, 6)) for k in _SCHED_PACKED}
    enabled = np.ones(6, dtype=bool)
    source = {"file": where}
    for j, ch in enumerate(CHANNELS):
        path = f"loops.{ch}"
        t = get_table(loops, ch, "loops")
        enabled[j] = get_bool(t, "enabled", path, default=True)
        keys = _ATT_KEYS if j >= 3 else _VEL_KEYS
        for k, (key, scale, lo, hi) in keys.items():
            if k in ("kh", "vlim") and j in (3, 5):
                if key in t:
                    raise ParameterError(f"{path}.{key}: the altitude hold acts through the heave and "
                                         f"pitch loops only")
                continue
            dflt = 0.0 if k in ("kx", "vlim", "kh") else None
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
    xf = raw.get("crossfeed", {})
    if not isinstance(xf, Mapping):
        raise ParameterError("crossfeed: expected a table of <from>_to_<to>_deg_per_deg keys")
    for key, v in dict(xf).items():
        if key == "source":
            continue
        parts = key.removesuffix("_deg_per_deg").split("_to_")
        if not key.endswith("_deg_per_deg") or len(parts) != 2 or parts[0] not in CHANNELS \
                or parts[1] not in CHANNELS or parts[0] == parts[1]:
            raise ParameterError(f"crossfeed.{key}: expected <from>_to_<to>_deg_per_deg with channels "
                                 f"{list(CHANNELS)}")
        X[:, CHANNELS.index(parts[1]), CHANNELS.index(parts[0])] = _schedule(
            raw["crossfeed"], key, "crossfeed", n, -10.0, 10.0)
    sens = raw.get("sensors", {})
    if not isinstance(sens, Mapping):
        raise ParameterError("sensors: expected tables [sensors.attitude], [sensors.rate], [sensors.velocity]")
    sensors = {}
    for name in ("attitude", "rate", "velocity"):
        st = sens.get(name, {})
        if not isinstance(st, Mapping):
            raise ParameterError(f"sensors.{name}: expected a table")
        sensors[name] = _sensor(st, f"sensors.{name}", name == "velocity")
    design = raw.get("design", {})
    if not isinstance(design, Mapping):
        raise ParameterError("design: expected a table (the design record)")
    design = dict(design.data if isinstance(design, CheckedTable) else design)
    if isinstance(raw.get("design"), CheckedTable):
        raw["design"].accept_all()
    raw.reject_unread()
    return FCSParams(bp * units.FT, *(T[k] for k in _SCHED), X, enabled, ts, ph, sensors, source, design,
                     altitude_hold=ah, kh=T["kh"])
