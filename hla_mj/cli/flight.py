"""``hla-mj trim``, ``power``, ``crosswind`` and ``crossfeed``: operating points and the
performance curves, with the range parser the sweeps share.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["register_cli", "parse_range", "parse_list", "MAX_SWEEP_POINTS"]

if TYPE_CHECKING:
    import numpy as np

import math


# --------------------------------------------------------------------- CLI
def register_cli(sub) -> None:
    from hla_mj.cli import add_common
    p = sub.add_parser("trim", help="trim for a flight condition")
    add_common(p)
    p.add_argument("--speed", type=float, default=0.0, help="speed over the ground along the nose, ft/s")
    p.add_argument("--sideslip-deg", type=float, default=0.0, help="sideslip angle, deg (beta = atan(v/u))")
    p.add_argument("--climb-ft-s", type=float, default=0.0, help="rate of climb, ft/s")
    p.add_argument("--wind-ft-s", type=float, default=0.0, help="steady wind speed, ft/s")
    p.add_argument("--wind-from-deg", type=float, default=0.0,
                   help="where the wind blows from, deg relative to the nose: 0 headwind, 90 from the right")
    p.add_argument("--pitch-deg", type=float, default=0.0, help="fixed pitch attitude, deg")
    p.add_argument("--roll-deg", type=float, default=0.0, help="fixed roll attitude, deg")
    p.add_argument("--paper-convention", action="store_true",
                   help="trim without the payload's aerodynamics, as the paper's performance trims "
                        "(default: with them, as hla_mj.trim in Python); the output names it (payload_aero)")
    p.add_argument("--kernel", choices=("native", "python", "reference"), default=None,
                   help="route of the one force implementation (default: HLA_MJ_KERNEL if set, else "
                        "native, MuJoCo calling the compiled callback; python: the same compiled models "
                        "called from a Python callback, for debugging; reference: a former name of python)")
    p.add_argument("--free-controls", default="",
                   help="control points (comma-separated names, e.g. fin_elevator,fin_rudder) trimmed as "
                        "unknowns besides the six commands (the freedom to the weighted minimum norm: "
                        "hla_mj.analysis.trim)")
    p.add_argument("--hold", action="append", default=[], metavar="NAME_UNIT=VALUE",
                   help="a control point's direct input held at a value, the unit in the name: "
                        "fin_elevator_deg=2, lpu1_rotor_speed_rpm=5 (above rated); repeatable")
    p.set_defaults(func=_cmd_trim)

    p = sub.add_parser("power", help="power required against axial speed (Fig. 4)")
    add_common(p)
    p.add_argument("--speeds", default="0:160:5", help="START:STOP:STEP in ft/s")
    p.add_argument("--crossfeed", type=float, default=None, help="longitudinal crossfeed ratio, deg of cyclic per deg of propeller collective (default: the vehicle file's)")
    p.add_argument("--plot", default=None, metavar="FILE", help="write the Fig. 4 figure to this file")
    _payload_aero_flag(p)
    p.set_defaults(func=_cmd_power)

    p = sub.add_parser("crossfeed", help="power against the longitudinal crossfeed ratio at a few speeds")
    add_common(p)
    p.add_argument("--ratios", default="0:0.6:0.15", help="crossfeed ratios START:STOP:STEP, deg of cyclic per deg of "
                   "propeller collective")
    p.add_argument("--speeds", default="44,100,140", help="comma-separated speeds, ft/s")
    p.set_defaults(func=_cmd_crossfeed)

    p = sub.add_parser("crosswind", help="lateral cyclic for upright hover in a crosswind (Fig. 5)")
    add_common(p)
    p.add_argument("--winds", default="0:30:2", help="crosswinds START:STOP:STEP in ft/s")
    p.add_argument("--plot", default=None, metavar="FILE", help="write the Fig. 5 figure to this file")
    _payload_aero_flag(p)
    p.set_defaults(func=_cmd_crosswind)


def _payload_aero_flag(p) -> None:
    p.add_argument("--payload-aero", action="store_true",
                   help="include the payload's aerodynamics (default: without, the paper's performance "
                        "convention, as the Python function); the output names it (payload_aero)")


#: Most points a sweep option may ask for (each is a trim: ~0.1-1 s).
MAX_SWEEP_POINTS = 2000


def parse_range(text: str, name: str, lo: float = -math.inf, hi: float = math.inf, unit: str = "",
                max_points: int = MAX_SWEEP_POINTS) -> "np.ndarray":
    """``START:STOP:STEP`` (inclusive) as an array, checked before any work starts.

    START and STOP must be finite and in ``[lo, hi]``, STEP finite and > 0, and
    the range at most ``max_points`` long; errors name the option and what it accepts.
    """
    import numpy as np

    from hla_mj.core.validation import ParameterError, check_range
    try:
        a, b, c = (float(x) for x in str(text).split(":"))
    except ValueError:
        raise ParameterError(f"{name}: expected START:STOP:STEP (numbers), got {text!r}") from None
    check_range(a, f"{name} START", lo, hi, unit=unit)
    check_range(b, f"{name} STOP", lo, hi, unit=unit)
    check_range(c, f"{name} STEP", 0.0, math.inf, lo_open=True, unit=unit)
    if b < a:
        raise ParameterError(f"{name}: need STOP >= START, got {text!r}")
    n = int(math.floor((b - a) / c + 0.5)) + 1
    if n > max_points:
        raise ParameterError(f"{name}: {text!r} gives {n} points, more than the {max_points} accepted; "
                             f"use a larger STEP")
    return np.arange(a, b + 0.5 * c, c)[:n]


def parse_list(text: str, name: str, lo: float, hi: float, unit: str = "",
               max_points: int = MAX_SWEEP_POINTS) -> list:
    """Comma-separated finite numbers in ``[lo, hi]``."""
    from hla_mj.core.validation import ParameterError, check_range
    try:
        vals = [float(x) for x in str(text).split(",")]
    except ValueError:
        raise ParameterError(f"{name}: expected comma-separated numbers ({unit}), got {text!r}") from None
    if len(vals) > max_points:
        raise ParameterError(f"{name}: {len(vals)} values, more than the {max_points} accepted")
    return [check_range(v, f"{name}[{i}]", lo, hi, unit=unit) for i, v in enumerate(vals)]


def _write_plot(fn, curves, path) -> None:
    """Write a figure; an OS error (disk full, folder gone) is the option's error."""
    from hla_mj.core.validation import ParameterError
    try:
        fn(curves, path)
    except OSError as e:
        raise ParameterError(f"--plot: cannot write {path} ({e.strerror or e}); the results are printed above") from None


def _check_plot(path) -> None:
    """A --plot file must be writable before the sweep runs."""
    if path:
        from hla_mj.core.outputs import check_writable_file
        check_writable_file(path, "--plot")


def _cmd_trim(args) -> int:
    from hla_mj.analysis.trim import trim
    from hla_mj.cli import print_result
    from hla_mj.core import units
    from hla_mj.core.validation import check_range
    from hla_mj.simulation.airship import Airship
    from hla_mj.vehicle.definition import load_vehicle
    check_range(args.speed, "--speed", -50.0, 250.0, unit="ft/s")
    check_range(args.sideslip_deg, "--sideslip-deg", -89.0, 89.0, unit="deg")
    check_range(args.climb_ft_s, "--climb-ft-s", -100.0, 100.0, unit="ft/s")
    check_range(args.wind_ft_s, "--wind-ft-s", 0.0, 100.0, unit="ft/s")
    check_range(args.wind_from_deg, "--wind-from-deg", -360.0, 360.0, unit="deg")
    check_range(args.pitch_deg, "--pitch-deg", -90.0, 90.0, unit="deg")
    check_range(args.roll_deg, "--roll-deg", -90.0, 90.0, unit="deg")
    import os
    v = load_vehicle(args.vehicle)
    ship = Airship(v, args.config, kernel=args.kernel or os.environ.get("HLA_MJ_KERNEL") or "native")
    ship.payload_aero = not args.paper_convention
    free = [n.strip() for n in args.free_controls.split(",") if n.strip()]
    try:
        op = trim(ship, speed=args.speed * units.FT, sideslip=math.radians(args.sideslip_deg),
                  climb=args.climb_ft_s * units.FT, wind_speed=args.wind_ft_s * units.FT,
                  wind_from=math.radians(args.wind_from_deg), theta=math.radians(args.pitch_deg),
                  phi=math.radians(args.roll_deg), free_controls=free, held_controls=_held(args.hold))
        print_result({**op.summary(), "payload_aero": ship.payload_aero, "kernel": ship.kernel}, args.json)
    finally:
        ship.close()
    return 0


def _held(items) -> dict:
    """``--hold NAME_UNIT=VALUE`` items as ``{name: SI value}`` (deg for the LPU controls and
    fins, rpm above rated for the speeds; hla_mj.analysis.trim.held_controls_from_paper)."""
    from hla_mj.analysis.trim import held_controls_from_paper
    from hla_mj.core.validation import ParameterError
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        try:
            x = float(val)
        except ValueError:
            x = None
        if not sep or x is None:
            raise ParameterError(f"--hold {item!r}: expected NAME_deg=VALUE or NAME_rpm=VALUE")
        out.update(held_controls_from_paper({key.strip(): x}, f"--hold {item!r}"))
    return out


def _cmd_power(args) -> int:
    from hla_mj.analysis.performance import power_curve
    from hla_mj.cli import print_result
    from hla_mj.vehicle.definition import load_vehicle
    sp = parse_range(args.speeds, "--speeds", -50.0, 250.0, "ft/s")
    if args.crossfeed is not None:
        from hla_mj.core.validation import check_range
        check_range(args.crossfeed, "--crossfeed", 0.0, 5.0)
    _check_plot(args.plot)
    pc = power_curve(load_vehicle(args.vehicle), args.config, sp, crossfeed=args.crossfeed,
                     payload_aero=args.payload_aero, show_progress=None if not args.json else False)
    print_result(pc.summary(), args.json)      # the results first: a failing plot cannot lose them
    if args.plot:
        from hla_mj.analysis.plots import plot_power
        _write_plot(plot_power, [pc], args.plot)
    return 0


def _cmd_crossfeed(args) -> int:
    from hla_mj.analysis.performance import crossfeed_sweep
    from hla_mj.cli import print_result
    from hla_mj.vehicle.definition import load_vehicle
    ratios = parse_range(args.ratios, "--ratios", 0.0, 5.0)
    speeds = parse_list(args.speeds, "--speeds", -50.0, 250.0, "ft/s")
    res = crossfeed_sweep(load_vehicle(args.vehicle), args.config, ratios, speeds,
                          show_progress=None if not args.json else False)
    if args.json:
        print_result(res, True)
        return 0
    from hla_mj.cli.text import render, table
    head = {k: v for k, v in res.items() if k not in ("power_hp", "rotor_power_hp", "propeller_power_hp",
                                                      "ratios", "speeds_ft_s", "best_ratio", "failures")}
    print(render(head))
    for key in ("power_hp", "rotor_power_hp", "propeller_power_hp"):
        print(f"{key} (rows: speed, ft/s; columns: crossfeed ratio):")
        print(table([[s, *row] for s, row in zip(res["speeds_ft_s"], res[key])],
                    ["speed_ft_s", *(f"{r:g}" for r in res["ratios"])], "  "))
    print(render({"best_ratio": dict(zip((f"{s:g}_ft_s" for s in res["speeds_ft_s"]), res["best_ratio"])),
                  "failures": res["failures"]}))
    return 0


def _cmd_crosswind(args) -> int:
    from hla_mj.analysis.performance import crosswind_curve
    from hla_mj.cli import print_result
    from hla_mj.vehicle.definition import load_vehicle
    w = parse_range(args.winds, "--winds", 0.0, 200.0, "ft/s")
    _check_plot(args.plot)
    cc = crosswind_curve(load_vehicle(args.vehicle), args.config, w, payload_aero=args.payload_aero,
                         show_progress=None if not args.json else False)
    print_result(cc.summary(), args.json)
    if args.plot:
        from hla_mj.analysis.plots import plot_crosswind
        _write_plot(plot_crosswind, [cc], args.plot)
    return 0
