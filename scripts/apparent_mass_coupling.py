"""Table 2 with the step carrying the full 6 x 6 apparent mass against its diagonal only
(``[added_mass] coupling = "full" | "diagonal"``, issue 26): every cell of both beside the
paper, and the counts within tolerance and within 10 %.

    python scripts/apparent_mass_coupling.py [--vehicle FILE]
"""
from __future__ import annotations

import argparse

from hla_mj import load_vehicle
from hla_mj.paper.table2 import compare_table2

FREQ = ("omega_rad_s", "1/T_1_s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default=None, help="vehicle TOML file (default: the built-in BQR)")
    args = ap.parse_args()
    base = load_vehicle(args.vehicle)
    rows = {c: compare_table2(vehicle=base.with_overrides({"added_mass": {"coupling": c}})).rows
            for c in ("diagonal", "full")}
    n10 = {c: 0 for c in rows}
    ok = {c: 0 for c in rows}
    n_freq = 0
    print(f"{'line':4} {'mode':24} {'quantity':22} {'paper':>10} {'diagonal':>10} {'full':>10}")
    for rd, rf in zip(rows["diagonal"], rows["full"]):
        q = rd["quantity"]
        fmt = (lambda x: f"{x:10.4g}") if isinstance(rd["model"], float) else (lambda x: f"{x!s:>10}")
        line = f"{rd['line']:4} {rd['mode']:24} {q:22} {rd['paper']!s:>10} {fmt(rd['model'])} {fmt(rf['model'])}"
        if q in FREQ and rd["model"] is not None and rf["model"] is not None:
            n_freq += 1
            dev = [r["model"] / r["paper"] - 1.0 for r in (rd, rf)]
            for c, e in zip(rows, dev):
                n10[c] += abs(e) <= 0.10
            line += f"   {100 * dev[0]:+.1f} % -> {100 * dev[1]:+.1f} %"
        for c, r in (("diagonal", rd), ("full", rf)):
            ok[c] += bool(r["ok"])
        print(line)
    n_cells = sum(r["ok"] is not None for r in rows["full"])
    for c in rows:
        print(f"{c}: within tolerance {ok[c]}/{n_cells}, frequency and 1/T cells within 10 % {n10[c]}/{n_freq}")


if __name__ == "__main__":
    main()
