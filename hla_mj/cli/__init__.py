"""``hla-mj``: the command line over hla_mj's Python API.

Each subcommand is a thin wrapper: what it prints, a few lines of Python
give too (see the README). Keys of JSON output name their units.
"""
from __future__ import annotations

import argparse
import errno
import json
import sys
from pathlib import Path

import numpy as np

from hla_mj.core.outputs import DISK_ERRNOS
from hla_mj.vehicle.definition import CONFIGURATIONS

__all__ = ["main"]


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(type(o).__name__)


def _finite_or_none(o):
    """A copy of a result with every non-finite float as None (JSON null): JSON has no NaN."""
    if isinstance(o, dict):
        return {k: _finite_or_none(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite_or_none(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite_or_none(o.tolist())
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    return o


def _print(obj, as_json: bool) -> None:
    if as_json:
        print(json.dumps(_finite_or_none(obj), indent=2, default=_json_default, allow_nan=False))
        return
    from hla_mj.cli.text import render
    print(render(obj))


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Descriptions and examples as written; every option's default shown."""

    def _get_help_string(self, action):
        h = action.help or ""
        if "default" in h or action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return h
        return h + " (default: %(default)s)"


def add_common(p: argparse.ArgumentParser, json_flag: bool = True) -> None:
    """The options every vehicle subcommand takes."""
    p.add_argument("--vehicle", default=None, metavar="FILE",
                   help="vehicle TOML file, may extend another (default: the built-in BQR)")
    p.add_argument("--config", default="unloaded", choices=CONFIGURATIONS,
                   help="vehicle configuration (unloaded: hull and LPUs; loaded: payload rigid; slung: payload "
                        "on its cables; payload-only: payload under a held hull; the others: README)")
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
    p = sub.add_parser("info", help="vehicle properties (weights, buoyancy, c.g., inertia, added mass)",
                       description="Weights, buoyancy, c.g., inertia, added mass, hover power and the "
                                   "control effectiveness of the six commands.")
    add_common(p)
    p.set_defaults(func=_cmd_info)


#: Modules that add subcommands: each has ``register_cli(subparsers)``.
SUBCOMMAND_MODULES = (
    "hla_mj.cli.flight",
    "hla_mj.cli.modes",
    "hla_mj.cli.experiments",
    "hla_mj.cli.campaign",
    "hla_mj.cli.reproduce",
    "hla_mj.cli.vehicle",
    "hla_mj.cli.bench",
    "hla_mj.cli.mooring",
    "hla_mj.cli.examples",
    "hla_mj.cli.linear",
)

#: One example a subcommand (shown at the end of its --help).
EXAMPLES = {
    "info": "hla-mj info --config loaded\nhla-mj info --vehicle my_airship.toml --json",
    "trim": "hla-mj trim --config loaded --speed 44\nhla-mj trim --speed 0 --wind-ft-s 8 --wind-from-deg 90",
    "power": "hla-mj power --config unloaded --plot fig4.png",
    "crossfeed": "hla-mj crossfeed --config loaded --speeds 44,100,140",
    "crosswind": "hla-mj crosswind --config loaded --plot fig5.png",
    "modes": "hla-mj modes --config unloaded --speed 44 --compare-paper\n"
             "hla-mj modes --config moored --wind-ft-s 30 --head-to-wind\n"
             "hla-mj modes --sweep 0:140:10 --plot fig6.png\nhla-mj modes --closed-loop --config slung",
    "simulate": "hla-mj simulate fig8_open_loop --out runs/fig8 --video\n"
                "hla-mj simulate my_examples/experiments/fig8_open_loop.toml --out runs/fig8",
    "channels": "hla-mj channels --config slung 'payload_*'",
    "reproduce": "hla-mj reproduce --out report\nhla-mj reproduce --out report_quick --quick",
    "campaign": "hla-mj campaign tail_trade --out runs/tail --workers 2",
    "vehicle": "hla-mj vehicle show bqr_260ft --only derived",
    "examples": "hla-mj examples\nhla-mj examples copy my_examples",
    "bench": "hla-mj bench --configs slung --kernel native\nhla-mj bench --json",
    "linearize": "hla-mj linearize --config slung --speed 44 --out slung44.mat\n"
                 "hla-mj linearize --config loaded --speed 44 --closed-loop --out loaded44_cl.npz",
    "response": "hla-mj response --config unloaded --input cmd_pitch --output theta --bode bode.png --step step.png\n"
                "hla-mj response --closed-loop --input ref_theta --output theta --step step.png --nonlinear",
    "margins": "hla-mj margins --config loaded --speed 44\nhla-mj margins --config slung --speed 100 --json",
    "moor": "hla-mj moor --wind-ft-s 30 --json\nhla-mj moor --sweep 0:60:10 --plot mast_load.png",
}


def _finish_help(sub) -> None:
    """Every subcommand: its description, an example, each option's default."""
    for name, p in sub.choices.items():
        p.formatter_class = HelpFormatter
        if p.description is None:
            p.description = next((a.help for a in sub._choices_actions if a.dest == name), None)
        if p.epilog is None and name in EXAMPLES:
            p.epilog = "example:\n" + "\n".join("  " + line for line in EXAMPLES[name].splitlines())


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (exit 2) instead of the usage block, and a "did you
    mean" for a mistyped subcommand, choice or option."""

    def parse_known_args(self, args=None, namespace=None):
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def error(self, message: str):
        hint = self._did_you_mean(message)
        self.exit(2, f"{self.prog}: error: {message}{hint} (see {self.prog} --help)\n")

    def _did_you_mean(self, message: str) -> str:
        import difflib
        import re
        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if m:
            choices = re.findall(r"'([^']*)'", m.group(2)) or [c.strip() for c in m.group(2).split(",")]
            near = difflib.get_close_matches(m.group(1), choices, n=3, cutoff=0.5)
            return f"; did you mean {' or '.join(repr(c) for c in near)}?" if near else ""
        m = re.match(r"unrecognized arguments: (.*)", message)
        if not m:
            return ""
        options = self._options_of_command()
        hints = []
        for tok in m.group(1).split():
            if tok.startswith("--"):
                near = difflib.get_close_matches(tok.split("=")[0], options, n=2, cutoff=0.6)
                if near:
                    hints.append(f"{' or '.join(near)} (for {tok.split('=')[0]})")
        return f"; did you mean {', '.join(hints)}?" if hints else ""

    def _options_of_command(self) -> list[str]:
        """The long options of the (sub)command the arguments name (this parser's own when none)."""
        p = self
        for tok in getattr(self, "_argv", []):
            sub = next((a for a in p._actions if isinstance(a, argparse._SubParsersAction)), None)
            if sub is not None and tok in sub.choices:
                p = sub.choices[tok]
        return [o for a in p._actions for o in a.option_strings if o.startswith("--")]


def build_parser() -> argparse.ArgumentParser:
    import importlib

    from hla_mj import __version__
    ap = _Parser(
        prog="hla-mj", formatter_class=HelpFormatter,
        description="Flight dynamics of heavy-lift hybrid airships on MuJoCo: the command line over "
                    "hla_mj's Python API.\nJSON keys name their units; 'hla-mj COMMAND --help' for each.",
        epilog="example:\n  hla-mj info --config loaded\n  hla-mj reproduce --out report")
    ap.add_argument("--version", action="version", version=f"hla-mj {__version__}")
    ap.add_argument("--debug", action="store_true",
                    help="show the Python traceback of every error (expected ones too)")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _register_info(sub)
    for mod in SUBCOMMAND_MODULES:
        importlib.import_module(mod).register_cli(sub)
    _finish_help(sub)
    return ap


def _resolve_vehicle_name(args) -> None:
    """``--vehicle NAME``: an installed example vehicle (hla-mj examples) when no such file exists."""
    v = getattr(args, "vehicle", None)
    if isinstance(v, str) and v and not Path(v).exists():
        from hla_mj.core.validation import ParameterError
        from hla_mj.experiments.examples import resolve_input
        try:
            args.vehicle = str(resolve_input(v, "vehicle"))
        except ParameterError:
            pass                # no such example either: load_vehicle names the missing file


#: Exit codes (the README's table): done; bad input (a file, an option, no trim); a run
#: that stopped early or a campaign with failed runs; the machine refused (a full disk,
#: an unwritable output during the work, an unreachable scheduler); interrupted (Ctrl-C
#: or SIGTERM, what was finished kept).
EXIT_OK, EXIT_BAD_INPUT, EXIT_STOPPED, EXIT_RESOURCE, EXIT_INTERRUPTED = 0, 2, 3, 4, 130
#: OSErrors that are the machine's, not a bug: no space, quota, I/O, read-only, access.
_SYSTEM_ERRNOS = DISK_ERRNOS | {errno.ENOTCONN, errno.ECONNREFUSED, errno.ETIMEDOUT}


def main(argv: list[str] | None = None) -> int:
    """Run the command line; an expected error (bad input, no trim) is one line on stderr
    and exit code 2, a bug keeps its traceback; ``--debug`` shows every traceback. Output
    into a closed pipe (``hla-mj modes | head``) ends the command quietly, exit code 0."""
    import os
    try:
        rc = _main(argv)
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        # The reader has gone: stop writing; point stdout at /dev/null so that the
        # interpreter's own flush at exit does not raise a second time.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _one_line_warnings() -> None:
    """Warnings meant for the user (a vehicle file that kept an inherited value) as one line,
    ``hla-mj: warning: ...``, without the source line Python shows."""
    import warnings
    plain = warnings.formatwarning
    if getattr(plain, "hla_mj", False):
        return

    def fmt(message, category, filename, lineno, line=None):
        if category.__name__ == "VehicleFileWarning":
            return f"hla-mj: warning: {message}\n"
        return plain(message, category, filename, lineno, line)
    fmt.hla_mj = True
    warnings.formatwarning = fmt
    from hla_mj.vehicle.definition import VehicleFileWarning
    warnings.simplefilter("once", VehicleFileWarning)     # a file loaded three times warns once


def _main(argv: list[str] | None) -> int:
    _one_line_warnings()
    args = build_parser().parse_args(argv)
    from hla_mj.analysis.trim import TrimError
    from hla_mj.core.validation import ParameterError, ResourceError
    try:
        _resolve_vehicle_name(args)
        return int(args.func(args) or 0)
    except (ParameterError, TrimError, ResourceError) as e:
        if args.debug:
            raise
        msg = " ".join(str(e).split())          # one line, whatever the message holds
        print(f"hla-mj {args.command}: error: {msg}", file=sys.stderr)
        return EXIT_RESOURCE if isinstance(e, ResourceError) else EXIT_BAD_INPUT
    except OSError as e:
        if args.debug or e.errno not in _SYSTEM_ERRNOS:
            raise
        print(f"hla-mj {args.command}: error: {e.strerror}" + (f": {e.filename}" if e.filename else ""),
              file=sys.stderr)
        return EXIT_RESOURCE
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"hla-mj {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    raise SystemExit(main())
