"""Hover to 100 ft/s and back with the container slung, under the scheduled FCS: the largest
attitude and altitude excursions and the payload's swing.

    python examples/slung_accelerate.py --out acc            # the installed example file
    python examples/slung_accelerate.py my_accelerate.toml --out acc --quick

Runs the experiment file (hla_mj.run_experiment), then reports from its recording: the
peak change from trim of phi, theta, psi and of the altitude, and the payload's swing
under the hull (fore-aft and lateral offset of its c.g. from the hanging trim place, in
ft, and as an angle from the vertical through the hull c.v.). ``--quick`` flies the same
file to 10 ft/s and back in 30 s (a check that the script runs).
"""
import argparse
import json
import math
import tomllib
from pathlib import Path

import numpy as np

import hla_mj
from hla_mj.experiments.examples import resolve_input
from hla_mj.experiments.experiment import experiment_from_dict


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("experiment", nargs="?", default="slung_accelerate",
                    help="the experiment: a TOML file, or an installed example's name")
    ap.add_argument("--out", default="slung_accelerate", help="run folder")
    ap.add_argument("--quick", action="store_true", help="to 10 ft/s and back in 30 s")
    args = ap.parse_args()
    path = resolve_input(args.experiment)
    d = tomllib.loads(path.read_text())
    if args.quick:
        d["experiment"]["duration_s"] = 30.0
        for r, (start, change) in zip(d["controller"]["references"], ((1.0, 10.0), (15.0, -10.0))):
            r.update(start_s=start, duration_s=10.0, change_ft_s=change)
    exp = experiment_from_dict(d, base_dir=path.parent)
    res = hla_mj.run_experiment(exp, args.out, overwrite=True, progress=False)
    rec = res.recording
    col = {n: rec.data[:rec.n, i] for i, n in enumerate(rec.names)}

    def peak(name):
        x = col[name]
        return float(np.max(np.abs(x - x[0])))
    dx = col["payload_x_rel_ft"] - col["payload_x_rel_ft"][0]
    dy = col["payload_y_rel_ft"] - col["payload_y_rel_ft"][0]
    z = col["payload_z_rel_ft"]
    swing = np.degrees(np.arctan2(np.hypot(dx, dy), z))
    out = {"completed": res.completed, "max_airspeed_ft_s": float(col["airspeed_ft_s"].max()),
           "attitude_excursion_deg": {k: peak(f"{k}_deg") for k in ("phi", "theta", "psi")},
           "altitude_excursion_ft": peak("h_ft"),
           "payload_swing": {"fore_aft_ft": float(np.max(np.abs(dx))), "lateral_ft": float(np.max(np.abs(dy))),
                             "angle_deg": float(swing.max())}}
    print(json.dumps(out, indent=2))
    (Path(args.out) / "excursions.json").write_text(json.dumps(out, indent=2))
    return 0 if res.completed and math.isfinite(out["altitude_excursion_ft"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
