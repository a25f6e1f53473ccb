"""Every example experiment, compiled kernel against the numpy reference, over 60 s.

The suite compares the first 6 s of each (tests/test_kernel.py); this is the full
check of issue #18: every recorded channel within 1e-9 of its largest value (or of
one unit of it, for channels that stay near zero by symmetry). Where a case misses,
it also runs the reference against itself with the forward speed moved by one ulp at
the start (the smallest difference two codes can have), and prints how fast each
pair separates next to the unstable lateral root of the linear analysis (trimmed at
the run's mean airspeed over its last half).

    python benchmarks/kernel_trajectories.py [--seconds 60] [--only a,b]

What limits the slung cases (fig7c, fig7d, pitch_doublet_video). The vehicle is
mirror-symmetric and these runs are longitudinal, so their side channels are rounding
grown by the slung vehicle's unstable sway-yaw root (+0.158/s at 44 ft/s, +0.230 at
60, +0.319 at 80, +0.405 at 100, +0.488 at 120:
``hla_mj.analysis.modes.analyze("slung", speed)``), 2e4-fold in 60 s at 44 ft/s.

* Before issue #18's fix the reference summed the cable forces as ``T @ J`` (BLAS):
  its summation order left the rounding of each mirror pair, 1e-12 N of the 4.4e4 N
  tensions, as a side force even in exactly symmetric states (the kernel's
  cable-by-cable sum gives an exact zero), and the reference's own trim carried 1e-14
  of sway and yaw command. The kernel stayed symmetric, the reference did not: the
  difference was the reference's seed grown by the sway-yaw root (fig7c, dt = 0.01 s:
  growing at 0.160-0.167/s over 30-60 s, the root at its 44-46 ft/s 0.158-0.164/s).
  Summed cable by cable as the kernel does (dt = 0.025 s, the apparent mass in
  MuJoCo's mass matrix): fig7c 8.2e-11 -> 2.4e-12, pitch doublet 7.6e-11 -> 2.2e-12,
  fig7d 2.1e-7 -> 3.7e-9 (at dt = 0.01 s with the earlier added-mass solve: 1.1e-7 ->
  2.8e-12, 8.2e-8 -> 2.8e-12, 3.1e-4 -> 3.5e-9).
* The trim zeroes its lateral unknowns when that solves it as well
  (hla_mj.analysis.trim._snap_lateral): a solver otherwise leaves them anywhere up to
  its own rounding (1e-26 here; 1e-15 after a harmless change of summation order,
  which then gave 1e-3 in fig7d).
* What remains in fig7d (3.7e-9 of 1 ft/s in v; 1.1e-9 to 3.7e-9 as unrelated
  changes move the last bits) is rounding. MuJoCo integrates a quaternion with an
  angular velocity shorter than 1e-15 rad/s about the x axis (``mju_normalize3`` sets
  such a vector to (1, 0, 0)): the trim's residual pitch accelerations (3e-15 rad/s^2
  hull, 8e-13 payload, different in the last bits for the two codes) give RK4 stage
  pitch rates near 1e-17 rad/s, integrated as roll (dt = 0.01 s: hull 4e-21 rad after
  the first step with the kernel, 6e-20 with the reference; payload 1e-18 and 0). From
  then on mirror quantities differ now and then by a whole ulp (1e-15 m/s of side
  velocity by 0.1 s), and fig7d's acceleration from 44 to 120 ft/s grows that
  1e6-fold: kernel against reference and the reference against itself with one ulp
  of forward speed both separate at 0.382/s over the last 30 s, the sway-yaw root at
  their mean airspeed (97 ft/s) +0.391/s, to 3.7e-9 and 8.0e-9. Only bitwise-equal
  force codes would close it: at random states half the point velocities already
  differ in the last bit (numpy's matmul against the kernel's loops), and the hull's
  hypot and pairwise strip sums, the rotor's complex arithmetic likewise.
"""
from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_kernel as tk  # noqa: E402

from hla_mj.simulation import airship as _airship  # noqa: E402


def reference_one_ulp(d: dict, seconds: float):
    """The reference twice, the second with the hull's forward speed moved by one ulp
    before its first step: the spread any one-ulp difference between two codes reaches."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    d = copy.deepcopy(d)
    d["experiment"]["duration_s"] = seconds
    d.pop("video", None)
    d.pop("plots", None)
    step = _airship.Airship.step
    recs = []
    for nudge in (False, True):
        done = [not nudge]

        def nudged(self, n=1, _done=done):
            if not _done[0] and self.hull_free:
                a = self.hull_dof
                self.data.qvel[a] = np.nextafter(self.data.qvel[a], np.inf)
                _done[0] = True
            return step(self, n)

        _airship.Airship.step = nudged
        _airship.set_default_kernel("reference")
        try:
            recs.append(run_experiment(experiment_from_dict(d, base_dir=tk.EXAMPLES), video=False).recording)
        finally:
            _airship.Airship.step = step
            _airship.set_default_kernel(None)
    return recs


def growth_rate(a, b, name: str) -> float:
    """Slope of log |a - b| of channel ``name`` over the second half of the run, 1/s."""
    i, t = a.names.index(name), a.data[:a.n, a.names.index("t_s")]
    e = np.abs(a.data[:a.n, i] - b.data[:b.n, i])
    k = (t >= 0.5 * t[-1]) & (e > 0.0)
    return float(np.polyfit(t[k], np.log(e[k]), 1)[0]) if k.sum() > 2 else float("nan")


def lateral_root(d: dict, rec) -> tuple[float, float]:
    """The largest real part of the lateral roots (1/s), trimmed at the run's mean
    airspeed over its last half (ft/s; a surge step changes it)."""
    from hla_mj.analysis.modes import analyze
    t = rec.data[:rec.n, rec.names.index("t_s")]
    speed = float(np.mean(rec.data[:rec.n, rec.names.index("airspeed_ft_s")][t >= 0.5 * t[-1]]))
    an = analyze(d["vehicle"]["config"], round(speed, 1), shares=False, check_limits=False)
    return max(m.eigenvalue.real for m in an.modes if "lateral" in m.group), speed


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
            r0, r1 = reference_one_ulp(d, args.seconds)
            es, ws = tk.trajectory_error(r0, r1)
            print(f"{'':60s} reference vs itself, forward speed moved one ulp: {es:.2e} ({ws})", flush=True)
            sigma, speed = lateral_root(d, b)
            print(f"{'':60s} {where} separates at {growth_rate(a, b, where):.3f}/s (kernel vs reference), "
                  f"{growth_rate(r0, r1, where):.3f}/s (reference, one ulp) over the last half; the "
                  f"unstable lateral root at its mean airspeed ({speed:.0f} ft/s): {sigma:+.3f}/s", flush=True)
    print(f"worst over all: {worst:.2e} (tolerance {tk.TRAJ_RTOL:g})")
    return 0 if worst <= tk.TRAJ_RTOL else 1


if __name__ == "__main__":
    raise SystemExit(main())
