"""``hla-mj simulate`` and ``hla-mj channels``: run an experiment file (or a batch) and
list the channels a configuration records.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

__all__ = ["register_cli"]


# ---------------------------------------------------------------------------- command line
def _cmd_simulate(args) -> int:
    from hla_mj.cli import print_result
    from hla_mj.experiments.batch import expand_batch, run_batch
    from hla_mj.experiments.examples import resolve_input
    from hla_mj.experiments.experiment import _read_toml, experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    files = [resolve_input(f, "experiment") for f in args.experiments]
    cases = []
    for f in files:
        tbl = _read_toml(f)
        for name, t in expand_batch(tbl, f.stem):
            if args.video == "hd":
                t = {**t, "video": {**t.get("video", {}), "preset": "hd"}}
            cases.append((name, t, f.resolve().parent))
    out = Path(args.out)
    from hla_mj.core.outputs import check_folder_kind
    check_folder_kind(out, "simulate" if len(cases) == 1 else "batch")
    video = True if args.video else None
    if args.jobs is not None and args.jobs < 1:
        from hla_mj.core.validation import ParameterError
        raise ParameterError(f"--jobs: expected an integer >= 1, got {args.jobs}")
    if len(cases) == 1:
        name, t, base = cases[0]
        exp = experiment_from_dict(t, base_dir=base, name_default=name)
        res = run_experiment(exp, out, video=video, progress=None if not args.no_progress else False,
                             overwrite=args.overwrite, on_event=_print_event)
        s = res.summary
        brief = {"experiment": s["experiment"], "stop_reason": s["stop_reason"], "out": str(out),
                 "wall_time_s": round(s["wall_time_s"], 2), "warnings": s["warnings"],
                 "peak_abs_delta": {k: v["peak_abs_delta"] for k, v in s["channels"].items()
                                    if k != "t_s" and k in ("theta_deg", "q_deg_s", "airspeed_ft_s",
                                                            "hdot_ft_s", "phi_deg", "psi_deg")}}
        if "video" in res.files:
            v = s.get("video", {})
            brief["video"] = res.files["video"]
            brief["video_render_time_s"] = round(v.get("render_time_s", float("nan")), 1)
        brief["events"] = s.get("events", [])
        print_result(brief, args.json)
        if not args.json:
            print(_summary_line(s, out))
        from hla_mj.cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_STOPPED
        if res.stop_reason.startswith("interrupted"):     # Ctrl-C or SIGTERM: the data are kept
            print(f"hla-mj simulate: {res.stop_reason}; {out} holds what was recorded", file=sys.stderr)
            return EXIT_INTERRUPTED
        return EXIT_OK if res.completed else EXIT_STOPPED
    for name, t, base in cases:   # validate every case before starting any
        experiment_from_dict(t, base_dir=base, name_default=name)
    from hla_mj.core.outputs import check_writable_dir, safe_child
    check_writable_dir(out, "--out")
    for name, _, _ in cases:
        safe_child(out, name, f"batch case name {name!r}")
    status = run_batch(cases, out, jobs=args.jobs, video=video, scheduler=args.scheduler,
                       overwrite=args.overwrite)
    print_result({"cases": len(status), "completed": sum(s["completed"] for s in status),
                  "out": str(out), "status": {s["name"]: s["stop_reason"] for s in status}}, args.json)
    return 0 if all(s["completed"] for s in status) else 3


def _event_text(e: dict) -> str:
    extra = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in e.items()
                      if k not in ("t_s", "event"))
    return f"t = {e['t_s']:8.2f} s  {e['event']}" + (f" ({extra})" if extra else "")


def _print_event(e: dict) -> None:
    """One event (lift-off, touchdown, release, ...) on stderr as it happens, above the
    progress bar when one is shown."""
    from tqdm import tqdm
    tqdm.write(_event_text(e), file=sys.stderr)


def _summary_line(s: dict, out) -> str:
    """The run in one line: how it ended, the simulated and wall time, the events, the folder."""
    ev = s.get("events", [])
    names = ", ".join(f"{e['event']} {e['t_s']:.1f} s" for e in ev)
    t_end = s.get("t_end_s", s.get("duration_s"))
    t_txt = f" at t = {t_end:g} s" if isinstance(t_end, (int, float)) and "t =" not in s["stop_reason"] else ""
    return (f"{s['experiment']}: {s['stop_reason']}{t_txt}, wall {s['wall_time_s']:.1f} s; "
            f"{len(ev)} event{'s' if len(ev) != 1 else ''}{': ' + names if ev else ''}; "
            f"written to {out}")


def _cmd_channels(args) -> int:
    from hla_mj.experiments.recorder import Catalogue
    from hla_mj.simulation.airship import Airship
    from hla_mj.vehicle.definition import load_vehicle
    ship = Airship(load_vehicle(args.vehicle), args.config)
    try:
        cat = Catalogue(ship)
        names = cat.select(args.pattern) if args.pattern else cat.names()
        if args.json:
            print(json.dumps([r for r in cat.table() if r["name"] in set(names)], indent=2))
        else:
            for r in cat.table():
                if r["name"] in set(names):
                    print(f"{r['name']:<42} {r['unit']:<8} {r['description']}")
            print(f"({len(names)} of {len(cat)} channels)", file=sys.stderr)
    finally:
        ship.close()
    return 0


def register_cli(sub) -> None:
    """Add ``simulate`` and ``channels`` to the ``hla-mj`` command line."""
    from hla_mj.cli import add_common
    p = sub.add_parser("simulate", help="run experiment file(s): trim, inputs, gusts, record, plots, video")
    p.add_argument("experiments", nargs="+", help="experiment TOML file(s) or installed example "
                   "name(s) (hla-mj examples); several, or a [batch] grid, run in parallel, one folder each under --out")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--video", nargs="?", const="quick", default=None, choices=("quick", "hd"),
                   help="also write video.mp4: 'quick' (640x360, 15 frame/s: 60 s of flight in under "
                        "a minute on two cores) or 'hd' (1280x720, 30 frame/s, about ten times the cost); "
                        "an experiment's [video] table overrides either")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier run in --out (else refused)")
    p.add_argument("--jobs", type=int, default=None,
                   help="worker processes for batches, on an embedded Dask cluster (default: cores)")
    p.add_argument("--scheduler", default=None,
                   help="run a batch on an existing Dask cluster, tcp://host:port (as hla-mj campaign)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_simulate)
    q = sub.add_parser("channels", help="list the recordable channels (name, unit, description)")
    add_common(q)
    q.add_argument("pattern", nargs="*", help="names, glob patterns or groups (default: all)")
    q.set_defaults(func=_cmd_channels)
