"""The control mixing selection study's table (issue 27), as markdown.

Runs :func:`hla_mj.analysis.mixing.mixing_selection` (the 16-control mixer against the fins
added at speed, each re-trimmed) and prints the table the reproduce section shows;
``--json PATH`` keeps the rows. A few seconds.

    python scripts/mixing_selection.py [--speeds 0,44,80,110,140] [--json out.json]
"""
from __future__ import annotations

import argparse
import json

from hla_mj.analysis.mixing import mixing_selection, selection_table
from hla_mj.paper.report import _md_table as md_table
from hla_mj.paper.interference_mixing import margin_cell, short_control
from hla_mj.vehicle.definition import load_vehicle


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="0,44,80,110,140", help="speeds, ft/s (comma list)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    a = ap.parse_args(argv)
    failed = {}
    rows = selection_table(mixing_selection(load_vehicle(), speeds_ft_s=tuple(float(x) for x in a.speeds.split(",")),
                                            failed=failed))
    print(md_table(["config", "V, ft/s", "mixer", "power, hp", "elevator, deg", "pitch cmd, deg",
                    "tightest at trim (deg)", "heave + / -, ft/s^2", "pitch + / -, deg/s^2",
                    "yaw + / -, deg/s^2", "roll + / -, deg/s^2", "surge + / -, ft/s^2"],
                   [[x["config"], f"{x['speed_ft_s']:.0f}", x["mixer"], f"{x['power_hp']:.0f}",
                     f"{x['elevator_deg']:.2f}", f"{x['pitch_command_deg']:.2f}",
                     f"{short_control(x['tightest'])} ({x['tightest_margin_deg']:.2f})"]
                    + [margin_cell(x, c) for c in ("heave", "pitch", "yaw", "roll", "surge")] for x in rows]))
    for k, v in failed.items():
        print(f"failed: {k}: {v}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"rows": rows, "failed": failed}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
