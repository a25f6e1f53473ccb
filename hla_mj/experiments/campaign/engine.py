"""Running a campaign on Dask: an embedded LocalCluster or an existing scheduler."""
from __future__ import annotations

import math
import os
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from hla_mj.experiments.campaign.spec import Campaign, load_campaign
from hla_mj.experiments.campaign.store import RunStore
from hla_mj.experiments.campaign.summary import write_summary
from hla_mj.experiments.campaign.worker import STATUSES, execute_run

__all__ = ["run_campaign", "dask_session", "as_finished", "interleaved"]


# ---------------------------------------------------------------------------- Dask
@contextmanager
def dask_session(workers: int | None = None, scheduler: str | None = None, client=None):
    """A Dask client for a set of runs, closed on exit if made here.

    ``client`` is used as it is; else a client of the scheduler at
    ``scheduler`` (``tcp://host:port``); else a new embedded ``LocalCluster``
    of ``workers`` processes (default: the cores), one thread each (MuJoCo's
    callback is process-global), without a dashboard on a fixed port.
    """
    if client is not None:
        yield client
        return
    import logging

    from distributed import Client, LocalCluster
    if scheduler:
        with Client(scheduler) as c:
            yield c
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        yield c


def as_finished(client, fn: Callable, tasks: Sequence, name: str = "task") -> Iterator[tuple[int, Any, BaseException | None]]:
    """Run ``fn(task)`` for every task on the cluster; yield ``(index, result, None)``, or
    ``(index, None, error)`` for a task that raised (or whose worker died more often
    than the scheduler allows: Dask reschedules a dead worker's tasks), in the order
    they finish. Leaving early (an interrupt) cancels the tasks not yet finished.
    """
    from distributed import as_completed
    token = os.urandom(4).hex()     # this call's task keys (a scheduler may remember older ones)
    futures = [client.submit(fn, t, key=f"{name}-{token}-{i}", pure=False) for i, t in enumerate(tasks)]
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for f in as_completed(futures):
            try:
                res, err = f.result(), None
            except Exception as e:
                res, err = None, e
            f.release()
            yield index[f.key], res, err
    finally:
        for f in futures:
            if not f.done():
                f.cancel()


def interleaved(runs: Sequence) -> list:
    """Runs in the order they are started: sample by sample, every sweep point of a sample
    before the next sample, so that a part of a campaign (``max_runs``, an interrupt) has
    as many samples at each point."""
    return sorted(runs, key=lambda r: (r.sample, r.point))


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
        Run at most this many of the unfinished runs now (in the order of
        :func:`interleaved`).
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

    Notes
    -----
    The embedded cluster starts worker processes by ``spawn``: a script that
    calls this at its top level needs the ``if __name__ == "__main__":`` guard.
    """
    from hla_mj.core.progress import progress_bar
    t0 = time.perf_counter()
    camp = load_campaign(campaign) if isinstance(campaign, (str, Path)) else campaign
    keep = camp.histories if histories is None else bool(histories)
    store = RunStore(out, camp, restart=restart)
    plan = camp.plan()
    done = store.finished(retry_failed) & {r.run_id for r in plan}
    todo = interleaved([r for r in plan if r.run_id not in done])
    if max_runs is not None:
        todo = todo[:max(0, int(max_runs))]
    counts = {s: 0 for s in STATUSES}
    if todo:
        metrics = list(camp.metrics)
        tasks = [{"run_id": r.run_id, "point": r.point, "sample": r.sample, "case": camp.case(r),
                  "base_dir": str(camp.base_dir), "metrics": metrics, "simulate": camp.simulates,
                  "histories": keep} for r in todo]
        bar = progress_bar(len(todo), camp.name, progress, unit="run")
        try:
            with dask_session(workers, scheduler, client) as c:
                for i, got, err in as_finished(c, execute_run, tasks, f"{camp.name}-run"):
                    r = todo[i]
                    if err is None:
                        row, hist = got["row"], got["history"]
                    else:   # the task itself failed (e.g. its worker died too often)
                        row = {"run_id": r.run_id, "point": r.point, "sample": r.sample, "status": "failed",
                               "reason": f"{type(err).__name__}: {err}", "notes": "", "wall_s": math.nan,
                               "sim_s": math.nan, "cpu_s": math.nan, "worker": ""}
                        hist = None
                    row.update(r.inputs)
                    store.add(row, hist)
                    counts[row["status"]] += 1
                    bar.update(1)
                    bar.set_postfix(ok=counts["ok"], diverged=counts["diverged"], failed=counts["failed"],
                                    refresh=False)
                    store.maybe_flush()
        finally:
            bar.close()
            store.flush(compact=True)
    elif not store.runs_path.exists():
        store.flush(compact=True)
    if summary:
        write_summary(store.out, camp)
    n_done = len(store.finished() & {r.run_id for r in plan})
    return {"runs": len(plan), "ran": len(todo), "skipped": len(done), "failed": counts["failed"],
            "diverged": counts["diverged"], "remaining": len(plan) - n_done, "out": str(store.out),
            "wall_s": round(time.perf_counter() - t0, 3)}


