"""Calibrate the parameters the paper does not give against its published results.

The paper gives Table 1 and its results (Fig. 4 and 5 headline numbers,
Table 2); it does not give the c.g. height, the LPU positions, the tail's
efficiency, the hull's separation station, the drag areas, the rotor
solidity or the mixer's crossfeed ratio. This script adjusts those, each
within the physically plausible range stated beside it (and in the vehicle
file), to bring the model's results to the paper's, by bounded least
squares on residuals scaled by each target's tolerance:

* Table 2 line a (unloaded, 44 ft/s, controls fixed): 1/T within 20 %,
  omega within 20 %, zeta within 0.05 or 25 % (``--goal 0.1``: omega and 1/T
  scored within 10 %, issue 26's goal);
* Table 2 line b (loaded, rigid payload), same rule;
* Fig. 4: maximum speed at 6100 hp (within 10 ft/s; limited by the power, not by
  a control reaching its limit first), maximum-range and maximum-endurance speeds
  (within 15 ft/s), unloaded and loaded;
* Fig. 5: crosswind capability at the 12-deg lateral-cyclic limit,
  unloaded 8 ft/s (within 2) and loaded 18 ft/s (within 4);
* reported beside them, not fitted: Fig. 6's roll damping ratio of about
  0.53 at 140 ft/s (see :func:`evaluate`).

One parameter set serves every result. Run::

    python scripts/calibrate.py            # evaluate the vehicle file as it is
    python scripts/calibrate.py --fit      # fit, print the new values

It prints every target beside the model's value. ``--fit`` does not edit
the vehicle file: copy the printed values into models/bqr/vehicle.toml
(each is marked "calibrated" there with its range).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

import hla_mj
from hla_mj import load_vehicle, units
from hla_mj.analysis.linearize import continuous_jacobians
from hla_mj.paper.published import published
from hla_mj.analysis.performance import crosswind_curve, power_curve
from hla_mj.paper.calibration import CALIBRATED_PARAMETERS, calibrated_values
from hla_mj.analysis.trim import trim

FT = units.FT

#: (table, key, low, high, why the range is plausible): this script's part of the
#: package's one list, :data:`hla_mj.paper.reproduce.CALIBRATED_PARAMETERS`.
PARAMETERS = [tuple(p[:5]) for p in CALIBRATED_PARAMETERS if p[5] == "scripts/calibrate.py"]


def _get(v, table, key):
    return float(calibrated_values(v)[f"{table}.{key}"])


def overrides(x) -> dict:
    ov: dict = {}
    for (table, key, *_), val in zip(PARAMETERS, x):
        val = float(val)
        if key == "x_abs_ft":
            ov.setdefault(table, {})["x_ft"] = [val, val, -val, -val]
        elif key == "y_abs_ft":
            ov.setdefault(table, {})["y_ft"] = [val, -val, -val, val]
        elif key == "z_all_ft":
            ov.setdefault(table, {})["z_ft"] = [val] * 4
        else:
            ov.setdefault(table, {})[key] = val
    return ov


def vehicle_modes(v, config: str, speed_ft_s: float = 44.0) -> dict:
    """The vehicle's roots at a trim, matched to the paper's five modes.

    Calibration-time matching by the dominant body-axis motion of each
    eigenvector (complex: roll if phi/v dominate, else pitch; real: heave w,
    surge u, the remaining two sway-yaw, 1 = the smaller 1/T).
    """
    ship = hla_mj.Airship(v, config)
    try:
        ship.payload_aero = False
        op = trim(ship, speed=speed_ft_s * FT)
        op.apply(ship)
        A, _ = continuous_jacobians(ship.model, ship.data)
        nv, h = ship.model.nv, ship.hull_dof
        R = ship.data.xmat[ship.hull_id].reshape(3, 3).copy()
        v0 = R.T @ ship.data.qvel[h:h + 3]
    finally:
        ship.close()
    ev, V = np.linalg.eig(A)
    U = max(np.linalg.norm(v0), 1e-6)
    reals, cplx = [], []
    for k, lam in enumerate(ev):
        if abs(lam) < 1e-4 or lam.imag < -1e-9:
            continue
        x = V[:, k]
        dphi = x[h + 3:h + 6]
        dvb = R.T @ x[nv + h:nv + h + 3] - np.cross(dphi, v0)
        c = np.abs(np.array([dvb[0] / U, dvb[1] / U, dvb[2] / U, dphi[0], dphi[1], dphi[2]]))
        c /= c.max()
        (cplx if abs(lam.imag) > 1e-9 else reals).append((lam, c))
    out: dict = {}
    for lam, c in cplx:
        key = "roll" if c[3] + c[1] > c[4] + c[0] + c[2] else "pitch"
        out[key] = (float(-lam.real / abs(lam)), float(abs(lam)))
    rest = []
    for lam, c in sorted(reals, key=lambda t: -t[1][2]):
        if "heave" not in out and c[2] >= max(c[0], c[1], c[3], c[5]):
            out["heave"] = float(-lam.real)
        else:
            rest.append((lam, c))
    rest2 = []
    for lam, c in sorted(rest, key=lambda t: -t[1][0]):
        if "surge" not in out and c[0] >= max(c[1], c[3], c[5]):
            out["surge"] = float(-lam.real)
        else:
            rest2.append(float(-lam.real))
    rest2.sort()
    if len(rest2) >= 2:
        out["sway_yaw_1"], out["sway_yaw_2"] = rest2[0], rest2[-1]
    return out


def _targets():
    pv = published()
    t2 = {}
    for line, cfg in (("a_unloaded", "unloaded"), ("b_loaded_rigid", "loaded")):
        p = pv["table2"][line]
        t2[cfg] = {"surge": p["surge_inv_T"], "heave": p["heave_inv_T"], "pitch": tuple(p["pitch"]),
                   "sway_yaw_1": p["sway_yaw_1_inv_T"], "sway_yaw_2": p["sway_yaw_2_inv_T"],
                   "roll": tuple(p["roll"])}
    return t2, pv["performance"]


#: The band the omega and 1/T residuals are scaled by: Table 2's tolerance, 20 %, or
#: issue 26's goal, 10 % (``--goal 0.1``); a damping ratio keeps its 0.05 or 25 %.
FREQ_BAND = [0.20]


def evaluate(v, performance: bool = True, crosswind: bool = True) -> tuple[np.ndarray, list]:
    """Residuals (scaled so that 1 = at the tolerance) and a printable table."""
    band = FREQ_BAND[0]
    t2, perf = _targets()
    res, rows = [], []
    for cfg, tgt in t2.items():
        try:
            m = vehicle_modes(v, cfg)
        except Exception as e:  # a trim failure is a large residual
            m = {}
            rows.append((f"{cfg} modes", "trim failed", str(e)[:60], False))
        for k, p in tgt.items():
            if k not in m:
                n = 2 if isinstance(p, tuple) else 1
                res += [4.0] * n
                rows.append((f"Table 2 {cfg} {k}", p, "missing", False))
                continue
            if isinstance(p, tuple):
                z, w = m[k]
                rz = (z - p[0]) / max(0.05, 0.25 * abs(p[0]))
                rw = math.log(w / p[1]) / math.log(1.0 + band)
                res += [rz, rw]
                rows.append((f"Table 2 {cfg} {k} [zeta, omega]", list(p), [round(z, 3), round(w, 3)],
                             abs(rz) <= 1 and abs(rw) <= 1))
            else:
                r = (m[k] - p) / (band * abs(p))
                res.append(r)
                rows.append((f"Table 2 {cfg} {k} 1/T", p, round(m[k], 4), abs(r) <= 1 and m[k] * p > 0))
    # Fig. 6: the roll damping ratio "reaching 0.53 at 140 ft/s" (unloaded, alpha = 0),
    # with the Table 2 rule for zeta. Reported, not fitted: no parameter sets it; the
    # tail's kinematics do ([tail] kinematics in the vehicle file). The rotors'
    # differential-thrust roll damping grows 1.4 times from 44 to 140 ft/s (their
    # Z_w with advance ratio, momentum theory), a tail with panel kinematics 3.2
    # times (with V): the paper's 0.371 -> 0.53 (1.43 times) leaves its tail no roll
    # damping, the "station" form (0.369 -> 0.555; "panel" 0.441 -> 0.823, where a
    # fit ends at 0.678 with seven parameters on their bounds).
    try:
        z140 = vehicle_modes(v, "unloaded", 140.0)["roll"][0]
    except Exception:  # a trim failure or a missing roll pair
        z140 = float("nan")
    ok = math.isfinite(z140) and abs(z140 - 0.53) <= max(0.05, 0.25 * 0.53)
    rows.append(("Fig. 6 roll zeta at 140 ft/s (reported, not fitted)", 0.53, round(z140, 3), ok))
    if performance:
        for cfg in ("unloaded", "loaded"):
            pc = power_curve(v, cfg, range(0, 181, 15), show_progress=False)
            for name, val, tgt, tol in (
                    ("max speed", pc.max_speed, perf[f"max_speed_{cfg}_ft_s"], 10.0),
                    ("max range speed", pc.max_range_speed, perf[f"max_range_speed_{cfg}_ft_s"], 15.0),
                    ("max endurance speed", pc.max_endurance_speed,
                     perf[f"max_endurance_speed_{cfg}_ft_s"], 15.0)):
                val_ft = val / FT if math.isfinite(val) else 250.0
                r = (val_ft - tgt) / tol
                res.append(r)
                rows.append((f"Fig. 4 {cfg} {name}, ft/s", tgt, round(val_ft, 1), abs(r) <= 1))
            rows.append((f"Fig. 4 {cfg} hover power, hp", "> 0", round(pc.power[0] / units.HP), pc.power[0] > 0))
            # Fig. 4's maximum speed is where the power required meets the 6100 hp available:
            # a trim that runs out of control first (the longitudinal cyclic, through the
            # mixer's crossfeed) before that speed is scored by the gap, so the fit cannot
            # buy the speed target with a control-limited vehicle.
            pw, cl = pc.power_limited_speed / FT, pc.control_limit_speed / FT
            gap = max(0.0, (pw if math.isfinite(pw) else 250.0) - cl) if math.isfinite(cl) else 0.0
            res.append(gap / 10.0)
            rows.append((f"Fig. 4 {cfg} max speed limited by power (gap to the control limit, ft/s)", 0.0,
                         round(gap, 1), gap == 0.0))
    if crosswind:
        for cfg, tol in (("unloaded", 2.0), ("loaded", 4.0)):
            cc = crosswind_curve(v, cfg, range(0, 41, 5), show_progress=False)
            mc = cc.max_crosswind / FT if math.isfinite(cc.max_crosswind) else 60.0
            tgt = perf[f"max_crosswind_hover_{cfg}_ft_s"]
            r = (mc - tgt) / tol
            res.append(r)
            rows.append((f"Fig. 5 {cfg} crosswind capability, ft/s", tgt, round(mc, 1), abs(r) <= 1))
    return np.array(res), rows


def print_rows(rows) -> None:
    w = max(len(r[0]) for r in rows)
    print(f"{'target':<{w}}  {'paper':>16}  {'model':>18}  within")
    for name, paper, model, ok in rows:
        print(f"{name:<{w}}  {str(paper):>16}  {str(model):>18}  {'yes' if ok else 'NO'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fit", action="store_true", help="run the least-squares fit")
    ap.add_argument("--max-iterations", type=int, default=8,
                    help="least-squares iterations (each costs one evaluation per parameter)")
    ap.add_argument("--only", default=None,
                    help="comma-separated parameter names to fit (default: all)")
    ap.add_argument("--goal", type=float, default=0.20,
                    help="the band omega and 1/T are scored in: 0.20 = Table 2's tolerance, 0.10 = "
                         "issue 26's goal")
    args = ap.parse_args()
    FREQ_BAND[0] = args.goal
    base = load_vehicle()
    x0 = np.array([_get(base, t, k) for t, k, *_ in PARAMETERS])
    print("parameters (vehicle file):")
    for (t, k, lo, hi, why), val in zip(PARAMETERS, x0):
        print(f"  {t}.{k} = {val:.4g}   range [{lo:g}, {hi:g}]: {why}")
    if args.fit:
        from scipy.optimize import least_squares
        lo = np.array([p[2] for p in PARAMETERS])
        hi = np.array([p[3] for p in PARAMETERS])
        names = [p[1] for p in PARAMETERS]
        free = np.array([args.only is None or n in args.only.split(",") for n in names])
        t0 = time.time()
        count = [0]
        n_res = [evaluate(base)[0].size]       # the residual count, for a failed evaluation

        def full(xf):
            x = x0.copy()
            x[free] = xf
            return x

        def fun(xf):
            count[0] += 1
            try:
                r, _ = evaluate(base.with_overrides(overrides(full(xf))))
                n_res[0] = r.size
            except Exception as e:
                print("  evaluation failed:", e, file=sys.stderr)
                r = np.full(n_res[0], 5.0)
            print(f"  eval {count[0]:4d}  cost {0.5 * float(r @ r):9.3f}  "
                  + " ".join(f"{v:.4g}" for v in full(xf)), flush=True)
            return r

        sol = least_squares(fun, np.clip(x0, lo, hi)[free], bounds=(lo[free], hi[free]),
                            diff_step=0.03, x_scale=(hi - lo)[free], max_nfev=args.max_iterations)
        print(f"fit: cost {sol.cost:.3g} after {count[0]} evaluations, {time.time() - t0:.0f} s")
        print(json.dumps(overrides(full(sol.x)), indent=1))
        v = base.with_overrides(overrides(full(sol.x)))
    else:
        v = base
    _, rows = evaluate(v)
    print_rows(rows)


if __name__ == "__main__":
    main()
