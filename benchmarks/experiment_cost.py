"""Benchmark: an experiment's speed beside its own physics, interleaved in one process.

For each example experiment (``examples/experiments/*.toml``, the file's own channels
at 20 Hz, no video) this runs :func:`hla_mj.experiments.runner.run_experiment` and, in
turn, the same vehicle (same configuration, trim, wind, gusts and turbulence, and the
experiment's commanded events at their times: a release or hook-up, so that the peer's
physics is the run's, e.g. the released container resting on the ground with its contacts)
through :meth:`hla_mj.simulation.airship.Airship.step` for the same number of steps, and prints
both as simulated seconds per wall second and their ratio (the issue-25 goal: 0.8 or
more). ``--all-channels`` adds, for the slung Fig. 7d run, every channel at 20 Hz
(goal 0.5 or more).

Two ratios are printed: ``loop`` (the experiment's stepping and recording, from the
trimmed start to the last sample: ``summary["cost_s"]["loop"]`` where the runner reports
it, else the run's wall time less build and trim measured here) and ``whole`` (the whole
``run_experiment`` call, model build and trim included, against build + trim +
stepping of the peer). Stepping and recording apart: ``step ratio`` is the loop without its
recording (``cost_s["stepping"]``: stepping, control, events, progress, streaming) against
``Airship.step``, ``rec share`` the loop's fraction spent recording (``cost_s["recording"]``:
each sample's force evaluation, channels and row; timed inside the compiled loop).

    python benchmarks/experiment_cost.py [--rounds 3] [--only fig8_open_loop,...] [--all-channels]
                                         [--no-peer-events]

This is a benchmark, not a test: it prints figures and asserts nothing. The machine's
other load moves absolute figures by up to 2x; the ratios come from runs interleaved in
one process (the median over ``--rounds``).
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: The issue's examples: open and closed loop, slung, turbulence, mooring, payload operations.
DEFAULT = ("fig8_open_loop", "fig8_closed_loop", "fig7d_slung_surge_10", "turbulence_moderate",
           "gust_penetration", "mooring_wind_shift", "mooring_breakaway", "payload_pickup",
           "payload_release")


def _experiment(name: str, channels=None):
    from hla_mj.experiments.experiment import load_experiment
    exp = load_experiment(ROOT / "examples" / "experiments" / f"{name}.toml")
    exp.record_rate = 20.0
    exp.video = None
    if channels is not None:
        exp.record_channels = list(channels)
    return exp


def _commanded(exp, ship):
    """The experiment's commanded events at a time (release, hookup), in time order, as
    (time s, the Airship call); those on a condition (``when``) need the recorded channels
    and are left out."""
    calls = {"release": ship.release_sling, "hookup": ship.hookup_sling}
    return sorted(((e.at, calls[e.action]) for e in exp.events if e.at is not None), key=lambda x: x[0])


def _peer(exp, events=True):
    """The experiment's vehicle, trimmed and with its wind, stepped by Airship.step alone
    (``events``: with the experiment's commanded events at their times, the run's own
    physics: a release lets the container fall and rest on the ground, its contacts in every
    step after): (build + trim s, stepping s, steps, dt s)."""
    import numpy as np

    from hla_mj.analysis.trim import trim
    from hla_mj.experiments.runner import _vehicle_of, set_experiment_wind
    from hla_mj.simulation.airship import Airship
    t0 = time.perf_counter()
    veh = _vehicle_of(exp)
    kw = {}
    if exp.mooring_overrides:
        from hla_mj.vehicle.mooring import load_mooring
        kw["mooring"] = load_mooring(veh, overrides=exp.mooring_overrides)
    ship = Airship(veh, exp.config, ground_contact=exp.ground_contact, **kw)
    try:
        if exp.config == "moored":
            from hla_mj.analysis.mooring import moored_operating_point
            point = moored_operating_point(ship, exp.trim, exp.moored_start)
        else:
            point = trim(ship, exp.trim)
        point.apply(ship)
        set_experiment_wind(exp, ship, point)
        t1 = time.perf_counter()
        dt = ship.model.opt.timestep
        n = int(round(exp.duration / dt))
        try:
            k = 0
            for at, fire in _commanded(exp, ship) if events else ():
                # before the first step at or after the event's time, as the runner fires it
                k_ev = min(n, k + max(0, math.ceil((at - 1e-9 - ship.data.time) / dt)))
                ship.step(k_ev - k)
                k = k_ev
                if k < n:
                    fire()
            ship.step(n - k)
        except Exception:           # a diverging peer (never expected): time what ran
            pass
        t2 = time.perf_counter()
        assert np.isfinite(ship.data.qpos).all()
        return t1 - t0, t2 - t1, n, float(ship.model.opt.timestep)
    finally:
        ship.close()


def _run(exp):
    from hla_mj.experiments.runner import run_experiment
    t0 = time.perf_counter()
    res = run_experiment(exp, progress=False)
    whole = time.perf_counter() - t0
    cost = res.summary.get("cost_s") or {}
    return (whole, cost.get("loop"), res.summary["steps"], res.summary["t_end_s"], len(res.recording.names),
            cost.get("recording", 0.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", default="")
    ap.add_argument("--all-channels", action="store_true", help="also every channel, slung, 20 Hz")
    ap.add_argument("--no-peer-events", action="store_true",
                    help="step the peer without the experiment's commanded events (a release: the container "
                         "then hangs on the sling all run instead of resting on the ground)")
    ap.add_argument("--no-examples", action="store_true", help="only the all-channel case")
    ap.add_argument("--one-hour", action="store_true",
                    help="the peak resident memory of a one-hour all-channel slung run (closed loop, light "
                         "four-point turbulence) streamed to disk, in a fresh process")
    ap.add_argument("--_hour-child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a._hour_child:
        return _hour_child()
    if a.one_hour:
        return _one_hour()
    names = [n for n in a.only.split(",") if n] or list(DEFAULT)
    cases = [] if a.no_examples else [(n, n, None) for n in names]
    if a.all_channels or a.no_examples:
        cases.append(("all channels (fig7d slung)", "fig7d_slung_surge_10", ["all"]))
    import subprocess
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    print(f"experiment cost vs Airship.step, {a.rounds} interleaved rounds (median), commit {rev}; "
          f"cores {os.cpu_count()}; load average {os.getloadavg()[0]:.2f} at start; the peer "
          f"{'without' if a.no_peer_events else 'with'} the commanded events")
    for _, n, ch in cases:             # warm-up: compile caches, imports, file caches
        exp = _experiment(n, ch)
        exp.duration = min(exp.duration, 2.0)
        _run(exp)
        _peer(exp)
    print(f"{'experiment':>28} {'steps':>6} {'chan':>5} {'exp sim-s/s':>12} {'step sim-s/s':>13} "
          f"{'loop ratio':>10} {'whole ratio':>11} {'step ratio':>10} {'rec share':>9}")
    for label, n, ch in cases:
        loop_r, whole_r, es, ps, step_r, rec_f = [], [], [], [], [], []
        for _ in range(a.rounds):
            exp = _experiment(n, ch)
            whole, loop, steps, t_end, nch, rec = _run(exp)
            setup, stepping, n_peer, dt = _peer(_experiment(n, ch), events=not a.no_peer_events)
            if loop is None:
                loop = whole - setup
            peer_rate = n_peer * dt / stepping
            rate = t_end / loop
            es.append(rate)
            ps.append(peer_rate)
            loop_r.append(rate / peer_rate)
            step_r.append(t_end / (loop - rec) / peer_rate)
            rec_f.append(rec / loop)
            whole_r.append((setup + stepping) / whole * steps / n_peer)
        print(f"{label:>28} {steps:6d} {nch:5d} {statistics.median(es):12.0f} {statistics.median(ps):13.0f} "
              f"{statistics.median(loop_r):10.2f} {statistics.median(whole_r):11.2f} "
              f"{statistics.median(step_r):10.2f} {statistics.median(rec_f):9.2f}", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


def _hour_child() -> int:
    import resource
    import tempfile

    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment

    def rss_mb() -> float:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    # closed loop: the open-loop slung vehicle drifts off in an hour of turbulence (phi past 90 deg
    # at t = 1064 s on main at a550153), which would end the run; the FCS adds its 70 channels
    t = {"experiment": {"name": "one_hour", "duration_s": 3600.0}, "vehicle": {"config": "slung"},
         "trim": {"speed_ft_s": 44.0}, "controller": {"enabled": True},
         "turbulence": {"model": "dryden", "severity": "light", "spatial": "four_point"},
         "record": {"rate_hz": 20.0, "channels": ["all"]}}
    with tempfile.TemporaryDirectory() as d:      # warm-up: imports, caches, Parquet writing
        run_experiment(experiment_from_dict({**t, "experiment": {"name": "w", "duration_s": 0.5}}), d,
                       progress=False)
    base = rss_mb()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        r = run_experiment(experiment_from_dict(t), d, progress=False)
        wall = time.perf_counter() - t0
        size = os.path.getsize(os.path.join(d, "data.parquet")) / 2**20
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"one hour, slung, light four-point turbulence, every channel ({len(r.recording.names)}) at 20 Hz "
          f"({r.summary['samples']} samples, data.parquet {size:.0f} MiB) streamed to disk: "
          f"{r.stop_reason}; wall {wall:.0f} s ({3600.0 / wall:.0f} sim-s/s)")
    print(f"resident memory: {base:.0f} MB after a warm-up run (the process: Python, numpy, numba and "
          f"its cached code, MuJoCo, the model), peak {peak:.0f} MB: the run added {peak - base:.0f} MB (goal: peak <= 300 MB)")
    print("the run's cost, s: " + ", ".join(f"{k} {v:.2f}" for k, v in r.summary["cost_s"].items()))
    return 0


def _one_hour() -> int:
    """In a fresh process, so that its peak resident set is this run's: with numba's own
    cache loader (the default), then with the opt-in light one (HLA_MJ_NUMBA_LIGHT_LOAD=1)."""
    import subprocess
    rc = 0
    for label, env in (("numba's own cache loader (default)", {}),
                       ("HLA_MJ_NUMBA_LIGHT_LOAD=1 (opt-in)", {"HLA_MJ_NUMBA_LIGHT_LOAD": "1"})):
        print(f"-- {label}", flush=True)
        e = {k: v for k, v in os.environ.items() if k != "HLA_MJ_NUMBA_LIGHT_LOAD"}
        rc |= subprocess.call([sys.executable, __file__, "--_hour-child"], env={**e, **env})
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
