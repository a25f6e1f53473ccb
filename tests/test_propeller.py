"""The LPU propeller model (hla_mj.forces.propeller): zero-thrust pitch, thrust against
advance ratio, momentum limits, torque reaction, batching, parameter checks.

Parameters come from models/bqr/vehicle.toml, read directly.
"""
import math
import pathlib
import tomllib

import numpy as np
import pytest

from hla_mj import units
from hla_mj.forces.propeller import (PropellerParams, propeller_forces, propeller_static_power,
                                     zero_thrust_collective)
from hla_mj.core.validation import ParameterError

TOML = pathlib.Path(__file__).resolve().parents[1] / "models" / "bqr" / "vehicle.toml"
RAW = tomllib.loads(TOML.read_text())
RHO = RAW["environment"]["air_density_slug_ft3"] * units.SLUG_FT3


@pytest.fixture(scope="module")
def pp():
    return PropellerParams.from_toml(RAW["propeller"])


def _call(pp, v=(0.0, 0.0, 0.0), th=0.3, d=1.0, rho=RHO):
    return propeller_forces(pp, np.asarray(v, float), np.zeros(3), th, d, rho)


def _vx(V):
    V = np.atleast_1d(np.asarray(V, float))
    return np.c_[V, np.zeros_like(V), np.zeros_like(V)]


def test_zero_thrust_collective_exists(pp):
    """Closed form: a zero-thrust collective exists at every advance ratio up to the top
    speed, theta = (lambda_c/2 + theta_tw mu^2/8)/(1/3 + mu^2/2), inside the pitch range;
    the power there is the profile power sigma cd0/8 (1 + 3 mu^2) rho A (Omega R)^3, small
    (10 to 50 hp), and in hover it is 24 hp for the vehicle file's propeller."""
    V = np.array([0.0, 13.4, 30.0, 46.3])                      # 0 .. 152 ft/s
    v = np.c_[V, [0.0, 1.0, -2.0, 0.5], [0.0, 0.5, 1.0, -1.0]]
    th = zero_thrust_collective(pp, v)
    assert np.all((pp.collective_min < th) & (th < pp.collective_max))
    L = propeller_forces(pp, v, np.zeros(3), th, 1.0, RHO)
    assert np.max(np.abs(L.thrust)) < 1e-9
    assert np.max(np.abs(L.induced_inflow_ratio)) < 1e-12
    mu2 = (v[:, 1] ** 2 + v[:, 2] ** 2) / pp.tip_speed ** 2
    p0 = pp.solidity * pp.cd0 / 8.0 * RHO * pp.disc_area * pp.tip_speed ** 3 * (1 + 3 * mu2)
    np.testing.assert_allclose(L.power_profile, p0, rtol=1e-12)
    hp = L.power / units.HP
    assert np.all((10.0 < hp) & (hp < 50.0))
    assert float(propeller_static_power(pp, RHO)) / units.HP == pytest.approx(23.61, abs=0.01)


@pytest.mark.parametrize("pitch_deg", [15.0, 25.0, 35.0])
def test_thrust_decreases_with_advance_ratio(pp, pitch_deg):
    """At fixed blade pitch the thrust falls monotonically as the advance ratio
    J = V/(nD) grows from 0 to the airship's top speed (160 ft/s)."""
    V = np.linspace(0.0, 160.0 * units.FT, 200)
    L = propeller_forces(pp, _vx(V), np.zeros(3), math.radians(pitch_deg), 1.0, RHO)
    assert np.all(np.diff(L.thrust) < 0)
    np.testing.assert_allclose(L.advance_ratio, V / (pp.omega / (2 * math.pi) * pp.diameter),
                               rtol=1e-12)


def test_power_at_least_ideal_momentum_power(pp):
    """Momentum theory: for positive thrust the shaft power is at least the ideal power
    T (V/2 + sqrt((V/2)^2 + T/(2 rho A))) (ideal efficiency limit), over pitch and speed."""
    for V in (0.0, 13.4, 30.0, 46.3):
        th = np.radians(np.linspace(5.0, 40.0, 30)) + zero_thrust_collective(pp, _vx(V))[0]
        L = propeller_forces(pp, np.tile(_vx(V), (30, 1)), np.zeros(3), th, 1.0, RHO)
        T = L.thrust
        assert np.all(T > 0)
        ideal = T * (V / 2 + np.sqrt((V / 2) ** 2 + T / (2 * RHO * pp.disc_area)))
        assert np.all(L.power > ideal)
        if V > 0:
            eta = T * V / L.power
            assert np.all(eta < 1.0)


def test_static_figure_of_merit(pp):
    """Static figure of merit T^1.5/sqrt(2 rho A)/P in the plausible range of propellers
    (0.6 to 0.86) at 1000 to 5000 lb; the static induced velocity is kappa times the
    momentum value (closed form)."""
    th = np.radians(np.linspace(8.0, 35.0, 20))
    L = propeller_forces(pp, np.zeros((20, 3)), np.zeros(3), th, 1.0, RHO)
    T = L.thrust
    sel = (T > 1000 * units.LBF) & (T < 5000 * units.LBF)
    assert sel.sum() > 5
    fm = T ** 1.5 / np.sqrt(2 * RHO * pp.disc_area) / L.power
    assert np.all((0.6 < fm[sel]) & (fm[sel] < 0.86))
    vi = L.induced_inflow_ratio * pp.tip_speed
    np.testing.assert_allclose(vi, pp.kappa * np.sqrt(T / (2 * RHO * pp.disc_area)), rtol=1e-10)


def test_power_balance_and_torque_reaction(pp):
    """Energy balance within the model: P = Q Omega = induced + profile + F . v_rel; the
    torque reaction is -direction * Q about x (direction +1 turns clockwise seen from
    behind, about +x), so opposite pairs cancel; thrust is along +x."""
    rng = np.random.default_rng(2)
    v = np.c_[rng.uniform(0, 45, 40), rng.normal(0, 3, 40), rng.normal(0, 3, 40)]
    th = np.radians(rng.uniform(5, 35, 40))
    d = np.tile([1.0, -1.0], 20)
    L = propeller_forces(pp, v, np.zeros(3), th, d, RHO)
    np.testing.assert_allclose(L.power, L.power_induced + L.power_profile + L.power_parasite,
                               rtol=1e-12)
    np.testing.assert_allclose(L.power_parasite, np.einsum("ij,ij->i", L.force_b, v), rtol=1e-12)
    np.testing.assert_allclose(L.torque * pp.omega, L.power, rtol=1e-14)
    np.testing.assert_allclose(L.moment_b[:, 0], -d * L.torque, rtol=1e-14)
    assert np.all(L.moment_b[:, 1:] == 0.0)
    np.testing.assert_allclose(L.force_b[:, 0], L.thrust, rtol=1e-14)
    pair = propeller_forces(pp, np.tile(v[:1], (2, 1)), np.zeros(3), th[0], [1.0, -1.0], RHO)
    assert abs(pair.moment_b[:, 0].sum()) < 1e-9 * pair.torque[0]
    assert pair.moment_b[0, 0] < 0


def test_static_thrust_closed_form(pp):
    """Closed form of blade element + momentum theory in static conditions:
    C_T = (sigma a/2)(theta/3 - lambda/2), lambda = kappa sqrt(C_T/2)."""
    th = math.radians(20.0)
    L = _call(pp, th=th)
    ct = L.thrust_coefficient
    sa = pp.solidity * pp.lift_slope
    assert ct == pytest.approx(sa / 2 * (th / 3 - pp.kappa * math.sqrt(ct / 2) / 2), rel=1e-12)
    assert L.thrust == pytest.approx(ct * RHO * pp.disc_area * pp.tip_speed ** 2, rel=1e-12)


def test_normal_force_opposes_edgewise_flow(pp):
    """The in-plane (normal) force of a propeller in non-axial flow opposes the hub's
    edgewise motion relative to the air (the "propeller fin" effect), with the closed-form
    magnitude (sigma/4)(cd0 + a lambda (theta - theta_tw/4)) rho A (Omega R)^2 mu."""
    th = math.radians(25.0)
    v = np.array([[20.0, 3.0, 0.0], [20.0, 0.0, -2.0], [20.0, -1.0, 1.5]])
    L = propeller_forces(pp, v, np.zeros(3), th, 1.0, RHO)
    inplane = L.force_b[:, 1:]
    assert np.all(np.einsum("ij,ij->i", inplane, v[:, 1:]) < 0)
    mu = np.hypot(v[:, 1], v[:, 2]) / pp.tip_speed
    mag = (pp.solidity / 4 * (pp.cd0 + pp.lift_slope * L.inflow_ratio * (th - pp.twist / 4))
           * RHO * pp.disc_area * pp.tip_speed ** 2 * mu)
    np.testing.assert_allclose(np.hypot(inplane[:, 0], inplane[:, 1]), mag, rtol=1e-12)


def test_reverse_thrust_at_speed_finite(pp):
    """Negative pitch at forward speed (reverse thrust, the propeller's vortex-ring
    state) and high pitch give finite, continuous loads."""
    th = np.radians(np.linspace(-10.0, 40.0, 2001))
    for V in (0.0, 20.0, 46.0):
        L = propeller_forces(pp, np.tile(_vx(V), (th.size, 1)), np.zeros(3), th, 1.0, RHO)
        assert np.all(np.isfinite(L.force_b)) and np.all(np.isfinite(L.power))
        assert np.all(np.diff(L.thrust) > 0)
        assert np.max(np.abs(np.diff(L.thrust))) < 0.01 * np.max(np.abs(L.thrust))


def test_batch_equivalence(pp):
    """A (N, 4) batch equals per-propeller calls."""
    rng = np.random.default_rng(4)
    v = np.c_[rng.uniform(0, 40, 12), rng.normal(0, 2, 12), rng.normal(0, 2, 12)].reshape(3, 4, 3)
    th = np.radians(rng.uniform(0, 35, 12)).reshape(3, 4)
    d = np.tile([1.0, -1.0, 1.0, -1.0], (3, 1))
    B = propeller_forces(pp, v, np.zeros(3), th, d, RHO)
    for i in range(3):
        for j in range(4):
            S = propeller_forces(pp, v[i, j], np.zeros(3), th[i, j], d[i, j], RHO)
            for name in S._fields:
                np.testing.assert_allclose(getattr(B, name)[i, j], getattr(S, name),
                                           rtol=1e-13, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("key,value", [
    ("solidity", 2.0), ("solidity", None), ("diameter_ft", float("nan")),
    ("tip_speed_ft_s", 5000.0), ("induced_power_factor", float("-inf")),
    ("collective_max_deg", -20.0),
])
def test_bad_parameter_names_field_and_range(key, value):
    """A non-numeric, non-finite or out-of-range [propeller] value raises ParameterError
    naming the field (propeller.<key>) and, for finite numbers, the accepted range."""
    sec = dict(RAW["propeller"], **{key: value})
    with pytest.raises(ParameterError) as e:
        PropellerParams.from_toml(sec)
    msg = str(e.value)
    assert f"propeller.{key}" in msg
    if isinstance(value, float) and math.isfinite(value):
        assert "range" in msg


def test_units_conversion(pp):
    """Paper units to SI once at load: diameter 13 ft (T1)."""
    assert pp.diameter / units.FT == pytest.approx(13.0)
    assert pp.tip_speed / units.FT == pytest.approx(RAW["propeller"]["tip_speed_ft_s"])
