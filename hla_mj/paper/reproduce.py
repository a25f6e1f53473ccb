"""``hla-mj reproduce``: everything the paper publishes, recomputed in one run.

:func:`reproduce` runs, on the built-in example vehicle (or a given vehicle
file), every table and figure of "Heavy-Lift Airship Dynamics" that the
package reproduces and writes, into one folder:

* ``report.md``: the report, paper and model side by side, each target of
  the earlier issues marked within or outside its tolerance;
* ``report.json``: every number of the report, machine-readable (keys name
  their units; ``null`` where a value could not be computed);
* the figures beside it (``fig2.png``, ``fig4.png``, ``fig5.png``,
  ``fig6.png``, ``fig7_unloaded.png``, ``fig7_slung.png``, ``fig8.png``,
  ``video_still.png``) and ``fig8_runs/`` (the two Fig. 8 experiments'
  result folders, the video of the gust run among them).

Nothing is copied from an earlier run: each number is computed by the
package's own functions in the run (:func:`hla_mj.analysis.info.vehicle_info`,
:func:`hla_mj.analysis.performance.power_curve`, :func:`hla_mj.paper.table2.compare_table2`,
:func:`hla_mj.analysis.sweep.speed_sweep`, :func:`hla_mj.paper.fig7.fig7_comparison`,
:func:`hla_mj.paper.fig8.reproduce_fig8`, ...); the paper's values come from
:func:`hla_mj.paper.published` and are used only for the comparison.

The parts are independent and run in parallel processes (one per core by
default; each process builds its own MuJoCo models, so MuJoCo's global
control callback is never shared). A progress bar is drawn on a terminal.
``quick=True`` makes everything coarser (fewer speeds, 10-12 s runs
instead of 60 s, a tiny video) for smoke tests.

Command line::

    hla-mj reproduce --out report            # about 35 s on 2 cores
    hla-mj reproduce --out /tmp/r --quick    # about 7 s
"""
from __future__ import annotations

import concurrent.futures as cf
import datetime as _dt
import hashlib
import json
import multiprocessing as mp
import os
import platform
import time
from pathlib import Path

import numpy as np

from hla_mj.paper.calibration import calibrated_parameters
from hla_mj.paper.formatting import _clean
from hla_mj.paper.report import NOT_MODELLED, _headline, _markdown
from hla_mj.paper.stages import STAGES, _run_stage, _settings, _vehicle

__all__ = ["reproduce"]














































# ============================================================================ progress
class _Bar:
    """The stages' progress bar (tqdm, :func:`hla_mj.core.progress.progress_bar`): parts done,
    elapsed time and ETA, what runs; silent off a terminal."""

    def __init__(self, n: int, enabled: bool | None):
        from hla_mj.core.progress import progress_bar
        self.bar = progress_bar(n, "reproduce", enabled, unit="part")
        self.n, self.done = n, 0

    def draw(self, running: list[str]) -> None:
        self.bar.n = self.done
        self.bar.set_postfix_str(", ".join(running)[:50])      # refreshes

    def close(self) -> None:
        self.draw(["done"])
        self.bar.close()


# ============================================================================ the pool
#: Thread pools of the libraries the stages use, sized to the pool's share of the cores.
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _pool_context(n_jobs: int):
    """The stage pool's start method: a forkserver that has imported and warmed up
    (:mod:`hla_mj.paper._preload`) once what every stage uses, so that the workers forked
    from it start warm (spawned workers pay about 2 s of imports each, on the same cores),
    with the BLAS and OpenMP threads limited to the worker's share of the cores (two workers
    on two cores each running two BLAS threads lose a third of their time to each other;
    llvmpipe, the video's software GL, keeps its threads: the video's stage ends last, alone).
    ``spawn`` where there is no forkserver. The variables are set for the forkserver only
    (the caller's own environment is restored) and never over the caller's own values. The
    forkserver is Python's one per process: it stays for the caller's later runs.
    """
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    from multiprocessing import forkserver
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["hla_mj.paper._preload"])
    share = str(max(1, (os.cpu_count() or 1) // n_jobs))
    added = [k for k in _THREAD_VARS if k not in os.environ]
    try:
        for k in added:
            os.environ[k] = share
        forkserver.ensure_running()     # started now, with these variables (once per process)
    finally:
        for k in added:
            os.environ.pop(k, None)
    return ctx


# ============================================================================ main entry
def reproduce(out_dir: str | Path, quick: bool = False, show_progress: bool | None = None, *,
              vehicle_path: str | Path | None = None, jobs: int | None = None) -> Path:
    """Run everything the paper publishes and write ``out_dir/report.md`` (and ``report.json``).

    Parameters
    ----------
    out_dir : path
        Folder for the report, its figures and the Fig. 8 runs (created; the
        files of an earlier run there are overwritten).
    quick : bool
        Coarser everything (fewer speeds, 10-12 s runs, a tiny video), for
        smoke tests.
    show_progress : bool, optional
        Progress bar on stderr (default: only on a terminal).
    vehicle_path : path, optional
        Vehicle file (default: the built-in BQR, the paper's vehicle).
    jobs : int, optional
        Parallel processes (default: one per core, at most one per part);
        1 runs every part in this process.

    Returns
    -------
    Path
        ``out_dir/report.md``.
    """
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    st = _settings(quick)
    vpath = None if vehicle_path is None else str(Path(vehicle_path).resolve())
    t0 = time.perf_counter()
    started = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    keys = [k for k, _, _ in STAGES]
    labels = {k: lab for k, lab, _ in STAGES}
    results, times, errors = {}, {}, {}
    bar = _Bar(len(keys), show_progress)
    n_jobs = max(1, min(len(keys), jobs or os.cpu_count() or 1))
    if n_jobs == 1:
        for k in keys:
            bar.draw([f"running: {labels[k]}"])
            _, r, dt, err = _run_stage((k, str(out), vpath, st))
            results[k], times[k] = r, dt
            if err:
                errors[k] = err
            bar.done += 1
    else:
        with cf.ProcessPoolExecutor(max_workers=n_jobs, mp_context=_pool_context(n_jobs)) as ex:
            futs = {ex.submit(_run_stage, (k, str(out), vpath, st)): k for k in keys}
            pending = set(futs)
            last = "started"
            while pending:
                bar.draw([f"last finished: {last}"])
                done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                for f in done:
                    k, r, dt, err = f.result()
                    results[k], times[k] = r, dt
                    if err:
                        errors[k] = err
                    bar.done += 1
                    last = labels[k] + (" (FAILED)" if err else "")
    bar.close()
    cal_rows, cal_src = calibrated_parameters(_vehicle(vpath))
    wall = time.perf_counter() - t0
    vp = Path(vpath) if vpath else None
    if vp is None:
        from hla_mj.vehicle.definition import default_vehicle_path
        vp = default_vehicle_path()
    import mujoco

    from hla_mj import __version__
    meta = {"command": "hla-mj reproduce --out " + str(out_dir) + (" --quick" if quick else ""),
            "quick": quick, "started": started, "wall_time_s": wall, "jobs": n_jobs,
            "cpu_count": os.cpu_count(), "stage_wall_time_s": times, "settings": st,
            "vehicle": {"path": str(vp), "sha256_16": hashlib.sha256(vp.read_bytes()).hexdigest()[:16]},
            "versions": {"hla_mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
                         "python": platform.python_version()},
            "errors": errors}
    report = {"meta": meta, **{k: results.get(k, {}) for k in keys},
              "calibrated_parameters": {"source": cal_src, "rows": cal_rows},
              "not_modelled": [{"effect": a, "paper": b, "model": c} for a, b, c in NOT_MODELLED]}
    report["headline"] = _headline(report)
    report = _clean(report)
    (out / "report.json").write_text(json.dumps(report, indent=1, allow_nan=False))
    path = out / "report.md"
    path.write_text(_markdown(report))
    return path






























