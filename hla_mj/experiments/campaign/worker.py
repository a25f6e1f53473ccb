"""One campaign run in a Dask worker: build, trim, simulate, evaluate the metrics.

A worker builds each vehicle model once and reuses it for its later runs of the same
vehicle file, overrides and configuration (``run_experiment(..., reuse_model=True)``:
cached by the file's content hash, reset to its initial state, trims reused), so a
run's cost is its stepping; the row reports the build, trim, set-up and loop costs.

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

__all__ = ["execute_run", "execute_runs", "SIM_LOCK", "STATUSES"]

STATUSES = ("ok", "diverged", "failed")
#: Per-run costs in a run's row (``cost_<name>_s``, from the run's ``summary["cost_s"]``): the
#: model build (near zero when the worker reuses its model), the trim (zero when reused),
#: the set-up of wind, schedules and recorder, and the loop (stepping, control, recording).
COSTS = tuple(c[5:-2] for c in META_COLUMNS if c.startswith("cost_"))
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
           "worker": f"{socket.gethostname()}:{os.getpid()}", **{m.name: math.nan for m in metrics},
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
                for k in COSTS:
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


def execute_runs(tasks) -> list[dict]:
    """Several runs back to back in one Dask task (a batch: one scheduling round trip and one
    result transfer for all of them; the worker's model reused across them): the results
    of :func:`execute_run`, in order."""
    return [execute_run(t) for t in tasks]


def _recording_bytes(rec) -> bytes:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = rec.save(Path(d) / "h.parquet")
        return p.read_bytes()


