"""Payload operations: the container on the ground, release, hook-up, events, the FCS through them."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from hla_mj import units
from hla_mj.core.validation import ParameterError

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "experiments"


@pytest.fixture(scope="module")
def on_ground():
    """The slung ship trimmed in hover over the container resting on the ground."""
    from hla_mj import Airship
    from hla_mj.analysis.trim import TrimCondition, trim
    ship = Airship(config="slung", ground_contact=True)
    op = trim(ship, TrimCondition(payload_on_ground=True, sling_slack=2.0 * units.FT))
    return ship, op


def _container_net_weight(v) -> float:
    return v.payload.mass * v.g - v.rho * v.g * float(np.prod(v.payload.size))


def test_container_at_rest_on_the_ground(on_ground):
    """Closed form (statics): the container resting on the ground under the hovering ship
    stays at rest (no creep: it moves less than 1 mm in 10 s) and the ground carries its
    weight less the weight of the air it displaces, within 0.1 %; the slack sling carries
    nothing, and the trim is the ship's alone (its power is the unloaded hover's with the
    rotors' ground effect off, less with it on)."""
    ship, op = on_ground
    op.apply(ship)
    v = ship.vehicle
    W = _container_net_weight(v)
    p0 = ship.data.xpos[ship.payload_id].copy()
    ship.step(1000)
    assert np.linalg.norm(ship.data.xpos[ship.payload_id] - p0) < 1e-3
    assert ship.payload_ground_force() == pytest.approx(W, rel=1e-3)
    assert np.all(ship.loads.cable_tension == 0.0)
    assert ship.payload_height() == pytest.approx(0.0, abs=0.01)
    assert ship.hook_offset() < 0.05
    from hla_mj import Airship
    from hla_mj.analysis.trim import TrimCondition, trim
    unl = trim(Airship(config="unloaded"), speed=0.0)
    # the rotors' ground effect (hubs about 1.7 R above the ground) saves power; with it off
    # the power is the unloaded hover's at altitude
    assert op.total_power < unl.total_power
    off = Airship(v.with_overrides({"rotor": {"ground_effect": False}}), config="slung", ground_contact=True)
    op_off = trim(off, TrimCondition(payload_on_ground=True, sling_slack=2.0 * units.FT))
    assert op_off.total_power == pytest.approx(unl.total_power, rel=1e-3)


def test_release_zeroes_every_tension_and_the_container_falls():
    """Closed form: after a release every cable tension is exactly zero (also while the
    cables are stretched), the container falls freely (its weight less buoyancy on its
    mass and its own apparent mass, MuJoCo's M + A; the container's drag being zero at
    rest) and a hook-up makes them act again."""
    from hla_mj import Airship
    from hla_mj.analysis.trim import trim
    ship = Airship(config="slung")
    trim(ship, speed=0.0).apply(ship)
    assert np.all(ship.loads.cable_tension > 0.0)
    ship.release_sling()
    assert not ship.sling_attached
    v = ship.vehicle
    b = ship.payload_dof
    g_net = v.g * (1.0 - v.rho * float(np.prod(v.payload.size)) / v.payload.mass)
    # on its mass and its own apparent mass (its block of MuJoCo's M + A): 0.2 % slower
    import mujoco
    m, d = ship.model, ship.data
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    net = np.array([0.0, 0.0, -v.payload.mass * g_net, 0.0, 0.0, 0.0])
    want = np.linalg.solve(M[b:b + 6, b:b + 6], net)
    assert -g_net < want[2] < -0.99 * g_net
    np.testing.assert_allclose(d.qacc[b:b + 6], want, rtol=0, atol=1e-6 * g_net)
    for _ in range(20):
        ship.step(5)
        assert np.all(ship.loads.cable_tension == 0.0)
    ship.reset()
    assert ship.sling_attached and np.all(ship.loads.cable_tension > 0.0)


def test_release_initial_hull_acceleration_closed_form():
    """Closed form: the instant the sling lets go, the hull's vertical acceleration is the
    released hook load over the vehicle's mass plus its vertical apparent mass (every
    body's the hull carries), a = F / (m + m_z), within 0.5 % (the hull hovers level, so
    the pitching moment of the unequal fore and aft legs does not couple into the
    vertical but through the tail's heave-pitch apparent mass, 2e-4 of it)."""
    from hla_mj import Airship
    from hla_mj.analysis.trim import trim
    ship = Airship(config="slung")
    trim(ship, speed=0.0).apply(ship)
    F = ship.hook_load()
    a0 = ship.data.qacc[ship.hull_dof + 2]
    ship.release_sling()
    a1 = ship.data.qacc[ship.hull_dof + 2]
    m = ship.mass_properties()["mass"]
    m_z = float(ship.apparent_mass_matrix()[2, 2])     # hull, tail panels, rotor discs
    assert F > 0.9 * ship.vehicle.payload.mass * ship.vehicle.g
    assert a1 - a0 == pytest.approx(F / (m + m_z), rel=5e-3)


def test_momentum_conserved_through_a_release():
    """Invariant: with gravity, aerodynamics, rotors, buoyancy and apparent mass off, the
    ship and container exchange momentum only through the cables, so their total linear
    momentum is constant, before, across and after a release in mid-swing (1e-9 relative)."""
    from hla_mj import Airship
    ship = Airship(config="slung", aero=False, rotors=False, buoyancy=False, added_mass=False)
    m, d = ship.model, ship.data
    m.opt.gravity[:] = 0.0
    d.qvel[ship.payload_dof:ship.payload_dof + 3] = [0.3, -0.2, -1.5]   # pulls the cables taut
    mujoco.mj_forward(m, d)

    def momentum():
        P = np.zeros(3)
        for i in range(1, m.nbody):
            jac = np.zeros((3, m.nv))
            mujoco.mj_jacBodyCom(m, d, jac, None, i)
            P += m.body_mass[i] * (jac @ d.qvel)
        return P
    P0 = momentum()
    scale = np.linalg.norm(P0)
    taut = 0
    for _ in range(50):
        ship.step(1)
        taut += bool(np.any(ship.loads.cable_tension > 0.0))
    assert taut > 5                              # the cables pulled in the first 0.5 s
    assert np.linalg.norm(momentum() - P0) < 1e-9 * scale
    ship.release_sling()
    ship.step(50)
    assert np.linalg.norm(momentum() - P0) < 1e-9 * scale


def test_release_with_fcs_holds_altitude_and_events_are_logged():
    """Regression (the example payload_release.toml, shortened): after the release the
    hull's peak altitude change with the flight control system (position hold and the
    hook-load feed-forward) is at most a quarter of that with the controls fixed over the
    same run; the summary's events list the release and the container's touchdown in time
    order."""
    from hla_mj.experiments.experiment import _read_toml
    from hla_mj.experiments.runner import run_experiment
    peaks = {}
    for name in ("payload_release", "payload_release_open_loop"):
        t = _read_toml(EXAMPLES / f"{name}.toml")
        t["experiment"]["duration_s"] = 12.0
        t["record"]["channels"] = ["basic", "payload_h_ft", "sling_attached_nd"]
        t["plots"] = []
        res = run_experiment(t, progress=False)
        assert res.completed, res.stop_reason
        h = res.recording["h_ft"]
        peaks[name] = float(np.max(np.abs(h - h[0])))
        ev = res.summary["events"]
        assert [e["event"] for e in ev][:2] == ["release", "touchdown"]
        assert ev[0]["t_s"] == pytest.approx(5.0, abs=0.011)
        assert [e["t_s"] for e in ev] == sorted(e["t_s"] for e in ev)
    assert peaks["payload_release"] <= 0.25 * peaks["payload_release_open_loop"]


def test_bad_event_input_names_the_field():
    """Bad input: an event after the run ends, a release with no slung payload, and a
    hook-up whose cables would start stretched beyond their break load each give a clear
    error naming the field."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    base = {"experiment": {"duration_s": 2.0}, "vehicle": {"config": "slung"}, "trim": {"speed_ft_s": 0.0}}
    with pytest.raises(ParameterError, match=r"events\[0\]\.at_s.*after the run ends"):
        experiment_from_dict({**base, "events": [{"action": "release", "at_s": 5.0}]})
    with pytest.raises(ParameterError, match="events.*slung payload"):
        run_experiment({**base, "vehicle": {"config": "unloaded"},
                        "events": [{"action": "release", "at_s": 1.0}]}, progress=False)
    with pytest.raises(ParameterError, match=r"events\[0\]: unknown key"):
        experiment_from_dict({**base, "events": [{"action": "release", "at": 1.0}]})
    from hla_mj import Airship
    from hla_mj.analysis.trim import trim
    ship = Airship(config="slung")
    trim(ship, speed=0.0).apply(ship)
    ship.release_sling()
    d = ship.data
    pa = ship.model.jnt_qposadr[ship.model.body_jntadr[ship.payload_id]]
    d.qpos[pa + 2] -= 2.0                        # the container 2 m lower: legs stretched far
    mujoco.mj_forward(ship.model, d)
    with pytest.raises(ValueError, match="beyond its break load"):
        ship.hookup_sling(ship.vehicle.payload.sling.break_load)
    with pytest.raises(ParameterError, match="trim.payload_on_ground"):
        experiment_from_dict({**base, "trim": {"payload_on_ground": True}})
