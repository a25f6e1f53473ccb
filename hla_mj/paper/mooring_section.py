"""The report's mooring section (beyond the paper, marked as such): the ship on its
mast against wind speed (mast load, riding attitude, moored modes), the wind-shift
run (``examples/experiments/mooring_wind_shift.toml``) and whether the yaw loop holds the
ship head to wind with the LPUs holding, linear (:func:`hla_mj.analysis.mooring.yaw_loop_check`)
and nonlinear (``examples/experiments/mooring_yaw_hold.toml``, loop closed and open).

The paper names a mooring program but publishes no mooring result; nothing here is
compared with it.
"""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

from hla_mj.paper.formatting import _num

__all__ = ["stage_mooring", "stage_mooring_yaw", "md_mooring", "MOORING_SETTINGS"]

#: Resolution (full, quick): wind speeds of the sweep, ft/s; wind-shift and yaw-hold run lengths, s.
MOORING_SETTINGS = {False: {"mooring_speeds_ft_s": [0, 10, 20, 30, 40, 50, 60], "mooring_shift_s": 120.0,
                            "mooring_yaw_s": 120.0},
                    True: {"mooring_speeds_ft_s": [0, 30, 60], "mooring_shift_s": 80.0, "mooring_yaw_s": 60.0}}


def _example(name: str) -> Path | None:
    """The shipped example experiment ``name`` (installed with the package), None if absent."""
    from hla_mj.experiments.examples import examples_dir
    p = examples_dir() / "experiments" / name
    return p if p.exists() else None


def _shift_experiment(duration: float, vpath) -> dict:
    """The wind-shift example, from its file when present (else the same tables)."""
    import tomllib
    p = _example("mooring_wind_shift.toml")
    if p is not None:
        d = tomllib.loads(p.read_text())
    else:
        d = {"experiment": {"name": "mooring_wind_shift"},
             "vehicle": {"config": "moored", "overrides": {"ground": {"timestep_s": 0.05,
                                                                  "contact_time_constant_s": 0.1}}},
             "trim": {"wind_ft_s": 30.0, "wind_from_deg": 0.0},
             "gusts": [{"type": "wind_shift", "angle_deg": 90.0, "duration_s": 10.0, "start_s": 5.0}],
             "record": {"rate_hz": 5.0, "channels": ["basic", "mooring", "psi_deg", "beta_deg"]},
             "plots": [{"name": "swing", "channels": ["psi_deg", "beta_deg", "phi_deg", "theta_deg"]}]}
    d["experiment"]["duration_s"] = duration
    d.pop("video", None)
    # the report shows the swing plot only (mooring_wind_shift.png); the example's other
    # plots (the mast load against time) are not drawn here
    d["plots"] = [p for p in d.get("plots", []) if p.get("name") == "swing"]
    if vpath is not None:
        d["vehicle"]["file"] = str(Path(vpath).resolve())
    return d


def stage_mooring(out: str, vpath, st: dict) -> dict:
    """Sweep the moored equilibria against wind speed; run the wind shift."""
    from hla_mj.analysis.mooring import moored_sweep
    from hla_mj.analysis.plots_mooring import plot_mast_load, plot_moored_modes
    from hla_mj.experiments.runner import run_experiment
    from hla_mj.vehicle.definition import load_vehicle
    outp = Path(out)
    v = load_vehicle(vpath)
    sw = moored_sweep(st["mooring_speeds_ft_s"], 0.0, vehicle=v)
    plot_mast_load(sw, outp / "mooring_load.png")
    plot_moored_modes(sw, outp / "mooring_modes.png")
    res = {"sweep": sw.as_dict()["sweep"], "figures": ["mooring_load.png", "mooring_modes.png"]}
    runs = outp / "mooring_runs"
    if runs.exists():
        shutil.rmtree(runs)
    r = run_experiment(_shift_experiment(st["mooring_shift_s"], vpath), runs / "wind_shift", progress=False)
    fs = r.summary["final_state"]
    start = r.point.extras["mooring"]
    swing = runs / "wind_shift" / "plots" / "swing.png"
    if swing.exists():
        shutil.copyfile(swing, outp / "mooring_wind_shift.png")
    # settled: the heading's rate over the last 20 s of the run
    rec = r.recording
    import numpy as np
    t, psi = rec["t_s"], np.degrees(np.unwrap(np.radians(rec["psi_deg"])))
    late = t > t[-1] - 20.0
    drift = float(abs(psi[late][-1] - psi[late][0])) if late.sum() > 1 else None
    res["wind_shift"] = {"duration_s": st["mooring_shift_s"], "completed": r.completed,
                         "start_sideslip_deg": start["sideslip_deg"], "start_heading_deg": start["heading_deg"],
                         "final_heading_deg": fs.get("psi_deg"), "final_sideslip_deg": fs.get("beta_deg"),
                         "heading_change_last_20_s_deg": drift, "mooring": r.summary.get("mooring"),
                         "figure": "mooring_wind_shift.png" if swing.exists() else None}
    (runs / "wind_shift" / "report_block.json").write_text(json.dumps(res["wind_shift"], indent=1, default=str))
    return res


def _yaw_experiments(duration: float, vpath) -> list:
    """The yaw-hold example's cases (loop closed, loop open), from its file when present
    (else the same tables)."""
    import tomllib

    from hla_mj.experiments.batch import expand_batch
    p = _example("mooring_yaw_hold.toml")
    if p is not None:
        d = tomllib.loads(p.read_text())
    else:
        d = {"experiment": {"name": "mooring_yaw_hold"},
             "vehicle": {"config": "moored", "mooring": {"lpus": "hold"},
                         "overrides": {"ground": {"timestep_s": 0.05, "contact_time_constant_s": 0.1}}},
             "trim": {"wind_ft_s": 30.0, "wind_from_deg": 0.0, "equilibrium": "head_to_wind",
                      "heading_offset_deg": 3.0},
             "controller": {"enabled": True, "loops": ["yaw"]},
             "record": {"rate_hz": 5.0, "channels": ["basic", "mooring", "psi_deg", "beta_deg", "cmd_yaw_deg"]},
             "batch": {"grid": {"controller.enabled": [True, False]}}}
    d["experiment"]["duration_s"] = duration
    d.pop("video", None)
    d.pop("plots", None)
    if vpath is not None:
        d["vehicle"]["file"] = str(Path(vpath).resolve())
    return [c for _, c in expand_batch(d, "mooring_yaw_hold")]


def _heading_numbers(rec, wind_psi_deg: float) -> dict:
    """Heading from the wind's direction over a run: start, end, first return through the
    wind, the largest excursion after it and over the last 30 s (deg, s)."""
    import numpy as np
    t = np.asarray(rec["t_s"])
    e = (np.asarray(rec["psi_deg"]) - wind_psi_deg + 180.0) % 360.0 - 180.0
    s0 = np.sign(e[0])
    back = np.flatnonzero(np.sign(e) == -s0) if s0 != 0 else np.zeros(0, dtype=int)
    late = t >= t[-1] - 30.0
    return {"start_deg": float(e[0]), "end_deg": float(e[-1]), "max_abs_deg": float(np.abs(e).max()),
            "back_through_wind_s": float(t[back[0]]) if back.size else None,
            "max_abs_after_return_deg": float(np.abs(e[back[0]:]).max()) if back.size else None,
            "max_abs_last_30_s_deg": float(np.abs(e[late]).max())}


def stage_mooring_yaw(out: str, vpath, st: dict) -> dict:
    """Does the yaw loop hold the moored ship head to wind (LPUs holding, 30 ft/s)? The
    linear check and the nonlinear runs (loop closed, loop open) side by side."""
    from hla_mj.analysis.mooring import moored_trim, yaw_loop_check
    from hla_mj.analysis.plots_mooring import plot_yaw_hold
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    from hla_mj.vehicle.definition import load_vehicle
    outp = Path(out)
    cases = _yaw_experiments(st["mooring_yaw_s"], vpath)
    t0 = cases[0]["trim"]
    tr = moored_trim(t0["wind_ft_s"], t0["wind_from_deg"], vehicle=load_vehicle(vpath),
                     lpus=cases[0]["vehicle"]["mooring"]["lpus"])
    chk = yaw_loop_check(tr)

    def wv(roots):
        return max((m["real_1_s"] for m in roots if m["name"].startswith("weathervane")), default=None)
    res = {"wind_ft_s": t0["wind_ft_s"], "offset_deg": t0["heading_offset_deg"],
           "linear": {"open_loop_stable": chk["open_loop_stable"], "closed_loop_stable": chk["stable"],
                      "open_loop_weathervane_real_1_s": wv(tr.head_to_wind.roots),
                      "closed_loop_weathervane_real_1_s": wv(chk["modes"]),
                      "closed_loop_weathervane": [m for m in chk["modes"] if m["name"].startswith("weathervane")],
                      "offset_equilibrium_sideslip_deg": (abs(math.degrees(tr.riding.beta))
                                                          if tr.riding is not None else None),
                      "gains": chk["gains"]},
           "duration_s": st["mooring_yaw_s"]}
    runs = outp / "mooring_yaw_runs"
    if runs.exists():
        shutil.rmtree(runs)
    recs = {}
    for c in cases:
        closed = bool(c["controller"]["enabled"])
        key = "closed" if closed else "open"
        r = run_experiment(experiment_from_dict(c), runs / f"yaw_hold_{key}", progress=False)
        psi_w = r.point.extras["mooring"]["heading_deg"]
        res[key] = {"completed": r.completed, **_heading_numbers(r.recording, psi_w)}
        recs["yaw loop closed" if closed else "every loop open"] = {
            "t_s": r.recording["t_s"], "psi_deg": r.recording["psi_deg"] - psi_w,
            "beta_deg": r.recording["beta_deg"]}
    plot_yaw_hold(recs, outp / "mooring_yaw_hold.png", offset_deg=res["offset_deg"])
    res["figure"] = "mooring_yaw_hold.png"
    (runs / "yaw_hold_report_block.json").write_text(json.dumps(res, indent=1, default=str))
    return res


def _yaw_line(y: dict) -> str:
    """The linear and the nonlinear answer, in words from their numbers."""
    lin, c, o = y["linear"], y.get("closed", {}), y.get("open", {})
    holds = (c.get("back_through_wind_s") is not None and c.get("max_abs_last_30_s_deg") is not None
             and c["max_abs_last_30_s_deg"] < abs(y["offset_deg"]))
    departs = o.get("end_deg") is not None and abs(o["end_deg"]) > 2.0 * abs(y["offset_deg"])
    lin_holds = bool(lin["closed_loop_stable"])
    txt = (f"Linear ({'`hla-mj moor --wind-ft-s ' + format(y['wind_ft_s'], 'g') + ' --lpus hold`'}): head to wind is "
           f"{'stable' if lin['open_loop_stable'] else 'unstable'} open loop (largest weathervane real part "
           f"{_num(lin['open_loop_weathervane_real_1_s'], '+.4f')} 1/s) and "
           f"{'stable' if lin_holds else 'unstable'} with the yaw loop closed "
           f"({_num(lin['closed_loop_weathervane_real_1_s'], '+.4f')} 1/s). "
           f"Nonlinear (`examples/experiments/mooring_yaw_hold.toml`, started at rest "
           f"{_num(y['offset_deg'], 'g')} deg off head to wind, {_num(y['duration_s'], 'g')} s): with the yaw loop "
           "closed the heading ")
    if c.get("back_through_wind_s") is not None:
        txt += (f"comes back through the wind's direction at {_num(c['back_through_wind_s'], '.1f')} s, swings "
                f"to {_num(c['max_abs_after_return_deg'], '.2f')} deg on the other side and is within "
                f"{_num(c['max_abs_last_30_s_deg'], '.2f')} deg of it over the last 30 s")
    else:
        txt += f"does not come back through the wind's direction (ends {_num(c.get('end_deg'), '+.2f')} deg off)"
    txt += (f"; with every loop open it departs to {_num(o.get('end_deg'), '+.2f')} deg"
            + (f" (the offset equilibrium: {_num(lin['offset_equilibrium_sideslip_deg'], '.2f')} deg)"
               if lin.get("offset_equilibrium_sideslip_deg") is not None else "") + ". ")
    if holds and lin_holds:
        txt += ("The yaw loop holds the ship head to wind, nonlinear as linear (slowly: the closed-loop "
                "weathervane pair is lightly damped).")
    elif holds:
        txt += "The nonlinear run holds the ship head to wind, the linear check says it does not: they disagree."
    elif lin_holds:
        txt += "The yaw loop does not hold the ship head to wind in the nonlinear run, though the linear check says it does."
    else:
        txt += "The yaw loop does not hold the ship head to wind, nonlinear as linear."
    if not departs:
        txt += " (The open-loop run did not depart within the run.)"
    return txt


def _verdict(sweep: list) -> str:
    """What the sweep says, in words, from its numbers (nothing asserted beforehand)."""
    windy = [s for s in sweep if s["wind_ft_s"] > 0 and s.get("sideslip_deg") is not None]
    if not windy:
        return "No windy point in the sweep."
    h_st = [s.get("head_to_wind_stable") for s in windy]
    b = [abs(s["sideslip_deg"]) for s in windy]
    txt = ("Head to wind is a stable equilibrium at every wind speed of the sweep" if all(h_st) else
           "Head to wind is an equilibrium but an unstable one at "
           + ("every" if not any(h_st) else "some") + " wind speed of the sweep (a real weathervane divergence)")
    if max(b) < 0.5:
        txt += "; the ship rides head to wind."
    else:
        txt += (f"; the ship rides at a stable equilibrium {min(b):.2f} to {max(b):.2f} deg off the wind, one on "
                "either side (the hull's Munk couple, which a nose pivot does not cancel, against the tail).")
    pairs = [(s["wind_ft_s"], s["mast_load_lb"]["total"]) for s in windy if s.get("mast_load_lb")]
    if len(pairs) > 1:
        (v0, l0), (v1, l1) = pairs[0], pairs[-1]
        txt += (f" The riding mast load grows {l1 / l0:.2f} times from {v0:g} to {v1:g} ft/s "
                f"((V1/V0)^2 = {(v1 / v0) ** 2:.2f}: the loads scale with the speed squared, up to the "
                "gravity coupling of roll).")
    return txt


def _riding_note(w: dict, sweep: list) -> str:
    ride = next((s for s in sweep if abs(s["wind_ft_s"] - 30.0) < 1e-9 and s.get("sideslip_deg") is not None), None)
    fb = w.get("final_sideslip_deg")
    if ride is None or fb is None:
        return ""
    d = min(abs(abs(fb) - abs(ride["sideslip_deg"])), 360.0)
    side = "the other side" if fb * w["start_sideslip_deg"] < 0 else "the same side"
    return (f" ({d:.2f} deg from the riding sideslip of the sweep at 30 ft/s, on {side} of the wind)")


def md_mooring(r: dict, a, md_table) -> None:
    """The section's markdown (``a`` appends a line; ``md_table(header, rows)``)."""
    f = r.get("mooring", {})
    a("## Beyond the paper: the ship on its mast")
    a("")
    a("*Not in the paper* (which names a mooring program but publishes no result): the unloaded BQR on a "
      "100-ft mast by a ball at the nose (`models/bqr/mooring.toml`: LPUs off, no heaviness), its "
      "equilibria in a steady wind found and judged by `hla-mj moor` and `hla-mj modes --config moored` "
      "(`hla_mj.analysis.mooring`), the apparent mass exact under the coupling.")
    a("")
    if not f:
        a("(not computed)\n")
        return
    rows = []
    for s in f["sweep"]:
        L = s.get("mast_load_lb") or {}
        wv = next((m for m in s.get("riding_modes", []) if m["name"] == "weathervane"), {})
        hd = [m for m in s.get("head_to_wind_modes", []) if m["name"].startswith("weathervane")]
        div = max((m["real_1_s"] for m in hd), default=None)
        calm = s["wind_ft_s"] <= 0           # still air: the heading and sideslip are neutral
        rows.append([_num(s["wind_ft_s"], "g"), "-" if calm else _num(s.get("sideslip_deg"), ".2f"), _num(s.get("theta_deg"), ".2f"),
                     _num(s.get("phi_deg"), ".2f"), _num(L.get("downwind"), ".0f"), _num(L.get("crosswind"), ".0f"),
                     _num(L.get("up"), ".0f"), _num(L.get("total"), ".0f"),
                     (f"[{wv['zeta']:.2f}, {wv['omega_rad_s']:.3f}]" if "omega_rad_s" in wv else "-"),
                     ("neutral (still air)" if s["wind_ft_s"] <= 0 else
                      {True: "stable", False: "unstable", None: "-"}[s.get("head_to_wind_stable")]
                      + (f" ({div:+.3f} 1/s)" if div is not None else ""))])
    a(md_table(["wind, ft/s", "riding sideslip, deg", "theta, deg", "phi, deg", "mast load downwind, lb",
                "crosswind, lb", "up, lb", "total, lb", "weathervane [zeta, omega]",
                "head to wind (largest weathervane real part)"], rows))
    a("")
    a(_verdict(f["sweep"]))
    a("")
    for fig in f.get("figures", []):
        a(f"![{fig}]({fig})")
        a("")
    w = f.get("wind_shift", {})
    if w:
        a("### Wind shift on the mast")
        a("")
        m = w.get("mooring") or {}
        settled = w.get("heading_change_last_20_s_deg")
        a(f"`examples/experiments/mooring_wind_shift.toml`: 30 ft/s from the north veering 90 deg over 10 s, "
          f"{_num(w['duration_s'], 'g')} s run. The ship starts at its riding equilibrium (sideslip "
          f"{_num(w['start_sideslip_deg'], '+.2f')} deg, heading {_num(w['start_heading_deg'], '.1f')} deg) and "
          f"ends at heading {_num(w.get('final_heading_deg'), '.1f')} deg, sideslip "
          f"{_num(w.get('final_sideslip_deg'), '+.2f')} deg" + _riding_note(w, f["sweep"])
          + f"; heading change over the last 20 s {_num(settled, '.2f')} deg "
          + ("(settled, no fishtailing)" if settled is not None and settled < 1.0 else "(still swinging)")
          + f". Peak mast load {_num(m.get('peak_mast_load_lb'), '.0f')} lb (weak link "
          f"{_num(m.get('break_load_setting_lb'), '.0f')} lb: " + ("broke" if m.get("broke") else "held") + ").")
        a("")
        if w.get("figure"):
            a(f"![wind shift]({w['figure']})")
            a("")
    y = r.get("mooring_yaw", {})
    if y:
        a("### Head to wind with the yaw loop (LPUs holding)")
        a("")
        a(_yaw_line(y))
        a("")
        if y.get("figure"):
            a(f"![yaw hold]({y['figure']})")
            a("")
