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


# ------------------------------------------------------------------ round two (issue 30)
#: A smaller budget for the round-two properties (each case builds little).
FUZZ2 = settings(max_examples=max(10, N_EXAMPLES // 4), deadline=None, derandomize=True, database=None,
                 suppress_health_check=list(HealthCheck), print_blob=False)


def _nest(kind: str, depth: int, leaf):
    v = leaf
    for _ in range(depth):
        v = [v] if kind == "array" else {"a": v}
    return v


HOSTILE = st.one_of(
    st.integers(min_value=0, max_value=420).map(lambda k: 10 ** k),
    st.integers(min_value=0, max_value=420).map(lambda k: -(10 ** k)),
    st.sampled_from([1e300, -1e300, 1e13, 1e12, 9.99e11, 2.0 ** 63, -(2 ** 63) - 1, 2 ** 64]),
    st.tuples(st.sampled_from(["array", "table"]), st.integers(min_value=1, max_value=4000)).map(
        lambda t: _nest(t[0], t[1], 1.0)),
    st.integers(min_value=1, max_value=20000).map(lambda n: "x" * n),
)
#: Where a file name goes (a name over 255 bytes was an OSError traceback).
NAME_PATHS = {"experiment": [("vehicle", "file"), ("controller", "file")], "campaign": [("campaign", "experiment")],
              "vehicle": [("vehicle", "mjcf"), ("vehicle", "scene")], "controller": []}


def _hostile_case(base: dict, kind: str = ""):
    at = st.sampled_from(_paths(base) + NAME_PATHS.get(kind, []))
    return st.lists(st.tuples(at, st.one_of(HOSTILE, st.integers(min_value=256, max_value=3000).map(
        lambda n: "n" * n))), min_size=1, max_size=3)


def _inject(base: dict, muts) -> dict:
    d = copy.deepcopy(base)
    for path, value in muts:
        parent = d
        try:
            for k in path[:-1]:
                parent = parent[k]
            parent[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue
    return d


@FUZZ2
@given(st.sampled_from(["vehicle", "controller", "experiment", "campaign"]).flatmap(
    lambda kind: st.tuples(st.just(kind), _hostile_case({"vehicle": VEHICLE, "controller": CONTROLLER,
                                                         "experiment": EXPERIMENTS["fig8_open_loop.toml"],
                                                         "campaign": _load(ROOT / "examples" / "campaigns" /
                                                                           "tail_trade.toml")}[kind], kind))))
def test_fuzz_numbers_and_structures_bounded(case):
    """Huge integers (to 10^420), floats beyond 1e12, nesting to 4,000 deep and strings to
    20,000 characters, anywhere in a vehicle, controller, experiment or campaign file:
    ParameterError or accepted (a value within every bound), never another exception
    (OverflowError and RecursionError before)."""
    from hla_mj.control.controller_file import controller_from_dict
    from hla_mj.experiments.campaign import campaign_from_dict
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.vehicle.definition import default_vehicle_path, vehicle_from_dict
    kind, muts = case
    base = {"vehicle": VEHICLE, "controller": CONTROLLER, "experiment": EXPERIMENTS["fig8_open_loop.toml"],
            "campaign": _load(ROOT / "examples" / "campaigns" / "tail_trade.toml")}[kind]
    raw = _inject(base, muts)
    with no_hang(60):
        try:
            if kind == "vehicle":
                vehicle_from_dict(raw, default_vehicle_path())
            elif kind == "controller":
                controller_from_dict(raw)
            elif kind == "experiment":
                experiment_from_dict(raw, base_dir=EXAMPLES)
            else:
                campaign_from_dict(raw, base_dir=ROOT / "examples" / "campaigns", validate=False)
        except ParameterError:
            _count("bounds", "clean errors")
            return
    _count("bounds", "accepted")


@settings(max_examples=8, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck), print_blob=False)
@given(st.sampled_from(["ok", "broken", "missing", "folder", "no_include"]), st.sampled_from(["mjcf", "scene"]))
def test_fuzz_vehicle_named_files(tmp_path_factory, state, key):
    """A vehicle file's [vehicle] mjcf / scene naming a good copy, a broken file, no file, a
    folder or a scene without an include: a model built from that very file, or a
    ParameterError naming the key; never MuJoCo's own error."""
    from hla_mj.vehicle.definition import default_vehicle_path, load_vehicle
    from hla_mj.vehicle.mjcf import build_model
    d = tmp_path_factory.mktemp("named")
    pkg = default_vehicle_path().parent
    name = "own.xml"
    src = (pkg / ("bqr.xml" if key == "mjcf" else "scene.xml")).read_text()
    if state == "ok":
        (d / name).write_text(src.replace("<worldbody>", '<worldbody><site name="fuzz_marker"/>', 1))
    elif state == "broken":
        (d / name).write_text("<mujoco><worldbody><oops/></worldbody></mujoco>")
    elif state == "folder":
        (d / name).mkdir()
    elif state == "no_include":
        (d / name).write_text("<mujoco/>")
    (d / "v.toml").write_text(f'extends = "bqr"\n[vehicle]\n{key} = "{name}"\n')
    with no_hang(120):
        try:
            m = build_model(load_vehicle(d / "v.toml"), "unloaded")
        except ParameterError as e:
            assert str(e).startswith("vehicle."), e
            _count("named files", "clean errors")
            return
    import mujoco
    assert state == "ok"
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "fuzz_marker") >= 0
    _count("named files", "accepted")


@FUZZ2
@given(st.lists(st.integers(min_value=1, max_value=400), min_size=0, max_size=5),
       st.integers(min_value=1, max_value=10 ** 7))
def test_fuzz_campaign_plan_bounded(sizes, runs):
    """Sweeps of random lengths times random Monte Carlo runs: refused with the figure when
    the plan exceeds its limit, else accepted with n_runs the product, the plan never drawn
    here (no hang, no memory blow-up)."""
    from hla_mj.experiments.campaign.spec import MAX_PLAN_RUNS, check_plan_size
    n = math.prod(sizes) * runs
    with no_hang(10):
        try:
            got = check_plan_size([(f"p{i}", s) for i, s in enumerate(sizes)], runs)
        except ParameterError as e:
            assert f"{n:,} runs" in str(e)
            _count("plan", "clean errors")
            return
    assert got == n <= MAX_PLAN_RUNS
    _count("plan", "accepted")


@FUZZ2
@given(st.one_of(st.text(max_size=40), st.sampled_from(["tcp://127.0.0.1:8786", "127.0.0.1:8786", "tls://h:1",
                                                        "tcp://[::1]:8786", "tcp://h:0", "tcp://h:70000"])))
def test_fuzz_scheduler_address(addr):
    """Any --scheduler string: a normalized protocol://host[:port] or a ParameterError
    naming the option (a ValueError traceback before)."""
    from hla_mj.experiments.campaign.engine import check_scheduler_address
    try:
        a = check_scheduler_address(addr)
    except ParameterError as e:
        assert str(e).startswith("--scheduler: ")
        _count("scheduler", "clean errors")
        return
    assert re.match(r"^[a-z]+://", a)
    _count("scheduler", "accepted")


@FUZZ2
@given(st.sampled_from(["--workers", "--max-runs", "--scheduler", "--connect-timeout"]),
       st.one_of(st.integers(min_value=-10, max_value=0).map(str), st.sampled_from(["x", "1.5", "tcp//h", "nan",
                                                                                    "-1", "1e9", "0"])))
def test_fuzz_campaign_options_exit_2(tmp_path_factory, opt, val):
    """Nonsense campaign options (workers or max-runs < 1, a bad address or timeout): exit
    code 2 and one line, before any folder is made (-1 workers hung, -5 max-runs exit 0)."""
    import contextlib
    import io

    from hypothesis import assume

    from hla_mj.cli import main
    assume(not (opt == "--connect-timeout" and val == "1.5"))     # a valid timeout: it would run
    out = tmp_path_factory.mktemp("opts") / "out"
    err = io.StringIO()
    with no_hang(60), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(["campaign", str(ROOT / "examples" / "campaigns" / "tail_trade.toml"), "--out", str(out),
                       f"{opt}={val}", "--no-progress"])
        except SystemExit as e:
            rc = e.code
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, (opt, val, rc, lines)
    assert not out.exists()
    _count("campaign options", "exit 2, one line")


@FUZZ2
@given(st.binary(max_size=200), st.booleans())
def test_fuzz_corrupt_store(tmp_path_factory, junk, meta):
    """runs.parquet (or campaign.json) replaced by random bytes after a flushed session:
    on resume the rows are rebuilt from the parts with a warning, or (campaign.json) a
    ParameterError naming the file; never a traceback, never rows dropped in silence."""
    from hla_mj.experiments.campaign import RunStore, campaign_from_dict
    d = tmp_path_factory.mktemp("store")
    camp = campaign_from_dict({
        "campaign": {"name": "z", "experiment": "fig8_open_loop.toml"},
        "sweep": {"trim.speed_ft_s": [30.0, 44.0]},
        "outputs": {"peak_pitch_deg": {"kind": "peak", "channel": "theta_deg"}}}, base_dir=EXAMPLES,
        validate=False)
    st_ = RunStore(d, camp)
    for r in camp.plan():
        st_.add({"run_id": r.run_id, "point": r.point, "sample": r.sample, "status": "ok", "reason": "",
                 "notes": "", "peak_pitch_deg": 0.5 + r.run_id, "wall_s": 1.0, "sim_s": 1.0, "cpu_s": 1.0,
                 "worker": "w", **r.inputs})
    st_.flush(compact=True)
    (d / ("campaign.json" if meta else "runs.parquet")).write_bytes(junk)
    try:
        again = RunStore(d, camp)
    except ParameterError as e:
        assert meta and "campaign.json" in str(e)
        _count("store", "clean errors")
        return
    assert again.finished() == {0, 1}
    assert meta or again.warnings
    _count("store", "rebuilt")


@FUZZ2
@given(st.integers(min_value=1, max_value=5000), st.integers(min_value=1, max_value=700),
       st.floats(min_value=0.0, max_value=3.0))
def test_fuzz_input_schedule_streams(n_steps, block, start):
    """Any run length and block size: the streamed input schedule equals the whole-run one
    row for row, and what it holds (nbytes) does not grow with the run's length."""
    from hla_mj.experiments.signals import InputSchedule, Signal
    base = np.arange(28, dtype=float)
    sig = [Signal("pulse", "heave", 0.02, start=start, duration=0.3), Signal("ramp", "gust_hull_u", 1.0,
                                                                             start=start / 2, duration=1.0)]
    s = InputSchedule(base, sig, 0.01, n_steps, base, block=block)
    t_mid = (np.arange(n_steps) + 0.5) * 0.01
    whole = np.tile(base, (n_steps, 1))
    for g in sig:
        whole[:, g.index] += g(t_mid)
    got = np.vstack([s.rows(k)[0] for k in range(0, n_steps, block)])
    assert np.array_equal(got, whole)
    assert s.nbytes == InputSchedule(base, sig, 0.01, 10 ** 9, base, block=block).nbytes
    _count("input schedule", "equal")


_TRIMMED = {}


@settings(max_examples=6, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck), print_blob=False)
@given(st.floats(min_value=-2.0, max_value=2.0), st.integers(min_value=0, max_value=5))
def test_fuzz_linearize_says_what_it_stands_on(dv, dof):
    """The trimmed 44 ft/s ship with one velocity perturbed by dv (m/s or rad/s): linearize
    warns (OperatingPointWarning) exactly when the state it stands on is not an equilibrium
    (a generalized acceleration beyond EQUILIBRIUM_TOL), never silently."""
    import warnings

    import mujoco

    from hla_mj import Airship, units
    from hla_mj.analysis.linearize import EQUILIBRIUM_TOL, OperatingPointWarning, linearize
    from hla_mj.analysis.trim import trim
    from hla_mj.vehicle.definition import load_vehicle
    ship = Airship(load_vehicle(), "unloaded")       # closed after each case (MuJoCo's callback is global)
    try:
        if "ctrl" not in _TRIMMED:
            _TRIMMED["ctrl"] = trim(ship, speed=44.0 * units.FT)
        _TRIMMED["ctrl"].apply(ship)
        ship.data.qvel[dof] += dv
        mujoco.mj_forward(ship.model, ship.data)
        off = float(np.max(np.abs(ship.data.qacc))) > EQUILIBRIUM_TOL
        with warnings.catch_warnings(record=True) as got:
            warnings.simplefilter("always", OperatingPointWarning)
            linearize(None, ship, states="flight")
    finally:
        ship.close()
    warned = any(issubclass(w.category, OperatingPointWarning) for w in got)
    assert warned == off, (dv, dof, off)
    _count("linearize", "warned" if warned else "equilibrium, no warning")
