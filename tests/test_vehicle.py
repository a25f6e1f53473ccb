"""The vehicle definition: Table 1 values, derived quantities, validation."""
import math

import numpy as np
import pytest

from hla_mj import ParameterError, units
from hla_mj.analysis.info import vehicle_info
from hla_mj.paper.published import published

T1 = published()["table1"]


@pytest.mark.parametrize("config,weight", [("unloaded", T1["composite_weight_unloaded_lb"]),
                                           ("loaded", T1["composite_weight_loaded_lb"]),
                                           ("slung", T1["composite_weight_loaded_lb"])])
def test_composite_weights_table1(vehicle, config, weight):
    """Published value (Table 1): composite weight 125,000 lb unloaded, 165,000 lb loaded,
    summed by MuJoCo from the bodies the model builds."""
    info = vehicle_info(vehicle, config, performance=False)
    assert info["weight_lb"] == pytest.approx(weight, rel=1e-7)   # g rounded to 32.174049 ft/s^2


def test_table1_geometry(vehicle):
    """Published values (Table 1): hull length, diameter, volume, weight; rotor and
    propeller diameters; LPU weight and engine power, as loaded and converted."""
    assert vehicle.hull_length / units.FT == pytest.approx(T1["hull_length_ft"])
    assert vehicle.hull_diameter / units.FT == pytest.approx(T1["hull_diameter_ft"])
    assert vehicle.hull_volume / units.FT3 == pytest.approx(T1["hull_volume_ft3"])
    systems = vehicle.toml["hull"]["systems_weight_lb"]
    # Table 1's hull weight holds the gas inside the envelope: structure plus the derived gas.
    assert ((vehicle.hull_mass + vehicle.gas_mass) * vehicle.g / units.LBF
            == pytest.approx(T1["hull_weight_lb"] + systems))
    assert systems < 0.002 * T1["composite_weight_unloaded_lb"]   # only Table 1's rounding gap
    assert vehicle.components["rotor"].diameter / units.FT == pytest.approx(T1["rotor_diameter_ft"])
    assert vehicle.components["propeller"].diameter / units.FT == pytest.approx(T1["propeller_diameter_ft"])
    assert vehicle.lpu.mass * vehicle.g / units.LBF == pytest.approx(T1["lpu_weight_lb"])
    assert vehicle.lpu.engine_power / units.HP == pytest.approx(T1["engine_power_hp"])
    assert vehicle.components["tail"].panel_area * 2 / units.FT2 == pytest.approx(T1["tail_area_ft2"])


def test_buoyancy_hand_calculation(vehicle):
    """Closed form: gross lift = (rho_air - rho_He) g V and displaced air weight rho g V,
    by hand in slug/ft^3 and ft^3; with Table 1's weights holding the gas, the buoyancy
    ratio is rho g V / 125,000 lb, below 1 unloaded (the paper: rotor lift needed even
    unloaded), and the static heaviness 125,000 lb - rho g V."""
    lift_lb = (0.0023769 - 0.000328) * 32.174049 * 1.5e6
    air_lb = 0.0023769 * 32.174049 * 1.5e6
    assert vehicle.buoyancy / units.LBF == pytest.approx(lift_lb, rel=1e-6)
    assert vehicle.displaced_air_weight / units.LBF == pytest.approx(air_lb, rel=1e-6)
    info = vehicle_info(vehicle, "unloaded", performance=False)
    assert info["buoyancy_ratio"] == pytest.approx(air_lb / 125000.0, rel=1e-6)
    assert info["static_heaviness_lb"] == pytest.approx(125000.0 - air_lb, rel=1e-6)
    assert 0.5 < info["buoyancy_ratio"] < 1.0


def test_lamb_coefficients_closed_form():
    """Closed form (Lamb, sec. 373): a sphere has k1 = k2 = 1/2 and k' = 0 in the limit;
    a fineness-2.33 spheroid has k1 0.17, k2 0.74, k' 0.33 (tabulated, e.g. Munk 1924)."""
    from hla_mj.forces.added_mass import lamb_coefficients
    k1, k2, kp = lamb_coefficients(1.0001)
    assert k1 == pytest.approx(0.5, abs=1e-3) and k2 == pytest.approx(0.5, abs=1e-3)
    assert kp == pytest.approx(0.0, abs=1e-3)
    k1, k2, kp = lamb_coefficients(240.0 / 103.0)
    assert (k1, k2, kp) == pytest.approx((0.172, 0.744, 0.325), abs=2e-3)
    # Slender limit: k1 -> 0, k2 -> 1.
    k1, k2, _ = lamb_coefficients(50.0)
    assert k1 < 0.01 and k2 > 0.99


def test_added_mass_about_vehicle_mass(vehicle):
    """Regression on the derivation: the transverse added mass (k2 rho V) is of the order
    of the vehicle's own mass (the issue's premise), computed from Lamb's k2."""
    info = vehicle_info(vehicle, "unloaded", performance=False)
    am = info["added_mass"]
    assert am["m22_slug"] == pytest.approx(am["k2"] * 0.0023769 * 1.5e6, rel=1e-6)
    assert 0.4 < am["transverse_to_vehicle_mass"] < 1.2


def test_cv_above_cg(vehicle):
    """Regression: the c.g. lies below the c.v. in every configuration (metacentric
    stability), lower when loaded; the c.v. is at mid-length of the symmetric hull."""
    un = vehicle_info(vehicle, "unloaded", performance=False)
    lo = vehicle_info(vehicle, "loaded", performance=False)
    assert un["cv_ft"] == pytest.approx([-120.0, 0.0, 0.0])
    assert 0.0 < un["cv_above_cg_ft"] < lo["cv_above_cg_ft"]


def test_structure_and_gas_are_separate_inputs(vehicle):
    """Closed form (issue 29): the hull's mass is hull.structure_weight_lb plus the systems, the
    gas's is (rho_gas fill + rho_air (1 - fill)) V, derived, never an input; structure, systems,
    gas and LPUs sum to Table 1's 125,000 lb; the old pair hull.weight_lb +
    buoyancy.hull_weight_includes_gas (one name, two meanings) is refused naming the key that
    replaced it and the value to write; a structure lighter than nothing is refused."""
    h, b = vehicle.toml["hull"], vehicle.toml["buoyancy"]
    assert vehicle.hull_mass == pytest.approx((h["structure_weight_lb"] + h["systems_weight_lb"]) * units.LBM,
                                              rel=1e-15)
    gas = (b["gas_density_slug_ft3"] * b["gas_fill_fraction"]
           + vehicle.toml["environment"]["air_density_slug_ft3"] * (1 - b["gas_fill_fraction"])) * h["volume_ft3"]
    assert vehicle.gas_mass == pytest.approx(gas * units.SLUG, rel=1e-12)
    m_un = vehicle.hull_mass + vehicle.gas_mass + 4 * vehicle.lpu.mass
    assert vehicle.reported_weight(m_un) / units.LBF == pytest.approx(125000.0, rel=1e-7)
    for old in ({"hull": {"weight_lb": 88900.0}}, {"buoyancy": {"hull_weight_includes_gas": True}}):
        with pytest.raises(ParameterError, match=r"replaced by hull\.structure_weight_lb"):
            vehicle.with_overrides(old)
    with pytest.raises(ParameterError, match=r"structure_weight_lb = 73070\.368"):
        vehicle.with_overrides({"hull": {"weight_lb": 88900.0}, "buoyancy": {"hull_weight_includes_gas": True}})


@pytest.mark.parametrize("table,key,value,needle", [
    ("hull", "length_ft", "long", "hull.length_ft"),
    ("hull", "diameter_ft", float("nan"), "hull.diameter_ft"),
    ("hull", "structure_weight_lb", -5.0, "hull.structure_weight_lb"),
    ("rotor", "solidity", 2.0, "rotor.solidity"),
    ("buoyancy", "gas_fill_fraction", 1.5, "buoyancy.gas_fill_fraction"),
    ("payload.sling", "stiffness_lb_ft", float("inf"), "payload.sling.stiffness_lb_ft"),
    ("lpu", "x_ft", [1.0, 2.0], "lpu.x_ft"),
    ("tail", "dihedral_deg", 120.0, "tail.dihedral_deg"),
])
def test_bad_field_names_field_and_range(vehicle, table, key, value, needle):
    """Validation: a non-numeric, non-finite or out-of-range field is an error naming the
    field (and, for numbers, the accepted range)."""
    with pytest.raises(ParameterError) as e:
        vehicle.with_overrides({table: {key: value}})
    msg = str(e.value)
    assert needle in msg
    if isinstance(value, float) and math.isfinite(value):
        assert "range" in msg


def test_missing_field_is_named(vehicle):
    """Validation: a missing field is an error naming it."""
    import copy
    from hla_mj.vehicle.definition import vehicle_from_dict
    raw = copy.deepcopy(dict(vehicle.toml))
    del raw["hull"]["volume_ft3"]
    with pytest.raises(ParameterError, match=r"hull\.volume_ft3: missing"):
        vehicle_from_dict(raw, vehicle.path)


def test_changed_parameter_changes_model(vehicle):
    """The MJCF is built from the vehicle file: a changed LPU weight changes MuJoCo's mass."""
    from hla_mj.vehicle.mjcf import build_model
    m0 = build_model(vehicle, "unloaded")
    v2 = vehicle.with_overrides({"lpu": {"weight_lb": 10000.0}})
    m1 = build_model(v2, "unloaded")
    lpu = m0.body("lpu1").id
    assert m1.body_mass[lpu] / m0.body_mass[lpu] == pytest.approx(10000.0 / 9000.0)


def test_sling_rest_lengths_hold_payload(vehicle):
    """Closed form (statics): the derived cable tensions balance the payload weight, so
    the nominal pose is an equilibrium of the cables."""
    sl = vehicle.payload.sling
    W = vehicle.payload.mass * vehicle.g
    assert np.all(sl.static_tension > 0)
    assert np.all(sl.rest_length > 0)
    # Vertical components add up to the weight.
    from hla_mj.vehicle.definition import _rot_y
    attach = vehicle.payload.cg_b + sl.payload_points_p @ _rot_y(vehicle.payload.pitch).T
    e = sl.hull_points_b - attach
    e /= np.linalg.norm(e, axis=1)[:, None]
    assert -(sl.static_tension @ e)[2] == pytest.approx(W, rel=1e-9)
    assert (sl.static_tension @ e)[0] == pytest.approx(0.0, abs=1e-6 * W)


def test_ground_contact_runs_take_the_ground_step(vehicle):
    """The vehicle file's two steps (issue 18's study): free flight at [simulation]
    timestep_s, a run with ground contact (and a moored one) at [ground] timestep_s; a
    contact time constant under two of those steps is refused naming both fields."""
    from hla_mj import Airship
    assert vehicle.timestep == 0.025 and vehicle.toml["ground"]["timestep_s"] == 0.01
    for kw, dt in (({"config": "slung"}, 0.025), ({"config": "slung", "ground_contact": True}, 0.01),
                   ({"config": "moored"}, 0.01)):
        ship = Airship(vehicle, **kw)
        try:
            assert ship.model.opt.timestep == dt, kw
        finally:
            ship.close()
    with pytest.raises(ParameterError, match=r"contact_time_constant_s.*ground\.timestep_s = 0\.02 s"):
        Airship(vehicle.with_overrides({"ground": {"timestep_s": 0.02}}), "slung", ground_contact=True)
