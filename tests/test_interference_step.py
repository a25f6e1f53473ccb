"""The hull's potential flow in the compiled step ([interference] hull_flow, issue 27).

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
    return v, v.with_overrides({"interference": {"enabled": True}})


def _state_at(ship, op):
    op.apply(ship)
    mujoco.mj_forward(ship.model, ship.data)
    return (np.array(ship._forces.out.v_rel_b[:11]), ship.data.qacc.copy())


def test_default_is_off_and_unchanged(vehicles):
    """Default off; a vehicle whose table says enabled = false steps exactly as one without
    the table (the same accelerations, bit for bit)."""
    v, _ = vehicles
    assert not v.components["interference"].hull_flow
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
