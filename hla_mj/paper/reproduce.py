"""``hla-mj reproduce``: everything the paper publishes, recomputed in one run.

:func:`reproduce` runs, on the built-in example vehicle (or a given vehicle
file), every table and figure of "Heavy-Lift Airship Dynamics" that the
package reproduces and writes, into one folder:

* ``report.md``: the report, paper and model side by side, each target of
  the earlier issues marked within or outside its tolerance;
* ``report.json``: every number of the report, machine-readable (keys name
  their units; ``null`` where a value could not be computed);
* the figures beside it (``fig2.png``, ``fig4.png``, ``fig5.png``,
  ``fig6.png``, ``fig7_unloaded.png``, ``fig7_slung.png``, ``fig8.png``,
  ``video_still.png``) and ``fig8_runs/`` (the two Fig. 8 experiments'
  result folders, the video of the gust run among them).

Nothing is copied from an earlier run: each number is computed by the
package's own functions in the run (:func:`hla_mj.analysis.info.vehicle_info`,
:func:`hla_mj.analysis.performance.power_curve`, :func:`hla_mj.analysis.modes.compare_table2`,
:func:`hla_mj.analysis.modes.speed_sweep`, :func:`hla_mj.analysis.modes.fig7_comparison`,
:func:`hla_mj.experiments.response.reproduce_fig8`, ...); the paper's values come from
:func:`hla_mj.paper.published` and are used only for the comparison.

The parts are independent and run in parallel processes (one per core by
default; each process builds its own MuJoCo models, so MuJoCo's global
control callback is never shared). A progress bar is drawn on a terminal.
``quick=True`` makes everything coarser (fewer speeds, 10-12 s runs
instead of 60 s, a tiny video) for smoke tests.

Command line::

    hla-mj reproduce --out report            # about 2.5 min on 2 cores
    hla-mj reproduce --out /tmp/r --quick    # well under a minute
"""
from __future__ import annotations

import concurrent.futures as cf
import datetime as _dt
import hashlib
import json
import math
import multiprocessing as mp
import os
import platform
import shutil
import sys
import time
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["reproduce", "register_cli", "STAGES", "FIG4_TOLERANCE_FT_S", "FIG5_TOLERANCE_FT_S",
           "CALIBRATED_PARAMETERS", "NOT_MODELLED", "calibrated_parameters", "calibrated_values"]

#: Fig. 4 (issue 3): maximum speed within 10 ft/s, maximum-range and -endurance speeds within 15.
FIG4_TOLERANCE_FT_S = {"max_speed": 10.0, "max_range_speed": 15.0, "max_endurance_speed": 15.0}
#: Fig. 5 (issue 3): crosswind capability within 2 ft/s unloaded, 4 ft/s loaded.
FIG5_TOLERANCE_FT_S = {"unloaded": 2.0, "loaded": 4.0}
#: Table 1: a property "matches" within this relative difference.
TABLE1_TOLERANCE = 0.005

#: The calibrated parameters, as scripts/calibrate.py (``PARAMETERS``) and
#: scripts/calibrate_sling.py state them: (vehicle table, key, low, high, why the
#: range is plausible, script, targets). Used when the scripts are not beside the
#: package (an installed copy); a test checks that the two lists agree.
CALIBRATED_PARAMETERS = [
    ("hull", "cg_below_cv_ft", 5.0, 35.0, "keel, car and LPU outriggers below the envelope",
     "scripts/calibrate.py"),
    ("hull_aero", "separation_station", 0.7, 1.0,
     "Jones & DeLaurier separation at 0.7-0.95 L; 1.0 = the paper's form (whole-hull potential moment)",
     "scripts/calibrate.py"),
    ("tail", "efficiency", 0.5, 1.0, "fins in the wake of a fineness-2.3 stern", "scripts/calibrate.py"),
    ("lpu", "x_abs_ft", 30.0, 70.0, "fore-aft hub spacing >= one rotor diameter (56 ft)",
     "scripts/calibrate.py"),
    ("lpu", "y_abs_ft", 60.0, 95.0, "discs clear of the hull at the hub height (checked at load)",
     "scripts/calibrate.py"),
    ("lpu", "z_all_ft", 10.0, 45.0, "outriggers between the hull's equator and its bottom",
     "scripts/calibrate.py"),
    ("rotor", "solidity", 0.06, 0.10, "heavy-lift rotors 0.06-0.10 (Johnson)", "scripts/calibrate.py"),
    ("rotor", "tip_speed_ft_s", 550.0, 750.0, "heavy-lift rotors 650-740 ft/s, quiet rotors to 550",
     "scripts/calibrate.py"),
    ("rotor", "profile_drag_coefficient", 0.008, 0.012,
     "mean blade cd0: smooth modern sections 0.008, production blades of the period to 0.012 (Johnson, Prouty)",
     "scripts/calibrate.py"),
    ("vehicle_drag", "flat_plate_area_ft2", 40.0, 400.0, "LPUs, outriggers, car, hubs",
     "scripts/calibrate.py"),
    ("hull_aero", "axial_drag_coefficient", 0.015, 0.04, "bare hulls of fineness 2-4 (Hoerner)",
     "scripts/calibrate.py"),
    ("mixer", "longitudinal_crossfeed", 0.0, 1.0, "user-selected mixing ratio", "scripts/calibrate.py"),
    ("hull_aero", "crossflow_efficiency", 0.5, 1.0,
     "Allen-Perkins eta, finite cylinder at 90 deg (Hoerner)", "scripts/calibrate.py"),
    ("payload.sling", "hull_apex_x_ft", 6.0, 25.0,
     "keel hard points fore and aft of the c.v., between inside the container's length and a 40-deg "
     "longitudinal cable splay", "scripts/calibrate_sling.py"),
    ("payload.sling", "cg_drop_below_keel_ft", 15.0, 40.0,
     "payload c.g. 15-40 ft below the keel: 10-35 ft sling legs, clear of the hull and rotors",
     "scripts/calibrate_sling.py"),
    ("payload.sling", "stiffness_lb_ft", 5.0e3, 2.0e5,
     "sling legs of 20-30 ft: synthetic-fibre (nylon, polyester: ~5e3-5e4 lb/ft) to wire rope "
     "(~1e5-5e5 lb/ft); Sampath's helicopter slings lie in between", "scripts/calibrate_sling.py"),
    ("payload.sling", "damping_to_stiffness_s", 0.0, 0.08,
     "cable material damping, c/k; the paper's heave vibration zeta ~ 0.2", "scripts/calibrate_sling.py"),
]
_TARGETS = {"scripts/calibrate.py": "Table 2 lines a and b; Fig. 4 headline speeds; Fig. 5 crosswind "
                                    "capability (one parameter set for all)",
            "scripts/calibrate_sling.py": "Table 2 lines d and e; the coupled pitch mode's "
                                          "|theta_p : theta_h| (line c)"}

#: What the paper mentions that the model does not capture: (effect, the paper, the model).
NOT_MODELLED = [
    ("Aerodynamic interference (rotor wash on hull and tail, hull on tail, hull on payload)",
     "The paper's results use its \"basic (noninterference) aerodynamic models\"; interference "
     "models (its ref. 13) are named for future turbulence studies.",
     "Not modelled: every component sees the free stream plus the gust field at its own point."),
    ("Unsteady aerodynamics",
     "Its payload model \"neglects ... unsteady aerodynamics known to be significant for detailed "
     "assessment of stability boundaries\"; hull and tail are quasi-steady too.",
     "Quasi-steady throughout; the only unsteady air loads are the apparent-mass (Kirchhoff) terms."),
    ("Payload aerodynamic discontinuities (hysteresis, separation bubbles)",
     "Neglected by the paper's quasi-steady container model.",
     "Neglected alike: smooth (C1) container loads: face drag, cross-flow drag and the "
     "small-angle transverse (galloping) force of a sharp-edged box."),
    ("Higher-order rotor dynamics",
     "The paper's rotors have flapping dynamics (the surge/sway/heave coupling it attributes to "
     "\"rotor flapping dynamics\"; coning and flapping of the loaded rotors).",
     "Quasi-static flapping (first harmonic, no flap or lag states), momentum inflow with the "
     "skewed wake's linear fore-aft gradient (Pitt-Peters), no rpm dynamics, no tip loss (in "
     "kappa), no stall or compressibility."),
    ("The mooring program",
     "One of the four NASA/STI programs (vehicle, payload, vehicle/payload, mooring).",
     "No mooring mast or mooring lines."),
    ("Sling mass and sling aerodynamics",
     "Neglected by the paper as well.", "Massless elastic cables, no air loads."),
    ("Fin deflections, rotor and propeller rpm as controls",
     "27 control points, 16 active; fins fixed at zero, rpms fixed.",
     "The same 16 active controls; fins and rpm are not controls."),
    ("Structural flexibility, ballonets and gas dynamics",
     "Not discussed (rigid hull; payload high-frequency modes noted for structural excitation).",
     "Rigid hull, fixed gas mass at 100 % fill; no superheat or ballonet air."),
    ("Hull gust gradients and turbulence in Fig. 8",
     "Fig. 8's gust acts on the tail only (no hull gradients); realistic turbulence with the "
     "four-point model is left for further study.",
     "Fig. 8 as the paper (tail only); the package also has Dryden turbulence and a four-point "
     "model, not used in this report."),
]

_LATERAL_STATES = ("v", "p", "r", "phi", "psi", "y_p", "phi_p", "psi_p")
_STATE_UNIT = {"u": "ft/s", "v": "ft/s", "p": "deg/s", "r": "deg/s", "phi": "deg", "psi": "deg", "y_p": "ft",
               "phi_p": "deg", "psi_p": "deg"}


# ============================================================================ settings
def _settings(quick: bool) -> dict:
    """Resolution of every part (full or quick)."""
    if quick:
        return {"power_speeds_ft_s": list(range(0, 165, 20)), "crosswind_ft_s": list(range(0, 31, 5)),
                "sweep_ft_s": [0, 35, 70, 105, 140], "fig7_duration_s": 10.0, "fig7_sample_s": 0.2,
                "fig8_duration_s": 12.0,
                "video": {"enabled": True, "width": 320, "height": 180, "fps": 2.0, "speed": 4.0,
                          "antialias": 0}}
    return {"power_speeds_ft_s": list(range(0, 165, 5)), "crosswind_ft_s": list(range(0, 31, 2)),
            "sweep_ft_s": list(range(0, 141, 10)), "fig7_duration_s": 60.0, "fig7_sample_s": 0.1,
            "fig8_duration_s": 60.0,
            "video": {"enabled": True, "width": 960, "height": 540, "fps": 12.0, "speed": 3.0}}


def _vehicle(path):
    from hla_mj.vehicle.definition import load_vehicle
    return load_vehicle(path)


def _clean(o):
    """JSON-ready: numpy to Python, NaN and inf to None, tuples to lists, keys to str."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (np.bool_,)):
        return bool(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        x = float(o)
        return x if math.isfinite(x) else None
    if isinstance(o, Path):
        return str(o)
    return o


def _mark(ok) -> str:
    return {True: "within", False: "**OUTSIDE**", None: "-"}[ok]


def _num(x, fmt: str = ".4g") -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_num(v, fmt) for v in x) + "]"
    if isinstance(x, (int, float, np.floating)):
        return format(float(x), fmt) if math.isfinite(float(x)) else "n/a"
    return str(x)


# ============================================================================ the stages
# Each stage is a top-level function (picklable for the worker processes):
# stage(out_dir: str, vehicle_path: str | None, settings: dict) -> dict (JSON-ready)
def _stage_table1(out: str, vpath, st: dict) -> dict:
    """Table 1: the model's properties against the paper's."""
    from hla_mj.core import units
    from hla_mj.analysis.info import vehicle_info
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
        ("hull weight (incl. 100 lb systems)", "lb", "hull_weight_lb", info["unloaded"]["hull"]["weight_lb"]),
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
    from hla_mj.paper.published import published
    from hla_mj.analysis.performance import power_curve
    from hla_mj.analysis.plots import plot_power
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
    from hla_mj.paper.published import published
    from hla_mj.analysis.performance import crosswind_curve
    from hla_mj.analysis.plots import plot_crosswind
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
    from hla_mj.analysis.modes import compare_table2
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
    from hla_mj.analysis.modes import fig6_trends, speed_sweep
    from hla_mj.paper.published import published
    from hla_mj.analysis.plots_modes import plot_fig6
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
    d = sw.as_dict()
    return {"figure": "fig6.png", "trends": trends, "trend_values": t, "speeds_ft_s": d["speeds_ft_s"],
            "modes": d["modes"], "failures": d["failures"],
            "beyond_control_limits": d["beyond_control_limits"]}


def _fig7_case(out: str, vpath, st: dict, config: str, steps, extra, figure: str) -> dict:
    from hla_mj.analysis.modes import fig7_comparison
    from hla_mj.analysis.plots_modes import plot_fig7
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
    from hla_mj.experiments.response import fig8_table, reproduce_fig8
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


#: The parts of the report: (key, label, function); the heavy ones first (scheduling).
STAGES: list[tuple[str, str, Callable]] = [
    ("fig8", "Fig. 8 gust runs + video", _stage_fig8),
    ("fig7_slung", "Fig. 7c-d slung steps", _stage_fig7_slung),
    ("fig7_unloaded", "Fig. 7a-b unloaded steps", _stage_fig7_unloaded),
    ("fig4", "Fig. 4 power", _stage_fig4),
    ("table1", "Table 1", _stage_table1),
    ("fig6", "Fig. 6 speed sweep", _stage_fig6),
    ("table2", "Table 2", _stage_table2),
    ("fig5", "Fig. 5 crosswind", _stage_fig5),
    ("fig2", "Fig. 2 aerodynamics", _stage_fig2),
]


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


# ============================================================================ calibrated parameters
def calibrated_parameters(vehicle=None) -> tuple[list[dict], str]:
    """The calibrated parameters, their values in the vehicle file, ranges and sources.

    :data:`CALIBRATED_PARAMETERS` is the one list: ``scripts/calibrate.py`` and
    ``scripts/calibrate_sling.py`` take their ``PARAMETERS`` from it, and the
    values come from the vehicle file (:func:`calibrated_values`).

    Returns
    -------
    rows : list of dict
        ``parameter`` (table.key), ``value``, ``low``, ``high``, ``why``,
        ``script``, ``targets``, ``in_range``.
    source : str
        Where the list came from.
    """
    v = vehicle if vehicle is not None else _vehicle(None)
    vals = calibrated_values(v)
    rows = [_cal_row(f"{table}.{key}", vals[f"{table}.{key}"], lo, hi, why, script)
            for table, key, lo, hi, why, script in CALIBRATED_PARAMETERS]
    return rows, ("hla_mj.paper.reproduce.CALIBRATED_PARAMETERS (the list scripts/calibrate.py and "
                  "scripts/calibrate_sling.py fit)")


def _cal_row(name, val, lo, hi, why, script) -> dict:
    return {"parameter": name, "value": val, "low": lo, "high": hi, "why": why, "script": script,
            "targets": _TARGETS[script],
            "in_range": None if val is None else bool(lo - 1e-12 <= val <= hi + 1e-12)}


def calibrated_values(v) -> dict:
    """The vehicle file's value of each calibrated parameter, ``"table.key"`` -> value
    (paper units; the LPU and sling entries are the symmetric layout's one number)."""
    t = v.toml
    s = t["payload"]["sling"]
    zh = float(np.mean(s["hull_points_z_ft"]))
    out = {"lpu.x_abs_ft": abs(t["lpu"]["x_ft"][0]), "lpu.y_abs_ft": abs(t["lpu"]["y_ft"][0]),
           "lpu.z_all_ft": float(t["lpu"]["z_ft"][0]),
           "payload.sling.hull_apex_x_ft": float(np.mean(np.abs(s["hull_points_x_ft"]))),
           "payload.sling.cg_drop_below_keel_ft": float(t["payload"]["cg_z_ft"]) - zh,
           "payload.sling.stiffness_lb_ft": float(s["stiffness_lb_ft"]),
           "payload.sling.damping_to_stiffness_s": float(s["damping_lb_s_ft"]) / float(s["stiffness_lb_ft"])}
    for table, key, *_ in CALIBRATED_PARAMETERS:
        if f"{table}.{key}" not in out:
            out[f"{table}.{key}"] = float(t[table][key])
    return out


# ============================================================================ progress
class _Bar:
    """One progress line on stderr for the stages (silent when not a terminal)."""

    def __init__(self, n: int, enabled: bool | None):
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.n, self.done, self.t0 = n, 0, time.perf_counter()

    def draw(self, running: list[str]) -> None:
        if not self.enabled:
            return
        k = int(30 * self.done / max(self.n, 1))
        el = time.perf_counter() - self.t0
        now = ", ".join(running)[:50]
        sys.stderr.write(f"\rreproduce [{'#' * k}{'.' * (30 - k)}] {self.done}/{self.n} parts  "
                         f"{el:5.0f} s  {now:<50}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            self.draw(["done"])
            sys.stderr.write("\n")
            sys.stderr.flush()


# ============================================================================ main entry
def reproduce(out_dir: str | Path, quick: bool = False, show_progress: bool | None = None, *,
              vehicle_path: str | Path | None = None, jobs: int | None = None) -> Path:
    """Run everything the paper publishes and write ``out_dir/report.md`` (and ``report.json``).

    Parameters
    ----------
    out_dir : path
        Folder for the report, its figures and the Fig. 8 runs (created; the
        files of an earlier run there are overwritten).
    quick : bool
        Coarser everything (fewer speeds, 10-12 s runs, a tiny video), for
        smoke tests.
    show_progress : bool, optional
        Progress bar on stderr (default: only on a terminal).
    vehicle_path : path, optional
        Vehicle file (default: the built-in BQR, the paper's vehicle).
    jobs : int, optional
        Parallel processes (default: one per core, at most one per part);
        1 runs every part in this process.

    Returns
    -------
    Path
        ``out_dir/report.md``.
    """
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    st = _settings(quick)
    vpath = None if vehicle_path is None else str(Path(vehicle_path).resolve())
    t0 = time.perf_counter()
    started = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    keys = [k for k, _, _ in STAGES]
    labels = {k: lab for k, lab, _ in STAGES}
    results, times, errors = {}, {}, {}
    bar = _Bar(len(keys), show_progress)
    n_jobs = max(1, min(len(keys), jobs or os.cpu_count() or 1))
    if n_jobs == 1:
        for k in keys:
            bar.draw([f"running: {labels[k]}"])
            _, r, dt, err = _run_stage((k, str(out), vpath, st))
            results[k], times[k] = r, dt
            if err:
                errors[k] = err
            bar.done += 1
    else:
        with cf.ProcessPoolExecutor(max_workers=n_jobs, mp_context=mp.get_context("spawn")) as ex:
            futs = {ex.submit(_run_stage, (k, str(out), vpath, st)): k for k in keys}
            pending = set(futs)
            last = "started"
            while pending:
                bar.draw([f"last finished: {last}"])
                done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                for f in done:
                    k, r, dt, err = f.result()
                    results[k], times[k] = r, dt
                    if err:
                        errors[k] = err
                    bar.done += 1
                    last = labels[k] + (" (FAILED)" if err else "")
    bar.close()
    cal_rows, cal_src = calibrated_parameters(_vehicle(vpath))
    wall = time.perf_counter() - t0
    vp = Path(vpath) if vpath else None
    if vp is None:
        from hla_mj.vehicle.definition import default_vehicle_path
        vp = default_vehicle_path()
    import mujoco
    from hla_mj import __version__
    meta = {"command": "hla-mj reproduce --out " + str(out_dir) + (" --quick" if quick else ""),
            "quick": quick, "started": started, "wall_time_s": wall, "jobs": n_jobs,
            "cpu_count": os.cpu_count(), "stage_wall_time_s": times, "settings": st,
            "vehicle": {"path": str(vp), "sha256_16": hashlib.sha256(vp.read_bytes()).hexdigest()[:16]},
            "versions": {"hla_mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
                         "python": platform.python_version()},
            "errors": errors}
    report = {"meta": meta, **{k: results.get(k, {}) for k in keys},
              "calibrated_parameters": {"source": cal_src, "rows": cal_rows},
              "not_modelled": [{"effect": a, "paper": b, "model": c} for a, b, c in NOT_MODELLED]}
    report["headline"] = _headline(report)
    report = _clean(report)
    (out / "report.json").write_text(json.dumps(report, indent=1, allow_nan=False))
    path = out / "report.md"
    path.write_text(_markdown(report))
    return path


def _headline(r: dict) -> dict:
    """Counts of the marked targets (Fig. 4, Fig. 5, Table 2, Table 1)."""
    f4 = [x for x in r.get("fig4", {}).get("headline", []) if x["tolerance"] is not None
          and x["quantity"].endswith("speed_ft_s")]
    f5 = r.get("fig5", {}).get("headline", [])
    t2 = r.get("table2", {}).get("cells", [])
    t1 = r.get("table1", {}).get("rows", [])
    cnt = lambda rows, k: {"within": sum(bool(x.get(k)) for x in rows), "of": len(rows)}  # noqa: E731
    return {"fig4_speeds": cnt(f4, "within"), "fig5_crosswind": cnt(f5, "within"),
            "table2_cells": cnt(t2, "ok"), "table1_rows": cnt(t1, "matches"),
            "table2_by_line": r.get("table2", {}).get("summary", {}).get("by_line", {})}


# ============================================================================ markdown
def _md_table(header: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |")
    return "\n".join(out)


def _markdown(r: dict) -> str:
    m = r["meta"]
    h = r["headline"]
    L = []
    a = L.append
    a("# Heavy-Lift Airship Dynamics, reproduced")
    a("")
    a(f"Every number below was computed in this run by `{m['command']}` ({m['started']}), on the "
      f"vehicle file `{Path(m['vehicle']['path']).name}` (sha256 {m['vehicle']['sha256_16']}), hla_mj "
      f"{m['versions']['hla_mj']}, MuJoCo {m['versions']['mujoco']}. Run time: **{m['wall_time_s']:.0f} s** "
      f"with {m['jobs']} parallel processes on {m['cpu_count']} cores"
      + (" (quick mode: coarser speeds, short runs, tiny video)" if m["quick"] else "") + ". "
      "The paper's values (\"Heavy-Lift Airship Dynamics\", J. Aircraft, 1983) are used only to compare. "
      "Units are the paper's: ft, lb, slug, s, deg, hp; roots in 1/s and rad/s. The machine-readable "
      "numbers are in `report.json`.")
    a("")
    if m["errors"]:
        a("**Parts that failed in this run** (their sections are empty):")
        for k, e in m["errors"].items():
            a(f"- `{k}`: {e.splitlines()[0]}")
        a("")
    a("## Summary")
    a("")
    a(_md_table(["targets (tolerance of the issue that set them)", "within"], [
        ["Table 2, lines a-e: omega and 1/T within 20 %, zeta within 0.05 or 25 %, same stability",
         f"{h['table2_cells']['within']}/{h['table2_cells']['of']} cells ("
         + ", ".join(f"{k}: {v}" for k, v in h["table2_by_line"].items()) + ")"],
        ["Fig. 4: max speed within 10 ft/s, max-range and max-endurance speeds within 15 ft/s",
         f"{h['fig4_speeds']['within']}/{h['fig4_speeds']['of']}"],
        ["Fig. 5: crosswind capability 8 +- 2 ft/s unloaded, 18 +- 4 ft/s loaded",
         f"{h['fig5_crosswind']['within']}/{h['fig5_crosswind']['of']}"],
        ["Table 1: properties within 0.5 %", f"{h['table1_rows']['within']}/{h['table1_rows']['of']}"]]))
    a("")
    _md_table1(r, a)
    _md_fig2(r, a)
    _md_fig4(r, a)
    _md_fig5(r, a)
    _md_table2(r, a)
    _md_fig6(r, a)
    _md_fig7(r, a)
    _md_fig8(r, a)
    _md_calibrated(r, a)
    a("## What the model does not capture")
    a("")
    a(_md_table(["effect", "the paper", "this model"],
                [[x["effect"], x["paper"], x["model"]] for x in r["not_modelled"]]))
    a("")
    a("## Run times")
    a("")
    labels = {k: lab for k, lab, _ in STAGES}
    a(_md_table(["part", "wall time, s"], [[labels.get(k, k), f"{v:.1f}"] for k, v in
                                           sorted(m["stage_wall_time_s"].items(), key=lambda kv: -kv[1])]
                + [["**total (parallel)**", f"**{m['wall_time_s']:.1f}**"]]))
    a("")
    return "\n".join(L)


def _md_table1(r, a):
    t = r.get("table1", {})
    a("## Table 1: geometric and inertial properties")
    a("")
    if not t:
        a("(not computed: see the failures above)\n")
        return
    a(_md_table(["quantity", "unit", "paper", "model", "matches (0.5 %)"],
                [[x["quantity"], x["unit"], _num(x["paper"], ",.6g"), _num(x["model"], ",.6g"),
                  {True: "yes", False: "**no**", None: "-"}[x["matches"]]] for x in t["rows"]]))
    a("")
    a("Properties the paper does not tabulate, as the model holds them (c.g. and c.v. from the hull nose, "
      "body axes x forward, z down; inertia about the c.g.; added mass: Lamb's prolate spheroid; slung: "
      "c.g. and inertia of the vehicle without its payload, weight with it):")
    a("")
    rows = []
    for c, p in t["properties"].items():
        I = p.get("inertia_slug_ft2") or [[None] * 3] * 3
        am = p.get("added_mass", {})
        rows.append([c, _num(p.get("weight_lb"), ",.0f"), _num(p.get("buoyancy_lb"), ",.0f"),
                     _num(p.get("buoyancy_ratio"), ".3f"), _num(p.get("cg_ft"), ".1f"),
                     _num([I[0][0], I[1][1], I[2][2]], ".3g"),
                     _num([am.get("m11_slug"), am.get("m22_slug"), am.get("i55_slug_ft2")], ".3g"),
                     _num(p.get("hover_power_hp"), ",.0f")])
    a(_md_table(["config", "weight, lb", "buoyancy, lb", "buoyancy ratio", "c.g., ft", "Ixx Iyy Izz, slug ft^2",
                 "added m11 m22 (slug), I55 (slug ft^2)", "hover power, hp"], rows))
    a("")


def _md_fig2(r, a):
    f = r.get("fig2", {})
    a("## Fig. 2: quasi-steady aerodynamics at 50 ft/s")
    a("")
    if not f:
        a("(not computed)\n")
        return
    a(f"![Fig. 2]({f['figure']})")
    a("")
    a(_md_table(["the paper says", "the model", "holds"],
                [[c["paper"], c["model"], "yes" if c["holds"] else "**no**"] for c in f["checks"]]))
    a("")


_F4_LABEL = {"max_speed_ft_s": "maximum speed at 6100 hp, ft/s",
             "max_range_speed_ft_s": "maximum-range speed, ft/s",
             "max_endurance_speed_ft_s": "maximum-endurance speed, ft/s",
             "hover_power_hp": "hover power, hp",
             "payload_aero_power_change_at_44_ft_s": "payload aerodynamics: power change at 44 ft/s, %"}


def _md_fig4(r, a):
    f = r.get("fig4", {})
    a("## Fig. 4: power required for trimmed forward flight")
    a("")
    if not f:
        a("(not computed)\n")
        return
    a(f"![Fig. 4]({f['figure']})")
    a("")
    rows = []
    for x in f["headline"]:
        rows.append([x["config"], _F4_LABEL.get(x["quantity"], x["quantity"]), _num(x["paper"], ".4g"),
                     _num(x["model"], ".4g"), "" if x["tolerance"] is None else _num(x["tolerance"], "g"),
                     _mark(x["within"])])
    a(_md_table(["config", "quantity", "paper", "model", "tolerance", "mark"], rows))
    a("")
    a("Trims neglect the payload's aerodynamics, as the paper's (last row: its effect at 44 ft/s). "
      f"Power available {f['curves']['unloaded']['power_available_hp']:.0f} hp.")
    fails = {c: s["trim_failures"] for c, s in f["curves"].items() if s["trim_failures"]}
    if fails:
        a(" Trims that failed (beyond a control limit): " + "; ".join(
            f"{c}: {', '.join(k + ' ft/s' for k in v)}" for c, v in fails.items()) + ".")
    a("")


def _md_fig5(r, a):
    f = r.get("fig5", {})
    a("## Fig. 5: trimming for hover in a steady crosswind")
    a("")
    if not f:
        a("(not computed)\n")
        return
    a(f"![Fig. 5]({f['figure']})")
    a("")
    a(_md_table(["config", "crosswind capability at the 12-deg lateral-cyclic limit, ft/s: paper", "model",
                 "tolerance", "mark"],
                [[x["config"], _num(x["paper"], "g"), _num(x["model"], ".3g"), _num(x["tolerance"], "g"),
                  _mark(x["within"])] for x in f["headline"]]))
    a("")


def _md_table2(r, a):
    t = r.get("table2", {})
    a("## Table 2: characteristic roots at 44 ft/s, controls fixed")
    a("")
    if not t:
        a("(not computed)\n")
        return
    a("Lines: a unloaded; b loaded, payload rigidly attached; c slung payload, vehicle modes; d payload on its "
      "sling under a hull held in steady flight; e slung payload, payload modes. `(1/T)`: real root s = -1/T "
      "(negative: divergent); `[zeta, omega]`: pair, omega in rad/s. Rule: " + t["rule"] + ".")
    a("")
    rows = []
    for x in t["cells"]:
        mark = _mark(x["ok"])
        if x["ok"] is False and x["within_tolerance"] and not x["same_stability"]:
            mark = "**OUTSIDE** (stability sign)"
        q = {"1/T_1_s": "1/T, 1/s", "omega_rad_s": "omega, rad/s"}.get(x["quantity"], x["quantity"])
        rows.append([x["line"], x["mode"], q, _num(x["paper"], ".4g"), _num(x["model"], ".4g"), mark])
    a(_md_table(["line", "mode", "quantity", "paper", "model", "mark"], rows))
    s = t["summary"]
    a("")
    a(f"Within tolerance: **{s['cells_within']}/{s['cells']}** cells ("
      + ", ".join(f"line {k}: {v}" for k, v in s["by_line"].items()) + ").")
    a("")
    a("### Modal ratios quoted in the paper's text")
    a("")
    a("Reported beside the paper's, unmarked (no tolerance was set for them). Damping shares: the exact "
      "split of the mode's decay rate by component (`damping share`) and the component's share of the "
      "classical damping derivative (`share of M_q`, `share of X_u`).")
    a("")
    a(_md_table(["line", "mode", "quantity", "paper", "model"],
                [[x["line"], x["mode"], x["quantity"], _num(x["paper"], ".3g"), _num(x["model"], ".3g")]
                 for x in t["modal_ratios"]]))
    a("")


def _md_fig6(r, a):
    f = r.get("fig6", {})
    a("## Fig. 6: migration of the unloaded vehicle's roots with speed")
    a("")
    if not f:
        a("(not computed)\n")
        return
    a(f"![Fig. 6]({f['figure']})")
    a("")
    a(f"Trims at alpha = 0 from {f['speeds_ft_s'][0]:g} to {f['speeds_ft_s'][-1]:g} ft/s "
      f"({len(f['speeds_ft_s'])} speeds).")
    a("")
    a(_md_table(["the paper says", "the model", "holds"],
                [[x["paper"], x["model"], "yes" if x["holds"] else "**no**"] for x in f["trends"]]))
    a("")


def _md_fig7(r, a):
    a("## Fig. 7: pitch attitude after surge-command steps, 44 ft/s, open loop")
    a("")
    a("6-DOF nonlinear (MuJoCo, RK4) against the decoupled 3-DOF linear model of the same trim (and, for "
      "reference, the full coupled linear model). The paper: unloaded, 0.16 deg \"compare very well\", 2 deg "
      "\"discrepancy ... more noticeable\" but the character kept; slung, 0.2 and 10 deg: \"during the first "
      "15 s, the comparison is good\", then the linear response diverges (longitudinal/lateral coupling).")
    a("")
    rows = []
    for k, panel in (("fig7_unloaded", "ab"), ("fig7_slung", "cd")):
        f = r.get(k, {})
        if not f:
            continue
        a(f"![Fig. 7 {f['config']}]({f['figure']})")
        a("")
        for (s, e), p in zip(f["steps"].items(), panel):
            rows.append([f"7{p}", f["config"], s, _num(e["peak_nonlinear_deg"], ".3g"),
                         _num(e["max_abs_error_deg"], ".3g"), _num(e["relative_error"], ".3g"),
                         _num(e["first_15_s_relative_error"], ".3g"), _num(e["relative_error_full"], ".3g")])
    if rows:
        a(_md_table(["panel", "config", "step, deg", "peak |dtheta| nonlinear, deg",
                     "max error 3-DOF linear, deg", "relative error", "relative error, first 15 s",
                     "relative error, full linear"], rows))
        a("")
    f = r.get("fig7_slung", {})
    big = list(f.get("steps", {}).values())[-1] if f.get("steps") else {}
    if big.get("lateral_peak_nonlinear"):
        a(f"Lateral states after the {list(f['steps'])[-1]} deg slung step (largest excursion; the decoupled "
          "model has none):")
        a("")
        a(_md_table(["state", "nonlinear", "full coupled linear"],
                    [[k.rsplit("_", 1)[0] + ", " + k.rsplit("_", 1)[1], _num(v, ".3g"),
                      _num(big["lateral_peak_linear_full"].get(k), ".3g")]
                     for k, v in big["lateral_peak_nonlinear"].items()]))
        a("")
        u_end = big.get("airspeed_end_nonlinear_ft_s")
        v_pitch = (r.get("fig6", {}).get("trend_values", {}) or {}).get("pitch_unstable_from_ft_s")
        if u_end is not None:
            a(f"Airspeed at the end of the {list(f['steps'])[-1]} deg step: {u_end:.1f} ft/s nonlinear, "
              f"{big['airspeed_end_linear_full_ft_s']:.1f} ft/s full linear (trim {f['speed_ft_s']:.0f} ft/s)"
              + (f"; the model's pitch oscillation is unstable above {v_pitch:.0f} ft/s (Fig. 6, unloaded)"
                 if v_pitch is not None else "") + ".")
            a("")
        if (big.get("peak_nonlinear_deg") or 0.0) > 80.0:
            a("The nonlinear pitch attitude of this run passes 90 deg, where the Euler angles phi and psi jump "
              "by 180 deg: their 180-deg peaks are that singularity, not lateral motion (v, p, r and y_p are).")
            a("")


def _md_fig8(r, a):
    f = r.get("fig8", {})
    a("## Fig. 8: response to a 5 ft/s, 4 s one-minus-cosine down-gust on the tail (unloaded, 44 ft/s)")
    a("")
    if not f:
        a("(not computed)\n")
        return
    a(f"![Fig. 8]({f['figure']})")
    a("")
    o, c = f["open_loop"], f.get("closed_loop", {})
    rows = [["theta: peak change, deg", _num(o.get("peak_abs_delta"), ".3g"), _num(c.get("peak_abs_delta"), ".3g")],
            ["theta: period after the gust, s", _num(o.get("period_s"), ".3g"), _num(c.get("period_s"), ".3g")],
            ["theta: damping ratio of the fit", _num(o.get("damping_ratio"), ".3g"),
             _num(c.get("damping_ratio"), ".3g")],
            ["run wall time, s", _num(o.get("wall_time_s"), ".3g"), _num(c.get("wall_time_s"), ".3g")]]
    a(_md_table(["", "open loop (solid)", "closed loop (dotted)"], rows))
    a("")
    ch = f.get("checks", {})
    a("The paper: the open-loop response is \"dominated by the pitch mode\" (model: period "
      f"{_num(ch.get('open_loop_pitch_period_s'), '.3g')} s; compare Table 2 line a above); the closed loop, "
      "all six axes with attitude and rate feedback and proportional plus integral paths, clearly suppresses "
      f"the disturbance (model: closed/open theta peak {_num(ch.get('closed_to_open_theta_peak'), '.2f')}; "
      f"{ch.get('suppressed_rule')}: "
      + {True: "holds", False: "**does not hold**", None: "n/a"}[ch.get("suppressed")] + ").")
    if f.get("warnings"):
        a("")
        a("Warnings of the runs: " + "; ".join(f"`{w}`" for w in f["warnings"]))
    a("")
    v = f.get("video", {})
    a(f"### Video of the {'closed' if v.get('run') == 'closed_loop' else 'open'}-loop gust run")
    a("")
    if v.get("file"):
        a(f"[{v['file']}]({v['file']}): {v.get('frames')} frames, {v.get('width')} x {v.get('height')} at "
          f"{_num(v.get('fps'), 'g')} frames/s, {_num(v.get('flight_s'), 'g')} s of flight at "
          f"{_num(v.get('speed'), 'g')} x real time ({_num(v.get('render_time_s'), '.0f')} s to render).")
        if f.get("video_still"):
            a("")
            a(f"![a frame of the video]({f['video_still']})")
    else:
        a("(no video: " + "; ".join(v.get("warnings", [])) + ")")
    a("")


def _md_calibrated(r, a):
    c = r["calibrated_parameters"]
    a("## Calibrated parameters")
    a("")
    a("The paper gives Table 1 and its results, not these. Each is marked \"calibrated\" in the vehicle file, "
      "adjusted within the plausible range stated there by bounded least squares against the targets named "
      f"(one parameter set for every result). List from {c['source']}; values from the vehicle file.")
    a("")
    a(_md_table(["parameter", "value", "range", "why the range", "calibrated by", "against"],
                [[x["parameter"], _num(x["value"], ".4g"), f"{_num(x['low'], 'g')} to {_num(x['high'], 'g')}"
                  + ("" if x["in_range"] in (True, None) else " (**value outside**)"), x["why"], x["script"],
                  x["targets"]] for x in c["rows"]]))
    a("")


# ============================================================================ CLI
def _cmd_reproduce(args) -> int:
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
