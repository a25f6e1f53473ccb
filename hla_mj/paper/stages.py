"""The report's stages: each recomputes one table or figure of the paper on the vehicle,
marks it against its tolerance and returns its JSON block.
"""
from __future__ import annotations

import json
import math
import shutil
import time
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

from hla_mj.paper.formatting import _clean, _num
from hla_mj.paper.interference_mixing import stage_interference_mixing
from hla_mj.paper.mooring_section import stage_mooring, stage_mooring_yaw
from hla_mj.paper.payload_ops import stage_payload_ops
from hla_mj.paper.turbulence_study import stage_turbulence_study

__all__ = ["STAGES", "FIG4_TOLERANCE_FT_S", "FIG5_TOLERANCE_FT_S", "TABLE1_TOLERANCE"]

#: Fig. 4 (issue 3): maximum speed within 10 ft/s, maximum-range and -endurance speeds within 15.
FIG4_TOLERANCE_FT_S = {"max_speed": 10.0, "max_range_speed": 15.0, "max_endurance_speed": 15.0}
#: Fig. 5 (issue 3): crosswind capability within 2 ft/s unloaded, 4 ft/s loaded.
FIG5_TOLERANCE_FT_S = {"unloaded": 2.0, "loaded": 4.0}
#: Table 1: a property "matches" within this relative difference.
TABLE1_TOLERANCE = 0.005

_F4_LABEL = {"max_speed_ft_s": "maximum speed at 6100 hp, ft/s",
             "max_range_speed_ft_s": "maximum-range speed, ft/s",
             "max_endurance_speed_ft_s": "maximum-endurance speed, ft/s",
             "hover_power_hp": "hover power, hp",
             "payload_aero_power_change_at_44_ft_s": "payload aerodynamics: power change at 44 ft/s, %"}




_LATERAL_STATES = ("v", "p", "r", "phi", "psi", "y_p", "phi_p", "psi_p")


_STATE_UNIT = {"u": "ft/s", "v": "ft/s", "p": "deg/s", "r": "deg/s", "phi": "deg", "psi": "deg", "y_p": "ft",
               "phi_p": "deg", "psi_p": "deg"}


# ============================================================================ settings
def _settings(quick: bool) -> dict:
    """Resolution of every part (full or quick)."""
    from hla_mj.paper.mooring_section import MOORING_SETTINGS
    return {**_paper_settings(quick), **MOORING_SETTINGS[bool(quick)]}


def _paper_settings(quick: bool) -> dict:
    if quick:
        return {"power_speeds_ft_s": list(range(0, 165, 20)), "crosswind_ft_s": list(range(0, 31, 5)),
                "sweep_ft_s": [0, 35, 70, 105, 140], "fig7_duration_s": 10.0, "fig7_sample_s": 0.2,
                "fig8_duration_s": 12.0, "quick": True, "turbulence_seeds": 2, "turbulence_duration_s": 40.0,
                "video": {"enabled": True, "width": 320, "height": 180, "fps": 2.0, "speed": 4.0,
                          "antialias": 0}}
    return {"power_speeds_ft_s": list(range(0, 165, 5)), "crosswind_ft_s": list(range(0, 31, 2)),
            "sweep_ft_s": list(range(0, 141, 10)), "fig7_duration_s": 60.0, "fig7_sample_s": 0.1,
            "fig8_duration_s": 60.0, "quick": False, "turbulence_seeds": 5,
            # the hd preset (1280 x 720, 2x multisampling) at 12 frames/s, 3 times real time
            "video": {"enabled": True, "preset": "hd", "fps": 12.0, "speed": 3.0}}


def _vehicle(path):
    from hla_mj.vehicle.definition import load_vehicle
    return load_vehicle(path)


# ============================================================================ the stages
# Each stage is a top-level function (picklable for the worker processes):
# stage(out_dir: str, vehicle_path: str | None, settings: dict) -> dict (JSON-ready)
def _stage_table1(out: str, vpath, st: dict) -> dict:
    """Table 1: the model's properties against the paper's."""
    from hla_mj.analysis.info import vehicle_info
    from hla_mj.core import units
    from hla_mj.paper.published import published
    v = _vehicle(vpath)
    pub = published()["table1"]
    info = {c: vehicle_info(v, c) for c in ("unloaded", "loaded", "slung")}
    g, lb = v.g, units.LBF
    toml = v.toml
    rows_spec = [
        ("hull length", "ft", "hull_length_ft", info["unloaded"]["hull"]["length_ft"]),
        ("hull diameter", "ft", "hull_diameter_ft", info["unloaded"]["hull"]["diameter_ft"]),
        ("hull volume", "ft^3", "hull_volume_ft3", info["unloaded"]["hull"]["volume_ft3"]),
        ("tail area (45-deg vee)", "ft^2", "tail_area_ft2", float(toml["tail"]["total_area_ft2"])),
        # Table 1's hull weight holds the gas inside the envelope: compared as the structure
        # (hull.structure_weight_lb) plus the gas derived from volume, gas density and fill.
        ("hull weight, the gas inside the envelope included (+ 100 lb systems)", "lb", "hull_weight_lb", v.reported_weight(v.hull_mass + v.gas_mass) / lb),
        ("rotor diameter", "ft", "rotor_diameter_ft", float(toml["rotor"]["diameter_ft"])),
        ("propeller diameter", "ft", "propeller_diameter_ft", float(toml["propeller"]["diameter_ft"])),
        ("engine power, each LPU", "hp", "engine_power_hp", v.lpu.engine_power / units.HP),
        ("LPU weight, each", "lb", "lpu_weight_lb", v.lpu.mass * g / lb),
        ("composite weight, unloaded", "lb", "composite_weight_unloaded_lb", info["unloaded"]["weight_lb"]),
        ("composite weight, loaded", "lb", "composite_weight_loaded_lb", info["loaded"]["weight_lb"]),
        ("payload weight", "lb", "payload_weight_lb", v.payload.mass * g / lb),
        ("payload pitch (nose down negative)", "deg", "payload_pitch_deg", v.payload.pitch / units.DEG),
        ("total power available", "hp", "total_power_available_hp", v.lpu.total_power_available / units.HP),
    ]
    rows = []
    for name, unit, key, model in rows_spec:
        p = pub.get(key)
        ok = None if p is None else bool(abs(model - p) <= TABLE1_TOLERANCE * max(abs(p), 1e-9))
        rows.append({"quantity": name, "unit": unit, "paper": p, "model": model, "matches": ok})
    props = {}
    for c, d in info.items():
        e = {k: d.get(k) for k in ("weight_lb", "buoyancy_lb", "buoyancy_ratio", "static_heaviness_lb",
                                   "cg_ft", "cv_ft", "inertia_slug_ft2")}
        am = d.get("added_mass", {})
        e["added_mass"] = {k: am.get(k) for k in ("k1", "k2", "k_prime", "m11_slug", "m22_slug", "m33_slug",
                                                  "i55_slug_ft2", "i66_slug_ft2")}
        if "hover_power_hp" in d:
            e["hover_power_hp"] = d["hover_power_hp"].get("total")
        if "sling" in d:
            s = d["sling"]
            e["sling"] = {k: s.get(k) for k in ("stiffness_lb_ft", "damping_lb_s_ft", "rest_length_ft",
                                                "static_tension_lb", "payload_cg_ft")}
        props[c] = e
    return {"rows": rows, "tolerance_relative": TABLE1_TOLERANCE, "properties": props,
            "reference": info["unloaded"].get("reference")}


def _stage_fig2(out: str, vpath, st: dict) -> dict:
    """Fig. 2: quasi-steady hull and tail loads at 50 ft/s, and the paper's statements about them."""
    from hla_mj.paper.fig2 import aero_setup, fig2_data, make_fig2
    from hla_mj.vehicle.definition import default_vehicle_path
    d = fig2_data(aero_setup(vpath or default_vehicle_path()))
    make_fig2(Path(out) / "fig2.png", data=d)
    a = d["alpha_deg"]
    at = lambda arr, x: float(np.interp(x, a, arr))  # noqa: E731
    samples = [-90, -60, -35, -20, -10, 0, 10, 20, 35, 60, 90]
    q = d["q_deg_s"]
    slope = {al: float(np.polyfit(q, m, 1)[0]) for al, m in d["damping"].items()}
    i10 = 10.0
    checks = [
        {"paper": "the static Z (Y) force is dominated by the bare hull",
         "model": f"peak |Z| over alpha: hull {np.max(np.abs(d['z_hull'])):.0f} lb, tail "
                  f"{np.max(np.abs(d['z_tail'])):.0f} lb; at 10 deg hull {abs(at(d['z_hull'], i10)):.0f}, "
                  f"tail {abs(at(d['z_tail'], i10)):.0f} lb",
         "holds": bool(np.max(np.abs(d["z_hull"])) > np.max(np.abs(d["z_tail"])))},
        {"paper": "the small stabilizing tail moment is overridden by the large unstable hull moment",
         "model": f"at 10 deg: hull {at(d['m_hull'], i10):.3g}, tail {at(d['m_tail'], i10):.3g}, total "
                  f"{at(d['m_total'], i10):.3g} ft lb (nose up positive)",
         "holds": bool(at(d["m_hull"], i10) > 0 > at(d["m_tail"], i10) and at(d["m_total"], i10) > 0)},
        {"paper": "large negative rolling moment due to sideslip (vee-tail)",
         "model": f"L at beta = 10 deg: {at(d['l_tail'], i10):.3g} ft lb",
         "holds": bool(at(d["l_tail"], i10) < 0)},
        {"paper": "hull damping moment grows with angular rate at non-zero incidence",
         "model": "dM/dq at alpha = " + ", ".join(f"{al:g}: {s:.3g}" for al, s in slope.items())
                  + " ft lb per deg/s",
         "holds": bool(all(abs(slope[b]) > abs(slope[a_]) for a_, b in zip(list(slope)[:-1], list(slope)[1:]))
                       and all(s < 0 for s in slope.values()))},
    ]
    return {"figure": "fig2.png", "speed_ft_s": d["speed_ft_s"],
            "alpha_1_deg": d["alpha_1_deg"], "alpha_2_deg": d["alpha_2_deg"],
            "samples": {"alpha_deg": samples,
                        **{f"{k}_{'lb' if k.startswith('z') else 'ft_lb'}": [at(d[k], x) for x in samples]
                           for k in ("z_hull", "z_tail", "z_total", "m_hull", "m_hull_munk", "m_tail",
                                     "m_total", "l_tail", "n_total")}},
            "damping_slope_ft_lb_per_deg_s": {f"alpha_{al:g}_deg": s for al, s in slope.items()},
            "checks": checks}


def _stage_fig4(out: str, vpath, st: dict) -> dict:
    """Fig. 4: power required, headline speeds against the paper's; the payload's aerodynamics at 44 ft/s."""
    from hla_mj.analysis.performance import power_curve
    from hla_mj.analysis.plots import plot_power
    from hla_mj.paper.published import published
    v = _vehicle(vpath)
    perf = published()["performance"]
    curves = {c: power_curve(v, c, st["power_speeds_ft_s"], show_progress=False)
              for c in ("unloaded", "loaded")}
    plot_power(list(curves.values()), str(Path(out) / "fig4.png"))
    rows = []
    for c, pc in curves.items():
        s = pc.summary()
        for key, tol in FIG4_TOLERANCE_FT_S.items():
            p = perf[f"{key}_{c}_ft_s"]
            m = s[f"{key}_ft_s"]
            rows.append({"config": c, "quantity": f"{key}_ft_s", "paper": p, "model": m, "tolerance": tol,
                         "within": None if m is None else bool(abs(m - p) <= tol)})
        h = s["hover_power_hp"]
        rows.append({"config": c, "quantity": "hover_power_hp", "paper": "> 0 (buoyancy ratio < 1)",
                     "model": h, "tolerance": None, "within": None if h is None else bool(h > 0)})
    # the paper: the payload's aerodynamics change the performance by less than 2 % at 44 ft/s
    on = power_curve(v, "loaded", [44.0], payload_aero=True, show_progress=False).power[0]
    off = power_curve(v, "loaded", [44.0], payload_aero=False, show_progress=False).power[0]
    eff = float(abs(on - off) / off) if math.isfinite(on) and math.isfinite(off) else None
    rows.append({"config": "loaded", "quantity": "payload_aero_power_change_at_44_ft_s", "paper": "< 2 %",
                 "model": None if eff is None else 100.0 * eff, "tolerance": 2.0,
                 "within": None if eff is None else bool(eff < 0.02)})
    return {"figure": "fig4.png", "headline": rows, "curves": {c: pc.summary() for c, pc in curves.items()}}


def _stage_fig5(out: str, vpath, st: dict) -> dict:
    """Fig. 5: lateral cyclic for upright hover against crosswind; capability at the 12-deg limit."""
    from hla_mj.analysis.performance import crosswind_curve
    from hla_mj.analysis.plots import plot_crosswind
    from hla_mj.paper.published import published
    v = _vehicle(vpath)
    perf = published()["performance"]
    curves = {c: crosswind_curve(v, c, st["crosswind_ft_s"], show_progress=False) for c in ("unloaded", "loaded")}
    plot_crosswind(list(curves.values()), str(Path(out) / "fig5.png"))
    rows = []
    for c, cc in curves.items():
        m = cc.summary()["max_crosswind_ft_s"]
        p, tol = perf[f"max_crosswind_hover_{c}_ft_s"], FIG5_TOLERANCE_FT_S[c]
        rows.append({"config": c, "quantity": "max_crosswind_ft_s", "paper": p, "model": m, "tolerance": tol,
                     "within": None if m is None else bool(abs(m - p) <= tol),
                     "lateral_cyclic_limit_deg": cc.limit * 180.0 / math.pi})
    return {"figure": "fig5.png", "headline": rows, "curves": {c: cc.summary() for c, cc in curves.items()}}


def _stage_table2(out: str, vpath, st: dict) -> dict:
    """Table 2 lines a-e side by side, each cell marked, and the text's modal ratios."""
    from hla_mj.paper.table2 import compare_table2
    cmp = compare_table2("abcde", vehicle=_vehicle(vpath))
    d = cmp.as_dict()
    cells = [r for r in d["rows"] if r["ok"] is not None]
    ratios = [r for r in d["rows"] if r["ok"] is None]
    modes = {c: an.modes.as_dicts() for c, an in cmp.analyses.items()}
    slim = {c: [{k: m[k] for k in ("name", "group", "notation", "eigenvalue", "zeta", "omega_rad_s",
                                    "inv_T_1_s") if k in m} for m in ms] for c, ms in modes.items()}
    return {"rule": d["rule"], "cells": cells, "modal_ratios": ratios, "summary": d["summary"],
            "text_table": cmp.table(), "modes": slim}


def _stage_fig6(out: str, vpath, st: dict) -> dict:
    """Fig. 6: roots against speed (unloaded, alpha = 0), the paper's trends checked."""
    from hla_mj.analysis.plots_modes import plot_fig6
    from hla_mj.analysis.sweep import speed_sweep
    from hla_mj.paper.fig6 import fig6_trends
    from hla_mj.paper.published import published
    sw = speed_sweep(st["sweep_ft_s"], "unloaded", vehicle=_vehicle(vpath), progress=False)
    plot_fig6(sw, Path(out) / "fig6.png")
    t = fig6_trends(sw)
    pt = published()["speed_trends"]
    zr = t.get("roll_zeta_at_max_speed")
    pu = t.get("pitch_unstable_from_ft_s")
    trends = [
        {"paper": pt["surge_and_stable_sway_yaw"], "model": f"surge 1/T grows: {t['surge_inv_T_grows']}, "
                                                             f"sway-yaw 2 1/T grows: {t['sway_yaw_2_inv_T_grows']}",
         "holds": bool(t["surge_inv_T_grows"] and t["sway_yaw_2_inv_T_grows"])},
        {"paper": pt["unstable_sway_yaw"], "model": f"sway-yaw 1 more negative with speed: "
                                                     f"{t['sway_yaw_1_more_unstable']}, divergent at 44 ft/s: "
                                                     f"{t['sway_yaw_1_divergent_at_44']}",
         "holds": bool(t["sway_yaw_1_more_unstable"] and t["sway_yaw_1_divergent_at_44"])},
        {"paper": pt["heave"], "model": f"heave 1/T grows: {t['heave_damping_improves']}",
         "holds": bool(t["heave_damping_improves"])},
        {"paper": pt["roll"], "model": f"roll zeta grows: {t['roll_damping_rises']}; zeta at "
                                        f"{sw.speeds_ft_s[-1]:g} ft/s = {_num(zr, '.3f')} (paper 0.53)",
         # the paper states the value too: the trend holds only with zeta near 0.53
         # (the Table 2 rule for zeta: within 0.05 or 25 %)
         "holds": bool(t["roll_damping_rises"] and zr is not None
                       and abs(zr - 0.53) <= max(0.05, 0.25 * 0.53)),
         "rule": "zeta grows with speed and is within 0.05 or 25 % of 0.53 at the top speed",
         "zeta_at_max_speed": {"paper": 0.53, "model": zr,
                               "within_table2_rule": None if zr is None else
                               bool(abs(zr - 0.53) <= max(0.05, 0.25 * 0.53))}},
        {"paper": pt["pitch"], "model": f"frequency falls: {t['pitch_frequency_falls']}; unstable from "
                                         f"{_num(pu, '.0f')} ft/s (paper 60); two aperiodic divergences at "
                                         f"{sw.speeds_ft_s[-1]:g} ft/s: {t['pitch_two_divergences_at_max_speed']}"
                                         f" (pair splits from {_num(t.get('pitch_split_from_ft_s'), '.0f')} ft/s)",
         "holds": bool(t["pitch_frequency_falls"] and t["pitch_two_divergences_at_max_speed"]
                       and pu is not None and abs(pu - 60.0) <= 15.0),
         "rule": "frequency falls, boundary within 15 ft/s of 60 ft/s, two real divergences at the top speed"},
    ]
    d = {**sw.as_dict(), "trends": fig6_trends(sw)}
    return {"figure": "fig6.png", "trends": trends, "trend_values": t, "speeds_ft_s": d["speeds_ft_s"],
            "modes": d["modes"], "failures": d["failures"],
            "beyond_control_limits": d["beyond_control_limits"]}


def _fig7_case(out: str, vpath, st: dict, config: str, steps, extra, figure: str) -> dict:
    from hla_mj.paper.fig7 import fig7_comparison, plot_fig7
    kw = {"extra_states": tuple(extra)} if extra else {}
    res = fig7_comparison(tuple(steps), config=config, duration_s=st["fig7_duration_s"],
                          sample_s=st["fig7_sample_s"], vehicle=_vehicle(vpath), **kw)
    plot_fig7(res, Path(out) / figure)
    t = res.t_s
    early = t <= 15.0 + 1e-9
    per = {}
    for s in res.steps_deg:
        nl, li = res.theta_nonlinear_deg[s], res.theta_linear_deg[s]
        e = li - nl
        pk_e = float(np.max(np.abs(nl[early])))
        d = dict(res.errors[s])
        d.update({"first_15_s_max_error_deg": float(np.max(np.abs(e[early]))),
                  "first_15_s_relative_error": float(np.max(np.abs(e[early])) / pk_e) if pk_e > 0 else None,
                  "theta_end_nonlinear_deg": float(nl[-1]), "theta_end_linear_deg": float(li[-1]),
                  "theta_end_linear_full_deg": float(res.theta_linear_full_deg[s][-1])})
        xn = getattr(res, "extra_nonlinear", {}) or {}
        xl = getattr(res, "extra_linear_full", {}) or {}
        if s in xn:
            d["lateral_peak_nonlinear"] = {f"{k}_{_STATE_UNIT.get(k, '')}": float(np.max(np.abs(val)))
                                           for k, val in xn[s].items() if k in _LATERAL_STATES}
            d["lateral_peak_linear_full"] = {f"{k}_{_STATE_UNIT.get(k, '')}": float(np.max(np.abs(val)))
                                             for k, val in xl[s].items() if k in _LATERAL_STATES}
            if "u" in xn[s]:    # where the step takes the speed (Fig. 6: the pitch mode depends on it)
                d["airspeed_end_nonlinear_ft_s"] = float(res.speed_ft_s + xn[s]["u"][-1])
                d["airspeed_end_linear_full_ft_s"] = float(res.speed_ft_s + xl[s]["u"][-1])
        per[f"{s:g}"] = d
    # a few samples of the curves (every 5 s) for the JSON
    idx = np.flatnonzero(np.isclose(np.mod(t + 1e-9, 5.0), 0.0, atol=1e-6))
    curves = {f"{s:g}": {"t_s": t[idx], "theta_nonlinear_deg": res.theta_nonlinear_deg[s][idx],
                         "theta_linear_3dof_deg": res.theta_linear_deg[s][idx],
                         "theta_linear_full_deg": res.theta_linear_full_deg[s][idx]} for s in res.steps_deg}
    return {"figure": figure, "config": config, "speed_ft_s": res.speed_ft_s, "steps_deg": list(res.steps_deg),
            "duration_s": float(t[-1]), "steps": per, "samples_every_5_s": curves}


def _stage_fig7_unloaded(out: str, vpath, st: dict) -> dict:
    """Fig. 7a, b: unloaded, surge steps 0.16 and 2 deg."""
    from hla_mj.paper.published import published
    p = published()["step_responses"]
    return _fig7_case(out, vpath, st, "unloaded",
                      (p["unloaded_small_delta_u_deg"], p["unloaded_large_delta_u_deg"]), (), "fig7_unloaded.png")


def _stage_fig7_slung(out: str, vpath, st: dict) -> dict:
    """Fig. 7c, d: slung payload, surge steps 0.2 and 10 deg (lateral states recorded too)."""
    from hla_mj.paper.published import published
    p = published()["step_responses"]
    return _fig7_case(out, vpath, st, "slung",
                      (p["slung_small_delta_u_deg"], p["slung_large_delta_u_deg"]), _LATERAL_STATES + ("u",),
                      "fig7_slung.png")


def _stage_fig8(out: str, vpath, st: dict) -> dict:
    """Fig. 8: tail down-gust, open loop against closed loop; the video of the gust run."""
    from hla_mj.paper.fig8 import fig8_table, reproduce_fig8
    outp = Path(out)
    runs = outp / "fig8_runs"
    if runs.exists():
        shutil.rmtree(runs)
    dur = st["fig8_duration_s"]
    t_open, t_closed = fig8_table(False, dur), fig8_table(True, dur)
    if vpath is not None:
        for t in (t_open, t_closed):
            t["vehicle"]["file"] = str(Path(vpath).resolve())
        ctl = Path(vpath).resolve().parent / "controller.toml"     # the vehicle's own, if it has one
        if ctl.exists():
            t_closed["controller"]["file"] = str(ctl)
    # the runs' own plots (plots/fig8.png in each run folder) are not in the report: its
    # fig8.png is the overlay of both, drawn once below
    t_open["plots"] = t_closed["plots"] = []
    video_run = "closed_loop"
    t_closed["video"] = dict(st["video"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = reproduce_fig8(runs, open_loop=t_open, closed_loop=t_closed, progress=False)
    shutil.copyfile(res["figure"], outp / "fig8.png")
    res["figure"] = "fig8.png"
    res["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    # the paper: open loop dominated by the pitch mode; closed loop clearly suppresses the disturbance
    o, c = res["open_loop"], res.get("closed_loop", {})
    res["checks"] = {"open_loop_pitch_period_s": o.get("period_s"),
                     "closed_to_open_theta_peak": c.get("peak_ratio_closed_to_open"),
                     "suppressed": (None if c.get("peak_ratio_closed_to_open") is None
                                    else bool(c["peak_ratio_closed_to_open"] < 0.5)),
                     "suppressed_rule": "closed-loop peak |delta theta| below half the open-loop one"}
    # the video and a still from it
    vid = runs / video_run / "video.mp4"
    summ = json.loads((runs / video_run / "summary.json").read_text())
    res["video"] = {"file": str(vid.relative_to(outp)) if vid.exists() else None, "run": video_run,
                    **summ.get("video", {}),
                    "flight_s": dur, "speed": st["video"]["speed"], "warnings": [w for w in summ.get("warnings", []) if "video" in w]}
    res["video_still"] = None
    if vid.exists():
        try:
            import imageio_ffmpeg
            from PIL import Image
            gen = imageio_ffmpeg.read_frames(str(vid))
            w, h = next(gen)["size"]
            frames = list(gen)
            img = np.frombuffer(frames[len(frames) // 3], np.uint8).reshape(h, w, 3)
            Image.fromarray(img).save(outp / "video_still.png")
            res["video_still"] = "video_still.png"
        except Exception as e:  # a still is a nicety; the video is the product
            res["video"]["warnings"].append(f"still frame failed: {type(e).__name__}: {e}")
    return res


def _stage_margins(out: str, vpath, st: dict) -> dict:
    """The example FCS's loop margins at 44 ft/s, unloaded and loaded (beyond the paper)."""
    from hla_mj.analysis.loops import margins_analysis
    res = {}
    for cfg in ("unloaded", "loaded"):
        ma = margins_analysis(cfg, 44.0, vehicle=_vehicle(vpath))
        res[cfg] = {**ma.as_dict(), "text_table": ma.table()}
    return {"speed_ft_s": 44.0, "configs": res}


def _run_stage(args) -> tuple[str, dict, float, str | None]:
    key, out, vpath, st = args
    fn = dict((k, f) for k, _, f in STAGES)[key]
    t0 = time.perf_counter()
    try:
        r = _clean(fn(out, vpath, st))
        return key, r, time.perf_counter() - t0, None
    except Exception as e:  # a failed part is reported, never hidden or faked
        import traceback
        return key, {}, time.perf_counter() - t0, f"{type(e).__name__}: {e}\n{traceback.format_exc()}"


#: The parts of the report: (key, label, function); the heavy ones first (scheduling).
STAGES: list[tuple[str, str, Callable]] = [
    ("fig8", "Fig. 8 gust runs + video", _stage_fig8),
    ("turbulence_study", "the turbulence study the paper calls for (beyond the paper)", stage_turbulence_study),
    ("payload_ops", "payload release and pickup (beyond the paper)", stage_payload_ops),
    ("mooring", "mooring (beyond the paper)", stage_mooring),
    ("mooring_yaw", "mooring: yaw loop head to wind (beyond the paper)", stage_mooring_yaw),
    ("fig7_slung", "Fig. 7c-d slung steps", _stage_fig7_slung),
    ("fig7_unloaded", "Fig. 7a-b unloaded steps", _stage_fig7_unloaded),
    ("fig4", "Fig. 4 power", _stage_fig4),
    ("table1", "Table 1", _stage_table1),
    ("fig6", "Fig. 6 speed sweep", _stage_fig6),
    ("table2", "Table 2", _stage_table2),
    ("fig5", "Fig. 5 crosswind", _stage_fig5),
    ("fig2", "Fig. 2 aerodynamics", _stage_fig2),
    ("interference_mixing", "interference and control mixing (beyond the paper)",
     stage_interference_mixing),
    ("margins", "FCS loop margins at 44 ft/s (beyond the paper)", _stage_margins),
]
