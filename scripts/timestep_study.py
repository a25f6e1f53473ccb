"""Time-step accuracy study: every example experiment at a step against a quarter of it.

Issue 18's rule for the default time step: it may change only if every example
experiment stays within 0.5 % of the same run at a quarter of the step. This
script is that measurement. Each example (both ends of a batch) runs twice, at
``--dt`` and at ``--dt / 4``, the same physics otherwise: examples that set their
own ``timestep_s`` (the moored ones) are studied at their own step. The ground
contact's and the mast coupling's time constants are physical here, so both runs
must resolve them: MuJoCo raises a time constant below two steps to two steps,
and the script refuses a step whose runs would differ by that clamp instead of
by integration error.

The measure, per recorded channel: the largest difference over the run divided
by that channel's largest excursion from its initial value in the fine run (a
response's size, not its offset: the altitude's 1000 ft does not dilute an error
in its 10 ft excursion), or by one of its units (1 deg, 1 ft/s, 1 lb) when the
excursion is smaller. A case passes when its worst channel is within
``--tolerance`` (0.005).

    python scripts/timestep_study.py --dt 0.025 [--only NAME,...] [--json FILE]

Prints one line a case and the worst of all; exits 1 if any case misses.
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "experiments"


def cases() -> list[tuple[str, dict]]:
    """Every example experiment file; a batch by its first and last run."""
    from hla_mj.experiments.batch import folder_cases
    return folder_cases(EXAMPLES)


def has_contact(d: dict) -> bool:
    """Whether the run models ground contact (then its step is ``[ground] timestep_s``)."""
    v = d.get("vehicle", {})
    return v.get("config") == "moored" or bool(v.get("ground_contact", False))


def table(d: dict) -> str:
    """The vehicle-file table whose ``timestep_s`` sets the run's step."""
    return "ground" if has_contact(d) else "simulation"


def own_step(d: dict) -> float | None:
    """The ``timestep_s`` an example sets for itself, or None."""
    return d.get("vehicle", {}).get("overrides", {}).get(table(d), {}).get("timestep_s")


def run(d: dict, dt: float):
    """The recording of experiment ``d`` with the physics step ``dt``."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    d = copy.deepcopy(d)
    d.pop("video", None)
    d.pop("plots", None)
    veh = d.setdefault("vehicle", {})
    ov = veh.setdefault("overrides", {})
    ov.setdefault(table(d), {})["timestep_s"] = dt
    return run_experiment(experiment_from_dict(d, base_dir=EXAMPLES), video=False).recording


def error(coarse, fine) -> tuple[float, str]:
    """Worst channel difference over the fine run's excursion (floor: one unit)."""
    if coarse.names != fine.names or coarse.n != fine.n:
        raise ValueError(f"recordings differ in shape: {coarse.n} rows against {fine.n}")
    worst, where = 0.0, ""
    for i, name in enumerate(fine.names):
        x, y = coarse.data[:coarse.n, i], fine.data[:fine.n, i]
        if name in ("time_s", "t_s"):
            continue
        den = max(np.abs(y - y[0]).max(), 1.0)
        e = float(np.abs(x - y).max() / den)
        if e > worst:
            worst, where = e, name
    return worst, where


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, required=True,
                    help="the free-flight step studied, s (runs with ground contact: the vehicle "
                         "file's [ground] timestep_s)")
    ap.add_argument("--tolerance", type=float, default=0.005)
    ap.add_argument("--only", default=None, help="comma-separated case names")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args()
    from hla_mj.vehicle.definition import load_vehicle
    veh = load_vehicle()
    ground = veh.toml.get("ground", {})
    contact_tc = ground.get("contact_time_constant_s", 0.02)
    steps = {"simulation": args.dt, "ground": ground.get("timestep_s", args.dt)}
    only = None if args.only is None else set(args.only.split(","))
    rows, ok = [], True
    print(f"time-step study: each example at its step and at a quarter of it; tolerance {args.tolerance:g}")
    print(f"{'case':58s} {'dt s':>8s} {'worst':>9s}  channel")
    for name, d in cases():
        if only is not None and name not in only and name.split(":")[0] not in only:
            continue
        dt = float(own_step(d) or steps[table(d)])
        tc = None if not has_contact(d) else d.get("vehicle", {}).get("overrides", {}).get("ground", {}).get("contact_time_constant_s",
                                                                                contact_tc)
        if tc is not None and tc < 2.0 * dt - 1e-12:
            print(f"{name}: the ground contact's time constant {tc:g} s is below two steps of {dt:g} s; "
                  f"MuJoCo would clamp it, so the two runs would not share their physics", file=sys.stderr)
            return 2
        t0 = time.perf_counter()
        e, where = error(run(d, dt), run(d, dt / 4.0))
        passed = e <= args.tolerance
        ok &= passed
        rows.append({"case": name, "timestep_s": dt, "worst": e, "channel": where, "within": passed,
                     "wall_s": time.perf_counter() - t0})
        print(f"{name:58s} {dt:8.4g} {e:9.2e}  {where}{'' if passed else '   OUTSIDE'}", flush=True)
    worst = max(rows, key=lambda r: r["worst"]) if rows else None
    if worst:
        print(f"worst: {worst['case']} {worst['channel']} {worst['worst']:.2e} "
              f"({'within' if ok else 'outside'} {args.tolerance:g})")
    if args.json:
        Path(args.json).write_text(json.dumps({"dt_s": args.dt, "tolerance": args.tolerance, "cases": rows},
                                              indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
