"""``hla-mj linearize``, ``response`` and ``margins``: the control engineer's linear models out,
frequency and step responses, and the flight control system's loop margins.
"""
from __future__ import annotations

__all__ = ["register_cli", "check_closed_loop_config"]

#: Configurations the flight control system flies (a free hull).
CLOSED_LOOP_CONFIGS = ("unloaded", "loaded", "slung")


def check_closed_loop_config(config: str, what: str = "--closed-loop") -> None:
    """Refuse a closed-loop request for a configuration the FCS does not fly."""
    from hla_mj.core.validation import ParameterError
    if config not in CLOSED_LOOP_CONFIGS:
        raise ParameterError(f"{what}: the flight control system flies the configurations "
                             f"{', '.join(CLOSED_LOOP_CONFIGS)}; --config {config} is not supported with it")


def _common(p, closed: bool = True) -> None:
    from hla_mj.cli import add_common
    add_common(p)
    p.add_argument("--speed", type=float, default=44.0, help="trimmed axial speed, ft/s")
    p.add_argument("--wind-ft-s", type=float, default=0.0, help="steady wind at the trim, ft/s")
    p.add_argument("--wind-from-deg", type=float, default=0.0,
                   help="where the wind blows from, deg, relative to the nose: 0 headwind, 90 from the right")
    if closed:
        p.add_argument("--closed-loop", action="store_true",
                       help="with the flight control system closed (controller.toml beside the vehicle)")
    p.add_argument("--controller", default=None, metavar="FILE",
                   help="controller TOML for the closed loop (default: the vehicle's controller.toml)")


def _check(args, closed_only: bool = False) -> None:
    from hla_mj.core.validation import ParameterError, check_range
    check_range(args.speed, "--speed", -50.0, 250.0, unit="ft/s")
    check_range(args.wind_ft_s, "--wind-ft-s", 0.0, 100.0, unit="ft/s")
    check_range(args.wind_from_deg, "--wind-from-deg", -360.0, 360.0, unit="deg")
    closed = closed_only or getattr(args, "closed_loop", False)
    if closed:
        check_closed_loop_config(args.config, "--closed-loop" if not closed_only else f"hla-mj {args.command}")
    elif args.controller is not None:
        raise ParameterError("--controller: only with --closed-loop (the open loop has no controller)")
    if args.config in ("moored",):
        raise ParameterError(f"--config {args.config}: not linearized here (hla-mj modes --config moored)")


def _cmd_linearize(args) -> int:
    from hla_mj.analysis.export import linear_model_record, save_linear_model
    from hla_mj.cli import print_result
    from hla_mj.core.outputs import check_writable_file
    from hla_mj.core.validation import ParameterError
    from hla_mj.vehicle.definition import load_vehicle
    _check(args)
    if not str(args.out).lower().endswith((".mat", ".npz", ".json")):
        raise ParameterError(f"--out: {args.out!r}: expected a file ending in .mat, .npz or .json")
    check_writable_file(args.out, "--out")
    rec = linear_model_record(args.config, args.speed, closed_loop=args.closed_loop, wind_ft_s=args.wind_ft_s,
                              wind_from_deg=args.wind_from_deg, vehicle=load_vehicle(args.vehicle),
                              controller=args.controller)
    path = save_linear_model(rec, args.out)
    op = rec["operating_point"]
    res = {"file": str(path), "kind": rec["kind"], "config": args.config, "speed_ft_s": args.speed,
           "wind_ft_s": args.wind_ft_s, "states": len(rec["state_names"]), "inputs": len(rec["input_names"]),
           "outputs": len(rec["output_names"]), "gusts": len(rec["gust_names"]),
           "max_residual_accel": op["max_residual_accel"]}
    if op.get("schedule_note"):
        res["schedule_note"] = op["schedule_note"]
    print_result(res, args.json)
    return 0


def _cmd_response(args) -> int:
    import numpy as np

    from hla_mj.analysis import export as ex
    from hla_mj.cli import print_result
    from hla_mj.core.outputs import check_writable_file
    from hla_mj.core.validation import ParameterError, check_range
    from hla_mj.vehicle.definition import load_vehicle
    _check(args)
    check_range(args.duration, "--duration", 1.0, 3600.0, unit="s")
    check_range(args.amplitude, "--amplitude", -100.0, 100.0, unit="deg, ft/s or ft (the input's unit)")
    if args.amplitude == 0.0:
        raise ParameterError("--amplitude: expected a step other than 0")
    if args.nonlinear and not args.step:
        raise ParameterError("--nonlinear: overlays the step response; give --step FILE")
    for f, what in ((args.bode, "--bode"), (args.step, "--step")):
        if f:
            check_writable_file(f, what)
    vehicle = load_vehicle(args.vehicle)
    rec = ex.linear_model_record(args.config, args.speed, closed_loop=args.closed_loop, wind_ft_s=args.wind_ft_s,
                                 wind_from_deg=args.wind_from_deg, vehicle=vehicle, controller=args.controller)
    ex.record_system(rec, args.input, args.output)          # names checked before any work
    omega = np.logspace(-3, 1, 400)
    fr = ex.frequency_response(rec, args.input, args.output, omega)
    t = np.linspace(0.0, args.duration, 601)
    y = ex.step_response(rec, args.input, args.output, t, args.amplitude)
    ynl = None
    if args.nonlinear:
        ynl = ex.nonlinear_step(args.config, args.speed, args.input, args.output, t, args.amplitude,
                                closed_loop=args.closed_loop, wind_ft_s=args.wind_ft_s,
                                wind_from_deg=args.wind_from_deg, vehicle=vehicle, controller=args.controller)
    iu, ou = fr["input_unit"], fr["output_unit"]
    title = (f"{args.config}, {args.speed:g} ft/s, {'closed' if args.closed_loop else 'open'} loop: "
             f"{args.output} / {args.input}")
    res = {"config": args.config, "speed_ft_s": args.speed, "closed_loop": args.closed_loop,
           "input": args.input, "output": args.output, "input_unit": iu, "output_unit": ou,
           "magnitude_unit": fr["magnitude_unit"],
           "dc_gain": float(fr["magnitude"][0]), "peak_gain": float(fr["magnitude"].max()),
           "peak_rad_s": float(omega[int(np.argmax(fr["magnitude"]))]),
           "step_amplitude": args.amplitude, "step_final": float(y[-1]),
           "step_peak": float(y[np.argmax(np.abs(y))])}
    note = rec["operating_point"].get("schedule_note")
    if note:
        res["schedule_note"] = note
    if ynl is not None:
        res["nonlinear_final"] = float(ynl[-1])
        res["nonlinear_vs_linear_max_difference"] = float(np.max(np.abs(ynl - y)))
    if args.bode:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        a1.semilogx(omega, fr["magnitude_db"])
        a1.set_ylabel(f"magnitude, dB of {ou} per {iu}")
        a1.grid(True, which="both", alpha=0.3)
        a1.set_title(title)
        a2.semilogx(omega, fr["phase_deg"])
        a2.set_ylabel("phase, deg")
        a2.set_xlabel("frequency, rad/s")
        a2.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.bode, dpi=110)
        plt.close(fig)
        res["bode"] = str(args.bode)
    if args.step:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t, y, label="linear")
        if ynl is not None:
            ax.plot(t, ynl, "--", label="nonlinear simulation")
        ax.set_xlabel("time, s")
        ax.set_ylabel(f"{args.output}, {ou} (change from trim)")
        ax.set_title(f"{title}\nstep of {args.amplitude:g} {iu} at t = 0")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.step, dpi=110)
        plt.close(fig)
        res["step"] = str(args.step)
    if args.json:
        res["frequency_response"] = {"omega_rad_s": omega, "magnitude": fr["magnitude"],
                                     "phase_deg": fr["phase_deg"]}
        res["step_response"] = {"t_s": t, "linear": y, **({"nonlinear": ynl} if ynl is not None else {})}
    print_result(res, args.json)
    return 0


def _cmd_margins(args) -> int:
    from hla_mj.analysis.loops import margins_analysis
    from hla_mj.cli import print_result
    from hla_mj.vehicle.definition import load_vehicle
    _check(args, closed_only=True)
    kw = {}
    if args.wind_ft_s:
        import math

        from hla_mj.core import units
        kw = {"wind_speed": args.wind_ft_s * units.FT, "wind_from": math.radians(args.wind_from_deg)}
    vehicle = load_vehicle(args.vehicle)
    controller = args.controller
    if args.altitude_hold:
        from hla_mj.control.controller_file import load_controller
        controller = load_controller(controller, vehicle=vehicle).with_changes(altitude_hold=True)
    ma = margins_analysis(args.config, args.speed, vehicle=vehicle, controller=controller,
                          position_hold=True if args.position_hold else None, **kw)
    if args.json:
        print_result(ma.as_dict(), True)
    else:
        print(ma.table())
    return 0


def register_cli(sub) -> None:
    """Add ``hla-mj linearize``, ``response`` and ``margins``."""
    p = sub.add_parser("linearize", help="write the linear model (A, B, C, D, gust matrix G) to .mat, .npz or .json",
                       description="Trim and linearize (mjd_transitionFD, the paper's states, SI), optionally with "
                                   "the flight control system closed; write A, B, C, D, the gust matrix G, the "
                                   "state, input and output names and units and the operating point. .mat loads "
                                   "in MATLAB/Octave as the struct 'model'.")
    _common(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output file: .mat, .npz or .json")
    p.set_defaults(func=_cmd_linearize)

    p = sub.add_parser("response", help="frequency (Bode) and step response of one input to one output",
                       description="Bode plot and step response (linear; --nonlinear overlays the simulation's "
                                   "response to the same step) of one input to one output, in paper units.")
    _common(p)
    p.add_argument("--input", required=True, help="input name (open loop: a ctrl channel such as cmd_pitch, "
                                                  "gust_hull_w; closed loop: ref_theta, pilot_pitch, gust_*)")
    p.add_argument("--output", required=True, help="output name (a state such as theta; closed loop also cmd_*, m_*)")
    p.add_argument("--bode", default=None, metavar="FILE", help="write the Bode plot (magnitude and phase)")
    p.add_argument("--step", default=None, metavar="FILE", help="write the step response plot")
    p.add_argument("--amplitude", type=float, default=1.0, help="step size in the input's unit (deg, ft/s or ft)")
    p.add_argument("--duration", type=float, default=120.0, help="step response length, s")
    p.add_argument("--nonlinear", action="store_true", help="overlay the nonlinear simulation's step response")
    p.set_defaults(func=_cmd_response)

    p = sub.add_parser("margins", help="gain, phase and delay margins of each FCS loop broken at its output",
                       description="Each of the six loops broken at its output with the others closed: gain "
                                   "margin, phase margin, crossover frequencies, delay margin "
                                   "(python-control's stability_margins).")
    _common(p, closed=False)
    p.add_argument("--position-hold", action="store_true", help="with hover station keeping (position loops)")
    p.add_argument("--altitude-hold", action="store_true",
                   help="with the altitude hold (altitude into the heave and pitch loops)")
    p.set_defaults(func=_cmd_margins)


def closed_loop_sweep_text(res: dict) -> str:
    """``hla-mj modes --closed-loop --sweep``: one line a speed (stability, least stable root, margins)."""
    import math
    lines = [f"config: {res['config']}  closed loop ({res['controller_file'] or 'default controller'})"
             + ("  position hold" if res["position_hold"] else "")]
    lines.append(f"{'ft/s':>6} {'stable':>6} {'max Re 1/s':>11} {'min GM dB':>9} {'min PM deg':>10} "
                 f"{'min delay s':>11}  notes")
    for V, r in zip(res["speeds_ft_s"], res["points"]):
        if r is None:
            lines.append(f"{V:6g}  no trim: {res['failures'].get(str(float(V)), '')}")
            continue
        loops = r.get("loops", [])

        def worst(key, fn):
            vals = [lp[key] for lp in loops if lp[key] is not None and math.isfinite(lp[key])]
            return fn(vals) if vals else math.inf
        gm = min(worst("gain_margin_db", min), -worst("gain_reduction_margin_db", max))
        pm = worst("phase_margin_deg", min)
        dm = worst("delay_margin_s", min)
        notes = []
        if r.get("beyond_control_limits"):
            notes.append("trim beyond a control limit")
        if r.get("schedule_note"):
            notes.append("gains held (beyond the schedule)")
        f = (lambda x, w, p: f"{x:{w}.{p}f}" if math.isfinite(x) else "-".rjust(w))
        lines.append(f"{V:6g} {'yes' if r['stable'] else 'NO':>6} {r['max_real_1_s']:+11.4f} {f(gm, 9, 1)} "
                     f"{f(pm, 10, 1)} {f(dm, 11, 2)}  {'; '.join(notes)}")
    notes = {r["schedule_note"] for r in res["points"] if r and r.get("schedule_note")}
    if notes:
        bp = max(res["speeds_ft_s"])
        lines.append(f"note: above the schedule's last breakpoint the gains are held (up to {bp:g} ft/s here)")
    lines.append("min GM: the smaller of the gain increase and reduction margins over the six loops (each broken "
                 "at its output); hla-mj margins --speed V for the table of one speed")
    return "\n".join(lines)
