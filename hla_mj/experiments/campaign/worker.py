"""One campaign run in a Dask worker: build, trim, simulate, evaluate the metrics.

A worker builds each vehicle model once and reuses it for its later runs of the same
vehicle file, overrides and configuration (``run_experiment(..., reuse_model=True)``:
cached by the file's content hash, reset to its initial state, trims reused), so a
run's cost is its stepping; the row reports the build, trim, set-up and loop costs, and
the batch reports its own wall time and its worker's idle time before it (the client
makes the scheduling cost of them).

MuJoCo's force callback is process-global: :data:`SIM_LOCK` lets one
simulation run at a time in a process, whatever the worker's thread count.
"""
from __future__ import annotations

import math
import os
import socket
import threading
import time
from pathlib import Path
from typing import Mapping

from hla_mj.experiments.campaign.metrics import META_COLUMNS, Metric, metric_value

__all__ = ["execute_run", "execute_runs", "SIM_LOCK", "STATUSES", "COSTS", "RUN_COSTS", "ENGINE_COSTS"]

STATUSES = ("ok", "diverged", "failed")
#: Per-run costs in a run's row (``cost_<name>_s``): see :data:`RUN_COSTS` and :data:`ENGINE_COSTS`.
COSTS = tuple(c[5:-2] for c in META_COLUMNS if c.startswith("cost_"))
#: The engine's costs around the runs (:func:`~hla_mj.experiments.campaign.engine.batch_scheduling_s`):
#: ``scheduling`` (a worker's idle time before a batch since its previous one; for its
#: first, the client's round trip less the batch's wall time in the worker; the wait
#: behind other batches for a busy worker not in it) and ``writing`` (the client's
#: writing of the batch's results: rows, history files, part files, ``runs.parquet``),
#: each a batch's cost in equal shares to its runs.
ENGINE_COSTS = ("scheduling", "writing")
#: The costs a run measures itself (from its ``summary["cost_s"]``): the model build (near
#: zero when the worker reuses its model), the trim (zero when reused), the set-up of wind,
#: schedules and recorder, and the loop (stepping, control, recording) with its split
#: stepping / recording.
RUN_COSTS = tuple(k for k in COSTS if k not in ENGINE_COSTS)
#: What each ``cost_<name>_s`` column holds (also in ``runs.parquet``'s schema metadata, ``costs``).
COST_TEXT = {
    "build": "the vehicle model's build (near zero when the worker reuses its model)",
    "trim": "the trim (zero when the worker reuses its trims)",
    "setup": "the set-up of wind, schedules and recorder",
    "loop": "the run loop: stepping, control and recording",
    "stepping": "the loop less its recording",
    "recording": "the recording of the samples (evaluations, channels, rows)",
    "scheduling": "the engine's overhead before the run's batch (Dask task): its worker's idle time since "
                  "the worker's previous batch ended (for its first batch: the client's round trip less the "
                  "batch's wall time in the worker); the wait behind other batches for a busy worker not "
                  "counted; in equal shares to the batch's runs",
    "writing": "the client's writing of the batch's results once received (rows, history files, part "
               "files, runs.parquet), in equal shares to the batch's runs",
}
SIM_LOCK = threading.Lock()  #: one MuJoCo simulation at a time per process


# ---------------------------------------------------------------------------- one run (worker)
def _modes_of(exp):
    """Trim the run's vehicle at its trim condition, linearize, name the modes."""
    from hla_mj.analysis.linearize import linearize
    from hla_mj.analysis.modes import modes
    from hla_mj.analysis.trim import trim
    from hla_mj.experiments.runner import _vehicle_of
    from hla_mj.simulation.airship import Airship
    ship = Airship(_vehicle_of(exp), exp.config)
    try:
        return modes(linearize(trim(ship, exp.trim, free_controls=exp.trim_free_controls,
                                    held_controls=exp.trim_held_controls), ship))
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
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    t0, c0 = time.perf_counter(), time.process_time()
    metrics: list[Metric] = list(task["metrics"])
    row = {"run_id": task["run_id"], "point": task["point"], "sample": task["sample"],
           "status": "failed", "reason": "", "notes": "", "sim_s": math.nan,
           "worker": _worker_name(), **{m.name: math.nan for m in metrics},
           **{f"cost_{k}_s": math.nan for k in COSTS}}
    history = None
    with SIM_LOCK:
        try:
            exp = experiment_from_dict(task["case"], base_dir=Path(task["base_dir"]))
            res, status, reason = None, "ok", ""
            if task["simulate"]:
                res = run_experiment(exp, video=False, progress=False, reuse_model=True)
                row["sim_s"] = float(res.summary["wall_time_s"])
                cost = res.summary.get("cost_s", {})
                for k in RUN_COSTS:
                    row[f"cost_{k}_s"] = float(cost.get(k, math.nan))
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
    row["cpu_s"] = time.process_time() - c0      # below wall_s: the core was shared
    return {"row": row, "history": history}


def execute_runs(tasks) -> dict:
    """Several runs back to back in one Dask task (a batch: one scheduling round trip and one
    result transfer for all of them; the worker's model reused across them).

    Returns ``runs``, the results of :func:`execute_run` in order; ``task_s``, the batch's
    wall time in this worker; ``idle_s``, this worker's idle time before the batch since
    its previous batch of the same campaign session (the tasks' ``session``) ended, None
    for its first; and ``worker``, this process. Both times are durations on this
    process's clock (the client subtracts ``task_s`` from its own round trip of a
    worker's first batch: no clock is compared across processes)."""
    session = tasks[0].get("session") if tasks else None
    t0 = time.perf_counter()
    idle = _idle_before(session, t0)
    runs = [execute_run(t) for t in tasks]
    t1 = time.perf_counter()
    _batch_ended(session, t1)
    return {"runs": runs, "task_s": t1 - t0, "idle_s": idle, "worker": _worker_name()}


_LAST_END: dict = {}            #: session -> when this process's last batch of it ended (its clock)
_LAST_LOCK = threading.Lock()
_SESSIONS_KEPT = 16


def _idle_before(session, t: float) -> float | None:
    """The idle time of this worker before a batch starting at ``t`` since its previous
    batch of ``session`` ended (0 if they overlapped: several threads), None for its first."""
    with _LAST_LOCK:
        last = _LAST_END.get(session) if session is not None else None
    return None if last is None else max(0.0, t - last)


def _batch_ended(session, t: float) -> None:
    if session is None:
        return
    with _LAST_LOCK:
        _LAST_END[session] = max(t, _LAST_END.get(session, t))
        while len(_LAST_END) > _SESSIONS_KEPT:        # the oldest campaigns of a long-lived worker
            _LAST_END.pop(next(iter(_LAST_END)))


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _recording_bytes(rec) -> bytes:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = rec.save(Path(d) / "h.parquet")
        return p.read_bytes()


