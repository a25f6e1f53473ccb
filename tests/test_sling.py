"""Slung payload (issue 6): cables, statics, pendulum and bounce closed forms, momentum,
recording, payload-aerodynamics effect and the calibrated Table 2 lines d and e."""
import math

import mujoco
import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.forces.cable import cable_tension
from hla_mj.analysis.linearize import linearize
from hla_mj.paper.table2 import compare_table2
from hla_mj.analysis.modes import modes
from hla_mj.analysis.sling import (bounce_frequency, hanging_pose, heave_mass_ratio, lateral_pendulum,
                          longitudinal_pendulum, payload_aero_effect, sling_modes, static_stretch,
                          static_tensions, vertical_stiffness)
from hla_mj.analysis.trim import trim

_FLIP = np.array([1.0, -1.0, -1.0])


def _payload_qacc(ship):
    b = ship.payload_dof
    return ship.data.qacc[b:b + 6].copy()


def test_closed_forms_reduce_to_textbook_cases(vehicle):
    """Closed form: with the hull apexes over the payload corners and the payload level
    (parallel links) the four-bar longitudinal pendulum is sqrt(g / l); the apex-line
    lateral pendulum is the compound pendulum m g d / (I_x + m d^2); the static tensions
    balance the weight; the bounce is sqrt(sum k cos^2 / m)."""
    v = vehicle.with_overrides({"payload.sling": {"hull_points_x_ft": [10.0, 10.0, -10.0, -10.0]},
                                "payload": {"pitch_deg": 0.0}})
    pose = hanging_pose(v)
    lon = longitudinal_pendulum(v)
    l = lon["link_length_m"][0]
    assert lon["link_length_m"][1] == pytest.approx(l)
    assert lon["omega_rad_s"] == pytest.approx(math.sqrt(v.g / l), rel=1e-6)
    assert lon["pitch_per_swing_rad_m"] == pytest.approx(0.0, abs=1e-6)
    d = pose.drop
    m = v.payload.mass
    lat = lateral_pendulum(v)
    assert lat["cg_below_axis_m"] == pytest.approx(d)
    assert lat["omega_rad_s"] == pytest.approx(math.sqrt(m * v.g * d / (v.payload.inertia[0] + m * d * d)),
                                               rel=1e-12)
    T, res = static_tensions(pose, m * v.g)
    assert res < 1e-12 and np.all(T > 0) and T.sum() * abs(pose.e[0, 2]) == pytest.approx(m * v.g)
    kv = 4 * v.payload.sling.stiffness * pose.e[0, 2] ** 2
    assert vertical_stiffness(v) == pytest.approx(kv) and bounce_frequency(v) == pytest.approx(math.sqrt(kv / m))


def test_cable_never_pushes_in_the_model(vehicle):
    """Closed form (the cable law in the full model, payload only, aero, buoyancy and the
    container's apparent mass off):
    a slack cable (payload lifted 1 ft) carries no tension and the payload falls freely
    (acceleration -g, no rotation); a taut cable shortening fast (payload rising 5 m/s,
    k stretch + c rate < 0) does not push: tension 0, free fall again; at a moderate rate
    each tension is k stretch + c rate from MuJoCo's tendon length and velocity."""
    ship = Airship(vehicle, "payload-only", aero=False, buoyancy=False, added_mass=False)
    try:
        m, d = ship.model, ship.data
        pa = m.jnt_qposadr[m.body_jntadr[ship.payload_id]]
        b = ship.payload_dof
        q0, v0 = d.qpos.copy(), d.qvel.copy()
        free_fall = np.array([0.0, 0.0, -vehicle.g, 0.0, 0.0, 0.0])
        sl = vehicle.payload.sling
        # slack: lifted 1 ft towards the hull (MuJoCo z up)
        d.qpos[pa + 2] += 1.0 * units.FT
        mujoco.mj_forward(m, d)
        assert np.all(d.ten_length[ship.cable_ids] < sl.rest_length)
        assert np.all(ship.loads.cable_tension == 0.0)
        assert _payload_qacc(ship) == pytest.approx(free_fall, abs=1e-9)
        # taut but retracting fast
        d.qpos[:] = q0
        d.qvel[:] = v0
        d.qvel[b + 2] = 5.0
        mujoco.mj_forward(m, d)
        L, Ld = d.ten_length[ship.cable_ids], d.ten_velocity[ship.cable_ids]
        assert np.all(L > sl.rest_length)
        assert np.all(sl.stiffness * (L - sl.rest_length) + sl.damping * Ld < 0.0)
        assert np.all(ship.loads.cable_tension == 0.0)
        assert _payload_qacc(ship) == pytest.approx(free_fall, abs=1e-9)
        # moderate rate: k stretch + c rate > 0
        d.qvel[b + 2] = 0.5
        mujoco.mj_forward(m, d)
        L, Ld = d.ten_length[ship.cable_ids], d.ten_velocity[ship.cable_ids]
        expect = sl.stiffness * (L - sl.rest_length) + sl.damping * Ld
        assert np.all(expect > 0.0)
        assert ship.loads.cable_tension == pytest.approx(expect, rel=1e-12)
    finally:
        ship.close()


def test_static_stretch_in_slung_hover(vehicle):
    """Closed form (statics): in a trimmed slung hover each cable's stretch (MuJoCo's
    tendon length less the rest length) equals T_i / k, T_i the tensions that hold the
    payload's weight less its buoyancy at the trimmed pose with the sling geometry;
    and differs from the nominal (buoyancy-free) stretch by the buoyancy's share only."""
    ship = Airship(vehicle, "slung")
    try:
        op = trim(ship, speed=0.0)
        stretch = ship.data.ten_length[ship.cable_ids] - vehicle.payload.sling.rest_length
        off = np.array(op.extras["payload_offset_ft"]) * units.FT
        rot = np.array(op.extras["payload_rotation_deg"]) * units.DEG
        W = vehicle.payload.mass * vehicle.g - ship._payload_buoy
        pose = hanging_pose(vehicle, off, rot)
        T, res = static_tensions(pose, W)
        assert res < 1e-6
        assert stretch == pytest.approx(T / vehicle.payload.sling.stiffness, rel=1e-6)
        assert ship.loads.cable_tension == pytest.approx(T, rel=1e-6)
        nominal = static_stretch(vehicle)
        assert stretch == pytest.approx(nominal * W / (vehicle.payload.mass * vehicle.g), rel=2e-3)
    finally:
        ship.close()


@pytest.fixture(scope="module")
def payload_only_modes(vehicle):
    """Payload-only modes at 44 ft/s with the aerodynamics (and buoyancy) off."""
    ship = Airship(vehicle, "payload-only", aero=False, buoyancy=False)
    try:
        op = trim(ship, speed=44.0 * units.FT)
        return modes(linearize(op, ship))
    finally:
        ship.close()


def test_pendulum_frequencies_against_the_sling_closed_forms(vehicle, payload_only_modes):
    """Closed form: the payload-only pendulum frequencies (aero off) equal the rigid-cable
    limits for the sling geometry within 1.5 % (the cables' finite stiffness lowers them
    slightly): longitudinal, the x-z four-bar (trapezoid) linkage; lateral, the compound
    pendulum about the line through the two hull apexes. All six modes also match the
    independent 6-DOF linear sling model of hla_mj.analysis.sling (0.5 %, zeta within 0.005)."""
    ms = payload_only_modes
    assert ms["longitudinal pendulum"].omega == pytest.approx(longitudinal_pendulum(vehicle)["omega_rad_s"],
                                                              rel=0.015)
    assert ms["lateral pendulum"].omega == pytest.approx(lateral_pendulum(vehicle)["omega_rad_s"], rel=0.015)
    sm = sling_modes(vehicle).modes
    for name, ref in sm.items():
        assert ms[name].omega == pytest.approx(ref["omega_rad_s"], rel=0.005), name
        assert ms[name].zeta == pytest.approx(ref["zeta"], abs=0.005), name


def test_vertical_bounce_frequency(vehicle, payload_only_modes):
    """Closed form: the payload-only heave vibration (aero off) has omega =
    sqrt(k_v / m_p), k_v = sum k cos^2 of each cable's angle to the vertical, within 2 %
    (the pitch coupling of the 3-deg nose-down pose and the tensions' geometric stiffness
    are left out of the closed form); its damping ratio is that of the cable dampers,
    sum c cos^2 / (2 sqrt(k_v m_p)), within 0.01."""
    hv = payload_only_modes["heave vibration"]
    assert hv.omega == pytest.approx(bounce_frequency(vehicle), rel=0.02)
    pose = hanging_pose(vehicle)
    cv = float(np.sum(pose.damping * pose.e[:, 2] ** 2))
    assert hv.zeta == pytest.approx(cv / (2 * math.sqrt(vertical_stiffness(vehicle) * vehicle.payload.mass)),
                                    abs=0.01)


def test_momentum_of_hull_and_payload_conserved(vehicle):
    """Closed form (conservation): with aerodynamics, rotors, buoyancy and gravity off the
    cables are internal forces, so over 3 s of cables stretching and going slack (RK4):
    (1) added mass off: total linear and angular momentum of all bodies are constant to
    round-off; (2) added mass on: the linear impulse of hull, LPUs and payload plus the
    fluid impulse R (M_11 v + M_12 omega) of every body the hull carries (potential flow,
    the 6 x 6 about the c.v.; v the c.v. velocity, body axes) and the container's own
    (its 6 x 6 about its c.g. on its own joint) is constant to 1e-8 relative (exact but
    for RK4's truncation error of this state-dependent invariant, since the hull turns
    slightly)."""
    for added in (False, True):
        ship = Airship(vehicle, "slung", aero=False, rotors=False, buoyancy=False, added_mass=added)
        try:
            m, d = ship.model, ship.data
            m.opt.gravity[:] = 0.0
            # 0.01 s: RK4's own angular-momentum error (~dt^4) stays below the 1e-9 checked
            # here (at the 0.025 s free-flight step it is 1.8e-9); the cables' pairing of
            # forces is what this test checks, not the integrator.
            m.opt.timestep = 0.01
            ship.set_flight_state(u=13.4, v=1.0, w=-0.5, p=0.02, q=-0.03, r=0.01)
            b, a = ship.payload_dof, ship.hull_dof
            d.qvel[b:b + 3] += [0.1, -0.1, -1.0]          # away from the hull (MuJoCo z up)
            d.qvel[b + 3:b + 6] += [0.02, -0.01, 0.02]
            mujoco.mj_forward(m, d)
            flip = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])   # paper axes -> MuJoCo's
            Mmj = ship.apparent_mass_matrix() * np.outer(flip, flip)   # what the hull carries
            Pmj = ship._AM_payload * np.outer(flip, flip)               # the container's own
            assert not added or Pmj[2, 2] > 0.0

            def momentum():
                mujoco.mj_subtreeVel(m, d)
                p = m.body_subtreemass[0] * d.subtree_linvel[0].copy()
                if added:
                    R = d.xmat[ship.hull_id].reshape(3, 3)
                    p += R @ (Mmj[:3, :3] @ (R.T @ d.qvel[a:a + 3]) + Mmj[:3, 3:] @ d.qvel[a + 3:a + 6])
                    X = d.xmat[ship.payload_id].reshape(3, 3)
                    p += X @ (Pmj[:3, :3] @ (X.T @ d.qvel[b:b + 3]) + Pmj[:3, 3:] @ d.qvel[b + 3:b + 6])
                return p, d.subtree_angmom[0].copy()

            p0, h0 = momentum()
            T = []
            for _ in range(int(round(3.0 / m.opt.timestep))):     # 3 s
                ship.step(1)
                T.append(ship.loads.cable_tension.copy())
            T = np.array(T)
            assert np.any(T == 0.0) and np.mean(T > 0.0) > 0.02      # both taut and slack phases
            p1, h1 = momentum()
            if added:
                assert np.max(np.abs(p1 - p0)) < 1e-8 * np.linalg.norm(p0)
            else:
                assert np.max(np.abs(p1 - p0)) < 1e-11 * np.linalg.norm(p0)
                assert np.max(np.abs(h1 - h0)) < 1e-9 * np.linalg.norm(h0)
        finally:
            ship.close()


def test_cable_tensions_recorded_each_step(vehicle):
    """Regression of the recording: the loads hold the four tensions of the last force
    evaluation (the cable law of MuJoCo's tendon lengths and rates), and the recorder
    exposes each cable's tension, length and stretch by name; a cable is slack exactly
    when its recorded stretch is not positive, and then its tension is zero."""
    from hla_mj.experiments.recorder import Catalogue, Recorder
    ship = Airship(vehicle, "slung")
    try:
        trim(ship, speed=44.0 * units.FT)
        sl = vehicle.payload.sling
        ship.data.qvel[ship.payload_dof + 2] += 2.0        # a jolt: cables go slack and taut
        ship.forward()
        names = [f"cable_{c}_{q}" for q in ("tension_lb", "stretch_ft", "length_ft") for c in sl.names]
        cat = Catalogue(ship)
        rec = Recorder(cat, names, capacity=40)
        seen_slack = False
        for _ in range(40):
            ship.step(1)
            row = rec.sample(ship)
            T = ship.loads.cable_tension
            d = ship.data
            L, Ld = d.ten_length[ship.cable_ids], d.ten_velocity[ship.cable_ids]
            assert T == pytest.approx(cable_tension(L, Ld, sl.rest_length, sl.stiffness, sl.damping), abs=1e-9)
            t_lb = np.array([row[rec.index(f"cable_{c}_tension_lb")] for c in sl.names])
            s_ft = np.array([row[rec.index(f"cable_{c}_stretch_ft")] for c in sl.names])
            assert t_lb == pytest.approx(T / units.LBF, abs=1e-9)
            assert s_ft == pytest.approx((L - sl.rest_length) / units.FT, abs=1e-12)
            assert np.all(t_lb[s_ft <= 0.0] == 0.0)
            seen_slack |= bool(np.any(s_ft <= 0.0))
        assert seen_slack
    finally:
        ship.close()


def test_payload_aerodynamics_change_performance_little(vehicle):
    """Published value: the payload aerodynamics change the trimmed power at 44 ft/s by
    less than 2 % (the paper), slung and loaded; they add power (container drag)."""
    r = payload_aero_effect(vehicle, 44.0)
    for config in ("slung", "loaded"):
        assert 0.0 < r[config]["change_percent"] < 2.0
    assert r["max_abs_change_percent"] < r["paper_bound_percent"]


def test_table2_lines_d_and_e_calibrated(vehicle):
    """Published values (Table 2 lines d and e) through the sling calibration
    (scripts/calibrate_sling.py): every omega within 20 %, every zeta within 0.05 or
    25 %, every stability sign the paper's, including line d's unstable lateral pendulum
    (the container's transverse force; the paper: -0.004, +0.003 coupled in line e); the
    coupled heave vibration's |w_h : w_p| equals the model's m_p / (m_v + m_33) within
    3 % (momentum; the paper: 0.179 against 0.175)."""
    cmp = compare_table2("de", vehicle=vehicle)
    for r in cmp.rows:
        if r["ok"] is None:
            continue
        assert r["within_tolerance"] and r["same_stability"], r
    ratio = next(r["model"] for r in cmp.rows if r["quantity"] == "|w_h:w_p|")
    assert ratio == pytest.approx(heave_mass_ratio(vehicle)["ratio"], rel=0.03)


def test_info_reports_the_sling(vehicle):
    """Regression of ``hla-mj info --config slung``: the sling block gives the geometry
    (hull and payload points, rest lengths, the payload's hanging c.g.), the cable
    stiffness and damping in paper units, and the closed forms of hla_mj.analysis.sling; the
    payload_aero block gives the container's size and coefficients as the file states them."""
    from hla_mj.analysis.info import vehicle_info
    s = vehicle_info(vehicle, "slung", performance=False)["sling"]
    sl = vehicle.payload.sling
    assert s["stiffness_lb_ft"] == pytest.approx(sl.stiffness / units.LBF_FT)
    assert s["damping_lb_s_ft"] == pytest.approx(sl.damping / units.LBF_S_FT)
    assert len(s["hull_points_ft"]) == len(s["payload_points_ft"]) == len(s["rest_length_ft"]) == 4
    assert s["payload_cg_ft"][2] == pytest.approx(vehicle.toml["payload"]["cg_z_ft"])
    assert s["closed_forms"]["bounce_omega_rad_s"] == pytest.approx(bounce_frequency(vehicle))
    pa = vehicle_info(vehicle, "slung", performance=False)["payload_aero"]
    for k in ("axial_drag_coefficient", "side_drag_coefficient", "vertical_drag_coefficient",
              "transverse_force_slope_per_rad", "transverse_force_limit_deg"):
        assert pa[k] == pytest.approx(vehicle.toml["payload"]["aero"][k]), k
    assert pa["size_ft"] == pytest.approx([vehicle.toml["payload"][k] for k in ("length_ft", "width_ft", "height_ft")])


def test_fig7_slung_first_15_s(vehicle):
    """Published statement (Fig. 7c): after a 0.2-deg surge-command step of the slung
    vehicle at 44 ft/s the 6-DOF nonlinear and the decoupled linear pitch attitude agree
    during the first 15 s (here within 5 % of the peak); the lateral states asked for
    are recorded, nonlinear and full linear (their size is the model's lon/lat coupling;
    with a mirror-symmetric vehicle they stay at round-off)."""
    from hla_mj.paper.fig7 import fig7_comparison
    r = fig7_comparison((0.2,), config="slung", duration_s=15.0, sample_s=0.5, vehicle=vehicle,
                        extra_states=("v", "phi", "y_p"))
    e = r.errors[0.2]
    assert e["peak_nonlinear_deg"] > 0.005
    assert e["relative_error"] < 0.05
    for k in ("v", "phi", "y_p"):
        assert r.extra_nonlinear[0.2][k].shape == r.t_s.shape
        assert np.all(np.isfinite(r.extra_nonlinear[0.2][k]))
        assert np.all(np.isfinite(r.extra_linear_full[0.2][k]))
