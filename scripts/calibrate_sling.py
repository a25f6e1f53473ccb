"""Calibrate the sling and payload parameters against Table 2 lines d and e.

The paper gives the payload (a 20-ton rectangular cargo container hung 3 deg
nose-down by an inverted-vee sling fore and aft) and the roots of the
payload on its sling under a hull held in steady flight (line d) and of the
payload modes of the free vehicle with the slung payload (line e), 44 ft/s;
it does not give the sling's geometry, cable stiffness or damping. This
script adjusts those, each within the physically plausible range stated in
:data:`PARAMETERS` (and beside the value in the vehicle file), by bounded
least squares on the same residuals as ``scripts/calibrate.py``: omega
within 20 % (log-scaled), zeta within 0.05 or 25 %; 1 = at the tolerance;
and the coupled pitch oscillation's payload-to-hull pitch ratio
``|theta_p : theta_h|`` (the paper's 0.93), scored like an omega. That
ratio and the yaw vibration pull the hull apexes opposite ways (apexes
outboard of the payload corners stiffen the yaw vibration but make the
payload over-pitch with the hull), so the fit balances them.

Fixed, not fitted: the payload attach points at the container's four top
corners (ISO 668 20-ft box, +-10 ft, +-4 ft, 4.25 ft above the c.g.), the
hull apexes on the keel (z = 51.5 ft, the hull's radius at mid-length),
and the payload aerodynamic coefficients (cargo-container data). The
damping is fitted through ``c / k``: every cable has the same k and c, so
the damping of the cable-held modes is stiffness-proportional and their
zeta / omega = c / (2 k); the paper's line d gives 0.020 s for the heave,
roll and pitch vibrations alike.

The evaluation is :func:`sling_residuals`, callable from
``scripts/calibrate.py``::

    from calibrate_sling import sling_residuals
    r, rows = sling_residuals(vehicle)      # rows: (target, paper, model, within)

Run::

    python scripts/calibrate_sling.py          # evaluate the vehicle file as it is
    python scripts/calibrate_sling.py --fit    # fit; prints the values (does not edit the file)
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hla_mj import load_vehicle  # noqa: E402
from hla_mj.paper.published import published  # noqa: E402
from hla_mj.paper.calibration import CALIBRATED_PARAMETERS, calibrated_values  # noqa: E402

#: (name, low, high, why the range is plausible)
PARAMETERS = [tuple(p[1:5]) for p in CALIBRATED_PARAMETERS if p[5] == "scripts/calibrate_sling.py"]

KEEL_Z_FT = 51.5
LINES = {"d": ("d_slung_load_only", "payload-only"), "e": ("e_coupled_payload_modes", "slung")}
_KEY_TO_MODE = {"lateral_pendulum": "lateral pendulum", "longitudinal_pendulum": "longitudinal pendulum",
                "yaw_vibration": "yaw vibration", "heave_vibration": "heave vibration",
                "roll_vibration": "roll vibration", "pitch_vibration": "pitch vibration"}


def current_parameters(v) -> np.ndarray:
    """The vehicle's values of :data:`PARAMETERS` (paper units)."""
    vals = calibrated_values(v)
    return np.array([vals[f"payload.sling.{key}"] for key, *_ in PARAMETERS])


def overrides(x) -> dict:
    """Vehicle-file overrides (``Vehicle.with_overrides``) for parameter values ``x``."""
    xh, drop, k, ck = (float(a) for a in x)
    return {"payload.sling": {"hull_points_x_ft": [xh, xh, -xh, -xh],
                              "hull_points_z_ft": [KEEL_Z_FT] * 4,
                              "stiffness_lb_ft": k, "damping_lb_s_ft": ck * k},
            "payload": {"cg_z_ft": KEEL_Z_FT + drop}}


#: The band an omega residual is scaled by: Table 2's tolerance, 20 %, or issue 26's
#: goal, 10 % (``--goal 0.1``); "within" stays Table 2's 20 %.
FREQ_BAND = [0.20]


def _cell(q: str, paper: float, model: float | None) -> tuple[float, bool]:
    if model is None or not math.isfinite(model):
        return 4.0, False
    if q == "zeta":
        r = (model - paper) / max(0.05, 0.25 * abs(paper))
        return r, abs(r) <= 1.0 and np.sign(model) == np.sign(paper)
    band = 0.20 if q == "ratio" else FREQ_BAND[0]
    r = math.log(model / paper) / math.log(1.0 + band)
    return r, abs(math.log(model / paper)) <= math.log(1.2)


def sling_residuals(vehicle, lines: str = "de", analyses: dict | None = None) -> tuple[np.ndarray, list]:
    """Residuals of Table 2 lines d and e (scaled: 1 = at the tolerance) and printable rows.

    Parameters
    ----------
    vehicle : Vehicle
    lines : str
        Any of ``"de"``.
    analyses : dict, optional
        config -> :class:`hla_mj.analysis.modes.ModalAnalysis` already computed.

    Returns
    -------
    residuals : ndarray (n,)
        zeta: ``(model - paper) / max(0.05, 0.25 |paper|)``; omega:
        ``log(model / paper) / log(1.2)``. A missing mode gives 4. With
        line e, one more: the coupled pitch oscillation's ``|theta_p :
        theta_h|`` against the paper's 0.93, scored like an omega.
    rows : list of tuple
        ``(target, paper, model, within)``; ``within`` also needs the
        paper's stability sign. Two unscored rows follow: the coupled heave
        vibration's ``|w_h : w_p|`` against the paper's 0.179 and against
        the model's own mass ratio (:func:`hla_mj.analysis.sling.heave_mass_ratio`).
    """
    from hla_mj.analysis.modes import analyze
    from hla_mj.analysis.sling import heave_mass_ratio
    pub = published()
    V = float(pub["flight_condition"]["reference_speed_ft_s"])
    an = dict(analyses or {})
    res, rows = [], []
    for L in lines:
        table, config = LINES[L]
        if config not in an:
            try:
                an[config] = analyze(config, V, vehicle=vehicle, check_limits=False, shares=False)
            except Exception as e:  # a failed trim is a large residual
                an[config] = None
                rows.append((f"Table 2 {L} trim", "-", f"failed: {str(e)[:50]}", False))
        ms = an[config].modes if an[config] is not None else None
        for key, (pz, pw) in pub["table2"][table].items():
            m = ms.get(_KEY_TO_MODE[key]) if ms is not None else None
            z = m.zeta if m is not None and m.oscillatory else None
            w = m.omega if m is not None and m.oscillatory else None
            rz, okz = _cell("zeta", pz, z)
            rw, okw = _cell("omega", pw, w)
            res += [rz, rw]
            rows.append((f"Table 2 {L} {_KEY_TO_MODE[key]} zeta", pz, None if z is None else round(z, 4), okz))
            rows.append((f"Table 2 {L} {_KEY_TO_MODE[key]} omega, rad/s", pw,
                         None if w is None else round(w, 3), okw))
        if L == "e":
            # The coupled pitch oscillation's payload-to-hull pitch ratio (the paper's 0.93,
            # Sec. "Effect of payload"): set by the sling's fore-aft linkage (parallel links
            # give 1; apexes outboard of the payload points > 1), scored like an omega (20 %).
            pm = ms.get("pitch") if ms is not None else None
            ratio = None if pm is None else pm.modal_ratios.get("alpha_h_theta_h_theta_p")
            tp = None if ratio is None or ratio[2] is None else float(ratio[2])
            pp = float(pub["modal_ratios"]["coupled_pitch_alpha_h_theta_h_theta_p"][2])
            rr, okr = _cell("ratio", pp, tp)
            res.append(rr)
            rows.append(("coupled pitch |theta_p : theta_h| (within 20 %)", pp,
                         None if tp is None else round(tp, 4), okr))
        if L == "e" and ms is not None:
            hv = ms.get("heave vibration")
            ratio = None if hv is None else hv.modal_ratios.get("w_h_to_w_p")
            mr = heave_mass_ratio(vehicle)["ratio"]
            rows.append(("coupled heave vibration |w_h:w_p| (paper's ratio)",
                         pub["modal_ratios"]["coupled_heave_vibration_w_h_to_w_p"], ratio, None))
            rows.append(("  ... against the model's m_p / (m_v + m33)", round(mr, 4), ratio, None))
    return np.array(res, dtype=float), rows


def hinge(r: np.ndarray, knee: float = 0.85, slope: float = 6.0) -> np.ndarray:
    """Residuals steepened beyond ``knee`` (the fit keeps every target inside its tolerance
    before it centres any: plain least squares would trade one cell out for several closer)."""
    a = np.abs(r)
    return np.where(a <= knee, r, np.sign(r) * (knee + slope * (a - knee)))


def closed_form_rows(vehicle) -> list:
    """The closed forms of :mod:`hla_mj.analysis.sling` beside the paper's line d (rows as above)."""
    from hla_mj.analysis.sling import closed_forms
    cf = closed_forms(vehicle)
    d = published()["table2"]["d_slung_load_only"]
    rows = [("static tension, lb (each cable)", "-", [round(t) for t in cf["static_tension_lb"]], None),
            ("static stretch, ft", "-", [round(s, 3) for s in cf["static_stretch_ft"]], None),
            ("cable angle to vertical, deg", "-", [round(a, 1) for a in cf["cable_angle_to_vertical_deg"]], None),
            ("bounce sqrt(k_v / m_p), rad/s (heave vibration)", d["heave_vibration"][1],
             round(cf["bounce_omega_rad_s"], 3), None),
            ("four-bar longitudinal pendulum, rad/s", d["longitudinal_pendulum"][1],
             round(cf["longitudinal_pendulum_omega_rad_s"], 3), None),
            ("  parallel-link sqrt(g / l), rad/s", d["longitudinal_pendulum"][1],
             round(cf["longitudinal_parallel_link_omega_rad_s"], 3), None),
            ("apex-line lateral pendulum, rad/s", d["lateral_pendulum"][1],
             None if cf["lateral_pendulum_omega_rad_s"] is None else round(cf["lateral_pendulum_omega_rad_s"], 3),
             None),
            ("c / k, s (paper's line d zeta/omega x 2: 0.040)", 0.040, round(cf["damping_to_stiffness_s"], 4), None),
            ("heave mass ratio m_p / (m_v + m33)", 0.175, round(cf["heave_mass_ratio"], 4), None),
            ("  ... without the lifting gas's mass", 0.175, round(cf["heave_mass_ratio_without_gas"], 4), None)]
    for name, (z, w) in cf["sling_modes_no_aero"].items():
        key = name.replace(" ", "_")
        rows.append((f"linear sling, no aero: {name} [zeta, omega]", d[key], [round(z, 4), round(w, 3)], None))
    return rows


def print_rows(rows) -> None:
    w = max(len(r[0]) for r in rows)
    print(f"{'target':<{w}}  {'paper':>16}  {'model':>22}  within")
    for name, paper, model, ok in rows:
        mark = {True: "yes", False: "NO", None: "-"}[ok]
        print(f"{name:<{w}}  {str(paper):>16}  {str(model):>22}  {mark}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fit", action="store_true", help="run the bounded least-squares fit")
    ap.add_argument("--max-evals", type=int, default=60)
    ap.add_argument("--goal", type=float, default=0.20,
                    help="the band omega is scored in: 0.20 = Table 2's tolerance, 0.10 = issue 26's goal")
    args = ap.parse_args()
    FREQ_BAND[0] = args.goal
    base = load_vehicle()
    x0 = current_parameters(base)
    print("parameters (vehicle file):")
    for (k, lo, hi, why), val in zip(PARAMETERS, x0):
        print(f"  {k} = {val:.5g}   range [{lo:g}, {hi:g}]: {why}")
    v = base
    if args.fit:
        from scipy.optimize import least_squares
        lo = np.array([p[1] for p in PARAMETERS])
        hi = np.array([p[2] for p in PARAMETERS])
        t0 = time.time()

        def fun(x):
            try:
                r, _ = sling_residuals(base.with_overrides(overrides(x)))
            except Exception as e:
                print("  evaluation failed:", e, file=sys.stderr)
                r = np.full(23, 5.0)
            return hinge(r)

        sol = least_squares(fun, np.clip(x0, lo, hi), bounds=(lo, hi), diff_step=0.01,
                            x_scale=hi - lo, max_nfev=args.max_evals)
        print(f"fit: cost {sol.cost:.4g} after {sol.nfev} evaluations, {time.time() - t0:.0f} s")
        for (k, *_), val in zip(PARAMETERS, sol.x):
            print(f"  {k} = {val:.5g}")
        print(json.dumps(overrides(sol.x), indent=1))
        v = base.with_overrides(overrides(sol.x))
    print("\nclosed forms (hla_mj.analysis.sling; hull held, rigid-cable limit for the pendulums):")
    print_rows(closed_form_rows(v))
    print("\nTable 2 lines d and e (44 ft/s, controls fixed):")
    r, rows = sling_residuals(v)
    print_rows(rows)
    print(f"cells within: {sum(1 for x in rows if x[3])}/{sum(1 for x in rows if x[3] is not None)}; "
          f"cost {0.5 * float(r @ r):.4g}")


if __name__ == "__main__":
    main()
