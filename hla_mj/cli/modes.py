"""``hla-mj modes``: named modes at a speed, the Table 2 comparison, speed sweeps (Fig. 6)
and closed-loop roots.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["register_cli"]

if TYPE_CHECKING:
    import numpy as np




#: Table 2's lines by configuration: a unloaded, b rigid payload, c and e slung, d under a held hull.
_TABLE2_LINES = {"unloaded": "a", "loaded": "b", "slung": "ce", "payload-only": "d"}


# --------------------------------------------------------------------------- CLI
def _parse_sweep(s: str) -> "np.ndarray":
    from hla_mj.cli.flight import parse_range
    return parse_range(s, "--sweep", -50.0, 250.0, "ft/s", max_points=200)


def _cmd_modes(args) -> int:
    from hla_mj.analysis.modes import analyze
    from hla_mj.analysis.sweep import speed_sweep
    from hla_mj.cli import print_result
    from hla_mj.core.validation import ParameterError, check_range
    from hla_mj.paper.table2 import _fmt, compare_table2
    from hla_mj.vehicle.definition import load_vehicle
    check_range(args.speed, "--speed", -50.0, 250.0, unit="ft/s")
    if args.dt is not None:
        check_range(args.dt, "--dt", 1e-4, 0.05, unit="s")
    bad = set(args.lines) - set("abcde")
    if not args.lines or bad:
        raise ParameterError(f"--lines: expected letters of 'abcde' (Table 2 lines), got {args.lines!r}")
    speeds = _parse_sweep(args.sweep) if args.sweep else None
    if args.plot:
        from hla_mj.core.outputs import check_writable_file
        check_writable_file(args.plot, "--plot")
    vehicle = load_vehicle(args.vehicle)
    if args.compare_paper and args.config is not None:      # --config picks Table 2's lines of it
        lines = "".join(ln for ln in args.lines if ln in _TABLE2_LINES.get(args.config, ""))
        if not lines:
            raise ParameterError(f"--config {args.config} with --compare-paper: Table 2 has no line "
                                 f"{args.lines!r} in it (lines: {_TABLE2_LINES})")
        args.lines = lines
    args.config = args.config or "unloaded"
    if args.closed_loop:
        from hla_mj.cli.linear import check_closed_loop_config
        check_closed_loop_config(args.config)
        if args.compare_paper:
            raise ParameterError("--closed-loop with --compare-paper: Table 2 holds open-loop roots only")
        if args.plot:
            raise ParameterError("--closed-loop with --plot: the Fig. 6 plot is of open-loop roots "
                                 "(the closed-loop sweep prints, or --json)")
    if args.controller is not None and not args.closed_loop:
        raise ParameterError("--controller: only with --closed-loop")
    if args.altitude_hold and not args.closed_loop:
        raise ParameterError("--altitude-hold: only with --closed-loop")
    if args.altitude_hold:
        from hla_mj.control.controller_file import load_controller
        args.controller = load_controller(args.controller, vehicle=vehicle).with_changes(altitude_hold=True)
    if args.closed_loop and args.sweep:
        from hla_mj.analysis.loops import closed_loop_sweep
        from hla_mj.cli.linear import closed_loop_sweep_text
        sw = closed_loop_sweep(speeds, args.config, vehicle=vehicle, controller=args.controller)
        if args.json:
            print_result(sw.as_dict(), True)
        else:
            print(closed_loop_sweep_text(sw.as_dict()))
        return 0
    if args.config == "moored":
        return _moored_modes(args, vehicle)
    if args.sweep:
        sw = speed_sweep(speeds, args.config, vehicle=vehicle)
        from hla_mj.paper.fig6 import fig6_trends
        res = {**sw.as_dict(), "trends": fig6_trends(sw)}   # the paper's Fig. 6 trends, checked
        if args.plot:
            from hla_mj.analysis.plots_modes import plot_fig6
            res["plot"] = str(plot_fig6(sw, args.plot))
        if args.json:
            print_result(res, True)
        else:
            from hla_mj.cli.text import sweep_table
            print(sweep_table(res))
        return 0
    if args.compare_paper:
        cmp = compare_table2(args.lines, vehicle=vehicle, speed_ft_s=args.speed)
        if args.json:
            print_result(cmp.as_dict(), True)
        else:
            print(cmp.table())
        return 0
    if args.closed_loop:
        from hla_mj.analysis.closed_loop import closed_loop_analysis
        cl = closed_loop_analysis(args.config, args.speed, vehicle=vehicle, dt=args.dt,
                                  controller=args.controller)
        res = cl.as_dict()
        note = cl.schedule_note
        if args.json:
            print_result(res, True)
        else:
            from hla_mj.cli.text import closed_loop_text
            print(closed_loop_text(res) + (f"\nnote: {note}" if note else ""))
        return 0
    from hla_mj.analysis.trim import TrimError
    try:
        an = analyze(args.config, args.speed, vehicle=vehicle, dt=args.dt, check_limits=not args.beyond_limits)
    except TrimError as e:
        raise ParameterError(f"--speed {args.speed:g}: {e}; the modes of a trim the controls cannot hold are "
                             f"not the vehicle's (--beyond-limits linearizes it anyway, flagged)") from None
    flag = _limits_flag(an.operating_point)
    if args.json:
        print_result({**an.as_dict(), **flag}, True)
    else:
        print(f"config: {an.config}  speed_ft_s: {an.speed_ft_s:g}  timestep_s: {an.timestep_s:g}")
        if flag["beyond_control_limits"]:
            print("  BEYOND THE CONTROL LIMITS (--beyond-limits): " + ", ".join(
                f"{k} {-v:.2f} deg past its limit" for k, v in flag["controls_beyond_limits_deg"].items()))
        for m in an.modes:
            extra = ""
            if m.damping_share:
                top = sorted(m.damping_share.items(), key=lambda kv: -abs(kv[1]))[:3]
                extra = "  damping: " + ", ".join(f"{k} {v:.2f}" for k, v in top)
            ratios = ", ".join(f"{k} {_fmt(v)}" for k, v in m.modal_ratios.items())
            print(f"  {m.name:24} {m.notation():>18}  {ratios}{extra}")
    return 0


def _limits_flag(op) -> dict:
    """Whether the trim linearized needs a control beyond its limit, and which, by how much
    (deg, negative: past the limit), as ``modes --sweep`` flags its points."""
    import numpy as np

    from hla_mj.core import units
    from hla_mj.forces.mixer import CONTROL_NAMES
    margin = getattr(op, "limit_margin", None)
    if margin is None:
        return {"beyond_control_limits": False, "controls_beyond_limits_deg": {}}
    over = {CONTROL_NAMES[i]: float(margin[i] / units.DEG) for i in np.flatnonzero(np.asarray(margin) < -1e-9)}
    return {"beyond_control_limits": bool(over), "controls_beyond_limits_deg": over}


def _moored_modes(args, vehicle) -> int:
    """``--config moored``: modes about a moored equilibrium (riding, or ``--head-to-wind``)."""
    from hla_mj.analysis.mooring import moored_trim
    from hla_mj.cli import print_result
    from hla_mj.core.validation import ParameterError
    if args.sweep:
        from hla_mj.analysis.plots_mooring import plot_moored_modes
        from hla_mj.cli.mooring import sweep_command
        return sweep_command(args, plot_moored_modes, vehicle=vehicle)
    if args.wind_ft_s is None:
        raise ParameterError("--wind-ft-s: required with --config moored (or --sweep, wind speeds)")
    tr = moored_trim(args.wind_ft_s, args.wind_from_deg, vehicle=vehicle)
    eq = tr.head_to_wind if args.head_to_wind else tr.riding
    if eq is None:
        raise ParameterError("--config moored: no " + ("head-to-wind" if args.head_to_wind else "stable riding")
                             + f" equilibrium at {args.wind_ft_s:g} ft/s")
    d = eq.as_dict()
    res = {"config": "moored", "wind_ft_s": args.wind_ft_s, "wind_from_deg": args.wind_from_deg,
           "equilibrium": "head_to_wind" if args.head_to_wind else "riding",
           **{k: d[k] for k in ("heading_deg", "sideslip_deg", "theta_deg", "phi_deg", "stable", "mast_load_lb")},
           "modes": d["modes"], "constraint_roots_filtered": d["constraint_roots_filtered"]}
    if args.json:
        print_result(res, True)
        return 0
    print(f"config: moored  wind_ft_s: {args.wind_ft_s:g}  {res['equilibrium']}: sideslip "
          f"{d['sideslip_deg']:+.2f} deg, {'stable' if d['stable'] else 'unstable'}; "
          f"{d['constraint_roots_filtered']} coupling roots filtered")
    for m in d["modes"]:
        txt = (f"[{m['zeta']:.3g}, {m['omega_rad_s']:.3g}]" if "omega_rad_s" in m else f"({m['inv_T_1_s']:.3g})")
        print(f"  {m['name']:24} {txt:>18}")
    return 0


def register_cli(sub) -> None:
    """Add ``hla-mj modes`` to the command line."""
    from hla_mj.cli import add_common
    p = sub.add_parser("modes", help="characteristic roots and modes (Table 2, Fig. 6)")
    add_common(p)
    p.set_defaults(config=None)   # unloaded; with --compare-paper, given: only that configuration's lines
    for a in p._actions:
        if a.dest == "config":
            a.help += " (default: unloaded; with --compare-paper, given: only its Table 2 lines)"
    p.add_argument("--speed", type=float, default=44.0, help="trimmed axial speed, ft/s")
    p.add_argument("--dt", type=float, default=None, help="physics timestep, s (roots do not depend on it)")
    p.add_argument("--beyond-limits", action="store_true",
                   help="linearize a trim that needs a control beyond its limit anyway, flagged in the text "
                        "and JSON (beyond_control_limits); default: refused, as trim refuses it")
    p.add_argument("--compare-paper", action="store_true", help="side-by-side Table 2, cells marked")
    p.add_argument("--lines", default="abcde", help="Table 2 lines for --compare-paper (a unloaded, b loaded, c/e slung, d payload-only; "
                        "--config narrows them)")
    p.add_argument("--sweep", default=None, metavar="START:STOP:STEP", help="speed sweep, ft/s (Fig. 6)")
    p.add_argument("--plot", default=None, metavar="FILE", help="with --sweep: write the Fig. 6 plot")
    p.add_argument("--closed-loop", action="store_true",
                   help="roots with the flight control system closed (hla_mj.control.fcs), same JSON")
    p.add_argument("--controller", default=None, metavar="FILE",
                   help="with --closed-loop: controller TOML (default: the vehicle's controller.toml)")
    p.add_argument("--altitude-hold", action="store_true",
                   help="with --closed-loop: the altitude hold closed (altitude into the heave and pitch loops)")
    p.add_argument("--wind-ft-s", type=float, default=None,
                   help="--config moored: steady wind speed, ft/s (--sweep: wind speeds)")
    p.add_argument("--wind-from-deg", type=float, default=0.0, help="--config moored: wind direction FROM, deg")
    p.add_argument("--head-to-wind", action="store_true",
                   help="--config moored: about the head-to-wind equilibrium (default: the riding one)")
    p.set_defaults(func=_cmd_modes)
