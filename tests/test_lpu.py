"""The LPUs and the mixer box in the MuJoCo model (issue 3's system-level checks)."""
import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.analysis.effectiveness import control_effectiveness, cross_coupling
from hla_mj.forces.propeller import propeller_static_power
from hla_mj.forces.rotor import hover_power
from hla_mj.analysis.info import vehicle_info
from hla_mj.paper.published import published
from hla_mj.analysis.trim import trim


@pytest.fixture(scope="module")
def unloaded(vehicle):
    ship = Airship(vehicle, "unloaded")
    yield ship
    ship.close()


@pytest.mark.parametrize("speed_ft_s", [0.0, 44.0])
def test_effectiveness_diagonally_dominant(unloaded, speed_ft_s):
    """Each mixer command mainly accelerates its own axis: in the mixer's force/moment
    effectiveness (divided by the effective mass and inertia) every off-diagonal entry is
    below half its row's diagonal, at hover and at 44 ft/s. The full c.g. accelerations
    are reported by `hla-mj info`; they add the rigid-body coupling of a c.g. below the c.v."""
    op = trim(unloaded, speed=speed_ft_s * units.FT)
    op.apply(unloaded)
    E, Ed = control_effectiveness(unloaded)
    r = cross_coupling(Ed)
    off = r - np.diag(np.diag(r))
    assert off.max() < 0.5, off
    # Signs: positive surge, sway, roll, pitch, yaw accelerate the positive axis; heave up (-z).
    d = np.diag(Ed)
    assert d[0] > 0 and d[1] > 0 and d[2] < 0 and d[3] > 0 and d[4] > 0 and d[5] > 0


def test_no_differential_input_no_roll_yaw(unloaded):
    """Symmetry and torque balance: with only collective-type commands (heave, surge) the
    four LPUs give no net rolling or yawing moment, in hover and in forward flight (rotation
    senses chosen so that torques and lateral flapping cancel in pairs)."""
    for speed in (0.0, 44.0):
        unloaded.set_flight_state(u=speed * units.FT)
        unloaded.set_commands(np.array([6.0, 0.0, 8.0, 0.0, 0.0, 0.0]) * units.DEG)
        unloaded.forward()
        L = unloaded.loads
        r = unloaded.points_b
        M = (np.cross(r[3:11], L.force_b[3:11]) + L.moment_b[3:11]).sum(0)
        scale = np.abs(L.force_b[3:7, 2]).sum() * 80 * units.FT   # thrust x lateral arm
        assert abs(M[0]) < 1e-9 * scale and abs(M[2]) < 1e-9 * scale, M


def test_loaded_hover_within_power_available(vehicle):
    """Published value: the loaded vehicle hovers within the 6100 hp available (Fig. 4's
    rating), and every LPU within its 1524 hp engine (Table 1)."""
    info = vehicle_info(vehicle, "loaded")
    hp = info["hover_power_hp"]
    assert hp["total"] < published()["table1"]["total_power_available_hp"]
    assert min(hp["margin_each"]) > 0
    assert hp["total"] > 0


def test_hover_power_against_momentum_theory(unloaded):
    """Closed form: the trimmed hover power equals the LPU model's hover power for each
    rotor's trimmed thrust (plus the propellers at zero thrust), and exceeds the ideal
    momentum-theory power T^1.5 / sqrt(2 rho A) (figure of merit < 1; the unloaded
    rotors carry only ~2,570 lb each, C_T/sigma 0.02, so profile power dominates and the
    FM is low)."""
    op = trim(unloaded, speed=0.0)
    v = unloaded.vehicle
    rp, pp = v.components["rotor"], v.components["propeller"]
    _, p_rotor, fm = hover_power(rp, op.rotor_thrust, v.rho)
    expected = np.asarray(p_rotor) + propeller_static_power(pp, v.rho)
    assert op.power == pytest.approx(expected, rel=2e-3)
    ideal = op.rotor_thrust ** 1.5 / np.sqrt(2 * v.rho * np.pi * (rp.diameter / 2) ** 2)
    assert np.all(op.rotor_power > ideal)
    assert np.all((0.15 < np.asarray(fm)) & (np.asarray(fm) < 0.85))
