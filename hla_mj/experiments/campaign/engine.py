"""Running a campaign on Dask: an embedded LocalCluster or an existing scheduler."""
from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

from hla_mj.experiments.campaign.spec import Campaign, load_campaign
from hla_mj.experiments.campaign.store import RunStore
from hla_mj.experiments.campaign.summary import write_summary
from hla_mj.experiments.campaign.worker import STATUSES, execute_run

__all__ = ["run_campaign", "dask_client"]


# ---------------------------------------------------------------------------- running
def dask_client(workers: int | None, scheduler: str | None):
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
            client, own = dask_client(workers, scheduler)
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


