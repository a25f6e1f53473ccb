"""Why Table 2's sway-yaw 1 root of lines b and c stays outside 10 %, measured.

The unstable sway-yaw root (the paper's -0.175 / -0.167 / -0.167 1/s for lines a, b,
c) is the hull's Munk yawing moment (destabilizing, ``(m22 - m11) U^2 beta``) against
the tail's yawing moment (stabilizing, the vee's lift slope times its arm). A weaker
tail makes it more unstable, towards the paper's; the tail's lift efficiency is the one
calibrated parameter that sets the tail's share (``[tail] efficiency``, 0.5-1.0). This
script prints, from the model only, for a range of tail efficiencies:

* the yaw stiffness of the tail (``dN/dbeta`` at beta = 0, tail alone, 44 ft/s) beside the
  hull's Munk moment ``(m22 - m11) U^2`` (the apparent mass the step carries);
* Table 2's sway-yaw 1 of lines a, b and c and their offsets from the paper;
* the sideslip of the vee's largest rolling moment (Fig. 2c: the paper's break near
  35 deg; tests/test_tail_aero.py keeps it within 33-42 deg): below a threshold
  efficiency the attached-flow peak falls under the cross-flow branch and the largest
  rolling moment moves to ~89 deg, Fig. 2c's curve is no longer the paper's.

Usage::

    python scripts/sway_yaw_tail_trade.py              # the vehicle file, ~1-2 min
    python scripts/sway_yaw_tail_trade.py --efficiencies 0.5,0.6,0.663
"""
from __future__ import annotations

import argparse

import numpy as np

from hla_mj import load_vehicle, units
from hla_mj.forces.tail import tail_loads_about_cv
from hla_mj.paper.table2 import compare_table2

V44 = 44.0 * units.FT


def tail_yaw_stiffness(tp, rho: float) -> float:
    """The tail's yawing moment per rad of sideslip at beta = 0, N m / rad (paper axes:
    positive = stabilizing, nose into the wind)."""
    db = 1e-4
    v = V44 * np.array([[np.cos(db), np.sin(db), 0.0], [np.cos(-db), np.sin(-db), 0.0]])
    _, m = tail_loads_about_cv(tp, v, np.zeros((2, 3)), rho)
    return float((m[0, 2] - m[1, 2]) / (2.0 * db))


def rolling_moment_peak_deg(tp, rho: float) -> float:
    """The sideslip of the vee's largest rolling moment, deg (Fig. 2c's break)."""
    b = np.linspace(0.25, 89.0, 356)
    r = np.radians(b)
    v = V44 * np.stack([np.cos(r), np.sin(r), 0 * r], -1)
    _, m = tail_loads_about_cv(tp, v, np.zeros((b.size, 3)), rho)
    return float(b[np.argmin(m[:, 0])])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--efficiencies", default="0.50,0.54,0.58,0.62,0.63,0.663,0.70,0.80")
    args = ap.parse_args()
    base = load_vehicle()
    am = base.components["apparent_mass"]
    A = am.in_step(False)
    munk = (A[1, 1] - A[0, 0]) * V44 ** 2
    print(f"hull Munk yawing moment (m22 - m11) U^2 at 44 ft/s: {munk / units.FT_LBF:,.0f} ft lb/rad "
          f"(m22 - m11 = {(A[1, 1] - A[0, 0]) / units.SLUG:,.0f} slug, the step's total)")
    print(f"vehicle file: [tail] efficiency = {base.components['tail'].efficiency:.3f}, "
          f"[added_mass] tail_munk_couple = {am.tail_munk_couple!r}")
    pub = {}
    print(f"{'eta_t':>6} {'N_beta tail':>13} {'tail/Munk':>9} {'peak beta':>9}  "
          + "  ".join(f"{'line ' + L + ' sway-yaw 1':>22}" for L in "abc"))
    for e in (float(x) for x in args.efficiencies.split(",")):
        v = base.with_overrides({"tail": {"efficiency": e}})
        tp = v.components["tail"]
        k = tail_yaw_stiffness(tp, v.rho)
        peak = rolling_moment_peak_deg(tp, v.rho)
        rows = compare_table2("abc", vehicle=v).rows
        cells = []
        for L in "abc":
            r = next(r for r in rows if r["line"] == L and r["mode"] == "sway-yaw 1")
            pub[L] = r["paper"]
            cells.append(f"{r['model']:9.4f} ({100 * (r['model'] / r['paper'] - 1):+5.1f} %)")
        print(f"{e:6.3f} {k / units.FT_LBF:13,.0f} {k / munk:9.3f} {peak:8.1f}d  "
              + "  ".join(f"{c:>22}" for c in cells), flush=True)
    print("paper: " + ", ".join(f"line {L} {pub[L]}" for L in "abc")
          + "; Fig. 2c's break near 35 deg (test window 33-42 deg)")


if __name__ == "__main__":
    main()
