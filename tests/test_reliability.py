"""Issue 16: bad input gets a clear error, a run never loses its data.

Each test is one case of the issue: it failed before (a NaN reported as success, a
misspelling silently ignored, data lost, a traceback) and checks the behaviour now.
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomllib

from hla_mj.cli import main
from hla_mj.core import units
from hla_mj.core.validation import ParameterError
from hla_mj.vehicle.definition import default_vehicle_path, vehicle_from_dict

MODELS = default_vehicle_path().parent
SHORT = {"experiment": {"name": "short", "duration_s": 1.0}, "trim": {"speed_ft_s": 44.0},
         "record": {"rate_hz": 20.0, "channels": ["basic"]}}


def _cli(capsys, *argv):
    """Run ``hla-mj`` in-process; return (exit code, stderr lines)."""
    try:
        rc = main(list(argv))
    except SystemExit as e:          # argparse errors
        rc = e.code
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    return rc, err


def _raw_vehicle() -> dict:
    with open(default_vehicle_path(), "rb") as f:
        return tomllib.load(f)


def _vehicle_copy(tmp_path: Path, old: str = "", new: str = "") -> Path:
    """The built-in vehicle folder copied to ``tmp_path`` with one text substitution."""
    d = tmp_path / "veh"
    shutil.copytree(MODELS, d, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    p = d / "vehicle.toml"
    text = p.read_text()
    if old:
        assert old in text
        p.write_text(text.replace(old, new, 1))
    return p


# ------------------------------------------------------------------ NaN is not success
@pytest.mark.parametrize("option", ["--climb-ft-s", "--pitch-deg", "--roll-deg", "--wind-from-deg"])
@pytest.mark.parametrize("value", ["nan", "inf"])
def test_trim_nan_option_is_an_error(capsys, option, value):
    """`trim OPTION nan|inf` was `converged: True` with NaN power; now one line naming the
    option and its range, exit 2, before any work."""
    rc, err = _cli(capsys, "trim", option, value)
    assert rc == 2 and len(err) == 1 and option in err[0] and "finite" in err[0]


def test_trim_condition_rejects_non_finite():
    """Python: a TrimCondition (and so Experiment(trim={'speed': nan})) with a NaN field is a
    ParameterError naming it, not a 'completed' reset hover."""
    from hla_mj.analysis.trim import TrimCondition
    from hla_mj.experiments.experiment import Experiment
    with pytest.raises(ParameterError, match=r"trim\.speed"):
        Experiment(trim={"speed": float("nan")})
    with pytest.raises(ParameterError, match=r"trim\.climb"):
        TrimCondition(climb=float("inf"))


def test_trim_non_finite_residual_is_failure():
    """Closed form of the convergence test: a NaN residual fails (`max(|r|) > tol` is False
    for NaN, the old test passed it)."""
    from hla_mj.analysis.trim import _converged
    assert _converged(np.array([1e-9, -1e-9]), 1e-6)
    assert not _converged(np.array([1e-9, np.nan]), 1e-6)
    assert not _converged(np.array([np.inf]), 1e-6)


def test_trim_solver_reports_nan_forces_as_failure(monkeypatch):
    """A model whose forces turn NaN gives TrimError ('non-finite'), not a converged point."""
    from hla_mj.analysis.trim import TrimError, trim
    from hla_mj.simulation.airship import Airship
    ship = Airship(config="unloaded", kernel="python")     # the Python callback, patched here
    try:
        monkeypatch.setattr(ship._forces, "evaluate", lambda m, d: d.qfrc_applied.__setitem__(slice(None), np.nan))
        with pytest.raises(TrimError, match="non-finite"):
            trim(ship, speed=44 * units.FT)
    finally:
        ship.close()


def test_crossfeed_nan_speed_and_json_has_no_nan(capsys):
    """`crossfeed --speeds nan --json` printed bare NaN; now exit 2, and any JSON the CLI
    prints turns non-finite numbers into null."""
    rc, err = _cli(capsys, "crossfeed", "--speeds", "nan", "--json")
    assert rc == 2 and len(err) == 1 and "--speeds" in err[0]
    from hla_mj.cli import print_result
    print_result({"a": float("nan"), "b": [1.0, float("inf")], "c": np.float64("nan")}, True)
    assert json.loads(capsys.readouterr().out) == {"a": None, "b": [1.0, None], "c": None}


def test_power_nan_crossfeed(capsys):
    """`power --crossfeed nan` returned null power with no failure; now exit 2, and the
    Python call raises ParameterError."""
    rc, err = _cli(capsys, "power", "--speeds", "44:44:1", "--crossfeed", "nan")
    assert rc == 2 and len(err) == 1 and "--crossfeed" in err[0]
    from hla_mj.analysis.performance import power_curve
    with pytest.raises(ParameterError, match="crossfeed"):
        power_curve(speeds_ft_s=[44.0], crossfeed=float("nan"))


def test_modes_nan_speed(capsys):
    """`modes --speed nan` ended in a LinAlgError traceback; now one line, exit 2."""
    rc, err = _cli(capsys, "modes", "--speed", "nan")
    assert rc == 2 and len(err) == 1 and "--speed" in err[0]


def test_debug_shows_the_traceback():
    """`--debug` re-raises the expected error (a traceback) instead of the one line."""
    with pytest.raises(ParameterError):
        main(["--debug", "trim", "--climb-ft-s", "nan"])


# ------------------------------------------------------------------ misspellings
@pytest.mark.parametrize("table, old, new, hint", [
    ("tail", "kinematics", "kinematic", "kinematics"),
])
def test_vehicle_misspelt_key(table, old, new, hint):
    """A misspelt vehicle key changed the physics silently (static heaviness 10,288 ->
    26,118 lb; the roll root moved); now ParameterError naming the field, did you mean."""
    raw = _raw_vehicle()
    raw[table][new] = raw[table].pop(old)
    with pytest.raises(ParameterError, match=rf"{table}: unknown key\(s\) '{new}' \(did you mean '{hint}'\?\)"):
        vehicle_from_dict(raw, default_vehicle_path())


def test_vehicle_misspelt_required_key():
    """A misspelt required key: the message names the missing field and the look-alike."""
    raw = _raw_vehicle()
    raw["hull"]["cg_below_cv"] = raw["hull"].pop("cg_below_cv_ft")
    with pytest.raises(ParameterError, match=r"hull\.cg_below_cv_ft: missing .*'cg_below_cv': a misspelling"):
        vehicle_from_dict(raw, default_vehicle_path())


def test_vehicle_unknown_table_and_extends_accepted():
    """An unknown top-level table is refused with the closest name; `extends` (a vehicle
    file built on another, issue 17) stays an accepted top-level key."""
    raw = _raw_vehicle()
    raw["hul"] = {"length_ft": 300.0}
    with pytest.raises(ParameterError, match=r"vehicle file: unknown key\(s\) 'hul' \(did you mean 'hull'\?\)"):
        vehicle_from_dict(raw, default_vehicle_path())
    raw = _raw_vehicle()
    raw["extends"] = "../other/vehicle.toml"
    vehicle_from_dict(raw, default_vehicle_path())


def test_controller_unknown_key_and_table():
    """The controller file's top level accepted unknown keys and tables; now refused."""
    from hla_mj.control.controller_file import controller_from_dict, default_controller_path
    with open(default_controller_path(), "rb") as f:
        raw = tomllib.load(f)
    bad = json.loads(json.dumps(raw))
    bad["loop"] = {}
    with pytest.raises(ParameterError, match=r"controller file: unknown key\(s\) 'loop' \(did you mean 'loops'\?\)"):
        controller_from_dict(bad)
    bad = json.loads(json.dumps(raw))
    bad["controller"]["sample_time"] = 0.1
    with pytest.raises(ParameterError, match=r"controller: unknown key\(s\) 'sample_time' \(did you mean 'sample_time_s'\?\)"):
        controller_from_dict(bad)
    bad = json.loads(json.dumps(raw))
    bad["sensors"]["rate"]["positon_ft"] = [0, 0, 0]
    with pytest.raises(ParameterError, match=r"sensors\.rate: unknown key\(s\) 'positon_ft' \(did you mean 'position_ft'\?\)"):
        controller_from_dict(bad)


def test_experiment_override_unknown_key():
    """Experiment `overrides` with an unknown key had no effect; now refused at load."""
    from hla_mj.experiments.experiment import experiment_from_dict
    with pytest.raises(ParameterError, match=r"hull: unknown key\(s\) 'cg_below' \(did you mean 'cg_below_cv_ft'\?\)"):
        experiment_from_dict({**SHORT, "vehicle": {"overrides": {"hull": {"cg_below": 10.0}}}})
    with pytest.raises(ParameterError, match=r"vehicle file: unknown key\(s\) 'hul' \(did you mean 'hull'\?\)"):
        experiment_from_dict({**SHORT, "vehicle": {"overrides": {"hul": {"cg_below_cv_ft": 10.0}}}})
    e = experiment_from_dict({**SHORT, "vehicle": {"overrides": {"hull": {"cg_below_cv_ft": 20.0}}}})
    assert e.vehicle_overrides == {"hull": {"cg_below_cv_ft": 20.0}}


def test_experiment_controller_gains_refused():
    """`[controller] gains = {...}` was never read; now an error pointing to the controller file."""
    from hla_mj.experiments.experiment import experiment_from_dict
    with pytest.raises(ParameterError, match=r"controller\.gains: .*controller file"):
        experiment_from_dict({**SHORT, "controller": {"enabled": True, "gains": {"kp": 1.0}}})


def test_experiment_misspelt_key_did_you_mean():
    """Experiment keys: did-you-mean on the dotted field."""
    from hla_mj.experiments.experiment import experiment_from_dict
    with pytest.raises(ParameterError, match=r"record: unknown key\(s\) 'rate' \(did you mean 'rate_hz'\?\)"):
        experiment_from_dict({**SHORT, "record": {"rate": 20.0}})
    with pytest.raises(ParameterError, match=r"video: unknown key\(s\) 'widht' \(did you mean 'width'\?\)"):
        experiment_from_dict({**SHORT, "video": {"widht": 640}})


# ------------------------------------------------------------------ accepted values that crashed later
def test_inertia_triangle_inequality():
    """Radii of gyration breaking the triangle inequality gave MuJoCo's compiler error on
    every command; now refused at load, naming the field and the bound."""
    raw = _raw_vehicle()
    raw["hull"]["radius_of_gyration_y_ft"] = 10.0
    with pytest.raises(ParameterError, match=r"hull\.radius_of_gyration_z_ft: .* triangle inequality"):
        vehicle_from_dict(raw, default_vehicle_path())


def test_duplicate_cable_names():
    """Duplicate cable names gave an AssertionError in `channels`; now refused at load."""
    raw = _raw_vehicle()
    raw["payload"]["sling"]["cable_names"] = ["a", "a", "b", "c"]
    with pytest.raises(ParameterError, match=r"payload\.sling\.cable_names: .*unique"):
        vehicle_from_dict(raw, default_vehicle_path())


def test_asymmetric_sling_info(tmp_path, capsys):
    """Asymmetric sling points: `info --config slung` raised ValueError while trim and modes
    accepted them; now the closed forms that assume symmetry are reported not applicable."""
    p = _vehicle_copy(tmp_path, "payload_points_x_ft = [10.0, 10.0, -10.0, -10.0]",
                      "payload_points_x_ft = [10.0, 9.0, -10.0, -10.0]")
    rc = main(["info", "--config", "slung", "--vehicle", str(p), "--json"])
    out = json.loads(capsys.readouterr().out)
    cf = out["sling"]["closed_forms"]
    assert rc == 0 and cf["longitudinal_pendulum_omega_rad_s"] is None
    assert "mirror-symmetric" in cf["not_applicable"][0] and cf["bounce_omega_rad_s"] > 0


def test_missing_or_folder_vehicle_and_missing_scene(tmp_path, capsys):
    """A missing or folder --vehicle, or a missing scene: FileNotFoundError, IsADirectoryError,
    ParseXML before; now one line, exit 2."""
    for arg in (str(tmp_path / "none.toml"), str(tmp_path)):
        rc, err = _cli(capsys, "info", "--vehicle", arg)
        assert rc == 2 and len(err) == 1 and "vehicle file" in err[0]
    p = _vehicle_copy(tmp_path, 'scene = "scene.xml"', 'scene = "missing.xml"')
    rc, err = _cli(capsys, "info", "--vehicle", str(p))
    assert rc == 2 and len(err) == 1 and "vehicle.scene" in err[0]


@pytest.mark.parametrize("argv, what", [
    (["power", "--speeds", "nan:10:5"], "--speeds START"),
    (["power", "--speeds", "0:inf:1"], "--speeds STOP"),
    (["power", "--speeds", "0:100000:0.5"], "--speeds STOP"),
    (["power", "--speeds", "0:250:0.01"], "points"),
    (["power", "--speeds", "10:0:1"], "STOP >= START"),
    (["crosswind", "--winds=-30:-10:10"], "--winds START"),
    (["modes", "--sweep", "0:100:0.001"], "points"),
])
def test_sweep_ranges_checked_before_work(capsys, argv, what):
    """Sweep ranges: arange errors, 200,000 trims with no bound and a negative crosswind
    capability before; now bounded in value and size, one line, exit 2, before any trim."""
    rc, err = _cli(capsys, *argv)
    assert rc == 2 and len(err) == 1 and what in err[0]


def test_crosswind_negative_wind_python():
    """crosswind_curve refuses negative crosswind speeds (the direction is from_deg)."""
    from hla_mj.analysis.performance import crosswind_curve
    with pytest.raises(ParameterError, match="winds_ft_s"):
        crosswind_curve(winds_ft_s=[-30.0, -20.0])


# ------------------------------------------------------------------ names stay inside --out
def test_plot_and_case_names_stay_inside_out(tmp_path):
    """A plot named with an absolute path, or a batch case named ../../../X, wrote outside
    --out; now refused before the run."""
    from hla_mj.core.outputs import safe_child
    from hla_mj.experiments.batch import run_batch
    from hla_mj.experiments.experiment import experiment_from_dict
    for name in ("/tmp/evil", "../evil", "a/b", ".hidden", ""):
        with pytest.raises(ParameterError, match=r"plots\[0\]\.name"):
            experiment_from_dict({**SHORT, "plots": [{"name": name, "channels": ["theta_deg"]}]})
        with pytest.raises(ParameterError):
            safe_child(tmp_path, name, "case")
    with pytest.raises(ParameterError, match="batch case name"):
        run_batch([("../../../X", SHORT, tmp_path)], tmp_path / "out")
    assert not (tmp_path.parent.parent / "X").exists()


# ------------------------------------------------------------------ data are not lost
def test_simulate_unwritable_or_file_out(tmp_path, capsys):
    """`simulate X --out /proc/x` (or an existing file) ran the whole simulation, then failed
    and saved nothing; now refused before the run (one line, exit 2)."""
    f = tmp_path / "exp.toml"
    f.write_text('[experiment]\nduration_s = 1.0\n[trim]\nspeed_ft_s = 44.0\n')
    for out in ("/proc/x", str(f)):
        rc, err = _cli(capsys, "simulate", str(f), "--out", out)
        assert rc == 2 and len(err) == 1 and "out" in err[0]


def test_plot_unwritable_before_sweep(capsys, monkeypatch):
    """`--plot` to an unwritable path lost computed results; now checked before the sweep."""
    import hla_mj.analysis.performance as perf
    monkeypatch.setattr(perf, "power_curve", lambda *a, **k: pytest.fail("the sweep ran"))
    rc, err = _cli(capsys, "power", "--speeds", "0:10:5", "--plot", "/proc/x/p.png")
    assert rc == 2 and len(err) == 1 and "--plot" in err[0]


def test_rerun_refused_or_replaced_whole(tmp_path):
    """A rerun into an old folder left the old summary beside new data; now refused without
    overwrite, and with it the earlier run's products are replaced as a whole."""
    from hla_mj.experiments.runner import run_experiment
    out = tmp_path / "run"
    a = run_experiment({**SHORT, "plots": [{"name": "old", "channels": ["theta_deg"]}]}, out)
    with pytest.raises(ParameterError, match="earlier run"):
        run_experiment(SHORT, out)
    b = run_experiment({**SHORT, "experiment": {"name": "new", "duration_s": 0.5}}, out, overwrite=True)
    s = json.loads((out / "summary.json").read_text())
    assert s["run_id"] == b.summary["run_id"] != a.summary["run_id"]
    assert not (out / "plots").exists()
    import pyarrow.parquet as pq
    md = json.loads(pq.read_schema(out / "data.parquet").metadata[b"hla_mj"])
    assert md["run_id"] == s["run_id"] and pq.read_metadata(out / "data.parquet").num_rows == s["data"]["rows"]


def test_streams_when_memory_is_short(tmp_path, monkeypatch):
    """A long run with many channels failed with MemoryError; now memory is estimated up
    front and the run streams parts to disk: the file holds every sample and the summary's
    statistics, computed over all parts, match the file's."""
    import pyarrow.parquet as pq

    import hla_mj.experiments.recorder as recorder
    monkeypatch.setattr(recorder, "memory_budget", lambda: 2000)
    from hla_mj.experiments.runner import run_experiment
    out = tmp_path / "run"
    res = run_experiment({**SHORT, "experiment": {"name": "s", "duration_s": 4.0},
                          "plots": [{"name": "p", "channels": ["theta_deg"]}]}, out)
    n = res.summary["samples"]
    # streamed: the run never held its rows (its buffer is a part of them), the file has all
    assert n == 81 and res.recording.data.shape[0] < n
    t = pq.read_table(out / "data.parquet")
    assert t.num_rows == n and res.recording.n < n
    th = t.column("theta_deg").to_numpy()
    ch = res.summary["channels"]["theta_deg"]
    assert ch["max"] == pytest.approx(th.max()) and ch["final"] == pytest.approx(th[-1])
    assert ch["peak_abs_delta"] == pytest.approx(np.max(np.abs(th - th[0])))
    assert (out / "plots" / "p.png").exists() and not (out / "data.parts").exists()
    with pytest.raises(ParameterError, match="stream them to disk"):
        run_experiment(SHORT)            # no folder to stream to


def test_signals_deferred_while_writing():
    """A second Ctrl-C while writing left data without a summary; now signals wait until the
    products are written, then are raised."""
    from hla_mj.experiments.runner import _signals_deferred
    done = []
    with pytest.raises(KeyboardInterrupt):
        with _signals_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            done.append(True)
    assert done == [True]


def test_sigterm_keeps_the_data(tmp_path):
    """SIGTERM left no output at all (all in memory, written at the end); now it stops the
    run like Ctrl-C: data.parquet and a summary describing it, exit code 130 as the README's
    table says (one subprocess)."""
    f = tmp_path / "long.toml"
    # 20000 s: still stepping when the signal comes (600 s at the 0.025 s step ran out in
    # about 1.5 s, before it, and the run then ended by itself)
    f.write_text('[experiment]\nname = "long"\nduration_s = 20000.0\n[trim]\nspeed_ft_s = 44.0\n')
    out = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    p = subprocess.Popen([sys.executable, "-m", "hla_mj.cli", "simulate", str(f), "--out", str(out),
                          "--no-progress"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        t0 = time.time()
        while not (out / "summary.json").exists() and time.time() - t0 < 120:
            time.sleep(0.2)
        time.sleep(1.5)
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130          # the README's exit code for an interrupt (it was 3)
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] is False and s["stop_reason"].startswith("interrupted")
    import pyarrow.parquet as pq
    assert pq.read_metadata(out / "data.parquet").num_rows == s["data"]["rows"] == s["samples"] > 1


# ------------------------------------------------------------------ divergence
def test_out_of_range_names_the_variables():
    """Divergence is leaving a stated range: a hull sinking at 300 ft/s with a 200 deg/s roll
    rate is reported by variable and value (the old |qvel| > 1e4 let it through)."""
    from hla_mj.simulation.airship import Airship, SimulationDiverged
    from hla_mj.simulation.limits import out_of_range
    ship = Airship(config="unloaded")
    try:
        assert out_of_range(ship) == {}
        a = ship.hull_dof
        ship.data.qvel[a + 2] = -300.0 * units.FT
        ship.data.qvel[a + 3] = math.radians(200.0)
        bad = out_of_range(ship)
        assert bad["hdot_ft_s"][0] == pytest.approx(-300.0) and bad["p_deg_s"][0] == pytest.approx(200.0)
        with pytest.raises(SimulationDiverged, match="hdot_ft_s") as e:
            ship.step(1)
        assert "p_deg_s" in e.value.out_of_range
    finally:
        ship.close()


def test_mujoco_warning_is_divergence():
    """Any MuJoCo warning raised in a step counts (state resets included), by name: a
    velocity past MuJoCo's bound (1e10) makes it warn BADQVEL and reset the state."""
    from hla_mj.simulation.airship import Airship, SimulationDiverged
    ship = Airship(config="unloaded")
    try:
        ship.data.qvel[ship.hull_dof] = 1e11
        with pytest.raises(SimulationDiverged, match="mjWARN_BADQVEL") as e:
            ship.step(1)
        assert "mjWARN_BADQVEL" in e.value.out_of_range
    finally:
        ship.close()


def test_runner_divergence_report_and_kept_data(tmp_path):
    """A run that leaves the range stops with the time, the variables and values out of range
    in the summary, and the kept data end at the last sample inside the range."""
    from hla_mj.experiments.runner import run_experiment

    class Kick:
        sample_time = 0.0

        def reset(self, ship, point):
            self.a = ship.hull_dof

        def step(self, ship, t, pilot):
            if t >= 0.5:
                ship.data.qvel[self.a + 2] = -300.0 * units.FT

    res = run_experiment({**SHORT, "controller": {"enabled": True}}, tmp_path / "run", controller=Kick())
    assert not res.completed and res.stop_reason.startswith("diverged")
    dv = res.summary["divergence"]
    assert dv["t_s"] == pytest.approx(0.5, abs=0.011) and "hdot_ft_s" in dv["out_of_range"]
    t = res.recording["t_s"]
    assert t[-1] <= dv["t_s"] + 1e-9
    assert np.all(np.abs(res.recording["hdot_ft_s"]) < 150.0)


# ------------------------------------------------------------------ one line, exit 2
@pytest.mark.parametrize("argv", [
    ["trim", "--speed", "abc"], ["trim", "--speed", "1e9"], ["nosuch"], ["info", "--config", "flying"],
    ["modes", "--dt", "1"], ["modes", "--lines", "xyz"], ["simulate", "/nonexistent.toml", "--out", "/tmp/x"],
    ["channels", "--vehicle", "/nonexistent"], ["power", "--speeds", "a:b:c"],
])
def test_cli_bad_arguments_one_line(capsys, argv):
    """Bad arguments: exit code 2 and a one-line message (no usage block, no traceback)."""
    rc, err = _cli(capsys, *argv)
    assert rc == 2 and len(err) == 1, err
