"""Where the rotor states matter (issue 27): the roots at 44 ft/s with the quasi-static
flapping and rigid rotor speed (the defaults), with the first-order tip-path-plane states
(``[rotor] flapping = "first-order"``, Chen's time constant 16 / (gamma Omega)), with the
drive trains' speed and governor states (``[drive_train] enabled``), and with both.

For each Table 2 configuration it trims, linearizes (every state: the flapping states join
the rigid-body and sling states) and names the modes as Table 2 does
(:func:`hla_mj.analysis.modes.analyze`), then prints each named root of each case, its change
from the defaults, and the rotor states' own roots (named apart by ``modes``). ``--json
PATH`` keeps the numbers.

    python scripts/flapping_roots.py [--speed 44] [--configs unloaded,loaded,slung,payload-only]
        [--cases first-order,drive-train,both] [--closed-loop]

``--closed-loop`` adds, per configuration, the closed-loop roots (the vehicle's flight
control system, :func:`hla_mj.analysis.closed_loop.closed_loop_system`) below 2.5 rad/s of
each case, listed side by side (not matched: the rotor states add roots of their own).
"""
from __future__ import annotations

import argparse
import json

from hla_mj.analysis.modes import analyze
from hla_mj.vehicle.definition import load_vehicle

CASES = {"quasi-static": {}, "first-order": {"rotor": {"flapping": "first-order"}},
         "drive-train": {"drive_train": {"enabled": True}},
         "both": {"rotor": {"flapping": "first-order"}, "drive_train": {"enabled": True}}}


def _roots(an) -> dict:
    out = {}
    for m in an.modes:
        if m.kind == "neutral":
            continue
        out[m.name] = complex(m.eigenvalue)
    return out


def _flap_roots(an) -> list:
    """The rotor group's roots (:func:`hla_mj.analysis.modes.modes` names them apart)."""
    return sorted((complex(m.eigenvalue) for m in an.modes if m.group == "rotor"), key=lambda z: z.real)


def _closed_loop(cfg, speed, base, cases, below=2.5) -> dict:
    import numpy as np

    from hla_mj.analysis.closed_loop import closed_loop_system
    from hla_mj.analysis.trim import trimmed
    out = {}
    for tag in cases:
        veh = base.with_overrides(CASES[tag]) if CASES[tag] else base
        with trimmed(cfg, speed, vehicle=veh, check_limits=False) as (ship, op):
            w = np.linalg.eigvals(np.asarray(closed_loop_system(op, ship).sys.A))
        w = sorted((complex(z) for z in w if abs(z) < below and z.imag >= 0.0), key=abs)
        out[tag] = [[z.real, z.imag] for z in w]
    return out


def _fmt(z: complex) -> str:
    if abs(z.imag) < 1e-12:
        return f"{z.real:+.5f}"
    wn = abs(z)
    return f"{z.real:+.5f}{z.imag:+.5f}j (zeta {-z.real / wn:.4f}, omega {wn:.4f})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=44.0, help="flight speed, ft/s")
    ap.add_argument("--configs", default="unloaded,loaded,slung,payload-only")
    ap.add_argument("--cases", default="first-order,drive-train,both")
    ap.add_argument("--closed-loop", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    base = load_vehicle()
    cases = ["quasi-static"] + a.cases.split(",")
    result = {}
    for cfg in a.configs.split(","):
        an = {tag: analyze(cfg, a.speed, vehicle=base.with_overrides(CASES[tag]) if CASES[tag] else base,
                           shares=False, check_limits=False) for tag in cases}
        roots = {tag: _roots(x) for tag, x in an.items()}
        r0 = roots["quasi-static"]
        print(f"{cfg} at {a.speed:g} ft/s: each root, then per case its change (of Re s, of |s|)")
        rows = []
        for name, z0 in r0.items():
            row = {"mode": name, "quasi-static": [z0.real, z0.imag]}
            txt = []
            for tag in cases[1:]:
                z1 = roots[tag].get(name)
                if z1 is None:
                    txt.append(f"{tag}: not named")
                    continue
                dre = (z1.real - z0.real) / abs(z0.real) if z0.real else float("nan")
                dab = (abs(z1) - abs(z0)) / abs(z0)
                row[tag] = [z1.real, z1.imag, dre, dab]
                txt.append(f"{tag} {100 * dre:+.2f} % / {100 * dab:+.2f} %")
            print(f"  {name:22s} {_fmt(z0):46s} " + "; ".join(txt))
            rows.append(row)
        rot = {tag: [[z.real, z.imag] for z in _flap_roots(an[tag])] for tag in cases[1:]}
        for tag in cases[1:]:
            print(f"  rotor roots, {tag}:", ", ".join(_fmt(complex(*z)) for z in rot[tag]))
        result[cfg] = {"modes": rows, "rotor_roots": rot}
        if a.closed_loop and cfg != "payload-only":          # (the FCS flies a free hull)
            result[cfg]["closed_loop"] = cl = _closed_loop(cfg, a.speed, base, cases)
            for tag in cases:
                print(f"  closed loop, {tag}:", ", ".join(_fmt(complex(*z)) for z in cl[tag]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
