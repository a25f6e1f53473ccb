"""Property-based fuzzing of every input (issue 16), on a fixed, derandomized budget.

Mutations of the built-in vehicle file, its controller file and each example
experiment (values of any type, NaN and infinities, scaled numbers, missing and
extra keys, several fields at once) must either load, and then give finite
``info`` (with its hover trim) or a clean TrimError, or raise ParameterError
naming a field: never another exception, never a hang. A CLI smoke over bad
arguments asserts exit code 2 and a one-line message.

``python -m pytest -q -s tests/test_fuzz.py`` prints the counts (cases, clean
errors, accepted) of each property.
"""
import copy
import json
import math
import os
import re
import signal
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import tomllib

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from hla_mj.analysis.trim import TrimError  # noqa: E402
from hla_mj.core.validation import ParameterError  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples" / "experiments"
#: Cases per property: a fixed budget in CI; ``HLA_MJ_FUZZ_EXAMPLES=1000`` explores further.
N_EXAMPLES = int(os.environ.get("HLA_MJ_FUZZ_EXAMPLES", "100"))
FUZZ = settings(max_examples=N_EXAMPLES, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck), print_blob=False)
COUNTS: dict[str, Counter] = {}


@contextmanager
def no_hang(seconds: int = 30):
    """Fail (instead of hanging) if one case runs longer than ``seconds``."""
    def on_alarm(signum, frame):
        raise TimeoutError(f"a fuzz case ran longer than {seconds} s")
    prev = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, prev)


def _load(path: Path) -> dict:
    with open(path, "rb") as f:
        return tomllib.load(f)


def _paths(d, prefix=()):
    """Every key path of a nested table (tables, values and list elements)."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else []
    for k, v in items:
        p = prefix + (k,)
        out.append(p)
        if isinstance(v, (dict, list)) and len(out) < 2000:
            out += _paths(v, p)
    return out


VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1e300, -1e300, 1e-300]),
    st.integers(min_value=-10 ** 9, max_value=10 ** 9),
    st.booleans(),
    st.text(max_size=6),
    st.lists(st.floats(allow_nan=True), max_size=5),
    st.just({}),
    st.just([]),
    st.just({"x": 1.0}),
)
#: Mutation kinds; gentle scalings (most of them accepted) weigh as much as the rest.
KINDS = ("scale", "scale", "scale", "scale", "set", "delete", "extra", "typo")
FACTORS = st.one_of(st.floats(min_value=0.7, max_value=1.4), st.floats(min_value=-4.0, max_value=4.0))


def _mutations(base: dict):
    paths = _paths(base)
    return st.lists(st.tuples(st.sampled_from(KINDS), st.sampled_from(paths), VALUES, FACTORS),
                    min_size=1, max_size=4)


def _apply(base: dict, muts) -> dict:
    d = copy.deepcopy(base)
    for kind, path, value, factor in muts:
        parent = d
        try:
            for k in path[:-1]:
                parent = parent[k]
            key = path[-1]
            cur = parent[key]
        except (KeyError, IndexError, TypeError):
            continue
        if kind == "set":
            parent[key] = value
        elif kind == "scale" and isinstance(cur, (int, float)) and not isinstance(cur, bool):
            parent[key] = cur * factor
        elif kind == "delete":
            del parent[key]
        elif kind == "extra" and isinstance(parent, dict):
            parent[f"{key}_extra"] = value
        elif kind == "typo" and isinstance(parent, dict) and isinstance(key, str) and len(key) > 2:
            parent[key[:-1]] = parent.pop(key)
    return d


def _finite(obj, where="") -> None:
    """Every number of a result is finite (None stands for 'not applicable')."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            _finite(v, f"{where}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _finite(v, f"{where}[{i}]")
    elif isinstance(obj, np.ndarray):
        assert np.all(np.isfinite(obj.astype(float))), where
    elif isinstance(obj, (float, np.floating)):
        assert math.isfinite(obj), f"non-finite {where} = {obj}"


def _names_a_field(e: ParameterError, heads: set) -> None:
    """The message starts with a dotted field of the file (or the file itself)."""
    msg = str(e)
    head = msg.split(":")[0]
    first = re.split(r"[.\[ ]", head)[0]
    assert first in heads or "/" in head, f"message does not name a field: {msg!r}"


def _count(name: str, outcome: str) -> None:
    COUNTS.setdefault(name, Counter())[outcome] += 1


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    for name, c in COUNTS.items():
        print(f"\nfuzz {name}: {sum(c.values())} cases, " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))


# ------------------------------------------------------------------ vehicle
VEHICLE = _load(ROOT / "models" / "bqr" / "vehicle.toml")


@FUZZ
@given(_mutations(VEHICLE))
def test_fuzz_vehicle(muts):
    """Mutated vehicle files: ParameterError naming a field, or a vehicle whose info (with
    its hover trims) is finite, or a clean TrimError."""
    from hla_mj.analysis.info import vehicle_info
    from hla_mj.vehicle.definition import default_vehicle_path, vehicle_from_dict
    raw = _apply(VEHICLE, muts)
    with no_hang():
        try:
            v = vehicle_from_dict(raw, default_vehicle_path())
        except ParameterError as e:
            _names_a_field(e, set(VEHICLE) | set(raw))
            _count("vehicle", "clean errors")
            return
        try:
            info = vehicle_info(v, "unloaded")
        except (TrimError, ParameterError):
            _count("vehicle", "accepted, no hover trim (TrimError)")
            return
        _finite(info)
        json.dumps(info, default=float, allow_nan=False)
        _count("vehicle", "accepted")


# ------------------------------------------------------------------ controller
CONTROLLER = _load(ROOT / "models" / "bqr" / "controller.toml")


@FUZZ
@given(_mutations(CONTROLLER))
def test_fuzz_controller(muts):
    """Mutated controller files: ParameterError naming a field, or finite schedules."""
    from hla_mj.control.controller_file import controller_from_dict
    raw = _apply(CONTROLLER, muts)
    with no_hang():
        try:
            p = controller_from_dict(raw)
        except ParameterError as e:
            _names_a_field(e, set(CONTROLLER) | set(raw) | {"schedule airspeeds", "limits"} |
                          {"kp", "kd", "ki", "kx", "out_lo", "out_hi", "int_lo", "int_hi", "vlim"})
            _count("controller", "clean errors")
            return
        _finite([p.airspeed, p.packed(), p.sample_time])
        _count("controller", "accepted")


# ------------------------------------------------------------------ experiments
EXPERIMENTS = {f.name: _load(f) for f in sorted(EXAMPLES.glob("*.toml"))}


@FUZZ
@given(st.sampled_from(sorted(EXPERIMENTS)).flatmap(
    lambda n: st.tuples(st.just(n), _mutations(EXPERIMENTS[n]))))
def test_fuzz_experiments(case):
    """Mutated example experiments (each file): ParameterError naming a field, or an
    experiment (every batch case) whose description is finite JSON."""
    from hla_mj.experiments.batch import expand_batch
    from hla_mj.experiments.experiment import experiment_from_dict
    name, muts = case
    raw = _apply(EXPERIMENTS[name], muts)
    heads = set(EXPERIMENTS[name]) | set(raw) | {"experiment", "vehicle", "trim", "batch", "type", "duration",
                                                  "width", "record", "video", "plots", "inputs", "gusts"}
    heads |= set(VEHICLE)          # vehicle.overrides name the vehicle file's own fields
    with no_hang():
        try:
            cases = expand_batch(raw, Path(name).stem)
            exps = [experiment_from_dict(t, base_dir=EXAMPLES, name_default=n) for n, t in cases[:4]]
        except ParameterError as e:
            _names_a_field(e, heads)
            _count("experiments", "clean errors")
            return
        for e in exps:
            d = e.describe()
            _finite(d)
            json.dumps(d, default=str, allow_nan=False)
        _count("experiments", "accepted")


# ------------------------------------------------------------------ command line
_NUM_BAD = ["nan", "inf", "-inf", "1e9", "-1e9", "abc", ""]
_RANGE_BAD = ["nan:1:1", "0:inf:1", "0:1:0", "1:0:1", "0:1e9:1", "a:b:c", "0:100:1e-6", "1", "::"]
_FILE_BAD = ["/nonexistent/v.toml", "/tmp", "/proc/version"]
CLI_CASES = st.one_of(
    st.tuples(st.just("trim"), st.sampled_from(["--speed", "--sideslip-deg", "--climb-ft-s", "--wind-ft-s",
                                                "--wind-from-deg", "--pitch-deg", "--roll-deg"]),
              st.sampled_from(_NUM_BAD)),
    st.tuples(st.just("power"), st.just("--speeds"), st.sampled_from(_RANGE_BAD)),
    st.tuples(st.just("power"), st.just("--crossfeed"), st.sampled_from(_NUM_BAD)),
    st.tuples(st.just("crossfeed"), st.just("--ratios"), st.sampled_from(_RANGE_BAD)),
    st.tuples(st.just("crossfeed"), st.just("--speeds"), st.sampled_from(_NUM_BAD + ["1,,2", "44,nan"])),
    st.tuples(st.just("crosswind"), st.just("--winds"), st.sampled_from(_RANGE_BAD + ["-30:-10:10"])),
    st.tuples(st.just("modes"), st.sampled_from(["--speed", "--dt"]), st.sampled_from(_NUM_BAD)),
    st.tuples(st.just("modes"), st.just("--sweep"), st.sampled_from(_RANGE_BAD)),
    st.tuples(st.sampled_from(["info", "trim", "modes", "channels", "power"]), st.just("--vehicle"),
              st.sampled_from(_FILE_BAD)),
    st.tuples(st.sampled_from(["info", "trim", "modes"]), st.just("--config"),
              st.sampled_from(["", "flying", "UNLOADED", "nan"])),
)


@settings(max_examples=80, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck), print_blob=False)
@given(CLI_CASES)
def test_fuzz_cli_bad_arguments(case):
    """Bad arguments of every command: exit code 2 and exactly one line on stderr."""
    import contextlib
    import io

    from hla_mj.cli import main
    cmd, opt, val = case
    err = io.StringIO()
    with no_hang(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main([cmd, f"{opt}={val}"])
        except SystemExit as e:
            rc = e.code
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, (case, rc, lines)
    _count("cli", "exit 2, one line")


def test_cli_subprocess_one_line(tmp_path):
    """The installed entry point itself (one subprocess): exit 2 and one line."""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "hla_mj.cli", "trim", "--climb-ft-s", "nan"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
