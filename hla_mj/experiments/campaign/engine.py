"""Running a campaign on Dask: an embedded LocalCluster or an existing scheduler."""
from __future__ import annotations

import math
import os
import re
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from hla_mj.experiments.campaign.spec import MAX_PLAN_RUNS, Campaign, check_plan_size, load_campaign
from hla_mj.experiments.campaign.store import RunStore
from hla_mj.experiments.campaign.summary import cost_means, write_summary
from hla_mj.experiments.campaign.worker import STATUSES, execute_runs

__all__ = ["run_campaign", "dask_session", "as_finished", "interleaved", "TaskClock", "batch_scheduling_s"]


# ---------------------------------------------------------------------------- Dask
#: Seconds to wait for a scheduler given by address before giving up (``connect_timeout``).
CONNECT_TIMEOUT_S = 10.0
#: Address every listener of the embedded cluster binds to (scheduler, workers, dashboard).
LOCALHOST = "127.0.0.1"
_ADDRESS_RE = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)(:(\d{1,5}))?(/.*)?$")


def check_scheduler_address(address: str, what: str = "--scheduler") -> str:
    """``protocol://host:port`` (``tcp://10.0.0.5:8786``), else ParameterError; a bare
    ``host:port`` is taken as ``tcp://host:port``."""
    from hla_mj.core.validation import ParameterError
    a = str(address).strip()
    if "://" not in a and re.match(r"^[A-Za-z0-9_.-]+:\d{1,5}$", a):
        a = f"tcp://{a}"
    m = _ADDRESS_RE.match(a)
    if not m or (m.group(4) is not None and not 0 < int(m.group(4)) < 65536):
        raise ParameterError(f"{what}: {address!r} is not a scheduler address; expected tcp://HOST:PORT "
                             f"(e.g. tcp://127.0.0.1:8786)")
    return a


@contextmanager
def dask_session(workers: int | None = None, scheduler: str | None = None, client=None, *,
                 connect_timeout: float = CONNECT_TIMEOUT_S, host: str = LOCALHOST,
                 announce: Callable[[str], None] | None = None):
    """A Dask client for a set of runs, closed on exit if made here.

    ``client`` is used as it is; else a client of the scheduler at
    ``scheduler`` (``tcp://host:port``), waiting at most ``connect_timeout`` s for it
    (then :class:`~hla_mj.core.validation.ResourceError`); else a new embedded
    ``LocalCluster`` of ``workers`` processes (default: the cores), one thread each
    (MuJoCo's callback is process-global), every listener (scheduler, workers,
    dashboard) bound to ``host`` (localhost unless asked), the dashboard on a free
    port; ``announce`` is called with the dashboard's address.
    """
    if client is not None:
        yield client
        return
    import logging

    from distributed import Client, LocalCluster

    from hla_mj.core.validation import ResourceError
    if scheduler:
        addr = check_scheduler_address(scheduler)
        try:
            c = Client(addr, timeout=f"{float(connect_timeout)}s")
        except (OSError, TimeoutError) as e:
            raise ResourceError(f"--scheduler: no Dask scheduler answered at {addr} within "
                                f"{float(connect_timeout):g} s ({type(e).__name__}); start one "
                                f"(dask scheduler) or leave --scheduler out for an embedded cluster") from None
        with c:
            yield c
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host=host,
                      dashboard_address=f"{host}:0", worker_dashboard_address=f"{host}:0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        if announce is not None and cluster.dashboard_link:
            announce(cluster.dashboard_link)
        yield c


class TaskClock:
    """Each task's round trip in :func:`as_finished`, on the client's clock (durations
    only: a cluster may be on other machines, no other process's clock is read): from
    its submission to its completion (a done callback; the yield's time if that has not
    run yet). The result's transfer after it (``Future.result()``) is not in it: a worker
    busy in the compiled loop of its next batch answers at the loop's end, a wait of the
    client that costs the campaign nothing while the worker works."""

    def __init__(self):
        self._lock = threading.Lock()
        self._submitted: dict[int, float] = {}
        self._done: dict[int, float] = {}

    def submitted(self, i: int, t: float | None = None) -> None:
        self._submitted[i] = time.perf_counter() if t is None else t

    def finished(self, i: int, t: float | None = None) -> None:
        """Task ``i`` completed (now, or at ``t``); the first call counts."""
        t = time.perf_counter() if t is None else t
        with self._lock:
            self._done.setdefault(i, t)

    def round_trip_s(self, i: int) -> float:
        """Task ``i``'s submission to completion (s; NaN until it completed)."""
        with self._lock:
            return self._done.get(i, math.nan) - self._submitted.get(i, math.nan)


def batch_scheduling_s(task_s: float, idle_s: float | None, round_trip_s: float) -> float:
    """The engine's scheduling cost of a batch (s): the worker's idle time before it since
    its previous batch of the campaign ended (result hand-off, the wait for the scheduler
    to send the next batch; the wait of a batch behind others for a busy worker is not
    in it: the worker was busy); for a worker's first batch, which has no previous one,
    the client's round trip less the batch's wall time in the worker (dispatch, the
    completion's notice; clipped at 0). That notice can wait up to one run's loop when
    the worker has already started its next batch (the compiled loop holds the GIL):
    a bias of the first batch alone, a worker's later batches timed by the worker."""
    if idle_s is not None:
        return float(idle_s)
    return max(0.0, round_trip_s - task_s)


def as_finished(client, fn: Callable, tasks: Sequence, name: str = "task", *,
                clock: TaskClock | None = None) -> Iterator[tuple[int, Any, BaseException | None]]:
    """Run ``fn(task)`` for every task on the cluster; yield ``(index, result, None)``, or
    ``(index, None, error)`` for a task that raised (or whose worker died more often
    than the scheduler allows: Dask reschedules a dead worker's tasks), in the order
    they finish. Leaving early (an interrupt) cancels the tasks not yet finished.
    ``clock`` is given each task's submission and completion (:class:`TaskClock`) before
    the task is yielded.
    """
    from distributed import as_completed
    token = os.urandom(4).hex()     # this call's task keys (a scheduler may remember older ones)
    futures = []
    for i, t in enumerate(tasks):
        futures.append(client.submit(fn, t, key=f"{name}-{token}-{i}", pure=False))
        if clock is not None:
            clock.submitted(i)
            futures[-1].add_done_callback(lambda _f, i=i: clock.finished(i))
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for f in as_completed(futures):
            i = index[f.key]
            if clock is not None:
                clock.finished(i)        # the done callback's earlier time if it ran (it usually has)
            try:
                res, err = f.result(), None
            except Exception as e:
                res, err = None, e
            f.release()
            yield i, res, err
    finally:
        for f in futures:
            if not f.done():
                f.cancel()


#: A batch (one Dask task, its runs back to back in one worker): at most this many runs ...
BATCH_RUNS = 8
#: ... and this many simulated seconds (so that rows still reach runs.parquet every few
#: seconds of wall time: a long run is a batch of its own) ...
BATCH_SIM_S = 600.0
#: ... and at most 1/BATCH_SPREAD of a worker's share of the runs (the tail stays balanced).
BATCH_SPREAD = 4


def batches(tasks: Sequence[dict], workers: int) -> list[list[int]]:
    """The tasks' indices grouped into batches, in order (see :data:`BATCH_RUNS`)."""
    cap = max(1, min(BATCH_RUNS, math.ceil(len(tasks) / (BATCH_SPREAD * max(int(workers), 1)))))
    out: list[list[int]] = []
    sim = 0.0
    for i, t in enumerate(tasks):
        d = t["case"].get("experiment", {}).get("duration_s", BATCH_SIM_S)
        d = float(d) if isinstance(d, (int, float)) and not isinstance(d, bool) else BATCH_SIM_S
        if not out or len(out[-1]) >= cap or sim + d > BATCH_SIM_S:
            out.append([])
            sim = 0.0
        out[-1].append(i)
        sim += d
    return out


def _workers_of(client) -> int:
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # noqa: BLE001  (a scheduler that does not say: one)
        return 1


def interleaved(runs: Sequence) -> list:
    """Runs in the order they are started: sample by sample, every sweep point of a sample
    before the next sample, so that a part of a campaign (``max_runs``, an interrupt) has
    as many samples at each point."""
    return sorted(runs, key=lambda r: (r.sample, r.point))


def run_campaign(campaign: Campaign | str | Path, out: str | Path, *, workers: int | None = None,
                 scheduler: str | None = None, client=None, max_runs: int | None = None,
                 restart: bool = False, retry_failed: bool = False, histories: bool | None = None,
                 progress: bool | None = None, summary: bool = True,
                 connect_timeout: float = CONNECT_TIMEOUT_S, host: str = LOCALHOST,
                 announce: Callable[[str], None] | None = None) -> dict:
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
    connect_timeout : float
        Seconds to wait for ``scheduler`` (default 10).
    host : str
        Address the embedded cluster's listeners bind to (default localhost).
    announce : callable, optional
        Called with the embedded cluster's dashboard address.

    Faults: the options, the plan (size, memory, every name the metrics use) and the
    folder are checked before any run (ParameterError); SIGTERM stops the campaign as
    Ctrl-C does (KeyboardInterrupt, after the finished rows are written); a corrupt
    ``runs.parquet`` is rebuilt from the part files, or refused; a write that fails
    during the work (a full disk) raises :class:`~hla_mj.core.validation.ResourceError`
    after removing the partial files, the rows written before it kept.

    Returns
    -------
    dict
        ``runs`` (planned), ``ran`` (now), ``skipped`` (finished before),
        ``failed`` and ``diverged`` (of those run now), ``remaining`` (not
        yet run), ``out``, ``wall_s``, ``cost_per_run_s`` (each of runs.parquet's cost
        columns, ``wall_s`` and ``cost_<name>_s``, averaged over the runs run now, s).

    Notes
    -----
    The embedded cluster starts worker processes by ``spawn``: a script that
    calls this at its top level needs the ``if __name__ == "__main__":`` guard.
    """
    from hla_mj.core.interrupts import sigterm_as_interrupt
    t0 = time.perf_counter()
    _check_options(workers, max_runs, scheduler, connect_timeout)
    camp = load_campaign(campaign) if isinstance(campaign, (str, Path)) else campaign
    check_plan_size([(p, len(v)) for p, v in camp.sweep], camp.samples, "campaign")
    keep = camp.histories if histories is None else bool(histories)
    restore_term = sigterm_as_interrupt()
    try:
        store = RunStore(out, camp, restart=restart)
        return _run(camp, store, t0, keep, workers, scheduler, client, max_runs, retry_failed, progress,
                    summary, connect_timeout, host, announce)
    except OSError as e:         # a full disk, a folder made read-only during the work
        from hla_mj.core.outputs import DISK_ERRNOS, remove_partial
        from hla_mj.core.validation import ResourceError
        if e.errno not in DISK_ERRNOS:
            raise
        remove_partial(out, "parts", "runs")
        what = f"{e.strerror or e}" + (f": {e.filename}" if getattr(e, "filename", None) else "")
        raise ResourceError(f"out: cannot write the campaign's results in {out} ({what}); the rows "
                            f"written before are kept, the same command resumes") from None
    finally:
        restore_term()


def _check_options(workers, max_runs, scheduler, connect_timeout) -> None:
    from hla_mj.core.validation import ParameterError
    cores = os.cpu_count() or 1
    for name, v, hi in (("--workers", workers, max(8, 4 * cores)), ("--max-runs", max_runs, MAX_PLAN_RUNS)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= hi):
            raise ParameterError(f"{name}: expected an integer in [1, {hi}], got {v!r}")
    if scheduler is not None:
        check_scheduler_address(scheduler)
    if isinstance(connect_timeout, bool) or not isinstance(connect_timeout, (int, float)) or \
            not 0.1 <= connect_timeout <= 600.0:
        raise ParameterError(f"--connect-timeout: expected a number of seconds in [0.1, 600], got {connect_timeout!r}")


def _run(camp, store, t0, keep, workers, scheduler, client, max_runs, retry_failed, progress, summary,
         connect_timeout, host, announce) -> dict:
    from hla_mj.core.interrupts import signals_deferred
    from hla_mj.core.progress import progress_bar
    plan = camp.plan()
    done = store.finished(retry_failed) & {r.run_id for r in plan}
    todo = interleaved([r for r in plan if r.run_id not in done])
    if max_runs is not None:
        todo = todo[:int(max_runs)]
    counts = {s: 0 for s in STATUSES}
    if todo:
        metrics = list(camp.metrics)
        session = os.urandom(8).hex()       # a worker's batches of this call (its idle time between them)
        tasks = [{"run_id": r.run_id, "point": r.point, "sample": r.sample, "case": camp.case(r),
                  "base_dir": str(camp.base_dir), "metrics": metrics, "simulate": camp.simulates,
                  "histories": keep, "session": session} for r in todo]
        for w in store.warnings:            # said before the runs, not only in the result
            if announce is not None:
                announce(f"warning: {w}")
        bar = progress_bar(len(todo), camp.name, progress, unit="run")
        try:
            with dask_session(workers, scheduler, client, connect_timeout=connect_timeout, host=host,
                              announce=announce) as c:
                groups = batches(tasks, _workers_of(c))
                clock = TaskClock()
                for b, got, err in as_finished(c, execute_runs, [[tasks[i] for i in g] for g in groups],
                                               f"{camp.name}-runs", clock=clock):
                    tw = time.perf_counter()
                    n = len(groups[b])
                    sched = math.nan if err is not None else \
                        batch_scheduling_s(got["task_s"], got["idle_s"], clock.round_trip_s(b)) / n
                    rows = []
                    for j, i in enumerate(groups[b]):
                        r = todo[i]
                        if err is None:
                            row, hist = got["runs"][j]["row"], got["runs"][j]["history"]
                        else:   # the task itself failed (e.g. its worker died too often)
                            row = {"run_id": r.run_id, "point": r.point, "sample": r.sample, "status": "failed",
                                   "reason": f"{type(err).__name__}: {err}", "notes": "", "wall_s": math.nan,
                                   "sim_s": math.nan, "cpu_s": math.nan, "worker": ""}
                            hist = None
                        row.update(r.inputs)
                        row["cost_scheduling_s"] = sched
                        store.add(row, hist)
                        rows.append(row)
                        counts[row["status"]] += 1
                        bar.update(1)
                    bar.set_postfix(ok=counts["ok"], diverged=counts["diverged"], failed=counts["failed"],
                                    refresh=False)
                    store.maybe_flush()
                    store.amend([row["run_id"] for row in rows], cost_writing_s=(time.perf_counter() - tw) / n)
        finally:
            bar.close()
            with signals_deferred():     # a second Ctrl-C / SIGTERM waits for the rows
                store.flush(compact=True)
    elif not store.runs_path.exists():
        store.flush(compact=True)
    if summary:
        write_summary(store.out, camp)
    n_done = len(store.finished() & {r.run_id for r in plan})
    costs = {}
    ran = [store.rows[r.run_id] for r in todo if r.run_id in store.rows]
    if ran:                             # the rows of this call, as written (costs amended)
        import pandas as pd
        costs = cost_means(pd.DataFrame(ran))
    return {"runs": len(plan), "ran": len(todo), "skipped": len(done), "failed": counts["failed"],
            "diverged": counts["diverged"], "remaining": len(plan) - n_done, "out": str(store.out),
            "wall_s": round(time.perf_counter() - t0, 3),
            "cost_per_run_s": {k: round(v, 6) for k, v in costs.items()}, "warnings": list(store.warnings)}


