"""Report part beyond the paper (issue 27): rotor-wake and hull-flow interference at the
trims, and the control-mixing selection study (the 16-control mixer against the fins added
at speed, each re-trimmed: margins over the speed range and the control that saturates
first, each way).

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
from hla_mj.paper.formatting import _num

__all__ = ["stage_interference_mixing", "markdown_interference_mixing", "with_without",
           "INTERFERENCE_ON", "INTERFERENCE_CASES"]

_SPEEDS = (0.0, 20.0, 44.0, 80.0, 110.0, 140.0)
_QUICK_SPEEDS = (0.0, 44.0)


def stage_interference_mixing(out: str, vpath, st: dict) -> dict:
    """Trim unloaded and slung at each speed; the interference survey and the mixing margins."""
    from hla_mj.analysis.interference import hull_flow_of, survey, survey_table
    from hla_mj.analysis.mixing import ganged_fin_gains, mixing_selection, selection_table
    from hla_mj.analysis.trim import TrimError, trimmed
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle(vpath)
    flow = hull_flow_of(v)
    speeds = _QUICK_SPEEDS if st.get("quick") else _SPEEDS
    tail = v.components["tail"]
    gains = ganged_fin_gains(v.mixer, float(tail.flap_limit))
    res = {"speeds_ft_s": list(speeds), "interference": {}, "failed": {},
           "hull_flow_residual": flow.residual,
           "fins": {"chord_fraction": tail.flap_chord_fraction, "limit_deg": tail.flap_limit / units.DEG,
                    "fin_pitch_gain": gains["fin_pitch_gain"], "fin_yaw_gain": gains["fin_yaw_gain"]}}
    for cfg in ("unloaded", "slung"):
        ip = []
        for s in speeds:
            try:
                with trimmed(cfg, s, vehicle=v) as (_ship, op):
                    ip.append(survey(v, op, flow))
            except TrimError as e:
                res["failed"][f"{cfg} {s:g} ft/s"] = str(e)
        res["interference"][cfg] = survey_table(ip)
    res["mixing_selection"] = selection_table(mixing_selection(v, speeds_ft_s=speeds, failed=res["failed"]))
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
    return _num(x, fmt, missing="-")


def short_control(name) -> str:
    """A control's name for a table cell: ``lpu1_rotor_longitudinal_cyclic`` -> ``1 lon cyc``."""
    if not name:
        return "-"
    for long, short in (("_rotor_collective", " coll"), ("_rotor_lateral_cyclic", " lat cyc"),
                        ("_rotor_longitudinal_cyclic", " lon cyc"), ("_propeller_collective", " prop")):
        if name.endswith(long):
            return name[3:-len(long)] + short
    return name


def margin_cell(x: dict, c: str) -> str:
    unit = "ft_s2" if c in ("surge", "sway", "heave") else "deg_s2"
    return (f"{_f(x[f'{c}+_{unit}'], '.2f')} ({short_control(x[c + '+_saturates'])}) / "
            f"{_f(x[f'{c}-_{unit}'], '.2f')} ({short_control(x[c + '-_saturates'])})")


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
    rows = p.get("mixing_selection")
    if rows:
        fins = p["fins"]
        a("**Control mixing selection, re-trimmed** (the paper's abstract: \"trim calculations show "
          "the importance of control mixing selection\"). Two mixers at each speed: the vehicle "
          "file's 16-control mixer, trimmed on its six commands; and, from 44 ft/s up, the fins "
          f"added ({fins['chord_fraction']:.0%}-chord ruddervators, {fins['limit_deg']:.0f} deg): "
          f"elevator and rudder mixed into the pitch and yaw commands ({fins['fin_pitch_gain']:.2f} and "
          f"{fins['fin_yaw_gain']:.2f} deg per deg, ganged so that the fins reach their stops with the "
          "rotor controls they work with), trimmed with the elevator and rudder free (trim's "
          "minimum-norm allocation: `hla_mj.analysis.trim`). Each command's margin each way from "
          "the trim, as the acceleration it still gives before the first control (or tail surface) "
          "saturates, and which (`hla_mj.analysis.mixing.mixing_selection`); pitch, yaw, roll in "
          "deg/s^2, heave (up) and surge in ft/s^2.")
        a("")
        a(table(["config", "speed, ft/s", "mixer", "power, hp", "elevator, deg", "pitch command, deg",
                 "tightest at trim (margin, deg)", "heave + / -", "pitch + / -", "yaw + / -", "roll + / -",
                 "surge + / -"],
                [[x["config"], _f(x["speed_ft_s"], ".0f"), x["mixer"], _f(x["power_hp"], ".0f"),
                  _f(x["elevator_deg"], ".2f"), _f(x["pitch_command_deg"], ".2f"),
                  f"{short_control(x['tightest'])} ({_f(x['tightest_margin_deg'], '.2f')})"]
                 + [margin_cell(x, c) for c in ("heave", "pitch", "yaw", "roll", "surge")]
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
