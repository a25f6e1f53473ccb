"""The paper's Fig. 8: open- and closed-loop response to the tail down-gust, overlaid.

Runs ``examples/experiments/fig8_open_loop.toml`` and, once the flight control
system (issue 7) exists, ``fig8_closed_loop.toml``, then draws pitch attitude,
pitch rate, airspeed and rate of climb like Fig. 8 (open loop solid, closed
loop dotted) and prints the open-loop pitch period, damping and peak pitch
excursion. Until the controller exists the closed-loop run is skipped, and
said so, never imitated.

    python examples/fig8_overlay.py [--out out/fig8] [--video] [--quick]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from hla_mj.paper.fig8 import fig8_table, reproduce_fig8

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path("out") / "fig8"), help="output folder")
    ap.add_argument("--video", action="store_true", help="also write the open-loop video")
    ap.add_argument("--quick", action="store_true", help="6-s runs of the same experiments (a smoke test)")
    args = ap.parse_args()
    if args.quick:
        runs = {"open_loop": fig8_table(False, 6.0), "closed_loop": fig8_table(True, 6.0)}
    else:
        runs = {"open_loop": HERE / "experiments" / "fig8_open_loop.toml",
                "closed_loop": HERE / "experiments" / "fig8_closed_loop.toml"}
    res = reproduce_fig8(args.out, video=args.video, **runs)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
