"""Benchmark: hla_mj against JSBSim's ZLT-NT airship, interleaved in one process.

JSBSim (``pip install ".[bench]"``): ``FGFDMExec(None)``, ``load_model("ZLT-NT")``,
``load_ic("reset00", True)`` (1000 ft AGL, 44 ft/s), engines running at 60 %
throttle, stepped at its default 1/120 s. hla_mj: the unloaded, loaded and
slung vehicles trimmed at 44 ft/s, stepped through the public
``Airship.step`` at the vehicle file's RK4 step (0.025 s, chosen by
``scripts/timestep_study.py``), with the compiled kernel. Each round steps every system for the same simulated time; the
figures are medians over the rounds, and the ratio is taken per round
(simulated seconds per wall second of hla_mj over JSBSim's), so that the
load of a shared machine cancels.

    python benchmarks/vs_jsbsim.py [--rounds 10] [--seconds 6]

Prints figures, asserts nothing.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


def jsbsim_zlt_nt():
    import jsbsim
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("ZLT-NT")
    fdm.load_ic("reset00", True)
    fdm.run_ic()
    for i in range(fdm.get_propulsion().get_num_engines()):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = 0.6
        fdm[f"propulsion/engine[{i}]/set-running"] = 1
    fdm.run()
    return fdm


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=6.0, help="simulated seconds a round")
    args = ap.parse_args()
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)      # JSBSim prints its start-up banner
        saved = os.dup(1)
        os.dup2(devnull, 1)
        try:
            fdm = jsbsim_zlt_nt()
        finally:
            os.dup2(saved, 1)
    except ImportError:
        print("jsbsim is not installed: pip install \".[bench]\"", file=sys.stderr)
        return 1
    from hla_mj.cli.bench import prepare
    ships = {c: prepare(c, "native") for c in ("unloaded", "loaded", "slung")}
    dt_j = fdm.get_delta_t()
    n_j = int(round(args.seconds / dt_j))
    per = {"JSBSim ZLT-NT": [], **{f"hla_mj {c}": [] for c in ships}}
    ratios = {c: [] for c in ships}
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        for _ in range(n_j):
            fdm.run()
        wj = time.perf_counter() - t0
        per["JSBSim ZLT-NT"].append((wj / n_j, dt_j))
        for c, ship in ships.items():
            dt = ship.model.opt.timestep
            n = int(round(args.seconds / dt))
            start = ship.get_state()
            t0 = time.perf_counter()
            ship.step(n)
            w = time.perf_counter() - t0
            ship.set_state(start)
            per[f"hla_mj {c}"].append((w / n, dt))
            ratios[c].append(wj / w)        # same simulated time: sim-s per wall-s ratio
    import jsbsim
    import mujoco
    print(f"JSBSim {jsbsim.__version__}, MuJoCo {mujoco.__version__}; {args.rounds} interleaved rounds "
          f"of {args.seconds:g} simulated s")
    print(f"{'system':22s} {'dt s':>8s} {'us/step':>9s} {'sim s / wall s':>15s} {'ratio to JSBSim':>16s}")
    for label, rows in per.items():
        us = statistics.median(r[0] for r in rows) * 1e6
        dt = rows[0][1]
        c = label.replace("hla_mj ", "")
        ratio = f"{statistics.median(ratios[c]):16.2f}" if c in ratios else f"{1.0:16.2f}"
        print(f"{label:22s} {dt:8.5f} {us:9.1f} {dt / (us * 1e-6):15.0f} {ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
