"""The compiled run loop (hla_mj.experiments.run_loop) against the step-at-a-time Python loop.

Both loops step the same MuJoCo model with the same compiled forces; the Python loop
records through the Python catalogue (the readable statement of every channel), the
compiled one computes the channels in native code from the same evaluation. These are
independent-implementation checks: every recorded channel, the summary's events and
warnings, and how a run stops, must agree (channels to 1e-9 of each channel's largest
magnitude, at least 1).
"""
import numpy as np
import pytest

from hla_mj.experiments.experiment import experiment_from_dict
from hla_mj.experiments.runner import run_experiment


def _pair(table):
    a = run_experiment(experiment_from_dict(table), progress=False, loop="python")
    b = run_experiment(experiment_from_dict(table), progress=False, loop="compiled")
    assert a.summary["run_loop"] == "python" and b.summary["run_loop"] == "compiled"
    return a, b


def _same(a, b, tol=1e-9):
    assert a.recording.names == b.recording.names
    A, B = a.recording.values, b.recording.values
    assert A.shape == B.shape
    scale = np.maximum(1.0, np.nanmax(np.abs(A), axis=0))
    err = np.nanmax(np.abs(A - B), axis=0) / scale
    worst = int(np.argmax(err))
    assert err[worst] <= tol, (a.recording.names[worst], err[worst])
    assert np.array_equal(np.isnan(A), np.isnan(B))
    assert a.summary["events"] == b.summary["events"]
    assert a.summary["warnings"] == b.summary["warnings"]
    assert a.stop_reason == b.stop_reason and a.summary["steps"] == b.summary["steps"]


def _base(config="unloaded", **over):
    t = {"experiment": {"name": "loop", "duration_s": 3.0},
         "vehicle": {"config": config}, "trim": {"speed_ft_s": 44.0},
         "gusts": [{"type": "one_minus_cosine", "peak_ft_s": 5.0, "duration_s": 2.0, "start_s": 0.5,
                    "direction": "down", "apply_to": ["tail"], "spatial": "penetration"}],
         "inputs": [{"type": "doublet", "channel": "pitch", "start_s": 0.3, "width_s": 0.5, "amplitude_deg": 2.0}],
         "record": {"rate_hz": 20.0, "channels": ["all"]}}
    t.update(over)
    return t


def test_every_channel_open_loop_unloaded():
    """Unloaded, open loop, a penetrating tail gust and a pitch doublet: every channel of the
    catalogue (flight state, navigation, inputs, controls and limit flags, every point's
    air data, loads and wind, rotors, propellers, power, totals, accelerations, raw
    MuJoCo state) from the compiled loop equals the Python catalogue's; also while a
    reference-mode vehicle lives (MuJoCo's callback then the Python dispatcher)."""
    from hla_mj.simulation.airship import Airship
    _same(*_pair(_base()))
    other = Airship(config="unloaded", kernel="reference")
    try:
        _same(*_pair(_base()))
    finally:
        other.close()


def test_every_channel_slung_with_fcs_and_reference_ramp():
    """Slung, the flight control system on with a pitch reference ramp and a heading step,
    four-point turbulence: every channel (cables, payload loads and state, the FCS's
    internals) and the controller's behaviour agree between the loops."""
    t = _base("slung", controller={"enabled": True, "references": [
        {"variable": "theta", "type": "ramp", "start_s": 0.5, "duration_s": 1.0, "change_deg": 1.0},
        {"variable": "psi", "type": "step", "start_s": 1.0, "change_deg": 2.0}]},
        turbulence={"model": "dryden", "severity": "moderate", "spatial": "four_point"})
    t["record"]["rate_hz"] = 10.0
    _same(*_pair(t))


def test_release_event_and_sling_slack():
    """A commanded release at 1 s (slung, no ground): the event's time and hook load, and
    every channel (the cables' tensions exactly zero after it) agree between the loops."""
    t = _base("slung", events=[{"action": "release", "at_s": 1.0}])
    t["record"]["channels"] = ["basic", "payload", "cable_*"]
    a, b = _pair(t)
    assert [e["event"] for e in b.summary["events"]] == ["release"]
    assert b.summary["events"][0]["t_s"] == pytest.approx(1.0, abs=0.03)
    i = b.recording.names.index("cable_fore_left_tension_lb")
    after = b.recording["t_s"] > 1.05
    assert after.any() and np.all(b.recording.values[after, i] == 0.0)
    _same(a, b)


def test_condition_event_and_stop_condition_agree():
    """A condition event (release when theta passes a level) is evaluated on the compiled
    rows after each sample, and a stop condition ends both loops at the same sample with
    the same words."""
    t = _base("slung", events=[{"action": "release", "when": {"channel": "theta_deg", "above": 0.2}}],
              stop={"max_abs_delta": {"q_deg_s": 0.5}})
    t["record"]["channels"] = ["basic", "sling_attached_nd"]
    a, b = _pair(t)
    _same(a, b)
    assert not b.completed and b.stop_reason.startswith("stop condition")


class _PitchDamper:
    """A user's Python controller (experiments.controller_hook.Controller): pitch-rate damping on
    the pitch command at 10 Hz, from the ship's flight state, with an internal as a channel.
    It counts its calls and remembers their times."""
    sample_time = 0.1

    def __init__(self):
        self.calls, self.last = [], 0.0

    def reset(self, ship, point):
        self.trim = np.array(point.ctrl[:6], dtype=float)

    def step(self, ship, t, pilot):
        self.calls.append(t)
        q = ship.flight_state()["q_deg_s"]
        self.last = -0.5 * q
        cmd = self.trim + pilot
        cmd[4] += np.radians(self.last)
        ship.set_commands(cmd)

    def channels(self):
        return {"damper_pitch_deg": lambda: self.last}


class _WithReferences(_PitchDamper):
    def set_reference(self, relative=False, **values):
        self.ref = values


def test_python_controller_at_its_own_samples():
    """A user's Python controller: the compiled loop runs the steps between its samples and
    calls it (Python) at exactly the instants the Python loop does, with the same pilot
    inputs; every channel (its own internal too), event and summary field agree."""
    t = _base()
    t["record"]["channels"] = ["basic", "cmd_*", "damper_pitch_deg"]
    t["controller"] = {"enabled": True}
    runs = []
    for loop in ("python", "compiled"):
        c = _PitchDamper()
        r = run_experiment(experiment_from_dict(t, controller=c), progress=False, loop=loop)
        assert r.summary["run_loop"] == loop
        runs.append((r, c))
    (a, ca), (b, cb) = runs
    assert len(ca.calls) == 30 and ca.calls == cb.calls
    _same(a, b)


def test_moored_weak_link_and_mast_load():
    """Moored in a gust that parts the weak link (examples' mooring_breakaway, cut to 10 s):
    the mast load channels every sample, the peak over every physics step, the break's time
    and load (summary's mooring block) and every channel agree between the loops; the
    coupling is off after the break in both."""
    import tomllib

    from hla_mj.experiments.examples import example_path
    t = tomllib.loads(example_path("mooring_breakaway").read_text())
    t["experiment"]["duration_s"] = 10.0
    a, b = _pair(t)
    assert b.summary["mooring"]["broke"] and b.summary["mooring"] == a.summary["mooring"]
    assert 7.0 < b.summary["mooring"]["break_time_s"] < 9.0
    i = b.recording.names.index("mooring_coupled_nd")
    assert b.recording.values[-1, i] == 0.0
    _same(a, b)


def test_mast_load_read_in_compiled_code_is_airship_mast_force():
    """The compiled loop's mast load (constraint_loads.mast_load: the coupling's efc rows read through
    the mjData struct) is Airship.mast_force() bit for bit at moored states, and so is minus
    qfrc_constraint on the hull's translational dofs while the coupling's are the only rows
    (nefc == 3: no ground contact); with a ground contact on the hull it is not, which is
    why the loop reads the efc rows (closed form: J of a connect on a free joint is I)."""
    from hla_mj.analysis.mooring import moored_operating_point
    from hla_mj.experiments.runner import _build, set_experiment_wind
    from hla_mj.simulation.constraint_loads import mast_load
    from hla_mj.experiments.experiment import load_experiment
    from hla_mj.experiments.examples import example_path
    exp = load_experiment(example_path("mooring_wind_shift"))
    _, ship, _, _ = _build(exp, False)
    try:
        point = moored_operating_point(ship, exp.trim, exp.moored_start)
        point.apply(ship)
        set_experiment_wind(exp, ship, point)
        d = ship.data
        L = ship.constraint_reader().L
        F = np.zeros(3)
        a = ship.hull_dof
        alone = 0
        for _ in range(5):
            ship.step(20)
            ship.forward()
            n = mast_load(d._address, L, d.eq_active, F)
            ref = ship.mast_force()
            assert np.linalg.norm(ref) > 1e3
            assert np.array_equal(F, ref) and n == pytest.approx(np.linalg.norm(ref), rel=1e-15)
            if d.nefc == 3:
                assert np.array_equal(-d.qfrc_constraint[a:a + 3], ref)
                alone += 1
        assert alone
        ship.release_mooring()
        assert mast_load(d._address, L, d.eq_active, F) == 0.0 and not F.any()
    finally:
        ship.close()


def _near_ground(**over):
    t = {"experiment": {"name": "ground", "duration_s": 4.0},
         "vehicle": {"config": "slung", "ground_contact": True},
         "trim": {"speed_ft_s": 0.0, "altitude_ft": 100.0},
         "controller": {"enabled": True, "position_hold": True, "load_feedforward": True},
         "events": [{"action": "release", "at_s": 0.5}],
         "record": {"rate_hz": 20.0, "channels": ["basic", "payload", "cable_*", "fcs_*", "total_power_hp"]}}
    t.update(over)
    return t


def test_release_near_the_ground_touchdown_and_ground_force():
    """The container released 15 ft above the ground (FCS with position hold and the hook-load
    feed-forward, now compiled): its touch-down (1 % of its weight), the ground's normal force
    on it (payload_ground_force_lb) each sample, the feed-forward and every other channel
    agree between the loops."""
    a, b = _pair(_near_ground())
    assert [e["event"] for e in b.summary["events"]] == ["release", "touchdown"]
    g = b.recording["payload_ground_force_lb"]
    assert g.max() > 1000.0
    _same(a, b)


def test_pickup_liftoff():
    """The container on the ground, the sling nearly taut, the FCS climbing 20 ft in 1 s: the
    sling's taking the load and the lift-off (logged when it left, after a second off the
    ground) agree between the loops, with every channel."""
    t = _near_ground(trim={"speed_ft_s": 0.0, "payload_on_ground": True, "sling_slack_ft": 0.2},
                     events=[], controller={"enabled": True, "position_hold": True, "load_feedforward": True,
                                            "references": [{"variable": "h", "type": "ramp", "start_s": 0.2,
                                                            "duration_s": 1.0, "change_ft": 20.0}]})
    t["experiment"]["duration_s"] = 5.0
    a, b = _pair(t)
    assert [e["event"] for e in b.summary["events"]] == ["sling_taut", "liftoff"]
    _same(a, b)


def test_ground_force_from_the_container_constraint_force():
    """The compiled loop's ground force on the container (qfrc_constraint on its vertical dof,
    the only constraints there being its ground contacts: run_loop._ground_only) equals
    Airship.payload_ground_force() (the contacts' normal forces by mj_contactForce) to 1e-12
    of the weight, resting on the ground (pyramidal cone: the edges' sum either way)."""
    from hla_mj.analysis.trim import trim
    from hla_mj.experiments import run_loop as rl
    from hla_mj.experiments.experiment import experiment_from_dict as efd
    from hla_mj.experiments.runner import _build
    exp = efd(_near_ground(trim={"speed_ft_s": 0.0, "payload_on_ground": True, "sling_slack_ft": 2.0}))
    _, ship, _, _ = _build(exp, False)
    try:
        assert rl._ground_only(ship) is None
        trim(ship, exp.trim).apply(ship)
        w = ship.vehicle.payload.mass * ship.vehicle.g
        seen = 0
        for _ in range(10):
            ship.step(3)
            ref = ship.payload_ground_force()
            got = ship.data.qfrc_constraint[ship.payload_dof + 2]
            assert abs(got - ref) <= 1e-12 * w
            seen += ref > 0.5 * w
        assert seen == 10
    finally:
        ship.close()


def test_ineligible_runs_keep_the_python_loop():
    """A run the compiled loop cannot take (here a user's Python controller with reference
    schedules, which the loop has no place for between its samples) runs the Python loop by
    default and is refused, naming why, when the compiled loop is asked for."""
    from hla_mj.core.validation import ParameterError
    t = _base()
    t["experiment"]["duration_s"] = 0.2
    t["record"]["channels"] = ["basic"]
    t["controller"] = {"enabled": True, "references": [{"variable": "theta", "type": "step", "start_s": 0.1,
                                                        "change_deg": 1.0}]}
    exp = experiment_from_dict(t, controller=_WithReferences())
    assert run_experiment(exp, progress=False).summary["run_loop"] == "python"
    with pytest.raises(ParameterError, match="Python controller with reference"):
        run_experiment(experiment_from_dict(t, controller=_WithReferences()), progress=False, loop="compiled")


def test_reused_model_is_bit_identical():
    """A campaign worker's reused model (run_experiment(reuse_model=True): built once, reset
    to its initial state, trim reused) gives bit-identical data to a fresh build, also
    after a run that released the sling (regression against the fresh run)."""
    from hla_mj.experiments import runner
    t = _base("slung", events=[{"action": "release", "at_s": 1.0}])
    t["experiment"]["duration_s"] = 1.5
    t["record"]["channels"] = ["basic", "payload", "cable_*", "rotor*"]
    fresh = run_experiment(experiment_from_dict(t), progress=False)
    runner._MODELS.clear()
    try:
        first = run_experiment(experiment_from_dict(t), progress=False, reuse_model=True)
        again = run_experiment(experiment_from_dict(t), progress=False, reuse_model=True)
        assert len(runner._MODELS) == 1
        assert again.summary["cost_s"]["trim"] < first.summary["cost_s"]["trim"]
        for r in (first, again):
            assert np.array_equal(fresh.recording.values, r.recording.values, equal_nan=True)
            assert r.summary["events"] == fresh.summary["events"]
    finally:
        for _, ship, _ in runner._MODELS.values():
            ship.close()
        runner._MODELS.clear()


def test_moored_every_channel_with_the_station_loads():
    """Moored, every channel at 10 Hz for 2 s (the hull's station loads with the mast's part,
    the mast load, the energies): the compiled loop's equal the Python catalogue's."""
    import tomllib

    from hla_mj.experiments.examples import example_path
    t = tomllib.loads(example_path("mooring_wind_shift").read_text())
    t["experiment"]["duration_s"] = 2.0
    t["record"] = {"rate_hz": 10.0, "channels": ["all"]}
    t.pop("plots", None)
    a, b = _pair(t)
    assert any(n.startswith("hull_st20_constraint") for n in b.recording.names)
    _same(a, b)
