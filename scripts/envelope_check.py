"""The closed loop over the whole envelope: every 10 ft/s from 0 to 140 ft/s, unloaded, loaded
and slung, with the scheduled flight control system (models/bqr/controller.toml).

At each point: trim, close the six loops (hla_mj.analysis.closed_loop), check that every
closed-loop root is stable, and break each loop at its output with the others closed for its
gain and phase margins (hla_mj.analysis.loops: python-control's stability_margins). A loop
under GM_MIN_DB (gain increase or reduction) or PM_MIN_DEG is an exception; the known ones
are named in KNOWN_EXCEPTIONS with the reason, and an exception not named there (or a named
one that no longer occurs) fails the check::

    python scripts/envelope_check.py                    # every 10 ft/s, all three configurations
    python scripts/envelope_check.py --json env.json    # and the full result (roots, margins)
    python scripts/envelope_check.py --controller FILE  # another controller file
    python scripts/envelope_check.py --altitude-hold    # with the altitude hold (design_altitude.py)

It prints the closed-loop maximum real part at every point and the exceptions.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

#: (config, speed_ft_s, loop): why. The yaw loop of the unloaded vehicle at high speed has a
#: gain-REDUCTION margin under 6 dB: the broken loop has the sway-yaw divergence among its poles
#: (right-half-plane poles of L), which only the yaw loop's gain holds down, and the divergence
#: grows with speed; 130 and 140 ft/s are on the extension, where the design method (root and
#: bandwidth targets, no margin term) leaves 5.8-5.9 dB. (Before issue 26's apparent mass from
#: the real shapes, 90 to 120 ft/s were under 6 dB too, 4.9-5.6 dB; they now meet it.) The same
#: two, no others, with the altitude hold (--altitude-hold).
KNOWN_EXCEPTIONS = {
    ("unloaded", 130.0, "yaw"): "gain reduction margin 5.9 dB: sway-yaw divergence held by the yaw loop",
    ("unloaded", 140.0, "yaw"): "gain reduction margin 5.8 dB: sway-yaw divergence held by the yaw loop",
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="The closed loop over the envelope: every 10 ft/s from 0 to "
                                             "140 ft/s, unloaded, loaded and slung; stability and loop margins.")
    ap.add_argument("--controller", default=None, help="controller TOML (default: the vehicle's)")
    ap.add_argument("--json", default=None, metavar="FILE", help="write the full result as JSON")
    ap.add_argument("--speeds", default="0:140:10", help="START:STOP:STEP, ft/s")
    ap.add_argument("--altitude-hold", action="store_true",
                    help="with the altitude hold's heave and pitch paths closed (controller altitude_hold)")
    args = ap.parse_args(argv)
    from hla_mj.analysis.loops import GM_MIN_DB, PM_MIN_DEG, envelope_check
    from hla_mj.cli import _finite_or_none
    from hla_mj.cli.flight import parse_range
    speeds = parse_range(args.speeds, "--speeds", 0.0, 150.0, "ft/s")
    t0 = time.perf_counter()
    controller = args.controller
    if args.altitude_hold:
        from hla_mj.control.controller_file import load_controller
        controller = load_controller(controller).with_changes(altitude_hold=True)
    r = envelope_check(speeds_ft_s=speeds, controller=controller)
    print(f"closed-loop maximum real part, 1/s (targets: stable; each loop >= {GM_MIN_DB:g} dB, "
          f">= {PM_MIN_DEG:g} deg)")
    print("  ft/s " + " ".join(f"{V:7g}" for V in speeds))
    for cfg, vals in r["max_real_1_s"].items():
        print(f"  {cfg:9s}" + " ".join("      -" if v is None else f"{v:+7.4f}"[:7] for v in vals))
    found = {(e["config"], float(e["speed_ft_s"]), e["loop"]): e["reason"] for e in r["exceptions"]}
    print("\nexceptions:" if found else "\nexceptions: none")
    for k, why in found.items():
        tag = "named" if k in KNOWN_EXCEPTIONS else "NOT NAMED"
        print(f"  {k[0]:9s} {k[1]:5g} ft/s  {k[2] or 'closed loop':6s} {why}  [{tag}]")
    gone = [k for k in KNOWN_EXCEPTIONS if k[1] in set(map(float, speeds)) and k not in found]
    for k in gone:
        print(f"  named exception no longer found: {k}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(_finite_or_none(r), fh, indent=1)
    ok = all(k in KNOWN_EXCEPTIONS for k in found) and not gone
    print(f"\nenvelope check: {'passed' if ok else 'FAILED'} ({time.perf_counter() - t0:.0f} s)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
