"""Scripted experiments: trim, inputs and disturbances, a recorded run, its products.

An experiment names the vehicle and configuration, the trim condition,
whether the flight control system is on, the inputs (command steps, ramps,
doublets, pulses, sines, one-minus-cosine signals on any ``ctrl`` channel),
the gusts and turbulence, how long to run, what to record at which rate,
plots and a video. It comes from a TOML file (paper units, unit in every
key; :func:`load_experiment`) or is built in Python (SI;
:class:`Experiment`), and :func:`run_experiment` runs it::

    from hla_mj import units
    from hla_mj.experiments.experiment import Experiment, run_experiment
    from hla_mj.atmosphere.gusts import OneMinusCosineGust
    exp = Experiment(config="unloaded", trim={"speed": 44 * units.FT}, duration=60.0,
                     disturbances=[OneMinusCosineGust(5 * units.FT, 4.0, start=1.0,
                                                      applies_to="tail")])
    res = run_experiment(exp)          # res.recording["theta_deg"], res.summary

``hla-mj simulate EXPERIMENT.toml --out DIR [--video]`` does the same from
the command line and writes, in ``DIR``: ``data.parquet`` (the recorded
channels, see :mod:`hla_mj.experiments.recorder`), ``summary.json`` (per channel its
trim value and ``peak_abs_delta``, the final state, warnings, why it
stopped), ``experiment.json`` (the experiment as run), ``plots/*.png`` and
``video.mp4``. Several files, or a ``[batch]`` grid in one file, run in
parallel processes, one result folder each.

Experiment file
---------------
::

    [experiment]
    name = "fig8_open_loop"
    description = "..."
    duration_s = 60.0
    seed = 0                       # turbulence seed

    [vehicle]
    file = "path/to/vehicle.toml"  # optional; default the built-in BQR
    config = "unloaded"            # unloaded | loaded | slung | payload-only
    overrides = { hull = { cg_below_cv_ft = 10.0 } }   # optional, paper units

    [trim]                         # hla_mj.analysis.trim.TrimCondition in paper units
    speed_ft_s = 44.0              # also sideslip_deg, climb_ft_s, wind_ft_s,
                                   # wind_from_deg, phi_deg, theta_deg, psi_deg

    [controller]
    enabled = false

    [[inputs]]                     # added to the trim value of a ctrl channel
    type = "step"                  # step | pulse | ramp | doublet | sine | one_minus_cosine
    channel = "surge"              # command, control (lpu1_rotor_collective) or gust_tail_w
    start_s = 1.0
    amplitude_deg = 0.16           # amplitude_ft_s for the gust_* channels
    # duration_s (pulse, ramp, sine, one_minus_cosine), width_s (doublet), frequency_hz (sine)

    [[gusts]]
    type = "one_minus_cosine"
    peak_ft_s = 5.0
    duration_s = 4.0
    start_s = 1.0
    direction = "down"             # or [n, e, d], or forward | aft | right | left
    apply_to = ["tail"]            # or "all"; groups hull tail rotor propeller payload
    spatial = "uniform"            # uniform | penetration | four_point

    [turbulence]                   # or [[turbulence]] for several
    model = "dryden"
    severity = "moderate"          # light | moderate | severe | "2e-1" ... "1e-6"
    # altitude_ft (default: the trim altitude), wind_20ft_kt, sigma_ft_s = [u, v, w],
    # length_ft = [u, v, w], roll_span_ft, spatial, apply_to, seed

    [record]
    rate_hz = 20.0
    channels = ["basic", "alpha_deg", "rotor*_thrust_lb"]   # names, globs, groups

    [[plots]]
    name = "longitudinal"
    channels = ["theta_deg", "q_deg_s", "airspeed_ft_s", "hdot_ft_s"]
    delta = true                   # plot the change from trim

    [video]
    enabled = false                # --video turns it on
    # width, height, fps, speed, distance_ft, azimuth_deg, elevation_deg

    [stop]                         # optional early-stop conditions
    max_abs = { theta_deg = 60.0 }
    max_abs_delta = { airspeed_ft_s = 30.0 }

    [batch]                        # optional: one run per point of the grid
    grid = { "trim.speed_ft_s" = [22.0, 44.0], "gusts.0.peak_ft_s" = [2.5, 5.0] }

Time stepping: the ``ctrl`` inputs are held over each physics step (as
MuJoCo does) at their value at mid-step; the disturbances are part of the
wind field and are evaluated at every force evaluation (each RK4 stage). A controller (by default the
flight control system, :class:`hla_mj.control.fcs.FlightControlSystem`) plugs in through
:class:`Controller`.
"""
from __future__ import annotations

import copy
import itertools
import json
import math
import os
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from hla_mj.core import units
from hla_mj.atmosphere.gusts import (SPATIAL_MODES, DrydenTurbulence, GustDisturbance, OneMinusCosineGust,
                    milspec_scales)
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES
from hla_mj.vehicle.mjcf import CTRL_NAMES
from hla_mj.core.validation import (ParameterError, check_range, get_bool, get_float, get_int, get_str,
                         get_vec)
from hla_mj.vehicle.definition import CONFIGURATIONS

__all__ = ["Experiment", "Signal", "Controller", "Result", "run_experiment", "load_experiment",
           "experiment_from_dict", "expand_batch", "run_batch", "register_cli", "resolve_channel",
           "SIGNAL_TYPES"]

SIGNAL_TYPES = ("step", "pulse", "ramp", "doublet", "sine", "one_minus_cosine")


# ---------------------------------------------------------------------------- controller hook
@runtime_checkable
class Controller(Protocol):
    """What a flight control system provides to be run by :func:`run_experiment`.

    Attributes
    ----------
    sample_time : float
        Its update interval, s (a multiple of the physics step is best;
        it is called on the first step at or after each sample instant).

    Methods
    -------
    reset(ship, point)
        Called once at the trim (``point``: the :class:`~hla_mj.analysis.trim.OperatingPoint`);
        initialise integrators from the trim commands.
    step(ship, t, pilot)
        Called at each sample instant ``t`` (s) with ``pilot`` (6,), the
        scheduled command inputs of the experiment (rad, surge sway heave
        roll pitch yaw, deltas from trim: references or feed-forward); must
        write the six commands with ``ship.set_commands``, held until the
        next sample.
    channels() (optional)
        ``{name_with_unit: callable() -> float}``: internals to record.
    """
    sample_time: float

    def reset(self, ship, point) -> None: ...

    def step(self, ship, t: float, pilot: np.ndarray) -> None: ...


def _controller_from_table(table: Mapping, provided=None, path: str = "controller",
                           base_dir: Path | None = None):
    """The controller an experiment file asks for (``None`` when off).

    ``provided`` is a :class:`Controller` given from Python, used when the
    file enables the controller. Otherwise the flight control system of
    issue 7 (:class:`hla_mj.control.fcs.FlightControlSystem`) with the controller
    file ``file`` (relative to ``base_dir``) or, without one, the built-in
    vehicle's.
    """
    if not get_bool(table, "enabled", path, default=False):
        return None
    if provided is not None:
        return provided
    from hla_mj.control.fcs import FlightControlSystem
    f = get_str(table, "file", path, default="")
    if not f:
        return FlightControlSystem()
    p = Path(base_dir or ".") / f
    if not p.is_file():
        raise ParameterError(f"{path}.file: controller file {p} not found")
    return FlightControlSystem(p)


# ---------------------------------------------------------------------------- input signals
def resolve_channel(name: str, path: str = "channel") -> int:
    """Index in ``data.ctrl`` of a channel name.

    Accepts the full names of :data:`hla_mj.vehicle.mjcf.CTRL_NAMES`, a command
    (``"surge"`` = ``"cmd_surge"``) or a control (``"lpu1_rotor_collective"``
    = ``"ctl_lpu1_rotor_collective"``).
    """
    if not isinstance(name, str):
        raise ParameterError(f"{path}: expected a channel name, got {name!r}")
    for cand in (name, f"cmd_{name}", f"ctl_{name}"):
        if cand in CTRL_NAMES:
            return CTRL_NAMES.index(cand)
    raise ParameterError(f"{path}: {name!r} is not a ctrl channel; one of {list(COMMANDS)}, "
                         f"{list(CONTROL_NAMES)} or {[c for c in CTRL_NAMES if c.startswith('gust')]}")


def _is_gust_channel(i: int) -> bool:
    return CTRL_NAMES[i].startswith("gust_")


@dataclass
class Signal:
    """A time signal added to one ``ctrl`` channel's trim value (SI).

    Parameters
    ----------
    type : {"step", "pulse", "ramp", "doublet", "sine", "one_minus_cosine"}
        ``step``: ``amplitude`` from ``start`` on. ``pulse``: ``amplitude``
        for ``duration``. ``ramp``: linear from 0 to ``amplitude`` over
        ``duration``, then held. ``doublet``: ``+amplitude`` for ``width``,
        ``-amplitude`` for ``width``. ``sine``: ``amplitude sin(2 pi
        frequency (t - start))`` for ``duration``. ``one_minus_cosine``:
        ``amplitude/2 (1 - cos(2 pi (t - start)/duration))`` for ``duration``.
    channel : str
        See :func:`resolve_channel`.
    amplitude : float
        rad for commands and controls, m/s for the gust channels.
    start, duration, width : float
        s.
    frequency : float
        Hz (sine).
    """
    type: str
    channel: str
    amplitude: float
    start: float = 0.0
    duration: float = math.inf
    width: float = 1.0
    frequency: float = 0.1

    def __post_init__(self):
        if self.type not in SIGNAL_TYPES:
            raise ParameterError(f"type: {self.type!r} is not one of {list(SIGNAL_TYPES)}")
        self.index = resolve_channel(self.channel)
        if self.type in ("pulse", "ramp", "one_minus_cosine") and not math.isfinite(self.duration):
            raise ParameterError(f"duration: a {self.type} needs a finite duration")
        if self.type in ("pulse", "ramp", "one_minus_cosine", "sine") and not self.duration > 0:
            raise ParameterError(f"duration: must be > 0 s, got {self.duration!r}")
        if self.type == "doublet" and not self.width > 0:
            raise ParameterError(f"width: must be > 0 s, got {self.width!r}")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Values at times ``t`` (array, s)."""
        t = np.asarray(t, dtype=float)
        s = t - self.start
        A = self.amplitude
        on = s >= 0.0
        if self.type == "step":
            return np.where(on, A, 0.0)
        if self.type == "pulse":
            return np.where(on & (s < self.duration), A, 0.0)
        if self.type == "ramp":
            return A * np.clip(s / self.duration, 0.0, 1.0)
        if self.type == "doublet":
            return np.where(on & (s < self.width), A, np.where((s >= self.width) & (s < 2 * self.width), -A, 0.0))
        if self.type == "sine":
            return np.where(on & (s < self.duration), A * np.sin(2 * np.pi * self.frequency * s), 0.0)
        x = s / self.duration
        return np.where((x >= 0) & (x <= 1), 0.5 * A * (1 - np.cos(2 * np.pi * x)), 0.0)

    def describe(self) -> dict:
        gust = _is_gust_channel(self.index)
        d = {"type": self.type, "channel": CTRL_NAMES[self.index], "start_s": self.start}
        d["amplitude_ft_s" if gust else "amplitude_deg"] = self.amplitude / (units.FT if gust else units.DEG)
        if math.isfinite(self.duration):
            d["duration_s"] = self.duration
        if self.type == "doublet":
            d["width_s"] = self.width
        if self.type == "sine":
            d["frequency_hz"] = self.frequency
        return d


# ---------------------------------------------------------------------------- the experiment
@dataclass
class PlotSpec:
    """A figure of recorded channels against time (one panel per channel)."""
    name: str
    channels: list
    title: str = ""
    delta: bool = False


@dataclass
class Experiment:
    """An experiment, validated, SI units (see the module notes for the file form).

    Parameters
    ----------
    name, description : str
    vehicle : Vehicle, path or None
        Default: the built-in BQR.
    config : str
        One of :data:`hla_mj.vehicle.definition.CONFIGURATIONS`.
    vehicle_overrides : dict
        ``{table: {key: value}}`` in the vehicle file's units
        (:meth:`hla_mj.vehicle.definition.Vehicle.with_overrides`).
    trim : TrimCondition or dict
        The trim condition (dict: :class:`~hla_mj.analysis.trim.TrimCondition` fields, SI).
    duration : float
        s.
    seed : int
        Seed of the turbulence (recorded in the metadata).
    inputs : list of Signal
    disturbances : list of GustDisturbance
        Added to the trim's steady wind and attached to the vehicle at t = 0.
    controller : Controller or None
    record_channels : list of str
        Names, patterns or groups (:meth:`hla_mj.experiments.recorder.Catalogue.select`).
    record_rate : float
        Hz; rounded to a whole number of physics steps.
    plots : list of PlotSpec
    video : hla_mj.experiments.render.VideoSpec or None
    stop_max_abs, stop_max_abs_delta : dict
        ``{channel: limit}`` (channel units): stop when exceeded.
    source : dict
        The file's tables (for the metadata), if it came from one.
    """
    name: str = "experiment"
    description: str = ""
    vehicle: Any = None
    config: str = "unloaded"
    vehicle_overrides: dict = field(default_factory=dict)
    trim: Any = None
    duration: float = 30.0
    seed: int = 0
    inputs: list = field(default_factory=list)
    disturbances: list = field(default_factory=list)
    controller: Any = None
    record_channels: list = field(default_factory=lambda: ["basic"])
    record_rate: float = 20.0
    plots: list = field(default_factory=list)
    video: Any = None
    stop_max_abs: dict = field(default_factory=dict)
    stop_max_abs_delta: dict = field(default_factory=dict)
    source: dict | None = None
    turbulence_specs: list = field(default_factory=list)

    def __post_init__(self):
        from hla_mj.analysis.trim import TrimCondition
        if self.config not in CONFIGURATIONS:
            raise ParameterError(f"vehicle.config: {self.config!r} is not one of {list(CONFIGURATIONS)}")
        if self.trim is None:
            self.trim = TrimCondition()
        elif isinstance(self.trim, Mapping):
            bad = [k for k in self.trim if k not in TrimCondition.__dataclass_fields__]
            if bad:
                raise ParameterError(f"trim: unknown field(s) {bad}; fields are "
                                     f"{list(TrimCondition.__dataclass_fields__)} (SI)")
            self.trim = TrimCondition(**self.trim)
        check_range(self.duration, "experiment.duration_s", 0.0, 1e5, lo_open=True, unit="s")
        check_range(self.record_rate, "record.rate_hz", 0.0, 1e4, lo_open=True, unit="Hz")
        for s in self.inputs:
            if not isinstance(s, Signal):
                raise ParameterError(f"inputs: expected Signal objects, got {type(s).__name__}")
        if self.controller is not None and not isinstance(self.controller, Controller):
            raise ParameterError("controller: expected an object with sample_time, reset(ship, point) "
                                 "and step(ship, t, pilot) (hla_mj.experiments.experiment.Controller)")

    def describe(self) -> dict:
        """The experiment in paper units (JSON-serialisable)."""
        c = self.trim
        return {
            "name": self.name, "description": self.description,
            "vehicle": str(getattr(self.vehicle, "path", self.vehicle) or "builtin"),
            "config": self.config, "vehicle_overrides": self.vehicle_overrides,
            "trim": {"speed_ft_s": c.speed / units.FT, "sideslip_deg": c.sideslip / units.DEG,
                     "climb_ft_s": c.climb / units.FT, "wind_ft_s": c.wind_speed / units.FT,
                     "wind_from_deg": c.wind_from / units.DEG, "phi_deg": c.phi / units.DEG,
                     "theta_deg": c.theta / units.DEG, "psi_deg": c.psi / units.DEG},
            "duration_s": self.duration, "seed": self.seed,
            "controller": None if self.controller is None else type(self.controller).__name__,
            "inputs": [s.describe() for s in self.inputs],
            "disturbances": [d.describe() if hasattr(d, "describe") else repr(d) for d in self.disturbances],
            "turbulence": self.turbulence_specs,
            "record": {"channels": list(self.record_channels), "rate_hz": self.record_rate},
            "plots": [p.__dict__ for p in self.plots],
            "video": None if self.video is None else self.video.__dict__,
            "stop": {"max_abs": self.stop_max_abs, "max_abs_delta": self.stop_max_abs_delta},
        }


# ---------------------------------------------------------------------------- file parsing
_TOP_KEYS = {"experiment", "vehicle", "trim", "controller", "inputs", "gusts", "turbulence",
             "record", "plots", "video", "stop", "batch"}


def load_experiment(path: str | Path, controller: "Controller | None" = None) -> Experiment:
    """Read and validate an experiment TOML file (see the module notes and
    :func:`experiment_from_dict`)."""
    return experiment_from_dict(_read_toml(path), base_dir=Path(path).resolve().parent,
                                name_default=Path(path).stem, controller=controller)


def _read_toml(path: str | Path) -> dict:
    p = Path(path)
    if not p.exists():
        raise ParameterError(f"{p}: experiment file not found")
    with open(p, "rb") as f:
        try:
            return tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise ParameterError(f"{p}: not valid TOML: {e}") from None


def _check_keys(table: Mapping, allowed: Iterable[str], path: str) -> None:
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise ParameterError(f"{path}: unknown key(s) {bad}; accepted: {sorted(allowed)}")


def _table(d: Mapping, key: str, path: str = "") -> Mapping:
    v = d.get(key, {})
    if not isinstance(v, Mapping):
        raise ParameterError(f"{path + '.' if path else ''}{key}: expected a table")
    return v


def _tables(d: Mapping, key: str) -> list:
    v = d.get(key, [])
    if isinstance(v, Mapping):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(x, Mapping) for x in v):
        raise ParameterError(f"{key}: expected a table or an array of tables ([[{key}]])")
    return v


def _apply_to(t: Mapping, path: str):
    v = t.get("apply_to", "all")
    if v == "all":
        return None
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list):
        raise ParameterError(f"{path}.apply_to: expected 'all' or a list of group names")
    return v


def experiment_from_dict(d: Mapping, base_dir: Path | None = None, name_default: str = "experiment",
                         controller: "Controller | None" = None) -> Experiment:
    """Validate an experiment table (paper units) into an :class:`Experiment`.

    Parameters
    ----------
    d : dict
        The file's tables (see the module notes).
    base_dir : path, optional
        Folder relative file names (``vehicle.file``) are resolved against.
    name_default : str
        Name when ``experiment.name`` is absent.
    controller : Controller, optional
        Used when the file has ``controller.enabled = true``; without one the
        flight control system of the file's ``controller.file`` (or the built-in
        one) is built.
    """
    from hla_mj.analysis.trim import TrimCondition
    if not isinstance(d, Mapping):
        raise ParameterError("experiment: expected a table")
    _check_keys(d, _TOP_KEYS, "experiment file")
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()

    ex = _table(d, "experiment")
    _check_keys(ex, {"name", "description", "duration_s", "seed"}, "experiment")
    name = get_str(ex, "name", "experiment", default=name_default)
    desc = get_str(ex, "description", "experiment", default="")
    duration = get_float(ex, "duration_s", "experiment", 0.0, 1e5, lo_open=True, unit="s", default=30.0)
    seed = get_int(ex, "seed", "experiment", 0, 2 ** 63 - 1, default=0)

    vt = _table(d, "vehicle")
    _check_keys(vt, {"file", "config", "overrides"}, "vehicle")
    vfile = get_str(vt, "file", "vehicle", default="builtin")
    vehicle = None if vfile == "builtin" else (base_dir / vfile).resolve()
    config = get_str(vt, "config", "vehicle", CONFIGURATIONS, default="unloaded")
    overrides = vt.get("overrides", {})
    if not isinstance(overrides, Mapping) or not all(isinstance(v, Mapping) for v in overrides.values()):
        raise ParameterError("vehicle.overrides: expected {table = {key = value}}")

    tt = _table(d, "trim")
    spec = {"speed_ft_s": ("speed", units.FT, -300.0, 300.0, "ft/s"),
            "sideslip_deg": ("sideslip", units.DEG, -89.0, 89.0, "deg"),
            "climb_ft_s": ("climb", units.FT, -100.0, 100.0, "ft/s"),
            "wind_ft_s": ("wind_speed", units.FT, 0.0, 200.0, "ft/s"),
            "wind_from_deg": ("wind_from", units.DEG, -360.0, 360.0, "deg"),
            "phi_deg": ("phi", units.DEG, -90.0, 90.0, "deg"),
            "theta_deg": ("theta", units.DEG, -90.0, 90.0, "deg"),
            "psi_deg": ("psi", units.DEG, -360.0, 360.0, "deg")}
    _check_keys(tt, spec, "trim")
    cond = TrimCondition(**{f: get_float(tt, k, "trim", lo, hi, unit=u, default=0.0) * sc
                            for k, (f, sc, lo, hi, u) in spec.items()})

    ct = _table(d, "controller")
    _check_keys(ct, {"enabled", "gains", "file"}, "controller")
    get_bool(ct, "enabled", "controller", default=False)

    inputs = []
    for i, t in enumerate(_tables(d, "inputs")):
        p = f"inputs[{i}]"
        _check_keys(t, {"type", "channel", "start_s", "amplitude_deg", "amplitude_ft_s", "duration_s",
                        "width_s", "frequency_hz"}, p)
        typ = get_str(t, "type", p, SIGNAL_TYPES)
        ch = get_str(t, "channel", p)
        idx = resolve_channel(ch, f"{p}.channel")
        if _is_gust_channel(idx):
            amp = get_float(t, "amplitude_ft_s", p, -200.0, 200.0, unit="ft/s") * units.FT
        else:
            amp = get_float(t, "amplitude_deg", p, -90.0, 90.0, unit="deg") * units.DEG
        needs_dur = typ in ("pulse", "ramp", "sine", "one_minus_cosine")
        kw = dict(start=get_float(t, "start_s", p, 0.0, 1e5, unit="s", default=0.0))
        if needs_dur:
            kw["duration"] = get_float(t, "duration_s", p, 0.0, 1e5, lo_open=True, unit="s",
                                       **({} if typ != "sine" else {"default": math.inf}))
        if typ == "doublet":
            kw["width"] = get_float(t, "width_s", p, 0.0, 1e4, lo_open=True, unit="s")
        if typ == "sine":
            kw["frequency"] = get_float(t, "frequency_hz", p, 0.0, 50.0, lo_open=True, unit="Hz")
        try:
            inputs.append(Signal(typ, ch, amp, **kw))
        except ParameterError as e:
            raise ParameterError(f"{p}.{e}") from None

    dist: list[GustDisturbance] = []
    for i, t in enumerate(_tables(d, "gusts")):
        p = f"gusts[{i}]"
        _check_keys(t, {"type", "peak_ft_s", "duration_s", "start_s", "direction", "apply_to", "spatial"}, p)
        get_str(t, "type", p, ("one_minus_cosine",), default="one_minus_cosine")
        direction = t.get("direction", "down")
        if not isinstance(direction, str):
            direction = get_vec(t, "direction", p, 3)
        try:
            dist.append(OneMinusCosineGust(
                peak=get_float(t, "peak_ft_s", p, -200.0, 200.0, unit="ft/s") * units.FT,
                duration=get_float(t, "duration_s", p, 0.0, 1e4, lo_open=True, unit="s"),
                start=get_float(t, "start_s", p, 0.0, 1e5, unit="s", default=0.0),
                direction=direction, applies_to=_apply_to(t, p),
                spatial=get_str(t, "spatial", p, SPATIAL_MODES, default="uniform")))
        except ParameterError as e:
            raise ParameterError(f"{p}.{e}") from None

    turb_specs = []
    for i, t in enumerate(_tables(d, "turbulence")):
        p = f"turbulence[{i}]" if isinstance(d.get("turbulence"), list) else "turbulence"
        _check_keys(t, {"model", "severity", "altitude_ft", "wind_20ft_kt", "sigma_ft_s", "length_ft",
                        "roll_span_ft", "spatial", "apply_to", "seed", "airspeed_ft_s"}, p)
        get_str(t, "model", p, ("dryden",), default="dryden")
        ts = {"path": p,
              "severity": get_str(t, "severity", p, default="moderate"),
              "altitude_ft": get_float(t, "altitude_ft", p, 0.0, 80000.0, unit="ft", default=None),
              "wind_20ft_kt": get_float(t, "wind_20ft_kt", p, 0.0, 200.0, unit="kt", default=None),
              "sigma_ft_s": (get_vec(t, "sigma_ft_s", p, 3, 0.0, 300.0, unit="ft/s").tolist()
                             if "sigma_ft_s" in t else None),
              "length_ft": (get_vec(t, "length_ft", p, 3, 1.0, 1e5, unit="ft").tolist()
                            if "length_ft" in t else None),
              "roll_span_ft": get_float(t, "roll_span_ft", p, 1.0, 1e4, unit="ft", default=None),
              "spatial": get_str(t, "spatial", p, SPATIAL_MODES, default="penetration"),
              "apply_to": _apply_to(t, p),
              "seed": get_int(t, "seed", p, 0, 2 ** 63 - 1, default=seed + i),
              "airspeed_ft_s": get_float(t, "airspeed_ft_s", p, 1.0, 1000.0, unit="ft/s", default=None)}
        if (ts["sigma_ft_s"] is None) != (ts["length_ft"] is None):
            raise ParameterError(f"{p}: give both sigma_ft_s and length_ft, or neither (then the "
                                 f"MIL-F-8785C values from severity and altitude are used)")
        if ts["sigma_ft_s"] is None:
            milspec_scales(1000.0 * units.FT if ts["altitude_ft"] is None else ts["altitude_ft"] * units.FT,
                           ts["severity"], None if ts["wind_20ft_kt"] is None
                           else ts["wind_20ft_kt"] * units.KNOT)   # validates the severity now
        turb_specs.append(ts)

    rt = _table(d, "record")
    _check_keys(rt, {"rate_hz", "channels"}, "record")
    rate = get_float(rt, "rate_hz", "record", 0.0, 1e4, lo_open=True, unit="Hz", default=20.0)
    chans = rt.get("channels", ["basic"])
    if isinstance(chans, str):
        chans = [chans]
    if not isinstance(chans, list) or not all(isinstance(c, str) for c in chans):
        raise ParameterError("record.channels: expected a list of channel names, patterns or groups")

    plots = []
    for i, t in enumerate(_tables(d, "plots")):
        p = f"plots[{i}]"
        _check_keys(t, {"name", "channels", "title", "delta"}, p)
        pc = t.get("channels")
        if not isinstance(pc, list) or not pc or not all(isinstance(c, str) for c in pc):
            raise ParameterError(f"{p}.channels: expected a non-empty list of channel names")
        plots.append(PlotSpec(get_str(t, "name", p, default=f"plot{i}"), list(pc),
                              get_str(t, "title", p, default=""), get_bool(t, "delta", p, default=False)))
    extra = [c for pl in plots for c in pl.channels]

    from hla_mj.experiments.render import VideoSpec
    vd = _table(d, "video")
    video = VideoSpec.from_table(vd, "video") if get_bool(vd, "enabled", "video", default=False) else None
    video_table = dict(vd)

    st = _table(d, "stop")
    _check_keys(st, {"max_abs", "max_abs_delta"}, "stop")
    stops = {}
    for k in ("max_abs", "max_abs_delta"):
        tb = st.get(k, {})
        if not isinstance(tb, Mapping):
            raise ParameterError(f"stop.{k}: expected a table {{channel = limit}}")
        stops[k] = {c: get_float(tb, c, f"stop.{k}", 0.0, 1e9, lo_open=True) for c in tb}
        extra += list(tb)

    controller = _controller_from_table(ct, controller, base_dir=base_dir)
    exp = Experiment(name=name, description=desc, vehicle=vehicle, config=config,
                     vehicle_overrides={k: dict(v) for k, v in overrides.items()}, trim=cond,
                     duration=duration, seed=seed, inputs=inputs, disturbances=dist,
                     controller=controller, record_channels=list(chans) + [c for c in extra if c not in chans],
                     record_rate=rate, plots=plots, video=video, stop_max_abs=stops["max_abs"],
                     stop_max_abs_delta=stops["max_abs_delta"], source=copy.deepcopy(dict(d)),
                     turbulence_specs=turb_specs)
    exp._video_table = video_table
    return exp


def _build_turbulence(spec: Mapping, ship) -> DrydenTurbulence:
    """A Dryden disturbance from a parsed ``[turbulence]`` table, for this ship."""
    h = spec["altitude_ft"] * units.FT if spec["altitude_ft"] is not None else \
        ship.flight_state()["h_ft"] * units.FT
    span = spec["roll_span_ft"] * units.FT if spec["roll_span_ft"] is not None else \
        (ship.vehicle.hull_diameter if spec["spatial"] == "four_point" else None)
    kw = dict(seed=spec["seed"], applies_to=spec["apply_to"], spatial=spec["spatial"], roll_span=span,
              airspeed=None if spec["airspeed_ft_s"] is None else spec["airspeed_ft_s"] * units.FT)
    if spec["sigma_ft_s"] is not None:
        return DrydenTurbulence(np.array(spec["sigma_ft_s"]) * units.FT,
                                np.array(spec["length_ft"]) * units.FT, **kw)
    w20 = None if spec["wind_20ft_kt"] is None else spec["wind_20ft_kt"] * units.KNOT
    return DrydenTurbulence.from_milspec(h, spec["severity"], w20, **kw)


# ---------------------------------------------------------------------------- running
@dataclass
class Result:
    """What :func:`run_experiment` returns.

    Attributes
    ----------
    recording : hla_mj.experiments.recorder.Recording
    summary : dict
        As written to ``summary.json``.
    point : hla_mj.analysis.trim.OperatingPoint
    completed : bool
        True if the run reached its duration.
    stop_reason : str
    out_dir : Path or None
    files : dict
        Name -> path of what was written.
    """
    recording: Any
    summary: dict
    point: Any
    completed: bool
    stop_reason: str
    out_dir: Path | None = None
    files: dict = field(default_factory=dict)


class _StopCondition(Exception):
    pass


class _Progress:
    """A one-line progress bar on a terminal (stderr); silent otherwise."""

    def __init__(self, total: float, label: str, enabled: bool | None):
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.total, self.label = total, label
        self.t0 = time.perf_counter()
        self.last = -1.0

    def update(self, t: float, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self.last < 0.25:
            return
        self.last = now
        f = min(max(t / self.total, 0.0), 1.0)
        n = 30
        bar = "#" * int(f * n) + "." * (n - int(f * n))
        el = now - self.t0
        rate = t / el if el > 0 else 0.0
        eta = (self.total - t) / rate if rate > 0 else float("nan")
        sys.stderr.write(f"\r{self.label} [{bar}] {100 * f:5.1f}%  t = {t:6.1f}/{self.total:g} s  "
                         f"{rate:4.2f}x real time  ETA {eta:5.0f} s ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _versions() -> dict:
    import platform

    import mujoco
    from hla_mj import __version__
    out = {"hla_mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
           "python": platform.python_version()}
    try:
        import pyarrow
        out["pyarrow"] = pyarrow.__version__
    except ImportError:  # pragma: no cover
        pass
    return out


def _vehicle_of(exp: Experiment):
    from hla_mj.vehicle.definition import Vehicle, load_vehicle
    v = exp.vehicle if isinstance(exp.vehicle, Vehicle) else load_vehicle(exp.vehicle)
    if exp.vehicle_overrides:
        v = v.with_overrides(exp.vehicle_overrides)
    return v


def _file_hash(path) -> str | None:
    import hashlib
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def run_experiment(experiment: Experiment | Mapping | str | Path, out: str | Path | None = None, *,
                   video: bool | None = None, progress: bool | None = None,
                   controller: Controller | None = None) -> Result:
    """Run an experiment: trim, simulate with its inputs, record, and write its products.

    Parameters
    ----------
    experiment : Experiment, dict (file form, paper units) or path to a TOML file
    out : path, optional
        Folder for ``data.parquet``, ``summary.json``, ``experiment.json``,
        ``plots/`` and ``video.mp4``; nothing is written without it.
    video : bool, optional
        Force the video on (with the experiment's or default settings) or off.
    progress : bool, optional
        Progress bar on stderr (default: only if stderr is a terminal).
    controller : Controller, optional
        A flight control system (overrides the experiment's).

    Returns
    -------
    Result
        Also when the run stopped early (divergence, a stop condition, an
        interrupt): the recording holds what was recorded up to then and
        ``stop_reason`` says why. Trim failure raises :class:`hla_mj.analysis.trim.TrimError`.
    """
    from hla_mj.experiments.recorder import Catalogue, Recorder
    from hla_mj.experiments.render import FrameCapture, VideoSpec
    from hla_mj.simulation.airship import Airship, SimulationDiverged
    from hla_mj.analysis.trim import trim
    from hla_mj.atmosphere.wind import WindField

    if isinstance(experiment, (str, Path)):
        exp = load_experiment(experiment, controller=controller)
    elif isinstance(experiment, Mapping):
        exp = experiment_from_dict(experiment, controller=controller)
    else:
        exp = experiment
    ctl = controller if controller is not None else exp.controller
    if ctl is not None and not isinstance(ctl, Controller):
        raise ParameterError("controller: expected an hla_mj.experiments.experiment.Controller")
    vspec = exp.video
    if video is True and vspec is None:
        vspec = VideoSpec.from_table(getattr(exp, "_video_table", {}), "video")
    elif video is False:
        vspec = None

    wall0 = time.perf_counter()
    veh = _vehicle_of(exp)
    ship = Airship(veh, exp.config)
    warnings: list[str] = []
    try:
        point = trim(ship, exp.trim)
        point.apply(ship)
        for i, dm in enumerate(np.flatnonzero(point.limit_margin < 1.0 * units.DEG)):
            warnings.append(f"trim: {CONTROL_NAMES[dm]} is {point.limit_margin[dm] / units.DEG:.2f} deg "
                            f"from its limit")
        # disturbances: the trim's steady wind plus the experiment's, anchored now (t = 0)
        dists = [copy.copy(dd) for dd in exp.disturbances]
        turb = [_build_turbulence(s, ship) for s in exp.turbulence_specs]
        wf = WindField(point.condition.wind().steady_e, dists + turb)
        ship.set_wind(wf)
        for dd in dists + turb:
            if hasattr(dd, "attach"):
                dd.attach(ship)
        ship.set_wind(wf)
        ship.forward()

        dt = ship.model.opt.timestep
        n_steps = int(round(exp.duration / dt))
        dec = max(1, int(round(1.0 / (exp.record_rate * dt))))
        if abs(dec * dt * exp.record_rate - 1.0) > 1e-6:
            warnings.append(f"record: rate {exp.record_rate:g} Hz rounded to {1.0 / (dec * dt):g} Hz "
                            f"(a whole number of {dt:g}-s steps)")
        # ctrl is held over each step (MuJoCo); the signals are sampled at mid-step, the
        # hold's second-order approximation (a step at a step boundary still starts there)
        t_mid = (np.arange(n_steps) + 0.5) * dt
        sched = np.tile(ship.data.ctrl.copy(), (n_steps, 1))
        for s in exp.inputs:
            sched[:, s.index] += s(t_mid)
        pilot = sched[:, 0:6] - point.ctrl[0:6]

        cat = Catalogue(ship, ctl)
        rec_names = list(exp.record_channels)
        for c in [c for p in exp.plots for c in p.channels] + list(exp.stop_max_abs) + \
                list(exp.stop_max_abs_delta):
            if c not in rec_names:
                rec_names.append(c)
        recorder = Recorder(cat, rec_names, capacity=n_steps // dec + 2)
        recording = recorder.recording
        idx = {n: recorder.index(n) for n in recording.names}
        stop_abs = [(idx[c], c, lim) for c, lim in exp.stop_max_abs.items() if c in idx]
        stop_del = [(idx[c], c, lim) for c, lim in exp.stop_max_abs_delta.items() if c in idx]

        if ctl is not None:
            ctl.reset(ship, point)
            n_ctl = max(1, int(round(ctl.sample_time / dt)))
        capture = FrameCapture(ship, vspec, exp.duration, title=exp.name) if vspec is not None else None

        meta = {"experiment": exp.describe(), "vehicle": {"name": veh.name, "path": str(veh.path),
                "sha256_16": _file_hash(veh.path), "config": exp.config},
                "versions": _versions(), "seed": exp.seed, "dt_s": dt,
                "record_rate_hz": 1.0 / (dec * dt), "trim": point.summary(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        recording.meta = meta
        row0 = recorder.sample(ship).copy()
        if capture is not None:
            capture.maybe(ship)
        clip_steps = np.zeros(16)
        clip_first = np.full(16, np.nan)
        bar = _Progress(exp.duration, exp.name, progress)
        stop_reason, completed = "", False
        d = ship.data
        k = 0
        t_good = float(d.time)          # time of the last good state
        try:
            for k in range(n_steps):
                t_good = float(d.time)
                if ctl is not None:
                    d.ctrl[6:] = sched[k, 6:]
                    if k % n_ctl == 0:
                        ctl.step(ship, float(d.time), pilot[k])
                else:
                    d.ctrl[:] = sched[k]
                ship.step(1)
                cl = ship.loads.clipped != 0       # of the step's last (4th RK4) evaluation
                if cl.any():
                    clip_steps += cl
                    new = cl & np.isnan(clip_first)
                    clip_first[new] = d.time
                if (k + 1) % dec == 0:
                    row = recorder.sample(ship)
                    for j, c, lim in stop_abs:
                        if abs(row[j]) > lim:
                            raise _StopCondition(f"stop condition: |{c}| = {abs(row[j]):.4g} > {lim:g} "
                                                 f"at t = {d.time:.2f} s")
                    for j, c, lim in stop_del:
                        if abs(row[j] - row0[j]) > lim:
                            raise _StopCondition(f"stop condition: |delta {c}| = {abs(row[j] - row0[j]):.4g}"
                                                 f" > {lim:g} at t = {d.time:.2f} s")
                if capture is not None:
                    capture.maybe(ship)
                bar.update(d.time)
            t_good = float(d.time)
            completed = True
            stop_reason = f"completed: reached t = {d.time:.3f} s"
        except SimulationDiverged as e:
            stop_reason = (f"diverged in the step from t = {t_good:.3f} s ({e}; MuJoCo may have "
                           f"reset its state; the data end at the last recorded sample)")
        except _StopCondition as e:
            t_good = float(d.time)
            stop_reason = str(e)
        except KeyboardInterrupt:
            stop_reason = f"interrupted at t = {t_good:.3f} s"
        finally:
            bar.update(t_good, force=True)
            bar.close()
        for i in np.flatnonzero(clip_steps):
            warnings.append(f"control {CONTROL_NAMES[i]} at its limit for {clip_steps[i] * dt:.2f} s "
                            f"(first at t = {clip_first[i]:.2f} s)")
        for w in range(len(d.warning)):
            if d.warning[w].number:
                warnings.append(f"MuJoCo warning {mujoco_warning_name(w)}: {d.warning[w].number} time(s)")
        if completed or stop_reason.startswith("stop condition"):
            final = ship.flight_state()
        else:   # the state after a divergence is not meaningful: the last recorded sample
            final = {n: float(recording.values[-1, j]) for j, n in enumerate(recording.names)}
            final["source"] = "last recorded sample before the stop"
        wall = time.perf_counter() - wall0
        meta.update({"stop_reason": stop_reason, "completed": completed, "t_end_s": t_good,
                     "wall_time_s": wall})
        summary = _summary(exp, recording, row0, point, final, warnings, stop_reason, completed,
                           t_good, wall, k + 1 if completed else k, meta)
        res = Result(recording, summary, point, completed, stop_reason)
        if out is not None:
            _write_products(res, exp, Path(out), capture, ship, warnings)
        return res
    finally:
        ship.close()


def mujoco_warning_name(i: int) -> str:
    import mujoco
    try:
        return mujoco.mjtWarning(i).name
    except ValueError:  # pragma: no cover
        return str(i)


def _summary(exp, recording, row0, point, final, warnings, stop_reason, completed, t_end, wall,
             steps, meta) -> dict:
    vals = recording.values
    chans = {}
    t = recording["t_s"]
    for j, (n, u) in enumerate(zip(recording.names, recording.units)):
        col = vals[:, j]
        dl = np.abs(col - row0[j])
        ok = np.isfinite(dl)
        jp = int(np.argmax(np.where(ok, dl, -1.0))) if ok.any() else 0
        chans[n] = {"unit": u, "trim": float(row0[j]),
                    "peak_abs_delta": float(dl[jp]) if ok.any() else None,
                    "t_peak_s": float(t[jp]) if ok.any() else None,
                    "min": float(np.nanmin(col)) if ok.any() else None,
                    "max": float(np.nanmax(col)) if ok.any() else None,
                    "final": float(col[-1]) if len(col) else None}
    return {
        "experiment": exp.name, "description": exp.description, "completed": completed,
        "stop_reason": stop_reason, "t_end_s": t_end, "duration_s": exp.duration,
        "steps": steps, "samples": recording.n, "wall_time_s": wall,
        "realtime_factor": t_end / wall if wall > 0 else None,
        "final_state": final, "warnings": list(warnings), "channels": chans,
        "trim": point.summary(), "seed": exp.seed, "versions": meta["versions"],
        "vehicle": meta["vehicle"],
    }


def _write_products(res: Result, exp: Experiment, out: Path, capture, ship, warnings) -> None:
    from hla_mj.experiments.recorder import _json_default
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    files["data"] = str(res.recording.save(out / "data.parquet"))
    (out / "experiment.json").write_text(json.dumps(exp.describe(), indent=2, default=_json_default))
    files["experiment"] = str(out / "experiment.json")
    if exp.plots and res.recording.n > 1:
        from hla_mj.experiments.response import plot_channels
        (out / "plots").mkdir(exist_ok=True)
        for p in exp.plots:
            path = out / "plots" / f"{p.name}.png"
            try:
                plot_channels([(exp.name, res.recording)], p.channels, path, delta=p.delta,
                              title=p.title or f"{exp.name}: {p.name}")
                files[f"plot_{p.name}"] = str(path)
            except Exception as e:  # a plot must not lose the data
                res.summary["warnings"].append(f"plot {p.name} failed: {e}")
    if capture is not None:
        try:
            t0 = time.perf_counter()
            n = capture.write(out / "video.mp4")
            files["video"] = str(out / "video.mp4")
            res.summary["video"] = {"frames": n, "fps": capture.spec.fps, "width": capture.spec.width,
                                    "height": capture.spec.height, "render_time_s": time.perf_counter() - t0}
        except Exception as e:
            res.summary["warnings"].append(f"video failed: {type(e).__name__}: {e}")
    res.summary["files"] = files
    (out / "summary.json").write_text(json.dumps(res.summary, indent=2, default=_json_default))
    files["summary"] = str(out / "summary.json")
    res.out_dir, res.files = out, files


# ---------------------------------------------------------------------------- batches
def _set_path(d: dict, dotted: str, value, path: str) -> None:
    parts = dotted.split(".")
    cur: Any = d
    for i, p in enumerate(parts[:-1]):
        if isinstance(cur, list):
            try:
                cur = cur[int(p)]
            except (ValueError, IndexError):
                raise ParameterError(f"{path}: {dotted!r}: no element {p!r}") from None
        else:
            if p not in cur:
                cur[p] = {}
            cur = cur[p]
    last = parts[-1]
    if isinstance(cur, list):
        try:
            cur[int(last)] = value
        except (ValueError, IndexError):
            raise ParameterError(f"{path}: {dotted!r}: no element {last!r}") from None
    else:
        cur[last] = value


def _fmt_val(v) -> str:
    s = f"{v:g}" if isinstance(v, float) else str(v)
    return "".join(c if c.isalnum() or c in "-.+" else "_" for c in s)


def expand_batch(d: Mapping, name_default: str = "experiment") -> list[tuple[str, dict]]:
    """The cases of an experiment table: ``[(name, table)]`` (one if it has no ``[batch]``).

    ``[batch] grid = {"dotted.path" = [values]}``: the Cartesian product of
    the value lists; ``dotted.path`` addresses a field of the file (list
    elements by index: ``gusts.0.peak_ft_s``). Case names are the
    experiment name followed by ``__key=value`` for each grid key.
    """
    d = copy.deepcopy(dict(d))
    batch = d.pop("batch", None)
    name = d.get("experiment", {}).get("name", name_default)
    if batch is None:
        return [(name, d)]
    if not isinstance(batch, Mapping):
        raise ParameterError("batch: expected a table")
    _check_keys(batch, {"grid"}, "batch")
    grid = batch.get("grid", {})
    if not isinstance(grid, Mapping) or not grid:
        raise ParameterError("batch.grid: expected a table {\"dotted.path\" = [values]}")
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], list) or not grid[k]:
            raise ParameterError(f"batch.grid.{k}: expected a non-empty list of values")
    cases = []
    for combo in itertools.product(*(grid[k] for k in keys)):
        c = copy.deepcopy(d)
        tag = "__".join(f"{k.split('.')[-1]}={_fmt_val(v)}" for k, v in zip(keys, combo))
        for k, v in zip(keys, combo):
            _set_path(c, k, v, f"batch.grid.{k}")
        c.setdefault("experiment", {})["name"] = f"{name}__{tag}"
        cases.append((c["experiment"]["name"], c))
    return cases


def _run_case(args) -> dict:
    table, base_dir, out, video = args
    try:
        exp = experiment_from_dict(table, base_dir=Path(base_dir))
        res = run_experiment(exp, out, video=video, progress=False)
        return {"name": exp.name, "out": str(out), "completed": res.completed,
                "stop_reason": res.stop_reason, "wall_time_s": res.summary["wall_time_s"]}
    except Exception as e:
        Path(out).mkdir(parents=True, exist_ok=True)
        err = {"name": table.get("experiment", {}).get("name"), "out": str(out), "completed": False,
               "stop_reason": f"error: {type(e).__name__}: {e}"}
        (Path(out) / "summary.json").write_text(json.dumps(err, indent=2))
        return err


def run_batch(cases: Sequence[tuple[str, Mapping, Path]], out: str | Path, *, jobs: int | None = None,
              video: bool | None = None) -> list[dict]:
    """Run cases ``[(name, table, base_dir)]`` in parallel processes, one folder each.

    Returns one status dict per case (name, folder, completed, stop reason)
    and writes them to ``out/batch.json``.
    """
    import concurrent.futures as cf
    import multiprocessing as mp
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = [c[0] for c in cases]
    if len(set(names)) != len(names):
        raise ParameterError(f"batch: case names are not unique: {names}")
    args = [(dict(t), str(b), str(out / n), video) for n, t, b in cases]
    jobs = max(1, min(len(args), jobs or os.cpu_count() or 1))
    if jobs == 1:
        status = [_run_case(a) for a in args]
    else:
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
            status = list(ex.map(_run_case, args))
    (out / "batch.json").write_text(json.dumps(status, indent=2))
    return status


# ---------------------------------------------------------------------------- command line
def _cmd_simulate(args) -> int:
    from hla_mj.cli import print_result
    files = [Path(f) for f in args.experiments]
    cases = []
    for f in files:
        tbl = _read_toml(f)
        for name, t in expand_batch(tbl, f.stem):
            cases.append((name, t, f.resolve().parent))
    out = Path(args.out)
    video = True if args.video else None
    if len(cases) == 1:
        name, t, base = cases[0]
        exp = experiment_from_dict(t, base_dir=base, name_default=name)
        res = run_experiment(exp, out, video=video, progress=None if not args.no_progress else False)
        s = res.summary
        brief = {"experiment": s["experiment"], "stop_reason": s["stop_reason"], "out": str(out),
                 "wall_time_s": round(s["wall_time_s"], 2), "warnings": s["warnings"],
                 "peak_abs_delta": {k: v["peak_abs_delta"] for k, v in s["channels"].items()
                                    if k != "t_s" and k in ("theta_deg", "q_deg_s", "airspeed_ft_s",
                                                            "hdot_ft_s", "phi_deg", "psi_deg")}}
        print_result(brief, args.json)
        return 0 if res.completed else 3
    for name, t, base in cases:   # validate every case before starting any
        experiment_from_dict(t, base_dir=base, name_default=name)
    status = run_batch(cases, out, jobs=args.jobs, video=video)
    print_result({"cases": len(status), "completed": sum(s["completed"] for s in status),
                  "out": str(out), "status": {s["name"]: s["stop_reason"] for s in status}}, args.json)
    return 0 if all(s["completed"] for s in status) else 3


def _cmd_channels(args) -> int:
    from hla_mj.experiments.recorder import Catalogue
    from hla_mj.simulation.airship import Airship
    from hla_mj.vehicle.definition import load_vehicle
    ship = Airship(load_vehicle(args.vehicle), args.config)
    try:
        cat = Catalogue(ship)
        names = cat.select(args.pattern) if args.pattern else cat.names()
        if args.json:
            print(json.dumps([r for r in cat.table() if r["name"] in set(names)], indent=2))
        else:
            for r in cat.table():
                if r["name"] in set(names):
                    print(f"{r['name']:<42} {r['unit']:<8} {r['description']}")
            print(f"({len(names)} of {len(cat)} channels)", file=sys.stderr)
    finally:
        ship.close()
    return 0


def register_cli(sub) -> None:
    """Add ``simulate`` and ``channels`` to the ``hla-mj`` command line."""
    from hla_mj.cli import add_common
    p = sub.add_parser("simulate", help="run experiment file(s): trim, inputs, gusts, record, plots, video")
    p.add_argument("experiments", nargs="+", help="experiment TOML file(s); several, or a [batch] grid, "
                   "run in parallel, one folder each under --out")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--video", action="store_true", help="also write video.mp4")
    p.add_argument("--jobs", type=int, default=None, help="parallel processes for batches (default: cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_simulate)
    q = sub.add_parser("channels", help="list the recordable channels (name, unit, description)")
    add_common(q)
    q.add_argument("pattern", nargs="*", help="names, glob patterns or groups (default: all)")
    q.set_defaults(func=_cmd_channels)
