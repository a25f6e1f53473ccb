"""Campaign throughput with 1 and 2 Dask workers, and the per-run overhead beyond the simulation.

Prints figures (not a test)::

    python benchmarks/campaign_throughput.py [--runs 8] [--duration-s 20] [--workers 1,2]

The campaign: the Fig. 8 open-loop experiment, ``--duration-s`` of flight at
20 Hz, a Monte Carlo over the gust peak. For each worker count a fresh
embedded LocalCluster (processes, one thread each) runs it into a new folder;
the cluster's start is timed apart. Per run:

* ``sim``: the time stepping alone (``sim_s`` of the row less the model
  build and the trim, both timed here in this process);
* ``build`` and ``trim``: an Airship built from the vehicle file, its trim;
* ``in-worker rest``: the row's ``wall_s`` less ``sim_s`` (parsing the
  experiment, metrics, the lock);
* ``CPU a run got``: the rows' process CPU time over their wall time (on a
  machine shared with other work, below 1: then the speed-up measures the
  machine, not the engine);
* ``scheduling + writing``: the campaign's wall time times the workers over
  the runs, less the mean ``wall_s`` (what a worker slot spends not running
  a task: dispatch, result transfer, the client's Parquet writes, idling at
  the end).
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


def _campaign(runs: int, duration: float):
    from hla_mj.experiments.campaign import campaign_from_dict
    t = {"campaign": {"name": "bench", "experiment": "fig8_open_loop.toml"},
         "set": {"experiment.duration_s": duration, "record.rate_hz": 20.0},
         "monte_carlo": {"runs": runs, "seed": 1, "draw": {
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


def _warm() -> None:
    import hla_mj.experiments.campaign  # noqa: F401
    import hla_mj.experiments.runner  # noqa: F401
    import hla_mj.simulation.airship  # noqa: F401


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--workers", default="1,2")
    a = ap.parse_args(argv)
    import logging

    import pandas as pd
    from distributed import Client, LocalCluster

    from hla_mj.experiments.campaign import run_campaign
    camp = _campaign(a.runs, a.duration_s)
    build, trim_s = _build_and_trim()
    print(f"campaign: {a.runs} runs of the Fig. 8 open loop, {a.duration_s:g} s at 20 Hz; "
          f"cores {os.cpu_count()}; load average {os.getloadavg()[0]:.2f} at start")
    print(f"model build {1e3 * build:.0f} ms, trim {1e3 * trim_s:.0f} ms (median of 5, this process)")
    rate, share = {}, {}
    for w in [int(x) for x in a.workers.split(",")]:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0",
                              silence_logs=logging.ERROR) as lc, Client(lc) as c:
                c.run(_warm)      # the workers import what a run needs before the clock starts
                t_start = time.perf_counter() - t0
                t1 = time.perf_counter()
                rep = run_campaign(camp, d, client=c, progress=False, summary=False)
                wall = time.perf_counter() - t1
            df = pd.read_parquet(Path(d) / "runs.parquet")
        assert rep["ran"] == a.runs and (df["status"] == "ok").all(), rep
        sim = df["sim_s"].mean()
        rest = (df["wall_s"] - df["sim_s"]).mean()
        slot = wall * w / a.runs - df["wall_s"].mean()
        rate[w] = a.runs / wall * 3600
        share[w] = df["cpu_s"].sum() / df["wall_s"].sum()
        print(f"\n{w} worker(s): cluster start {t_start:.1f} s; campaign {wall:.1f} s -> "
              f"{rate[w]:.0f} runs/hour")
        print(f"  per run: sim {sim - build - trim_s:.2f} s, build {build:.2f} s, trim {trim_s:.2f} s, "
              f"in-worker rest {rest:.3f} s, scheduling + writing {slot:.3f} s")
        print(f"  CPU a run got: {df['cpu_s'].sum() / df['wall_s'].sum():.2f} of a core (below 1: the "
              f"machine's cores were shared with other work)")
        print(f"  overhead beyond the time stepping: {build + trim_s + rest + slot:.2f} s a run "
              f"({100 * (build + trim_s + rest + slot) / (sim - build - trim_s):.1f} % of it)")
    if 1 in rate and 2 in rate:
        ideal = 2 * share[2] / share[1]
        print(f"\nspeed-up 2 workers / 1: {rate[2] / rate[1]:.2f} (goal >= 1.7); load average now "
              f"{os.getloadavg()[0]:.2f}")
        print(f"the CPU the machine gave allowed {ideal:.2f} (2 x {share[2]:.2f} / {share[1]:.2f} of a core): "
              f"parallel efficiency of the engine {rate[2] / rate[1] / ideal:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
