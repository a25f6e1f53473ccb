"""The LPU rotor model (hla_mj.forces.rotor): momentum theory, flapping signs,
damping, rotation sense, batching, parameter checks.

Parameters come from the project's vehicle file (models/bqr/vehicle.toml),
read directly so that these tests do not depend on the vehicle loader.
"""
import dataclasses
import math
import pathlib
import tomllib

import numpy as np
import pytest

from hla_mj import units
from hla_mj.forces.rotor import (RotorParams, hover_collective, hover_power, rotor_forces,
                                 trim_collective)
from hla_mj.forces.propeller import PropellerParams, propeller_static_power
from hla_mj.core.validation import ParameterError

TOML = pathlib.Path(__file__).resolve().parents[1] / "models" / "bqr" / "vehicle.toml"
RAW = tomllib.loads(TOML.read_text())
RHO = RAW["environment"]["air_density_slug_ft3"] * units.SLUG_FT3
DIRS = np.array([1.0, -1.0])

# Table 1 of the paper: composite weights and the 6100 hp total power.
W_UNLOADED_LB = 125000.0
W_LOADED_LB = 165000.0
POWER_AVAILABLE_HP = 6100.0


@pytest.fixture(scope="module")
def rp():
    return RotorParams.from_toml(RAW["rotor"])


def _buoyancy_lb():
    """Buoyancy paired with Table 1's weights, which hold the gas inside the envelope: the
    displaced air's weight."""
    h, env = RAW["hull"], RAW["environment"]
    return env["air_density_slug_ft3"] * env["gravity_ft_s2"] * h["volume_ft3"]


def _hover_thrust_lb(weight_lb):
    return (weight_lb - _buoyancy_lb()) / 4.0


def _call(rp, v=(0.0, 0.0, 0.0), om=(0.0, 0.0, 0.0), th=0.15, lat=0.0, lon=0.0, d=1.0, rho=RHO):
    return rotor_forces(rp, np.asarray(v, float), np.asarray(om, float), th, lat, lon, d, rho)


# --------------------------------------------------------------------------- hover
@pytest.mark.parametrize("weight_lb", [W_UNLOADED_LB, W_LOADED_LB])
def test_hover_matches_momentum_theory(rp, weight_lb):
    """Closed form: in hover the induced power is kappa T^1.5 / sqrt(2 rho A) (momentum
    theory), the profile power sigma cd0/8 rho A (Omega R)^3, and their sum the shaft
    power, which is therefore above the ideal power. The trim reproduces the thrust."""
    T = _hover_thrust_lb(weight_lb) * units.LBF
    th = hover_collective(rp, T, RHO)
    L = _call(rp, th=th)
    ideal = T ** 1.5 / math.sqrt(2.0 * RHO * rp.disc_area)
    assert L.thrust == pytest.approx(T, rel=1e-10)
    assert L.power_induced == pytest.approx(rp.kappa * ideal, rel=1e-10)
    p0 = rp.solidity * rp.cd0 / 8.0 * RHO * rp.disc_area * rp.tip_speed ** 3
    assert L.power_profile == pytest.approx(p0, rel=1e-12)
    assert L.power == pytest.approx(L.power_induced + L.power_profile, rel=1e-12)
    assert L.power > ideal
    # induced velocity kappa sqrt(T / (2 rho A))
    vi = L.induced_inflow_ratio * rp.tip_speed
    assert vi == pytest.approx(rp.kappa * math.sqrt(T / (2 * RHO * rp.disc_area)), rel=1e-10)
    assert L.torque == pytest.approx(L.power / rp.omega, rel=1e-12)


def test_hover_figure_of_merit_and_power_budget(rp):
    """Design target from the paper's numbers (T1 weights, which hold the lifting gas,
    against the 1.5e6 ft^3 of displaced air; 6100 hp total): the loaded vehicle hovers
    with ~12,570 lb a rotor within 6100 hp including the four propellers at zero thrust,
    with a realistic-but-good figure of merit (0.70 to 0.82: the best modern rotors reach
    about 0.8, Leishman, Principles of Helicopter Aerodynamics, ch. 2); the unloaded one
    (~2,570 lb a rotor, C_T/sigma 0.02) at a much lower FM, profile power dominating."""
    T = np.array([_hover_thrust_lb(W_UNLOADED_LB), _hover_thrust_lb(W_LOADED_LB)]) * units.LBF
    assert T / units.LBF == pytest.approx([2572.0, 12572.0], abs=5.0)
    th, P, fm = hover_power(rp, T, RHO)
    assert 0.70 <= fm[1] <= 0.82
    assert 0.15 <= fm[0] < fm[1]
    pp = PropellerParams.from_toml(RAW["propeller"])
    idle = float(propeller_static_power(pp, RHO))
    total_loaded_hp = 4.0 * (P[1] + idle) / units.HP
    assert total_loaded_hp < POWER_AVAILABLE_HP
    assert 0.0 < th[0] < th[1] < rp.collective_max


def test_hover_regression_snapshot():
    """Regression snapshot of the hover trim (collective deg, power hp, FM) at 6,500 and
    16,500 lb a rotor with the vehicle file's parameters but the snapshot's own calibrated
    ones (tip speed 551 ft/s, solidity 0.0738, cd0 0.011: the values of this model version
    before issue 26's recalibration, so that the snapshot checks the rotor model, not the
    calibration)."""
    rp = RotorParams.from_toml({**RAW["rotor"], "tip_speed_ft_s": 551.0, "solidity": 0.0738,
                                "profile_drag_coefficient": 0.011})
    th, P, fm = hover_power(rp, np.array([6500.0, 16500.0]) * units.LBF, RHO)
    assert th / units.DEG == pytest.approx([7.0156, 13.9877], abs=2e-3)
    assert P / units.HP == pytest.approx([486.99, 1419.49], rel=1e-4)
    assert fm == pytest.approx([0.5718, 0.7934], abs=2e-4)


# --------------------------------------------------------------------------- thrust
@pytest.mark.parametrize("v", [(0, 0, 0), (13.4, 0, 0), (0, 13.4, 0), (0, 0, 3.0), (0, 0, -3.0),
                               (40.0, 5.0, 1.0)])
def test_thrust_monotone_in_collective(rp, v):
    """Thrust rises strictly with collective over the control range, in hover, forward
    and sideward flight, descent and climb."""
    th = np.linspace(rp.collective_min, rp.collective_max, 200)
    L = rotor_forces(rp, np.tile(np.asarray(v, float), (th.size, 1)), np.zeros(3), th,
                     0.0, 0.0, 1.0, RHO)
    assert np.all(np.diff(L.thrust) > 0)


def test_heave_damping(rp):
    """Descending (v_rel z > 0) increases thrust, climbing decreases it; the hover slope
    matches the closed form of momentum + blade element theory,
    dC_T/dlambda_c = -(sigma a/4)(1 + kappa du/dlambda_c),
    du/dlambda_c = -(u + sigma a/8) / (2 u + kappa sigma a/8), u the ideal inflow.
    (The vortex-ring blend switches on for descent with a continuous slope, so the
    centred difference is exact to O(h): step 1e-6 m/s.)"""
    T = 16500.0 * units.LBF
    th = hover_collective(rp, T, RHO)
    h = 1e-6
    up, dn = _call(rp, v=(0, 0, -h), th=th), _call(rp, v=(0, 0, h), th=th)
    assert dn.thrust > T > up.thrust
    sa = rp.solidity * rp.lift_slope
    u = math.sqrt(T / (RHO * rp.disc_area * rp.tip_speed ** 2) / 2.0)
    du = -(u + sa / 8.0) / (2.0 * u + rp.kappa * sa / 8.0)
    dct = -(sa / 4.0) * (1.0 + rp.kappa * du)
    slope = (up.thrust - dn.thrust) / (2 * h / rp.tip_speed) / (RHO * rp.disc_area * rp.tip_speed ** 2)
    assert slope == pytest.approx(dct, rel=1e-6)
    # in forward flight (44 ft/s) too
    f_up = _call(rp, v=(13.4, 0, -0.5), th=th).thrust
    f_dn = _call(rp, v=(13.4, 0, 0.5), th=th).thrust
    assert f_dn > f_up


# --------------------------------------------------------------------------- flapping
def _flap_reference(rp, v, om, th, lat, lon, d, rho):
    """Coning and TPP tilt from the real first-harmonic equations (harmonic balance of
    the flap equation, derived symbolically), solved as a 3x3 linear system in the
    counter-clockwise frame. Returns (a0, tilt_forward, tilt_right) in body axes."""
    vt, Om = rp.tip_speed, rp.omega
    mx, my = v[0] / vt, d * v[1] / vt
    pb, qb = d * om[0] / Om, om[1] / Om
    gam = rp.lock_number * rho / 1.225
    nu2 = rp.nu2
    tw = rp.twist
    L = rotor_forces(rp, np.asarray(v, float), np.asarray(om, float), th, lat, lon, d, rho)
    lam = float(L.inflow_ratio)
    # the skewed wake's inflow x (l1c cos psi + l1s sin psi), along the in-plane airflow:
    # k_x lambda_i = f lambda_i tan(chi/2) = f lambda_i mu / (sqrt(mu^2 + lambda^2) + |lambda|)
    mu = math.hypot(mx, my)
    kl = (rp.inflow_gradient_factor * float(L.induced_inflow_ratio)
          / (math.hypot(mu, lam) + abs(lam)))
    l1c, l1s = kl * mx, -kl * my          # largest at the downwind edge of the disc
    eps0 = 8 * (nu2 - 1) / rp.lock_number
    C = -(lon + 1j * d * lat) * (1 - 1j * eps0) / math.sqrt(1 + eps0 ** 2)
    t1s, t1c = C.real, C.imag
    g = gam
    # unknowns x = (b0, b1c, b1s); rows e0, ec, es (coefficients from the derivation)
    A = np.array([
        [nu2, 0.0, 0.0],
        [g * mx / 6, g * mx * my / 8 + nu2 - 1, g * (mx ** 2 - my ** 2) / 16 + g / 8],
        [-g * my / 6, g * (mx ** 2 - my ** 2) / 16 - g / 8, -g * mx * my / 8 + nu2 - 1]])
    rhs0 = (g * lam / 6 - g * mx ** 2 * th / 8 + g * mx ** 2 * tw / 96 - g * mx * pb / 12
            - g * mx * t1s / 6 - g * my ** 2 * th / 8 + g * my ** 2 * tw / 96 - g * my * qb / 12
            - g * my * t1c / 6 - g * th / 8 - g * tw / 160 + g * (mx * l1s + my * l1c) / 12)
    rhsc = (g * lam * my / 4 - g * mx ** 2 * t1c / 16 - g * mx * my * t1s / 8
            - 3 * g * my ** 2 * t1c / 16 - g * my * th / 3 - g * qb / 8 - g * t1c / 8 - 2 * pb
            + g * l1c / 8)
    rhss = (g * lam * mx / 4 - 3 * g * mx ** 2 * t1s / 16 - g * mx * my * t1c / 8
            - g * mx * th / 3 - g * my ** 2 * t1s / 16 - g * pb / 8 - g * t1s / 8 + 2 * qb
            + g * l1s / 8)
    b0, b1c, b1s = np.linalg.solve(A, -np.array([rhs0, rhsc, rhss]))
    return b0, b1c, -d * b1s, L


def test_flapping_matches_harmonic_balance(rp):
    """Closed form: the coning and the two TPP tilts equal the solution of the real 3x3
    harmonic-balance system of the flap equation (hinge offset, Lock number at the actual
    density, body rates, cyclic, any in-plane airflow, both rotation senses, the skewed
    wake's inflow gradient: the vehicle file's and none)."""
    rng = np.random.default_rng(7)
    for i in range(40):
        if i == 20:
            rp = dataclasses.replace(rp, inflow_gradient_factor=0.0)
        v = rng.normal(0.0, 15.0, 3)
        om = rng.normal(0.0, 0.2, 3)
        th, lat, lon = 0.18 + 0.05 * rng.normal(), 0.08 * rng.normal(), 0.08 * rng.normal()
        d = rng.choice([-1.0, 1.0])
        rho = 0.9 + 0.4 * rng.random()
        b0, fwd, right, L = _flap_reference(rp, v, om, th, lat, lon, d, rho)
        assert float(L.coning) == pytest.approx(b0, abs=1e-13)
        assert float(L.flap_lon) == pytest.approx(-fwd, abs=1e-13)
        assert float(L.flap_lat) == pytest.approx(right, abs=1e-13)


def test_forward_flight_blowback_closed_form():
    """Closed form (Johnson, centrally hinged blade, no cyclic, uniform inflow): in forward flight the TPP
    tilts back by a1 = (8/3 mu theta - 2 mu lambda)/(1 - mu^2/2) and toward the advancing
    side by (4/3 mu a0)/(1 + mu^2/2): right for a counter-clockwise rotor, left for a
    clockwise one. The thrust tilts with it (H-force aft)."""
    sec = dict(RAW["rotor"], hinge_offset_ratio=0.0, inflow_gradient_factor=0.0)
    rp0 = RotorParams.from_toml(sec)
    V = 40.0
    th = 0.17
    L = rotor_forces(rp0, np.array([[V, 0, 0], [V, 0, 0]]), np.zeros(3), th, 0.0, 0.0, DIRS, RHO)
    mu, lam, a0 = V / rp0.tip_speed, L.inflow_ratio, L.coning
    a1 = (8.0 / 3.0 * mu * th - 2.0 * mu * lam) / (1.0 - 0.5 * mu * mu)
    b1 = (4.0 / 3.0 * mu * a0) / (1.0 + 0.5 * mu * mu)
    assert L.flap_lon == pytest.approx(a1, rel=1e-12)
    assert np.all(L.flap_lon > 0)
    assert L.flap_lat == pytest.approx(b1 * DIRS, rel=1e-12)
    assert np.all(L.force_b[:, 0] < 0)
    assert np.all(L.h_force > 0)
    assert np.sign(L.force_b[:, 1]) == pytest.approx(DIRS)


def test_transverse_flow_effect(rp):
    """Closed form (centrally hinged blade, small mu): the skewed wake's inflow gradient
    k_x lambda_i x cos(psi) tilts the TPP toward the advancing side by k_x lambda_i (a
    cos psi inflow, forced at resonance against the aerodynamic flap damping, answers
    90 deg later), k_x = f tan(chi/2), chi = atan(mu/lambda): right for a counter-clockwise
    rotor, left for a clockwise one, within 3 % at 44 ft/s (the mu^2 terms); thrust and
    coning unchanged (to 1e-6 relative); nothing in hover."""
    rp0 = dataclasses.replace(rp, hinge_offset=0.0)
    rpu = dataclasses.replace(rp0, inflow_gradient_factor=0.0)
    assert rp0.inflow_gradient_factor > 0
    V = 44.0 * units.FT
    for d in (1.0, -1.0):
        th = float(trim_collective(rpu, 50000.0, RHO, v_rel_b=(V, 0, 0), direction=d)[0])
        L1 = _call(rp0, v=(V, 0, 0), th=th, d=d)
        L0 = _call(rpu, v=(V, 0, 0), th=th, d=d)
        mu, lam, li = float(L1.advance_ratio), float(L1.inflow_ratio), float(L1.induced_inflow_ratio)
        kx = rp0.inflow_gradient_factor * math.tan(0.5 * math.atan2(mu, lam))
        assert float(L1.flap_lat - L0.flap_lat) == pytest.approx(d * kx * li, rel=0.03)
        assert float(L1.thrust) == pytest.approx(float(L0.thrust), rel=1e-6)
        assert float(L1.coning) == pytest.approx(float(L0.coning), rel=1e-6)
        h1, h0 = _call(rp0, th=th, d=d), _call(rpu, th=th, d=d)
        assert float(h1.flap_lat) == pytest.approx(float(h0.flap_lat), abs=1e-15)


def test_lateral_flapping_flips_with_direction(rp):
    """In forward flight the longitudinal flapping is the same for both rotation senses,
    the lateral flapping, side force, roll and yaw moments flip sign (mirror images)."""
    L = _call(rp, v=np.tile([30.0, 0.0, 0.5], (2, 1)), om=(0, 0.02, 0), th=0.17, d=DIRS)
    assert L.flap_lon[0] == pytest.approx(L.flap_lon[1], rel=1e-12)
    assert L.flap_lat[0] == pytest.approx(-L.flap_lat[1], rel=1e-12)
    assert abs(L.flap_lat[0]) > 1e-3
    assert L.force_b[0, 1] == pytest.approx(-L.force_b[1, 1], rel=1e-12)
    assert L.moment_b[0, 0] == pytest.approx(-L.moment_b[1, 0], rel=1e-12)
    assert L.moment_b[0, 2] == pytest.approx(-L.moment_b[1, 2], rel=1e-12)
    assert L.thrust[0] == pytest.approx(L.thrust[1], rel=1e-12)


def test_mirror_symmetry(rp):
    """A clockwise rotor is the mirror image (body x-z plane) of a counter-clockwise one:
    with v_y, p, r and lateral cyclic mirrored, F_y, M_x, M_z and the lateral tilt mirror
    and everything else is equal."""
    rng = np.random.default_rng(3)
    v = rng.normal(0, 10, (20, 3))
    om = rng.normal(0, 0.1, (20, 3))
    th, lat, lon = 0.15 + 0.03 * rng.normal(size=20), 0.05 * rng.normal(size=20), 0.05 * rng.normal(size=20)
    mv, mo = v * [1, -1, 1], om * [-1, 1, -1]
    a = rotor_forces(rp, v, om, th, lat, lon, np.ones(20), RHO)
    b = rotor_forces(rp, mv, mo, th, -lat, lon, -np.ones(20), RHO)
    np.testing.assert_allclose(b.force_b, a.force_b * [1, -1, 1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b.moment_b, a.moment_b * [-1, 1, -1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b.flap_lat, -a.flap_lat, atol=1e-15)
    np.testing.assert_allclose(b.flap_lon, a.flap_lon, atol=1e-15)
    np.testing.assert_allclose(b.power, a.power, rtol=1e-12)


@pytest.mark.parametrize("d", [1.0, -1.0])
def test_cyclic_directions(rp, d):
    """Cyclic is body-fixed for both rotation senses: positive longitudinal cyclic tilts
    the TPP (and the thrust) forward, positive lateral cyclic to the right; in hover the
    tilt equals the cyclic (swashplate phased for the hinge offset) and the hub moment
    pitches or rolls the airframe the same way."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    c = math.radians(3.0)
    lon = _call(rp, th=th, lon=c, d=d)
    lat = _call(rp, th=th, lat=c, d=d)
    eps = 8 * (rp.nu2 - 1) / (rp.lock_number * RHO / 1.225)
    # (the swashplate is phased at 1.225 kg/m^3: a 1e-8 cross-coupling at the file's rho)
    assert lon.force_b[0] > 0 and abs(lon.force_b[1]) < 1e-6 * lon.thrust
    assert lon.flap_lon == pytest.approx(-c / math.sqrt(1 + eps ** 2), rel=1e-6)
    assert lon.moment_b[1] < 0                       # nose down
    assert lat.force_b[1] > 0 and abs(lat.force_b[0]) < 1e-6 * lat.thrust
    assert lat.flap_lat == pytest.approx(c / math.sqrt(1 + eps ** 2), rel=1e-6)
    assert lat.moment_b[0] > 0                       # right wing down
    assert lon.force_b[0] == pytest.approx(lon.thrust * math.sin(-float(lon.flap_lon)), rel=1e-3)
    assert lon.moment_b[1] == pytest.approx(-rp.hub_stiffness * -float(lon.flap_lon), rel=1e-12)


def test_sideward_flight_symmetric_with_forward(rp):
    """The rotor is axisymmetric: flight in any in-plane direction gives the same thrust,
    power, coning, tilt magnitude and in-plane force magnitude as forward flight, the
    tilt and force rotated with the airflow (blowback away from the relative wind)."""
    V = 25.0
    ang = np.linspace(0, 2 * np.pi, 9)[:-1]
    v = np.c_[V * np.cos(ang), V * np.sin(ang), np.full(8, 0.3)]
    for d in (1.0, -1.0):
        L = rotor_forces(rp, v, np.zeros(3), 0.17, 0.0, 0.0, d, RHO)
        for f in (L.thrust, L.power, L.coning, np.hypot(L.flap_lon, L.flap_lat),
                  np.hypot(L.force_b[:, 0], L.force_b[:, 1])):
            np.testing.assert_allclose(f, f[0], rtol=1e-12)
        # the in-plane force has a component against the relative airflow
        along = (L.force_b[:, 0] * np.cos(ang) + L.force_b[:, 1] * np.sin(ang))
        assert np.all(along < 0)


def test_crosswind_hover_needs_lateral_cyclic_into_wind(rp):
    """Crosswind hover (the paper's Fig. 5 trim): a wind from the right blows the TPP to
    the left, so zero side force needs positive (rightward) lateral cyclic, the same for
    both rotation senses and growing with the wind."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    need = []
    for w in (2.0, 4.0):
        cyc = []
        for d in (1.0, -1.0):
            def fy(lat):
                return _call(rp, v=(0.0, w, 0.0), th=th, lat=lat, d=d).force_b[1]
            lat, h = 0.0, 1e-6
            for _ in range(6):
                lat -= fy(lat) * 2 * h / (fy(lat + h) - fy(lat - h))
            cyc.append(lat)
        assert cyc[0] > 0 and cyc[1] > 0
        need.append(cyc[0])
    assert need[1] > need[0]


# --------------------------------------------------------------------------- damping
def test_pitch_rate_damping(rp):
    """Body pitch rate: the rotor lags the shaft, so q > 0 (nose up) tilts the TPP forward
    relative to the shaft, giving a forward hub force (the hub, above the c.g., moves aft)
    and a nose-down hub moment: both oppose q. Closed form for a centrally hinged rotor in
    hover: the tilt is 16 q / (gamma Omega)."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    q = 0.05
    for d in (1.0, -1.0):
        L0 = _call(rp, th=th, d=d)
        L = _call(rp, om=(0, q, 0), th=th, d=d)
        assert L.flap_lon < 0
        assert L.force_b[0] > 0
        assert L.moment_b[1] < 0
        # moment about a c.g. 12 m below the hub opposes q
        m_cg = L.moment_b[1] - L0.moment_b[1] + (-12.0) * L.force_b[0]
        assert m_cg < 0
    rp0 = RotorParams.from_toml(dict(RAW["rotor"], hinge_offset_ratio=0.0))
    L = _call(rp0, om=(0, q, 0), th=th)
    gam = rp0.lock_number * RHO / 1.225
    assert -L.flap_lon == pytest.approx(16 * q / (gam * rp0.omega), rel=1e-9)


def test_roll_rate_damping(rp):
    """Roll rate p > 0 (right side down) tilts the TPP left relative to the shaft: a
    leftward hub force and a negative rolling moment, opposing p."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    for d in (1.0, -1.0):
        L = _call(rp, om=(0.05, 0, 0), th=th, d=d)
        assert L.flap_lat < 0
        assert L.force_b[1] < 0
        assert L.moment_b[0] < 0


# --------------------------------------------------------------------------- torque, power
def test_torque_reaction_sign_and_cancellation(rp):
    """The engine drives a counter-clockwise rotor (direction +1, seen from above) about
    -z_b; the airframe feels +Q about +z_b (nose right). Opposite senses give opposite
    yaw moments, so the vehicle's pairs (directions [1, -1, 1, -1]) cancel in hover and in
    symmetric forward flight."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    dirs = np.array([1.0, -1.0, 1.0, -1.0])
    for v in ((0, 0, 0), (20.0, 0, 0.3)):
        L = rotor_forces(rp, np.tile(np.asarray(v, float), (4, 1)), np.zeros(3), th, 0.0, 0.0,
                         dirs, RHO)
        assert np.all(L.torque > 0)
        np.testing.assert_allclose(L.moment_b[:, 2], dirs * L.torque, rtol=1e-14)
        assert L.moment_b[0, 2] > 0
        assert abs(L.moment_b[:, 2].sum()) < 1e-9 * L.torque[0]


def test_power_balance(rp):
    """Energy balance within the model: P = Q Omega = induced (T lambda_i Omega R) +
    profile + F . v_rel, for arbitrary states; climb costs T V_c; at high advance ratio the
    induced power tends to Glauert's kappa T^2 / (2 rho A V)."""
    rng = np.random.default_rng(11)
    v = rng.normal(0, 15, (50, 3))
    om = rng.normal(0, 0.1, (50, 3))
    L = rotor_forces(rp, v, om, 0.15, 0.02, -0.03, 1.0, RHO)
    np.testing.assert_allclose(L.power, L.power_induced + L.power_profile + L.power_parasite,
                               rtol=1e-12)
    np.testing.assert_allclose(L.power_parasite, np.einsum("ij,ij->i", L.force_b, v), rtol=1e-12)
    np.testing.assert_allclose(L.torque * rp.omega, L.power, rtol=1e-14)
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    Vc = 1.0
    a = _call(rp, v=(0, 0, -Vc), th=th)
    assert a.power_parasite == pytest.approx(a.thrust * Vc, rel=1e-12)
    V = 49.0                                                  # 160 ft/s
    b = _call(rp, v=(V, 0, 0), th=th)
    glauert = rp.kappa * b.thrust ** 2 / (2 * RHO * rp.disc_area * V)
    assert b.power_induced == pytest.approx(glauert, rel=0.02)


# --------------------------------------------------------------------------- numerics
def test_vortex_ring_state_finite_and_bounded(rp):
    """Axial descent through the vortex ring state to the windmill brake state: all loads
    finite and continuous; the momentum induced velocity of the empirical blend peaks at
    1.25 to 1.8 v_h (v_h of the actual thrust; measured ~2) and approaches Glauert's
    windmill branch at V_c = -3 v_h (within 10 %)."""
    th = hover_collective(rp, 16500.0 * units.LBF, RHO)
    Vd = np.linspace(0.0, 150.0, 7501)
    L = rotor_forces(rp, np.c_[np.zeros_like(Vd), np.zeros_like(Vd), Vd], np.zeros(3), th,
                     0.0, 0.0, 1.0, RHO)
    for f in (L.force_b, L.moment_b, L.power, L.inflow_ratio):
        assert np.all(np.isfinite(f))
    assert np.max(np.abs(np.diff(L.thrust))) < 0.01 * L.thrust[0]
    vi = L.induced_inflow_ratio * rp.tip_speed / rp.kappa             # momentum value
    vh = np.sqrt(L.thrust / (2 * RHO * rp.disc_area))
    assert 1.25 < np.max(vi / vh) < 1.8
    i = np.argmin(np.abs(Vd / vh - 3.0))
    x = -Vd[i] / vh[i]
    windmill = -x / 2 - math.sqrt(x * x / 4 - 1)
    assert vi[i] / vh[i] == pytest.approx(windmill, rel=0.10)


def test_finite_differences_are_clean(rp):
    """Smoothness: centred differences with steps 1e-6 and 1e-5 (relative) agree, for
    every input, at hover (mu = 0) and in forward flight, so linearization by finite
    differences is well defined."""
    th = float(hover_collective(rp, 16500.0 * units.LBF, RHO))
    for v0 in (np.zeros(3), np.array([13.4, 0.5, 0.2])):
        x0 = np.r_[v0, 0.01, 0.02, 0.0, th, 0.01, -0.01]

        def f(x):
            L = _call(rp, v=x[:3], om=x[3:6], th=x[6], lat=x[7], lon=x[8], d=-1.0)
            return np.r_[L.force_b, L.moment_b, L.power]
        scale = np.abs(f(x0)) + 1.0
        for i in range(9):
            s = max(abs(x0[i]), 1.0 if i < 3 else 0.1)
            J = []
            for h in (1e-6 * s, 1e-5 * s):
                e = np.zeros(9)
                e[i] = h
                J.append((f(x0 + e) - f(x0 - e)) / (2 * h))
            np.testing.assert_allclose(J[0] * s, J[1] * s, atol=2e-6 * scale.max(), rtol=1e-5)


def test_batch_equivalence(rp):
    """A (N, 4) batch gives the same results as per-rotor calls."""
    rng = np.random.default_rng(5)
    N = 6
    v = rng.normal(0, 10, (N, 4, 3))
    om = rng.normal(0, 0.1, (N, 4, 3))
    th = 0.15 + 0.03 * rng.normal(size=(N, 4))
    lat, lon = 0.05 * rng.normal(size=(N, 4)), 0.05 * rng.normal(size=(N, 4))
    d = np.tile([1.0, -1.0, 1.0, -1.0], (N, 1))
    B = rotor_forces(rp, v, om, th, lat, lon, d, RHO)
    for i in range(N):
        for j in range(4):
            S = rotor_forces(rp, v[i, j], om[i, j], th[i, j], lat[i, j], lon[i, j], d[i, j], RHO)
            for name in S._fields:
                np.testing.assert_allclose(getattr(B, name)[i, j], getattr(S, name), rtol=1e-13,
                                           atol=1e-12, err_msg=name)
    # one vehicle: (4, 3) velocities with a shared (3,) body rate, as the adapter calls it
    one = rotor_forces(rp, v[0], om[0, 0], th[0], lat[0], lon[0], d[0], RHO)
    ref = rotor_forces(rp, v[0], np.tile(om[0, 0], (4, 1)), th[0], lat[0], lon[0], d[0], RHO)
    np.testing.assert_allclose(one.force_b, ref.force_b, rtol=1e-14)
    # scalar velocity with a batch of collectives broadcasts
    sw = rotor_forces(rp, np.zeros(3), np.zeros(3), np.array([0.1, 0.2]), 0.0, 0.0, 1.0, RHO)
    assert sw.thrust.shape == (2,) and sw.thrust[1] > sw.thrust[0]


def test_trim_collective_in_forward_flight(rp):
    """The trim helper finds the collective of a required thrust with a fixed number of
    vectorized Newton steps, in hover and forward flight."""
    T = np.array([6500.0, 16500.0]) * units.LBF
    for v in ((0, 0, 0), (13.4, 0, 0), (40.0, 0, 0)):
        th, L = trim_collective(rp, T, RHO, v_rel_b=v)
        np.testing.assert_allclose(L.thrust, T, rtol=1e-10)


# --------------------------------------------------------------------------- parameters
@pytest.mark.parametrize("key,value", [
    ("solidity", 2.0), ("solidity", "high"), ("tip_speed_ft_s", float("nan")),
    ("lock_number", float("inf")), ("hinge_offset_ratio", -0.1), ("blade_count", 2.5),
    ("induced_power_factor", 0.9), ("collective_max_deg", -5.0),
])
def test_bad_parameter_names_field_and_range(key, value):
    """A non-numeric, non-finite or out-of-range [rotor] value raises ParameterError
    naming the field (rotor.<key>) and, for numbers, the accepted range."""
    sec = dict(RAW["rotor"], **{key: value})
    with pytest.raises(ParameterError) as e:
        RotorParams.from_toml(sec)
    msg = str(e.value)
    assert f"rotor.{key}" in msg
    if isinstance(value, float) and math.isfinite(value):
        assert "range" in msg or "integer in [" in msg


def test_missing_parameter():
    """A missing field is named with its accepted range."""
    sec = dict(RAW["rotor"])
    del sec["lock_number"]
    with pytest.raises(ParameterError, match=r"rotor\.lock_number: missing"):
        RotorParams.from_toml(sec)


def test_units_conversion(rp):
    """Paper units to SI once at load: diameter 56 ft (T1), tip speed, twist."""
    assert rp.diameter / units.FT == pytest.approx(56.0)
    assert rp.tip_speed / units.FT == pytest.approx(RAW["rotor"]["tip_speed_ft_s"])
    assert rp.twist / units.DEG == pytest.approx(RAW["rotor"]["twist_deg"])
    assert rp.omega / units.RPM == pytest.approx(RAW["rotor"]["tip_speed_ft_s"] / 28.0 * 60 / (2 * math.pi))


# ---------------------------------------------------------------------------- ground effect
def _same_power_thrust_ratio(rp, height, th0=0.15, rho=1.225):
    """Hover: the thrust at ``height`` (m) with the collective that gives the shaft power of
    collective ``th0`` out of ground effect, over the thrust out of it (Newton on the
    collective)."""
    z3 = np.zeros(3)
    oge = rotor_forces(rp, z3, z3, th0, 0.0, 0.0, 1.0, rho)
    th, h = th0, 1e-6
    for _ in range(40):
        f = rotor_forces(rp, z3, z3, th, 0.0, 0.0, 1.0, rho, height).power - oge.power
        dp = (rotor_forces(rp, z3, z3, th + h, 0.0, 0.0, 1.0, rho, height).power
              - rotor_forces(rp, z3, z3, th - h, 0.0, 0.0, 1.0, rho, height).power) / (2 * h)
        th = th - f / dp
        if abs(f) < 1e-9 * float(oge.power):
            break
    ige = rotor_forces(rp, z3, z3, th, 0.0, 0.0, 1.0, rho, height)
    return float(ige.thrust / oge.thrust), float(ige.ground_effect), th, th0


@pytest.mark.parametrize("z_over_R", [1.0, 1.5, 2.0, 4.0])
def test_ground_effect_is_cheeseman_and_bennett_at_the_same_power(rp, z_over_R):
    """Closed form (Cheeseman & Bennett, ARC R&M 3021, 1955): hovering with the hub at z
    above the ground, the same shaft power gives T / T_inf = 1 / (1 - (R / 4 z)^2) (the
    fade-out starts at 2 diameters, z = 4 R), to 1e-9; the reported ratio is the same."""
    ratio, k, th, th0 = _same_power_thrust_ratio(rp, z_over_R * rp.radius)
    closed = 1.0 / (1.0 - (1.0 / (4.0 * z_over_R)) ** 2)
    assert ratio == pytest.approx(closed, rel=1e-9)
    assert k == pytest.approx(closed, rel=1e-12)


def test_ground_effect_same_thrust_needs_less_collective_and_fades_out(rp):
    """Direction and validity range: near the ground the same collective gives more thrust
    (so the same thrust needs less); the ratio falls with height, continuously through the
    fade-out (C1 smoothstep from 2 to 3 diameters), and is exactly 1 above 3 diameters and
    with ground_effect off (the out-of-ground-effect loads bit for bit)."""
    z3 = np.zeros(3)
    oge = rotor_forces(rp, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225)
    near = rotor_forces(rp, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225, 1.7 * rp.radius)
    assert near.thrust > oge.thrust
    hs = np.linspace(0.5, 8.0, 400) * rp.radius
    k = rotor_forces(rp, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225, hs).ground_effect
    assert np.all(np.diff(k) <= 0.0) and k[0] == pytest.approx(4.0 / 3.0)
    for z in (rp.ground_effect_fade_start_diameters * rp.diameter,
              rp.ground_effect_fade_end_diameters * rp.diameter):   # no jump at the fade's ends
        lo, hi = rotor_forces(rp, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225, np.array([z * (1 - 1e-9), z * (1 + 1e-9)])
                              ).ground_effect
        assert abs(hi - lo) < 1e-9
    far = rotor_forces(rp, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225, 3.0 * rp.diameter + 1e-9)
    for name in far._fields:
        np.testing.assert_array_equal(getattr(far, name), getattr(oge, name))
    off = dataclasses.replace(rp, ground_effect=False)
    low = rotor_forces(off, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225, 0.6 * rp.radius)
    np.testing.assert_array_equal(low.thrust, rotor_forces(off, z3, z3, 0.15, 0.0, 0.0, 1.0, 1.225).thrust)


def test_ground_effect_vehicle_file_switch():
    """The vehicle file's [rotor] ground_effect = false turns it off; the fade heights are
    read in rotor diameters, out-of-range values named (closed form of the reader)."""
    from hla_mj.core.validation import ParameterError
    sec = dict(RAW["rotor"])
    assert RotorParams.from_toml(sec).ground_effect is True
    assert RotorParams.from_toml(dict(sec, ground_effect=False)).ground_effect is False
    with pytest.raises(ParameterError, match="ground_effect_fade_end_diameters"):
        RotorParams.from_toml(dict(sec, ground_effect_fade_start_diameters=2.0,
                                   ground_effect_fade_end_diameters=1.0))
