"""Beyond the paper: payload operations in the report (the job the paper's flight
control system is built for: "payload pickup and drop, especially in gusty
environments").

Two example experiments of ``examples/experiments`` run here: the release of the
container by the slung ship hovering with the container 200 ft up, with the flight
control system (position hold and the hook-load feed-forward) and with the controls
fixed, and the pickup from the ground in a 10 ft/s wind with light turbulence. The
report gives the hull's peak altitude change after the release both ways (target: the
FCS's at most a quarter of the fixed controls'), and the pickup's cable tensions
(target: the peak total under 1.5 times the payload weight), lift-off time and hook
offset.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hla_mj.core import units
from hla_mj.paper.formatting import _mark, _num

__all__ = ["stage_payload_ops", "markdown_payload_ops"]

_CABLES = ("fore_left", "fore_right", "aft_left", "aft_right")


def _example(name: str) -> Path:
    """The shipped example experiment ``name`` (installed with the package)."""
    from hla_mj.experiments.examples import example_path
    return example_path(name, "experiment")


def _table(name: str, duration: float, vpath) -> dict:
    from hla_mj.experiments.experiment import _read_toml
    t = _read_toml(_example(name))
    t["experiment"]["duration_s"] = duration
    t["plots"] = []
    if vpath is not None:
        t.setdefault("vehicle", {})["file"] = str(Path(vpath).resolve())
    return t


def stage_payload_ops(out: str, vpath, st: dict) -> dict:
    """Run the release (FCS and fixed controls) and the pickup; figure ``payload_ops.png``."""
    from hla_mj.core.plotting import pyplot, save_figure
    from hla_mj.experiments.runner import run_experiment
    quick = st.get("quick", False)
    runs = {}
    for name, dur in (("payload_release", 12.0 if quick else 30.0),
                      ("payload_release_open_loop", 12.0 if quick else 30.0),
                      ("payload_pickup", 25.0 if quick else 90.0)):
        res = run_experiment(_table(name, dur, vpath), progress=False)
        runs[name] = res
    out_d = {}
    peaks = {}
    for name in ("payload_release", "payload_release_open_loop"):
        r = runs[name].recording
        h = r["h_ft"]
        peaks[name] = float(np.max(np.abs(h - h[0])))
        out_d[name] = {"completed": runs[name].completed, "duration_s": float(r["t_s"][-1]),
                       "peak_altitude_change_ft": peaks[name], "events": runs[name].summary["events"]}
    ratio = peaks["payload_release"] / peaks["payload_release_open_loop"] \
        if peaks["payload_release_open_loop"] > 0 else None
    out_d["release_ratio"] = {"fcs_to_fixed_controls": ratio,
                              "within": None if ratio is None else bool(ratio <= 0.25),
                              "rule": "FCS peak altitude change at most a quarter of the fixed controls'"}
    rp = runs["payload_pickup"].recording
    T = sum(rp[f"cable_{c}_tension_lb"] for c in _CABLES)
    W = runs["payload_pickup"].point.extras.get("payload_ground_force_lb")
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle(vpath)
    w_lb = v.payload.mass * v.g / units.LBF
    ev = runs["payload_pickup"].summary["events"]
    lift = next((e["t_s"] for e in ev if e["event"] == "liftoff"), None)
    out_d["payload_pickup"] = {
        "completed": runs["payload_pickup"].completed, "duration_s": float(rp["t_s"][-1]),
        "peak_total_tension_lb": float(np.max(T)), "payload_weight_lb": w_lb,
        "peak_tension_to_weight": float(np.max(T) / w_lb), "within": bool(np.max(T) < 1.5 * w_lb),
        "rule": "peak total cable tension under 1.5 times the payload weight",
        "liftoff_t_s": lift, "max_hook_offset_ft": float(np.max(rp["hook_offset_ft"])),
        "final_payload_height_ft": float(rp["payload_h_ft"][-1]), "ground_force_at_trim_lb": W,
        "events": ev}

    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, lab, ls in (("payload_release", "FCS (position hold, hook-load feed-forward)", "-"),
                          ("payload_release_open_loop", "controls fixed", "--")):
        r = runs[name].recording
        ax[0].plot(r["t_s"], r["h_ft"] - r["h_ft"][0], ls, label=lab)
    ax[0].set_xlabel("time, s")
    ax[0].set_ylabel("hull c.g. altitude change, ft")
    ax[0].set_title("Release of the 40,000 lb container at t = 5 s")
    ax[0].legend(fontsize=8)
    for c in _CABLES:
        ax[1].plot(rp["t_s"], rp[f"cable_{c}_tension_lb"] / 1000.0, label=c.replace("_", " "))
    ax[1].plot(rp["t_s"], T / 1000.0, "k", label="total")
    ax[1].axhline(w_lb / 1000.0, color="0.5", lw=0.8, ls=":")
    if lift is not None:
        ax[1].axvline(lift, color="0.5", lw=0.8, ls="--")
    ax[1].set_xlabel("time, s")
    ax[1].set_ylabel("cable tension, 1000 lb")
    ax[1].set_title("Pickup: cables come taut, lift-off (dashed)")
    ax[1].legend(fontsize=8)
    save_figure(plt, fig, Path(out) / "payload_ops.png")
    out_d["figure"] = "payload_ops.png"
    return out_d


def markdown_payload_ops(r: dict, a) -> None:
    """The report's section (beyond the paper)."""
    p = r.get("payload_ops")
    if not p:
        return
    a("## Beyond the paper: payload operations")
    a("")
    a("Not in the paper (which builds its flight control system for payload pickup and drop but "
      "simulates neither): the container released by the slung ship hovering with it 200 ft up, and "
      "picked up from the ground in a 10 ft/s wind with light turbulence "
      "(`examples/experiments/payload_release*.toml`, `payload_pickup.toml`).")
    a("")
    rel, ol, rr = p["payload_release"], p["payload_release_open_loop"], p["release_ratio"]
    pk = p["payload_pickup"]
    a("| quantity | value | target | within |")
    a("|---|---|---|---|")
    a(f"| hull peak altitude change after the release, FCS, ft | {_num(rel['peak_altitude_change_ft'])} | | |")
    a(f"| the same, controls fixed, ft ({_num(ol['duration_s'], '.0f')} s) | "
      f"{_num(ol['peak_altitude_change_ft'])} | | |")
    a(f"| ratio FCS / fixed | {_num(rr['fcs_to_fixed_controls'], '.3g')} | <= 0.25 | {_mark(rr['within'])} |")
    a(f"| pickup: peak total cable tension / payload weight | {_num(pk['peak_tension_to_weight'], '.3g')} | "
      f"< 1.5 | {_mark(pk['within'])} |")
    a(f"| pickup: lift-off time, s | {_num(pk['liftoff_t_s'], '.4g')} | | |")
    a(f"| pickup: largest hook offset, ft | {_num(pk['max_hook_offset_ft'], '.3g')} | | |")
    a(f"| pickup: container height at the end, ft | {_num(pk['final_payload_height_ft'], '.4g')} | | |")
    a("")
    a(f"![payload operations]({p['figure']})")
    a("")
