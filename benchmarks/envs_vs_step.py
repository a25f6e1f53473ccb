"""Benchmark: the Gymnasium environments' steps per second against ``Airship.step``.

One process, interleaved rounds (the load of a shared machine cancels in the ratios):
(a) ``Airship.step(n)`` of a slung ship at hover, n physics steps = one agent step
(0.1 s of flight); (b) ``StationKeepingEnv.step`` (the same physics plus the action,
the observation and the reward; turbulence on); (c) the vector env stepping
``--vehicles`` ships by a Python loop over the single environments' ``step``
(``batched=False``) and (d) by one compiled call for all the vehicles' physics
(``hla_mj.simulation.batch.step_ships``, the default), and (e) the same on two threads,
per vehicle. Figures are medians
over the rounds; ratios are each round's against the same round's ``Airship.step``.

    python benchmarks/envs_vs_step.py [--rounds 5] [--steps 200] [--vehicles 8]

Prints figures, asserts nothing.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200, help="agent steps per round and system")
    ap.add_argument("--vehicles", type=int, default=8)
    args = ap.parse_args()
    import gymnasium as gym

    import hla_mj.envs
    env = gym.make("hla_mj/StationKeeping-v0").unwrapped
    env.reset(seed=0)
    ship = env.ship
    n_sub = env.n_sub
    venv = hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", args.vehicles)
    venv.reset(seed=0)
    vthr = hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", args.vehicles, threads=2)
    vthr.reset(seed=0)
    vloop = hla_mj.envs.make_vector_env("hla_mj/StationKeeping-v0", args.vehicles, batched=False)
    vloop.reset(seed=0)
    assert venv.batched and not vloop.batched
    zero = np.zeros(6, dtype=np.float32)
    zv = np.zeros((args.vehicles, 6), dtype=np.float32)
    raw, one, vec, loop, thr = [], [], [], [], []
    for _ in range(args.rounds):
        env.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            ship.step(n_sub)
        raw.append(args.steps / (time.perf_counter() - t0))
        env.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            env.step(zero)
        one.append(args.steps / (time.perf_counter() - t0))
        vloop.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            vloop.step(zv)
        loop.append(args.steps * args.vehicles / (time.perf_counter() - t0))
        venv.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            venv.step(zv)
        vec.append(args.steps * args.vehicles / (time.perf_counter() - t0))
        vthr.reset(seed=1)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            vthr.step(zv)
        thr.append(args.steps * args.vehicles / (time.perf_counter() - t0))
    th = statistics.median(thr)
    ratio_t = statistics.median(a / b for a, b in zip(thr, raw))
    r, o, lp, v = (statistics.median(x) for x in (raw, one, loop, vec))
    ratio_o = statistics.median(a / b for a, b in zip(one, raw))
    ratio_l = statistics.median(a / b for a, b in zip(loop, raw))
    ratio_v = statistics.median(a / b for a, b in zip(vec, raw))
    ratio_vl = statistics.median(a / b for a, b in zip(vec, loop))
    dt = float(ship.model.opt.timestep)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.1f}; agent step {n_sub} x {dt:g} s = {n_sub * dt:g} s of flight")
    print(f"Airship.step({n_sub})            {r:8.0f} agent steps/s  ({r * n_sub * dt:6.0f} x real time)")
    print(f"StationKeepingEnv.step        {o:8.0f} agent steps/s  ratio to Airship.step {ratio_o:.2f}")
    print(f"vector env, {args.vehicles} vehicles, Python loop, per vehicle {lp:8.0f} agent steps/s  "
          f"ratio {ratio_l:.2f}")
    print(f"vector env, {args.vehicles} vehicles, batched,     per vehicle {v:8.0f} agent steps/s  "
          f"ratio {ratio_v:.2f}  (to the Python loop {ratio_vl:.2f})")
    print(f"vector env, {args.vehicles} vehicles, batched, 2 threads, per vehicle {th:8.0f} agent steps/s  "
          f"ratio {ratio_t:.2f}")
    vthr.close()
    vloop.close()
    venv.close()
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
