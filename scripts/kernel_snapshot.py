"""Write tests/data/kernel_snapshot.npz: the loads of the force evaluation at 1000 random
states per configuration, captured before the compiled kernel and the numpy reference
merged into one implementation (issue 24).

For each configuration (tests/snapshot_states.CONFIGS) and each of its random states
(tests/snapshot_states._random_state, the states tests/test_kernel.py drew: half in calm
air, half in a steady wind with every gust type, spatial mode and two wind shifts on),
the file holds the state (qpos, qvel, ctrl, time) and every load vector the evaluation
writes (tests/snapshot_states._vectors; those :func:`kept`), as the compiled kernel computed it (float64) and
the reference's difference from it (float32: the two agree to ~1e-13, so the reference's
value is reconstructed to ~1e-20 of its size). tests/test_kernel.py checks the one
implementation against both.

    python scripts/kernel_snapshot.py [--out tests/data/kernel_snapshot.npz] [--kernels native,reference]

With ``--kernels native`` (after the merge, when only one implementation exists) it
writes only the first set, for comparison by hand.
"""
from __future__ import annotations

import argparse
import sys
import time
import zlib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE / "tests"))
sys.path.insert(0, str(HERE))

from snapshot_states import CONFIGS, N_STATES, _gusty_wind, _random_state, _set, _vectors  # noqa: E402


#: The rotor's and propeller's scalar outputs kept (their forces and moments are in the
#: points' loads; the other scalars follow from these): the file stays a few MB.
UNIT_FIELDS = ("thrust", "power", "inflow_ratio", "flap_lon", "flap_lat")


def kept(name: str) -> bool:
    """The load vectors the snapshot keeps: every point's force and moment (the point
    velocities relative to the air act through them), the generalized forces and
    MuJoCo's accelerations, the mast load, the controls, the cables, the payload's loads,
    buoyancy, and the units' :data:`UNIT_FIELDS`."""
    if name.startswith("v_rel"):
        return False
    if name.startswith(("rotor.", "propeller.")):
        return name.split(".", 1)[1].split("[")[0] in UNIT_FIELDS
    return True


def capture(config: str, kernels: tuple) -> dict:
    from hla_mj.atmosphere.wind import WindField
    from hla_mj.simulation.airship import Airship
    ships = [Airship(config=config) if k == "native" else Airship(config=config, kernel=k)
             for k in kernels]
    rng = np.random.default_rng(zlib.crc32(config.encode()))
    states, vecs = [], [[] for _ in ships]
    for half in (0, 1):
        for s in ships:
            s.reset()
            if half:
                _gusty_wind(s)
            else:
                s.set_wind(WindField())
        base = ships[0].data.qpos.copy()
        for i in range(N_STATES // 2):
            st = _random_state(ships[0], rng, i % 6, base)
            for s, v in zip(ships, vecs):
                _set(s, *st)
                v.append(_vectors(s))
            states.append((half,) + st)
    out = {"gusty": np.array([s[0] for s in states], dtype=np.int8),
           "qpos": np.array([s[1] for s in states]), "qvel": np.array([s[2] for s in states]),
           "ctrl": np.array([s[3] for s in states]), "time": np.array([s[4] for s in states])}
    for name in filter(kept, vecs[0][0]):
        a = np.array([x[name] for x in vecs[0]])
        out[f"load {name}"] = a
        for k, v in zip(kernels[1:], vecs[1:]):
            b = np.array([x[name] for x in v])
            out[f"{k}-minus-{kernels[0]} {name}"] = (b - a).astype(np.float32)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "tests" / "data" / "kernel_snapshot.npz"))
    ap.add_argument("--kernels", default="native,reference")
    args = ap.parse_args()
    kernels = tuple(args.kernels.split(","))
    data = {}
    for c in CONFIGS:
        t0 = time.perf_counter()
        for k, v in capture(c, kernels).items():
            data[f"{c}|{k}"] = v
        print(f"{c}: {time.perf_counter() - t0:.1f} s", flush=True)
    np.savez_compressed(args.out, **data)
    print(f"wrote {args.out}: {Path(args.out).stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
