"""Fin (ruddervator) flaps and the rotor / propeller speed dynamics of issue 27.

Checks: thin-airfoil flap theory's closed form, the fin mixer's moment signs on the
example's vee-tail, thrust against rpm squared at fixed collective (the rotor model's
closed form in hover), and the drive train's energy balance (engine power = load power
+ d/dt of the shafts' kinetic energy).
"""
import math

import numpy as np
import pytest

from hla_mj.forces import drive_train as dt
from hla_mj.forces import fin_flap as ff
from hla_mj.forces.rotor import rotor_forces
from hla_mj.vehicle.definition import load_vehicle


def test_flap_effectiveness_closed_form():
    """Closed form (Glauert): tau = 1 - (theta_h - sin theta_h)/pi, cos theta_h = 2E - 1;
    0 without a flap, 1 all-moving, 0.5 at the point where theta_h - sin theta_h = pi/2."""
    assert ff.flap_effectiveness(0.0) == pytest.approx(0.0, abs=1e-12)
    assert ff.flap_effectiveness(1.0) == pytest.approx(1.0)
    th = math.acos(-0.5)
    assert ff.flap_effectiveness(0.25) == pytest.approx(1 - (th - math.sin(th)) / math.pi)
    assert ff.flap_effectiveness(0.25) == pytest.approx(0.609, abs=1e-3)
    # small flaps: tau ~ (4/pi) sqrt(E) (the theta_h -> pi expansion)
    assert ff.flap_effectiveness(1e-4) == pytest.approx(4 / math.pi * 1e-2, rel=1e-3)
    # monotonic
    e = np.linspace(0, 1, 50)
    t = np.array([ff.flap_effectiveness(x) for x in e])
    assert np.all(np.diff(t) > 0)
    assert ff.flap_incidence(0.1, 0.6, 0.8) == pytest.approx(0.048)


def test_vee_tail_fin_mixer_signs():
    """Moment signs: elevator both panels alike (nose down), rudder and aileron the
    differential with opposite senses; every column's moment has the convention's sign."""
    tail = load_vehicle().components["tail"]
    K = ff.fin_mixing_matrix(tail.normal_b, tail.position_b)
    assert K.tolist() == [[1.0, -1.0, 1.0], [1.0, 1.0, -1.0]]
    for c, (comp, sign) in enumerate(((1, -1), (2, -1), (0, -1))):   # -M, -N, -L
        m = sum(np.cross(tail.position_b[i], -tail.normal_b[i]) * K[i, c] for i in range(2))
        assert sign * m[comp] > 0
    out = np.empty(2)
    ff.mix_fins(K, 0.5, 0.0, 0.0, math.radians(25), out)
    assert out.tolist() == [math.radians(25)] * 2      # clipped to the file's limit


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle()


def test_thrust_scales_with_rpm_squared(vehicle):
    """Closed form: in hover at fixed collective C_T depends on the collective alone, so
    T ~ Omega^2 and the shaft power ~ Omega^3 (blade element / momentum theory)."""
    rp = vehicle.components["rotor"]
    th = math.radians(9.0)
    base = rotor_forces(rp, np.zeros(3), np.zeros(3), th, 0.0, 0.0, 1.0, vehicle.rho)
    for k in (0.85, 0.95, 1.05, 1.1):
        p = dt.at_speed(rp, k * rp.omega)
        l = rotor_forces(p, np.zeros(3), np.zeros(3), th, 0.0, 0.0, 1.0, vehicle.rho)
        assert float(l.thrust) == pytest.approx(float(base.thrust) * k * k, rel=1e-10)
        assert float(l.power) == pytest.approx(float(base.power) * k ** 3, rel=1e-10)
        assert float(l.torque) * p.omega == pytest.approx(float(l.power))


def _drive(vehicle):
    rp = vehicle.components["rotor"]
    pp = vehicle.components["propeller"]
    P = vehicle.lpu.total_power_available / 4
    return rp, pp, dt.DriveTrainParams.from_toml({}, rp, pp, P)


def _loads(rp, pp, om, th_r, th_p, rho):
    from hla_mj.forces.propeller import propeller_forces
    lr = rotor_forces(dt.at_speed(rp, om[0]), np.zeros(3), np.zeros(3), th_r, 0.0, 0.0, 1.0, rho)
    lp = propeller_forces(dt.at_speed(pp, om[1]), np.zeros(3), np.zeros(3), th_p, 1.0, rho)
    return np.array([float(lr.torque), float(lp.torque)]), float(lr.thrust)


def test_governor_holds_rpm_and_thrust_follows_the_set_point(vehicle):
    """Closed loop: a 5 % rotor rpm set-point step settles (governor PI), and the thrust at
    fixed collective rises by 1.05^2."""
    rp, pp, d = _drive(vehicle)
    th_r, th_p = math.radians(9.0), math.radians(5.0)
    om = d.omega_rated.copy()
    q0, T0 = _loads(rp, pp, om, th_r, th_p, vehicle.rho)
    x = dt.governor_trim(q0)
    sp = d.omega_rated * np.array([1.05, 1.0])
    dom, dx, qe = np.empty(2), np.empty(2), np.empty(2)
    h = 0.01
    for _ in range(3000):
        q, _ = _loads(rp, pp, om, th_r, th_p, vehicle.rho)
        dt.shaft_derivatives(om, x, sp, q, d.inertia, d.kp, d.ki, d.torque_limit, d.power_available,
                             dom, dx, qe)
        om = om + h * dom
        x = x + h * dx
    assert om[0] == pytest.approx(sp[0], rel=1e-5)
    _, T = _loads(rp, pp, om, th_r, th_p, vehicle.rho)
    assert T == pytest.approx(T0 * 1.05 ** 2, rel=1e-4)


def test_energy_balance_of_the_drive_train(vehicle):
    """Energy balance: integral of the engine's power = integral of the load power + the change
    of the shafts' kinetic energy J Omega^2 / 2, over an rpm step through the power limit
    (RK4, the energies integrated as states alongside)."""
    rp, pp, d = _drive(vehicle)
    th_r, th_p = math.radians(14.0), math.radians(20.0)     # near the power limit
    sp = d.omega_rated * np.array([1.08, 1.05])

    def f(s):
        om, x = s[0:2], s[2:4]
        q, _ = _loads(rp, pp, om, th_r, th_p, vehicle.rho)
        dom, dx, qe = np.empty(2), np.empty(2), np.empty(2)
        pe = dt.shaft_derivatives(om, x, sp, q, d.inertia, d.kp, d.ki, d.torque_limit,
                                  d.power_available, dom, dx, qe)
        return np.concatenate([dom, dx, [pe, float(q @ om)]]), pe

    q0, _ = _loads(rp, pp, d.omega_rated, th_r, th_p, vehicle.rho)
    s = np.concatenate([d.omega_rated, dt.governor_trim(q0), [0.0, 0.0]])
    ke0 = 0.5 * float(d.inertia @ s[0:2] ** 2)
    h = 0.005
    limited = False
    for _ in range(600):
        k1, pe = f(s)
        limited |= pe >= d.power_available * (1 - 1e-9)
        k2, _ = f(s + 0.5 * h * k1)
        k3, _ = f(s + 0.5 * h * k2)
        k4, _ = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    ke1 = 0.5 * float(d.inertia @ s[0:2] ** 2)
    assert limited                                   # the step went through the engine limit
    assert s[4] == pytest.approx(s[5] + (ke1 - ke0), rel=1e-6)
    assert abs(ke1 - ke0) > 1e-2 * s[4]              # not negligible (here the rpm droops at the limit)
