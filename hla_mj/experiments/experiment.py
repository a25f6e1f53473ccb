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
    config = "unloaded"            # unloaded | loaded | slung | payload-only | moored
    overrides = { hull = { cg_below_cv_ft = 10.0 } }   # optional, paper units
    mooring = { lpus = "hold" }    # moored: keys of the mooring file's [mooring] replaced

    [trim]                         # hla_mj.analysis.trim.TrimCondition in paper units
                                   # (moored: wind_ft_s and wind_from_deg, from north,
                                   # give the steady wind; the ship starts at its riding
                                   # equilibrium, hla_mj.analysis.mooring)
    speed_ft_s = 44.0              # also sideslip_deg, climb_ft_s, wind_ft_s,
                                   # wind_from_deg, phi_deg, theta_deg, psi_deg
    # free_controls = ["fin_elevator"]   # control points trimmed as unknowns besides the
    #                                      # commands (hla_mj.analysis.trim: minimum norm)
    # held = { fin_rudder_deg = 1.0, lpu1_rotor_speed_rpm = 5.0 }  # direct inputs held
    # moored: equilibrium = "riding" (default) or "head_to_wind" (stable or not), and
    # heading_offset_deg: the ship starts at rest turned by it from that equilibrium
    # (positive clockwise from above; the controller's references stay the equilibrium's)

    [controller]
    enabled = false
    # loops = ["yaw"]              # only these loops closed (of surge sway heave roll pitch
                                   # yaw; default every loop the controller file enables)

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

    [[gusts]]                      # a wind shift: the steady wind turns (free flight or moored)
    type = "wind_shift"
    angle_deg = 90.0               # positive veers (clockwise seen from above)
    duration_s = 10.0
    start_s = 5.0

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
:class:`Controller`. The input signals are :mod:`hla_mj.experiments.signals`, the
controller hook :mod:`hla_mj.experiments.controller_hook`; both are re-exported here.
"""
from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from hla_mj.atmosphere.gusts import SPATIAL_MODES, GustDisturbance, OneMinusCosineGust
from hla_mj.atmosphere.turbulence import DrydenTurbulence, milspec_scales
from hla_mj.atmosphere.wind_shift import WindShift
from hla_mj.core import units
from hla_mj.core.outputs import safe_child
from hla_mj.core.validation import (
    ParameterError,
    check_file_name,
    check_keys,
    check_range,
    check_structure,
    get_bool,
    get_float,
    get_int,
    get_str,
    get_vec,
    read_toml,
)
from hla_mj.experiments.controller_hook import Controller, _controller_from_table
from hla_mj.experiments.signals import SIGNAL_TYPES, Signal, _is_gust_channel, _is_speed_channel, resolve_channel
from hla_mj.vehicle.definition import CONFIGURATIONS

__all__ = ["Experiment", "Signal", "Controller", "load_experiment", "experiment_from_dict", "resolve_channel", "SIGNAL_TYPES"]

#: ``[[gusts]]`` types: a one-minus-cosine gust, or a wind shift (the steady wind's
#: direction turned by ``angle_deg`` over ``duration_s``: hla_mj.atmosphere.wind_shift).
GUST_TYPES = ("one_minus_cosine", "wind_shift")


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
    #: Ground contact for the container and the vehicle (operations near the ground).
    ground_contact: bool = False
    #: Commanded events (:class:`hla_mj.experiments.events.EventSpec`).
    events: list = field(default_factory=list)
    #: Flight-control reference schedules (:class:`hla_mj.experiments.events.ReferenceSchedule`).
    references: list = field(default_factory=list)
    #: Moored: keys of the mooring file's ``[mooring]`` table replaced (its paper units).
    mooring_overrides: dict = field(default_factory=dict)
    #: Moored: the equilibrium the run starts at (:data:`hla_mj.analysis.mooring.MOORED_STARTS`).
    moored_start: str = "riding"
    #: Moored: the start heading's offset from that equilibrium, rad (the ship at rest).
    heading_offset: float = 0.0
    #: Control points trimmed as unknowns besides the six commands (names of
    #: hla_mj.forces.mixer.ALL_CONTROL_NAMES; hla_mj.analysis.trim.trim's free_controls).
    trim_free_controls: tuple = ()
    #: Direct inputs held through the trim, ``{name: SI value}`` (trim's held_controls).
    trim_held_controls: dict = field(default_factory=dict)

    def __post_init__(self):
        from hla_mj.analysis.trim import TrimCondition
        if self.config not in CONFIGURATIONS:
            raise ParameterError(f"vehicle.config: {self.config!r} is not one of {list(CONFIGURATIONS)}")
        if self.trim is None:
            self.trim = TrimCondition()
        elif isinstance(self.trim, Mapping):
            check_keys(self.trim, TrimCondition.__dataclass_fields__, "trim")
            self.trim = TrimCondition(**self.trim)
        elif not isinstance(self.trim, TrimCondition):
            raise ParameterError(f"trim: expected a TrimCondition or a dict of its fields (SI), "
                                 f"got {type(self.trim).__name__}")
        check_range(self.duration, "experiment.duration_s", 0.0, 1e5, lo_open=True, unit="s")
        from hla_mj.analysis.mooring import MOORED_STARTS
        if self.moored_start not in MOORED_STARTS:
            raise ParameterError(f"trim.equilibrium: {self.moored_start!r} is not one of {list(MOORED_STARTS)}")
        check_range(self.heading_offset, "trim.heading_offset_deg", -math.pi, math.pi)
        if self.config != "moored":
            for what, on in (("vehicle.mooring", bool(self.mooring_overrides)),
                             ("trim.equilibrium", self.moored_start != "riding"),
                             ("trim.heading_offset_deg", self.heading_offset != 0.0)):
                if on:
                    raise ParameterError(f"{what}: only for vehicle.config = 'moored' (got {self.config!r})")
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
            "altitude_ft": None if c.altitude is None else c.altitude / units.FT,
            "ground_contact": self.ground_contact,
            "payload_on_ground": bool(c.payload_on_ground),
            "events": [e.describe() for e in self.events],
            "references": [r.describe() for r in self.references],
            "mooring_overrides": self.mooring_overrides,
            "moored_start": {"equilibrium": self.moored_start,
                             "heading_offset_deg": self.heading_offset / units.DEG},
            "trim_free_controls": list(self.trim_free_controls),
            "trim_held_controls": dict(self.trim_held_controls),
        }


# ---------------------------------------------------------------------------- file parsing
_TOP_KEYS = {"experiment", "vehicle", "trim", "controller", "inputs", "gusts", "turbulence",
             "record", "plots", "video", "stop", "batch", "events"}


def load_experiment(path: str | Path, controller: "Controller | None" = None) -> Experiment:
    """Read and validate an experiment TOML file (see the module notes and
    :func:`experiment_from_dict`)."""
    return experiment_from_dict(_read_toml(path), base_dir=Path(path).resolve().parent,
                                name_default=Path(path).stem, controller=controller)


def _read_toml(path: str | Path) -> dict:
    return read_toml(path, "experiment file")


def _check_keys(table: Mapping, allowed: Iterable[str], path: str) -> None:
    check_keys(table, list(allowed), path)     # names the closest accepted key of each unknown one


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
    check_structure(d, "")
    _check_keys(d, _TOP_KEYS, "experiment file")
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()

    ex = _table(d, "experiment")
    _check_keys(ex, {"name", "description", "duration_s", "seed"}, "experiment")
    name = get_str(ex, "name", "experiment", default=name_default)
    desc = get_str(ex, "description", "experiment", default="")
    duration = get_float(ex, "duration_s", "experiment", 0.0, 1e5, lo_open=True, unit="s", default=30.0)
    seed = get_int(ex, "seed", "experiment", 0, 2 ** 63 - 1, default=0)

    vt = _table(d, "vehicle")
    _check_keys(vt, {"file", "config", "overrides", "ground_contact", "mooring"}, "vehicle")
    ground_contact = get_bool(vt, "ground_contact", "vehicle", default=False)
    vfile = check_file_name(get_str(vt, "file", "vehicle", default="builtin"), "vehicle.file")
    vehicle = None if vfile == "builtin" else (base_dir / vfile).resolve()
    config = get_str(vt, "config", "vehicle", CONFIGURATIONS, default="unloaded")
    overrides = vt.get("overrides", {})
    if not isinstance(overrides, Mapping) or not all(isinstance(v, Mapping) for v in overrides.values()):
        raise ParameterError("vehicle.overrides: expected {table = {key = value}}")
    _check_vehicle(vehicle, overrides, "vehicle.file" if vehicle is not None else "vehicle")
    moor = vt.get("mooring", {})
    if not isinstance(moor, Mapping):
        raise ParameterError("vehicle.mooring: expected {key = value} (keys of the mooring file's [mooring])")
    if moor:
        if config != "moored":
            raise ParameterError(f"vehicle.mooring: only for vehicle.config = 'moored' (got {config!r})")
        _check_mooring(vehicle, overrides, moor)

    tt = _table(d, "trim")
    spec = {"speed_ft_s": ("speed", units.FT, -300.0, 300.0, "ft/s"),
            "sideslip_deg": ("sideslip", units.DEG, -89.0, 89.0, "deg"),
            "climb_ft_s": ("climb", units.FT, -100.0, 100.0, "ft/s"),
            "wind_ft_s": ("wind_speed", units.FT, 0.0, 200.0, "ft/s"),
            "wind_from_deg": ("wind_from", units.DEG, -360.0, 360.0, "deg"),
            "phi_deg": ("phi", units.DEG, -90.0, 90.0, "deg"),
            "theta_deg": ("theta", units.DEG, -90.0, 90.0, "deg"),
            "psi_deg": ("psi", units.DEG, -360.0, 360.0, "deg")}
    _check_keys(tt, {*spec, "payload_on_ground", "sling_slack_ft", "altitude_ft", "equilibrium",
                     "heading_offset_deg", "free_controls", "held"}, "trim")
    from hla_mj.analysis.trim import held_controls_from_paper
    from hla_mj.forces.mixer import ALL_CONTROL_NAMES
    free = tt.get("free_controls", [])
    if not isinstance(free, list) or any(n not in ALL_CONTROL_NAMES for n in free):
        raise ParameterError(f"trim.free_controls: expected a list of control points, names of "
                             f"{list(ALL_CONTROL_NAMES)}; got {free!r}")
    held = held_controls_from_paper(dict(tt.get("held", {})) if isinstance(tt.get("held", {}), Mapping)
                                    else tt.get("held"), "trim.held")
    from hla_mj.analysis.mooring import MOORED_STARTS
    moored_start = get_str(tt, "equilibrium", "trim", MOORED_STARTS, default="riding")
    heading_offset = get_float(tt, "heading_offset_deg", "trim", -180.0, 180.0, unit="deg", default=0.0) * units.DEG
    alt = get_float(tt, "altitude_ft", "trim", 30.0, 60000.0, unit="ft", default=None)
    on_ground = get_bool(tt, "payload_on_ground", "trim", default=False)
    if on_ground and (config != "slung" or not ground_contact):
        raise ParameterError("trim.payload_on_ground: needs vehicle.config = 'slung' and "
                             "vehicle.ground_contact = true")
    cond = TrimCondition(**{f: get_float(tt, k, "trim", lo, hi, unit=u, default=0.0) * sc
                            for k, (f, sc, lo, hi, u) in spec.items()},
                         payload_on_ground=on_ground,
                         sling_slack=get_float(tt, "sling_slack_ft", "trim", 0.0, 20.0, lo_open=True, unit="ft",
                                               default=2.0) * units.FT,
                         altitude=None if alt is None else alt * units.FT)

    ct = _table(d, "controller")
    if "gains" in ct:
        raise ParameterError("controller.gains: an experiment does not set gains; they live in the "
                             "controller file (controller.file, default the vehicle's controller.toml)")
    _check_keys(ct, {"enabled", "file", "position_hold", "altitude_hold", "load_feedforward", "references",
                     "loops"},
                "controller")
    get_bool(ct, "enabled", "controller", default=False)

    inputs = []
    for i, t in enumerate(_tables(d, "inputs")):
        p = f"inputs[{i}]"
        _check_keys(t, {"type", "channel", "start_s", "amplitude_deg", "amplitude_ft_s", "amplitude_rpm",
                        "duration_s", "width_s", "frequency_hz"}, p)
        typ = get_str(t, "type", p, SIGNAL_TYPES)
        ch = get_str(t, "channel", p)
        idx = resolve_channel(ch, f"{p}.channel")
        if _is_gust_channel(idx):
            amp = get_float(t, "amplitude_ft_s", p, -200.0, 200.0, unit="ft/s") * units.FT
        elif _is_speed_channel(idx):            # a rotor's or propeller's speed (issue 27)
            amp = get_float(t, "amplitude_rpm", p, -1000.0, 1000.0, unit="rpm") * units.RPM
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
        kind = get_str(t, "type", p, GUST_TYPES, default="one_minus_cosine")
        if kind == "wind_shift":
            _check_keys(t, {"type", "angle_deg", "duration_s", "start_s", "apply_to"}, p)
            try:
                dist.append(WindShift(
                    angle=get_float(t, "angle_deg", p, -360.0, 360.0, unit="deg") * units.DEG,
                    duration=get_float(t, "duration_s", p, 0.0, 1e4, lo_open=True, unit="s"),
                    start=get_float(t, "start_s", p, 0.0, 1e5, unit="s", default=0.0),
                    applies_to=_apply_to(t, p)))
            except ParameterError as e:
                raise ParameterError(f"{p}.{e}") from None
            continue
        _check_keys(t, {"type", "peak_ft_s", "duration_s", "start_s", "direction", "apply_to", "spatial"}, p)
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
        pname = get_str(t, "name", p, default=f"plot{i}")
        safe_child(Path("plots"), pname, f"{p}.name", ".png")        # a file name inside plots/
        plots.append(PlotSpec(pname, list(pc),
                              get_str(t, "title", p, default=""), get_bool(t, "delta", p, default=False)))
    extra = [c for pl in plots for c in pl.channels]

    from hla_mj.experiments.render import VideoSpec
    vd = _table(d, "video")
    vspec = VideoSpec.from_table(vd, "video")           # checked even when off (--video turns it on)
    video = vspec if get_bool(vd, "enabled", "video", default=False) else None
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
    from hla_mj.experiments.events import parse_events, parse_references
    events = parse_events(_tables(d, "events"), duration)
    refs = ct.get("references", [])
    if not isinstance(refs, list):
        raise ParameterError("controller.references: expected an array of tables ([[controller.references]])")
    references = parse_references(refs)
    if references and controller is None:
        raise ParameterError("controller.references: needs controller.enabled = true")
    exp = Experiment(name=name, description=desc, vehicle=vehicle, config=config,
                     vehicle_overrides={k: dict(v) for k, v in overrides.items()}, trim=cond,
                     duration=duration, seed=seed, inputs=inputs, disturbances=dist,
                     controller=controller, record_channels=list(chans) + [c for c in extra if c not in chans],
                     record_rate=rate, plots=plots, video=video, stop_max_abs=stops["max_abs"],
                     stop_max_abs_delta=stops["max_abs_delta"], source=copy.deepcopy(dict(d)),
                     turbulence_specs=turb_specs, ground_contact=ground_contact, events=events,
                     references=references, mooring_overrides=dict(moor), moored_start=moored_start,
                     heading_offset=heading_offset, trim_free_controls=tuple(free), trim_held_controls=held)
    exp._video_table = video_table
    return exp


@functools.lru_cache(maxsize=8)
def _loaded_vehicle(path: str | None, mtime_ns: int):
    """The validated vehicle of a file (cached on its path and modification time)."""
    from hla_mj.vehicle.definition import load_vehicle
    return load_vehicle(path)


def _check_vehicle(vehicle: Path | None, overrides: Mapping, path: str) -> None:
    """Load the experiment's vehicle with its overrides now, so that a missing file or an
    override naming no field of the vehicle file (a misspelling) is an error before any run."""
    try:
        v = _loaded_vehicle(None if vehicle is None else str(vehicle),
                            vehicle.stat().st_mtime_ns if vehicle is not None and vehicle.is_file() else 0)
    except ParameterError as e:
        raise ParameterError(f"{path}: {e}") from None
    if overrides:
        v.with_overrides(overrides)       # the error names the vehicle file's field it sets


def _check_mooring(vehicle: Path | None, overrides: Mapping, moor: Mapping) -> None:
    """The mooring file with the experiment's ``vehicle.mooring`` keys, validated now (the
    error names the key as ``vehicle.mooring.<key>``)."""
    from hla_mj.vehicle.mooring import load_mooring
    v = _loaded_vehicle(None if vehicle is None else str(vehicle),
                        vehicle.stat().st_mtime_ns if vehicle is not None and vehicle.is_file() else 0)
    if overrides:
        v = v.with_overrides(overrides)
    try:
        load_mooring(v, overrides=moor)
    except ParameterError as e:
        msg = str(e)
        raise ParameterError(f"vehicle.{msg}" if msg.startswith("mooring.") else f"vehicle.mooring: {msg}") from None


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




































