"""Report part beyond the paper (issue 27): rotor-wake and hull-flow interference at the
trims, and the control-mixing selection study (margins of the 16-control mixer over the
speed range, with the fins' moment authority at speed).

The paper's own tables and figures keep its noninterference models (the vehicle file's
``[interference] enabled = false``). Here: the survey of the models of
:mod:`hla_mj.forces.rotor_wake` and :mod:`hla_mj.forces.hull_flow` at the noninterference
trims (:mod:`hla_mj.analysis.interference`), and Fig. 4's power, Table 2 line a and
Fig. 8 recomputed with the interference models in the step (``INTERFERENCE_ON``) beside
the same functions' results without.
"""
from __future__ import annotations

import math

import numpy as np

from hla_mj.core import units

__all__ = ["stage_interference_mixing", "markdown_interference_mixing", "with_without",
           "INTERFERENCE_ON", "INTERFERENCE_CASES"]

_SPEEDS = (0.0, 20.0, 44.0, 80.0, 110.0, 140.0)
_QUICK_SPEEDS = (0.0, 44.0)


def stage_interference_mixing(out: str, vpath, st: dict) -> dict:
    """Trim unloaded and slung at each speed; the interference survey and the mixing margins."""
    from hla_mj.analysis.interference import hull_flow_of, survey, survey_table
    from hla_mj.analysis.mixing import FIN_DEFAULTS, mixing_point, mixing_table
    from hla_mj.analysis.trim import TrimError, trimmed
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle(vpath)
    flow = hull_flow_of(v)
    speeds = _QUICK_SPEEDS if st.get("quick") else _SPEEDS
    res = {"speeds_ft_s": list(speeds), "interference": {}, "mixing": {}, "failed": {},
           "hull_flow_residual": flow.residual, "fins": dict(FIN_DEFAULTS)}
    for cfg in ("unloaded", "slung"):
        ip, mp_ = [], []
        for s in speeds:
            try:
                with trimmed(cfg, s, vehicle=v) as (_ship, op):
                    ip.append(survey(v, op, flow))
                    mp_.append(mixing_point(v, op))
            except TrimError as e:
                res["failed"][f"{cfg} {s:g} ft/s"] = str(e)
        res["interference"][cfg] = survey_table(ip)
        res["mixing"][cfg] = mixing_table(mp_)
    res["with_without"] = _with_without(v, st)
    return res


#: The vehicle override that turns every interference model in the step on.
INTERFERENCE_ON = {"interference": {"enabled": True}}


#: Each model alone (for :func:`with_without`'s ``cases``; scripts/interference_effects.py).
INTERFERENCE_CASES = {"without": {}, "hull flow": {"interference": {"hull_flow": True}},
                      "rotor wake": {"interference": {"rotor_wake": True}}, "with": INTERFERENCE_ON}


def _with_without(v, st: dict) -> dict:
    """Fig. 4 power, Table 2 line a and Fig. 8 with the interference models in the step
    against without (the paper's): each computed by the same function on both vehicles."""
    return with_without(v, quick=st.get("quick", False))


def with_without(v, quick: bool = False, cases=None, speeds=None) -> dict:
    """Fig. 4 power, Table 2 line a and Fig. 8 for each case of ``cases`` (tag -> vehicle
    override; default ``without`` and ``with`` = :data:`INTERFERENCE_ON`), each by the same
    function on each vehicle; ``speeds`` (ft/s) Fig. 4's (default 0 to 160 by 10, quick 0,
    44, 100)."""
    from hla_mj.analysis.performance import power_curve
    from hla_mj.experiments.runner import run_experiment
    from hla_mj.paper.fig8 import fig8_table
    from hla_mj.paper.table2 import compare_table2
    cases = cases if cases is not None else {"without": {}, "with": INTERFERENCE_ON}
    if speeds is None:
        speeds = (0.0, 44.0, 100.0) if quick else tuple(float(x) for x in range(0, 161, 10))
    vehicles = {tag: (v.with_overrides(ov) if ov else v) for tag, ov in cases.items()}
    out = {"fig4": {}, "table2_a": [], "fig8": {}}
    hp = 1.0 / units.HP
    for cfg in ("unloaded", "loaded"):
        rows = {}
        for tag, veh in vehicles.items():
            pc = power_curve(veh, cfg, speeds, show_progress=False)
            rows[tag] = {"power_hp": [None if not math.isfinite(x) else float(x * hp) for x in pc.power],
                         "max_speed_ft_s": pc.summary().get("max_speed_ft_s")}
        out["fig4"][cfg] = {"speeds_ft_s": list(speeds), **rows}
    t2 = {tag: compare_table2("a", vehicle=veh).rows for tag, veh in vehicles.items()}
    first = next(iter(t2))
    for k, r0 in enumerate(t2[first]):
        if r0["quantity"] in ("zeta", "omega_rad_s", "1/T_1_s"):
            out["table2_a"].append({"mode": r0["mode"], "quantity": r0["quantity"], "paper": r0["paper"],
                                    **{tag: rows[k]["model"] for tag, rows in t2.items()}})
    dur = 12.0 if quick else 60.0
    for tag, ov in cases.items():
        t = fig8_table(False, dur)
        if ov:
            t["vehicle"]["overrides"] = ov
        rec = run_experiment(t, progress=False).recording
        out["fig8"][tag] = {c: float(np.max(np.abs(rec[c] - rec[c][0])))
                            for c in ("theta_deg", "q_deg_s", "airspeed_ft_s", "hdot_ft_s", "alpha_deg")}
    return out


def _f(x, fmt=".3g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, fmt)


def markdown_interference_mixing(r: dict, a, table) -> None:
    """The report's section (beyond the paper)."""
    p = r.get("interference_mixing")
    if not p:
        return
    a("## Beyond the paper: interference and control mixing selection")
    a("")
    a("The paper's results use its noninterference models, and so do this report's tables and "
      "figures above. Here the interference models (issue 27: `hla_mj/forces/rotor_wake.py`, a "
      "momentum-theory wake with Glauert/Heyson-Katzoff skew; `hla_mj/forces/hull_flow.py`, the "
      "hull's potential flow from source and doublet lines of its own profile) are evaluated at "
      "the noninterference trims. Download: the hull's and the container's up-facing surfaces "
      "in each wake, and each LPU's own nacelle and outrigger under its rotor (assumed plan: "
      "`hla_mj.analysis.interference.LPU_PLAN`). Power: each rotor re-solved for its trim thrust with the hull's flow and "
      "the other rotors' wakes at its hub (a first-order estimate, not a re-trim).")
    a("")
    for cfg, rows in p["interference"].items():
        if not rows:
            continue
        a(f"**Interference, {cfg}**")
        a("")
        a(table(["speed, ft/s", "rotor thrust, lb", "v_i, ft/s", "download hull + container, lb (% T)",
                 "download LPU nacelles + outriggers, lb (% T)",
                 "wake at tail, ft/s", "front wake below the tail a.c., ft", "hull flow at front hub (u, v, w), ft/s",
                 "hull flow at tail panel, ft/s", "rotor power, hp", "with interference, hp"],
                [[_f(x["speed_ft_s"], ".0f"), _f(x["rotor_thrust_lb"], ".0f"),
                  _f(x["induced_velocity_ft_s"], ".3g"),
                  f"{_f(x['hull_download_lb'] + x['container_download_lb'], '.0f')} "
                  f"({_f(x['download_pct_thrust'], '.2f')} %)",
                  f"{_f(x['lpu_download_lb'], '.0f')} ({_f(x['lpu_download_pct_thrust'], '.2f')} %)",
                  _f(x["tail_wake_velocity_max_ft_s"], ".2g"),
                  _f(x["wake_below_tail_ft"][0], ".0f"),
                  ", ".join(f"{c:.2f}" for c in x["hull_flow_at_front_hubs_ft_s"]),
                  ", ".join(f"{c:.2f}" for c in x["hull_flow_at_tail_ft_s"]),
                  _f(x["rotor_power_hp"], ".0f"), _f(x["rotor_power_interference_hp"], ".0f")]
                 for x in rows]))
        a("")
    a("**Control mixing selection** (the 16-control mixer of the vehicle file): each command's "
      "margin each way from its trim value (deg of command) and the control that saturates "
      "first; the fins' moment at their limit (30 % chord ruddervators, 25 deg: "
      "`hla_mj.analysis.mixing.FIN_DEFAULTS`) against the rotors' remaining pitch and yaw "
      "command margin.")
    a("")
    for cfg, rows in p["mixing"].items():
        if not rows:
            continue
        a(table(["config", "speed, ft/s", "tightest control (margin, deg)",
                 "heave + / -", "pitch + / -", "yaw + / -", "surge + / -",
                 "pitch moment rotors / fins, ft lb", "yaw moment rotors / fins, ft lb"],
                [[cfg, _f(x["speed_ft_s"], ".0f"),
                  f"{x['tightest_control']} ({_f(x['tightest_margin_deg'], '.2f')})"]
                 + [f"{_f(x[c + '+_margin_deg'], '.1f')} ({x[c + '+_saturates']}) / "
                    f"{_f(x[c + '-_margin_deg'], '.1f')} ({x[c + '-_saturates']})"
                    for c in ("heave", "pitch", "yaw", "surge")]
                 + [f"{x['pitch_moment_rotors_ft_lb']:,} / {x['pitch_moment_fins_ft_lb']:,}",
                    f"{x['yaw_moment_rotors_ft_lb']:,} / {x['yaw_moment_fins_ft_lb']:,}"]
                 for x in rows]))
        a("")
    ww = p.get("with_without")
    if ww:
        a("**With the interference models in the step against without** (the vehicle override "
          "`[interference] enabled = true`: the hull's potential flow at the tail panels and the "
          "hubs, and the rotor wakes' download on the hull's top and the LPUs' structure and their "
          "velocity at the tail panels and the propellers; every other number of this report is "
          "without).")
        a("")
        for cfg, d in ww["fig4"].items():
            a(table(["Fig. 4, " + cfg, *[f"{s:g} ft/s" for s in d["speeds_ft_s"]], "max speed, ft/s"],
                    [[tag + ", hp", *[_f(x, ".0f") for x in d[tag]["power_hp"]], _f(d[tag]["max_speed_ft_s"], ".1f")]
                     for tag in ("without", "with")]))
            a("")
        a(table(["Table 2 line a", "quantity", "paper", "without", "with", "change"],
                [[x["mode"], x["quantity"], _f(x["paper"]), _f(x["without"]), _f(x["with"]),
                  _f(None if x["with"] is None or x["without"] is None else x["with"] - x["without"], "+.3g")]
                 for x in ww["table2_a"]]))
        a("")
        chans = list(ww["fig8"]["without"])
        a(table(["Fig. 8 open loop, peak change", *chans],
                [[tag, *[_f(ww["fig8"][tag][c], ".4g") for c in chans]] for tag in ("without", "with")]))
        a("")
    if p.get("failed"):
        a("Trims that failed: " + "; ".join(f"{k}: {v.splitlines()[0]}" for k, v in p["failed"].items()))
        a("")
