"""Scripted experiments, the channel catalogue and recorded data (hla_mj.experiments.experiment, .recorder)."""
import glob
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hla_mj import units
from hla_mj.experiments.experiment import Experiment, Signal, experiment_from_dict, load_experiment
from hla_mj.experiments.batch import expand_batch, run_batch
from hla_mj.experiments.runner import run_experiment
from hla_mj.experiments.recorder import BASIC, Catalogue, Recorder, Recording
from hla_mj.core.validation import ParameterError

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "experiments"


def _tiny(**over):
    t = {"experiment": {"name": "tiny", "duration_s": 1.0},
         "trim": {"speed_ft_s": 44.0},
         "inputs": [{"type": "step", "channel": "pitch", "start_s": 0.2, "amplitude_deg": 1.0}],
         "record": {"rate_hz": 20.0, "channels": ["basic", "cmd_pitch_deg", "rotor1_thrust_lb"]},
         "plots": [{"name": "p", "channels": ["theta_deg", "q_deg_s"], "delta": True}]}
    for k, v in over.items():
        t[k] = v
    return t


def test_catalogue_names_units_and_values(vehicle):
    """Regression of the catalogue's structure: the basic channels exist with exactly their
    names, every channel's name ends in its unit, the catalogue covers hull, tail, each
    rotor and propeller, the commands and controls (hundreds of channels; slung adds the
    cables and payload), and every channel is finite at the 44 ft/s trim."""
    from hla_mj import Airship
    from hla_mj.analysis.trim import trim
    for config, n_min in (("unloaded", 300), ("slung", 350)):
        ship = Airship(vehicle, config)
        try:
            trim(ship, speed=44.0 * units.FT)
            cat = Catalogue(ship)
            assert len(cat) >= n_min
            assert all(b in cat for b in BASIC) and cat.select(["basic"]) == list(BASIC)
            for n in ("rotor4_flap_lon_deg", "prop2_thrust_lb", "tail_left_force_z_lb", "hull_moment_m_ft_lb",
                      "cmd_yaw_deg", "lpu3_propeller_collective_deg", "rotor1_wind_d_ft_s", "total_power_hp"):
                assert n in cat, n
            if config == "slung":
                assert "cable_aft_left_tension_lb" in cat and "payload_theta_deg" in cat
            assert all(c.unit for c in cat.channels.values())
            r = Recorder(cat, ["all"], capacity=1)
            row = r.sample(ship)
            assert np.all(np.isfinite(row))
            # the recorder's values are those of the flight state and loads
            assert row[r.index("u_ft_s")] == pytest.approx(44.0)
            assert row[r.index("rotor2_thrust_lb")] == pytest.approx(ship.loads.rotor.thrust[1] / units.LBF)
            with pytest.raises(ParameterError, match="did you mean"):
                cat.select(["theta_dg"])
        finally:
            ship.close()


def test_recording_round_trip(tmp_path):
    """Round trip: a Recording saved as Parquet loads back with the same names, units,
    values (bit for bit) and metadata, and pyarrow (what pandas.read_parquet uses) reads
    the units as column metadata."""
    import pyarrow.parquet as pq
    rng = np.random.default_rng(0)
    data = rng.standard_normal((7, 3))
    rec = Recording(["t_s", "theta_deg", "rotor1_thrust_lb"], ["s", "deg", "lb"],
                    np.vstack([data, np.full((3, 3), np.nan)]), 7,
                    {"seed": 4, "experiment": {"name": "x"}, "stop_reason": "completed"})
    p = rec.save(tmp_path / "d.parquet")
    back = Recording.load(p)
    assert back.names == rec.names and back.units == rec.units and back.n == 7
    assert np.array_equal(back.values, data)
    assert back.meta == rec.meta
    t = pq.read_table(p)
    assert t.schema.field("theta_deg").metadata[b"unit"] == b"deg"
    assert json.loads(t.schema.metadata[b"hla_mj"])["seed"] == 4


def test_cli_simulate_writes_products(tmp_path):
    """The command line runs a small experiment and writes the data, the plot, the
    experiment and summary.json; each channel's peak_abs_delta is max |x - x(trim)| of the
    recorded data, the first row is the trim, and the pitch-command step moves the vehicle."""
    import tomllib  # noqa: F401  (the file is written as TOML below)
    from hla_mj.cli import main
    f = tmp_path / "tiny.toml"
    f.write_text("""
[experiment]
name = "tiny"
duration_s = 1.0
[trim]
speed_ft_s = 44.0
[[inputs]]
type = "step"
channel = "pitch"
start_s = 0.2
amplitude_deg = 1.0
[record]
rate_hz = 20.0
channels = ["basic", "cmd_pitch_deg"]
[[plots]]
name = "p"
channels = ["theta_deg", "q_deg_s"]
""")
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--out", str(out), "--no-progress", "--json"]) == 0
    s = json.loads((out / "summary.json").read_text())
    rec = Recording.load(out / "data.parquet")
    assert (out / "plots" / "p.png").stat().st_size > 1000 and (out / "experiment.json").exists()
    assert s["completed"] and s["stop_reason"].startswith("completed")
    assert rec.n == 21 and rec["t_s"][0] == 0.0 and rec["t_s"][-1] == pytest.approx(1.0)
    for name in rec.names:
        x = rec[name]
        assert s["channels"][name]["peak_abs_delta"] == pytest.approx(np.max(np.abs(x - x[0])), abs=1e-12)
    assert s["channels"]["cmd_pitch_deg"]["peak_abs_delta"] == pytest.approx(1.0)
    assert s["channels"]["q_deg_s"]["peak_abs_delta"] > 0
    assert rec.meta["experiment"]["name"] == "tiny" and "mujoco" in rec.meta["versions"]
    assert set(s["final_state"]) >= set(BASIC)


def test_early_stop_keeps_its_data(tmp_path):
    """An early stop keeps what was recorded and says why: a stop condition on theta
    ends the run at the first sample beyond the limit; a divergence (a NaN gust input at
    0.3 s) ends it with the data up to the last good sample, saved to the file."""
    res = run_experiment(_tiny(stop={"max_abs_delta": {"theta_deg": 0.002}}), tmp_path / "a")
    assert not res.completed and res.stop_reason.startswith("stop condition")
    rec = Recording.load(tmp_path / "a" / "data.parquet")
    assert 2 < rec.n < 21 and abs(rec["theta_deg"][-1] - rec["theta_deg"][0]) > 0.002
    assert np.all(np.abs(rec["theta_deg"][:-1] - rec["theta_deg"][0]) <= 0.002)
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["stop_reason"] == res.stop_reason

    exp = Experiment(trim={"speed": 44.0 * units.FT}, duration=1.0,
                     inputs=[Signal("step", "gust_hull_w", math.nan, start=0.3)])
    res = run_experiment(exp, tmp_path / "b")
    assert not res.completed and res.stop_reason.startswith("diverged")
    rec = Recording.load(tmp_path / "b" / "data.parquet")
    assert rec["t_s"][-1] == pytest.approx(0.3) and np.all(np.isfinite(rec.values))
    assert rec.meta["stop_reason"] == res.stop_reason


def test_closed_loop_file_gets_the_flight_control_system():
    """controller.enabled = true builds hla_mj.control.fcs.FlightControlSystem (the built-in
    controller file); a controller.file that does not exist is an error naming the field."""
    from hla_mj.control.fcs import FlightControlSystem
    from hla_mj.experiments.experiment import _read_toml, experiment_from_dict
    assert isinstance(load_experiment(EXAMPLES / "fig8_closed_loop.toml").controller, FlightControlSystem)
    t = _read_toml(EXAMPLES / "fig8_closed_loop.toml")
    t["controller"]["file"] = "nope.toml"
    with pytest.raises(ParameterError, match="controller.file"):
        experiment_from_dict(t, base_dir=EXAMPLES)


def test_controller_protocol_is_called_at_its_rate():
    """The controller hook: a Controller object (here one that holds the trim commands)
    is reset at the trim and called every sample_time with the scheduled pilot inputs,
    and its channels() become recordable channels."""
    class Hold:
        sample_time = 0.1

        def __init__(self):
            self.calls, self.pilot_max = [], 0.0

        def reset(self, ship, point):
            self.cmd = point.commands.copy()

        def step(self, ship, t, pilot):
            self.calls.append(t)
            self.pilot_max = max(self.pilot_max, float(np.abs(pilot).max()))
            ship.set_commands(self.cmd)

        def channels(self):
            return {"hold_calls_nd": lambda: float(len(self.calls))}
    c = Hold()
    exp = experiment_from_dict(_tiny(record={"rate_hz": 10.0, "channels": ["basic", "hold_calls_nd"]}),
                               controller=None)
    res = run_experiment(exp, controller=c)
    np.testing.assert_allclose(c.calls, np.arange(10) * 0.1, atol=1e-9)
    assert c.pilot_max == pytest.approx(1.0 * units.DEG)
    assert res.recording["hold_calls_nd"][-1] == 10.0
    # with the commands held at trim, the pitch step never reaches the mixer
    assert np.abs(res.recording["q_deg_s"]).max() < 1e-6


def test_python_api_matches_file_and_gust_routes():
    """Consistency: the same tail gust given as a wind-field disturbance (Python objects,
    earth-axis downdraft on the tail group) and as a 1-cos signal on the gust_tail_w ctrl
    channel (body axes) gives the same response while pitch stays small (cos theta ~ 1),
    and the tail down-gust pitches the nose up (the tail's lift falls)."""
    from hla_mj.atmosphere.gusts import OneMinusCosineGust
    V = 44.0 * units.FT
    a = Experiment(trim={"speed": V}, duration=3.0, record_rate=10.0,
                   disturbances=[OneMinusCosineGust(5 * units.FT, 4.0, start=0.5, applies_to="tail")])
    b = Experiment(trim={"speed": V}, duration=3.0, record_rate=10.0,
                   inputs=[Signal("one_minus_cosine", "gust_tail_w", 5 * units.FT, start=0.5, duration=4.0)])
    ra, rb = run_experiment(a).recording, run_experiment(b).recording
    assert ra["theta_deg"][-1] > 0.01 and ra["q_deg_s"][-1] > 0
    np.testing.assert_allclose(ra["theta_deg"], rb["theta_deg"], rtol=2e-3, atol=1e-6)


def test_batch_grid_runs_in_parallel(tmp_path):
    """A [batch] grid expands to the Cartesian product with one named case per point and
    runs in parallel processes, one result folder each with its own summary."""
    t = _tiny(experiment={"name": "g", "duration_s": 0.3}, plots=[],
              batch={"grid": {"trim.speed_ft_s": [30.0, 44.0], "inputs.0.amplitude_deg": [0.5]}})
    cases = expand_batch(t)
    assert [n for n, _ in cases] == ["g__speed_ft_s=30__amplitude_deg=0.5", "g__speed_ft_s=44__amplitude_deg=0.5"]
    assert cases[0][1]["trim"]["speed_ft_s"] == 30.0 and cases[1][1]["inputs"][0]["amplitude_deg"] == 0.5
    status = run_batch([(n, c, tmp_path) for n, c in cases], tmp_path / "b", jobs=2)
    assert all(s["completed"] for s in status), status
    for n, _ in cases:
        s = json.loads((tmp_path / "b" / n / "summary.json").read_text())
        assert s["experiment"] == n
        speed = Recording.load(tmp_path / "b" / n / "data.parquet")["airspeed_ft_s"][0]
        assert speed == pytest.approx(float(n.split("speed_ft_s=")[1].split("__")[0]))


def test_example_experiments_are_valid():
    """Every example experiment file validates (the Fig. 7 steps and the Fig. 8 gust
    among them); the closed-loop one only fails for want of the controller."""
    files = sorted(glob.glob(str(EXAMPLES / "*.toml")))
    names = {Path(f).stem for f in files}
    assert {"fig8_open_loop", "fig8_closed_loop", "fig7a_unloaded_surge_0p16", "fig7b_unloaded_surge_2",
            "fig7c_slung_surge_0p2", "fig7d_slung_surge_10"} <= names
    from hla_mj.experiments.experiment import _read_toml

    class Dummy:
        sample_time = 0.1

        def reset(self, ship, point): ...

        def step(self, ship, t, pilot): ...
    for f in files:
        for n, t in expand_batch(_read_toml(f), Path(f).stem):
            e = experiment_from_dict(t, base_dir=EXAMPLES, controller=Dummy())
            assert e.duration > 0
    g = load_experiment(EXAMPLES / "fig8_open_loop.toml")
    assert g.trim.speed == pytest.approx(44.0 * units.FT) and g.controller is None
    (gust,) = g.disturbances
    assert gust.peak == pytest.approx(5.0 * units.FT) and gust.duration == 4.0
    assert gust.applies_to == frozenset({"tail"}) and np.allclose(gust.direction_e, [0, 0, 1])
    steps = {n: load_experiment(EXAMPLES / f"{n}.toml").inputs[0].amplitude / units.DEG
             for n in ("fig7a_unloaded_surge_0p16", "fig7b_unloaded_surge_2", "fig7c_slung_surge_0p2",
                       "fig7d_slung_surge_10")}
    assert list(steps.values()) == pytest.approx([0.16, 2.0, 0.2, 10.0])


@pytest.mark.parametrize("table, match", [
    ({"inputs": [{"type": "step", "channel": "pitch", "amplitude_deg": 120.0}]}, r"inputs\[0\]\.amplitude_deg"),
    ({"inputs": [{"type": "jump", "channel": "pitch", "amplitude_deg": 1.0}]}, r"inputs\[0\]\.type"),
    ({"inputs": [{"type": "step", "channel": "thrust", "amplitude_deg": 1.0}]}, r"inputs\[0\]\.channel"),
    ({"gusts": [{"peak_ft_s": 5.0, "duration_s": 4.0, "apply_to": ["fin"]}]}, r"gusts\[0\]\.applies_to"),
    ({"trim": {"speed_kt": 44.0}}, r"trim: unknown key"),
    ({"record": {"channels": ["basic"], "rate_hz": 0.0}}, r"record\.rate_hz"),
    ({"turbulence": {"severity": "extreme"}}, r"severity"),
])
def test_bad_input_names_the_field(table, match):
    """Bad input: an out-of-range, unknown or misspelt field raises ParameterError naming
    the field (and the accepted range or choices)."""
    with pytest.raises(ParameterError, match=match):
        experiment_from_dict({"trim": {"speed_ft_s": 44.0}, **table})


def test_oscillation_metrics_closed_form():
    """Closed form: the fit recovers period, damping ratio and peak of a synthetic damped
    oscillation c + A exp(-zeta w t) cos(w sqrt(1 - zeta^2) t)."""
    from hla_mj.experiments.response import oscillation_metrics
    t = np.linspace(0, 80, 1601)
    zeta, wn = 0.1, 0.27
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 0.3 + 0.8 * np.exp(-zeta * wn * t) * np.cos(wd * t + 0.4)
    m = oscillation_metrics(t, y, t_from=5.0)
    assert m["period_s"] == pytest.approx(2 * math.pi / wd, rel=1e-6)
    assert m["damping_ratio"] == pytest.approx(zeta, rel=1e-5)
    assert m["peak_abs_delta"] == pytest.approx(np.max(np.abs(y - y[0])))
