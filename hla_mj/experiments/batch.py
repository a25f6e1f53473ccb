"""Batches: an experiment file's ``[batch]`` grid over dotted paths expanded into cases,
one folder per case (plots, video), run on the campaign engine's Dask cluster.

A batch is the quick form of a campaign (:mod:`hla_mj.experiments.campaign`):
the same dotted paths (:func:`~hla_mj.experiments.campaign.set_dotted`), the
same cluster (:func:`~hla_mj.experiments.campaign.dask_session`: an embedded
LocalCluster of ``jobs`` processes, or an existing scheduler) and the same
one-simulation-a-process lock. For statistics, Monte Carlo draws, a table of
metrics and resuming, write a campaign file.
"""
from __future__ import annotations

import copy
import itertools
import json
import os
from pathlib import Path
from typing import Mapping, Sequence

from hla_mj.core.outputs import atomic_write_text, check_writable_dir, safe_child
from hla_mj.core.validation import ParameterError, check_structure
from hla_mj.experiments.campaign import SIM_LOCK, as_finished, dask_session, set_dotted
from hla_mj.experiments.campaign.spec import check_plan_size
from hla_mj.experiments.experiment import _check_keys, experiment_from_dict
from hla_mj.experiments.runner import run_experiment

__all__ = ["expand_batch", "run_batch", "folder_cases"]


# ---------------------------------------------------------------------------- batches
def folder_cases(folder: str | Path, batch_ends: bool = True) -> list[tuple[str, dict]]:
    """Every experiment file of ``folder`` as ``(name, table)``, sorted by file name.

    A file with a ``[batch]`` gives its cases as ``"<file stem>:<case name>"``; with
    ``batch_ends`` only its first and last (the ends of its grid), as the checks that
    run every example (kernel against reference, the time-step study) take them.
    """
    import tomllib
    cases: list[tuple[str, dict]] = []
    for path in sorted(Path(folder).glob("*.toml")):
        with open(path, "rb") as fh:
            d = tomllib.load(fh)
        if "batch" in d:
            runs = expand_batch(d, path.stem)
            cases += [(f"{path.stem}:{n}", dd) for n, dd in ((runs[0], runs[-1]) if batch_ends else runs)]
        else:
            cases.append((path.stem, d))
    return cases


def _fmt_val(v) -> str:
    s = f"{v:g}" if isinstance(v, float) else str(v)
    return "".join(c if c.isalnum() or c in "-.+" else "_" for c in s)


def expand_batch(d: Mapping, name_default: str = "experiment") -> list[tuple[str, dict]]:
    """The cases of an experiment table: ``[(name, table)]`` (one if it has no ``[batch]``).

    ``[batch] grid = {"dotted.path" = [values]}``: the Cartesian product of
    the value lists; ``dotted.path`` addresses a field of the file (list
    elements by index: ``gusts.0.peak_ft_s``). Case names are the
    experiment name followed by ``__key=value`` for each grid key.
    """
    if not isinstance(d, Mapping):
        raise ParameterError("experiment file: expected tables")
    check_structure(d, "")
    d = copy.deepcopy(dict(d))
    batch = d.pop("batch", None)
    if not isinstance(d.get("experiment", {}), Mapping):
        raise ParameterError("experiment: expected a table")
    name = d.get("experiment", {}).get("name", name_default)
    if batch is None:
        return [(name, d)]
    if not isinstance(batch, Mapping):
        raise ParameterError("batch: expected a table")
    _check_keys(batch, {"grid"}, "batch")
    grid = batch.get("grid", {})
    if not isinstance(grid, Mapping) or not grid:
        raise ParameterError("batch.grid: expected a table {\"dotted.path\" = [values]}")
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], list) or not grid[k]:
            raise ParameterError(f"batch.grid.{k}: expected a non-empty list of values")
    check_plan_size([(f"batch.grid.{k}", len(grid[k])) for k in keys], 1, "batch.grid")   # before expanding it
    cases = []
    for combo in itertools.product(*(grid[k] for k in keys)):
        c = copy.deepcopy(d)
        tag = "__".join(f"{k.split('.')[-1]}={_fmt_val(v)}" for k, v in zip(keys, combo))
        for k, v in zip(keys, combo):
            set_dotted(c, k, v, f"batch.grid.{k}")
        c.setdefault("experiment", {})["name"] = f"{name}__{tag}"
        cases.append((c["experiment"]["name"], c))
    return cases


def _run_case(args) -> dict:
    table, base_dir, out, video, overwrite = args
    with SIM_LOCK:
        try:
            exp = experiment_from_dict(table, base_dir=Path(base_dir))
            res = run_experiment(exp, out, video=video, progress=False, overwrite=overwrite)
            return {"name": exp.name, "out": str(out), "completed": res.completed,
                    "stop_reason": res.stop_reason, "wall_time_s": res.summary["wall_time_s"]}
        except Exception as e:
            return _error_status(table, out, e)


def _error_status(table: Mapping, out, e: BaseException) -> dict:
    Path(out).mkdir(parents=True, exist_ok=True)
    err = {"name": table.get("experiment", {}).get("name"), "out": str(out), "completed": False,
           "stop_reason": f"error: {type(e).__name__}: {e}"}
    if not (isinstance(e, ParameterError) and str(e).startswith("out: folder")):   # never over an earlier run
        atomic_write_text(Path(out) / "summary.json", json.dumps(err, indent=2))
    return err


def run_batch(cases: Sequence[tuple[str, Mapping, Path]], out: str | Path, *, jobs: int | None = None,
              video: bool | None = None, scheduler: str | None = None, client=None,
              overwrite: bool = False) -> list[dict]:
    """Run cases ``[(name, table, base_dir)]`` on Dask, one folder each.

    Parameters
    ----------
    cases : list of (name, table, base_dir)
    out : path
        Parent folder: ``out/<name>/`` per case, ``out/batch.json``.
    jobs : int, optional
        Worker processes of the embedded cluster (default: the cores, at most
        one a case).
    video : bool, optional
        Force each case's video on or off.
    scheduler, client : optional
        An existing Dask scheduler's address, or a client (see
        :func:`hla_mj.experiments.campaign.dask_session`).
    overwrite : bool
        Replace earlier runs in the case folders (else a case folder holding one fails).

    Returns
    -------
    list of dict
        One status per case, in the order given (name, folder, completed,
        stop reason), also written to ``out/batch.json``.
    """
    out = check_writable_dir(out, "out")
    names = [c[0] for c in cases]
    if len(set(names)) != len(names):
        raise ParameterError(f"batch: case names are not unique: {names}")
    args = [(dict(t), str(b), str(safe_child(out, n, f"batch case name {n!r}")), video, overwrite)
            for n, t, b in cases]
    jobs = max(1, min(len(args), jobs or os.cpu_count() or 1))
    status: list = [None] * len(args)
    with dask_session(jobs, scheduler, client) as c:
        for i, res, err in as_finished(c, _run_case, args, "batch"):
            status[i] = res if err is None else _error_status(args[i][0], args[i][2], err)
    atomic_write_text(out / "batch.json", json.dumps(status, indent=2))
    return status
