"""Mutation fuzz of every input file kind (issue 30): counts cases, clean errors, accepted
inputs and tracebacks.

Each case takes a built-in file (the vehicle, its controller, an example experiment or
campaign) and applies 1 to 4 mutations at random key paths: a value of another type, NaN or
an infinity, a scaled number, a deleted or extra key, a misspelt key, and the hostile values
of issue 30 (integers to 10^420, floats beyond 1e12, nesting to 5,000 deep, strings to
20,000 characters, file names over 255). The loader (and, for a vehicle, the MuJoCo model build) must give a
ParameterError or accept it; anything else is a traceback, printed with its case.

    python scripts/fuzz_inputs.py [--cases 1040] [--seed 30]
"""
from __future__ import annotations

import argparse
import copy
import random
import sys
import time
import tomllib
import traceback
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _load(p: Path) -> dict:
    with open(p, "rb") as f:
        return tomllib.load(f)


def _paths(d, prefix=()):
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else []
    for k, v in items:
        out.append(prefix + (k,))
        if isinstance(v, (dict, list)):
            out += _paths(v, prefix + (k,))
    return out


def _nest(kind, depth, leaf=1.0):
    v = leaf
    for _ in range(depth):
        v = [v] if kind == "array" else {"a": v}
    return v


def _value(rng: random.Random):
    return rng.choice([
        lambda: float("nan"), lambda: float("inf"), lambda: -float("inf"), lambda: 0.0, lambda: -1.0,
        lambda: 1e300, lambda: -1e300, lambda: 1e13, lambda: rng.uniform(-1e6, 1e6), lambda: rng.randint(-10**9, 10**9),
        lambda: 10 ** rng.randint(19, 420), lambda: -(10 ** rng.randint(19, 420)), lambda: True, lambda: "abc",
        lambda: "x" * rng.randint(5000, 20000), lambda: "n" * rng.randint(256, 4000), lambda: [], lambda: {}, lambda: {"x": 1.0}, lambda: [1.0, "a"],
        lambda: _nest(rng.choice(["array", "table"]), rng.randint(33, 5000)),
    ])()


def mutate(base: dict, rng: random.Random) -> dict:
    d = copy.deepcopy(base)
    paths = _paths(base)
    for _ in range(rng.randint(1, 4)):
        path = rng.choice(paths)
        parent = d
        try:
            for k in path[:-1]:
                parent = parent[k]
            key = path[-1]
            cur = parent[key]
        except (KeyError, IndexError, TypeError):
            continue
        if not isinstance(parent, (dict, list)):      # an earlier mutation put a string there
            continue
        kind = rng.choice(["set", "set", "scale", "scale", "delete", "extra", "typo"])
        if kind == "set":
            parent[key] = _value(rng)
        elif kind == "scale" and isinstance(cur, (int, float)) and not isinstance(cur, bool):
            parent[key] = cur * rng.choice([rng.uniform(0.7, 1.4), rng.uniform(-4, 4), 1e6, 1e300])
        elif kind == "delete":
            del parent[key]
        elif kind == "extra" and isinstance(parent, dict):
            parent[f"{key}_extra"] = _value(rng)
        elif kind == "typo" and isinstance(parent, dict) and isinstance(key, str) and len(key) > 2:
            parent[key[:-1]] = parent.pop(key)
    return d


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1040)
    ap.add_argument("--seed", type=int, default=30)
    args = ap.parse_args(argv)
    from hla_mj.control.controller_file import controller_from_dict
    from hla_mj.core.validation import ParameterError
    from hla_mj.experiments.batch import expand_batch
    from hla_mj.experiments.campaign import campaign_from_dict
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.vehicle.definition import default_vehicle_path, vehicle_from_dict
    from hla_mj.vehicle.mjcf import build_model
    ex_dir, camp_dir = ROOT / "examples" / "experiments", ROOT / "examples" / "campaigns"
    bases = [("vehicle", "vehicle.toml", _load(default_vehicle_path())),
             ("controller", "controller.toml", _load(default_vehicle_path().parent / "controller.toml"))]
    bases += [("experiment", p.name, _load(p)) for p in sorted(ex_dir.glob("*.toml"))]
    bases += [("campaign", p.name, _load(p)) for p in sorted(camp_dir.glob("*.toml"))]
    kinds = ["vehicle", "controller", "experiment", "campaign"]

    def check(kind, name, raw):
        if kind == "vehicle":
            build_model(vehicle_from_dict(raw, default_vehicle_path()), "slung")
        elif kind == "controller":
            controller_from_dict(raw)
        elif kind == "experiment":
            for n, t in expand_batch(raw, Path(name).stem)[:2]:
                experiment_from_dict(t, base_dir=ex_dir, name_default=n)
        else:
            campaign_from_dict(raw, base_dir=camp_dir, validate=False)

    rng = random.Random(args.seed)
    counts: dict[str, Counter] = {k: Counter() for k in kinds}
    t0 = time.perf_counter()
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 1000))
    for i in range(args.cases):
        kind = kinds[i % 4]
        name, base = rng.choice([(n, b) for k, n, b in bases if k == kind])
        raw = mutate(base, rng)
        try:
            check(kind, name, raw)
            counts[kind]["accepted"] += 1
        except ParameterError:
            counts[kind]["clean errors"] += 1
        except Exception as e:
            counts[kind]["tracebacks"] += 1
            print(f"TRACEBACK case {i} ({kind} {name}): {type(e).__name__}: {str(e)[:200]}", file=sys.stderr)
            traceback.print_exc(limit=3, file=sys.stderr)
    total = Counter()
    for k in kinds:
        total.update(counts[k])
        c = counts[k]
        print(f"{k:<11} cases {sum(c.values()):5d}  clean errors {c['clean errors']:5d}  "
              f"accepted {c['accepted']:5d}  tracebacks {c['tracebacks']:3d}")
    print(f"{'all':<11} cases {sum(total.values()):5d}  clean errors {total['clean errors']:5d}  "
          f"accepted {total['accepted']:5d}  tracebacks {total['tracebacks']:3d}  "
          f"({time.perf_counter() - t0:.0f} s, seed {args.seed})")
    return 1 if total["tracebacks"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
