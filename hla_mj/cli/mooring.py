"""``hla-mj moor``: the moored equilibria in a wind, mast loads, sweeps against wind speed."""
from __future__ import annotations

__all__ = ["register_cli", "sweep_command"]


def sweep_command(args, plot, **kw) -> int:
    """``--sweep START:STOP:STEP`` of wind speeds (``moor`` and ``modes --config moored``):
    print the sweep, and with ``--plot`` draw it with ``plot(sweep, path)``."""
    from hla_mj.analysis.mooring import moored_sweep
    from hla_mj.cli import print_result
    from hla_mj.cli.flight import parse_range
    sw = moored_sweep(parse_range(args.sweep, "--sweep"), args.wind_from_deg, **kw)
    res = sw.as_dict()
    if args.plot:
        res["plot"] = str(plot(sw, args.plot))
    if args.json:
        print_result(res, True)
    else:
        from hla_mj.cli.text import moored_sweep_table
        print(moored_sweep_table(res))
    return 0


def _cmd_moor(args) -> int:
    from hla_mj.analysis.mooring import moored_trim
    from hla_mj.cli import print_result
    from hla_mj.core.validation import ParameterError
    from hla_mj.vehicle.definition import load_vehicle
    vehicle = load_vehicle(args.vehicle)
    kw = dict(vehicle=vehicle, heaviness_lb=args.heaviness_lb, lpus=args.lpus)
    if args.sweep:
        from hla_mj.analysis.plots_mooring import plot_mast_load
        return sweep_command(args, plot_mast_load, **kw)
    if args.wind_ft_s is None:
        raise ParameterError("--wind-ft-s: required (or --sweep START:STOP:STEP)")
    tr = moored_trim(args.wind_ft_s, args.wind_from_deg, **kw)
    res = tr.as_dict()
    if tr.lpus == "hold" and tr.head_to_wind is not None and args.wind_ft_s > 0:
        from hla_mj.analysis.mooring import yaw_loop_check
        res["head_to_wind_yaw_loop"] = yaw_loop_check(tr)
    if not args.json:
        eqs = res.pop("equilibria")
        print_result(res, False)
        print("equilibria:")
        print(f"  {'sideslip_deg':>12} {'heading_deg':>11} {'theta_deg':>9} {'phi_deg':>8} "
              f"{'mast_load_total_lb':>18}  stability")
        for e in eqs:
            print(f"  {e['sideslip_deg']:12.2f} {e['heading_deg']:11.2f} {e['theta_deg']:9.2f} {e['phi_deg']:8.2f} "
                  f"{e['mast_load_lb']['total']:18.0f}  {'stable' if e['stable'] else 'unstable'}"
                  + ("  (grounded: below the ground, not reachable)" if e["grounded"] else ""))
        return 0 if tr.converged else 1
    print_result(res, args.json)
    return 0 if tr.converged else 1


def register_cli(sub) -> None:
    """Add ``hla-mj moor``."""
    p = sub.add_parser("moor", help="the ship on its mast: equilibria, stability, mast load")
    p.add_argument("--vehicle", default=None, help="vehicle TOML file (default: the built-in BQR)")
    p.add_argument("--wind-ft-s", type=float, default=None, help="steady wind speed, ft/s")
    p.add_argument("--wind-from-deg", type=float, default=0.0,
                   help="direction the wind blows from, deg (0 = north, 90 = east)")
    p.add_argument("--heaviness-lb", type=float, default=None,
                   help="static heaviness after weigh-off, lb (default: the mooring file's)")
    p.add_argument("--lpus", choices=("off", "hold"), default=None,
                   help="LPU state on the mast (default: the mooring file's)")
    p.add_argument("--sweep", default=None, metavar="START:STOP:STEP", help="wind speeds, ft/s")
    p.add_argument("--plot", default=None, metavar="FILE", help="with --sweep: mast load and attitude plot")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_moor)
