"""Why Table 2 line c's surge root (vehicle with slung payload) misses, measured.

The paper's coupled vehicle/slung-load surge root is (-0.0035), less unstable than
its rigidly loaded vehicle's (-0.0076, line b); the model's is (-0.0123) against its
line b (-0.0078). This script prints, from the model only:

1. the residualized (quasi-static) surge root of lines a and b: with w, q and theta
   in equilibrium, ``s = X_u + sum_j X_j (x_j / u)``; the loaded vehicle's
   divergence is the path through theta (rotor translational lift climbs the hull,
   the hull's Munk moment pitches it nose down, the tilted net weight accelerates it);
2. the surge root and pitch frequency of lines b and c against the payload's hang
   depth (the rigid payload's weight acts at its c.g., the slung one's at the
   suspension points for motions this slow), the hull apex spacing, the cable
   stiffness and damping and the container drag, each over its plausible range.

Usage::

    python scripts/line_c_surge_study.py          # about 1 minute on two cores
"""
from __future__ import annotations

import numpy as np

from hla_mj import load_vehicle
from hla_mj.analysis.modes import analyze
from hla_mj.paper.table2 import compare_table2


def quasi_static_surge(config: str, v) -> dict:
    """Residualized surge root of a rigid configuration: w, q, theta in equilibrium."""
    an = analyze(config, 44.0, vehicle=v, shares=False)
    st = list(an.lin.all_states)
    i = [st.index(s) for s in ("u", "w", "q", "theta")]
    A = an.lin.A_full[np.ix_(i, i)]
    x = -np.linalg.solve(A[1:, 1:], A[1:, 0])
    paths = A[0, 1:] * x
    return {"eigenvalue": -an.modes["surge"].eigenvalue.real, "quasi_static": -(A[0, 0] + paths.sum()),
            "X_u": -A[0, 0], "via_w": -paths[0], "via_theta": -paths[2], "theta_per_u": x[2],
            "pitch_stiffness": A[2, 3]}


def cells(v, lines: str = "bc") -> dict:
    c = compare_table2(lines, vehicle=v)
    return {(r["line"], r["mode"], r["quantity"]): r["model"] for r in c.rows}


def main() -> None:
    base = load_vehicle()
    print("1. Residualized surge root, 44 ft/s (1/T, 1/s; positive stable):")
    print(f"{'config':10s} {'eigen':>9s} {'q-static':>9s} {'X_u':>9s} {'via w':>9s} {'via theta':>10s}"
          f" {'theta/u, rad per m/s':>21s} {'dq/dt per theta':>16s}")
    for cfg in ("unloaded", "loaded"):
        q = quasi_static_surge(cfg, base)
        print(f"{cfg:10s} {q['eigenvalue']:9.4f} {q['quasi_static']:9.4f} {q['X_u']:9.4f} {q['via_w']:9.4f}"
              f" {q['via_theta']:10.4f} {q['theta_per_u']:21.4f} {q['pitch_stiffness']:16.4f}")
    print()
    print("2. Lines b and c against the sling and payload parameters (paper: b surge -0.0076, "
          "pitch omega 0.340; c surge -0.0035, pitch omega 0.330):")
    sweeps = [
        ("payload c.g. depth below c.v., ft", "payload", "cg_z_ft", [62.0, 70.0, 77.0, 85.0], None),
        ("hull apexes fore/aft of c.v., ft", "payload.sling", "hull_points_x_ft", [10.0, 12.0, 16.0, 20.0, 25.0],
         lambda a: [a, a, -a, -a]),
        ("cable stiffness, lb/ft", "payload.sling", "stiffness_lb_ft", [1.0e4, 3.6e4, 1.0e5, 2.0e5], None),
        ("cable damping, lb s/ft", "payload.sling", "damping_lb_s_ft", [0.0, 1440.0, 2880.0], None),
        ("container axial drag coefficient", "payload.aero", "axial_drag_coefficient", [0.0, 0.8, 1.6], None),
    ]
    for label, table, key, values, shape in sweeps:
        print(f"  {label}")
        for val in values:
            over = {table: {key: shape(val) if shape else val}}
            if key == "stiffness_lb_ft":   # keep c/k
                over[table]["damping_lb_s_ft"] = 0.04 * val
            o = cells(base.with_overrides(over))
            print(f"    {val:>10g}:  b surge {o[('b', 'surge', '1/T_1_s')]:8.4f}  pitch omega "
                  f"{o[('b', 'pitch', 'omega_rad_s')]:.3f}   |   c surge {o[('c', 'surge', '1/T_1_s')]:8.4f}  "
                  f"pitch omega {o[('c', 'pitch', 'omega_rad_s')]:.3f}")


if __name__ == "__main__":
    main()
