"""Every example experiment, compiled kernel against the numpy reference, over 60 s.

The suite compares the first 8 s of each (tests/test_kernel.py); this is the full
check of issue #18: every recorded channel within 1e-9 of its largest value (or of
one unit of it, for channels that stay near zero by symmetry). Where a case
misses, it also runs the reference against itself with its side velocity moved
by one part in 1e15 at every step: the spread rounding alone reaches.

    python benchmarks/kernel_trajectories.py [--seconds 60]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_kernel as tk  # noqa: E402

from hla_mj.simulation import airship as _airship  # noqa: E402


def reference_sensitivity(d: dict, seconds: float) -> tuple[float, str]:
    """The reference against itself with its side velocity moved by one part in 1e15 at
    every step (a rounding error's size, injected as rounding is): how far rounding alone
    carries the trajectory (the unstable lateral modes amplify it)."""
    import numpy as np
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    import copy
    d = copy.deepcopy(d)
    d["experiment"]["duration_s"] = seconds
    d.pop("video", None)
    d.pop("plots", None)
    step = _airship.Airship.step
    recs = []
    for eps in (0.0, 1e-15):
        def nudged(self, n=1, _eps=eps):
            if self.hull_free and _eps:
                a = self.hull_dof
                self.data.qvel[a + 1] += _eps * np.abs(self.data.qvel).max()
            return step(self, n)

        _airship.Airship.step = nudged
        _airship.set_default_kernel("reference")
        try:
            recs.append(run_experiment(experiment_from_dict(d, base_dir=tk.EXAMPLES), video=False).recording)
        finally:
            _airship.Airship.step = step
            _airship.set_default_kernel(None)
    return tk.trajectory_error(*recs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--only", default=None, help="comma-separated case names")
    args = ap.parse_args()
    worst = 0.0
    for name, d in tk._example_cases():
        if args.only and name not in args.only.split(","):
            continue
        t0 = time.perf_counter()
        a, b = tk.run_both(d, args.seconds)
        e, where = tk.trajectory_error(a, b)
        worst = max(worst, e)
        print(f"{name:60s} {a.n:5d} samples  worst {e:.2e} ({where})  "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        if e > tk.TRAJ_RTOL:
            es, ws = reference_sensitivity(d, args.seconds)
            print(f"{'':60s} reference vs itself, side velocity moved 1e-15 a step: {es:.2e} ({ws})",
                  flush=True)
    print(f"worst over all: {worst:.2e} (tolerance {tk.TRAJ_RTOL:g})")
    return 0 if worst <= tk.TRAJ_RTOL else 1


if __name__ == "__main__":
    raise SystemExit(main())
