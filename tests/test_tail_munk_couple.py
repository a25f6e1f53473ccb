"""The tail plates' own Munk couple counted once (issue 26, ``[added_mass]
tail_munk_couple``)."""
import numpy as np
import pytest

from hla_mj.forces.apparent_mass_shape import flat_plate_added_mass
from hla_mj.forces.tail import helmbold_lift_slope
from hla_mj.simulation.airship import Airship

_STATE = dict(u=13.0, v=-2.0, w=1.5, theta=0.08, phi=0.04, p=0.02, q=-0.03, r=0.05)


def _loads(vehicle, setting, aero, kernel="native"):
    v = vehicle.with_overrides({"added_mass": {"tail_munk_couple": setting}})
    ship = Airship(v, "unloaded", aero=aero, rotors=False, kernel=kernel)
    try:
        ship.set_flight_state(**_STATE)
        fs = ship.flight_state()
        w = np.array([fs["p_deg_s"], fs["q_deg_s"], fs["r_deg_s"]]) * np.pi / 180.0
        return (ship.loads.force_b.copy(), ship.loads.moment_b.copy(), ship.loads.v_rel_b[0].copy(), w,
                v.components["apparent_mass"])
    finally:
        ship.close()


@pytest.mark.parametrize("kernel", ["native", "python"])
def test_lift_setting_removes_each_plates_kirchhoff_couple(vehicle, kernel):
    """Closed form (numpy): with the aerodynamics on, ``"lift"`` and ``"both"`` differ by
    the plates' own Kirchhoff couples ``-v_p x P_p`` (``P_p = m_n (v_p . n) n``, ``v_p =
    v + omega x r_p`` at each plate's mid-chord) and by nothing else; with them off the
    two are the same step (Kirchhoff's terms whole)."""
    F1, M1, v, w, am = _loads(vehicle, "lift", True, kernel)
    F2, M2, *_ = _loads(vehicle, "both", True, kernel)
    mass, normal, point, on = am.tail_plates_in_step()
    assert on and np.all(mass > 0.0)
    couple = np.zeros(3)
    for m_n, n, r in zip(mass, normal, point):
        vp = v + np.cross(w, r)
        couple += -np.cross(vp, m_n * (vp @ n) * n)
    assert np.linalg.norm(couple) > 1.0                       # N m: the state has one
    np.testing.assert_array_equal(F1, F2)
    np.testing.assert_allclose(M2[0] - M1[0], couple, rtol=1e-9, atol=1e-9 * np.abs(M2[0]).max())
    np.testing.assert_array_equal(M1[1:], M2[1:])
    F3, M3, *_ = _loads(vehicle, "lift", False, kernel)
    F4, M4, *_ = _loads(vehicle, "both", False, kernel)
    np.testing.assert_array_equal(F3, F4)
    np.testing.assert_array_equal(M3, M4)


def test_the_couple_is_the_quarter_chord_lifts_moment_in_two_dimensions():
    """Closed form (thin-airfoil theory): the two-dimensional plate's Kirchhoff couple
    ``m_n U^2 sin a cos a`` (``m_n = rho pi c^2 / 4`` per unit span) equals, at small
    incidence, the moment about mid-chord of the lift ``2 pi a q c`` at the quarter chord
    (the a.c. where the tail's model puts it; Helmbold's slope tends to 2 pi): the couple
    the step removes is the one the lift already carries."""
    rho, c, U, a = 1.2, 3.0, 10.0, 0.02
    m_n = flat_plate_added_mass(span=1e6, chord=c, rho=rho)["mass"] / 1e6
    kirchhoff = m_n * U * U * np.sin(a) * np.cos(a)
    lift_moment = 2.0 * np.pi * a * 0.5 * rho * U * U * c * (c / 4.0)
    assert kirchhoff == pytest.approx(lift_moment, rel=1e-3)
    assert helmbold_lift_slope(1e6) == pytest.approx(2.0 * np.pi, rel=1e-5)


def test_diagonal_coupling_keeps_the_earlier_model(vehicle):
    """Regression (the earlier model): ``coupling = "diagonal"`` carries no removal (it is
    the step before the coupled patch as a whole: tests/test_kernel.py's snapshot)."""
    v = vehicle.with_overrides({"added_mass": {"coupling": "diagonal"}})
    assert not v.components["apparent_mass"].tail_plates_in_step()[3]
    with pytest.raises(ValueError, match="tail_munk_couple"):
        vehicle.with_overrides({"added_mass": {"tail_munk_couple": "twice"}})
