"""Compare two sets of experiment runs (``hla-mj simulate ... --out DIR``) channel by
channel: every summary.json's peaks (``min``, ``max``, ``peak_abs_delta``, ``final``) and
every recorded sample (data.parquet), relative to the channel's largest magnitude (or 1
of its unit, when that is larger: a channel that stays near zero is held to its unit).

    python scripts/compare_summaries.py BEFORE_DIR AFTER_DIR [--skip payload_pickup,...]

Prints the worst relative difference per run and overall; exit status 1 if any exceeds
``--tol`` (default 0.5 %). Used for issue 24 (one physics source: the physics unchanged).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def _summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())["channels"]


def compare(a: Path, b: Path) -> tuple[float, str, float, str]:
    sa, sb = _summary(a), _summary(b)
    worst, where = 0.0, ""
    for ch, x in sa.items():
        y = sb.get(ch)
        if y is None:
            continue
        scale = max(1.0, *(abs(float(x[k])) for k in ("min", "max") if x.get(k) is not None))
        for k in ("min", "max", "peak_abs_delta", "final"):
            if x.get(k) is None or y.get(k) is None:
                continue
            e = abs(float(x[k]) - float(y[k])) / scale
            if e > worst:
                worst, where = e, f"{ch}.{k}"
    dworst, dwhere = 0.0, ""
    try:
        import pandas as pd
        da, db = pd.read_parquet(a / "data.parquet"), pd.read_parquet(b / "data.parquet")
        n = min(len(da), len(db))
        for ch in da.columns:
            if ch not in db.columns or not np.issubdtype(da[ch].dtype, np.number):
                continue
            x, y = da[ch].to_numpy(float)[:n], db[ch].to_numpy(float)[:n]
            scale = max(1.0, float(np.nanmax(np.abs(x))) if n else 1.0)
            e = float(np.nanmax(np.abs(x - y))) / scale if n else 0.0
            if e > dworst:
                dworst, dwhere = e, ch
    except (ImportError, FileNotFoundError):
        pass
    return worst, where, dworst, dwhere


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--tol", type=float, default=5e-3)
    ap.add_argument("--skip", default="", help="comma-separated runs left out (e.g. those near the ground)")
    args = ap.parse_args()
    skip = set(filter(None, args.skip.split(",")))
    bad = 0
    overall = 0.0
    for a in sorted(Path(args.before).iterdir()):
        b = Path(args.after) / a.name
        if not (a / "summary.json").exists() or a.name in skip:
            continue
        if not (b / "summary.json").exists():
            print(f"{a.name}: missing in {args.after}")
            bad += 1
            continue
        w, where, dw, dwhere = compare(a, b)
        overall = max(overall, w, dw)
        flag = "  EXCEEDS" if max(w, dw) > args.tol else ""
        print(f"{a.name:48s} peaks {w:.2e} ({where})  samples {dw:.2e} ({dwhere}){flag}")
        bad += bool(flag)
    print(f"worst over all runs: {overall:.2e} (tolerance {args.tol:.1e})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
