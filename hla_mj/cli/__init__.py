"""``hla-mj``: the command line over hla_mj's Python API.

Each subcommand is a thin wrapper: what it prints, a few lines of Python
give too (see the README). Keys of JSON output name their units.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from hla_mj.vehicle.definition import CONFIGURATIONS

__all__ = ["main"]


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o).__name__)


def _print(obj, as_json: bool) -> None:
    if as_json:
        print(json.dumps(obj, indent=2, default=_json_default))
        return
    for k, val in obj.items():
        if isinstance(val, dict):
            print(f"{k}:")
            for k2, v2 in val.items():
                print(f"  {k2}: {_fmt(v2)}")
        else:
            print(f"{k}: {_fmt(val)}")


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return json.dumps(v, default=_json_default)
    return str(v)


def add_common(p: argparse.ArgumentParser, json_flag: bool = True) -> None:
    """The options every vehicle subcommand takes."""
    p.add_argument("--vehicle", default=None, help="vehicle TOML file (default: the built-in BQR)")
    p.add_argument("--config", default="unloaded", choices=CONFIGURATIONS)
    if json_flag:
        p.add_argument("--json", action="store_true", help="print JSON")


def print_result(obj, as_json: bool) -> None:
    """Print a result dict as JSON or as indented text."""
    _print(obj, as_json)


def _cmd_info(args) -> int:
    from hla_mj.analysis.info import vehicle_info
    from hla_mj.vehicle.definition import load_vehicle
    print_result(vehicle_info(load_vehicle(args.vehicle), args.config), args.json)
    return 0


def _register_info(sub) -> None:
    p = sub.add_parser("info", help="vehicle properties (weights, buoyancy, c.g., inertia, added mass)")
    add_common(p)
    p.set_defaults(func=_cmd_info)


#: Modules that add subcommands: each has ``register_cli(subparsers)``.
SUBCOMMAND_MODULES = (
    "hla_mj.cli.flight",
    "hla_mj.cli.modes",
    "hla_mj.cli.experiments",
    "hla_mj.cli.campaign",
    "hla_mj.cli.reproduce",
)


def build_parser() -> argparse.ArgumentParser:
    import importlib
    ap = argparse.ArgumentParser(prog="hla-mj", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    _register_info(sub)
    for mod in SUBCOMMAND_MODULES:
        importlib.import_module(mod).register_cli(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from hla_mj.analysis.trim import TrimError
    from hla_mj.core.validation import ParameterError
    try:
        return int(args.func(args) or 0)
    except (ParameterError, TrimError) as e:
        print(f"hla-mj: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
