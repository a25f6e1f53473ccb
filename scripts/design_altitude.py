"""Design the flight control system's altitude hold (``altitude_hold``) over the schedule.

    python scripts/design_altitude.py                 # design, print, write models/bqr/controller.toml
    python scripts/design_altitude.py --check         # only print the file's altitude hold per breakpoint

The altitude hold (:mod:`hla_mj.control.fcs`) feeds the altitude error ``e_h = h_ref - h``
into two loops that ``scripts/design_gains.py`` designed and leaves them otherwise as
they are: a climb-rate command ``Kh_heave e_h`` on the heave loop's ``w`` reference (the
path that works in hover) and a pitch-attitude offset ``Kh_pitch e_h`` on the pitch
loop's reference (the path that works in forward flight, kinematic gain ``u Kh_pitch``).

Method (per schedule breakpoint, one gain pair for the three loadings, as the rest of the
schedule):

1. Trim the unloaded, loaded and slung vehicle at the breakpoint and linearize the plant
   with the controller's sensors (:func:`hla_mj.analysis.closed_loop.linear_plant`).
2. Over a grid of ``Kh_heave`` (0 to the hover position-hold gain's order, 1/s) and
   ``Kh_pitch`` (0 to 0.008 rad/m), close every loop with the altitude hold
   (:func:`hla_mj.analysis.closed_loop.closed_loop_matrix`, the same algebra the
   ``control.interconnect`` closed loop is tested against) and compute the altitude
   reference's closed-loop response ``h / h_ref``.
3. Keep the pairs for which, in all three loadings, every root has Re <= -SIGMA_MIN
   (the altitude mode no slower than a 200 s time constant), the response's peak is
   at most PEAK_MAX (1.3, design_gains.py's T3 resonance bound) and every loop, broken
   at its output with the others closed (:func:`hla_mj.analysis.loops.loop_transfer`,
   python-control's ``stability_margins``), keeps 6 dB and 45 deg of margin (a loop
   that misses them with the hold off, the named exceptions of envelope_check.py, may
   not get worse by more than 0.5 dB / 2 deg); of those take the one with the highest
   smallest -3 dB bandwidth, up to BANDWIDTH_CAP (a faster altitude loop would crowd the
   heave loop, 0.1-0.3 rad/s); ties (within 2 %) go to the smaller gains.
4. The whole envelope (every 10 ft/s, between the breakpoints too) is checked by
   ``scripts/envelope_check.py --altitude-hold``.

The altitude term's limits: the climb rate the heave loop's position-velocity limit
(5 ft/s); the pitch offset ALT_ATTITUDE_LIMIT_DEG (2 deg: 3.5 ft/s of climb at 100 ft/s).
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

from hla_mj import units
from hla_mj.analysis.closed_loop import closed_loop_matrix, closed_loop_system
from hla_mj.analysis.loops import GM_MIN_DB, OMEGA_RAD_S, PM_MIN_DEG, _margin_of, loop_transfer
from hla_mj.analysis.trim import trim
from hla_mj.control.controller_file import CHANNELS, MEASUREMENTS, REFERENCES, default_controller_path, load_controller
from hla_mj.control.fcs import FlightControlSystem
from hla_mj.simulation.airship import Airship

FT, DEG = units.FT, units.DEG
CONFIGS = ("unloaded", "loaded", "slung")
KH_HEAVE = (0.0, 0.0025, 0.005, 0.01, 0.02, 0.04, 0.06, 0.08, 0.12, 0.16, 0.24)          # 1/s
KH_PITCH = (0.0, 0.00025, 0.0005, 0.001, 0.002, 0.004, 0.008, 0.012)     # rad/m
SIGMA_MIN = 0.005          # 1/s
PEAK_MAX = 1.3
BANDWIDTH_CAP = 0.15       # rad/s
ALT_ATTITUDE_LIMIT_DEG = 2.0
_W = np.logspace(-3.5, 0.5, 240)


def altitude_response(pl, s, en) -> tuple[float, float, float]:
    """(max Re of the closed loop 1/s, -3 dB bandwidth rad/s of h/h_ref, its peak)."""
    A, _, Br, Cm = closed_loop_matrix(pl, s, en, False, full=True, altitude_hold=True)
    lam = np.linalg.eigvals(A)
    b = Br[:, REFERENCES.index("h")]
    c = Cm[MEASUREMENTS.index("h")]
    n = A.shape[0]
    mag = np.array([abs(c @ np.linalg.solve(1j * w * np.eye(n) - A, b)) for w in _W])
    k = np.flatnonzero(mag < 1 / math.sqrt(2))
    return float(lam.real.max()), (float(_W[k[0]]) if k.size else math.inf), float(mag.max())


def plants_at(V_ft_s: float, params):
    """(config, ClosedLoop, fcs) of the three loadings at a speed (the closed loop's plant is reused)."""
    out = []
    for cfg in CONFIGS:
        ship = Airship(config=cfg)
        op = trim(ship, speed=V_ft_s * FT)
        fcs = FlightControlSystem(params.with_changes(altitude_hold=True), ship=ship)
        out.append((cfg, closed_loop_system(op, ship, fcs), fcs))
    return out


def _with_gains(fcs, kh2: float, kh4: float) -> FlightControlSystem:
    p = fcs.params
    kh = np.zeros((len(p.airspeed), 6))
    kh[:, 2], kh[:, 4] = kh2, kh4
    return FlightControlSystem(p.with_changes(kh=kh))


def margin_misses(cl, fcs) -> dict:
    """{loop: (gain margin dB (the smaller of both directions), phase margin deg)} of the loops
    under GM_MIN_DB / PM_MIN_DEG."""
    out = {}
    for ch in CHANNELS:
        m = _margin_of(ch, loop_transfer(cl, fcs, ch), OMEGA_RAD_S)
        gm = min(m.gain_margin_db, -m.gain_reduction_margin_db)
        if gm < GM_MIN_DB or m.phase_margin_deg < PM_MIN_DEG:
            out[ch] = (gm, m.phase_margin_deg)
    return out


def margins_ok(P, kh2: float, kh4: float, base: list) -> bool:
    for (_, cl, fcs), b in zip(P, base):
        for ch, (gm, pm) in margin_misses(cl, _with_gains(fcs, kh2, kh4)).items():
            if ch not in b or gm < b[ch][0] - 0.5 or pm < b[ch][1] - 2.0:
                return False
    return True


def evaluate(P, kh2: float, kh4: float) -> list[tuple[float, float, float]]:
    rows = []
    for _, cl, fcs in P:
        pl = cl.plant
        s = dict(fcs.params.at(pl.airspeed))
        s["kh"] = np.array([0.0, 0.0, kh2, 0.0, kh4, 0.0])
        rows.append(altitude_response(pl, s, fcs._en))
    return rows


def design_point(P) -> dict:
    cands = []
    for kh2 in KH_HEAVE:
        for kh4 in KH_PITCH:
            r = evaluate(P, kh2, kh4)
            if any(mr > -SIGMA_MIN or pk > PEAK_MAX for mr, _, pk in r):
                continue
            bw = min(min(b for _, b, _ in r), BANDWIDTH_CAP)
            cands.append({"kh2": kh2, "kh4": kh4, "bw": bw, "size": kh2 + 30.0 * kh4, "rows": r})
    # the highest bandwidth first; within 2 % of it, the smaller gains (30 m/s ~ 100 ft/s)
    cands.sort(key=lambda c: (-round(math.log(c["bw"]) / math.log(1.02)), c["size"]))
    base = [margin_misses(cl, _with_gains(fcs, 0.0, 0.0)) for _, cl, fcs in P]
    for c in cands:
        if margins_ok(P, c["kh2"], c["kh4"], base):
            return c
    raise RuntimeError("no altitude gain pair meets the targets")


def _vec(x) -> str:
    return "[" + ", ".join(f"{v:.7g}" for v in x) + "]"


def write(path: Path, kh2: np.ndarray, kh4: np.ndarray, note: str) -> None:
    """Insert (or replace) the altitude keys in the heave and pitch loops of a controller file."""
    text = path.read_text()
    text = re.sub(r"^# altitude hold: .*\n|^altitude_(gain_ft_s_per_ft|gain_deg_per_ft|attitude_limit_deg) = .*\n",
                  "", text, flags=re.M)
    lim = [ALT_ATTITUDE_LIMIT_DEG] * len(kh4)

    def after(text, table, key, lines):
        i = text.index(f"[loops.{table}]")
        j = text.index(f"\n{key} = ", i)
        j = text.index("\n", j + 1) + 1
        return text[:j] + "".join(f"{x}\n" for x in lines) + text[j:]
    c = f"# altitude hold: {note}"
    text = after(text, "heave", "position_velocity_limit_ft_s", [c, f"altitude_gain_ft_s_per_ft = {_vec(kh2)}"])
    text = after(text, "pitch", "integral_gain_deg_per_deg_s",
                 [c, f"altitude_gain_deg_per_ft = {_vec(kh4 * FT / DEG)}",
                  f"altitude_attitude_limit_deg = {_vec(lim)}"])
    path.write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", type=Path, default=None, help="controller file (default the example's)")
    ap.add_argument("--check", action="store_true", help="only evaluate the file's altitude gains")
    ap.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    args = ap.parse_args(argv)
    path = args.controller or default_controller_path()
    params = load_controller(path)
    speeds = params.airspeed / FT
    kh2, kh4, table = np.zeros(len(speeds)), np.zeros(len(speeds)), []
    for i, V in enumerate(speeds):
        P = plants_at(float(V), params)
        if args.check:
            k2, k4 = float(params.kh[i, 2]), float(params.kh[i, 4])
            r = evaluate(P, k2, k4)
        else:
            b = design_point(P)
            k2, k4, r = b["kh2"], b["kh4"], b["rows"]
        kh2[i], kh4[i] = k2, k4
        row = {"speed_ft_s": float(V), "kh_heave_1_s": k2, "kh_pitch_deg_per_ft": k4 * FT / DEG,
               **{f"{cfg}_{k}": v for cfg, x in zip(CONFIGS, r)
                  for k, v in zip(("max_real_1_s", "bandwidth_rad_s", "peak"), x)}}
        table.append(row)
        print(f"{V:5.0f} ft/s  Kh_heave {k2:.4f} 1/s  Kh_pitch {k4 * FT / DEG:.4f} deg/ft  "
              + "  ".join(f"{cfg}: Re {x[0]:+.4f} bw {x[1]:.3f} peak {x[2]:.2f}" for cfg, x in zip(CONFIGS, r)),
              flush=True)
    if args.json:
        args.json.write_text(json.dumps(table, indent=2))
    if not args.check:
        write(path, kh2, kh4, "scripts/design_altitude.py (grid search on the coupled closed loops of the "
              f"three loadings: every root Re <= -{SIGMA_MIN:g} 1/s, h/h_ref peak <= {PEAK_MAX:g}, the "
              f"highest -3 dB bandwidth up to {BANDWIDTH_CAP:g} rad/s)")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
