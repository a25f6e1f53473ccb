"""The report's Markdown (``report.md``): one section per table and figure, paper beside
model, each target marked; and what the model does not represent.
"""
from __future__ import annotations

from pathlib import Path

from hla_mj.paper.formatting import _mark, _num
from hla_mj.paper.interference_mixing import markdown_interference_mixing
from hla_mj.paper.mooring_section import md_mooring
from hla_mj.paper.payload_ops import markdown_payload_ops
from hla_mj.paper.stages import _F4_LABEL, STAGES
from hla_mj.paper.turbulence_study import markdown_turbulence_study

__all__ = ["NOT_MODELLED"]


#: What the paper mentions that the model does not capture: (effect, the paper, the model).
NOT_MODELLED = [
    ("Aerodynamic interference (rotor wash on hull and tail, hull on tail, hull on payload)",
     "The paper's results use its \"basic (noninterference) aerodynamic models\"; interference "
     "models (its ref. 13) are named for future turbulence studies.",
     "Off in this report's tables and figures, as the paper's: every component sees the free stream "
     "plus the gust field at its own point. In the step behind `[interference]` (issue 27, off by "
     "default): the hull's potential flow at the tail panels and the hubs, the rotor wakes' download "
     "on the hull's top and the LPUs' structure and their velocity at the tail and the propellers; "
     "their effect on Fig. 4, Table 2 line a and Fig. 8 in the section beyond the paper; the "
     "wakes' velocity at the payload container in its aerodynamics (`container_wake`: none for "
     "this layout, whose container hangs between the wakes). Not modelled: rotor-on-rotor."),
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
     "Quasi-static flapping by default (first harmonic; [rotor] flapping = \"first-order\" makes each "
     "TPP tilt a state, Chen's 16 / (gamma Omega) lag: it moves no root at 44 ft/s by more "
     "than 0.3 %), no lag states, momentum inflow with the "
     "skewed wake's linear fore-aft gradient (Pitt-Peters), rpm dynamics only with "
     "[drive_train] enabled (default: the speed is a control, set directly), no tip loss (in "
     "kappa), no stall or compressibility."),
    ("The mooring program's lines and ground handling",
     "One of the four NASA/STI programs (vehicle, payload, vehicle/payload, mooring); it "
     "publishes no mooring result.",
     "The mast is modelled (the ship on a ball at the nose: equilibria, modes, mast loads, wind "
     "shift and the yaw loop in the mooring section above); no mooring lines, mast flexibility "
     "or ground crew."),
    ("Sling mass and sling aerodynamics",
     "Neglected by the paper as well.", "Massless elastic cables, no air loads."),
    ("Fin deflections, rotor and propeller rpm as controls",
     "27 control points, 16 active; fins fixed at zero, rpms fixed.",
     "All 27 are ctrl channels (issue 27): the 16 the mixer drives, the three fin commands onto "
     "the ruddervators' surfaces (thin-airfoil flap theory) and each LPU's rotor and propeller "
     "speed (the rotor model at that speed); linearize names a B column for each. The mixer "
     "takes a subset and can mix fins and rotor speed in ([mixer]); the example's 16-control "
     "mixer, fins at zero and rated rpm stay the default. The speeds are set directly, within "
     "[drive_train]'s range; with [drive_train] enabled (off by default) each shaft's speed "
     "and governor are states of the step (inertia, PI governor, engine torque and Fig. 4 "
     "power limit) and the speed controls their set points. Trim takes any of the 27 as "
     "held at a value or as unknowns (the freedom to a weighted minimum norm of the "
     "moment-sharing deflections); the mixing study above re-trims with the fins at speed."),
    ("Structural flexibility, ballonets and gas dynamics",
     "Not discussed (rigid hull; payload high-frequency modes noted for structural excitation).",
     "Rigid hull, fixed gas mass at 100 % fill; no superheat or ballonet air."),
    ("Hull gust gradients and turbulence in Fig. 8",
     "Fig. 8's gust acts on the tail only (no hull gradients); realistic turbulence with the "
     "four-point model is left for further study.",
     "Fig. 8 as the paper (tail only). The study the paper leaves for later is in the section "
     "\"the turbulence study the paper calls for\" above: four-point Dryden turbulence, the "
     "closed-loop vehicle, with and without the interference models, a campaign of seeds."),
]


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
    _md_margins(r, a)
    markdown_payload_ops(r, a)
    md_mooring(r, a, _md_table)
    markdown_interference_mixing(r, a, _md_table)
    markdown_turbulence_study(r, a, _md_table)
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
    a("Table 1's hull weight is read as holding the lifting gas: its 88,900 lb are the structure (the "
      "vehicle file's hull.structure_weight_lb, 73,070 lb) and the helium inside the envelope (derived from "
      "the volume, the gas density and the fill, 15,830 lb), and "
      "the rotors carry the composite weight less the displaced air (the README's \"How close it is\" gives "
      "the paper's results that require this reading).")
    a("")
    a("Properties the paper does not tabulate, as the model holds them (c.g. and c.v. from the hull nose, "
      "body axes x forward, z down; inertia about the c.g.; added mass: the hull's own by the vehicle "
      "file's [added_mass] method, the panel method on its meridian by default (the tail's, rotor discs' and "
      "container's, and the coupled total, in `hla-mj info --json`); slung: "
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
    a("`before`: the model before issue 26 (the hull's apparent mass Lamb's spheroid, the structure's "
      "radii the thin spheroid's; recorded in `hla_mj/paper/table2_before_issue26.toml`), beside the paper "
      "and the model as it is now (apparent mass from the real shapes, every body's, coupled). `10 %`: "
      "issue 26's goal for the frequency and 1/T cells.")
    a("")
    from hla_mj.paper.table2 import before_issue26, within_goal
    before = before_issue26()
    rows = []
    n_goal = n_goal_before = n_freq = 0
    for x in t["cells"]:
        mark = _mark(x["ok"])
        if x["ok"] is False and x["within_tolerance"] and not x["same_stability"]:
            mark = "**OUTSIDE** (stability sign)"
        q = {"1/T_1_s": "1/T, 1/s", "omega_rad_s": "omega, rad/s"}.get(x["quantity"], x["quantity"])
        b = before.get((x["line"], x["mode"], x["quantity"]))
        g, gb = within_goal(x["quantity"], x["paper"], x["model"]), within_goal(x["quantity"], x["paper"], b)
        if g is not None:
            n_freq += 1
            n_goal += g
            n_goal_before += bool(gb)
        goal = "" if g is None else ("yes" if g else "no") + f" (before: {'yes' if gb else 'no'})"
        rows.append([x["line"], x["mode"], q, _num(x["paper"], ".4g"), _num(b, ".4g"), _num(x["model"], ".4g"),
                     mark, goal])
    a(_md_table(["line", "mode", "quantity", "paper", "before", "model", "mark", "10 %"], rows))
    s = t["summary"]
    a("")
    a(f"Within tolerance: **{s['cells_within']}/{s['cells']}** cells ("
      + ", ".join(f"line {k}: {v}" for k, v in s["by_line"].items()) + ").")
    a(f"Frequency and 1/T cells within 10 % of the paper: **{n_goal}/{n_freq}** (before issue 26: "
      f"{n_goal_before}/{n_freq}).")
    a("")
    a("### Modal ratios quoted in the paper's text")
    a("")
    a("Reported beside the paper's, unmarked (no tolerance was set for them). Damping shares: the exact "
      "split of the mode's decay rate by component (`damping share`) and the component's share of the "
      "classical damping derivative (`share of M_q`, `share of X_u`). Phases in (-180, 180] deg, "
      "negative a lag (the paper's 273.3 deg for theta leads u is -86.7).")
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
    lat = big.get("lateral_peak_nonlinear") or {}
    # Rounding level: the finite-difference linear model of a mirror-symmetric ship keeps lateral
    # couplings of order 1e-12, so its "lateral response" to a surge step is noise far below this.
    zero = 1e-6
    if lat and max(abs(v) for v in list(lat.values()) + list(big["lateral_peak_linear_full"].values())) < zero:
        a(f"Lateral states after the {list(f['steps'])[-1]} deg slung step: none, nonlinear and full linear "
          f"(every one of {', '.join(k.rsplit('_', 1)[0] for k in lat)} stays below {zero:g}, rounding; "
          "the nonlinear run's exactly 0). The vehicle is mirror-"
          "symmetric about its plane of symmetry, its rotors and propellers turning in mirrored senses "
          "(`lpu.rotor_direction`, `propeller_direction` = [1, -1, 1, -1]), so a surge step, itself "
          "symmetric, excites no lateral state. The paper's \"longitudinal/lateral coupling\" needs an "
          "asymmetry this vehicle does not have (all rotors turning one way, for one).")
        a("")
    elif lat:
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


def _md_margins(r, a):
    g = r.get("margins", {})
    a("## Flight control loop margins at 44 ft/s (beyond the paper)")
    a("")
    if not g:
        a("(not computed)\n")
        return
    a("Each of the six loops of the example FCS (models/bqr/controller.toml) broken at its output, the "
      "other five closed (python-control's `stability_margins`; `hla-mj margins`). GM: gain increase "
      "margin, GM-: gain reduction margin (loops whose broken transfer has right-half-plane poles), PM: "
      "the smallest phase change at a gain crossover, delay: the smallest added delay that destabilises "
      "(the 20 Hz controller's hold adds 0.025 s on average); inf: no phase crossover, no gain can "
      "destabilise the loop that way.")
    a("")
    for cfg, d in g.get("configs", {}).items():
        def db(x, none):          # JSON has no infinity: no crossing is None there
            return none if x is None else _num(x, ".1f")
        rows = [[lp["channel"], db(lp.get("gain_margin_db"), "inf"), db(lp.get("gain_reduction_margin_db"), "-inf"),
                 _num(lp.get("phase_margin_deg"), ".1f"), _num(lp.get("gain_crossover_rad_s"), ".3f"),
                 _num(lp.get("delay_margin_s"), ".2f")] for lp in d.get("loops", [])]
        a(f"**{cfg}**, closed loop {'stable' if d.get('closed_loop_stable') else '**unstable**'} "
          f"(max Re {_num(d.get('max_real_1_s'), '+.4f')} 1/s):")
        a("")
        a(_md_table(["loop", "GM, dB", "GM-, dB", "PM, deg", "crossover, rad/s", "delay margin, s"], rows))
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
