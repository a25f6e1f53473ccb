"""Interference models of issue 27: the rotor wake and the hull's potential flow.

Each test names its check: a closed form (the actuator disc's vortex-cylinder wake,
continuity, Glauert's skew angle, the wake-area-fraction download, Lamb's spheroid)
or a property of the example vehicle's geometry.
"""
import math

import numpy as np
import pytest

from hla_mj.core.geometry import hull_radius
from hla_mj.forces import hull_flow as hf
from hla_mj.forces import rotor_wake as rw
from hla_mj.forces.rotor import glauert_inflow
from hla_mj.vehicle.definition import load_vehicle

R = 8.5          # m, the example rotor's radius (28 ft)
RHO = 1.225


def test_wake_development_closed_form():
    """Closed form: v/v_i = 1 + s / sqrt(s^2 + R^2) (semi-infinite vortex cylinder), 1 at
    the disc, 2 far downstream; the radius by continuity, R / sqrt(2) far down."""
    g0, r0 = rw.wake_development(0.0, R)
    assert g0 == pytest.approx(1.0) and r0 == pytest.approx(1.0)
    g, r = rw.wake_development(1e4 * R, R)
    assert g == pytest.approx(2.0, abs=1e-6) and r == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    g, r = rw.wake_development(R, R)
    assert g == pytest.approx(1 + 1 / math.sqrt(2))
    assert r * r * g == pytest.approx(1.0)          # mass flow pi r^2 v = pi R^2 v_i


def test_hover_wake_is_vertical_and_holds_its_momentum():
    """Closed form: in hover the centre stays under the hub; the far wake carries the thrust,
    rho A_w v^2 = T (momentum theory: T = 2 rho A v_i^2)."""
    T = 50000.0
    vi = rw.hover_induced_velocity(T, RHO, R)
    assert 2 * RHO * math.pi * R * R * vi * vi == pytest.approx(T)
    dx, dy, s = rw.wake_centre(30 * R, 0.0, 0.0, 0.0, vi, R)
    assert dx == 0.0 and dy == 0.0 and s == pytest.approx(30 * R)
    g, r = rw.wake_development(s, R)
    assert RHO * math.pi * (r * R) ** 2 * (g * vi) ** 2 == pytest.approx(T, rel=2e-3)


def test_skew_angle_at_the_disc_is_glauerts():
    """Closed form: the wake leaves the disc at chi = atan(mu / lambda) with Glauert's inflow
    (lambda = lambda_i for level flight); the centre's first step has that slope."""
    vt = 168.0                                 # tip speed, m/s
    sa = 0.0738 * 5.73
    for V in (5.0, 13.4, 30.0):
        mu = V / vt
        lam_i = glauert_inflow(np.array(0.004), np.array(0.0), np.array(mu * mu), sa, 1.0)
        vi = float(lam_i) * vt
        chi = rw.wake_skew_at_disc(V, 0.0, 0.0, vi)
        assert chi == pytest.approx(math.atan2(mu, float(lam_i)))
        dz = 1e-4 * R
        dx, _, _ = rw.wake_centre(dz, V, 0.0, 0.0, vi, R)
        assert math.atan2(-dx, dz) == pytest.approx(chi, rel=1e-4)
        # and it steepens (the wake's velocity grows toward 2 v_i) far below
        dx2, _, _ = rw.wake_centre(20 * R, V, 0.0, 0.0, vi, R)
        dx1, _, _ = rw.wake_centre(19 * R, V, 0.0, 0.0, vi, R)
        assert math.atan2(-(dx2 - dx1), R) == pytest.approx(math.atan2(V, 2 * vi), rel=5e-3)


def test_wake_velocity_inside_outside_and_above():
    """Definition: v_i g inside the tube, 0 outside it and above the disc plane."""
    vi = 10.0
    assert rw.wake_velocity_at(0.0, 0.0, 3 * R, 0, 0, 0, 0, 0, 0, vi, R) == pytest.approx(
        vi * rw.wake_development(3 * R, R)[0])
    assert rw.wake_velocity_at(0.0, 0.0, -1.0, 0, 0, 0, 0, 0, 0, vi, R) == 0.0
    assert rw.wake_velocity_at(R, 0.0, 3 * R, 0, 0, 0, 0, 0, 0, vi, R) == 0.0   # contracted: R is outside


def test_download_against_the_wake_area_fraction_estimate():
    """Closed form: a flat up-facing plate filling the fraction f of the wake's section at
    depth h takes D / T = C_d f (v / v_i) / 4 (momentum flux through the section)."""
    T, cd = 40000.0, 1.0
    vi = rw.hover_induced_velocity(T, RHO, R)
    h = 2.0 * R
    g, r = rw.wake_development(h, R)
    rw_ = r * R
    # a square plate of half-width rw/2 (inside the smoothed edge), fine grid
    n = 60
    a = 0.5 * rw_
    xs = (np.arange(n) + 0.5) / n * 2 * a - a
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    X, Y = X.ravel(), Y.ravel()
    Z = np.full(X.shape, h)
    A = np.full(X.shape, (2 * a) ** 2 / X.size)
    out = np.empty_like(X)
    D = rw.download_on_elements(X, Y, Z, A, cd, RHO, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, vi, R, out)
    f = (2 * a) ** 2 / (math.pi * rw_ * rw_)
    assert D / T == pytest.approx(rw.download_fraction_estimate(cd, f, g), rel=1e-9)


def test_download_on_a_hull_under_a_rotor_matches_the_estimate():
    """Wake-area-fraction estimate (within 5 %): a rotor 1.5 radii above the example hull's top
    on its axis; the hull (31 m wide) blocks the whole wake (13 m across), A_b / A_w = 1, at
    the wake velocity of the loaded top's mean depth."""
    v = load_vehicle()
    L, Dm, n = v.hull_length, v.hull_diameter, v.hull_profile_exponent
    T = 50000.0
    vi = rw.hover_induced_velocity(T, RHO, R)
    hub = (0.0, 0.0, -0.5 * Dm - 1.5 * R)
    ex, ey, ez, ea = rw.hull_top_elements(L, Dm, n, n_x=120, n_y=60)
    out = np.empty_like(ex)
    D = rw.download_on_elements(ex, ey, ez, ea, 1.0, RHO, *hub, 0.0, 0.0, 0.0, vi, R, out)
    depth = float(np.average(ez - hub[2], weights=out))
    g, r = rw.wake_development(depth, R)
    assert 2 * r * R < Dm
    est = rw.download_fraction_estimate(1.0, 1.0, g)
    assert D / T == pytest.approx(est, rel=0.05)


def test_example_wakes_clear_the_hull_tail_and_container():
    """Geometry of the example (issue 27's check 'where each wake leaves the hull and the tail'):
    its rotors sit below the hull's widest section, outboard of the hull, so no wake reaches
    the hull's top in hover or forward flight; at 44 ft/s the front wakes pass under the rear
    rotors and every wake passes under the tail panels."""
    v = load_vehicle()
    ex, ey, ez, ea = rw.hull_top_elements(v.hull_length, v.hull_diameter, v.hull_profile_exponent)
    out = np.empty_like(ex)
    hubs = v.lpu.rotor_hub_b
    tail = v.components["tail"]
    vi = rw.hover_induced_velocity(12500 * 4.448, v.rho, R)
    for V in (0.0, 13.4, 42.7):
        for h in hubs:
            assert rw.download_on_elements(ex, ey, ez, ea, 1.0, v.rho, *h, V, 0.0, 0.0, vi, R, out) == 0.0
            for p in tail.position_b:
                assert rw.wake_velocity_at(*p, *h, V, 0.0, 0.0, vi, R) == 0.0
    for i, j in ((3, 0), (2, 1)):                     # rear hub in the front rotor's wake?
        assert rw.wake_velocity_at(*hubs[i], *hubs[j], 13.4, 0.0, 0.0, vi, R) == 0.0


SPHEROID = (36.6, 15.7)     # m: the example's length and diameter as a spheroid


@pytest.fixture(scope="module")
def spheroid_flow():
    a, b = SPHEROID
    return hf.solve_hull_flow(lambda x: b * np.sqrt(np.clip(1 - (np.asarray(x) / a) ** 2, 0, None)), 2 * a)


@pytest.mark.parametrize("point", [(0.0, 0.0, 1.05 * 15.7), (20.0, 12.0, 10.0), (-30.0, 10.0, -8.0),
                                   (45.0, 0.0, 3.0), (16.2, 24.2, 9.5), (-29.0, 11.5, -11.5)])
def test_hull_flow_matches_lambs_spheroid(spheroid_flow, point):
    """Closed form (Lamb, sec. 105): the source and doublet lines reproduce the prolate
    spheroid's potential flow, axial and cross, to 1e-3 of the onset speed off the body."""
    a, b = SPHEROID
    for w in np.eye(3):
        exact = hf.spheroid_perturbation_velocity(a, b, point, w)
        assert np.allclose(spheroid_flow.velocity(point, w), exact, atol=1e-3)


def test_hull_flow_of_the_example_hull_holds_the_surface():
    """Boundary condition: the example's own (n = 2.5) profile leaves under 1e-3 of the onset
    speed through its surface, and the flow vanishes far away (1/r^2 and faster)."""
    from hla_mj.analysis.interference import hull_flow_of
    v = load_vehicle()
    f = hull_flow_of(v)
    assert f.residual < 1e-3
    far = f.velocity((0.0, 0.0, 50 * v.hull_length), (1.0, 0.0, 0.0))
    assert np.abs(far).max() < 1e-4
    # the onset flow slips along the surface at the waist: u_x > 0 there for W_x = 1
    L, D, n = v.hull_length, v.hull_diameter, v.hull_profile_exponent
    r0 = float(hull_radius(0.5 * L, L, D, n))
    assert f.velocity((0.0, 0.0, 1.001 * r0), (1.0, 0.0, 0.0))[0] > 0.1


def test_influence_matrices_are_linear_in_the_onset(spheroid_flow):
    """Superposition: G W equals the flow solved for W itself."""
    P = np.array([[16.2, 24.2, 9.5], [-29.0, 11.5, -11.5]])
    G = hf.influence_matrices(spheroid_flow, P)
    W = np.array([-13.0, 2.0, 1.0])
    for i in range(2):
        assert np.allclose(G[i] @ W, spheroid_flow.velocity(P[i], W), atol=1e-12)
    out = np.empty((2, 3))
    hf.perturbed_velocity(G, -W, np.zeros((2, 3)), out)
    assert np.allclose(out, -np.einsum("ijk,k->ij", G, W))


def test_hover_download_on_the_lpu_against_the_wake_area_fraction():
    """Wake-area-fraction estimate (within 3 %): in hover each rotor's wake loads its own
    nacelle and outrigger (the assumed plan of LPU_PLAN) with D/T = C_d (A_b / A_w) g / 4, A_b
    the nacelle plus the strut's length inside the wake circle at the LPU's depth."""
    from hla_mj.analysis.interference import LPU_PLAN, lpu_plan_elements
    from hla_mj.core import units
    v = load_vehicle()
    T = 12500 * units.LBF
    vi = rw.hover_induced_velocity(T, v.rho, R)
    hub, cg = v.lpu.rotor_hub_b[0], v.lpu.cg_b[0]
    X, Y, Z, A = lpu_plan_elements(v, 0)
    D = rw.download_on_elements(X, Y, Z, A, LPU_PLAN["cd"], v.rho, *hub, 0.0, 0.0, 0.0, vi, R,
                                np.empty_like(X))
    g, r = rw.wake_development(cg[2] - hub[2], R)
    rw_ = r * R
    ft = units.FT
    nac = LPU_PLAN["nacelle_length_ft"] * LPU_PLAN["nacelle_width_ft"] * ft * ft
    y_out = cg[1] - 0.5 * LPU_PLAN["nacelle_width_ft"] * ft
    strut = (y_out - (cg[1] - rw_)) * LPU_PLAN["strut_width_ft"] * ft
    f = (nac + strut) / (math.pi * rw_ * rw_)
    est = rw.download_fraction_estimate(LPU_PLAN["cd"], f, g)
    assert 0.02 < D / T < 0.05
    assert D / T == pytest.approx(est, rel=0.03)
