"""``hla-mj reproduce``: every table and figure of the paper recomputed into one report.
"""
from __future__ import annotations

import json
import sys
import time

__all__ = ["register_cli"]


# ============================================================================ CLI
def _cmd_reproduce(args) -> int:
    from hla_mj.core.outputs import check_folder_kind, check_writable_dir
    from hla_mj.core.validation import ParameterError
    from hla_mj.paper.reproduce import reproduce
    from hla_mj.vehicle.definition import load_vehicle
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError(f"--jobs: expected an integer >= 1, got {args.jobs}")
    load_vehicle(args.vehicle)                   # a bad vehicle file fails now, not in every stage
    check_folder_kind(args.out, "reproduce")     # not into a campaign's or a run's folder
    check_writable_dir(args.out, "--out")        # before minutes of work
    t0 = time.perf_counter()
    path = reproduce(args.out, quick=args.quick, show_progress=False if args.no_progress else None,
                     vehicle_path=args.vehicle, jobs=args.jobs)
    rep = json.loads((path.parent / "report.json").read_text())
    h = rep["headline"]
    print(f"wrote {path} ({time.perf_counter() - t0:.0f} s)")
    print(f"Table 2: {h['table2_cells']['within']}/{h['table2_cells']['of']} cells within tolerance; "
          f"Fig. 4: {h['fig4_speeds']['within']}/{h['fig4_speeds']['of']}; "
          f"Fig. 5: {h['fig5_crosswind']['within']}/{h['fig5_crosswind']['of']}")
    if rep["meta"]["errors"]:
        for k, e in rep["meta"]["errors"].items():
            print(f"hla-mj reproduce: part {k} failed: {e.splitlines()[0]}", file=sys.stderr)
        return 3
    return 0


def register_cli(sub) -> None:
    """Add ``hla-mj reproduce`` to the command line."""
    p = sub.add_parser("reproduce", help="run everything the paper publishes; write DIR/report.md")
    p.add_argument("--out", required=True, help="output folder (report.md, report.json, figures)")
    p.add_argument("--quick", action="store_true", help="coarser everything, for smoke tests")
    p.add_argument("--vehicle", default=None, help="vehicle TOML file (default: the built-in BQR)")
    p.add_argument("--jobs", type=int, default=None, help="parallel processes (default: cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.set_defaults(func=_cmd_reproduce)
