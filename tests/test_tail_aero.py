"""Vee-tail aerodynamics (hla_mj.forces.tail): Helmbold lift slope, panel geometry,
dihedral effect and stability statements of the paper's Fig. 2, stall, smoothness,
parameter validation."""
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hla_mj.forces.added_mass import kirchhoff_velocity_terms, spheroid_added_mass
from hla_mj.forces.hull import HullAeroParams, hull_forces
from hla_mj.forces.tail import (TailParams, helmbold_lift_slope, tail_forces,
                                tail_loads_about_cv, tail_panel_geometry)
from hla_mj.core.units import DEG, FT, FT2, FT_LBF, LBF, SLUG_FT3
from hla_mj.core.validation import ParameterError

TOML = Path(__file__).resolve().parents[1] / "models" / "bqr" / "vehicle.toml"
V50 = 50.0 * FT


@pytest.fixture(scope="module")
def raw():
    return tomllib.loads(TOML.read_text())


@pytest.fixture(scope="module")
def tp(raw):
    return TailParams.from_toml(raw["tail"], hull_section=raw["hull"])


@pytest.fixture(scope="module")
def rho(raw):
    return raw["environment"]["air_density_slug_ft3"] * SLUG_FT3


def pitch_vel(a_deg, V=V50):
    a = np.radians(np.asarray(a_deg, float))
    return V * np.stack([np.cos(a), 0 * a, np.sin(a)], -1)


def yaw_vel(b_deg, V=V50):
    b = np.radians(np.asarray(b_deg, float))
    return V * np.stack([np.cos(b), np.sin(b), 0 * b], -1)


def panel_cl(tp, rho, alpha_p, panel=0, V=V50, spanwise=0.0):
    """Lift coefficient of one panel at its own incidence (chord-plane velocity)."""
    geo = tail_panel_geometry(tp)
    n, s = geo["normal_b"][panel], geo["span_direction_b"][panel]
    a = np.asarray(alpha_p, float)
    vp = V * (np.cos(a)[..., None] * np.array([1.0, 0, 0]) + np.sin(a)[..., None] * n) \
        + spanwise * s
    v2 = np.zeros(vp.shape[:-1] + (2, 3))
    v2[..., panel, :] = vp
    f, _ = tail_forces(tp, v2, rho)
    lift_dir = np.sin(a)[..., None] * np.array([1.0, 0, 0]) - np.cos(a)[..., None] * n
    return np.sum(f[..., panel, :] * lift_dir, -1) / (0.5 * rho * V * V * tp.panel_area)


def test_geometry_upright_vee(tp):
    """Closed form (Table 1, the paper's 45-deg vee): panels above the hull axis (z < 0),
    panel 0 right (y > 0), total area 2520 ft^2, normals unit and perpendicular to x and
    to the span, a.c. at the stated radius on the 45-deg rays."""
    g = tail_panel_geometry(tp)
    pos, n, s = g["position_b"], g["normal_b"], g["span_direction_b"]
    assert pos.shape == (2, 3) and np.all(pos[:, 2] < 0) and pos[0, 1] > 0 > pos[1, 1]
    assert 2 * g["area"] / FT2 == pytest.approx(2520.0)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    np.testing.assert_allclose(np.sum(n * s, axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(n[:, 0], 0.0)
    np.testing.assert_allclose(np.hypot(pos[:, 1], pos[:, 2]), tp.ac_radius)
    np.testing.assert_allclose(np.abs(pos[:, 2] / pos[:, 1]), math.tan(tp.dihedral))
    assert g["span"] * g["chord"] == pytest.approx(g["area"])


def test_lift_slope_helmbold(tp, rho):
    """Closed form (Helmbold / DATCOM 4.1.3.2): small-incidence panel lift slope
    eta_t 2 pi A_e / (2 + sqrt(A_e^2 + 4)), A_e = end-plate factor x panel aspect ratio;
    both panels alike, unaffected by spanwise flow."""
    a_e = tp.end_plate_factor * tp.aspect_ratio
    expected = tp.efficiency * 2 * math.pi * a_e / (2 + math.sqrt(a_e ** 2 + 4))
    assert helmbold_lift_slope(a_e) == pytest.approx(expected / tp.efficiency)
    h = 1e-5
    for panel in (0, 1):
        for spanwise in (0.0, 3.0):
            cl = panel_cl(tp, rho, np.array([h, -h]), panel, spanwise=spanwise)
            assert (cl[0] - cl[1]) / (2 * h) == pytest.approx(expected, rel=1e-8)
    # limits of Helmbold's formula
    assert helmbold_lift_slope(1e-4) == pytest.approx(math.pi * 1e-4 / 2, rel=1e-3)
    assert helmbold_lift_slope(1e4) == pytest.approx(2 * math.pi, rel=1e-3)


def test_force_normal_to_span(tp, rho):
    """Closed form: every panel force lies in the panel's chord plane (normal to its
    span) for any velocity; for pure normal flow it is along the normal, opposing the
    motion, with the flat-plate C_N90."""
    rng = np.random.default_rng(4)
    v = rng.normal(size=(100, 2, 3)) * 15.0
    f, _ = tail_forces(tp, v, rho)
    s = tail_panel_geometry(tp)["span_direction_b"]
    np.testing.assert_allclose(np.sum(f * s, -1), 0.0, atol=1e-9 * np.abs(f).max())
    n = tail_panel_geometry(tp)["normal_b"]
    vn = 12.0 * n[None]
    f, m = tail_forces(tp, vn, rho)
    np.testing.assert_allclose(np.cross(f[0], n), 0.0, atol=1e-9 * np.abs(f).max())
    fn = np.sum(f[0] * n, -1)
    np.testing.assert_allclose(fn, -0.5 * rho * 144.0 * tp.panel_area * tp.normal_force_coefficient_90,
                               rtol=1e-12)


def test_rolling_moment_due_to_sideslip_negative(tp, rho):
    """Published statement (Fig. 2c): the vee-tail's rolling moment due to sideslip is
    negative for positive beta (positive dihedral effect), odd in beta, with its break
    (largest magnitude) near 35 deg."""
    b = np.linspace(-89.0, 89.0, 357)
    _, m = tail_loads_about_cv(tp, yaw_vel(b), np.zeros((b.size, 3)), rho)
    L = m[:, 0]
    assert np.all(L[b > 0] < 0) and np.all(L[b < 0] > 0)
    np.testing.assert_allclose(L, -L[::-1], atol=1e-9 * np.abs(L).max())
    b_peak = b[np.argmin(L)]
    assert 33.0 <= b_peak <= 42.0
    # the arm of each panel's normal force about the x axis is exactly the a.c. radius
    f, _ = tail_forces(tp, np.broadcast_to(yaw_vel(10.0), (2, 3)), rho)
    n = tail_panel_geometry(tp)["normal_b"]
    L10 = tail_loads_about_cv(tp, yaw_vel(10.0), np.zeros(3), rho)[1][0]
    assert L10 == pytest.approx(-tp.ac_radius * np.sum(np.abs(np.sum(f * n, -1))), rel=1e-12)


def test_tail_stabilizing_hull_destabilizing_total_unstable(raw, tp, rho):
    """Published statement (Fig. 2b, Sec. III pitch mode): the tail's pitching moment
    about the c.v. is stabilizing (dM/dalpha < 0), the hull's (Munk + viscous) is
    destabilizing and larger, so the total effective M_alpha is positive; the same in
    yaw (dN/dbeta of the hull negative, tail positive, total negative)."""
    hp = HullAeroParams.from_toml(raw["hull_aero"], raw["hull"], raw["added_mass"])
    am = raw["added_mass"]
    diag = spheroid_added_mass(hp.length, hp.diameter, hp.volume, rho,
                               (am["axial_factor"], am["transverse_factor"],
                                am["rotational_factor"]))["diag"]
    h = 1e-4 / DEG
    z = np.zeros((2, 3))

    def hull_m(v):
        return hull_forces(hp, v, z, rho)[1] + kirchhoff_velocity_terms(diag, v, z)[1]

    vp, vy = pitch_vel([h, -h]), yaw_vel([h, -h])
    dm_t = np.diff(tail_loads_about_cv(tp, vp, z, rho)[1][::-1, 1])[0] / (2e-4)
    dm_h = np.diff(hull_m(vp)[::-1, 1])[0] / (2e-4)
    dn_t = np.diff(tail_loads_about_cv(tp, vy, z, rho)[1][::-1, 2])[0] / (2e-4)
    dn_h = np.diff(hull_m(vy)[::-1, 2])[0] / (2e-4)
    assert dm_t < 0 < dm_h and dm_h > abs(dm_t) and dm_h + dm_t > 0
    assert dn_t > 0 > dn_h and -dn_h > dn_t and dn_h + dn_t < 0
    # the hull overrides the tail by a wide margin (the paper: "completely overridden")
    assert dm_h > 2.0 * abs(dm_t)
    # and the hull dominates the Z force over Fig. 2a's range: its peak is many times the
    # tail's, and it is the larger beyond 20 deg. (Below ~12 deg the closed hull has no
    # linear lift when it separates at the tail, as in Allen-Perkins / Jorgensen, so the
    # small tail can match it there.)
    a = np.linspace(-90.0, 90.0, 181)
    za = np.zeros((a.size, 3))
    fh = hull_forces(hp, pitch_vel(a), za, rho)[0][:, 2]
    ft = tail_loads_about_cv(tp, pitch_vel(a), za, rho)[0][:, 2]
    assert np.abs(fh).max() > 5 * np.abs(ft).max()
    big = np.abs(a) >= 20.0
    assert np.all(np.abs(fh[big]) > np.abs(ft[big]))
    assert np.all(np.sign(fh[big]) == np.sign(ft[big]))


def test_stall_break_near_alpha_1(tp, rho):
    """Published statement (Fig. 2, 'nonlinearities ... +35 and -35 deg'): the tail
    normal-force (Z) curve steepens with alpha up to alpha_1 = 35 deg and its slope
    changes sign soon after; the panel lift curve slope changes sign past alpha_1p."""
    a = np.linspace(0.0, 60.0, 601)
    f, _ = tail_loads_about_cv(tp, pitch_vel(a), np.zeros((a.size, 3)), rho)
    dz = np.gradient(f[:, 2], a)
    a1 = tp.alpha_1 / DEG
    assert np.all(dz[(a > 0.5) & (a < a1)] < 0)                     # |Z| growing
    assert np.any(dz[(a > a1) & (a < tp.alpha_2 / DEG)] > 0)       # |Z| falling: stall
    ap = np.linspace(0.0, 60.0, 601) * DEG
    cl = panel_cl(tp, rho, ap)
    dcl = np.gradient(cl, ap)
    a1p = tp.alpha_1_panel
    assert np.all(dcl[ap < a1p] > 0)
    assert np.any(dcl[(ap > a1p) & (ap < tp.alpha_2_panel)] < 0)
    # the panel stall angle maps to the paper's assembly angle in pitch and yaw
    assert math.tan(tp.alpha_1_panel) == pytest.approx(math.tan(tp.alpha_1) * math.cos(tp.dihedral))


def test_pitch_yaw_equal_for_45deg_vee(tp, rho):
    """Closed form / published assumption ('tail properties the same in pitch or yaw'):
    for the 45-deg vee Z(alpha) = Y(beta = alpha)."""
    a = np.linspace(-89.0, 89.0, 179)
    fp, _ = tail_loads_about_cv(tp, pitch_vel(a), np.zeros((a.size, 3)), rho)
    fy, _ = tail_loads_about_cv(tp, yaw_vel(a), np.zeros((a.size, 3)), rho)
    np.testing.assert_allclose(fp[:, 2], fy[:, 1], atol=1e-9 * np.abs(fp).max())
    np.testing.assert_allclose(fp[:, 0], fy[:, 0], atol=1e-9 * np.abs(fp).max())


def test_zero_and_extreme_flows_finite(tp, rho):
    """Closed form: zero force and moment at zero relative velocity and for purely
    spanwise flow; finite values in reverse and vertical flow; reverse flow gives the
    forward-flow force with the plate reversed (x -> -x symmetric coefficients)."""
    f, m = tail_forces(tp, np.zeros((2, 3)), rho)
    assert np.all(f == 0) and np.all(m == 0)
    s = tail_panel_geometry(tp)["span_direction_b"]
    f, m = tail_forces(tp, 10.0 * s, rho)
    assert np.allclose(f, 0.0, atol=1e-12) and np.allclose(m, 0.0, atol=1e-12)
    for a in (179.0, -150.0, 90.0, -90.0, 120.0):
        v = np.broadcast_to(pitch_vel(a), (2, 3))
        f, m = tail_forces(tp, v, rho)
        assert np.all(np.isfinite(f)) and np.all(np.isfinite(m))
    v = np.broadcast_to(pitch_vel(20.0), (2, 3))
    f, _ = tail_forces(tp, v, rho)
    fr, _ = tail_forces(tp, v * np.array([-1.0, 1, 1]), rho)
    np.testing.assert_allclose(fr, f * np.array([-1.0, 1, 1]), rtol=1e-12)


@pytest.mark.parametrize("edge", ["alpha_1_panel", "alpha_2_panel"])
def test_c1_smooth_across_stall_edges(tp, rho, edge):
    """Smoothness (C1): centred finite-difference derivatives of the panel force and
    moment with respect to incidence are continuous across alpha_1p and alpha_2p."""
    a0 = getattr(tp, edge)
    n = tail_panel_geometry(tp)["normal_b"][0]

    def loads(a):
        v = np.zeros((2, 3))
        v[0] = V50 * (math.cos(a) * np.array([1.0, 0, 0]) + math.sin(a) * n)
        f, m = tail_forces(tp, v, rho)
        return np.concatenate([f[0], m[0]])

    scale = np.abs(np.array([_fd(loads, a0 + d, 1e-3) for d in (-0.05, 0.05)])).max(0) + 1.0
    jumps = [np.abs(_fd(loads, a0 + 2 * h, h) - _fd(loads, a0 - 2 * h, h)) / scale
             for h in (1e-3, 1e-4)]
    # C1: the jump shrinks linearly with the step (a kink would leave it O(1))
    assert jumps[1].max() < 0.01
    assert np.all(jumps[1] <= 0.2 * jumps[0] + 1e-7)


def _fd(fun, x, h):
    return (fun(x + h) - fun(x - h)) / (2 * h)


def test_batch_shapes_and_rho_array(tp):
    """Closed form: leading batch dimensions and per-sample density broadcast."""
    rng = np.random.default_rng(5)
    v = rng.normal(size=(4, 3, 2, 3)) * 10
    r = rng.uniform(1.0, 1.3, size=(4, 3))
    f, m = tail_forces(tp, v, r)
    assert f.shape == m.shape == (4, 3, 2, 3)
    f1, m1 = tail_forces(tp, v[2, 1], r[2, 1])
    np.testing.assert_allclose(f[2, 1], f1, rtol=1e-12)
    np.testing.assert_allclose(m[2, 1], m1, rtol=1e-12, atol=1e-12)
    F, M = tail_loads_about_cv(tp, v[..., 0, :], v[..., 1, :] * 0.01, r)
    assert F.shape == M.shape == (4, 3, 3)


@pytest.mark.parametrize("kinematics", ["panel", "station"])
def test_roll_damping_by_kinematics(raw, rho, kinematics):
    """Closed form, 50 ft/s axial flow: with "panel" kinematics a roll rate p gives each
    panel the normal velocity p r (r = ac_radius, the normal is square to the span), so
    the tail's roll damping about the c.v. is dL/dp = -rho V S_p (a + C_D0) r^2 (both
    panels; the normal-force slope of C_N = C_L cos alpha + C_D sin alpha at zero
    incidence); with "station" kinematics the panels take the airspeed on the hull axis
    and dL/dp = 0. Pitch damping (through the tail arm) is the same in both within 1e-4
    (only the panels' drag sees the axial velocity q z of the panel kinematics), and so
    is the rolling moment due to sideslip (forces at the panel a.c.)."""
    d = dict(raw["tail"], kinematics=kinematics)
    tp = TailParams.from_toml(d, hull_section=raw["hull"])
    v = np.array([V50, 0.0, 0.0])
    h = 1e-6

    def dmom(axis):
        om = np.zeros(3)
        om[axis] = h
        _, mp = tail_loads_about_cv(tp, v, om, rho)
        _, mm = tail_loads_about_cv(tp, v, -om, rho)
        return (mp - mm) / (2 * h)

    lp = dmom(0)[0]
    expected = (-rho * V50 * tp.panel_area * (tp.lift_slope + tp.profile_drag_coefficient)
                * tp.ac_radius ** 2)
    if kinematics == "panel":
        assert lp == pytest.approx(expected, rel=2e-3)
    else:
        assert abs(lp) < 1e-9 * abs(expected)
    ref = TailParams.from_toml(dict(raw["tail"], kinematics="panel"), hull_section=raw["hull"])
    _, m_ref = tail_loads_about_cv(ref, v, np.array([0.0, h, 0.0]), rho)
    _, m_kin = tail_loads_about_cv(tp, v, np.array([0.0, h, 0.0]), rho)
    assert m_kin[1] == pytest.approx(m_ref[1], rel=1e-4)
    _, l_ref = tail_loads_about_cv(ref, yaw_vel(5.0), np.zeros(3), rho)
    _, l_kin = tail_loads_about_cv(tp, yaw_vel(5.0), np.zeros(3), rho)
    assert l_kin == pytest.approx(l_ref, rel=1e-12)


def test_regression_snapshot_50ft_s(raw, rho):
    """Regression snapshot (model of this commit; the BQR tail with the snapshot's
    efficiency 0.85, end-plate factor 2, aspect ratio 1.2 and panel kinematics, fixed here so that a
    re-calibration of the vehicle file does not move it): tail Z force and pitching
    moment about the c.v. at alpha = 10 deg, rolling moment at beta = 10 deg, 50 ft/s."""
    d = dict(raw["tail"], efficiency=0.85, end_plate_factor=2.0, panel_aspect_ratio=1.2,
             kinematics="panel")
    tp = TailParams.from_toml(d, hull_section=raw["hull"])
    f, m = tail_loads_about_cv(tp, pitch_vel(10.0), np.zeros(3), rho)
    assert f[2] / LBF == pytest.approx(-1603.2, rel=1e-3)
    assert m[1] / FT_LBF == pytest.approx(-1.5685e5, rel=1e-3)
    _, m = tail_loads_about_cv(tp, yaw_vel(10.0), np.zeros(3), rho)
    assert m[0] / FT_LBF == pytest.approx(-1.2130e5, rel=1e-3)


@pytest.mark.parametrize("key,value,match", [
    ("efficiency", 1.5, r"tail\.efficiency: 1\.5 is outside the accepted range \[0\.5, 1\]"),
    ("alpha_2_deg", 20.0, r"tail\.alpha_2_deg: 20 must exceed alpha_1_deg"),
    ("ac_radius_ft", 30.0, r"tail\.ac_radius_ft: 30 must exceed the hull radius 37\.2"),
    ("ac_x_ft", -130.0, r"tail\.ac_x_ft: -130 is outside the hull"),
    ("end_plate_factor", None, r"tail\.end_plate_factor: missing"),
    ("total_area_ft2", 0.0, r"tail\.total_area_ft2"),
    ("dihedral_deg", True, r"tail\.dihedral_deg: expected a number"),
    ("kinematics", "strip", r"tail\.kinematics: expected one of \['panel', 'station'\]"),
])
def test_parameter_errors_name_the_field(raw, key, value, match):
    """Validation: a bad [tail] value raises ParameterError naming the field and the
    accepted range."""
    d = dict(raw["tail"])
    if value is None:
        del d[key]
    else:
        d[key] = value
    with pytest.raises(ParameterError, match=match):
        TailParams.from_toml(d, hull_section=raw["hull"])
