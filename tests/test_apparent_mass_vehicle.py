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


@pytest.mark.parametrize("config", ["unloaded", "loaded", "slung"])
@pytest.mark.parametrize("kernel", ["native", "reference"])
def test_component_matrices_sum_to_the_mass_matrix_increment(every_body, config, kernel):
    """Independent (MuJoCo's own mass matrix): at a tilted, yawed attitude the increment of
    d.M in the hull's free-joint block is J^T M_A J, with M_A the diagonal of the sum of the
    vehicle's component matrices about the c.v. (hull, tail, rotor discs, and the container
    when rigid; the off-diagonal coupling terms are not yet in the step), moved from the
    paper's body axes to MuJoCo's, J = diag(R^T, I) (world translation, body rotation);
    nothing elsewhere in d.M moves."""
    vehicle = every_body
    am = vehicle.components["apparent_mass"]
    assert np.abs(am.tail).max() > 0.0 and np.abs(am.payload_own).max() > 0.0
    ship = Airship(vehicle, config, kernel=kernel)
    try:
        m, d = ship.model, ship.data
        ship.set_flight_state(u=10.0, w=1.0, theta=0.2, phi=-0.15, psi=0.7, q=0.01, r=0.02)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        inc = M - bare_mass_matrix(ship)
        # The step carries the diagonal of every body's total today (the coupling terms of
        # the bodies off the c.v. wait for issue 24's one-source kernel).
        total = np.diag(np.diag(am.total(ship.rigid_payload)))
        np.testing.assert_allclose(ship.apparent_mass_matrix(), total, rtol=0, atol=1e-9 * np.abs(total).max())
        R = d.xmat[ship.hull_id].reshape(3, 3)
        T = np.zeros((6, 6))
        T[:3, :3] = R.T
        T[3:, 3:] = np.eye(3)
        want = T.T @ (_S @ total @ _S) @ T
        a = ship.hull_dof
        scale = np.abs(want).max()
        np.testing.assert_allclose(inc[a:a + 6, a:a + 6], want, rtol=0, atol=1e-9 * scale)
        inc[a:a + 6, a:a + 6] = 0.0
        assert np.abs(inc).max() < 1e-9 * scale
    finally:
        ship.close()


def test_info_reports_each_component_about_the_cv(every_body):
    """Regression of the report's form: hull, tail, payload, lpu and total 6 x 6 in slug / slug
    ft / slug ft^2 with the method named; MuJoCo's mass matrix carries the total's diagonal;
    the hull's diagonal is the added_mass block's."""
    from hla_mj.analysis.info import vehicle_info
    info = vehicle_info(every_body, "loaded", performance=False)
    am = info["apparent_mass"]
    for k in ("hull", "tail", "payload", "lpu", "total", "in_mass_matrix"):
        assert np.shape(am[k]) == (6, 6)
    assert "panel" in am["method"] or "spheroid" in am["method"]
    np.testing.assert_allclose(np.diag(np.diag(am["total"])), am["in_mass_matrix"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(np.array(am["total"]),
                               np.array(am["hull"]) + np.array(am["tail"]) + np.array(am["payload"])
                               + np.array(am["lpu"]), rtol=1e-12, atol=1e-9)
    assert am["hull"][2][2] == pytest.approx(info["added_mass"]["m33_slug"])


def test_kernels_agree_with_every_body_on(every_body):
    """Independent implementations: the compiled kernel's and the reference's forces and
    accelerations agree with the off-centre (coupled) apparent mass on, at a moving,
    tilted state (loaded: the tail's and the rigid container's coupling terms)."""
    out = {}
    for kernel in ("native", "reference"):
        ship = Airship(every_body, "loaded", kernel=kernel)
        try:
            ship.set_flight_state(u=20.0, v=2.0, w=1.5, theta=0.1, phi=0.05, p=0.02, q=-0.03, r=0.04)
            out[kernel] = (ship.data.qfrc_passive.copy(), ship.data.qacc.copy())
        finally:
            ship.close()
    for a, b in zip(out["native"], out["reference"]):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
