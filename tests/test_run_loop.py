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


def test_ineligible_runs_keep_the_python_loop():
    """A run the compiled loop cannot take (here the payload's ground contact) runs the
    Python loop by default and is refused, naming why, when the compiled loop is asked for."""
    from hla_mj.core.validation import ParameterError
    t = {"experiment": {"name": "g", "duration_s": 0.2}, "vehicle": {"config": "slung", "ground_contact": True},
         "trim": {"speed_ft_s": 44.0}, "record": {"channels": ["basic"]}}
    exp = experiment_from_dict(t)
    assert run_experiment(exp, progress=False).summary["run_loop"] == "python"
    with pytest.raises(ParameterError, match="ground contact"):
        run_experiment(experiment_from_dict(t), progress=False, loop="compiled")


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
