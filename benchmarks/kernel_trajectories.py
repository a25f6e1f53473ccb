"""Every example experiment, compiled kernel against the numpy reference, over 60 s.

The suite compares the first 8 s of each (tests/test_kernel.py); this is the full
check of issue #18: every recorded channel within 1e-9 of its largest value (or of
one unit of it, for channels that stay near zero by symmetry).

    python benchmarks/kernel_trajectories.py [--seconds 60]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_kernel as tk  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    worst = 0.0
    for name, d in tk._example_cases():
        t0 = time.perf_counter()
        a, b = tk.run_both(d, args.seconds)
        e, where = tk.trajectory_error(a, b)
        worst = max(worst, e)
        print(f"{name:60s} {a.n:5d} samples  worst {e:.2e} ({where})  "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
    print(f"worst over all: {worst:.2e} (tolerance {tk.TRAJ_RTOL:g})")
    return 0 if worst <= tk.TRAJ_RTOL else 1


if __name__ == "__main__":
    raise SystemExit(main())
