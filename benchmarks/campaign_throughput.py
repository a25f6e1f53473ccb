"""Campaign throughput with 1 and 2 Dask workers, and the per-run overhead beyond the simulation.

Prints figures (not a test)::

    python benchmarks/campaign_throughput.py [--runs 8] [--duration-s 20] [--workers 1,2] [--rounds 3]

The campaign: the Fig. 8 open-loop experiment, ``--duration-s`` of flight at
20 Hz, a Monte Carlo over the gust peak. For each worker count a fresh
embedded LocalCluster (processes, one thread each) runs it ``--rounds`` times, each
into a new folder; the cluster's start is timed apart. Per run:

* the stepping limit, ``workers x 3600 / (steps of a run x the Airship.step time of one
  step)``, the step time measured in this process (the same vehicle, trim and gust)
  before and after each round (interleaved: the machine's load moves both alike), and
  the round's ratio to it (issue 25's goal 0.6), per round and the median;
* per run, from the rows' ``cost_*_s``: ``build`` (a worker reuses its model: near zero
  after its first run), ``trim`` (reused likewise), ``setup`` (wind, schedules,
  recorder) and ``loop`` (stepping, control and recording), its split ``stepping`` /
  ``recording`` (the samples' evaluations, channels and rows);
* ``in-worker rest``: the row's ``wall_s`` less those (parsing the experiment, metrics,
  the lock);
* ``CPU a run got``: the rows' process CPU time over their wall time (on a
  machine shared with other work, below 1: then the speed-up measures the
  machine, not the engine);
* ``scheduling`` and ``writing``: the means of the rows' ``cost_scheduling_s`` (a worker's
  idle time before each batch since its previous one, its first batch's round trip less
  its time in the worker; the wait behind other batches for a busy worker is not in it)
  and ``cost_writing_s`` (the client's writing of the results: rows, Parquet files);
* ``a slot's time outside the runs``: a round's wall time times the workers over the
  runs, less the round's mean ``wall_s``, the median of the rounds (the estimate before
  the columns: what a worker slot spends not running a run, with, beyond the two
  columns, the campaign's start and final merge and the slots idle at the end while the
  last batches finish).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _campaign(runs: int, duration: float, seed: int = 1):
    from hla_mj.experiments.campaign import campaign_from_dict
    t = {"campaign": {"name": "bench", "experiment": "fig8_open_loop.toml"},
         "set": {"experiment.duration_s": duration, "record.rate_hz": 20.0},
         "monte_carlo": {"runs": runs, "seed": seed, "draw": {
             "gusts.0.peak_ft_s": {"dist": "uniform", "low_ft_s": 2.0, "high_ft_s": 8.0}}},
         "outputs": {"peak_pitch_deg": {"kind": "peak", "channel": "theta_deg"},
                     "peak_tail_z_lb": {"kind": "peak", "channel": "tail_right_force_z_lb"}}}
    return campaign_from_dict(t, base_dir=ROOT / "examples" / "experiments")


def _build_and_trim(n: int = 5) -> tuple[float, float]:
    from hla_mj import units
    from hla_mj.simulation.airship import Airship
    from hla_mj.analysis.trim import trim
    from hla_mj.vehicle.definition import load_vehicle
    tb, tt = [], []
    for _ in range(n):
        t0 = time.perf_counter()
        ship = Airship(load_vehicle(), "unloaded")
        t1 = time.perf_counter()
        trim(ship, speed=44.0 * units.FT)
        tt.append(time.perf_counter() - t1)
        tb.append(t1 - t0)
        ship.close()
    return statistics.median(tb), statistics.median(tt)


def _step_time(duration: float, rounds: int = 3) -> tuple[float, int]:
    """The Airship.step time of one step of the campaign's run (the Fig. 8 vehicle, trimmed,
    with its gust), median of ``rounds``: (s a step, steps of a run)."""
    import copy

    from hla_mj.analysis.trim import trim
    from hla_mj.atmosphere.wind import WindField
    from hla_mj.experiments.experiment import load_experiment
    from hla_mj.simulation.airship import Airship
    exp = load_experiment(ROOT / "examples" / "experiments" / "fig8_open_loop.toml")
    ship = Airship(config=exp.config)
    try:
        point = trim(ship, exp.trim)
        n = int(round(duration / ship.model.opt.timestep))
        out = []
        for _ in range(rounds):
            point.apply(ship)
            dists = [copy.copy(d) for d in exp.disturbances]
            wf = WindField(point.condition.wind().steady_e, dists)
            ship.set_wind(wf)
            for d in dists:
                if hasattr(d, "attach"):
                    d.attach(ship)
            ship.set_wind(wf)
            ship.forward()
            t0 = time.perf_counter()
            ship.step(n)
            out.append((time.perf_counter() - t0) / n)
        return statistics.median(out), n
    finally:
        ship.close()


def _warm() -> None:
    """A worker's one-time start: the imports and the compiled code's caches (a 0.5-s slung
    run; the campaign's own unloaded model is still built by its first run)."""
    import hla_mj.experiments.campaign  # noqa: F401
    import hla_mj.experiments.runner  # noqa: F401
    import hla_mj.simulation.airship  # noqa: F401
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    run_experiment(experiment_from_dict({"experiment": {"name": "warm", "duration_s": 0.5},
                                         "vehicle": {"config": "slung"}, "trim": {"speed_ft_s": 44.0}}),
                   progress=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--rounds", type=int, default=3, help="campaign rounds, each between two step-time "
                    "measurements (interleaved ratios)")
    a = ap.parse_args(argv)
    import logging

    import pandas as pd
    from distributed import Client, LocalCluster

    from hla_mj.experiments.campaign import run_campaign
    build, trim_s = _build_and_trim()
    print(f"campaign: {a.runs} runs of the Fig. 8 open loop, {a.duration_s:g} s at 20 Hz; "
          f"cores {os.cpu_count()}; load average {os.getloadavg()[0]:.2f} at start")
    print(f"a fresh model build {1e3 * build:.0f} ms, trim {1e3 * trim_s:.0f} ms (median of 5, this process; "
          f"a worker reuses its model and trim)")
    rate, share = {}, {}
    for w in [int(x) for x in a.workers.split(",")]:
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0",
                          silence_logs=logging.ERROR) as lc, Client(lc) as c:
            t0 = time.perf_counter()
            c.run(_warm)      # the workers import what a run needs before the clock starts
            t_start = time.perf_counter() - t0
            # interleaved: the stepping limit measured before and after each round of the campaign
            walls, ratios, frames, n_steps = [], [], [], 0
            step_a, n_steps = _step_time(a.duration_s)
            for r in range(a.rounds):
                with tempfile.TemporaryDirectory() as d:
                    t1 = time.perf_counter()
                    rep = run_campaign(_campaign(a.runs, a.duration_s, seed=1 + r), d, client=c, progress=False,
                                       summary=False)
                    wall = time.perf_counter() - t1
                    df = pd.read_parquet(Path(d) / "runs.parquet")
                assert rep["ran"] == a.runs and (df["status"] == "ok").all(), rep
                step_b, _ = _step_time(a.duration_s)
                limit = w * 3600.0 / (n_steps * 0.5 * (step_a + step_b))
                ratios.append(a.runs / wall * 3600 / limit)
                walls.append(wall)
                frames.append(df)
                step_a = step_b
        df = pd.concat(frames)
        wall = statistics.median(walls)
        costs = {k: df[f"cost_{k}_s"].mean() for k in ("build", "trim", "setup", "loop")}
        split = {k: df[f"cost_{k}_s"].mean() for k in ("stepping", "recording")}
        engine = {k: df[f"cost_{k}_s"].mean() for k in ("scheduling", "writing")}
        rest = (df["wall_s"] - sum(df[f"cost_{k}_s"] for k in costs)).mean()
        slot = statistics.median(wr * w / a.runs - f["wall_s"].mean() for wr, f in zip(walls, frames))
        rate[w] = a.runs / wall * 3600
        share[w] = df["cpu_s"].sum() / df["wall_s"].sum()
        print(f"\n{w} worker(s): cluster start {t_start:.1f} s; {a.rounds} rounds of {a.runs} runs, each between "
              f"two Airship.step measurements ({n_steps} steps); median round {wall:.1f} s -> "
              f"{rate[w]:.0f} runs/hour; ratio to the stepping limit ({w} x 3600 / (steps x the step time "
              f"around the round)) per round {', '.join(f'{x:.2f}' for x in ratios)}, median "
              f"{statistics.median(ratios):.2f} (goal >= 0.6)")
        print("  per run: " + ", ".join(f"{k} {1e3 * v:.1f} ms" for k, v in costs.items())
              + f" (of it stepping {1e3 * split['stepping']:.1f} ms, recording {1e3 * split['recording']:.1f} ms)"
              + f", in-worker rest {1e3 * rest:.1f} ms")
        print("  engine per run (the rows' columns): " + ", ".join(f"{k} {1e3 * v:.1f} ms" for k, v in engine.items())
              + f"; a slot's time outside the runs {1e3 * slot:.1f} ms (a round's wall x workers / runs - its mean "
              f"wall_s, median of the rounds: also the campaign's start and merge, and the slots idle at the end)")
        print(f"  CPU a run got: {share[w]:.2f} of a core (below 1: the machine's cores were shared with "
              f"other work)")
    if 1 in rate and 2 in rate:
        ideal = 2 * share[2] / share[1]
        print(f"\nspeed-up 2 workers / 1: {rate[2] / rate[1]:.2f} (goal >= 1.7); load average now "
              f"{os.getloadavg()[0]:.2f}")
        print(f"the CPU the machine gave allowed {ideal:.2f} (2 x {share[2]:.2f} / {share[1]:.2f} of a core): "
              f"parallel efficiency of the engine {rate[2] / rate[1] / ideal:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
