"""Faults and bad input, round two (issue 30): bounded numbers and structures, plans
checked before they run, campaigns that survive signals, disks and networks, exit codes
as documented, memory that does not grow with a run's duration."""

import numpy as np

from hla_mj.experiments.signals import InputSchedule, Signal


# ------------------------------------------------------------------ memory of a long run
def test_input_schedule_blocks_equal_the_whole_run():
    """Regression against the whole-run schedule the runner built before: the blocks,
    joined, are bit-identical to ``trim ctrl + signals at (k + 0.5) dt`` for every step,
    across block boundaries and the short last block; a block never exceeds its size."""
    base = np.linspace(0.0, 1.0, 28)
    sig = [Signal("doublet", "pitch", 0.01, start=0.3, width=0.2),
           Signal("sine", "gust_hull_w", 2.0, start=0.1, duration=5.0, frequency=0.7)]
    dt, n = 0.01, 1003
    sched = InputSchedule(base, sig, dt, n, base, block=100)
    t_mid = (np.arange(n) + 0.5) * dt
    whole = np.tile(base, (n, 1))
    for s in sig:
        whole[:, s.index] += s(t_mid)
    got = [sched.rows(k) for k in range(0, n, 100)]
    assert all(c.shape[0] <= 100 for c, _ in got)
    ctrl = np.vstack([c for c, _ in got])
    pilot = np.vstack([p for _, p in got])
    assert np.array_equal(ctrl, whole) and np.array_equal(pilot, whole[:, 0:6] - base[0:6])


def test_long_run_memory_independent_of_duration(tmp_path):
    """A run of 1e5 s recording at 0.1 Hz (ten million steps) stopped by a stop condition
    at its first sample, in a child process: its peak resident memory stays below 800 MiB (364 MiB measured)
    (the whole-run input schedule it built before was 2.2 GB, allocated before the first
    step, outside the memory estimate: 1431 MiB measured)."""
    import json
    import subprocess
    import sys
    exp = {"experiment": {"name": "long", "duration_s": 1e5},
           "trim": {"speed_ft_s": 44.0},
           "inputs": [{"type": "step", "channel": "pitch", "start_s": 0.2, "amplitude_deg": 1.0}],
           "record": {"rate_hz": 0.1, "channels": ["basic"]},
           "stop": {"max_abs": {"t_s": 5.0}}}
    code = ("import json, resource, sys; from hla_mj.experiments.runner import run_experiment; "
            "r = run_experiment(json.loads(sys.argv[1]), sys.argv[2]); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, r.stop_reason)")
    p = subprocess.run([sys.executable, "-c", code, json.dumps(exp), str(tmp_path / "run")],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    peak_kib, reason = p.stdout.split(" ", 1)
    assert reason.startswith("stop condition"), p.stdout
    assert int(peak_kib) < 800 * 1024, f"{int(peak_kib) / 1024:.0f} MiB"
