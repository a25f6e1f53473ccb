"""Viscous hull aerodynamics (hla_mj.forces.hull): closed forms, symmetry,
smoothness, the paper's Fig. 2 statements, and parameter validation."""
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hla_mj.forces.added_mass import kirchhoff_velocity_terms
from hla_mj.forces.hull import HullAeroParams, hull_forces, potential_weight
from hla_mj.core.units import DEG, FT, FT_LBF, LBF, SLUG_FT3
from hla_mj.core.validation import ParameterError

TOML = Path(__file__).resolve().parents[1] / "models" / "bqr" / "vehicle.toml"
V50 = 50.0 * FT                    # the paper's Fig. 2 speed


@pytest.fixture(scope="module")
def raw():
    return tomllib.loads(TOML.read_text())


@pytest.fixture(scope="module")
def hp(raw):
    return HullAeroParams.from_toml(raw["hull_aero"], raw["hull"], raw["added_mass"])


@pytest.fixture(scope="module")
def rho(raw):
    return raw["environment"]["air_density_slug_ft3"] * SLUG_FT3


@pytest.fixture(scope="module")
def diag(raw, hp, rho):
    """The hull's apparent mass by the file's [added_mass] method (issue 26: its own shape)."""
    from hla_mj.vehicle.apparent_mass import hull_apparent_mass
    am = raw["added_mass"]
    return hull_apparent_mass(am["method"], hp.length, hp.diameter, raw["hull"]["profile_exponent"],
                              hp.volume, rho, (am["axial_factor"], am["transverse_factor"],
                                               am["rotational_factor"]), am.get("panel_count", 240))["diag"]


def vel(alpha_deg, beta_deg=0.0, V=V50):
    """Body velocity with the paper's angles: tan(alpha) = w/u, tan(beta) = v/u."""
    a, b = np.radians(alpha_deg), np.radians(beta_deg)
    d = np.stack(np.broadcast_arrays(np.ones_like(a), np.tan(b), np.tan(a)), -1)
    return V * d / np.linalg.norm(d, axis=-1, keepdims=True)


def pitch_vel(alpha_deg, V=V50):
    a = np.radians(np.asarray(alpha_deg, float))
    return V * np.stack([np.cos(a), 0.0 * a, np.sin(a)], -1)


def test_pitch_yaw_symmetry_and_antisymmetry(hp, rho):
    """Closed form (axisymmetry): Z(alpha) = Y(beta = alpha), M(alpha) = -N(beta)
    with r = -q, exactly; and Z, M odd in alpha."""
    a = np.linspace(-89.0, 89.0, 179) * DEG
    q = np.linspace(-0.05, 0.05, 179)
    V = V50
    vp = V * np.stack([np.cos(a), 0 * a, np.sin(a)], -1)
    vy = V * np.stack([np.cos(a), np.sin(a), 0 * a], -1)
    op = np.stack([0 * q, q, 0 * q], -1)
    oy = np.stack([0 * q, 0 * q, -q], -1)
    fp, mp = hull_forces(hp, vp, op, rho)
    fy, my = hull_forces(hp, vy, oy, rho)
    scale_f, scale_m = np.abs(fp).max(), np.abs(mp).max()
    np.testing.assert_allclose(fp[:, 2], fy[:, 1], rtol=0, atol=1e-12 * scale_f)
    np.testing.assert_allclose(fp[:, 0], fy[:, 0], rtol=0, atol=1e-12 * scale_f)
    np.testing.assert_allclose(mp[:, 1], -my[:, 2], rtol=0, atol=1e-12 * scale_m)
    assert np.all(fp[:, 1] == 0) and np.all(mp[:, [0, 2]] == 0)
    # odd in alpha (static)
    f0, m0 = hull_forces(hp, vp, np.zeros_like(vp), rho)
    np.testing.assert_allclose(f0[:, 2], -f0[::-1, 2], atol=1e-9 * scale_f)
    np.testing.assert_allclose(m0[:, 1], -m0[::-1, 1], atol=1e-9 * scale_m)
    np.testing.assert_allclose(f0[:, 0], f0[::-1, 0], atol=1e-9 * scale_f)


def test_oblique_plane_rotational_invariance(hp, rho):
    """Closed form (axisymmetry): rotating velocity and rate about the hull axis by
    any angle rotates force and moment by the same angle."""
    rng = np.random.default_rng(1)
    v = rng.normal(size=(50, 3)) * 10.0
    w = rng.normal(size=(50, 3)) * 0.05
    phi = rng.uniform(0, 2 * np.pi, 50)
    c, s = np.cos(phi), np.sin(phi)
    Rx = np.zeros((50, 3, 3))
    Rx[:, 0, 0] = 1.0
    Rx[:, 1, 1], Rx[:, 1, 2], Rx[:, 2, 1], Rx[:, 2, 2] = c, -s, s, c
    f, m = hull_forces(hp, v, w, rho)
    fr, mr = hull_forces(hp, np.einsum("nij,nj->ni", Rx, v), np.einsum("nij,nj->ni", Rx, w), rho)
    np.testing.assert_allclose(fr, np.einsum("nij,nj->ni", Rx, f), atol=1e-8 * np.abs(f).max())
    np.testing.assert_allclose(mr, np.einsum("nij,nj->ni", Rx, m), atol=1e-8 * np.abs(m).max())


def test_reverse_flow_mirrors_forward_flow(hp, rho):
    """Closed form (fore-aft symmetric hull): reflecting x -> -x maps (u, v, w, p, q, r)
    to (-u, v, w, p, -q, -r) and (X, Y, Z, L, M, N) to (-X, Y, Z, L, -M, -N); the
    Munk moment flips the same way, so the hull total does too."""
    rng = np.random.default_rng(2)
    v = rng.normal(size=(40, 3)) * 10.0
    w = rng.normal(size=(40, 3)) * 0.05
    S = np.array([-1.0, 1.0, 1.0])
    f, m = hull_forces(hp, v, w, rho)
    fm, mm = hull_forces(hp, v * S, -w * S, rho)
    np.testing.assert_allclose(fm, f * S, atol=1e-8 * np.abs(f).max())
    np.testing.assert_allclose(mm, -m * S, atol=1e-8 * np.abs(m).max())


def test_zero_airspeed_and_extreme_attitudes_finite(hp, rho):
    """Closed form: zero force and moment at zero airspeed and rate; finite values for
    pure vertical, sideways, reverse flow and rotation at zero airspeed."""
    f, m = hull_forces(hp, np.zeros(3), np.zeros(3), rho)
    assert np.all(f == 0.0) and np.all(m == 0.0)
    cases = np.array([[0, 0, 10.0], [0, -10.0, 0], [-15.0, 0, 0], [-10.0, 3.0, -4.0],
                      [0, 0, 0], [1e-300, 0, 1e-300]])
    rates = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [0.1, -0.05, 0.02], [0, 0.05, 0], [0, 0, 0]])
    f, m = hull_forces(hp, cases, rates, rho)
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(m))
    assert f[1, 1] > 0 and f[0, 2] < 0         # force opposes the motion
    assert f[2, 0] > 0                         # reverse flow: axial drag forward
    assert m[4, 1] < 0                         # pure pitch rate at V = 0: damped


def test_axial_drag_closed_form(hp, rho):
    """Closed form: axial drag at alpha = 0 is q C_D0 Vol^(2/3), with no normal force or
    moment (only the Munk term of added_mass, zero here, remains)."""
    f, m = hull_forces(hp, np.array([V50, 0, 0]), np.zeros(3), rho)
    q = 0.5 * rho * V50 ** 2
    assert f[0] == pytest.approx(-q * hp.axial_drag_coefficient * hp.volume ** (2 / 3), rel=1e-12)
    assert np.all(f[1:] == 0) and np.all(m == 0)
    # and it falls as cos^2(alpha), reversing in reverse flow
    f30, _ = hull_forces(hp, pitch_vel(30.0), np.zeros(3), rho)
    assert f30[0] == pytest.approx(f[0] * math.cos(30 * DEG) ** 2, rel=1e-12)


def test_crossflow_at_90deg_allen_perkins(hp, rho):
    """Closed form (Allen & Perkins): at alpha = 90 deg the normal force is
    eta C_dc q A_p, with the planform of r = R (1 - |xi|^n)^(1/n) in closed form
    A_p = L R 2 Gamma(1 + 1/n)^2 / Gamma(1 + 2/n); no moment about the c.v."""
    n, L, R = hp.profile_exponent, hp.length, 0.5 * hp.diameter
    a_p = L * R * 2.0 * math.gamma(1 + 1 / n) ** 2 / math.gamma(1 + 2 / n)
    q = 0.5 * rho * V50 ** 2
    expected = hp.crossflow_efficiency * hp.crossflow_drag_coefficient * q * a_p
    f, m = hull_forces(hp, np.array([0.0, 0.0, V50]), np.zeros(3), rho)
    assert -f[2] == pytest.approx(expected, rel=1e-5)
    assert abs(m[1]) < 1e-9 * expected * L
    f, m = hull_forces(hp, np.array([0.0, -V50, 0.0]), np.zeros(3), rho)
    assert f[1] == pytest.approx(expected, rel=1e-5)
    # Example hull: A_p = 20,890 ft^2 (0.845 of L D).
    assert a_p / FT ** 2 == pytest.approx(20890.0, rel=1e-3)


def test_crossflow_damping_integral_closed_form(hp, rho):
    """Closed form: at alpha = 90 deg (no potential terms) the pitch-damping slope is
    -2 eta C_dc rho |w| int r x^2 dx, evaluated by a fine trapezoid of the profile."""
    from hla_mj.core.geometry import hull_radius
    s = np.linspace(0.0, hp.length, 400001)
    x = 0.5 * hp.length - s
    i2 = np.trapezoid(hull_radius(s, hp.length, hp.diameter, hp.profile_exponent) * x * x, s)
    w = 5.0
    dq = 1e-6
    v = np.array([0.0, 0.0, w])
    mp = hull_forces(hp, v, np.array([0, dq, 0]), rho)[1][1]
    mm = hull_forces(hp, v, np.array([0, -dq, 0]), rho)[1][1]
    slope = (mp - mm) / (2 * dq)
    expected = -2.0 * hp.crossflow_efficiency * hp.crossflow_drag_coefficient * rho * w * i2
    assert slope == pytest.approx(expected, rel=2e-3)


def test_jones_delaurier_static_moment_closed_form(raw, rho, diag):
    """Closed form (Jones & DeLaurier truncation): at small alpha the total hull moment
    slope (Munk + viscous) is (k2 - k1) rho V^2 (x_s S_s + V_f), below Munk's
    (k2 - k1) rho V^2 Vol; the hull lifts with slope -(k2 - k1) rho V^2 S_s. Checked with
    separation at 0.8 L (the calibrated vehicle file separates at the tail, 1.0, where the
    correction vanishes)."""
    hp = HullAeroParams.from_toml({**raw["hull_aero"], "separation_station": 0.8}, raw["hull"],
                                  raw["added_mass"])
    h = 1e-6
    v = pitch_vel(np.array([h, -h]) / DEG)
    z = np.zeros((2, 3))
    f, m = hull_forces(hp, v, z, rho)
    _, mk = kirchhoff_velocity_terms(diag, v, z)
    dm = ((m + mk)[0, 1] - (m + mk)[1, 1]) / (2 * h)
    dz = (f[0, 2] - f[1, 2]) / (2 * h)
    k = hp.munk_factor
    assert dm == pytest.approx(k * rho * V50 ** 2 * hp.jd_c0, rel=1e-5)
    assert dz == pytest.approx(-k * rho * V50 ** 2 * hp.area_sep, rel=1e-5)
    munk = (diag[2] - diag[0]) * V50 ** 2
    assert 0.4 < dm / munk < 0.7
    assert k == pytest.approx((diag[2] - diag[0]) / (rho * hp.volume), rel=1e-12)


def test_munk_kept_fraction_in_crossflow_regime(hp, rho, diag):
    """Closed form: beyond alpha_2 the hull's total static moment (Munk + viscous) is
    f_cf times the Munk moment (the cross-flow is centred at the c.v.)."""
    for a in (60.0, 70.0, 80.0, -65.0, 110.0, 120.0, -115.0):
        v = pitch_vel(a)
        _, m = hull_forces(hp, v, np.zeros(3), rho)
        _, mk = kirchhoff_velocity_terms(diag, v, np.zeros(3))
        assert m[1] + mk[1] == pytest.approx(hp.crossflow_munk_fraction * mk[1], rel=1e-9,
                                             abs=1e-9 * abs(mk[1]) + 1e-6)


def test_damping_opposes_rate_and_grows_with_incidence(hp, rho):
    """Published statement (Fig. 2d): the hull damping moment opposes the rate, and its
    slope with q (or r) grows for non-zero alpha (or beta), from the w q cross-flow
    coupling."""
    slopes = []
    for a in (0.0, 10.0, 20.0, 30.0):
        v = pitch_vel(a)
        q = np.linspace(-0.1, 0.1, 41)
        om = np.stack([0 * q, q, 0 * q], -1)
        _, m = hull_forces(hp, np.broadcast_to(v, om.shape), om, rho)
        dm = m[:, 1] - m[20, 1]
        assert np.all(dm[q > 0] < 0) and np.all(dm[q < 0] > 0)
        slopes.append((m[21, 1] - m[19, 1]) / (q[21] - q[19]))
        # yaw: same slope with beta = alpha, r
        _, my = hull_forces(hp, np.broadcast_to(vel(0.0, a), om.shape), om[:, [0, 2, 1]], rho)
        assert (my[21, 2] - my[19, 2]) / (q[21] - q[19]) == pytest.approx(slopes[-1], rel=1e-6)
    slopes = np.array(slopes)
    assert np.all(slopes < 0)
    assert np.all(np.diff(np.abs(slopes)) > 0)
    assert abs(slopes[2]) > 1.3 * abs(slopes[0])


def _fd(fun, x, h):
    return (fun(x + h) - fun(x - h)) / (2 * h)


@pytest.mark.parametrize("edge", ["alpha_1", "alpha_2"])
def test_c1_smooth_across_regime_edges(hp, rho, edge):
    """Smoothness (C1): the centred finite-difference derivatives of Z and M with respect
    to alpha (with a pitch rate and sideslip present) are continuous across alpha_1 and
    alpha_2: the left/right derivative jump vanishes with the step."""
    a0 = getattr(hp, edge)

    def loads(a):
        v = V50 * np.array([np.cos(a), 0.1 * np.sin(a), np.sin(a)])
        v = v / np.linalg.norm(v) * V50
        f, m = hull_forces(hp, v, np.array([0.0, 0.02, 0.01]), rho)
        return np.concatenate([f, m])

    # the edge in total incidence for this direction
    def inc(a):
        v = np.array([np.cos(a), 0.1 * np.sin(a), np.sin(a)])
        return math.atan2(math.hypot(v[1], v[2]), abs(v[0]))

    from scipy.optimize import brentq
    ae = brentq(lambda a: inc(a) - a0, 0.05, 1.5)
    scale = np.abs(np.array([_fd(loads, ae + d, 1e-3) for d in (-0.05, 0.05)])).max(0) + 1.0
    jumps = [np.abs(_fd(loads, ae + 2 * h, h) - _fd(loads, ae - 2 * h, h)) / scale
             for h in (1e-3, 1e-4)]
    # C1: the jump shrinks linearly with the step (a kink would leave it O(1))
    assert jumps[1].max() < 0.01
    assert np.all(jumps[1] <= 0.2 * jumps[0] + 1e-7)


def test_potential_weight_regimes(hp):
    """Closed form: g = 1 in attached flow, 0 beyond alpha_2, 1/2 at mid-blend; the same
    in reverse flow and any roll orientation."""
    mid = 0.5 * (hp.alpha_1 + hp.alpha_2) / DEG
    for a, g in ((0.0, 1.0), (30.0, 1.0), (mid, 0.5), (60.0, 0.0), (90.0, 0.0)):
        assert potential_weight(hp, pitch_vel(a)) == pytest.approx(g, abs=1e-12)
        assert potential_weight(hp, pitch_vel(180.0 - a)) == pytest.approx(g, abs=1e-12)
        assert potential_weight(hp, vel(0.0, a)) == pytest.approx(g, abs=1e-12)


def test_batch_shapes(hp, rho):
    """Closed form: arbitrary leading batch dimensions give the same values as single
    calls; rho may be an array over the batch."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(3, 4, 3)) * 10
    w = rng.normal(size=(3, 4, 3)) * 0.05
    r = rng.uniform(0.9, 1.3, size=(3, 4))
    f, m = hull_forces(hp, v, w, r)
    assert f.shape == (3, 4, 3) and m.shape == (3, 4, 3)
    for i in range(3):
        for j in range(4):
            f1, m1 = hull_forces(hp, v[i, j], w[i, j], r[i, j])
            np.testing.assert_allclose(f[i, j], f1, rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(m[i, j], m1, rtol=1e-12, atol=1e-6)


def test_regression_snapshot_50ft_s(raw, rho, diag):
    """Regression snapshot (the hull model of this version, with the snapshot's own
    coefficients: separation 0.8 L, cross-flow 1.2 x 0.6, independent of later calibration):
    at 50 ft/s and alpha = 10 deg the hull Z force and total static pitching moment
    (Munk + viscous)."""
    hp = HullAeroParams.from_toml({**raw["hull_aero"], "separation_station": 0.8,
                                   "crossflow_drag_coefficient": 1.2, "crossflow_efficiency": 0.6},
                                  raw["hull"], raw["added_mass"])
    v = pitch_vel(10.0)
    f, m = hull_forces(hp, v, np.zeros(3), rho)
    _, mk = kirchhoff_velocity_terms(diag, v, np.zeros(3))
    # issue 26: -5081.5 lb and 4.942e5 ft lb with Lamb's k2 - k1 (0.5727), -5090.3 and 4.953e5
    # with the hull's own (0.5740)
    assert f[2] / LBF == pytest.approx(-5090.3, rel=1e-3)
    assert (m[1] + mk[1]) / FT_LBF == pytest.approx(4.953e5, rel=1e-3)    # 4.942e5 with Lamb's


def _bad(raw, key, value, section="hull_aero"):
    d = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
    if value is None:
        del d[section][key]
    else:
        d[section][key] = value
    return d


@pytest.mark.parametrize("key,value,match", [
    ("separation_station", 1.5, r"hull_aero\.separation_station: 1\.5 is outside"),
    ("crossflow_drag_coefficient", -1.0, r"hull_aero\.crossflow_drag_coefficient"),
    ("axial_drag_coefficient", "0.02", r"hull_aero\.axial_drag_coefficient: expected a number"),
    ("alpha_2_deg", 30.0, r"hull_aero\.alpha_2_deg: 30 must exceed alpha_1_deg"),
    ("alpha_1_deg", None, r"hull_aero\.alpha_1_deg: missing"),
    ("crossflow_munk_fraction", 2.0, r"hull_aero\.crossflow_munk_fraction"),
    ("strip_count", 3, r"hull_aero\.strip_count"),
    ("crossflow_efficiency", float("nan"), r"hull_aero\.crossflow_efficiency"),
])
def test_parameter_errors_name_the_field(raw, key, value, match):
    """Validation: a bad [hull_aero] value raises ParameterError naming the field and
    the accepted range."""
    d = _bad(raw, key, value)
    with pytest.raises(ParameterError, match=match):
        HullAeroParams.from_toml(d["hull_aero"], d["hull"], d["added_mass"])


def test_parameter_errors_hull_section(raw):
    """Validation: bad [hull] geometry raises ParameterError naming hull.<field>."""
    d = _bad(raw, "diameter_ft", 300.0, section="hull")
    with pytest.raises(ParameterError, match=r"hull\.length_ft: must exceed diameter_ft"):
        HullAeroParams.from_toml(d["hull_aero"], d["hull"])
    d = _bad(raw, "volume_ft3", 0.0, section="hull")
    with pytest.raises(ParameterError, match=r"hull\.volume_ft3"):
        HullAeroParams.from_toml(d["hull_aero"], d["hull"])
