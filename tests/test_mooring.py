"""The moored configuration: the mast's coupling, apparent mass under the constraint,
moored equilibria and modes, the weak link, bad mooring input."""
import mujoco
import numpy as np
import pytest

from hla_mj import Airship, ParameterError, units
from hla_mj.vehicle.mooring import load_mooring, mooring_from_dict
from mass_matrix import bare_mass_matrix

#: Time step for the time-domain checks: the slowest moored oscillations have
#: periods of 12 and 35 s (omega dt = 0.026 and 0.009 at 0.05 s, RK4 error
#: ~(omega dt)^4); the coupling's reference time constant is then clamped by
#: MuJoCo to 2 dt (it only sets how fast a drift off the masthead decays), and the
#: ground contact's (not touched in these runs) is set to 2 dt as [ground] requires.
DT = 0.05
#: With it the ground contact's time constant must be at least 2 dt ([ground] checks it).
COARSE = {"simulation": {"timestep_s": DT}, "ground": {"timestep_s": DT, "contact_time_constant_s": 2 * DT}}


@pytest.fixture(scope="module")
def coarse(vehicle):
    return vehicle.with_overrides(COARSE)


def _on_mast(ship, **attitude):
    """Set an attitude at rest (plus rates) and move the hull so its fitting is on the
    masthead, with the fitting's velocity zero (a consistent constrained state)."""
    ship.set_flight_state(**attitude)
    m, d = ship.model, ship.data
    d.qpos[0:3] += d.site("masthead").xpos - d.site("mooring_fitting").xpos
    mujoco.mj_kinematics(m, d)
    R = d.xmat[ship.hull_id].reshape(3, 3)
    w = R @ d.qvel[3:6]
    d.qvel[0:3] = -np.cross(w, d.site("mooring_fitting").xpos - d.xpos[ship.hull_id])
    mujoco.mj_forward(m, d)


def _pendulum_omegas(ship, added_mass=True):
    """Closed form: small oscillations about the masthead of a rigid body under its
    weight W at the c.g. and its static lift B at the c.v. (forces fixed in the world).
    Inertia about the masthead P (paper body axes): I_cg + m (|r_g|^2 1 - r_g r_g^T)
    plus the apparent mass's 6 x 6 about the c.v. moved to P (its rotational block there:
    M22 + [r_c]x^T M11 [r_c]x + the coupling terms). Stiffness (the
    second variation of -F.(R r) for each force F at r): (F.r) 1 - (F r^T + r F^T)/2.
    Returns the non-zero natural frequencies of I^-1 K, rad/s (yaw is neutral)."""
    v = ship.vehicle
    mp = ship.mass_properties()
    P = ship.mooring.fitting_b
    r_g, r_c = mp["cg_b"] - P, -P
    I = mp["inertia_b"] + mp["mass"] * (r_g @ r_g * np.eye(3) - np.outer(r_g, r_g))
    if added_mass:
        # the apparent mass about the c.v. (every body's, 6 x 6), moved to the masthead:
        # for a rotation about P its rotational block there
        from hla_mj.forces.apparent_mass_shape import transfer
        I = I + transfer(ship.apparent_mass_matrix(), r_c)[3:, 3:]
    W = mp["mass"] * v.g
    B = ship.static_lift
    K = np.zeros((3, 3))
    for F, r in ((np.array([0, 0, W]), r_g), (np.array([0, 0, -B]), r_c)):
        K += (F @ r) * np.eye(3) - 0.5 * (np.outer(F, r) + np.outer(r, F))
    lam = np.linalg.eigvals(np.linalg.solve(I, K)).real
    return np.sort(np.sqrt(lam[lam > 1e-9]))


def _measured_omega(ship, channel, t_end):
    ts, ys = [], []
    for _ in range(int(t_end / ship.model.opt.timestep)):
        ship.step(1)
        fs = ship.flight_state()
        ts.append(fs["t_s"])
        ys.append(fs[channel])
    ts, ys = np.array(ts), np.array(ys)
    i = np.flatnonzero(ys[:-1] * ys[1:] < 0)
    zc = ts[i] - ys[i] * (ts[i + 1] - ts[i]) / (ys[i + 1] - ys[i])
    return np.pi / np.mean(np.diff(zc))


@pytest.mark.parametrize("kernel", ["native", "python"])
def test_mujoco_solves_the_coupling_with_the_apparent_mass(vehicle, kernel):
    """Formulation (hla_mj.simulation.apparent_mass): off the masthead and moving, MuJoCo's
    accelerations are those of M + A with the coupling's force, (M + A) qacc = qfrc_smooth
    + J^T f (M from a scratch position stage, A = J_h^T M_A J_h), and its smooth
    acceleration is (M + A)^-1 qfrc_smooth, to round-off; the coupling is nearly hard:
    J qacc = aref to 1e-4 of J qacc_smooth - aref (MuJoCo's largest impedance)."""
    ship = Airship(vehicle, "moored", kernel=kernel)
    assert ship.kernel == kernel
    m, d = ship.model, ship.data
    ship.set_flight_state(theta=0.02, phi=0.01, q=0.01, r=0.003)    # off the masthead, moving
    assert d.nefc == 3 and d.ncon == 0
    MA = bare_mass_matrix(ship) + ship._update_A(d.xmat[ship.hull_id].reshape(3, 3))
    J = d.efc_J[:3 * m.nv].reshape(3, m.nv)
    scale = np.abs(d.qfrc_constraint).max()
    np.testing.assert_allclose(MA @ d.qacc, d.qfrc_smooth + J.T @ d.efc_force[:3], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(MA @ d.qacc_smooth, d.qfrc_smooth, rtol=0,
                               atol=1e-12 * np.abs(d.qfrc_smooth).max())
    gap = np.abs(J @ d.qacc_smooth - d.efc_aref[:3]).max()
    assert gap > 1e-3
    assert np.abs(J @ d.qacc - d.efc_aref[:3]).max() < 1e-4 * gap


@pytest.mark.parametrize("config", ["unloaded", "slung", "moored"])
def test_apparent_mass_added_once_per_position_stage(vehicle, config):
    """Stage skipping: after mj_forward d.M holds M + A (the bare M of a scratch position
    stage plus A, to round-off); a re-evaluation that skips the position stage (as
    mjd_transitionFD's velocity and control columns do) adds nothing: its accelerations are
    the same bit for bit, in both kernels."""
    for kernel in ("native", "python"):
        ship = Airship(vehicle, config, kernel=kernel)
        m, d = ship.model, ship.data
        ship.set_flight_state(u=8.0, w=0.5, theta=0.05, phi=0.02, q=0.01, r=0.002)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        A = ship._update_A(d.xmat[ship.hull_id].reshape(3, 3))
        np.testing.assert_allclose(M, bare_mass_matrix(ship) + A, rtol=0, atol=1e-12 * np.abs(M).max())
        qacc = d.qacc.copy()
        for stage in (mujoco.mjtStage.mjSTAGE_POS, mujoco.mjtStage.mjSTAGE_VEL):
            for _ in range(2):
                mujoco.mj_forwardSkip(m, d, stage, 1)
                np.testing.assert_array_equal(d.qacc, qacc)
        mujoco.mj_forward(m, d)
        np.testing.assert_array_equal(d.qacc, qacc)


@pytest.mark.parametrize("axis,channel,which", [("theta", "q_deg_s", 0), ("phi", "p_deg_s", 1)])
def test_pendulum_about_masthead_with_apparent_mass(coarse, axis, channel, which):
    """Closed form (within 2 %): in still air (aero on, LPUs off, no heaviness) the small
    pitch (35 s) and roll (12 s) oscillations about the masthead have the frequencies of
    the rigid pendulum whose inertia about the masthead includes the apparent mass
    (parallel axis for the apparent mass too); without it they would be about 20 % (pitch)
    and 2.4 % (roll) faster. Roll is coupled to the neutral yaw through the product of
    inertia about the masthead; the closed form has it."""
    ship = Airship(coarse, "moored")
    w_pitch, w_roll = _pendulum_omegas(ship)
    expected = (w_pitch, w_roll)[which]
    w_bare = _pendulum_omegas(ship, added_mass=False)[which]
    assert abs(w_bare / expected - 1.0) > 0.02
    _on_mast(ship, **{axis: 1.0 * units.DEG})
    period = 2 * np.pi / expected
    w = _measured_omega(ship, channel, 1.2 * period)
    assert w == pytest.approx(expected, rel=0.02)
    assert w == pytest.approx(expected, rel=0.002)      # in fact much closer


def test_energy_not_created_by_coupling(coarse):
    """Conservation: moored, no wind, aero off (LPUs off): the mechanical energy with
    the apparent mass (kinetic 0.5 qvel^T (M+A) qvel, potential of weight and static
    lift) drifts by less than 1e-6 of the motion's energy over 60 s of coupled pitch,
    roll and yaw swinging (RK4 at 0.05 s; the coupling's drift correction does work
    only on the residual, ~1e-7 m)."""
    ship = Airship(coarse, "moored", aero=False)
    rest = ship.mechanical_energy()
    _on_mast(ship, theta=3 * units.DEG, phi=4 * units.DEG, r=0.02)
    E0 = ship.mechanical_energy()
    scale = E0 - rest
    assert scale > 1e4
    drift = 0.0
    for _ in range(int(60.0 / DT)):
        ship.step(1)
        drift = max(drift, abs(ship.mechanical_energy() - E0))
    assert drift < 1e-6 * scale
    d = ship.data
    assert np.linalg.norm(d.site("mooring_fitting").xpos - d.site("masthead").xpos) < 1e-5


def test_released_ship_is_not_pushed(coarse):
    """A constraint never pushes a released ship: after release_mooring the
    accelerations are those of the same ship without a mast (no equality rows, zero
    mast force), to round-off."""
    ship = Airship(coarse, "moored", aero=False)
    _on_mast(ship, theta=0.05, q=0.01)
    ship.release_mooring()
    assert not ship.moored and ship.data.nefc == 0
    assert np.all(ship.mast_force() == 0.0)
    qacc = ship.data.qacc.copy()
    free = Airship(coarse, "moored", aero=False)
    free.data.eq_active[free._eq_id] = 0
    free.set_state(ship.get_state())
    np.testing.assert_allclose(free.data.qacc, qacc, atol=1e-12)
    ship.step(20)
    assert ship.data.nefc == 0 or not np.any(ship.data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)


def test_still_air_mast_load_is_heaviness(coarse):
    """Statics: in still air with the LPUs off the vertical mast load equals the
    heaviness (0 lb by default; 2000 lb heavy: 2000 lb down on the mast) and there is
    no horizontal load."""
    for heavy_lb in (0.0, 2000.0):
        moor = load_mooring(coarse).with_(heaviness=heavy_lb * units.LBF)
        ship = Airship(coarse, "moored", mooring=moor)
        if heavy_lb:
            from hla_mj.analysis.mooring import moored_equilibria
            eq = moored_equilibria(ship, wind_speed=0.0)
            ship = eq.ship
        ship.forward()
        F = ship.mast_force() / units.LBF
        assert F[2] == pytest.approx(-heavy_lb, abs=1.0)
        assert np.hypot(F[0], F[1]) < 1.0


def test_bad_mooring_input(vehicle):
    """Bad input: a negative break load, a fitting off the hull, an unknown key and a
    mast too short for the ship are errors naming the field."""
    base = {"mast_height_ft": 110.0, "weak_link_break_load_lb": 2e4}
    with pytest.raises(ParameterError, match="mooring.weak_link_break_load_lb"):
        mooring_from_dict({"mooring": {**base, "weak_link_break_load_lb": -5.0}}, vehicle)
    with pytest.raises(ParameterError, match="mooring.fitting_ft.*off the hull"):
        mooring_from_dict({"mooring": {**base, "fitting_ft": [120.0, 0.0, 20.0]}}, vehicle)
    with pytest.raises(ParameterError, match="mooring.fitting_ft.*off the hull"):
        mooring_from_dict({"mooring": {**base, "fitting_ft": [130.0, 0.0, 0.0]}}, vehicle)
    mooring_from_dict({"mooring": {**base, "fitting_ft": [119.5, 0.0, 0.0]}}, vehicle)
    with pytest.raises(ParameterError, match="mooring.mast_heigth_ft: unknown"):
        mooring_from_dict({"mooring": {**base, "mast_heigth_ft": 1.0}}, vehicle)
    from hla_mj.analysis.mooring import moored_equilibria
    short = mooring_from_dict({"mooring": {**base, "mast_height_ft": 40.0}}, vehicle)
    with pytest.raises(ParameterError, match="mooring.mast_height_ft"):
        moored_equilibria(Airship(vehicle, "moored", mooring=short), wind_speed=0.0)


def test_grounded_equilibrium_flagged_not_ridden(vehicle):
    """A 2000-lb-heavy ship in 30 ft/s: the tail-to-wind statics pitch it 40 deg nose up
    (23 deg before issue 26's apparent mass and recalibration), the envelope below the
    ground: that equilibrium is flagged grounded (computed with the ground's contacts off,
    its mast load the free-hanging one, under 1.5e4 lb), no error is raised since the ship
    rides at a stable one clear of the ground (40 ft).

    Tail to the wind the pitching moment has a minimum near 19 deg that stays above zero:
    a pitch-and-roll solve started below it stalls there (MINPACK's "not making good
    progress"), and whether the scan then saw the tail-to-wind heading at all hung on the
    sign of the stalled solve's last digits of roll (issue 30): the equilibrium must be
    converged, at 40 deg."""
    from hla_mj.analysis.mooring import moored_trim
    tr = moored_trim(30.0, 0.0, vehicle=vehicle, heaviness_lb=2000.0, modes=True)
    tail = [e for e in tr.equilibria if abs(abs(np.degrees(e.beta)) - 180.0) < 1.0]
    assert tail and tail[0].grounded and tail[0].mast_load_lb()["total"] < 1.5e4
    assert tr.converged and abs(np.degrees(tail[0].theta) - 40.4) < 1.0 and abs(tail[0].phi) < 1e-6
    assert tr.riding is not None and not tr.riding.grounded and tr.riding.clearance > 30.0 * units.FT
    assert tr.ship.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT == 0


@pytest.fixture(scope="module")
def trims(vehicle):
    """Moored equilibria at 15 and 30 ft/s (LPUs off, no heaviness), one ship."""
    from hla_mj.analysis.mooring import moored_equilibria
    ship = Airship(vehicle, "moored")
    return {V: moored_equilibria(ship, V * units.FT, 0.0, step_deg=15.0) for V in (15.0, 30.0)}


def test_head_to_wind_unstable_offset_equilibria_stable(trims):
    """Model result (the issue's prediction, verified): at 30 ft/s the head-to-wind
    equilibrium is unstable (a real weathervane divergence) and the ship rides at one
    of two stable equilibria symmetric about the wind, near 17 deg of sideslip; the
    coupling's 6 fast roots are filtered out of every equilibrium."""
    tr = trims[30.0]
    assert tr.converged
    h = tr.head_to_wind
    assert h is not None and not h.stable
    assert any(m["name"].startswith("weathervane") and m["real_1_s"] > 0 for m in h.roots)
    stable = [e for e in tr.equilibria if e.stable]
    assert len(stable) == 2
    b = sorted(np.degrees([e.beta for e in stable]))
    assert b[0] == pytest.approx(-b[1], abs=1e-3)
    assert 15.0 < b[1] < 20.0
    assert all(e.constraint_roots == 6 for e in tr.equilibria)
    assert {m["name"] for m in tr.riding.roots} == {"weathervane", "pitch", "roll"}


def test_every_equilibrium_solved_in_a_strong_wind(vehicle):
    """Model result (the solver's convergence): at 60 ft/s head to wind the hull's pitch
    stiffness on the mast is near zero at theta = 0 (the Munk moment against the cross-flow
    drag, which grows as alpha^2), and a start at zero pitch does not converge; every
    equilibrium, the head-to-wind one included, is still solved to the step's tolerance,
    the head-to-wind one pitched nose down."""
    from hla_mj.analysis.mooring import moored_equilibria
    ship = Airship(vehicle, "moored")
    try:
        tr = moored_equilibria(ship, 60.0 * units.FT, 0.0, step_deg=15.0, modes=False)
    finally:
        ship.close()
    assert tr.converged and len(tr.equilibria) == 4
    h = tr.head_to_wind
    assert h is not None and h.theta < 0.0


def test_mast_load_scales_with_wind_squared(trims):
    """Closed form: with the LPUs off and no heaviness every aerodynamic load scales with
    the square of the wind speed, so the riding mast load does (x4 from 15 to 30 ft/s)
    and the riding sideslip does not change; the weathervane root's magnitude scales with
    the wind speed (x2). Tolerances hold the gravity coupling of roll (phi 0.2 -> 0.8 deg)."""
    a, b = trims[15.0].riding, trims[30.0].riding
    La, Lb = a.mast_load_lb(), b.mast_load_lb()
    assert Lb["total"] / La["total"] == pytest.approx(4.0, rel=0.01)
    assert Lb["downwind"] / La["downwind"] == pytest.approx(4.0, rel=0.01)
    assert abs(np.degrees(b.beta - a.beta)) < 0.05
    wa = next(m for m in a.roots if m["name"] == "weathervane")
    wb = next(m for m in b.roots if m["name"] == "weathervane")
    assert wb["omega_rad_s"] / wa["omega_rad_s"] == pytest.approx(2.0, rel=0.02)
    ha, hb = trims[15.0].head_to_wind, trims[30.0].head_to_wind
    da = max(m["real_1_s"] for m in ha.roots if m["name"].startswith("weathervane"))
    db = max(m["real_1_s"] for m in hb.roots if m["name"].startswith("weathervane"))
    assert db / da == pytest.approx(2.0, rel=0.02)


def test_head_wind_mast_load_is_vehicle_drag(trims, vehicle):
    """Force models: in a head wind the downwind mast load equals the vehicle's own
    aerodynamic drag at that airspeed and attitude (hull, tail panels, LPU parasite drag;
    the Kirchhoff terms give a Munk moment but no force at rest), summed from
    hla_mj.forces directly, to 1e-6; the crosswind load is zero."""
    from hla_mj.forces.hull import hull_forces
    from hla_mj.forces.parasite import flat_plate_drag
    from hla_mj.forces.tail import tail_forces
    h = trims[30.0].head_to_wind
    V = 30.0 * units.FT
    th = h.theta
    v_air = np.array([V * np.cos(th), 0.0, V * np.sin(th)])      # body axes, air past at rest
    rho = vehicle.rho
    comp = vehicle.components
    F = hull_forces(comp["hull"], v_air, np.zeros(3), rho)[0]
    F = F + tail_forces(comp["tail"], np.tile(v_air, (2, 1)), rho)[0].sum(0)
    F = F + flat_plate_drag(vehicle.vehicle_drag_area / 4.0, np.tile(v_air, (4, 1)), rho).sum(0)
    drag = -(F[0] * np.cos(th) + F[2] * np.sin(th))      # earth-horizontal, along the wind (south)
    L = h.mast_load_lb()
    assert L["downwind"] == pytest.approx(drag / units.LBF, rel=1e-6)
    assert abs(L["crosswind"]) < 1e-6 * L["downwind"]


def test_wind_shift_turns_the_wind():
    """Definition: the wind shift keeps the speed and turns the direction linearly from
    start to start + duration (positive veers: a north wind comes from the east after
    +90 deg), and holds after."""
    from hla_mj.atmosphere.wind import WindField
    from hla_mj.atmosphere.wind_shift import WindShift
    base = np.array([-10.0, 0.0, 0.0])                     # from the north
    wf = WindField(base, [WindShift(np.pi / 2, 10.0, start=5.0, base_e=base)])
    ev = wf.bind(("hull",))
    p = np.zeros((1, 3))
    np.testing.assert_allclose(ev(0.0, p)[0], base)
    np.testing.assert_allclose(ev(10.0, p)[0], 10.0 * np.array([-np.cos(np.pi / 4), -np.sin(np.pi / 4), 0]))
    np.testing.assert_allclose(ev(100.0, p)[0], [0.0, -10.0, 0.0], atol=1e-12)
    assert np.linalg.norm(ev(7.3, p)[0]) == pytest.approx(10.0)


def test_wind_shift_in_free_flight(vehicle):
    """Free flight too: attached to a flying ship the shift turns its trim wind; the
    experiment file parses [[gusts]] type = "wind_shift" and rejects a zero duration
    naming the field."""
    from hla_mj.experiments.experiment import experiment_from_dict
    exp = experiment_from_dict({"gusts": [{"type": "wind_shift", "angle_deg": 45.0, "duration_s": 5.0}]})
    ws = exp.disturbances[0]
    assert ws.angle == pytest.approx(np.pi / 4)
    with pytest.raises(ParameterError, match=r"gusts\[0\]\.duration_s"):
        experiment_from_dict({"gusts": [{"type": "wind_shift", "angle_deg": 45.0, "duration_s": 0.0}]})
    from hla_mj.atmosphere.wind import WindField
    ship = Airship(vehicle, "unloaded", wind=WindField([-5.0, 0.0, 0.0]))
    ws.attach(ship)
    np.testing.assert_allclose(ws.base_e, [-5.0, 0.0, 0.0])


def test_weak_link_breaks_and_ship_flies_free(coarse):
    """The weak link: a break load below the riding load parts the coupling at the first
    step (break time and load recorded, load above the setting); from then on the mast
    load is zero, the constraint rows are gone and the ship moves off downwind."""
    from hla_mj.analysis.mooring import moored_equilibria
    moor = load_mooring(coarse).with_(break_load=2000.0 * units.LBF)
    ship = Airship(coarse, "moored", mooring=moor)
    tr = moored_equilibria(ship, 30.0 * units.FT, 0.0)
    tr.apply()
    assert ship.moored
    ship.step(1)
    assert not ship.moored and ship.break_event is not None
    assert ship.break_event["load_N"] > moor.break_load
    assert ship.break_event["time_s"] == pytest.approx(DT)
    x0 = ship.data.xpos[ship.hull_id].copy()
    ship.step(100)
    assert np.all(ship.mast_force() == 0.0)
    assert ship.data.xpos[ship.hull_id][0] - x0[0] < -1.0        # downwind: south (wind from the north)


def test_moored_experiment_summary(tmp_path):
    """Runner: a moored experiment starts at the riding equilibrium (the mast load of the
    first sample is the equilibrium's) and its summary.json has the mooring block with
    peak load and no break; with a weak link below the load it records the break."""
    from hla_mj.experiments.runner import run_experiment
    base = {"experiment": {"duration_s": 2.0}, "trim": {"wind_ft_s": 20.0},
            "vehicle": {"config": "moored", "overrides": COARSE},
            "record": {"channels": ["basic", "mooring"], "rate_hz": 4.0}}
    res = run_experiment(base)
    m = res.summary["mooring"]
    assert m["broke"] is False and "break_time_s" not in m
    eq = res.point.extras["mooring"]
    # the coupling is nearly hard (MuJoCo's largest impedance): placed exactly on the
    # masthead it carries ~1e-4 less than the static load until the fitting settles
    assert res.recording["mast_load_total_lb"][0] == pytest.approx(eq["mast_load_lb"]["total"], rel=2e-4)
    assert m["peak_mast_load_lb"] == pytest.approx(eq["mast_load_lb"]["total"], rel=1e-3)
    assert res.recording["mooring_coupled_nd"][-1] == 1.0


@pytest.mark.parametrize("kernel", ["native", "python"])
def test_contact_sees_the_apparent_mass(vehicle, kernel):
    """Contacts too (issue 19): with the moored ship pitched nose up until its envelope
    touches the ground, the acceleration the contact force produces is (M + A)^-1 J_c^T f_c,
    exactly: MuJoCo's constraint response qacc - qacc_smooth is (M + A)^-1 qfrc_constraint,
    and MuJoCo's own factorization applied to the contact's generalized force J_c^T f_c
    gives the dense (M + A)^-1 J_c^T f_c, ratio of norms 1 to 1e-12. Without the apparent
    mass it would be 1.1 to 1.8 times too large here (the hull's apparent mass is 0.17 to
    0.74 of the displaced air's mass): the contact pushes the ship up."""
    from hla_mj.analysis.mooring import lowest_point, place_on_mast
    ship = Airship(vehicle, "moored", kernel=kernel)
    for deg in np.arange(12.0, 25.0, 0.05):          # just touching
        place_on_mast(ship, 0.0, np.radians(deg), 0.0)
        if lowest_point(ship)[0] < -0.01:
            break
    m, d = ship.model, ship.data
    assert d.ncon > 0
    rows = np.flatnonzero(d.efc_type[:d.nefc] != mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    J = d.efc_J[:d.nefc * m.nv].reshape(d.nefc, m.nv)[rows]
    g = J.T @ d.efc_force[rows]
    assert g[2] > 0.0                                  # up (MuJoCo z)
    M = bare_mass_matrix(ship)
    MA = M + ship._update_A(d.xmat[ship.hull_id].reshape(3, 3))
    dq = d.qacc - d.qacc_smooth
    np.testing.assert_allclose(dq, np.linalg.solve(MA, d.qfrc_constraint), rtol=0, atol=1e-10 * np.abs(dq).max())
    x = np.zeros((1, m.nv))
    mujoco.mj_solveM(m, d, x, g[None, :])              # MuJoCo's own factor
    x = x[0]
    exact = np.linalg.solve(MA, g)
    ratio = np.linalg.norm(x) / np.linalg.norm(exact)
    bare = np.linalg.norm(np.linalg.solve(M, g)) / np.linalg.norm(exact)
    print(f"contact response MuJoCo / (M + A): {ratio:.15f}; bare M / (M + A): {bare:.3f}")
    assert ratio == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(x, exact, rtol=0, atol=1e-12 * np.abs(exact).max())
    assert 1.05 < bare < 1.8                           # the apparent mass matters here


def test_lpus_hold_carry_heaviness_and_yaw_loop(vehicle):
    """lpus = "hold": with 3000 lb heaviness the trimmed heave and pitch commands make the
    rotors carry it (vertical mast load zero) with the ship level (theta 0) at every
    equilibrium; model result: open loop head to wind is still unstable at 30 ft/s, and
    the controller file's yaw loop (differential propeller collective, gains scheduled at
    30 ft/s) closed about it makes it stable."""
    from hla_mj.analysis.mooring import moored_trim, yaw_loop_check
    tr = moored_trim(30.0, 0.0, vehicle=vehicle, heaviness_lb=3000.0, lpus="hold")
    assert tr.converged and len(tr.equilibria) == 4
    for e in tr.equilibria:
        L = e.mast_load_lb()
        assert abs(L["up"]) < 1e-3 and e.theta == 0.0
        assert e.commands[2] != 0.0
    assert not tr.head_to_wind.stable
    chk = yaw_loop_check(tr)
    assert chk["stable"] and not chk["open_loop_stable"]


def test_moor_cli_json(capsys):
    """CLI: `hla-mj moor --wind-ft-s 30 --json` gives the issue's keys (converged, the
    equilibria with heading, sideslip, theta, phi, stable, mast load; the riding one at
    top level with the mast load's downwind, crosswind, up and total, lb); a negative
    wind speed is a one-line error naming the option (exit 2)."""
    import json

    from hla_mj.cli import main
    assert main(["moor", "--wind-ft-s", "30", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["converged"] is True
    keys = {"heading_deg", "sideslip_deg", "theta_deg", "phi_deg", "stable", "mast_load_lb"}
    assert all(keys <= set(e) for e in d["equilibria"])
    assert set(d["mast_load_lb"]) == {"downwind", "crosswind", "up", "total"}
    assert abs(d["sideslip_deg"]) > 10.0          # the model's riding equilibrium is offset
    assert main(["moor", "--wind-ft-s", "-5"]) == 2
    assert "--wind-ft-s" in capsys.readouterr().err


def _heading_run(tr, offset_deg: float, seconds: float, closed: bool) -> np.ndarray:
    """From the head-to-wind equilibrium of ``tr`` turned ``offset_deg`` at rest, the
    heading (deg, wrapped to +-180) each second for ``seconds``: the yaw loop alone closed
    (the experiment file's ``[controller] loops = ["yaw"]``, reset at the equilibrium so
    its heading reference is the wind's direction) or every loop open."""
    from hla_mj.analysis.mooring import place_on_mast
    from hla_mj.experiments.experiment import _controller_from_table
    ship, h = tr.ship, tr.head_to_wind
    tr.apply(h)
    ctl = _controller_from_table({"enabled": True, "loops": ["yaw"]}) if closed else None
    if ctl is not None:
        ctl.reset(ship)
    place_on_mast(ship, h.psi + offset_deg * units.DEG, h.theta, h.phi)
    ship.forward()
    dt = ship.model.opt.timestep
    per_s = int(round(1.0 / dt))
    out = [ship.flight_state()["psi_deg"]]
    for k in range(int(round(seconds / dt))):
        if ctl is not None:
            ctl.step(ship, float(ship.data.time))
        ship.step(1)
        if (k + 1) % per_s == 0:
            out.append(ship.flight_state()["psi_deg"])
    return (np.asarray(out) + 180.0) % 360.0 - 180.0


def test_yaw_loop_holds_head_to_wind_nonlinear(coarse):
    """Issue 19, model result: with the LPUs holding (30 ft/s), the yaw loop holds the ship
    head to wind in the nonlinear simulation too, as the linear check says. Linear: the
    head-to-wind weathervane root is positive open loop and every one negative with the
    yaw loop closed. Nonlinear (examples/experiments/mooring_yaw_hold.toml's start,
    3 deg off, 0.05 s step): closed, the heading comes back through the wind's direction
    within 35 s and overshoots by less than the offset; open, it departs, faster and
    faster, past 1.3 times the offset in 15 s (towards the 17.5 deg offset equilibrium)."""
    from hla_mj.analysis.mooring import moored_trim, yaw_loop_check
    tr = moored_trim(30.0, 0.0, vehicle=coarse, lpus="hold")
    chk = yaw_loop_check(tr)
    open_root = max(m["real_1_s"] for m in tr.head_to_wind.roots if m["name"].startswith("weathervane"))
    closed_root = max(m["real_1_s"] for m in chk["modes"] if m["name"].startswith("weathervane"))
    assert open_root > 0.0 > closed_root and chk["stable"]
    off = 3.0
    psi = _heading_run(tr, off, 35.0, closed=True)
    assert psi[0] == pytest.approx(off, abs=1e-9)
    cross = int(np.argmax(psi < 0.0))
    assert cross > 0, f"closed loop: the heading did not come back through the wind in 35 s: {psi[-1]:.2f}"
    assert np.all(np.abs(psi[cross:]) < off)
    psi_open = _heading_run(tr, off, 15.0, closed=False)
    rate = np.diff(psi_open)
    assert np.all(rate > 0.0) and np.all(np.diff(rate) > 0.0) and psi_open[-1] > 1.3 * off


def test_yaw_hold_example_parses_and_bad_start_input_is_named():
    """examples/experiments/mooring_yaw_hold.toml: the moored start options parse (mooring
    file keys replaced, the head-to-wind start turned 3 deg, the yaw loop alone closed;
    the batch's second case every loop open); bad values name their field."""
    import tomllib
    from pathlib import Path

    from hla_mj.experiments.batch import expand_batch
    from hla_mj.experiments.experiment import experiment_from_dict
    ex = Path(__file__).resolve().parents[1] / "examples" / "experiments"
    d = tomllib.loads((ex / "mooring_yaw_hold.toml").read_text())
    (n1, c1), (n2, c2) = expand_batch(d)
    e1, e2 = (experiment_from_dict(c, base_dir=ex) for c in (c1, c2))
    assert e1.mooring_overrides == {"lpus": "hold"} and e1.moored_start == "head_to_wind"
    assert e1.heading_offset == pytest.approx(3.0 * units.DEG)
    assert e1.controller._en.tolist() == [False] * 5 + [True] and e2.controller is None
    assert e1.describe()["moored_start"] == {"equilibrium": "head_to_wind", "heading_offset_deg": pytest.approx(3.0)}
    bad = [({"controller": {**c1["controller"], "loops": ["yawn"]}}, r"controller\.loops: 'yawn'.*'yaw'"),
           ({"controller": {**c1["controller"], "loops": "yaw"}}, r"controller\.loops: expected a list"),
           ({"vehicle": {**c1["vehicle"], "mooring": {"lpus": "on"}}}, r"vehicle\.mooring\.lpus"),
           ({"vehicle": {**c1["vehicle"], "mooring": {"lpu": "hold"}}}, r"vehicle\.mooring\.lpu: unknown key"),
           ({"trim": {**c1["trim"], "equilibrium": "upwind"}}, r"trim\.equilibrium"),
           ({"trim": {**c1["trim"], "heading_offset_deg": 200.0}}, r"trim\.heading_offset_deg"),
           ({"vehicle": {"config": "unloaded"}, "trim": {"heading_offset_deg": 3.0}},
            r"trim\.heading_offset_deg: only for vehicle\.config = 'moored'"),
           ({"vehicle": {"config": "unloaded", "mooring": {"lpus": "hold"}}}, r"vehicle\.mooring: only for")]
    for change, msg in bad:
        with pytest.raises(ParameterError, match=msg):
            experiment_from_dict({**c1, **change}, base_dir=ex)
