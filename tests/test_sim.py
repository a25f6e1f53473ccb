"""The MuJoCo adapter: one owner per force, added mass in the same step, scenes."""
import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.core.frames import R_from_euler, S
from hla_mj.vehicle.mjcf import build_model

CONFIGS = ("unloaded", "loaded", "slung", "payload-only")


#: The hull's own apparent mass only (the tail panels', container's and rotor discs' off):
#: diagonal at the c.v., the closed forms below are the hull's.
HULL_ONLY = {"added_mass": {"tail": False, "payload": False, "rotor_disc_factor": 0.0}}


@pytest.fixture(scope="module")
def centred(vehicle):
    """The vehicle with its c.g. moved onto the c.v. (hull c.g. and LPUs on the axis, the
    LPUs moved out so their discs clear the hull's equator), so that a force at the c.v.
    produces no moment about the c.g.; the hull's apparent mass only (HULL_ONLY)."""
    return vehicle.with_overrides({"hull": {"cg_below_cv_ft": 0.0},
                                   "lpu": {"z_ft": [0.0] * 4, "y_ft": [85.0, -85.0, -85.0, 85.0]},
                                   **HULL_ONLY})


@pytest.mark.parametrize("config", CONFIGS)
def test_fluid_model_off(vehicle, config):
    """One owner per effect: MuJoCo's fluid model is off (density 0, viscosity 0) in
    every configuration, and no MuJoCo passive element competes with the callbacks."""
    m = build_model(vehicle, config)
    assert m.opt.density == 0.0 and m.opt.viscosity == 0.0
    assert not np.any(m.tendon_stiffness) and not np.any(m.tendon_damping)
    assert not np.any(m.dof_damping) and not np.any(m.jnt_stiffness)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_added_mass_acts_in_first_step(centred, axis):
    """Closed form: a body-axis force F on the neutrally buoyant hull (gravity and
    buoyancy off) at a rotated attitude accelerates it by F / (m + m_added) along that
    body axis within the first step: axial with k1, transverse with k2."""
    ship = Airship(centred, "unloaded", aero=False, rotors=False, buoyancy=False)
    try:
        ship.model.opt.gravity[:] = 0.0
        ship.set_flight_state(phi=0.3, theta=0.4, psi=0.7)
        F_b = np.zeros(3)
        F_b[axis] = 1.0e5                                  # N, paper body axes
        R_eb = R_from_euler(0.3, 0.4, 0.7)
        F_world_mj = S @ (R_eb @ F_b)
        hull = ship.hull_id
        ship.data.xfrc_applied[hull, :3] = F_world_mj
        mp = ship.mass_properties()
        m_added = ship.vehicle.added_mass["diag"][axis]
        expected = 1.0e5 / (mp["mass"] + m_added)
        # Applied at the c.g. = c.v.: xfrc acts at the body's c.o.m.; put the hull's there.
        ship.forward()
        a_world = ship.data.qacc[ship.hull_dof:ship.hull_dof + 3]
        a_b = R_eb.T @ (S @ a_world)
        assert a_b[axis] == pytest.approx(expected, rel=1e-6)
        others = [i for i in range(3) if i != axis]
        assert np.abs(a_b[others]).max() < 1e-6 * expected
        # and the first step's velocity change is a dt (not lagged)
        v0 = ship.data.qvel[0:3].copy()
        ship.step()
        dv_b = R_eb.T @ (S @ (ship.data.qvel[0:3] - v0))
        assert dv_b[axis] == pytest.approx(expected * ship.model.opt.timestep, rel=1e-3)
    finally:
        ship.close()


def test_munk_moment_sign_and_size(centred):
    """Closed form: translating at incidence (u, w) with no rotation, the hull feels the
    Munk moment (m33 - m11) u w, nose-up for positive alpha; the pitch acceleration equals
    it over the pitch inertia plus the added inertia."""
    ship = Airship(centred, "unloaded", aero=False, rotors=False, buoyancy=False)
    try:
        ship.model.opt.gravity[:] = 0.0
        u, w = 13.0, 2.0
        ship.set_flight_state(u=u, w=w)
        am = ship.vehicle.added_mass["diag"]
        munk = (am[2] - am[0]) * u * w
        I_yy = ship.mass_properties()["inertia_b"][1, 1]
        qdot = -ship.data.qacc[ship.hull_dof + 4]            # MuJoCo y is left: q = -wy
        assert munk > 0
        assert qdot == pytest.approx(munk / (I_yy + am[4]), rel=1e-6)
    finally:
        ship.close()


def test_added_mass_in_linearization(centred):
    """Closed form: mjd_transitionFD sees the added mass in the same step. For the hull
    translating at u (no other force), d(qdot)/dw is the Munk derivative
    (m33 - m11) u / (I_yy + i55), the added inertia in the denominator; and the axial
    velocity persists (no lagged-force artefact: A's u-row is the identity)."""
    ship = Airship(centred, "unloaded", aero=False, rotors=False, buoyancy=False)
    try:
        ship.model.opt.gravity[:] = 0.0
        u = 10.0
        ship.set_flight_state(u=u)
        from hla_mj.analysis.linearize import continuous_jacobians
        m, d = ship.model, ship.data
        A, B = continuous_jacobians(m, d)
        am = ship.vehicle.added_mass["diag"]
        I_yy = ship.mass_properties()["inertia_b"][1, 1]
        nv = m.nv
        # MuJoCo axes at zero attitude: qvel[2] = -w, qvel[4] = -q.
        expected = (am[2] - am[0]) * u / (I_yy + am[4])
        assert A[nv + 4, nv + 2] == pytest.approx(expected, rel=1e-4)
        assert A[nv + 0, nv + 0] == pytest.approx(0.0, abs=1e-7)
        assert np.allclose(B[:, :22], 0.0, atol=1e-9)   # forces off: commands do nothing
    finally:
        ship.close()


@pytest.mark.parametrize("config", CONFIGS)
def test_every_scene_steps_30s_without_warning(vehicle, config):
    """Every scene (each configuration) steps 30 s with aerodynamics, rotors, buoyancy,
    added mass and cables on, and MuJoCo raises no warning."""
    from hla_mj.analysis.trim import trim
    ship = Airship(vehicle, config)
    try:
        try:
            trim(ship, speed=44.0 * units.FT)
        except Exception:
            pass  # an untrimmed start still must not warn
        ship.data.time = 0.0
        ship.step(int(round(30.0 / ship.model.opt.timestep)))
        assert ship.data.time == pytest.approx(30.0)
        assert all(w.number == 0 for w in ship.data.warning), [w.number for w in ship.data.warning]
        assert np.all(np.isfinite(ship.data.qpos))
    finally:
        ship.close()


def test_two_vehicles_in_one_process(vehicle):
    """No global state forbids many vehicles: two Airships with different loading step
    side by side, each with its own forces."""
    a = Airship(vehicle, "unloaded")
    b = Airship(vehicle, "loaded")
    try:
        for s in (a, b):
            s.step(10)
        wa = a.data.qacc[2]
        wb = b.data.qacc[2]
        assert wa != pytest.approx(wb)
    finally:
        a.close()
        b.close()


def test_gravity_does_not_act_on_added_mass(vehicle):
    """Closed form: level and at rest with rotors and aerodynamics off, the hull's vertical
    acceleration is (B - W) / (m + m33), B the gross lift and W the structural weight, m
    the inertial mass with the gas inside the envelope: the added mass resists the
    acceleration but weighs nothing (the hull's own apparent mass, at the c.v.)."""
    vehicle = vehicle.with_overrides(HULL_ONLY)
    ship = Airship(vehicle, "unloaded", aero=False, rotors=False)
    try:
        ship.forward()
        m = ship.mass_properties()["mass"]                  # includes the gas in the envelope
        W = (m - vehicle.gas_mass) * vehicle.g              # structure and systems, gas excluded
        expected_up = (vehicle.buoyancy - W) / (m + vehicle.added_mass["m33"])
        assert ship.data.qacc[ship.hull_dof + 2] == pytest.approx(expected_up, rel=1e-9)
    finally:
        ship.close()


@pytest.mark.parametrize("phi_deg", [5.0, 20.0])
def test_metacentric_moment_hand_calculation(vehicle, phi_deg):
    """Closed form: rolled by phi at rest (added mass, rotors and aerodynamics off), the
    displaced air's weight D at the c.v., a height h above the c.g. (of all the mass, the
    gas in the envelope included), gives the restoring moment -D h sin(phi) about the
    c.g.: I_xx(cg) dp/dt equals it."""
    ship = Airship(vehicle, "unloaded", aero=False, rotors=False, added_mass=False)
    try:
        phi = np.radians(phi_deg)
        ship.set_flight_state(phi=phi)
        mp = ship.mass_properties()
        h = mp["cg_b"][2]                      # c.g. below the c.v., m
        I = mp["inertia_b"]
        pdot = ship.data.qacc[ship.hull_dof + 3]   # body x, same in both axis sets
        qdot = -ship.data.qacc[ship.hull_dof + 4]
        rdot = -ship.data.qacc[ship.hull_dof + 5]
        M = I @ np.array([pdot, qdot, rdot])
        assert M[0] == pytest.approx(-vehicle.displaced_air_weight * h * np.sin(phi), rel=1e-9)
        assert abs(M[1]) < 1e-9 * abs(M[0]) and abs(M[2]) < 1e-6 * abs(M[0])
    finally:
        ship.close()


def test_wind_field_hits_tail_alone(vehicle):
    """The wind field is evaluated at each component's own point: a disturbance that
    applies to the tail changes the tail panels' relative airspeed and loads only."""
    from hla_mj.atmosphere.wind import WindField

    class TailDowndraft:
        applies_to = frozenset({"tail"})

        def __call__(self, t, points_e):
            out = np.zeros_like(points_e)
            out[:, 2] = 1.5                      # m/s down (earth z down)
            return out

    ship = Airship(vehicle, "unloaded")
    try:
        ship.set_flight_state(u=13.4)
        ship.forward()
        v0 = ship.loads.v_rel_b.copy()
        f0 = ship.loads.force_b.copy()
        with pytest.warns(RuntimeWarning, match="TailDowndraft"):   # a Python disturbance:
            ship.set_wind(WindField(disturbances=[TailDowndraft()]))  # the reference path
        ship.forward()
        dv = ship.loads.v_rel_b - v0
        df = np.abs(ship.loads.force_b - f0).sum(1)
        assert dv[1:3, 2] == pytest.approx([-1.5, -1.5])     # tail sees the air moving down
        assert np.all(dv[[0, *range(3, dv.shape[0])]] == 0.0)
        assert df[1:3].min() > 0 and np.all(df[[0, *range(3, df.shape[0])]] == 0.0)
    finally:
        ship.close()
