"""Faults and bad input, round two (issue 30): bounded numbers and structures, plans
checked before they run, campaigns that survive signals, disks and networks, exit codes
as documented, memory that does not grow with a run's duration."""

import numpy as np
import pytest

from hla_mj.core.validation import ParameterError
from hla_mj.experiments.signals import InputSchedule, Signal


# ------------------------------------------------------------------ memory of a long run
def test_input_schedule_blocks_equal_the_whole_run():
    """Regression against the whole-run schedule the runner built before: the blocks,
    joined, are bit-identical to ``trim ctrl + signals at (k + 0.5) dt`` for every step,
    across block boundaries and the short last block; a block never exceeds its size."""
    base = np.linspace(0.0, 1.0, 28)
    sig = [Signal("doublet", "pitch", 0.01, start=0.3, width=0.2),
           Signal("sine", "gust_hull_w", 2.0, start=0.1, duration=5.0, frequency=0.7)]
    dt, n = 0.01, 1003
    sched = InputSchedule(base, sig, dt, n, base, block=100)
    t_mid = (np.arange(n) + 0.5) * dt
    whole = np.tile(base, (n, 1))
    for s in sig:
        whole[:, s.index] += s(t_mid)
    got = [sched.rows(k) for k in range(0, n, 100)]
    assert all(c.shape[0] <= 100 for c, _ in got)
    ctrl = np.vstack([c for c, _ in got])
    pilot = np.vstack([p for _, p in got])
    assert np.array_equal(ctrl, whole) and np.array_equal(pilot, whole[:, 0:6] - base[0:6])


def test_long_run_memory_independent_of_duration(tmp_path):
    """A run of 1e5 s recording at 0.1 Hz (ten million steps) stopped by a stop condition
    at its first sample, in a child process after a 1-s run of the same experiment (the
    kernel's load or compile, whose own peak is not the run's): the long run raises the
    peak resident memory by less than 300 MiB (the whole-run input schedule it built
    before was 2.2 GB, allocated before the first step, outside the memory estimate:
    1431 MiB peak measured; 364 MiB after, 0 above the warm-up)."""
    import json
    import subprocess
    import sys
    exp = {"experiment": {"name": "long", "duration_s": 1e5},
           "trim": {"speed_ft_s": 44.0},
           "inputs": [{"type": "step", "channel": "pitch", "start_s": 0.2, "amplitude_deg": 1.0}],
           "record": {"rate_hz": 0.1, "channels": ["basic"]},
           "stop": {"max_abs": {"t_s": 5.0}}}
    code = ("import json, resource, sys; from hla_mj.experiments.runner import run_experiment; "
            "e = json.loads(sys.argv[1]); w = json.loads(json.dumps(e)); "
            "w['experiment']['duration_s'] = 1.0; w['record']['rate_hz'] = 1.0; run_experiment(w); "
            "p0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss; "
            "r = run_experiment(e, sys.argv[2]); "
            "print(p0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, r.stop_reason)")
    p = subprocess.run([sys.executable, "-c", code, json.dumps(exp), str(tmp_path / "run")],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-2000:]
    p0, p1, reason = p.stdout.strip().splitlines()[-1].split(" ", 2)
    assert reason.startswith("stop condition"), p.stdout
    assert int(p1) - int(p0) < 300 * 1024, f"{int(p0) / 1024:.0f} -> {int(p1) / 1024:.0f} MiB"


# ------------------------------------------------------------------ files a vehicle file names
def test_vehicle_mjcf_is_the_skeleton_used(tmp_path):
    """A vehicle file's ``[vehicle] mjcf`` is the skeleton the model is built from, in the
    built-in scene too (it included its own bqr.xml before, so the key was checked to
    exist and never read): a broken custom skeleton is a ParameterError naming
    vehicle.mjcf; a working one with an extra site puts that site in the model."""
    import mujoco

    from hla_mj.vehicle.definition import default_vehicle_path, load_vehicle
    from hla_mj.vehicle.mjcf import build_model
    (tmp_path / "custom.xml").write_text("<mujoco><worldbody><bad/></worldbody></mujoco>")
    (tmp_path / "v.toml").write_text('extends = "bqr"\n[vehicle]\nmjcf = "custom.xml"\n')
    v = load_vehicle(tmp_path / "v.toml")
    with pytest.raises(ParameterError, match=r"vehicle\.(mjcf|scene).*custom\.xml"):
        build_model(v, "unloaded")
    skel = (default_vehicle_path().parent / "bqr.xml").read_text()
    assert "<worldbody>" in skel
    (tmp_path / "custom.xml").write_text(skel.replace("<worldbody>", '<worldbody><site name="h30_marker"/>', 1))
    for scene in (True, False):
        m = build_model(load_vehicle(tmp_path / "v.toml"), "unloaded", scene=scene)
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "h30_marker") >= 0


# ------------------------------------------------------------------ numbers and structures
def _write(p, text):
    p.write_text(text)
    return p


def test_huge_integer_is_a_range_error(tmp_path):
    """An integer literal beyond any float (1 followed by 400 zeros) is a ParameterError
    naming the field, in check_range (OverflowError before) and in every file kind;
    one beyond 1e12 in a field open above is out of range too, with the range shown."""
    from hla_mj.control.controller_file import load_controller
    from hla_mj.core.validation import check_range
    from hla_mj.experiments.experiment import load_experiment
    from hla_mj.vehicle.definition import load_vehicle
    big = "1" + "0" * 400
    with pytest.raises(ParameterError, match=r"x: an integer of 401 digits is outside the accepted range \[0, 10\]"):
        check_range(10 ** 400, "x", 0.0, 10.0)
    with pytest.raises(ParameterError, match=r"y: 1e\+13 is outside the accepted range \[0, 1e\+12\]"):
        check_range(10 ** 13, "y", 0.0)
    with pytest.raises(ParameterError, match="hull.length_ft"):
        load_vehicle(_write(tmp_path / "v.toml", f'extends = "bqr"\n[hull]\nlength_ft = {big}\n'))
    with pytest.raises(ParameterError, match="beyond a 64-bit integer"):
        load_experiment(_write(tmp_path / "e.toml", f"[experiment]\nduration_s = {big}\n"))
    with pytest.raises(ParameterError, match="controller.sample_time_s|beyond a 64-bit"):
        load_controller(_write(tmp_path / "c.toml", f"[controller]\nsample_time_s = {big}\n"))


@pytest.mark.parametrize("kind", ["array", "table"])
def test_deep_nesting_is_refused(tmp_path, kind):
    """Arrays or tables nested 5,000 deep (RecursionError before) in an experiment file:
    one ParameterError saying how deep is accepted; 40 deep (parsed, then walked without
    recursion) the same."""
    from hla_mj.experiments.experiment import load_experiment
    for n in (5000, 40):
        if kind == "array":
            text = "[experiment]\nname = " + "[" * n + "]" * n + "\n"
        else:
            text = "[experiment]\nname = " + "{a = " * n + "1" + "}" * n + "\n"
        with pytest.raises(ParameterError, match="nested deeper than 32 levels"):
            load_experiment(_write(tmp_path / "e.toml", text))


def test_long_extends_chain_is_refused(tmp_path):
    """A chain of 1,500 vehicle files each extending the next (RecursionError before):
    a ParameterError naming the limit, after reading no more than it."""
    from hla_mj.vehicle.definition import load_vehicle
    n = 1500
    for i in range(n):
        ref = f"v{i + 1}.toml" if i + 1 < n else "bqr"
        _write(tmp_path / f"v{i}.toml", f'extends = "{ref}"\n')
    with pytest.raises(ParameterError, match="extends: a chain of more than 16 vehicle files"):
        load_vehicle(tmp_path / "v0.toml")
    _write(tmp_path / "v1490.toml", 'extends = "bqr"\n')      # a chain of 10 loads
    assert load_vehicle(tmp_path / "v1480.toml").name


def test_long_string_is_refused(tmp_path):
    """A string of 100,000 characters (an experiment name) is refused with its length."""
    from hla_mj.experiments.experiment import load_experiment
    with pytest.raises(ParameterError, match=r"experiment.name: a string of 100000 characters, more than the 4096"):
        load_experiment(_write(tmp_path / "e.toml", '[experiment]\nname = "' + "x" * 100_000 + '"\n'))


def test_tail_area_has_an_upper_bound(tmp_path):
    """``tail.total_area_ft2 = 1e300`` passed the checks and reached a MuJoCo ValueError
    about non-finite vertices: now a ParameterError naming the field and its range."""
    from hla_mj.vehicle.definition import load_vehicle
    with pytest.raises(ParameterError, match=r"tail.total_area_ft2: 1e\+300 is outside the accepted range"):
        load_vehicle(_write(tmp_path / "v.toml", 'extends = "bqr"\n[tail]\ntotal_area_ft2 = 1e300\n'))


# ------------------------------------------------------------------ analysis says what it stands on
def test_linearize_warns_on_an_untrimmed_ship(vehicle):
    """linearize about a ship that is not at an equilibrium (built, never trimmed: its
    buoyancy and weight do not balance) returned modes with no warning; now an
    OperatingPointWarning says so. Trimmed at 44 ft/s, no warning."""
    import warnings

    from hla_mj import Airship, units
    from hla_mj.analysis.linearize import OperatingPointWarning, linearize
    from hla_mj.analysis.trim import trim
    ship = Airship(vehicle, "unloaded")
    try:
        with pytest.warns(OperatingPointWarning, match="not at an equilibrium"):
            linearize(None, ship, states="flight")
        op = trim(ship, speed=44.0 * units.FT)
        with warnings.catch_warnings():
            warnings.simplefilter("error", OperatingPointWarning)
            linearize(op, ship, states="flight")
            linearize(None, ship, states="flight")      # the trimmed state itself
    finally:
        ship.close()


def test_batch_grid_size_is_bounded():
    """A [batch] grid of three lists of 100 values (1e6 cases, each a deep copy of the
    experiment table, expanded in memory before): refused before expanding, with the
    figure."""
    from hla_mj.experiments.batch import expand_batch
    grid = {k: [float(i) for i in range(1, 101)] for k in ("trim.speed_ft_s", "experiment.duration_s",
                                                           "record.rate_hz")}
    with pytest.raises(ParameterError, match=r"the plan has 1,000,000 runs"):
        expand_batch({"experiment": {"name": "b"}, "batch": {"grid": grid}})
