"""The vehicle's apparent mass by component in MuJoCo's mass matrix and in the reports
(issue 26)."""
import mujoco
import numpy as np
import pytest

from hla_mj.simulation.airship import Airship
from mass_matrix import bare_mass_matrix

_S = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])      # paper body axes <-> MuJoCo's


@pytest.fixture(scope="module")
def every_body(vehicle):
    """The vehicle with every component's apparent mass on (hull by the panel method)."""
    return vehicle.with_overrides({"added_mass": {"method": "panel", "tail": True, "payload": True}})


def _generalized(R: np.ndarray, M_paper: np.ndarray) -> np.ndarray:
    """J^T M_A J by numpy (independent of the step's loops): M_A moved from the paper's
    body axes to MuJoCo's, J = diag(R^T, I) (world translation, body rotation)."""
    T = np.zeros((6, 6))
    T[:3, :3] = R.T
    T[3:, 3:] = np.eye(3)
    return T.T @ (_S @ M_paper @ _S) @ T


@pytest.mark.parametrize("config", ["unloaded", "loaded", "slung"])
@pytest.mark.parametrize("kernel", ["native", "python"])
@pytest.mark.parametrize("coupling", ["full", "diagonal"])
def test_component_matrices_sum_to_the_mass_matrix_increment(every_body, config, kernel, coupling):
    """Closed form (MuJoCo's own mass matrix): at a tilted, yawed attitude the increment of
    d.M in the hull's free-joint block is J^T M_A J, with M_A the sum of the vehicle's
    component matrices about the c.v. (hull, tail, rotor discs, and the container when
    rigid; with ``coupling = "diagonal"`` its diagonal), moved from the paper's body axes to
    MuJoCo's, J = diag(R^T, I) (world translation, body rotation); the increment is
    symmetric and positive definite, nothing elsewhere in d.M moves (but a free container's
    own block, test_free_container_carries_its_own_apparent_mass); with the full coupling
    the translation-rotation entries of the bodies off the c.v. are there."""
    vehicle = every_body.with_overrides({"added_mass": {"coupling": coupling}})
    am = vehicle.components["apparent_mass"]
    assert np.abs(am.tail).max() > 0.0 and np.abs(am.payload_own).max() > 0.0
    ship = Airship(vehicle, config, kernel=kernel)
    try:
        m, d = ship.model, ship.data
        ship.set_flight_state(u=10.0, w=1.0, theta=0.2, phi=-0.15, psi=0.7, q=0.01, r=0.02)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        inc = M - bare_mass_matrix(ship)
        total = am.total(ship.rigid_payload)
        np.testing.assert_allclose(total, total.T, rtol=0, atol=1e-12 * np.abs(total).max())
        if coupling == "diagonal":
            total = np.diag(np.diag(total))
        np.testing.assert_allclose(ship.apparent_mass_matrix(), total, rtol=0, atol=1e-9 * np.abs(total).max())
        want = _generalized(d.xmat[ship.hull_id].reshape(3, 3), total)
        a = ship.hull_dof
        block = inc[a:a + 6, a:a + 6].copy()
        scale = np.abs(want).max()
        np.testing.assert_allclose(block, want, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(block, block.T, rtol=0, atol=1e-12 * scale)
        assert np.linalg.eigvalsh(block).min() > 0.0
        coupling_block = np.abs(block[3:, :3]).max()
        if coupling == "full":
            assert coupling_block > 1e-3 * scale     # the tail's m35 = -m26 = 6,225 slug ft
        else:
            assert coupling_block == 0.0
        inc[a:a + 6, a:a + 6] = 0.0
        if ship._M_idx_payload.size:                # the free container's own block
            b = ship.payload_dof
            inc[b:b + 6, b:b + 6] = 0.0
        assert np.abs(inc).max() < 1e-9 * scale
    finally:
        ship.close()


@pytest.mark.parametrize("config", ["slung", "payload-only"])
@pytest.mark.parametrize("kernel", ["native", "python"])
@pytest.mark.parametrize("coupling", ["full", "diagonal"])
def test_free_container_carries_its_own_apparent_mass(every_body, config, kernel, coupling):
    """Closed form (MuJoCo's own mass matrix): a free (slung) container's block of d.M is
    increased by J^T M_c J, M_c its own box matrix about its c.g. (DNV-RP-C205, its axes),
    J = diag(R_p^T, I) on its free joint, with full coupling; by nothing with
    ``coupling = "diagonal"`` (the model before); its own Kirchhoff terms are then the
    vehicle's apparent mass's, not its aerodynamic loads' (counted once)."""
    vehicle = every_body.with_overrides({"added_mass": {"coupling": coupling}})
    am = vehicle.components["apparent_mass"]
    ship = Airship(vehicle, config, kernel=kernel)
    try:
        m, d = ship.model, ship.data
        b = ship.payload_dof
        d.qvel[b:b + 6] = [0.3, -0.2, 0.1, 0.02, -0.01, 0.03]
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        inc = M - bare_mass_matrix(ship)
        block = inc[b:b + 6, b:b + 6].copy()
        if coupling == "full":
            want = _generalized(d.xmat[ship.payload_id].reshape(3, 3), am.payload_own)
            assert np.abs(want).max() > 0.0
            np.testing.assert_allclose(block, want, rtol=0, atol=1e-9 * np.abs(want).max())
            assert ship._am_owns_container and not np.any(ship._forces.block.payload.added_mass_diag)
        else:
            assert not np.any(block)
            assert not ship._am_owns_container
        inc[b:b + 6, b:b + 6] = 0.0
        if ship.hull_free:
            a = ship.hull_dof
            inc[a:a + 6, a:a + 6] = 0.0
        assert np.abs(inc).max() < 1e-9 * np.abs(M).max()
    finally:
        ship.close()


def test_step_adds_the_kirchhoff_and_frame_terms_of_the_6x6(every_body):
    """Closed form (Kirchhoff's equations, numpy): with aerodynamics and rotors off, the
    load the step applies at the hull c.v. is the fluid's velocity-dependent reaction of
    the 6 x 6 apparent mass, ``F = -omega x P + M11 (omega x v) + M12 ...`` i.e.
    ``-omega x P + A[:3, :3] (omega x v)``, ``M = -omega x H - v x P + A[3:, :3] (omega x v)``
    with ``P, H = A nu``, ``A`` what the mass matrix carries (a rigid container's included:
    its own loads then carry none)."""
    for config in ("loaded", "slung"):
        ship = Airship(every_body, config, aero=False, rotors=False)
        try:
            ship.set_flight_state(u=12.0, v=-1.5, w=2.0, theta=0.1, phi=0.05, p=0.03, q=-0.02, r=0.04)
            am = every_body.components["apparent_mass"]
            A = Ak = am.total(ship.rigid_payload)
            v, w = ship.loads.v_rel_b[0].copy(), np.array([0.03, -0.02, 0.04])
            fs = ship.flight_state()
            w = np.array([fs["p_deg_s"], fs["q_deg_s"], fs["r_deg_s"]]) * np.pi / 180.0
            nu = np.concatenate([v, w])
            P, H = Ak[:3] @ nu, Ak[3:] @ nu
            g = np.cross(w, v)
            F = -np.cross(w, P) + A[:3, :3] @ g
            Mo = -np.cross(w, H) - np.cross(v, P) + A[3:, :3] @ g
            scale = np.abs(np.concatenate([F, Mo])).max()
            assert np.abs(A[3:, :3]).max() > 0.0
            np.testing.assert_allclose(ship.loads.force_b[0], F, rtol=0, atol=1e-10 * scale)
            np.testing.assert_allclose(ship.loads.moment_b[0], Mo, rtol=0, atol=1e-10 * scale)
            assert not np.any(ship.loads.force_b[1:]) and not np.any(ship.loads.moment_b[1:])
        finally:
            ship.close()


def test_rigid_container_potential_flow_is_counted_once(every_body):
    """Closed form (Kirchhoff's equations are covariant): the rigid container's Kirchhoff
    terms at its own point in its own axes (its loads, when the vehicle's matrix does not
    hold it) equal those of its matrix moved to the c.v. (the vehicle's, full coupling), so
    with aerodynamics on the generalized forces of the two set-ups differ by the frame
    term of its moved matrix alone, ``A_c[:, :3] (omega x v)`` at the c.v."""
    out = {}
    for on in (True, False):
        ship = Airship(every_body.with_overrides({"added_mass": {"payload": on}}), "loaded")
        try:
            ship.set_flight_state(u=15.0, v=1.0, w=-1.2, theta=0.05, phi=0.1, p=0.03, q=0.02, r=-0.04)
            d = ship.data
            out[on] = (d.qfrc_passive.copy(), d.xmat[ship.hull_id].reshape(3, 3).copy(),
                       ship.loads.v_rel_b[0].copy(), ship.hull_dof, ship._am_owns_container)
        finally:
            ship.close()
    (q1, R, v, a, owns), (q0, _, _, _, owns0) = out[True], out[False]
    assert owns and not owns0
    fs = np.array([0.03, 0.02, -0.04])                    # p q r, paper axes
    Ac = every_body.components["apparent_mass"].payload
    f = Ac[:, :3] @ np.cross(fs, v)
    want = np.concatenate([R @ (f[:3] * [1.0, -1.0, -1.0]), f[3:] * [1.0, -1.0, -1.0]])
    got = (q1 - q0)[a:a + 6]
    assert np.abs(want).max() > 0.0
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(q1[a:a + 6]).max())


def test_coupled_step_conserves_energy_and_fluid_impulse(every_body):
    """Invariants of potential flow (Kirchhoff): aerodynamics, rotors and buoyancy off,
    gravity off, the loaded hull (every body on: the coupled 6 x 6 about the c.v.) tumbling
    and translating conserves its kinetic energy ``0.5 qvel (M + A) qvel`` and the world
    linear impulse ``R (m_body v_body + P_fluid)`` (RK4 at 0.01 s, 5 s: to 1e-7)."""
    ship = Airship(every_body, "loaded", aero=False, rotors=False, buoyancy=False)
    try:
        m, d = ship.model, ship.data
        m.opt.gravity[:] = 0.0
        m.opt.timestep = 0.01
        ship.set_flight_state(u=8.0, v=2.0, w=-1.0, p=0.05, q=0.04, r=0.03)
        a = ship.hull_dof
        Mmj = _S @ ship.apparent_mass_matrix() @ _S

        def impulse():
            mujoco.mj_subtreeVel(m, d)
            R = d.xmat[ship.hull_id].reshape(3, 3)
            return (m.body_subtreemass[0] * d.subtree_linvel[0]
                    + R @ (Mmj[:3, :3] @ (R.T @ d.qvel[a:a + 3]) + Mmj[:3, 3:] @ d.qvel[a + 3:a + 6]))

        def kinetic():
            MA = np.zeros((m.nv, m.nv))
            mujoco.mj_fullM(m, d, MA)      # M + A: the step has patched d.M
            return 0.5 * d.qvel @ MA @ d.qvel

        e0, p0 = kinetic(), impulse()
        ship.step(500)
        assert abs(kinetic() - e0) < 1e-7 * e0
        assert np.linalg.norm(impulse() - p0) < 1e-7 * np.linalg.norm(p0)
    finally:
        ship.close()


def test_info_reports_each_component_about_the_cv(every_body):
    """Regression of the report's form: hull, tail, payload, lpu and total 6 x 6 in slug / slug
    ft / slug ft^2 with the method and the coupling named; MuJoCo's mass matrix carries the
    total (full coupling); the hull's diagonal is the added_mass block's."""
    from hla_mj.analysis.info import vehicle_info
    info = vehicle_info(every_body, "loaded", performance=False)
    am = info["apparent_mass"]
    for k in ("hull", "tail", "payload", "lpu", "total", "in_mass_matrix"):
        assert np.shape(am[k]) == (6, 6)
    assert "panel" in am["method"] or "spheroid" in am["method"]
    assert am["coupling"] == "full"
    np.testing.assert_allclose(am["total"], am["in_mass_matrix"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(np.array(am["total"]),
                               np.array(am["hull"]) + np.array(am["tail"]) + np.array(am["payload"])
                               + np.array(am["lpu"]), rtol=1e-12, atol=1e-9)
    assert am["hull"][2][2] == pytest.approx(info["added_mass"]["m33_slug"])


def test_kernels_agree_with_every_body_on(every_body):
    """The two routes (MuJoCo's native callback, the Python callback) of the one evaluation
    give the same forces and accelerations with the off-centre (coupled) apparent mass on,
    at a moving, tilted state (loaded: the tail's and the rigid container's coupling terms)."""
    out = {}
    for kernel in ("native", "python"):
        ship = Airship(every_body, "loaded", kernel=kernel)
        try:
            ship.set_flight_state(u=20.0, v=2.0, w=1.5, theta=0.1, phi=0.05, p=0.02, q=-0.03, r=0.04)
            out[kernel] = (ship.data.qfrc_passive.copy(), ship.data.qacc.copy())
        finally:
            ship.close()
    for a, b in zip(out["native"], out["python"]):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
