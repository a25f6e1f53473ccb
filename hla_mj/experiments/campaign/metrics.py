"""Campaign metrics: the numbers each run contributes (``[outputs]`` of a campaign file)."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from hla_mj.core.validation import ParameterError, check_keys, did_you_mean, get_bool, get_float, get_str

__all__ = ["Metric", "metric_from_table", "metric_value", "check_metric_names", "METRIC_KINDS", "MODE_QUANTITIES",
           "META_COLUMNS", "SUMMARY_FIELDS", "CHANNEL_STATS"]

METRIC_KINDS = ("peak", "max", "min", "rms", "value_at", "event_time", "summary", "mode")
MODE_QUANTITIES = ("zeta", "omega_rad_s", "inv_T_1_s", "real_1_s", "period_s")
#: Columns every row has besides the inputs and the metrics.
META_COLUMNS = ("run_id", "point", "sample", "status", "reason", "notes", "wall_s", "sim_s", "cpu_s",
                "worker", "cost_build_s", "cost_trim_s", "cost_setup_s", "cost_loop_s",
                "cost_stepping_s", "cost_recording_s", "cost_scheduling_s", "cost_writing_s")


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
        ``value_at``'s time (s), ``event_time``'s threshold (channel units); for
        ``rms``, ``time_s`` is where the average starts (s; default 0: the whole run).
    field : str
        ``summary``: dotted path into the run summary.
    event : str
        ``event_time`` of a logged event instead (``release``, ``liftoff``, ...:
        :mod:`hla_mj.experiments.events`): the first time it happened, NaN if never.
    mode, quantity : str
        ``mode``: the mode's name (:mod:`hla_mj.analysis.modes`) and its quantity.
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
    event: str | None = None
    mode: str | None = None
    quantity: str | None = None
    limit: float | None = None
    limit_side: str = "above"
    description: str = ""

    def channel_names(self) -> list[str]:
        """The recorded channels it reads (a ``summary`` of ``channels.NAME...``: NAME)."""
        out = []
        for c in self.channels:
            out += list(c) if isinstance(c, tuple) else [c]
        if self.kind == "summary" and self.field and self.field.startswith("channels."):
            out.append(self.field.split(".")[1])
        return out

    def exceeds(self, x: np.ndarray) -> np.ndarray:
        """Where the values are beyond the limit (bool array)."""
        return x > self.limit if self.limit_side == "above" else x < self.limit

    def label(self) -> str:
        if self.limit is None:
            return self.name
        return f"{self.name} {'>' if self.limit_side == 'above' else '<'} {self.limit:g}"


_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def metric_from_table(name: str, t: Any) -> Metric:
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
             "min": ["channel", "delta"], "rms": ["channel", "time_s", "delta"], "value_at": ["channel", "time_s", "delta"],
             "event_time": ["channel", "threshold", "delta", "event"], "summary": ["field"],
             "mode": ["mode", "quantity"]}[kind]
    check_keys(t, common + extra, where)
    chans: tuple = ()
    kw: dict = {}
    if kind == "event_time" and "event" in t:       # a logged event, not a channel crossing
        bad = [k for k in ("channel", "threshold", "delta") if k in t]
        if bad:
            raise ParameterError(f"{where}: give event, or channel and threshold, not both ({bad})")
        kw["event"] = get_str(t, "event", where)
    elif "channel" in extra:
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
    if kind == "value_at":
        kw["time_s"] = get_float(t, "time_s", where, 0.0, 1e5, unit="s")
    if kind == "rms":
        kw["time_s"] = get_float(t, "time_s", where, 0.0, 1e5, unit="s", default=0.0)
    if kind == "event_time" and "event" not in kw:
        kw["threshold"] = get_float(t, "threshold", where, 0.0, math.inf)
    if kind == "summary":
        kw["field"] = get_str(t, "field", where)
    if kind == "mode":
        kw["mode"] = get_str(t, "mode", where)
        kw["quantity"] = get_str(t, "quantity", where, MODE_QUANTITIES, default="zeta")
    delta = get_bool(t, "delta", where, default=kind in ("peak", "event_time", "rms")) \
        if "delta" in extra else False
    limit = get_float(t, "limit", where, default=None)
    side = get_str(t, "limit_side", where, ("above", "below"), default="above")
    return Metric(name=name, kind=kind, channels=chans, delta=delta, limit=limit, limit_side=side,
                  description=get_str(t, "description", where, default=""), **kw)


#: Top-level fields of a run's summary (:func:`hla_mj.experiments.runner.run_experiment`).
SUMMARY_FIELDS = ("experiment", "description", "completed", "stop_reason", "t_end_s", "duration_s", "steps",
                  "samples", "wall_time_s", "run_id", "realtime_factor", "final_state", "warnings",
                  "channels", "trim", "seed", "versions", "vehicle", "events", "mooring", "divergence")
#: Statistics of each channel in a summary (``channels.NAME.STAT``).
CHANNEL_STATS = ("trim", "peak_abs_delta", "t_peak_s", "min", "max", "final")
#: A moored run's ``mooring`` fields.
MOORING_FIELDS = ("peak_mast_load_lb", "t_peak_s", "broke", "break_load_setting_lb", "coupled_at_end",
                  "break_time_s", "break_load_lb")


def check_metric_names(m: Metric) -> None:
    """Resolve a metric's names that do not depend on the vehicle before any run: a mode
    name against the names :mod:`hla_mj.analysis.modes` gives, an event against those
    :mod:`hla_mj.experiments.events` logs, a summary field against the summary's fields
    (a channel's statistic, a moored run's mooring field). ParameterError with the
    closest name."""
    where = f"outputs.{m.name}"
    if m.kind == "mode":
        from hla_mj.analysis.modes import _ORDER as ORDER
        from hla_mj.analysis.modes import NEUTRAL_NAMES, PAYLOAD_MODE_NAMES, VEHICLE_MODE_NAMES
        known = list(dict.fromkeys([*VEHICLE_MODE_NAMES, *ORDER, *PAYLOAD_MODE_NAMES, *NEUTRAL_NAMES.values()]))
        if m.mode not in known:
            raise ParameterError(f"{where}.mode: no mode {m.mode!r}{did_you_mean(m.mode, known)}; modes: {known}")
    if m.kind == "event_time" and m.event is not None:
        from hla_mj.experiments.events import ACTIONS, DETECTED
        known = [*ACTIONS, *DETECTED]
        if m.event not in known:
            raise ParameterError(f"{where}.event: no event {m.event!r}{did_you_mean(m.event, known)}; "
                                 f"events: {known}")
    if m.kind == "summary":
        parts = m.field.split(".")
        if parts[0] not in SUMMARY_FIELDS:
            raise ParameterError(f"{where}.field: a run summary has no {parts[0]!r}"
                                 f"{did_you_mean(parts[0], SUMMARY_FIELDS)}; fields: {list(SUMMARY_FIELDS)}")
        if parts[0] == "channels" and (len(parts) != 3 or parts[2] not in CHANNEL_STATS):
            stat = parts[2] if len(parts) > 2 else ""
            raise ParameterError(f"{where}.field: expected channels.CHANNEL.STAT with STAT one of "
                                 f"{list(CHANNEL_STATS)}, got {m.field!r}{did_you_mean(stat, CHANNEL_STATS)}")
        if parts[0] == "mooring" and (len(parts) != 2 or parts[1] not in MOORING_FIELDS):
            f = parts[1] if len(parts) > 1 else ""
            raise ParameterError(f"{where}.field: expected mooring.FIELD with FIELD one of {list(MOORING_FIELDS)}, "
                                 f"got {m.field!r}{did_you_mean(f, MOORING_FIELDS)}")


def _series(rec, trim_of, name: str, delta: bool) -> np.ndarray:
    x = np.asarray(rec[name], dtype=float)
    return x - trim_of(name) if delta else x


def metric_value(m: Metric, res, modes=None) -> float:
    """The value of metric ``m`` for a run result (an :class:`hla_mj.experiments.runner.Result`)
    or, for ``mode`` metrics, its :class:`hla_mj.analysis.modes.ModeSet`.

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
    if m.kind == "event_time" and m.event is not None:
        times = [e["t_s"] for e in res.summary.get("events", []) if e.get("event") == m.event]
        return float(min(times)) if times else math.nan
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
        if isinstance(cur, bool):         # a flag (the weak link broke): 1 or 0
            return float(cur)
        if not isinstance(cur, (int, float)):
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
    if m.kind == "rms":       # root mean square from time_s on (about the trim with delta)
        x = x[t >= m.time_s]
        x = x[np.isfinite(x)]
        return float(np.sqrt(np.mean(x * x))) if x.size else math.nan
    if m.kind == "value_at":
        if not len(t) or m.time_s < t[0] or m.time_s > t[-1]:
            return math.nan
        return float(np.interp(m.time_s, t, x))
    hit = np.flatnonzero(np.abs(x) > m.threshold)
    return float(t[hit[0]]) if hit.size else math.nan


