"""Benchmark: many vehicles in one process, stepped by ``mujoco.rollout`` on 2 threads.

Eight slung vehicles (each its own Airship: own model, own parameters in the
compiled kernel's table), trimmed at 22 to 66 ft/s, rolled out for the same
simulated time (a) by a Python loop of ``Airship.step`` one vehicle after the
other, (b) by ``mujoco.rollout`` with one thread and (c) with two threads: the
kernel runs inside MuJoCo without the GIL, routed by ``mjModel``. Checks that
(b) and (c) give the states (a) gives, bit for bit, and prints the times.

    python benchmarks/rollout_threads.py [--vehicles 8] [--seconds 5]

Prints figures, asserts only the equality.
"""
from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from mujoco import rollout


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    from hla_mj.cli.bench import prepare
    speeds = np.linspace(22.0, 66.0, args.vehicles)
    ships = [prepare("slung", "native", float(v)) for v in speeds]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = []
    for s in ships:
        x = np.zeros(mujoco.mj_stateSize(s.model, spec))
        mujoco.mj_getState(s.model, s.data, x, spec)
        x0.append(x)
    x0 = np.array(x0)
    ctrl = np.array([s.data.ctrl.copy() for s in ships])[:, None, :]
    n = int(round(args.seconds / ships[0].model.opt.timestep))
    models = [s.model for s in ships]

    t0 = time.perf_counter()
    seq = []
    for s in ships:
        s.step(n)
        x = np.zeros_like(x0[0])
        mujoco.mj_getState(s.model, s.data, x, spec)
        seq.append(x)
    t_seq = time.perf_counter() - t0
    out = {}
    for nthread in (1, 2):
        datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
        t0 = time.perf_counter()
        st, _ = rollout.rollout(models, datas, x0, np.repeat(ctrl, n, axis=1), nstep=n)
        out[nthread] = (time.perf_counter() - t0, st[:, -1])
    for k, (t, st) in out.items():
        assert np.array_equal(st, np.array(seq)), f"rollout nthread={k} differs from Airship.step"
    steps = args.vehicles * n
    print(f"{args.vehicles} slung vehicles x {n} steps ({args.seconds:g} simulated s each), "
          f"MuJoCo {mujoco.__version__}")
    print(f"{'how':36s} {'wall s':>8s} {'us/step':>8s} {'vehicle-s per wall s':>21s}")
    rows = [("Airship.step, one after the other", t_seq)] + \
           [(f"mujoco.rollout, nthread={k}", t) for k, (t, _) in out.items()]
    for label, t in rows:
        print(f"{label:36s} {t:8.3f} {t / steps * 1e6:8.1f} {args.vehicles * args.seconds / t:21.0f}")
    print("states: rollout (1 and 2 threads) equal to Airship.step, bit for bit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
