"""The hull's running structural loads (hla_mj.forces.hull_stations), written by the step.

Closed forms and independent solutions:
- the free-free beam in equilibrium: zero shear, moment, axial force and torsion at both
  ends (nose: nothing forward of it; tail: every load, inertia included), at trim and in a
  manoeuvre, the accelerations being MuJoCo's own ``qacc`` (its mass matrix with the
  apparent mass and its bias forces);
- the rigid bodies' mass matrix of the station model equals MuJoCo's (apparent mass off:
  no reaction is left over);
- buoyancy, weight and inertia alone (aerodynamics, rotors, apparent mass off, at rest):
  the shear and bending moment at every station equal the continuous beam's closed form,
  integrated here independently (scipy's adaptive quadrature of the hull's meridian);
- symmetry: in symmetric flight the lateral loads vanish at every station, and a mirrored
  sideslip mirrors them;
- the mechanical energy by component against Airship.mechanical_energy and closed forms.
"""
import mujoco
import numpy as np
import pytest
from scipy.integrate import quad

from hla_mj.core import units
from hla_mj.core.geometry import hull_radius
from hla_mj.forces.hull_stations import COMPONENTS, QUANTITIES
from hla_mj.simulation.airship import Airship

FLIP = np.array([1.0, -1.0, -1.0])


def _evaluate(ship):
    """One evaluation with the station loads on; returns (loads (comp, cut, 6), relief)."""
    L = np.array(ship.hull_station_loads())
    return L, np.array(ship._forces.out.hull_relief)


def _mj_accel(ship):
    d, a = ship.data, ship.hull_dof
    R = d.xmat[ship.hull_id].reshape(3, 3)
    return np.concatenate([(R.T @ d.qacc[a:a + 3]) * FLIP, d.qacc[a + 3:a + 6] * FLIP])


@pytest.fixture(scope="module")
def slung():
    from hla_mj.analysis.trim import trim
    ship = Airship(config="slung")
    trim(ship, speed=44.0 * units.FT)
    yield ship
    ship.close()


def _closes(L, tol=1e-9, nose=True, common=False):
    tot = L[-1]
    if nose:
        assert np.array_equal(tot[0], np.zeros(6))                   # the nose
    scale = np.abs(tot).max(axis=0)
    if common:          # forces to the largest force, moments to the largest moment
        scale = np.repeat([scale[:3].max(), scale[3:].max()], 3)
    assert np.all(np.abs(tot[-1]) <= tol * np.maximum(scale, 1.0)), (tot[-1], scale)
    # the components add up to the total at every station
    assert np.allclose(L[:-1].sum(axis=0), tot, rtol=0.0, atol=1e-9 * scale.max())


def test_free_free_ends_at_trim_and_in_a_manoeuvre(slung):
    """Closed form: the free-free hull in dynamic equilibrium (inertia relief with MuJoCo's
    own accelerations) carries nothing at its ends; at trim (accelerations ~0) and in a
    manoeuvre (rates, control steps and a stretched sling: large accelerations, the
    d'Alembert and apparent-mass loads included); the accelerations used are MuJoCo's
    ``qacc``."""
    ship = slung
    d = ship.data
    q0, v0, c0 = d.qpos.copy(), d.qvel.copy(), d.ctrl.copy()
    try:
        L, rel = _evaluate(ship)
        _closes(L)
        assert np.allclose(rel[:6], _mj_accel(ship), rtol=0, atol=1e-9)
        a = ship.hull_dof
        d.qvel[a + 3:a + 6] += [0.02, 0.03, -0.025]
        d.qvel[a:a + 3] += [0.5, -1.0, 0.8]
        d.ctrl[:6] += [0.05, -0.04, 0.1, 0.03, -0.06, 0.05]
        d.qpos[ship.payload_dof + 2] -= 0.3                             # the sling stretched
        mujoco.mj_forward(ship.model, d)
        L, rel = _evaluate(ship)
        _closes(L)
        acc = _mj_accel(ship)
        assert np.abs(acc).max() > 0.05
        assert np.allclose(rel[:6], acc, rtol=1e-9, atol=1e-12)
        # the inertia component is not small here: the ends close because it is there
        ci = COMPONENTS.index("inertia")
        assert np.abs(L[ci, :, 4]).max() > 0.1 * np.abs(L[-1, :, 4]).max()
    finally:
        d.qpos[:], d.qvel[:], d.ctrl[:] = q0, v0, c0
        mujoco.mj_forward(ship.model, d)


def test_rigid_mass_matrix_is_mujocos():
    """Independent solution: the station model's rigid-body mass matrix (its bodies' mass,
    c.g. and inertia) is MuJoCo's, so with the apparent mass off no reaction is left over
    (the reaction is M_rigid qacc - (qfrc_passive - qfrc_bias))."""
    ship = Airship(config="slung", added_mass=False)
    try:
        d = ship.data
        a = ship.hull_dof
        d.qvel[a:a + 6] = [3.0, -1.0, 0.5, 0.02, -0.03, 0.04]
        _, rel = _evaluate(ship)
        W = ship._forces.block.hull_stations.mass * 9.81
        assert np.abs(rel[6:9]).max() <= 1e-9 * W
        assert np.abs(rel[9:12]).max() <= 1e-9 * W * 36.0
        assert np.abs(rel[:6]).max() > 1e-3
    finally:
        ship.close()


def test_buoyancy_weight_and_inertia_closed_form():
    """Closed form: at rest, with aerodynamics, rotors and apparent mass off, the hull is
    loaded by its buoyancy (in proportion to the section area), the weights (the structure
    as its shell, the gas as its volume, the LPUs at their c.g.) and the uniform d'Alembert
    load of the heaviness' acceleration a = (W - B) / m; the shear V_z(s) and bending M_y(s)
    at each station are the integrals of these from the nose, computed here with scipy's
    adaptive quadrature of the meridian."""
    ship = Airship(config="unloaded", aero=False, rotors=False, added_mass=False)
    try:
        L, rel = _evaluate(ship)
        st = ship._forces.block.hull_stations
        hp = ship._hull_p
        Ln, D, ex = hp.length, hp.diameter, hp.profile_exponent
        g = 9.80665
        m = st.mass
        B = ship.static_lift
        acc = (m * g - B) / m                                   # down
        assert np.allclose(rel[:6], [0, 0, acc, 0, 0, 0], atol=1e-9 * g)
        half = 0.5 * Ln

        def r(x):
            return float(hull_radius(half - x, Ln, D, ex))
        vol = quad(lambda x: np.pi * r(x) ** 2, -half, half, limit=200)[0]
        per = quad(lambda x: 2.0 * r(x), -half, half, limit=200)[0]
        n = int(st.count)
        # mass per unit length: the shell's and the gas's; the point bodies
        shell = [b for b in range(int(st.n_bodies)) if st.body_shape[b] == 1.0]
        gas = [b for b in range(int(st.n_bodies)) if st.body_shape[b] == 2.0]
        pts = [b for b in range(int(st.n_bodies)) if st.body_shape[b] == 0.0]
        m_shell = sum(st.body_mass[b] for b in shell)
        m_gas = sum(st.body_mass[b] for b in gas)

        def q(x):                                               # net load per length, z down
            return (-B * np.pi * r(x) ** 2 / vol + (g - acc) * (m_shell * 2.0 * r(x) / per
                                                                + m_gas * np.pi * r(x) ** 2 / vol))
        for k in range(n):
            xs = st.x_cut[k]
            V = quad(q, xs, half, limit=200)[0]
            M = -quad(lambda x: (x - xs) * q(x), xs, half, limit=200)[0]
            for b in pts:
                xb = st.body_cg[b, 0]
                if xb > xs:
                    V += st.body_mass[b] * (g - acc)
                    M -= (xb - xs) * st.body_mass[b] * (g - acc)
            assert L[-1, k, 2] == pytest.approx(V, abs=2e-6 * B)
            assert L[-1, k, 4] == pytest.approx(M, abs=2e-6 * B * half)
        # nothing lateral, no axial force, no torsion
        assert np.abs(L[-1][:, [0, 1, 3, 5]]).max() <= 1e-9 * B
    finally:
        ship.close()


def test_symmetry():
    """Symmetry: in symmetric flight (rotors off, no sideslip, wings level) the lateral
    loads (V_y, T, M_z) vanish at every station; a sideslip and its mirror give mirrored
    lateral and equal longitudinal loads."""
    ship = Airship(config="unloaded", rotors=False)
    try:
        d = ship.data
        a = ship.hull_dof
        d.qvel[a:a + 6] = [12.0, 0.0, -0.5, 0.0, 0.01, 0.0]
        L, _ = _evaluate(ship)
        scale = np.abs(L[-1]).max()
        lat = [QUANTITIES.index(k) for k in ("shear_y", "torsion", "bending_n")]
        assert np.abs(L[:, :, lat]).max() <= 1e-9 * scale
        d.qvel[a:a + 6] = [12.0, 2.0, -0.5, 0.01, 0.01, 0.02]
        L1, _ = _evaluate(ship)
        d.qvel[a:a + 6] = [12.0, -2.0, -0.5, -0.01, 0.01, -0.02]
        L2, _ = _evaluate(ship)
        lon = [QUANTITIES.index(k) for k in ("axial", "shear_z", "bending_m")]
        s1 = np.abs(L1).max()
        assert np.abs(L1[:, :, lat]).max() > 1e-3 * s1
        assert np.allclose(L1[:, :, lat], -L2[:, :, lat], rtol=0, atol=1e-9 * s1)
        assert np.allclose(L1[:, :, lon], L2[:, :, lon], rtol=0, atol=1e-9 * s1)
    finally:
        ship.close()


def test_channels_documented():
    """Regression: the slung vehicle has over 1000 channels, every one with a unit and a
    description; the station groups select the running loads."""
    from hla_mj.experiments.recorder import Catalogue
    ship = Airship(config="slung")
    try:
        cat = Catalogue(ship)
        assert len(cat) > 1000
        assert all(c.unit and c.description for c in cat.channels.values())
        sel = cat.select(["hull_stations"])
        assert len(sel) == 1 + 21 * 6 and "hull_st10_bending_m_ft_lb" in sel
        assert "hull_st10_inertia_bending_m_ft_lb" in cat.select(["hull_station_components"])
    finally:
        ship.close()


def test_energy_by_component(slung):
    """Independent solution: the energy channels' kinetic and potential parts sum to
    Airship.mechanical_energy (0.5 qvel^T (M + A) qvel + sum m g z - B z_cv, from MuJoCo's full
    mass matrix), the sling's elastic energy is sum k (L - L0)^2 / 2 of the stretched cables
    (closed form), and the apparent mass's kinetic energy vanishes with the apparent mass off."""
    ship = slung
    d = ship.data
    q0, v0 = d.qpos.copy(), d.qvel.copy()
    try:
        a = ship.hull_dof
        d.qvel[a:a + 6] += [1.0, -0.5, 0.3, 0.01, -0.02, 0.015]
        d.qvel[ship.payload_dof:ship.payload_dof + 3] += [0.2, 0.1, -0.3]
        d.qpos[ship.payload_dof + 2] -= 0.2
        ship.hull_station_loads()
        E = np.array(ship._forces.out.energy)
        assert E[8] == pytest.approx(E[:8].sum(), rel=1e-12)
        ref = ship.mechanical_energy()
        assert E[8] - E[6] - E[7] == pytest.approx(ref, rel=1e-9, abs=1e-6 * abs(E[2]))
        sl = ship.vehicle.payload.sling
        s = d.ten_length[ship.cable_ids] - np.broadcast_to(sl.rest_length, len(ship.cable_ids))
        k = np.broadcast_to(sl.stiffness, len(ship.cable_ids))
        assert E[7] == pytest.approx(float(np.sum(0.5 * k * np.clip(s, 0.0, None) ** 2)), rel=1e-12)
        assert E[7] > 0.0 and E[1] > 0.0 and E[0] > 0.0 and E[4] > 0.0
    finally:
        d.qpos[:], d.qvel[:] = q0, v0
        mujoco.mj_forward(ship.model, d)
    other = Airship(config="slung", added_mass=False)
    try:
        other.data.qvel[other.hull_dof:other.hull_dof + 6] = [3.0, -1.0, 0.5, 0.02, -0.03, 0.04]
        other.hull_station_loads()
        E = np.array(other._forces.out.energy)
        assert abs(E[1]) <= 1e-9 * E[0]
    finally:
        other.close()


def test_moored_hull_closes_with_the_mast_load():
    """Closed form: the moored hull, riding its mast in a 30 ft/s wind with a yaw rate and a
    pitch offset (large constrained accelerations), is a free-free beam again once the mast's
    force at the nose fitting and the constrained accelerations (MuJoCo's qacc, the mast's
    share of it in the inertia and apparent-mass terms) are in: the constraint component is the
    mast's force aft of the fitting, the tail carries nothing, the components adding up; without the constraints' part the tail does not close (the mast
    load is thousands of lb), and the accelerations used are MuJoCo's constrained qacc."""
    from hla_mj.analysis.mooring import moored_operating_point
    from hla_mj.analysis.trim import TrimCondition
    ship = Airship(config="moored")
    try:
        pt = moored_operating_point(ship, TrimCondition(wind_speed=30.0 * units.FT, wind_from=0.0))
        pt.apply(ship)
        d, a = ship.data, ship.hull_dof
        d.qvel[a + 3:a + 6] += [0.01, -0.02, 0.03]
        mujoco.mj_forward(ship.model, d)
        assert np.linalg.norm(ship.mast_force()) > 1000.0 * units.LBF
        raw = np.array(ship.hull_station_loads(constraints=False))   # before the constraints' part
        raw_rel = np.array(ship._forces.out.hull_relief)
        L, rel = _evaluate(ship)
        # the constraint component is the mast's force (on the hull) from the fitting's cut aft;
        # a cut at or aft of the fitting (the nose cut, if the fitting is at the nose) carries it
        cc = COMPONENTS.index("constraint")
        F = ship.data.xmat[ship.hull_id].reshape(3, 3).T @ -ship.mast_force() * FLIP
        assert np.allclose(L[cc, -1, :3], F, rtol=1e-12)
        assert np.array_equal(L[-1, 0], np.zeros(6)) or np.allclose(L[-1, 0, :3], F, rtol=1e-12)
        _closes(L, nose=False)
        assert np.allclose(rel[:6], _mj_accel(ship), rtol=1e-9, atol=1e-12)
        # without the constraints' part: the loads of the unconstrained motion (another
        # free-free beam), not MuJoCo's
        scale = np.abs(L[-1]).max(axis=0)
        assert np.abs(raw_rel[:6] - _mj_accel(ship)).max() > 1e-3
        assert np.any(np.abs(raw[-1] - L[-1]).max(axis=0) > 1e-2 * scale)
        assert np.abs(L[cc, -1, 0:3]).max() > 1000.0 * units.LBF
    finally:
        ship.close()


def test_grounded_hull_closes_with_the_contact_forces():
    """Closed form: the unloaded ship let down onto the ground (ground contact on: its lowest
    parts 0.3 m into the ground, sinking at 0.5 m/s) closes at both ends with the contacts'
    forces at their points and the constrained accelerations; the contacts carry a load."""
    ship = Airship(config="unloaded", ground_contact=True)
    try:
        d = ship.data
        lo = None
        for h in np.arange(60.0, 0.0, -0.5):
            ship.set_flight_state(altitude_m=h)
            mujoco.mj_forward(ship.model, d)
            if d.ncon:
                lo = h
                break
        assert lo is not None
        ship.set_flight_state(w=0.5, altitude_m=lo - 0.3)      # sinking, pressed 0.3 m in
        mujoco.mj_forward(ship.model, d)
        assert d.ncon > 0
        L, rel = _evaluate(ship)
        _closes(L, common=True)         # symmetric: torsion and the lateral loads ~0
        assert np.allclose(rel[:6], _mj_accel(ship), rtol=1e-9, atol=1e-12)
        cc = COMPONENTS.index("constraint")
        assert np.abs(L[cc, -1, 2]).max() > 100.0
    finally:
        ship.close()
