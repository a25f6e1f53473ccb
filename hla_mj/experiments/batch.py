"""Batches: an experiment file's ``[batch]`` grid over dotted paths expanded into cases,
run in local processes, one folder per case.
"""
from __future__ import annotations

import copy
import itertools
import json
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from hla_mj.core.validation import ParameterError
from hla_mj.experiments.experiment import _check_keys, experiment_from_dict
from hla_mj.experiments.runner import run_experiment

__all__ = ["expand_batch", "run_batch"]


# ---------------------------------------------------------------------------- batches
def _set_path(d: dict, dotted: str, value, path: str) -> None:
    parts = dotted.split(".")
    cur: Any = d
    for i, p in enumerate(parts[:-1]):
        if isinstance(cur, list):
            try:
                cur = cur[int(p)]
            except (ValueError, IndexError):
                raise ParameterError(f"{path}: {dotted!r}: no element {p!r}") from None
        else:
            if p not in cur:
                cur[p] = {}
            cur = cur[p]
    last = parts[-1]
    if isinstance(cur, list):
        try:
            cur[int(last)] = value
        except (ValueError, IndexError):
            raise ParameterError(f"{path}: {dotted!r}: no element {last!r}") from None
    else:
        cur[last] = value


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
    d = copy.deepcopy(dict(d))
    batch = d.pop("batch", None)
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
    cases = []
    for combo in itertools.product(*(grid[k] for k in keys)):
        c = copy.deepcopy(d)
        tag = "__".join(f"{k.split('.')[-1]}={_fmt_val(v)}" for k, v in zip(keys, combo))
        for k, v in zip(keys, combo):
            _set_path(c, k, v, f"batch.grid.{k}")
        c.setdefault("experiment", {})["name"] = f"{name}__{tag}"
        cases.append((c["experiment"]["name"], c))
    return cases


def _run_case(args) -> dict:
    table, base_dir, out, video = args
    try:
        exp = experiment_from_dict(table, base_dir=Path(base_dir))
        res = run_experiment(exp, out, video=video, progress=False)
        return {"name": exp.name, "out": str(out), "completed": res.completed,
                "stop_reason": res.stop_reason, "wall_time_s": res.summary["wall_time_s"]}
    except Exception as e:
        Path(out).mkdir(parents=True, exist_ok=True)
        err = {"name": table.get("experiment", {}).get("name"), "out": str(out), "completed": False,
               "stop_reason": f"error: {type(e).__name__}: {e}"}
        (Path(out) / "summary.json").write_text(json.dumps(err, indent=2))
        return err


def run_batch(cases: Sequence[tuple[str, Mapping, Path]], out: str | Path, *, jobs: int | None = None,
              video: bool | None = None) -> list[dict]:
    """Run cases ``[(name, table, base_dir)]`` in parallel processes, one folder each.

    Returns one status dict per case (name, folder, completed, stop reason)
    and writes them to ``out/batch.json``.
    """
    import concurrent.futures as cf
    import multiprocessing as mp
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = [c[0] for c in cases]
    if len(set(names)) != len(names):
        raise ParameterError(f"batch: case names are not unique: {names}")
    args = [(dict(t), str(b), str(out / n), video) for n, t, b in cases]
    jobs = max(1, min(len(args), jobs or os.cpu_count() or 1))
    if jobs == 1:
        status = [_run_case(a) for a in args]
    else:
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
            status = list(ex.map(_run_case, args))
    (out / "batch.json").write_text(json.dumps(status, indent=2))
    return status
