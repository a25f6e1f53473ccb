"""Reproduce the paper's Fig. 2 (hull and tail quasi-steady aerodynamics, 50 ft/s).

Usage::

    python examples/fig2_aerodynamics.py [out.png] [vehicle.toml]

Writes ``out/fig2.png`` (in the current folder) by default and prints the key
numbers; the vehicle defaults to the installed package's built-in BQR. The
figure logic lives in :mod:`hla_mj.paper.fig2` (``make_fig2``) so that the
command-line ``reproduce`` can import it.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hla_mj.paper.fig2 import aero_setup, fig2_data, make_fig2


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else Path("out") / "fig2.png"
    toml = argv[2] if len(argv) > 2 else None
    d = fig2_data(aero_setup(toml))
    make_fig2(out, data=d)
    a = d["alpha_deg"]
    i10 = int(np.argmin(abs(a - 10.0)))
    print(f"wrote {out}")
    print(f"alpha = 10 deg: Z hull {d['z_hull'][i10]:.0f} lb, tail {d['z_tail'][i10]:.0f} lb; "
          f"M hull {d['m_hull'][i10]:.4g}, tail {d['m_tail'][i10]:.4g}, "
          f"total {d['m_total'][i10]:.4g} ft lb")
    print(f"beta = 10 deg: L tail {d['l_tail'][i10]:.4g} ft lb")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
