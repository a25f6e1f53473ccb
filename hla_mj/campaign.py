"""Campaigns: many experiments (sweeps, Monte Carlo) on Dask, resumable, with statistics.

A campaign file (TOML, paper units, unit in every key) names a base
experiment file (:mod:`hla_mj.experiment`) and says how the runs differ
from it: a ``[sweep]`` grid over dotted paths into the experiment, a
``[monte_carlo]`` block of random draws, and the ``[outputs]`` each run
contributes (metrics). :func:`run_campaign` runs it on a Dask cluster (by
default an embedded ``LocalCluster``, one single-threaded worker process a
core) and writes, in the output folder:

* ``runs.parquet``: one row a run (``run_id``, ``point``, ``sample``, every
  input value under its dotted path, ``status`` ``ok`` / ``diverged`` /
  ``failed``, ``reason``, every metric, ``wall_s``, ``sim_s``, ``worker``),
  rewritten as runs finish; the rows are first written as part files in
  ``parts/`` (merged into ``runs.parquet`` at the end), so a crash loses at
  most the runs still in flight;
* ``runs/run-NNNNNN.parquet``: the recorded channels of each run, if
  ``histories = true`` (or ``--histories``);
* ``summary.md`` with ``*.png`` beside it: statistics, exceedance
  probabilities, histograms, trade curves and maps (:func:`write_summary`);
* ``campaign.json``: the resolved campaign and its hash. The same command
  on the same folder skips the finished runs; a changed campaign is
  refused unless ``restart``.

Campaign file
-------------
::

    [campaign]
    name = "gust_monte_carlo"
    description = "..."
    experiment = "../experiments/fig8_open_loop.toml"   # relative to this file
    histories = false              # keep each run's time history (runs/)

    [set]                          # fixed changes to the base, every run
    "experiment.duration_s" = 40.0
    "turbulence.severity" = "light"

    [sweep]                        # grid: every combination, in this order
    "controller.enabled" = [false, true]
    "vehicle.overrides.tail.total_area_ft2" = [2000.0, 2520.0, 3000.0]

    [monte_carlo]                  # per sweep point: runs draws
    runs = 100
    seed = 8
    [monte_carlo.draw]
    "gusts.0.peak_ft_s" = { dist = "uniform", low_ft_s = 1.0, high_ft_s = 8.0 }
    "gusts.0.duration_s" = { dist = "normal", mean_s = 4.0, std_s = 1.0, low_s = 1.0 }
    "gusts.0.direction" = { dist = "choice", values = ["down", "up"] }
    "turbulence.seed" = { dist = "seed" }

    [outputs.peak_pitch_deg]       # a metric: its name is its column
    kind = "peak"                  # peak | max | min | value_at | event_time | summary | mode
    channel = "theta_deg"          # peak: largest |change from trim| (delta = false: |value|)
    limit = 2.0                    # exceedance: P(metric > limit) (limit_side = "below": <)

Dotted paths address the experiment file's fields (list elements by
index: ``gusts.0.peak_ft_s``); ``vehicle.overrides.TABLE.KEY`` addresses a
field of the vehicle file (``vehicle.overrides.hull.cg_below_cv_ft``;
``TABLE`` may be dotted, ``payload.sling``), checked against the vehicle
file. The distribution parameters carry the path's unit in their keys
(``low_ft_s``; ``low`` alone is accepted too).

Metric kinds: ``peak`` (``channel``, or ``channels``: each a channel or a
list of channels taken as one vector, the norm of their changes; the
largest over the list), ``max`` / ``min`` (signed extremes; ``delta`` for
the change from trim), ``value_at`` (``time_s``), ``event_time`` (first
time ``|change|`` exceeds ``threshold``; NaN if never), ``summary`` (a
number at a dotted ``field`` of the run's ``summary.json``, e.g.
``channels.theta_deg.peak_abs_delta`` or, once mooring exists, its mast
load), ``mode`` (trim and linearize the run's vehicle at its trim condition:
``mode = "pitch"``, ``quantity`` zeta | omega_rad_s | inv_T_1_s | real_1_s |
period_s). A campaign whose metrics are all ``mode`` does not simulate.

Random draws are reproducible whatever the order and the worker count:
draw ``j`` (the ``j``-th ``[monte_carlo.draw]`` entry) of sample ``k`` uses
its own generator seeded by ``numpy.random.SeedSequence(seed,
spawn_key=(k, j))``, the same sample ``k`` at every sweep point (common
random numbers: the open and the closed loop meet the same gusts).

Each run builds its own :class:`~hla_mj.sim.Airship` in its worker from the
files and its parameters; MuJoCo's force callback is process-global, so a
module lock lets one simulation run at a time in a worker process (the
embedded cluster also has one thread a worker).
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
import socket
import sys
import threading
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .validation import (ParameterError, check_keys, check_range, did_you_mean, get_bool,
                         get_float, get_int, get_str)

__all__ = ["Campaign", "Metric", "Distribution", "RunSpec", "load_campaign", "campaign_from_dict",
           "run_campaign", "execute_run", "write_summary", "describe", "wilson_interval",
           "set_dotted", "register_cli", "METRIC_KINDS", "STATUSES"]

METRIC_KINDS = ("peak", "max", "min", "value_at", "event_time", "summary", "mode")
MODE_QUANTITIES = ("zeta", "omega_rad_s", "inv_T_1_s", "real_1_s", "period_s")
DISTRIBUTIONS = ("uniform", "normal", "choice", "seed")
STATUSES = ("ok", "diverged", "failed")
#: Columns every row has besides the inputs and the metrics.
META_COLUMNS = ("run_id", "point", "sample", "status", "reason", "notes", "wall_s", "sim_s", "worker")
SEED_HIGH = 2 ** 31          #: drawn turbulence seeds are in [0, SEED_HIGH)
Z95 = 1.959963984540054      #: standard normal quantile of the 95 % two-sided interval
_SIM_LOCK = threading.Lock()  #: one MuJoCo simulation at a time per process


# ---------------------------------------------------------------------------- dotted paths
def set_dotted(table: dict, dotted: str, value, where: str = "") -> None:
    """Set the field at ``dotted`` of an experiment table (in place).

    List elements by index (``gusts.0.peak_ft_s``); missing tables are
    created. ``vehicle.overrides.TABLE.KEY`` sets ``overrides["TABLE"]["KEY"]``
    (``TABLE`` may hold dots: ``payload.sling``), the form
    :meth:`hla_mj.vehicle.Vehicle.with_overrides` takes.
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
    from .units import SUFFIX_TO_SI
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


# ---------------------------------------------------------------------------- metrics
@dataclass(frozen=True)
class Metric:
    """One number each run contributes (see the module notes for the kinds).

    Parameters
    ----------
    name : str
        Its column in ``runs.parquet`` (unit in the name: ``peak_pitch_deg``).
    kind : str
        One of :data:`METRIC_KINDS`.
    channels : tuple
        Recorded channels: each a name or a tuple of names (a vector).
    delta : bool
        Change from the trim value (default: true for ``peak`` and
        ``event_time``, false otherwise).
    time_s, threshold : float
        ``value_at``'s time (s), ``event_time``'s threshold (channel units).
    field : str
        ``summary``: dotted path into the run summary.
    mode, quantity : str
        ``mode``: the mode's name (:mod:`hla_mj.modes`) and its quantity.
    limit : float or None
        For exceedance probabilities: the metric beyond ``limit``.
    limit_side : {"above", "below"}
    description : str
    """
    name: str
    kind: str
    channels: tuple = ()
    delta: bool = False
    time_s: float | None = None
    threshold: float | None = None
    field: str | None = None
    mode: str | None = None
    quantity: str | None = None
    limit: float | None = None
    limit_side: str = "above"
    description: str = ""

    def channel_names(self) -> list[str]:
        out = []
        for c in self.channels:
            out += list(c) if isinstance(c, tuple) else [c]
        return out

    def exceeds(self, x: np.ndarray) -> np.ndarray:
        """Where the values are beyond the limit (bool array)."""
        return x > self.limit if self.limit_side == "above" else x < self.limit

    def label(self) -> str:
        if self.limit is None:
            return self.name
        return f"{self.name} {'>' if self.limit_side == 'above' else '<'} {self.limit:g}"


_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _metric(name: str, t: Any) -> Metric:
    where = f"outputs.{name}"
    if not _NAME_RE.match(name):
        raise ParameterError(f"{where}: a metric name is letters, digits and _ (it is a column)")
    if name in META_COLUMNS:
        raise ParameterError(f"{where}: {name!r} is a column of every row already; choose another name")
    if not isinstance(t, Mapping):
        raise ParameterError(f"{where}: expected a table with kind = one of {list(METRIC_KINDS)}")
    kind = get_str(t, "kind", where, METRIC_KINDS)
    common = ["kind", "limit", "limit_side", "description"]
    extra = {"peak": ["channel", "channels", "delta"], "max": ["channel", "delta"],
             "min": ["channel", "delta"], "value_at": ["channel", "time_s", "delta"],
             "event_time": ["channel", "threshold", "delta"], "summary": ["field"],
             "mode": ["mode", "quantity"]}[kind]
    check_keys(t, common + extra, where)
    chans: tuple = ()
    if "channel" in extra:
        if "channel" in t and "channels" in t:
            raise ParameterError(f"{where}: give channel or channels, not both")
        if "channels" in t:
            cs = t["channels"]
            ok = isinstance(cs, list) and cs and all(
                isinstance(c, str) or (isinstance(c, list) and c and all(isinstance(x, str) for x in c))
                for c in cs)
            if not ok:
                raise ParameterError(f"{where}.channels: expected a list of channel names or of lists "
                                     f"of channel names (a vector)")
            chans = tuple(tuple(c) if isinstance(c, list) else c for c in cs)
        else:
            chans = (get_str(t, "channel", where),)
    kw: dict = {}
    if kind == "value_at":
        kw["time_s"] = get_float(t, "time_s", where, 0.0, 1e5, unit="s")
    if kind == "event_time":
        kw["threshold"] = get_float(t, "threshold", where, 0.0, math.inf)
    if kind == "summary":
        kw["field"] = get_str(t, "field", where)
    if kind == "mode":
        kw["mode"] = get_str(t, "mode", where)
        kw["quantity"] = get_str(t, "quantity", where, MODE_QUANTITIES, default="zeta")
    delta = get_bool(t, "delta", where, default=kind in ("peak", "event_time")) if "delta" in extra else False
    limit = get_float(t, "limit", where, default=None)
    side = get_str(t, "limit_side", where, ("above", "below"), default="above")
    return Metric(name=name, kind=kind, channels=chans, delta=delta, limit=limit, limit_side=side,
                  description=get_str(t, "description", where, default=""), **kw)


def _series(rec, trim_of, name: str, delta: bool) -> np.ndarray:
    x = np.asarray(rec[name], dtype=float)
    return x - trim_of(name) if delta else x


def metric_value(m: Metric, res, modes=None) -> float:
    """The value of metric ``m`` for a run result (an :class:`hla_mj.experiment.Result`)
    or, for ``mode`` metrics, its :class:`hla_mj.modes.ModeSet`.

    Raises ``ParameterError`` when the run lacks what the metric reads (a
    channel not recorded, a summary field that does not exist).
    """
    if m.kind == "mode":
        mo = modes.get(m.mode)
        if mo is None:
            raise ParameterError(f"outputs.{m.name}: no mode {m.mode!r}{did_you_mean(m.mode, modes.names())}; "
                                 f"modes: {modes.names()}")
        if m.quantity == "zeta":
            return mo.zeta if mo.oscillatory else math.nan
        if m.quantity == "omega_rad_s":
            return mo.omega
        if m.quantity == "inv_T_1_s":
            return mo.inv_T
        if m.quantity == "real_1_s":
            return float(mo.eigenvalue.real)
        return float(2 * math.pi / mo.eigenvalue.imag) if mo.eigenvalue.imag else math.inf
    if m.kind == "summary":
        cur: Any = res.summary
        for p in m.field.split("."):
            if isinstance(cur, Mapping) and p in cur:
                cur = cur[p]
            elif isinstance(cur, list) and p.isdigit() and int(p) < len(cur):
                cur = cur[int(p)]
            else:
                keys = list(cur) if isinstance(cur, Mapping) else []
                raise ParameterError(f"outputs.{m.name}.field: the run summary has no {m.field!r} "
                                     f"(at {p!r}{did_you_mean(p, keys)})")
        if cur is None:
            return math.nan
        if isinstance(cur, bool) or not isinstance(cur, (int, float)):
            raise ParameterError(f"outputs.{m.name}.field: {m.field!r} is not a number ({cur!r})")
        return float(cur)
    rec = res.recording
    chans = res.summary["channels"]
    trim_of = lambda c: chans[c]["trim"]  # noqa: E731
    for c in m.channel_names():
        if c not in rec:
            raise ParameterError(f"outputs.{m.name}: channel {c!r} was not recorded"
                                 f"{did_you_mean(c, rec.names)}")
    t = np.asarray(rec["t_s"], dtype=float)
    if m.kind == "peak":
        best = math.nan
        for c in m.channels:
            if isinstance(c, tuple):
                v = np.sqrt(sum(_series(rec, trim_of, x, m.delta) ** 2 for x in c))
            else:
                v = np.abs(_series(rec, trim_of, c, m.delta))
            if np.isfinite(v).any():
                best = float(np.nanmax(v)) if math.isnan(best) else max(best, float(np.nanmax(v)))
        return best
    x = _series(rec, trim_of, m.channels[0], m.delta)
    if not np.isfinite(x).any():
        return math.nan
    if m.kind == "max":
        return float(np.nanmax(x))
    if m.kind == "min":
        return float(np.nanmin(x))
    if m.kind == "value_at":
        if not len(t) or m.time_s < t[0] or m.time_s > t[-1]:
            return math.nan
        return float(np.interp(m.time_s, t, x))
    hit = np.flatnonzero(np.abs(x) > m.threshold)
    return float(t[hit[0]]) if hit.size else math.nan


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
        return int(np.prod([len(v) for _, v in self.sweep])) if self.sweep else 1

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
                "draws": [[p, d.__dict__ | {"values": [_thaw(x) for x in d.values]}] for p, d in self.draws],
                "samples": self.samples, "seed": self.seed,
                "metrics": [m.__dict__ | {"channels": [list(c) if isinstance(c, tuple) else c
                                                       for c in m.channels]} for m in self.metrics],
                "files": files}

    def hash(self) -> str:
        s = json.dumps(self.resolved(), sort_keys=True, default=_json_default)
        return hashlib.sha256(s.encode()).hexdigest()[:16]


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
    from .fcs import default_controller_path
    from .vehicle import default_vehicle_path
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
    if not p.is_file():
        raise ParameterError(f"{p}: campaign file not found")
    with open(p, "rb") as f:
        try:
            d = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise ParameterError(f"{p}: not valid TOML: {e}") from None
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
    from .experiment import _read_toml
    if not isinstance(d, Mapping):
        raise ParameterError("campaign file: expected tables")
    check_keys(d, _CAMPAIGN_KEYS, "campaign file")
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    ct = d.get("campaign", {})
    if not isinstance(ct, Mapping):
        raise ParameterError("campaign: expected a table")
    check_keys(ct, ("name", "description", "experiment", "histories"), "campaign")
    name = get_str(ct, "name", "campaign", default=name_default)
    if not re.match(r"^[A-Za-z0-9_.+-]+$", name):
        raise ParameterError(f"campaign.name: letters, digits and _ . + - only, got {name!r}")
    exp_file = get_str(ct, "experiment", "campaign")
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

    ot = d.get("outputs", {})
    if not isinstance(ot, Mapping) or not ot:
        raise ParameterError("outputs: expected at least one metric table [outputs.NAME]")
    metrics = [_metric(n, t) for n, t in ot.items()]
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


def _validate(camp: Campaign) -> None:
    """Build the experiment at every sweep value and the ends of every distribution."""
    from .experiment import experiment_from_dict
    from .vehicle import load_vehicle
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


def _check_channels(camp: Campaign, run: RunSpec) -> None:
    """The metrics' channels must be recordable (checked on the first run's vehicle)."""
    names = sorted({c for m in camp.metrics for c in m.channel_names()})
    if not names:
        return
    from .experiment import experiment_from_dict
    from .recorder import Catalogue
    from .sim import Airship
    from .vehicle import load_vehicle
    exp = experiment_from_dict(camp.case(run), base_dir=camp.base_dir)
    veh = load_vehicle(exp.vehicle)
    if exp.vehicle_overrides:
        veh = veh.with_overrides(exp.vehicle_overrides)
    with _SIM_LOCK:
        ship = Airship(veh, exp.config)
        try:
            known = set(Catalogue(ship, exp.controller).names())
        finally:
            ship.close()
    for m in camp.metrics:
        for c in m.channel_names():
            if c not in known:
                raise ParameterError(f"outputs.{m.name}: {c!r} is not a channel of the "
                                     f"{exp.config} vehicle{did_you_mean(c, sorted(known))} "
                                     f"(hla-mj channels lists them)")


# ---------------------------------------------------------------------------- one run (worker)
def _modes_of(exp):
    """Trim the run's vehicle at its trim condition, linearize, name the modes."""
    from .experiment import _vehicle_of
    from .linearize import linearize
    from .modes import modes
    from .sim import Airship
    from .trim import trim
    ship = Airship(_vehicle_of(exp), exp.config)
    try:
        return modes(linearize(trim(ship, exp.trim), ship))
    finally:
        ship.close()


def execute_run(task: Mapping) -> dict:
    """Run one campaign case (in a Dask worker); never raises for a failing run.

    Parameters
    ----------
    task : dict
        ``run_id``, ``point``, ``sample``, ``case`` (the experiment table),
        ``base_dir``, ``metrics`` (list of :class:`Metric`), ``simulate``,
        ``histories``.

    Returns
    -------
    dict
        ``row`` (the run's row without its inputs) and ``history`` (the
        recorded channels as Parquet bytes, or None).
    """
    from .experiment import experiment_from_dict, run_experiment
    t0 = time.perf_counter()
    metrics: list[Metric] = list(task["metrics"])
    row = {"run_id": task["run_id"], "point": task["point"], "sample": task["sample"],
           "status": "failed", "reason": "", "notes": "", "sim_s": math.nan,
           "worker": f"{socket.gethostname()}:{os.getpid()}", **{m.name: math.nan for m in metrics}}
    history = None
    with _SIM_LOCK:
        try:
            exp = experiment_from_dict(task["case"], base_dir=Path(task["base_dir"]))
            res, status, reason = None, "ok", ""
            if task["simulate"]:
                res = run_experiment(exp, video=False, progress=False)
                row["sim_s"] = float(res.summary["wall_time_s"])
                if not res.completed:
                    reason = res.stop_reason
                    status = ("diverged" if reason.startswith(("diverged", "stop condition")) else "failed")
                elif res.summary["warnings"]:
                    row["notes"] = "; ".join(res.summary["warnings"])
            ms = _modes_of(exp) if any(m.kind == "mode" for m in metrics) else None
            for m in metrics:
                row[m.name] = metric_value(m, res, ms)
            if task["histories"] and res is not None:
                history = _recording_bytes(res.recording)
            row["status"], row["reason"] = status, reason
        except Exception as e:  # a failing run is a row, not the end of the campaign
            row["status"], row["reason"] = "failed", f"{type(e).__name__}: {e}"
    row["wall_s"] = time.perf_counter() - t0
    return {"row": row, "history": history}


def _recording_bytes(rec) -> bytes:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = rec.save(Path(d) / "h.parquet")
        return p.read_bytes()


# ---------------------------------------------------------------------------- the store
class RunStore:
    """The output folder: ``campaign.json``, part files, ``runs.parquet``, ``runs/``.

    Rows are appended as part files (``parts/part-NNNNNN.parquet``, each
    written whole, then renamed into place) and ``runs.parquet`` is
    rewritten from all rows (to a temporary file, then renamed) at each
    flush, so readers never see a half-written file. Reading takes
    ``runs.parquet`` and every part, the last row of a run id winning.
    """

    def __init__(self, out: str | Path, camp: Campaign, restart: bool = False):
        self.out = Path(out)
        self.camp = camp
        self.hash = camp.hash()
        self.meta_path = self.out / "campaign.json"
        self.parts = self.out / "parts"
        self.runs_path = self.out / "runs.parquet"
        self.hist = self.out / "runs"
        if self.meta_path.exists() and not restart:
            old = json.loads(self.meta_path.read_text())
            if old.get("hash") != self.hash:
                raise ParameterError(
                    f"{self.out}: holds campaign {old.get('name')!r} with hash {old.get('hash')}, and this "
                    f"campaign (or a file it uses) differs (hash {self.hash}); use another --out, or "
                    f"--restart to discard the folder's runs")
        elif restart or not self.meta_path.exists():
            self._clear()
        self.out.mkdir(parents=True, exist_ok=True)
        self.schema = self._schema()
        self.rows: dict[int, dict] = {}
        if self.meta_path.exists():
            for r in self._read_existing():
                self.rows[int(r["run_id"])] = r
        self.meta_path.write_text(json.dumps(
            {"name": camp.name, "hash": self.hash, "campaign_file": str(camp.path),
             "experiment_file": str(camp.experiment_path), "runs": camp.n_runs,
             "resolved": camp.resolved()}, indent=2, default=_json_default))
        self.pending: list[dict] = []
        self.last_flush = time.monotonic()
        self._seq = self._next_seq()

    def _clear(self) -> None:
        import shutil
        for p in (self.parts, self.hist):
            if p.is_dir():
                shutil.rmtree(p)
        if not self.out.is_dir():
            return
        for p in [self.runs_path, self.meta_path, self.out / "summary.md", *self.out.glob("fig_*.png")]:
            if p.exists():
                p.unlink()

    def _schema(self):
        import pyarrow as pa
        fields = [pa.field("run_id", pa.int64()), pa.field("point", pa.int64()), pa.field("sample", pa.int64())]
        for p in self.camp.input_paths:
            fields.append(pa.field(p, _input_type(_values_of(self.camp, p))))
        fields += [pa.field("status", pa.string()), pa.field("reason", pa.string()),
                   pa.field("notes", pa.string())]
        fields += [pa.field(m.name, pa.float64()) for m in self.camp.metrics]
        fields += [pa.field("wall_s", pa.float64()), pa.field("sim_s", pa.float64()),
                   pa.field("worker", pa.string())]
        return pa.schema(fields, metadata={"hla_mj_campaign": json.dumps(
            {"name": self.camp.name, "hash": self.hash,
             "metrics": {m.name: m.description or m.kind for m in self.camp.metrics}})})

    def _read_existing(self) -> list[dict]:
        import pyarrow.parquet as pq
        rows: dict[int, dict] = {}
        files = ([self.runs_path] if self.runs_path.exists() else []) + sorted(self.parts.glob("part-*.parquet"))
        for f in files:
            try:
                for r in pq.read_table(f).to_pylist():
                    rows[int(r["run_id"])] = r
            except Exception:   # a part cut off by a crash: its runs run again
                continue
        return list(rows.values())

    def _next_seq(self) -> int:
        nums = [int(p.stem.split("-")[1]) for p in self.parts.glob("part-*.parquet")] if self.parts.is_dir() else []
        return max(nums, default=-1) + 1

    def finished(self, retry_failed: bool = False) -> set[int]:
        return {i for i, r in self.rows.items() if not (retry_failed and r["status"] == "failed")}

    def add(self, row: dict, history: bytes | None = None) -> None:
        if history is not None:
            self.hist.mkdir(exist_ok=True)
            p = self.hist / f"run-{row['run_id']:06d}.parquet"
            tmp = p.with_suffix(".tmp")
            tmp.write_bytes(history)
            os.replace(tmp, p)
        self.rows[int(row["run_id"])] = row
        self.pending.append(row)

    def maybe_flush(self, every_s: float = 2.0) -> None:
        if self.pending and time.monotonic() - self.last_flush >= every_s:
            self.flush()

    def _table(self, rows: list[dict]):
        import pyarrow as pa
        cols = {f.name: [_cell(r.get(f.name), f.type) for r in rows] for f in self.schema}
        return pa.table(cols, schema=self.schema)

    def flush(self, compact: bool = False) -> None:
        """Write the pending rows as a part file and rewrite ``runs.parquet``;
        ``compact``: then remove the parts (``runs.parquet`` holds them all)."""
        import pyarrow.parquet as pq
        if self.pending:
            self.parts.mkdir(exist_ok=True)
            p = self.parts / f"part-{self._seq:06d}.parquet"
            self._seq += 1
            pq.write_table(self._table(self.pending), p.with_suffix(".tmp"))
            os.replace(p.with_suffix(".tmp"), p)
            self.pending = []
        rows = [self.rows[i] for i in sorted(self.rows)]
        tmp = self.runs_path.with_suffix(".tmp")
        pq.write_table(self._table(rows), tmp)
        os.replace(tmp, self.runs_path)
        self.last_flush = time.monotonic()
        if compact and self.parts.is_dir():
            for p in self.parts.glob("part-*.parquet"):
                p.unlink()

    def dataframe(self):
        import pyarrow.parquet as pq
        return pq.read_table(self.runs_path).to_pandas() if self.runs_path.exists() else None


def _values_of(camp: Campaign, p: str) -> list:
    for q, v in camp.sweep:
        if q == p:
            return list(v)
    for q, d in camp.draws:
        if q == p:
            return list(d.values) if d.dist == "choice" else d.representatives()
    return []


def _input_type(values: list):
    import pyarrow as pa
    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def _cell(v, typ):
    import pyarrow as pa
    if v is None:
        return None
    if typ == pa.string() and not isinstance(v, str):
        return json.dumps(_thaw(v))
    if typ == pa.float64():
        return float(v)
    return v


# ---------------------------------------------------------------------------- running
def _client(workers: int | None, scheduler: str | None):
    """A Dask client: to ``scheduler``, or to a new embedded LocalCluster."""
    import logging

    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_campaign(campaign: Campaign | str | Path, out: str | Path, *, workers: int | None = None,
                 scheduler: str | None = None, client=None, max_runs: int | None = None,
                 restart: bool = False, retry_failed: bool = False, histories: bool | None = None,
                 progress: bool | None = None, summary: bool = True) -> dict:
    """Run a campaign's unfinished runs on Dask and write its folder.

    Parameters
    ----------
    campaign : Campaign or path to a campaign TOML file
    out : path
        Output folder (see the module notes).
    workers : int, optional
        Worker processes of the embedded cluster (default: the cores).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``).
    client : distributed.Client, optional
        Use this client (e.g. an in-process cluster in tests); not closed.
    max_runs : int, optional
        Run at most this many of the unfinished runs now.
    restart : bool
        Discard the folder's runs (needed when the campaign changed).
    retry_failed : bool
        Run the failed runs again.
    histories : bool, optional
        Keep each run's recorded channels (default: the file's ``histories``).
    progress : bool, optional
        Progress bar on stderr (default: on a terminal).
    summary : bool
        Write ``summary.md`` and its figures at the end.

    Returns
    -------
    dict
        ``runs`` (planned), ``ran`` (now), ``skipped`` (finished before),
        ``failed`` and ``diverged`` (of those run now), ``remaining`` (not
        yet run), ``out``, ``wall_s``.
    """
    from distributed import as_completed
    from tqdm import tqdm
    t0 = time.perf_counter()
    camp = load_campaign(campaign) if isinstance(campaign, (str, Path)) else campaign
    keep = camp.histories if histories is None else bool(histories)
    store = RunStore(out, camp, restart=restart)
    plan = camp.plan()
    done = store.finished(retry_failed) & {r.run_id for r in plan}
    todo = [r for r in plan if r.run_id not in done]
    if max_runs is not None:
        todo = todo[:max(0, int(max_runs))]
    counts = {s: 0 for s in STATUSES}
    if todo:
        own = None
        if client is None:
            client, own = _client(workers, scheduler)
            close = client
        else:
            close = None
        by_key = {}
        bar = tqdm(total=len(todo), desc=camp.name, unit="run", file=sys.stderr, dynamic_ncols=True,
                   disable=(not sys.stderr.isatty()) if progress is None else not progress)
        futures = []
        token = os.urandom(4).hex()     # this invocation's task keys (a scheduler may remember old ones)
        try:
            metrics = list(camp.metrics)
            for r in todo:
                task = {"run_id": r.run_id, "point": r.point, "sample": r.sample, "case": camp.case(r),
                        "base_dir": str(camp.base_dir), "metrics": metrics, "simulate": camp.simulates,
                        "histories": keep}
                f = client.submit(execute_run, task, key=f"{camp.name}-{token}-run-{r.run_id}",
                                  pure=False)
                by_key[f.key] = r
                futures.append(f)
            for f in as_completed(futures):
                r = by_key[f.key]
                try:
                    got = f.result()
                    row, hist = got["row"], got["history"]
                except Exception as e:   # the task itself failed (e.g. its worker died too often)
                    row = {"run_id": r.run_id, "point": r.point, "sample": r.sample, "status": "failed",
                           "reason": f"{type(e).__name__}: {e}", "notes": "", "wall_s": math.nan,
                           "sim_s": math.nan, "worker": ""}
                    hist = None
                row.update(r.inputs)
                store.add(row, hist)
                counts[row["status"]] += 1
                f.release()
                bar.update(1)
                bar.set_postfix(ok=counts["ok"], diverged=counts["diverged"], failed=counts["failed"],
                                refresh=False)
                store.maybe_flush()
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            raise
        finally:
            bar.close()
            store.flush(compact=True)
            if close is not None:
                close.close()
            if own is not None:
                own.close()
    elif not store.runs_path.exists():
        store.flush(compact=True)
    if summary:
        write_summary(store.out, camp)
    n_done = len(store.finished() & {r.run_id for r in plan})
    return {"runs": len(plan), "ran": len(todo), "skipped": len(done), "failed": counts["failed"],
            "diverged": counts["diverged"], "remaining": len(plan) - n_done, "out": str(store.out),
            "wall_s": round(time.perf_counter() - t0, 3)}


# ---------------------------------------------------------------------------- statistics
def describe(values: Sequence[float]) -> dict:
    """Count, mean, standard deviation (n - 1), min, 5/50/95th percentiles, max of the finite values."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return {"n": 0, **{k: math.nan for k in ("mean", "std", "min", "p5", "p50", "p95", "max")}}
    p5, p50, p95 = np.percentile(x, [5, 50, 95])
    return {"n": n, "mean": float(x.mean()), "std": float(x.std(ddof=1)) if n > 1 else math.nan,
            "min": float(x.min()), "p5": float(p5), "p50": float(p50), "p95": float(p95),
            "max": float(x.max())}


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n`` (95 % by default).

    Chosen over the normal (Wald) interval because it keeps its coverage for
    the small and extreme proportions exceedance studies have (it does not
    collapse to zero width at ``k = 0``).
    """
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def exceedance(m: Metric, values: np.ndarray, diverged: int = 0) -> dict:
    """Exceedance of ``m.limit``: count, runs, probability and its 95 % Wilson interval.

    ``values`` are the metric over the ok runs (non-finite values are not
    counted); ``diverged`` runs count as exceeding (the conservative reading
    of a run that left the flight envelope).
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    k = int(m.exceeds(x).sum()) + int(diverged)
    n = int(x.size) + int(diverged)
    lo, hi = wilson_interval(k, n)
    return {"k": k, "n": n, "p": k / n if n else math.nan, "ci_low": lo, "ci_high": hi}


# ---------------------------------------------------------------------------- summary
def _fmt(v) -> str:
    if isinstance(v, float):
        return "—" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def _group_label(camp: Campaign, row) -> str:
    return ", ".join(f"{p.split('.')[-1]}={_fmt(row[p])}" for p, _ in camp.sweep) or "all runs"


def write_summary(out: str | Path, camp: Campaign) -> Path:
    """Write ``summary.md`` (and its ``fig_*.png``) from the folder's ``runs.parquet``.

    Statistics are over the ``ok`` runs of each sweep point (or over all
    runs without a sweep); exceedance probabilities count diverged runs as
    exceeding and give a 95 % Wilson score interval; failed runs are listed
    with their reasons and counted nowhere else.
    """
    import pandas as pd
    out = Path(out)
    df = pd.read_parquet(out / "runs.parquet")
    for old in out.glob("fig_*.png"):
        old.unlink()
    L = [f"# Campaign {camp.name}", ""]
    if camp.description:
        L += [camp.description, ""]
    n_st = {s: int((df["status"] == s).sum()) for s in STATUSES}
    L += [f"- campaign file: `{camp.path}`", f"- base experiment: `{camp.experiment_path}`",
          f"- hash of the resolved campaign: `{camp.hash()}`",
          f"- runs: {camp.n_runs} planned ({camp.n_points} sweep point(s) x {camp.samples} sample(s)); "
          f"{len(df)} finished: {n_st['ok']} ok, {n_st['diverged']} diverged, {n_st['failed']} failed; "
          f"{camp.n_runs - len(df)} not yet run",
          f"- written {time.strftime('%Y-%m-%d %H:%M:%S %Z')}", ""]
    L += ["## Inputs", ""]
    for p, v in camp.fixed.items():
        L.append(f"- `{p}` = {v!r} (every run)")
    for p, v in camp.sweep:
        L.append(f"- `{p}`: swept over {[_thaw(x) for x in v]}")
    if camp.monte_carlo:
        L.append(f"- Monte Carlo: {camp.samples} sample(s) per sweep point, seed {camp.seed}")
        for p, d in camp.draws:
            L.append(f"  - `{p}`: {d.describe()}")
    L += ["", "## Metrics", ""]
    for m in camp.metrics:
        what = m.description or _metric_text(m)
        L.append(f"- `{m.name}`: {what}" + (f"; limit {m.label()}" if m.limit is not None else ""))
    L.append("")
    ok = df[df["status"] == "ok"]
    groups = _groups(camp, df)
    if camp.samples > 1 or not camp.sweep:
        L += ["## Statistics", "",
              "Over the ok runs of each sweep point; std with n - 1; percentiles by linear interpolation.", ""]
        L += ["| point | metric | n | mean | std | min | p5 | p50 | p95 | max |", "|---|---|---|---|---|---|---|---|---|---|"]
        for label, g in groups:
            gok = g[g["status"] == "ok"]
            for m in camp.metrics:
                s = describe(gok[m.name].to_numpy(dtype=float))
                L.append(f"| {label} | {m.name} | {s['n']} | " + " | ".join(
                    _fmt(s[k]) for k in ("mean", "std", "min", "p5", "p50", "p95", "max")) + " |")
        L.append("")
    lim = [m for m in camp.metrics if m.limit is not None]
    if lim:
        L += ["## Exceedance", "",
              "P(metric beyond its limit) over the ok and diverged runs (a diverged run counts as "
              "exceeding); 95 % Wilson score interval.", "",
              "| point | limit | exceeding / runs | P | 95 % interval |", "|---|---|---|---|---|"]
        for label, g in groups:
            nd = int((g["status"] == "diverged").sum())
            for m in lim:
                e = exceedance(m, g.loc[g["status"] == "ok", m.name].to_numpy(dtype=float), nd)
                L.append(f"| {label} | {m.label()} | {e['k']} / {e['n']} | {_fmt(e['p'])} | "
                         f"[{_fmt(e['ci_low'])}, {_fmt(e['ci_high'])}] |")
        L.append("")
    if camp.sweep and camp.samples == 1:
        paths = [p for p, _ in camp.sweep]
        L += ["## Trade table", "", "| run | " + " | ".join(f"`{p}`" for p in paths) + " | status | "
              + " | ".join(m.name for m in camp.metrics) + " |",
              "|---|" + "---|" * (len(paths) + 1 + len(camp.metrics))]
        for _, r in df.sort_values("run_id").iterrows():
            L.append(f"| {r['run_id']} | " + " | ".join(_fmt(r[p]) for p in paths) + f" | {r['status']} | "
                     + " | ".join(_fmt(r[m.name]) for m in camp.metrics) + " |")
        L.append("")
    figs = _figures(out, camp, ok, groups)
    if figs:
        L += ["## Figures", ""] + [f"![{t}]({p.name})" for t, p in figs] + [""]
    bad = df[df["status"] != "ok"].sort_values("run_id")
    if len(bad):
        L += ["## Runs not ok", "", "| run | status | reason |", "|---|---|---|"]
        for _, r in bad.head(50).iterrows():
            L.append(f"| {r['run_id']} | {r['status']} | {str(r['reason']).replace('|', '/')[:300]} |")
        if len(bad) > 50:
            L.append(f"| ... | | {len(bad) - 50} more in runs.parquet |")
        L.append("")
    path = out / "summary.md"
    path.write_text("\n".join(L))
    return path


def _metric_text(m: Metric) -> str:
    ch = ", ".join("|" + " ".join(c) + "|" if isinstance(c, tuple) else c for c in m.channels)
    d = " change from trim" if m.delta else ""
    if m.kind == "peak":
        return f"largest |{ch}|{d}"
    if m.kind in ("max", "min"):
        return f"{'maximum' if m.kind == 'max' else 'minimum'} of {ch}{d}"
    if m.kind == "value_at":
        return f"{ch}{d} at t = {m.time_s:g} s"
    if m.kind == "event_time":
        return f"first time |{ch}{d}| > {m.threshold:g}, s"
    if m.kind == "summary":
        return f"summary field {m.field}"
    return f"{m.quantity} of the {m.mode} mode (trimmed and linearized)"


def _groups(camp: Campaign, df):
    if not camp.sweep:
        return [("all runs", df)]
    return [(_group_label(camp, g.iloc[0]), g) for _, g in df.groupby("point", sort=True)]


def _numeric(camp: Campaign, p: str) -> bool:
    vals = dict(camp.sweep)[p]
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)


def _figures(out: Path, camp: Campaign, ok, groups) -> list:
    """Histograms (Monte Carlo) and trade curves or maps (sweeps) of every metric."""
    if not len(ok):
        return []
    from .plots import pyplot, save_figure
    plt = pyplot()
    figs = []
    for m in camp.metrics:
        if camp.samples > 1:
            fig, ax = plt.subplots(figsize=(6.4, 4.0))
            allv = ok[m.name].to_numpy(dtype=float)
            allv = allv[np.isfinite(allv)]
            if allv.size:
                bins = np.histogram_bin_edges(allv, bins=min(30, max(5, int(np.sqrt(allv.size)))))
                for label, g in groups[:8]:
                    v = g.loc[g["status"] == "ok", m.name].to_numpy(dtype=float)
                    ax.hist(v[np.isfinite(v)], bins=bins, histtype="step", linewidth=1.5, label=label)
                if m.limit is not None:
                    ax.axvline(m.limit, color="k", linestyle="--", linewidth=1, label=f"limit {m.limit:g}")
                ax.set_xlabel(m.name)
                ax.set_ylabel("runs")
                ax.legend(fontsize=8)
                figs.append((f"histogram of {m.name}", save_figure(plt, fig, out / f"fig_hist_{m.name}.png",
                                                                   suptitle=f"{camp.name}: {m.name}")))
            else:
                plt.close(fig)
        if camp.sweep:
            p = _trade_figure(plt, save_figure, out, camp, ok, m)
            if p is not None:
                figs.append((f"trade of {m.name}", p))
    return figs


def _trade_figure(plt, save_figure, out: Path, camp: Campaign, ok, m: Metric):
    num = [p for p, _ in camp.sweep if _numeric(camp, p)]
    cat = [p for p, _ in camp.sweep if p not in num]
    mean = ok.groupby([p for p, _ in camp.sweep], dropna=False)[m.name].agg(["mean", "std", "count"]).reset_index()
    if not num or len(num) > 2:
        return None
    combos = [()] if not cat else sorted(set(map(tuple, mean[cat].astype(str).to_numpy())))
    if len(combos) > 8:
        return None
    if len(num) == 1:
        x = num[0]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for c in combos:
            sel = mean if not cat else mean[(mean[cat].astype(str) == list(c)).all(axis=1)]
            sel = sel.sort_values(x)
            lab = ", ".join(f"{p.split('.')[-1]}={v}" for p, v in zip(cat, c)) or None
            yerr = sel["std"].to_numpy() if camp.samples > 1 else None
            ax.errorbar(sel[x].to_numpy(dtype=float), sel["mean"].to_numpy(dtype=float), yerr=yerr,
                        marker="o", capsize=3, label=lab)
        if m.limit is not None:
            ax.axhline(m.limit, color="k", linestyle="--", linewidth=1)
        ax.set_xlabel(x)
        ax.set_ylabel(m.name + (" (mean ± std)" if camp.samples > 1 else ""))
        if cat:
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        return save_figure(plt, fig, out / f"fig_trade_{m.name}.png", suptitle=f"{camp.name}: {m.name}")
    xk, yk = num
    xs = sorted(float(v) for v in dict(camp.sweep)[xk])
    ys = sorted(float(v) for v in dict(camp.sweep)[yk])
    fig, axes = plt.subplots(1, len(combos), figsize=(5.2 * len(combos), 4.2), squeeze=False)
    for ax, c in zip(axes[0], combos):
        sel = mean if not cat else mean[(mean[cat].astype(str) == list(c)).all(axis=1)]
        Z = np.full((len(ys), len(xs)), np.nan)
        for _, r in sel.iterrows():
            Z[ys.index(float(r[yk])), xs.index(float(r[xk]))] = r["mean"]
        im = ax.pcolormesh(_edges(xs), _edges(ys), Z, shading="flat", cmap="viridis")
        zlo, zhi = np.nanmin(Z), np.nanmax(Z)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                if np.isfinite(Z[i, j]):
                    light = zhi > zlo and (Z[i, j] - zlo) / (zhi - zlo) > 0.6   # viridis is light there
                    ax.text(xv, yv, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=8,
                            color="k" if light else "w")
        if len(xs) > 1 and len(ys) > 1 and np.isfinite(Z).sum() >= 4:
            try:
                cs = ax.contour(xs, ys, Z, colors="k", linewidths=0.6, alpha=0.6)
                ax.clabel(cs, fontsize=7)
            except Exception:   # contouring a map with gaps is best-effort
                pass
        ax.set_xlabel(xk)
        ax.set_ylabel(yk)
        if cat:
            ax.set_title(", ".join(f"{p.split('.')[-1]}={v}" for p, v in zip(cat, c)), fontsize=9)
        fig.colorbar(im, ax=ax, label=m.name)
    return save_figure(plt, fig, out / f"fig_map_{m.name}.png", suptitle=f"{camp.name}: {m.name}")


def _edges(v: list) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else np.array([0.95 * v[0], 1.05 * v[0]])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


# ---------------------------------------------------------------------------- command line
def _cmd_campaign(args) -> int:
    try:
        rep = run_campaign(args.campaign, args.out, workers=args.workers, scheduler=args.scheduler,
                           max_runs=args.max_runs, restart=args.restart, retry_failed=args.retry_failed,
                           histories=True if args.histories else None,
                           progress=False if args.no_progress else None)
    except KeyboardInterrupt:
        print("hla-mj campaign: interrupted; the finished runs are kept, the same command resumes",
              file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(rep))
    else:
        for k, v in rep.items():
            print(f"{k}: {v}")
        print(f"summary: {Path(rep['out']) / 'summary.md'}")
    return 3 if rep["failed"] else 0


def register_cli(sub) -> None:
    """Add ``campaign`` to the ``hla-mj`` command line."""
    p = sub.add_parser("campaign", help="run a campaign file (sweep, Monte Carlo) on Dask: runs.parquet, "
                       "summary.md; resumable")
    p.add_argument("campaign", help="campaign TOML file")
    p.add_argument("--out", required=True, help="output folder (the same folder resumes)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes of the embedded Dask cluster (default: cores)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://host:port")
    p.add_argument("--max-runs", type=int, default=None, help="run at most N of the unfinished runs now")
    p.add_argument("--restart", action="store_true", help="discard the folder's runs (a changed campaign)")
    p.add_argument("--retry-failed", action="store_true", help="run the failed runs again")
    p.add_argument("--histories", action="store_true", help="keep each run's channels under OUT/runs/")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.set_defaults(func=_cmd_campaign)
