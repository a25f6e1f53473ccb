"""Each interference model's effect on Fig. 4, Table 2 line a and Fig. 8 (issue 27).

Runs :func:`hla_mj.paper.interference_mixing.with_without` with the four cases of
``INTERFERENCE_CASES`` (without; the hull's flow alone; the rotor wakes alone; both, as
``[interference] enabled = true``) and prints the tables; ``--json PATH`` keeps them.

    python scripts/interference_effects.py [--speeds 0,20,40,60,80,100,120,140] [--json out.json]
"""
from __future__ import annotations

import argparse
import json

from hla_mj.paper.interference_mixing import INTERFERENCE_CASES, with_without
from hla_mj.vehicle.definition import load_vehicle


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="0,20,40,60,80,100,120,140", help="Fig. 4 speeds, ft/s (comma list)")
    ap.add_argument("--json", default=None, help="write the results to this file")
    a = ap.parse_args(argv)
    speeds = tuple(float(x) for x in a.speeds.split(","))
    r = with_without(load_vehicle(), cases=INTERFERENCE_CASES, speeds=speeds)
    tags = list(INTERFERENCE_CASES)
    for cfg, d in r["fig4"].items():
        print(f"Fig. 4 {cfg}: power, hp at", ", ".join(f"{s:g}" for s in d["speeds_ft_s"]), "ft/s; max speed ft/s")
        for t in tags:
            p = " ".join("-" if x is None else f"{x:7.0f}" for x in d[t]["power_hp"])
            print(f"  {t:11s} {p}   {d[t]['max_speed_ft_s']}")
    print("Table 2 line a:", "mode quantity paper", *tags)
    for x in r["table2_a"]:
        print(f"  {x['mode']:24s} {x['quantity']:12s} {x['paper']!s:8s}", *(f"{x[t]:.4g}" if x[t] is not None else "-" for t in tags))
    print("Fig. 8 open loop, peak change:", *r["fig8"][tags[0]])
    for t in tags:
        print(f"  {t:11s}", *(f"{x:.4g}" for x in r["fig8"][t].values()))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(r, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
