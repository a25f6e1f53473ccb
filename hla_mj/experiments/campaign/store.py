"""A campaign's output folder: ``campaign.json``, part files, ``runs.parquet``, ``runs/``."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

from hla_mj.core.validation import ParameterError
from hla_mj.experiments.campaign.spec import Campaign, _json_default, _thaw

__all__ = ["RunStore"]


# ---------------------------------------------------------------------------- the store
class RunStore:
    """The output folder: ``campaign.json``, part files, ``runs.parquet``, ``runs/``.

    Rows are appended as part files (``parts/part-NNNNNN.parquet``, each
    written whole, then renamed into place) and ``runs.parquet`` is
    rewritten from all rows (to a temporary file, then renamed) at each
    flush, so readers never see a half-written file. Reading takes
    ``runs.parquet`` and every part, the last row of a run id winning.
    Compacting merges the parts into one (all rows), so the parts alone can
    always rebuild ``runs.parquet``: a corrupt ``runs.parquet`` is rebuilt from
    them on resume (said in :attr:`warnings`), or refused when there are none.
    """

    def __init__(self, out: str | Path, camp: Campaign, restart: bool = False):
        from hla_mj.core.outputs import check_writable_dir
        self.out = Path(out)
        self.camp = camp
        self.hash = camp.hash()
        self.meta_path = self.out / "campaign.json"
        self.parts = self.out / "parts"
        self.runs_path = self.out / "runs.parquet"
        self.hist = self.out / "runs"
        self.warnings: list[str] = []
        self._rebuilt = False
        self._amended = False        # a row changed after its part file was written
        check_writable_dir(self.out, "--out")        # a file, a read-only folder: one line, before any run
        if self.meta_path.exists() and not restart:
            old = self._read_meta()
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
        if self._rebuilt:               # write the rebuilt runs.parquet now (nothing may be left to run)
            self.flush()

    def _read_meta(self) -> dict:
        try:
            old = json.loads(self.meta_path.read_text())
        except (OSError, UnicodeDecodeError, ValueError) as e:
            old = e
        if not isinstance(old, dict):
            why = f"{type(old).__name__}: {old}" if isinstance(old, Exception) else "not a JSON object"
            raise ParameterError(f"{self.meta_path}: not a readable campaign record ({' '.join(why.split())[:200]}); "
                                 f"--restart discards the folder's runs, or use another --out")
        return old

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
                   pa.field("cpu_s", pa.float64()),
                   pa.field("worker", pa.string())]
        from hla_mj.experiments.campaign.worker import COST_TEXT, COSTS
        fields += [pa.field(f"cost_{k}_s", pa.float64()) for k in COSTS]
        return pa.schema(fields, metadata={"hla_mj_campaign": json.dumps(
            {"name": self.camp.name, "hash": self.hash,
             "metrics": {m.name: m.description or m.kind for m in self.camp.metrics},
             "costs": {f"cost_{k}_s": f"{COST_TEXT[k]}, s" for k in COSTS}})})

    def _read_existing(self) -> list[dict]:
        """The rows of an earlier session: ``runs.parquet`` then every part (the last row of a
        run id winning); a corrupt ``runs.parquet`` is rebuilt from the parts (they hold
        every row), or refused (ParameterError) if there are none; a corrupt part is skipped,
        said in :attr:`warnings` (its runs, unless in ``runs.parquet``, run again)."""
        import pyarrow.parquet as pq
        rows: dict[int, dict] = {}
        parts = sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []
        main_err = None
        if self.runs_path.exists():
            try:
                for r in pq.read_table(self.runs_path).to_pylist():
                    rows[int(r["run_id"])] = r
            except Exception as e:
                main_err, rows = " ".join(f"{type(e).__name__}: {e}".split())[:200], {}
        bad = []
        for f in parts:
            try:
                for r in pq.read_table(f).to_pylist():
                    rows[int(r["run_id"])] = r
            except Exception:
                bad.append(f.name)
        if main_err is not None:
            if len(bad) == len(parts):
                raise ParameterError(
                    f"{self.runs_path}: cannot be read ({main_err}) and no part file holds its rows, so the "
                    f"finished runs cannot be recovered; restore the file, or --restart to run every run again")
            self._rebuilt = True
            self.warnings.append(f"{self.runs_path.name} could not be read ({main_err}); rebuilt from "
                                 f"{len(parts) - len(bad)} part file(s) in {self.parts.name}/: {len(rows)} runs")
        if bad:
            self.warnings.append(f"part file(s) {', '.join(bad)} could not be read; their runs not in "
                                 f"{self.runs_path.name} run again")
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

    def amend(self, run_ids, **values) -> None:
        """Set ``values`` in rows already added (a cost known only once they are written):
        the next ``runs.parquet`` has them, and the final compaction rewrites the part
        files written before (until then a part holds the row without them)."""
        pending = {id(r) for r in self.pending}
        for i in run_ids:
            row = self.rows[int(i)]
            row.update(values)
            self._amended = self._amended or id(row) not in pending

    def maybe_flush(self, every_s: float = 2.0) -> None:
        if self.pending and time.monotonic() - self.last_flush >= every_s:
            self.flush()

    def _table(self, rows: list[dict]):
        import pyarrow as pa
        cols = {f.name: [_cell(r.get(f.name), f.type) for r in rows] for f in self.schema}
        return pa.table(cols, schema=self.schema)

    def _write_part(self, rows: list[dict]) -> Path:
        import pyarrow.parquet as pq
        self.parts.mkdir(exist_ok=True)
        p = self.parts / f"part-{self._seq:06d}.parquet"
        self._seq += 1
        pq.write_table(self._table(rows), p.with_suffix(".tmp"))
        os.replace(p.with_suffix(".tmp"), p)
        return p

    def flush(self, compact: bool = False) -> None:
        """Write the pending rows as a part file and rewrite ``runs.parquet``;
        ``compact``: then merge the parts into one holding every row (the copy
        ``runs.parquet`` is rebuilt from if it is ever corrupt)."""
        import pyarrow.parquet as pq
        if self.pending:
            self._write_part(self.pending)
            self.pending = []
        rows = [self.rows[i] for i in sorted(self.rows)]
        tmp = self.runs_path.with_suffix(".tmp")
        pq.write_table(self._table(rows), tmp)
        os.replace(tmp, self.runs_path)
        self.last_flush = time.monotonic()
        if compact and self.parts.is_dir():
            old = sorted(self.parts.glob("part-*.parquet"))
            if len(old) > 1 or (rows and not old) or (old and self._amended):
                keep = self._write_part(rows)
                for p in old:
                    if p != keep:
                        p.unlink()
                self._amended = False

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


