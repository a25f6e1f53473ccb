"""Campaign files: dotted paths into an experiment, distributions, the plan of runs."""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hla_mj.core.validation import (
    ParameterError,
    check_file_name,
    check_keys,
    check_range,
    check_structure,
    did_you_mean,
    get_bool,
    get_int,
    get_str,
    read_toml,
)
from hla_mj.experiments.campaign.metrics import check_metric_names, metric_from_table
from hla_mj.experiments.campaign.worker import SIM_LOCK

__all__ = ["Campaign", "Distribution", "RunSpec", "load_campaign", "campaign_from_dict", "set_dotted",
           "DISTRIBUTIONS", "SEED_HIGH"]

DISTRIBUTIONS = ("uniform", "normal", "choice", "seed")
SEED_HIGH = 2 ** 31          #: drawn turbulence seeds are in [0, SEED_HIGH)


# ---------------------------------------------------------------------------- dotted paths
def set_dotted(table: dict, dotted: str, value, where: str = "") -> None:
    """Set the field at ``dotted`` of an experiment table (in place).

    List elements by index (``gusts.0.peak_ft_s``); missing tables are
    created. ``vehicle.overrides.TABLE.KEY`` sets ``overrides["TABLE"]["KEY"]``
    (``TABLE`` may hold dots: ``payload.sling``), the form
    :meth:`hla_mj.vehicle.definition.Vehicle.with_overrides` takes.
    """
    where = where or dotted
    parts = dotted.split(".")
    if any(not p for p in parts):
        raise ParameterError(f"{where}: {dotted!r} is not a dotted path")
    if parts[:2] == ["vehicle", "overrides"]:
        if len(parts) < 4:
            raise ParameterError(f"{where}: a vehicle override is vehicle.overrides.TABLE.KEY, "
                                 f"got {dotted!r}")
        ov = table.setdefault("vehicle", {}).setdefault("overrides", {})
        ov.setdefault(".".join(parts[2:-1]), {})[parts[-1]] = value
        return
    cur: Any = table
    for p in parts[:-1]:
        if isinstance(cur, list):
            cur = cur[_index(cur, p, dotted, where)]
        elif isinstance(cur, dict):
            cur = cur.setdefault(p, {})
        else:
            raise ParameterError(f"{where}: {dotted!r}: {p!r} is inside a value, not a table")
    if isinstance(cur, list):
        cur[_index(cur, parts[-1], dotted, where)] = value
    elif isinstance(cur, dict):
        cur[parts[-1]] = value
    else:
        raise ParameterError(f"{where}: {dotted!r}: the parent of {parts[-1]!r} is a value, not a table")


def _index(lst: list, p: str, dotted: str, where: str) -> int:
    try:
        i = int(p)
        lst[i]
        return i
    except (ValueError, IndexError):
        raise ParameterError(f"{where}: {dotted!r}: no element {p!r} (the list has {len(lst)})") from None


def _check_vehicle_path(dotted: str, vehicle_raw: Mapping, where: str) -> None:
    """A ``vehicle.overrides.TABLE.KEY`` path must name a field of the vehicle file."""
    parts = dotted.split(".")[2:]
    cur: Any = vehicle_raw
    for i, p in enumerate(parts):
        if not isinstance(cur, Mapping) or p not in cur:
            keys = list(cur) if isinstance(cur, Mapping) else []
            sofar = ".".join(parts[:i]) or "(top level)"
            raise ParameterError(f"{where}: {dotted!r}: the vehicle file has no {p!r} in "
                                 f"{sofar}{did_you_mean(p, keys)}")
        cur = cur[p]
    if isinstance(cur, Mapping):
        raise ParameterError(f"{where}: {dotted!r} is a table of the vehicle file, not a field")


# ---------------------------------------------------------------------------- distributions
@dataclass(frozen=True)
class Distribution:
    """A random input: ``uniform`` (low, high), ``normal`` (mean, std, optional
    truncation low/high by redrawing), ``choice`` (values, optional weights),
    ``seed`` (an integer in [0, 2**31))."""
    dist: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple = ()
    weights: tuple | None = None

    def draw(self, rng: np.random.Generator):
        """One value, a plain Python scalar."""
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.dist == "normal":
            for _ in range(10000):
                x = float(rng.normal(self.mean, self.std))
                if (self.low is None or x >= self.low) and (self.high is None or x <= self.high):
                    return x
            raise ParameterError("normal: the truncation keeps almost nothing of the distribution")
        if self.dist == "choice":
            i = int(rng.choice(len(self.values), p=self.weights))
            return self.values[i]
        return int(rng.integers(0, SEED_HIGH))

    def representatives(self) -> list:
        """Values to validate the experiment with before any run."""
        if self.dist == "uniform":
            return [self.low, self.high]
        if self.dist == "normal":
            return [v for v in (self.mean, self.low, self.high) if v is not None]
        if self.dist == "choice":
            return list(self.values)
        return [0, SEED_HIGH - 1]

    def describe(self) -> str:
        if self.dist == "uniform":
            return f"uniform [{self.low:g}, {self.high:g}]"
        if self.dist == "normal":
            tr = "" if self.low is None and self.high is None else \
                f", truncated to [{'-inf' if self.low is None else f'{self.low:g}'}, " \
                f"{'inf' if self.high is None else f'{self.high:g}'}]"
            return f"normal (mean {self.mean:g}, std {self.std:g}{tr})"
        if self.dist == "choice":
            w = "" if self.weights is None else f", weights {list(np.round(self.weights, 4))}"
            return f"choice of {list(self.values)}{w}"
        return f"seed (integer in [0, {SEED_HIGH}))"


def _unit_key(t: Mapping, base: str, unit: str) -> str | None:
    """The key ``base`` takes in ``t``: ``base_<unit>`` or plain ``base``."""
    for k in ((f"{base}_{unit}",) if unit else ()) + (base,):
        if k in t:
            return k
    return None


def _path_unit(dotted: str) -> str:
    """The unit suffix of a dotted path's last key (``peak_ft_s`` -> ``ft_s``)."""
    from hla_mj.core.units import SUFFIX_TO_SI
    last = dotted.split(".")[-1]
    best = ""
    for suf in SUFFIX_TO_SI:
        if last.endswith(suf) and len(suf) > len(best) + 1:
            best = suf[1:]
    return best


def _distribution(t: Any, dotted: str, where: str) -> Distribution:
    if not isinstance(t, Mapping):
        raise ParameterError(f"{where}: expected a table {{ dist = \"uniform\", ... }}, got {t!r}")
    dist = get_str(t, "dist", where, DISTRIBUTIONS)
    unit = _path_unit(dotted)
    names = {"uniform": ("low", "high"), "normal": ("mean", "std", "low", "high"),
             "choice": (), "seed": ()}[dist]
    allowed = ["dist"] + [f"{n}_{unit}" if unit else n for n in names] + list(names)
    if dist == "choice":
        allowed += ["values", "weights"]
    check_keys(t, allowed, where)
    num = {}
    for n in names:
        k = _unit_key(t, n, unit)
        num[n] = None if k is None else check_range(t[k], f"{where}.{k}", unit=unit.replace("_", "/"))
    if dist == "uniform":
        for n in ("low", "high"):
            if num[n] is None:
                raise ParameterError(f"{where}.{n}{'_' + unit if unit else ''}: missing")
        if not num["high"] > num["low"]:
            raise ParameterError(f"{where}: high ({num['high']:g}) must exceed low ({num['low']:g})")
        return Distribution("uniform", low=num["low"], high=num["high"])
    if dist == "normal":
        for n in ("mean", "std"):
            if num[n] is None:
                raise ParameterError(f"{where}.{n}{'_' + unit if unit else ''}: missing")
        check_range(num["std"], f"{where}.std", 0.0, math.inf, lo_open=True)
        if num["low"] is not None and num["high"] is not None and not num["high"] > num["low"]:
            raise ParameterError(f"{where}: high ({num['high']:g}) must exceed low ({num['low']:g})")
        return Distribution("normal", low=num["low"], high=num["high"], mean=num["mean"], std=num["std"])
    if dist == "choice":
        vals = t.get("values")
        if not isinstance(vals, list) or not vals:
            raise ParameterError(f"{where}.values: expected a non-empty list")
        w = None
        if "weights" in t:
            ws = t["weights"]
            if not isinstance(ws, list) or len(ws) != len(vals):
                raise ParameterError(f"{where}.weights: expected a list of {len(vals)} numbers")
            ws = [check_range(x, f"{where}.weights[{i}]", 0.0) for i, x in enumerate(ws)]
            if sum(ws) <= 0:
                raise ParameterError(f"{where}.weights: must not all be 0")
            w = tuple(x / sum(ws) for x in ws)
        return Distribution("choice", values=tuple(_freeze(v) for v in vals), weights=w)
    return Distribution("seed")


def _freeze(v):
    return tuple(_freeze(x) for x in v) if isinstance(v, list) else v


def _thaw(v):
    return [_thaw(x) for x in v] if isinstance(v, tuple) else v


# ---------------------------------------------------------------------------- the campaign
@dataclass(frozen=True)
class RunSpec:
    """One run of the plan: its id, sweep point, Monte Carlo sample and inputs."""
    run_id: int
    point: int
    sample: int
    inputs: dict


@dataclass
class Campaign:
    """A validated campaign (see the module notes for the file form).

    Attributes
    ----------
    name, description : str
    base : dict
        The base experiment's tables (paper units), with ``[set]`` applied.
    base_dir : Path
        Folder the experiment's relative file names are resolved against.
    sweep : list of (path, list)
    draws : list of (path, Distribution)
    samples : int
        Monte Carlo runs per sweep point (1 without ``[monte_carlo]``).
    seed : int
    metrics : list of Metric
    histories : bool
    source : dict
        The campaign file's tables; ``path`` its file.
    """
    name: str
    base: dict
    base_dir: Path
    metrics: list
    description: str = ""
    sweep: list = field(default_factory=list)
    draws: list = field(default_factory=list)
    samples: int = 1
    seed: int = 0
    histories: bool = False
    fixed: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)
    path: Path | None = None
    experiment_path: Path | None = None
    monte_carlo: bool = False

    @property
    def n_points(self) -> int:
        return math.prod(len(v) for _, v in self.sweep)

    @property
    def n_runs(self) -> int:
        return self.n_points * self.samples

    @property
    def input_paths(self) -> list[str]:
        return [p for p, _ in self.sweep] + [p for p, _ in self.draws]

    @property
    def simulates(self) -> bool:
        return self.histories or any(m.kind != "mode" for m in self.metrics)

    def sample_inputs(self, k: int) -> dict:
        """The random inputs of Monte Carlo sample ``k`` (the same at every sweep point)."""
        out = {}
        for j, (p, d) in enumerate(self.draws):
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(k, j)))
            out[p] = d.draw(rng)
        return out

    def first_run(self) -> RunSpec:
        """Run 0 (the first sweep point, sample 0) without expanding the plan."""
        return RunSpec(0, 0, 0, {**{p: v[0] for p, v in self.sweep}, **self.sample_inputs(0)})

    def plan(self) -> list[RunSpec]:
        """Every run: ``run_id = point * samples + sample``."""
        points = list(itertools.product(*(v for _, v in self.sweep))) if self.sweep else [()]
        draws = [self.sample_inputs(k) for k in range(self.samples)]
        runs = []
        for i, combo in enumerate(points):
            sw = {p: v for (p, _), v in zip(self.sweep, combo)}
            for k in range(self.samples):
                runs.append(RunSpec(i * self.samples + k, i, k, {**sw, **draws[k]}))
        return runs

    def case(self, run: RunSpec) -> dict:
        """The experiment table of a run (paper units)."""
        c = copy.deepcopy(self.base)
        for p, v in run.inputs.items():
            set_dotted(c, p, _thaw(v), _where(self, p))
        c.setdefault("experiment", {})["name"] = f"{self.name}-{run.run_id:06d}"
        rec = c.setdefault("record", {})
        chans = rec.get("channels", ["basic"])
        chans = [chans] if isinstance(chans, str) else list(chans)
        for ch in (x for m in self.metrics for x in m.channel_names()):
            if ch not in chans:
                chans.append(ch)
        rec["channels"] = chans
        return c

    def resolved(self) -> dict:
        """What the results depend on (JSON-ready): hashed to refuse a changed campaign."""
        files = {}
        for key, p in _referenced_files(self.base, self.base_dir).items():
            try:
                files[key] = hashlib.sha256(Path(p).read_bytes()).hexdigest()
            except OSError:
                files[key] = None
        return {"name": self.name, "base": self.base, "sweep": [[p, v] for p, v in self.sweep],
                "draws": [[p, _set_fields(d) | {"values": [_thaw(x) for x in d.values]}] for p, d in self.draws],
                "samples": self.samples, "seed": self.seed,
                "metrics": [_set_fields(m) | {"channels": [list(c) if isinstance(c, tuple) else c
                                                           for c in m.channels]} for m in self.metrics],
                "files": files}

    def hash(self) -> str:
        s = json.dumps(self.resolved(), sort_keys=True, default=_json_default)
        return hashlib.sha256(s.encode()).hexdigest()[:16]


def _set_fields(obj) -> dict:
    """A dataclass's fields that are set (not None): a field added to the code later, unset,
    leaves the hash of a campaign unchanged."""
    return {k: v for k, v in obj.__dict__.items() if v is not None}


def _where(camp: Campaign, p: str) -> str:
    if any(q == p for q, _ in camp.sweep):
        return f"sweep.{p!r}"
    if any(q == p for q, _ in camp.draws):
        return f"monte_carlo.draw.{p!r}"
    return f"set.{p!r}"


def _json_default(o):
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(type(o).__name__)


def _referenced_files(base: Mapping, base_dir: Path) -> dict:
    """The vehicle and controller files a base experiment uses."""
    from hla_mj.control.controller_file import default_controller_path
    from hla_mj.vehicle.definition import default_vehicle_path
    vf = base.get("vehicle", {}).get("file", "builtin")
    vpath = default_vehicle_path() if vf == "builtin" else (Path(base_dir) / vf).resolve()
    out = {"vehicle": vpath}
    cf = base.get("controller", {}).get("file", "")    # also when off: a sweep may turn it on
    out["controller"] = (Path(base_dir) / cf).resolve() if cf else default_controller_path()
    return out


_CAMPAIGN_KEYS = ("campaign", "set", "sweep", "monte_carlo", "outputs")


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign TOML file (see the module notes)."""
    p = Path(path)
    d = read_toml(p, "campaign file")
    return campaign_from_dict(d, base_dir=p.resolve().parent, name_default=p.stem, path=p.resolve())


def campaign_from_dict(d: Mapping, base_dir: str | Path | None = None, name_default: str = "campaign",
                       path: Path | None = None, validate: bool = True) -> Campaign:
    """Validate a campaign table (paper units) into a :class:`Campaign`.

    Parameters
    ----------
    d : dict
        The file's tables.
    base_dir : path
        Folder the experiment file name is resolved against.
    validate : bool
        Also build the experiment at every sweep value and at the ends of
        every distribution (and the vehicle, when it is overridden), so that
        a bad value is reported now, naming its field, rather than by the runs.
    """
    from hla_mj.experiments.experiment import _read_toml
    if not isinstance(d, Mapping):
        raise ParameterError("campaign file: expected tables")
    check_structure(d, "")
    check_keys(d, _CAMPAIGN_KEYS, "campaign file")
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    ct = d.get("campaign", {})
    if not isinstance(ct, Mapping):
        raise ParameterError("campaign: expected a table")
    check_keys(ct, ("name", "description", "experiment", "histories"), "campaign")
    name = get_str(ct, "name", "campaign", default=name_default)
    if not re.match(r"^[A-Za-z0-9_.+-]+$", name):
        raise ParameterError(f"campaign.name: letters, digits and _ . + - only, got {name!r}")
    exp_file = check_file_name(get_str(ct, "experiment", "campaign"), "campaign.experiment")
    exp_path = (base_dir / exp_file).resolve()
    if not exp_path.is_file():
        raise ParameterError(f"campaign.experiment: experiment file {exp_path} not found")
    base = _read_toml(exp_path)
    if "batch" in base:
        raise ParameterError(f"campaign.experiment: {exp_path.name} has a [batch] grid; a campaign's "
                             f"base is one experiment (put the grid in the campaign's [sweep])")
    exp_dir = exp_path.parent

    fixed = d.get("set", {})
    if not isinstance(fixed, Mapping):
        raise ParameterError("set: expected a table {\"dotted.path\" = value}")
    for p, v in fixed.items():
        set_dotted(base, p, v, f"set.{p!r}")

    sweep = []
    st = d.get("sweep", {})
    if not isinstance(st, Mapping):
        raise ParameterError("sweep: expected a table {\"dotted.path\" = [values]}")
    for p, v in st.items():
        if not isinstance(v, list) or not v:
            raise ParameterError(f"sweep.{p!r}: expected a non-empty list of values")
        if len({json.dumps(x, sort_keys=True) for x in v}) != len(v):
            raise ParameterError(f"sweep.{p!r}: the values repeat: {v}")
        sweep.append((p, [_freeze(x) for x in v]))

    mt = d.get("monte_carlo")
    draws, samples, seed = [], 1, 0
    if mt is not None:
        if not isinstance(mt, Mapping):
            raise ParameterError("monte_carlo: expected a table")
        check_keys(mt, ("runs", "seed", "draw"), "monte_carlo")
        samples = get_int(mt, "runs", "monte_carlo", 1, 10 ** 7)
        seed = get_int(mt, "seed", "monte_carlo", 0, 2 ** 63 - 1, default=0)
        dt = mt.get("draw", {})
        if not isinstance(dt, Mapping):
            raise ParameterError("monte_carlo.draw: expected a table {\"dotted.path\" = {dist = ...}}")
        for p, t in dt.items():
            if p in dict(sweep):
                raise ParameterError(f"monte_carlo.draw.{p!r}: also swept in [sweep]; one or the other")
            draws.append((p, _distribution(t, p, f"monte_carlo.draw.{p!r}")))

    check_plan_size([(p, len(v)) for p, v in sweep], samples, "campaign")

    ot = d.get("outputs", {})
    if not isinstance(ot, Mapping) or not ot:
        raise ParameterError("outputs: expected at least one metric table [outputs.NAME]")
    metrics = [metric_from_table(n, t) for n, t in ot.items()]
    for m in metrics:
        check_metric_names(m)
    clash = set(ot) & ({p for p, _ in sweep} | {p for p, _ in draws})
    if clash:
        raise ParameterError(f"outputs: metric name(s) {sorted(clash)} equal an input path")

    camp = Campaign(name=name, description=get_str(ct, "description", "campaign", default=""),
                    base=base, base_dir=exp_dir, metrics=metrics, sweep=sweep, draws=draws,
                    samples=samples, seed=seed,
                    histories=get_bool(ct, "histories", "campaign", default=False),
                    fixed=dict(fixed), source=copy.deepcopy(dict(d)), path=path,
                    experiment_path=exp_path, monte_carlo=mt is not None)
    if validate:
        _validate(camp)
    return camp


#: Most runs a campaign may plan: 1e5 runs of the shortest experiment (a few seconds
#: each) are days of one core; more is a typo in a sweep list or in monte_carlo.runs.
MAX_PLAN_RUNS = 100_000
#: Bytes the plan holds per run while a campaign runs: its RunSpec and inputs (~0.5 kB),
#: its row (~0.5 kB), its task with the experiment table (~1 kB pickled) and its Dask
#: future (~2 kB): measured on examples/campaigns/gust_monte_carlo.toml, rounded up.
PLAN_BYTES_PER_RUN = 4096


def plan_memory_limit() -> int:
    """Bytes a campaign's plan may hold: a quarter of the memory available, at most 2 GiB."""
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        avail = 8 << 30
    return int(min(2 << 30, avail // 4))


def check_plan_size(sweep_sizes: list, samples: int, where: str = "campaign") -> int:
    """The plan's size, sweep points x Monte Carlo runs, and its memory; ParameterError
    with the figures if it has more than :data:`MAX_PLAN_RUNS` runs or needs more than
    :func:`plan_memory_limit`. Checked before the plan is drawn."""
    points = math.prod(n for _, n in sweep_sizes)
    n = points * int(samples)
    need, limit = n * PLAN_BYTES_PER_RUN, plan_memory_limit()
    if n > MAX_PLAN_RUNS or need > limit:
        grid = " x ".join(f"{n_} ({p})" for p, n_ in sweep_sizes) or "1"
        raise ParameterError(
            f"{where}: the plan has {n:,} runs (sweep {grid} = {points:,} points, x {samples:,} Monte Carlo "
            f"run(s) each), needing about {need / 2**30:,.1f} GiB to plan and track; the limit is "
            f"{MAX_PLAN_RUNS:,} runs and {limit / 2**30:.3g} GiB: split the campaign or shorten its lists")
    return n


def _validate(camp: Campaign) -> None:
    """Build the experiment at every sweep value and the ends of every distribution."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.vehicle.definition import load_vehicle
    vehicle_raw: dict = {}

    def vraw(case):
        vf = case.get("vehicle", {}).get("file", "builtin")
        key = str(vf)
        if key not in vehicle_raw:
            vehicle_raw[key] = load_vehicle(None if vf == "builtin" else camp.base_dir / vf).toml
        return vehicle_raw[key]

    first = camp.first_run()
    for p in [p for p in camp.fixed] + camp.input_paths:
        if p.startswith("vehicle.overrides."):
            _check_vehicle_path(p, vraw(camp.base), _where(camp, p))
    # each path's values with the paths before it at their first value and those after it
    # not applied (the base): an error is then the checked value's own
    order = [(p, vals, "sweep") for p, vals in camp.sweep] + \
            [(p, d.representatives(), "monte_carlo.draw") for p, d in camp.draws]
    checks = [(f"{tab}.{p!r} = {_thaw(v)!r}", i, p, v) for i, (p, vals, tab) in enumerate(order) for v in vals]
    checks = checks or [("the base experiment", 0, None, None)]
    built_vehicles = set()
    for where, i, p, v in checks:
        inputs = {q: first.inputs[q] for q, _, _ in order[:i]} | ({p: v} if p is not None else {})
        try:
            case = camp.case(RunSpec(0, 0, 0, inputs))
            exp = experiment_from_dict(case, base_dir=camp.base_dir)
            if exp.vehicle_overrides:
                key = json.dumps([str(exp.vehicle), exp.vehicle_overrides], sort_keys=True, default=str)
                if key not in built_vehicles:
                    load_vehicle(exp.vehicle).with_overrides(exp.vehicle_overrides)
                    built_vehicles.add(key)
        except ParameterError as e:
            raise ParameterError(f"{where}: {e}") from None
    _check_channels(camp, first)


#: (model key, controller's channels) -> the channel names (a campaign's check builds the
#: model once a process, not once a campaign: 0.15-0.25 s each).
_KNOWN_CHANNELS: dict = {}


def _check_channels(camp: Campaign, run: RunSpec) -> None:
    """The metrics' channels must be recordable (checked on the first run's vehicle)."""
    names = sorted({c for m in camp.metrics for c in m.channel_names()})
    if not names:
        return
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.recorder import Catalogue
    from hla_mj.experiments.runner import _model_key
    from hla_mj.simulation.airship import Airship
    from hla_mj.vehicle.definition import load_vehicle
    exp = experiment_from_dict(camp.case(run), base_dir=camp.base_dir)
    ctl = exp.controller
    key = _model_key(exp)        # the channels depend on the model and the controller's channels only
    key = (key, tuple(ctl.channels()) if ctl is not None and hasattr(ctl, "channels") else ()) if key else None
    known = _KNOWN_CHANNELS.get(key) if key else None
    if known is None:
        veh = load_vehicle(exp.vehicle)
        if exp.vehicle_overrides:
            veh = veh.with_overrides(exp.vehicle_overrides)
        with SIM_LOCK:
            ship = Airship(veh, exp.config)
            try:
                known = set(Catalogue(ship, ctl).names())
            finally:
                ship.close()
        if key:
            _KNOWN_CHANNELS[key] = known
    for m in camp.metrics:
        for c in m.channel_names():
            if c not in known:
                raise ParameterError(f"outputs.{m.name}: {c!r} is not a channel of the "
                                     f"{exp.config} vehicle{did_you_mean(c, sorted(known))} "
                                     f"(hla-mj channels lists them)")


