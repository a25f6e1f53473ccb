"""The interference models in the compiled step ([interference] hull_flow, rotor_wake; issue 27).

Checks: with interference off (the default) the step is today's (the same accelerations
as a vehicle with no [interference] table; the kernel snapshot test holds the rest); on,
every tail panel's and hub's velocity relative to the air is the free-stream one plus
G v_rel_cv with G from the source and doublet lines (hla_mj.forces.hull_flow, itself
checked against Lamb's spheroid); in still-air hover it changes nothing.
"""
import mujoco
import numpy as np
import pytest

from hla_mj.analysis.trim import trim
from hla_mj.core import units
from hla_mj.forces.hull_flow import hull_flow_of_profile, influence_matrices
from hla_mj.simulation.airship import Airship
from hla_mj.vehicle.definition import load_vehicle


@pytest.fixture(scope="module")
def vehicles():
    v = load_vehicle()
    return v, v.with_overrides({"interference": {"hull_flow": True}})


def _state_at(ship, op):
    op.apply(ship)
    mujoco.mj_forward(ship.model, ship.data)
    return (np.array(ship._forces.out.v_rel_b[:11]), ship.data.qacc.copy())


def test_default_is_off_and_unchanged(vehicles):
    """Default off; a vehicle whose table says enabled = false steps exactly as one without
    the table (the same accelerations, bit for bit)."""
    v, _ = vehicles
    assert not v.components["interference"].hull_flow
    assert not v.components["interference"].rotor_wake
    on = v.with_overrides({"interference": {"enabled": True}}).components["interference"]
    assert on.hull_flow and on.rotor_wake
    raw = {k: val for k, val in v.toml.items() if k != "interference"}
    from hla_mj.vehicle.definition import vehicle_from_dict
    bare = vehicle_from_dict(raw, v.path)
    assert not bare.components["interference"].hull_flow
    a, b = Airship(v, "unloaded"), Airship(bare, "unloaded")
    try:
        op = trim(a, speed=44.0 * units.FT)
        va, qa = _state_at(a, op)
        vb, qb = _state_at(b, op)
        assert np.array_equal(qa, qb) and np.array_equal(va, vb)
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("speed_ft_s", [0.0, 44.0])
def test_hull_flow_adds_G_v_rel_at_the_points(vehicles, speed_ft_s):
    """Closed form: with hull_flow on, the velocity relative to the air at points 1-10 (tail
    panels, rotor and propeller hubs) is the off value + G v_rel_cv; zero change in hover."""
    v, von = vehicles
    a, b = Airship(v, "unloaded"), Airship(von, "unloaded")
    try:
        op = trim(a, speed=speed_ft_s * units.FT)
        va, _ = _state_at(a, op)
        vb, _ = _state_at(b, op)
        flow = hull_flow_of_profile(v.hull_length, v.hull_diameter, v.hull_profile_exponent)
        G = influence_matrices(flow, a.points_b[1:11])
        expect = va[1:11] + np.einsum("ijk,k->ij", G, va[0])
        assert np.allclose(vb[1:11], expect, atol=1e-9)
        assert np.array_equal(vb[0], va[0])
        if speed_ft_s == 0.0:
            assert np.allclose(vb, va, atol=1e-12)
        else:
            # the hull speeds the air up at the hubs and draws it inward at the tail
            assert np.all(vb[3:11, 0] > va[3:11, 0])
            assert abs(vb[1, 1]) > 0.1 * speed_ft_s * units.FT
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("config,speed_ft_s", [("slung", 0.0), ("slung", 44.0), ("unloaded", 0.0)])
def test_rotor_wake_in_the_step(vehicles, config, speed_ft_s):
    """Independent solution: with [interference] rotor_wake on, each rotor's download in the
    step (sorted elements, one centreline per depth) equals the survey's
    (hla_mj.analysis.interference.survey: element by element with wake_velocity_at, itself
    checked against the wake-area-fraction estimate in tests/test_interference.py), to 1e-9;
    the air at the propeller hubs and the tail panels moves down by the sum of the wakes'
    velocities there (wake_velocity_at), the load at the c.v. adds the download and its
    moment; no other point's velocity changes."""
    from hla_mj.analysis.interference import survey
    from hla_mj.forces import rotor_wake as rw
    v, _ = vehicles
    vw = v.with_overrides({"interference": {"rotor_wake": True}})
    a, b = Airship(v, config), Airship(vw, config)
    try:
        op = trim(a, speed=speed_ft_s * units.FT)
        va, _ = _state_at(a, op)
        vb, _ = _state_at(b, op)
        U = b._forces.out
        sv = survey(v, op)
        expect = sv.lpu_download + sv.hull_download
        assert np.allclose(U.wake_download, expect, rtol=1e-9, atol=1e-9)
        if speed_ft_s == 0.0:
            # in hover each LPU's nacelle and strut sit in its own wake: 3-4 % of the thrust
            assert np.all(U.wake_download > 0.02 * op.rotor_thrust)
        hubs = a.points_b[3:7]
        vi = np.array([U.rotor[i].induced_inflow_ratio for i in range(4)]) * v.components["rotor"].tip_speed
        R = v.components["rotor"].radius
        for k in (1, 2, 7, 8, 9, 10):
            w = sum(rw.wake_velocity_at(*a.points_b[k], *hubs[i], *va[3 + i], vi[i], R) for i in range(4))
            assert vb[k, 2] == pytest.approx(va[k, 2] - w, abs=1e-9)
            assert np.array_equal(vb[k, :2], va[k, :2])
        assert np.array_equal(vb[[0, 3, 4, 5, 6]], va[[0, 3, 4, 5, 6]])
        if speed_ft_s == 0.0:
            assert np.all(U.wake_velocity[7:11] > 5.0)     # the propellers sit in the wakes
        F0a, F0b = np.array(a._forces.out.force_b[0]), np.array(U.force_b[0])
        assert F0b[2] - F0a[2] == pytest.approx(U.wake_download.sum(), rel=1e-9)
    finally:
        a.close()
        b.close()
