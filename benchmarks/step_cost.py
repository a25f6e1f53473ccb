"""Benchmark: microseconds per physics step, full hla_mj model against bare MuJoCo.

Runs, in one process and one run, ``mj_step`` of the same compiled MJCF
(a) without callbacks and (b) with hla_mj's callback (buoyancy, added mass,
hull, tail, rotors, propellers, parasite drag, payload and cables), for
each configuration, from a trimmed 44 ft/s state when trim is available.
Also times the force models alone, batched over many vehicles.

    python benchmarks/step_cost.py [--steps 2000]

This is a benchmark, not a test: it prints figures and asserts nothing.
"""
from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np


def _time_steps(m, d, n: int) -> float:
    mujoco.mj_step(m, d)  # warm up
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()

    from hla_mj import Airship, load_vehicle, units
    from hla_mj.simulation.airship import _SIMS

    v = load_vehicle()
    print(f"mujoco {mujoco.__version__}, integrator {v.integrator}, dt {v.timestep} s, "
          f"{args.steps} steps each (RK4 evaluates the forces 4 times a step)")
    print(f"{'config':>14} {'bare mj_step':>14} {'hla_mj step':>14} {'ratio':>7}")
    for config in ("unloaded", "loaded", "slung"):
        ship = Airship(v, config)
        try:
            from hla_mj.analysis.trim import trim
            trim(ship, speed=44.0 * units.FT)
        except Exception as e:  # benchmark the untrimmed state rather than nothing
            print(f"  (trim failed: {e}; timing from the initial state)")
        state = ship.get_state()
        full = _time_steps(ship.model, ship.data, args.steps)
        # Same model and state, callback detached.
        _SIMS.pop(id(ship.data))
        ship.set_state(state)
        bare = _time_steps(ship.model, ship.data, args.steps)
        print(f"{config:>14} {bare:11.1f} us {full:11.1f} us {full / bare:7.1f}")

    # Force models alone, batched: N vehicles x 4 rotors in one call.
    from hla_mj.forces.rotor import rotor_forces
    from hla_mj.forces.hull import hull_forces
    rp, hp = v.components["rotor"], v.components["hull"]
    for n in (1, 100, 10000):
        vr = np.tile([13.4, 0.5, 0.3], (n, 4, 1))
        wb = np.tile([0.01, 0.02, 0.0], (n, 4, 1))
        c = np.full((n, 4), 0.12)
        z = np.zeros((n, 4))
        dirs = np.tile(v.lpu.rotor_direction, (n, 1))
        reps = max(1, 2000 // n)
        t0 = time.perf_counter()
        for _ in range(reps):
            rotor_forces(rp, vr, wb, c, z, z, dirs, v.rho)
        tr = (time.perf_counter() - t0) / reps * 1e6
        t0 = time.perf_counter()
        for _ in range(reps):
            hull_forces(hp, vr[:, 0], wb[:, 0], v.rho)
        th = (time.perf_counter() - t0) / reps * 1e6
        print(f"batch of {n:>6} vehicles: rotors {tr:9.1f} us ({tr / n:7.2f} us/vehicle), "
              f"hull {th:9.1f} us ({th / n:7.2f} us/vehicle)")


if __name__ == "__main__":
    main()
