"""The apparent mass of the bodies from their own shapes (issue 26).

Closed forms (Lamb's sphere and spheroids, the two-dimensional flat plate, the
parallel-axis transfer), an independent boundary-element solution (capytaine) of
the example hull and of a fuller and finer and a pointed-ended hull.
"""
import numpy as np
import pytest

from hla_mj.forces.added_mass import lamb_coefficients
from hla_mj.forces.apparent_mass_shape import (body_of_revolution_added_mass, box_added_mass,
                                               flat_plate_added_mass, meridian_from_profile,
                                               transfer)


@pytest.mark.parametrize("fineness", [1.0, 2.33, 6.0])
def test_spheroid_reduces_to_lamb(fineness):
    """Closed form: an ellipsoid of revolution (profile exponent 2) gives Lamb's k1, k2
    and k' (Hydrodynamics sec. 373; the sphere's 1/2, 1/2, 0) within 0.5 % (the method
    gives ~1e-4 at its default 240 panels)."""
    L, D = 2.0 * fineness, 2.0
    x, r = meridian_from_profile(L, D, 2.0)
    res = body_of_revolution_added_mass(x, r)
    V = np.pi / 6.0 * L * D * D
    if fineness == 1.0:
        k1, k2 = 0.5, 0.5
        assert abs(res["m55"]) < 1e-6 * V
    else:
        k1, k2, kp = lamb_coefficients(fineness)
        i_f = V * ((L / 2) ** 2 + (D / 2) ** 2) / 5.0
        assert res["m55"] == pytest.approx(kp * i_f, rel=5e-3)
    assert res["m11"] == pytest.approx(k1 * V, rel=5e-3)
    assert res["m33"] == pytest.approx(k2 * V, rel=5e-3)
    M = res["matrix"]
    assert M[1, 1] == M[2, 2] and M[4, 4] == M[5, 5] and M[3, 3] == 0.0
    assert abs(res["m35"]) < 1e-9 * res["m33"] * L   # fore-aft symmetric: no heave-pitch coupling


def test_off_centre_reference_point_is_the_parallel_axis_transfer():
    """Closed form: the matrix about a point off the centre equals the centre's matrix
    moved by the rigid-body transfer (m35 = -x m33, m55 + x^2 m33)."""
    x, r = meridian_from_profile(4.0, 2.0, 2.5)
    c = body_of_revolution_added_mass(x, r)["matrix"]
    off = body_of_revolution_added_mass(x, r, x_ref=0.7)["matrix"]
    moved = transfer(c, np.array([-0.7, 0.0, 0.0]))
    np.testing.assert_allclose(off, moved, atol=2e-4 * np.abs(c).max())


def test_flat_plate_two_dimensional_limit_and_square_plate():
    """Closed form: a plate of large span carries rho pi c^2 / 4 per unit span (Lamb sec.
    71); the square plate the tabulated 0.579 of it (DNV-RP-C205 Table A-2); the
    coefficient grows with the aspect ratio."""
    rho, c = 1.2, 3.0
    long = flat_plate_added_mass(span=1000.0 * c, chord=c, rho=rho)
    assert long["mass"] / (1000.0 * c) == pytest.approx(rho * np.pi * c * c / 4.0, rel=1e-3)
    sq = flat_plate_added_mass(span=c, chord=c, rho=rho)
    assert sq["coefficient"] == pytest.approx(0.579)
    ars = [1.0, 1.2, 2.4, 5.0, 10.0, 30.0]
    coefs = [flat_plate_added_mass(a * c, c)["coefficient"] for a in ars]
    assert np.all(np.diff(coefs) > 0.0) and coefs[-1] < 1.0


def test_box_coefficients_are_the_cube_and_the_long_prism():
    """Published value: the cube's added mass 0.68 rho a^3 (DNV-RP-C205 Table A-2); a
    long box across its length approaches the 2-D square section (Table A-1: 1.51
    rho pi a^2 / 4 per unit length)."""
    cube = box_added_mass(1.0, 1.0, 1.0)["matrix"]
    assert cube[0, 0] == pytest.approx(0.68)
    long = box_added_mass(1e4, 1.0, 1.0)["matrix"]
    assert long[2, 2] / 1e4 == pytest.approx(1.51 * np.pi / 4.0, rel=1e-3)


def _capytaine(x, r, n_merid=21, n_rot=24):
    """capytaine's direct-method BEM in an unbounded fluid (no free surface, omega = inf),
    rho = 1, the meridian re-spaced uniformly in arc length; axis of revolution along
    capytaine's z. Returns (m11, m33, m55, panels)."""
    cpt = pytest.importorskip("capytaine")
    cpt.set_logging("WARNING")
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(r)))])
    sn = np.linspace(0.0, s[-1], n_merid)
    pts = np.stack([np.interp(sn, s, r), np.zeros(n_merid), np.interp(sn, s, x)], axis=1)
    mesh = cpt.RotationSymmetricMesh.from_profile_points(pts, n=n_rot)
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)))
    gf = cpt.Delhommeau(tabulation_nr=0, tabulation_nz=0, tabulation_cache_dir=None)
    solver = cpt.BEMSolver(green_function=gf, method="direct")
    out = {}
    for dof in ("Heave", "Surge", "Pitch"):     # capytaine's z is the body's x
        pb = cpt.RadiationProblem(body=body, free_surface=np.inf, water_depth=np.inf, omega=np.inf,
                                  rho=1.0, radiating_dof=dof)
        out[dof] = float(solver.solve(pb, keep_details=False).added_mass[dof])
    return out["Heave"], out["Surge"], out["Pitch"], mesh.nb_faces


@pytest.mark.parametrize("length, diameter, exponent", [
    (240.0, 103.0, 2.5005),      # the example hull (Table 1, prismatic 0.75)
    (240.0, 80.0, 3.5),          # a fuller, finer hull
    (200.0, 100.0, 1.8),         # a pointed-ended one
])
def test_hull_against_capytaine_bem(length, diameter, exponent):
    """Independent solution: capytaine 3 (direct boundary-element method, constant
    panels, unbounded fluid), mesh 20 meridian segments x 24 azimuthal = 480 panels
    (~1 s): surge, heave and pitch within 2 % of the panel method. At this mesh the BEM's
    own discretization error is ~1.2 % (it falls to 0.1 % at 3,840 panels for the
    example hull: 61 x 64 points)."""
    x, r = meridian_from_profile(length, diameter, exponent)
    ours = body_of_revolution_added_mass(x, r)
    m11, m33, m55, faces = _capytaine(x, r)
    assert faces == 480
    assert ours["m11"] == pytest.approx(m11, rel=0.02)
    assert ours["m33"] == pytest.approx(m33, rel=0.02)
    assert ours["m55"] == pytest.approx(m55, rel=0.02)


def test_example_hull_pitch_term_exceeds_lamb():
    """Independent solution (issue 26's BEM, 5,120 panels: 613 slug, 2,662 slug,
    4.478e6 slug ft^2 about the c.v.): the panel method gives the example hull's three
    terms within 0.5 % of it; Lamb's spheroid on the hull volume is 11.6 % low in pitch."""
    rho = 0.0023769
    x, r = meridian_from_profile(240.0, 103.0, 2.5005)
    res = body_of_revolution_added_mass(x, r, rho=rho)
    assert res["m11"] == pytest.approx(613.0, rel=5e-3)
    assert res["m33"] == pytest.approx(2662.0, rel=5e-3)
    assert res["m55"] == pytest.approx(4.478e6, rel=5e-3)
    k1, k2, kp = lamb_coefficients(240.0 / 103.0)
    lamb55 = kp * rho * 1.5e6 * (120.0 ** 2 + 51.5 ** 2) / 5.0
    assert lamb55 / res["m55"] - 1.0 == pytest.approx(-0.116, abs=0.005)


def test_kirchhoff_6x6_reduces_to_the_diagonal_form_and_does_no_work():
    """Closed forms: with a diagonal matrix the 6 x 6 Kirchhoff terms are the diagonal
    ones; with a full (coupled) matrix their power v.F + omega.M is zero (they are
    gyroscopic: Lamb sec. 124)."""
    from hla_mj.forces.added_mass import kirchhoff_velocity_terms, kirchhoff_velocity_terms_6x6
    rng = np.random.default_rng(3)
    d = np.array([1.0, 4.0, 4.5, 0.2, 30.0, 31.0])
    v, w = rng.normal(size=3), rng.normal(size=3)
    f6, m6 = kirchhoff_velocity_terms_6x6(np.diag(d), v, w)
    f, m = kirchhoff_velocity_terms(d, v, w)
    np.testing.assert_allclose(f6, f, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m6, m, rtol=1e-12, atol=1e-12)
    A = rng.normal(size=(6, 6))
    M = A @ A.T
    f6, m6 = kirchhoff_velocity_terms_6x6(M, v, w)
    assert abs(v @ f6 + w @ m6) < 1e-12 * np.abs(M).max() * (v @ v + w @ w)


def test_a_meridian_given_as_points_in_the_vehicle_file(vehicle):
    """Independent input, same body: the example hull's meridian written as 401 points in
    ``[added_mass] meridian_x_ft / meridian_r_ft`` gives the profile exponent's matrix within
    1e-4 and the same Munk factor for hull_aero; the method names the points. A fuller
    meridian (the same ends, radii 5 % up: 10 % more volume) moves m33 by about that; bad
    points are refused naming the field."""
    from hla_mj import units
    from hla_mj.core.validation import ParameterError
    from hla_mj.forces.apparent_mass_shape import meridian_from_profile
    L, D = vehicle.hull_length / units.FT, vehicle.hull_diameter / units.FT
    x, r = meridian_from_profile(L, D, vehicle.hull_profile_exponent, n=401)
    given = vehicle.with_overrides({"added_mass": {"meridian_x_ft": x.tolist(), "meridian_r_ft": r.tolist()}})
    a, b = vehicle.components["apparent_mass"], given.components["apparent_mass"]
    np.testing.assert_allclose(b.hull, a.hull, rtol=0, atol=1e-4 * np.abs(a.hull).max())
    assert "401 points" in b.method
    assert given.components["hull"].munk_factor == pytest.approx(vehicle.components["hull"].munk_factor, rel=1e-4)
    fuller = vehicle.with_overrides({"added_mass": {"meridian_x_ft": x.tolist(),
                                                    "meridian_r_ft": (1.045 * r).tolist()}})
    ratio = fuller.components["apparent_mass"].hull[2, 2] / a.hull[2, 2]
    assert 1.05 < ratio < 1.15
    bad = {"meridian_x_ft": x.tolist()}
    with pytest.raises(ParameterError, match="added_mass.meridian_r_ft"):
        vehicle.with_overrides({"added_mass": bad})
    with pytest.raises(ParameterError, match="added_mass.meridian_x_ft: must run monotonically"):
        vehicle.with_overrides({"added_mass": {"meridian_x_ft": x[::-1].tolist()[:200] + x.tolist()[200:],
                                               "meridian_r_ft": r.tolist()}})
    with pytest.raises(ParameterError, match="not within 10 %"):
        vehicle.with_overrides({"added_mass": {"meridian_x_ft": x.tolist(), "meridian_r_ft": (1.2 * r).tolist()}})
    with pytest.raises(ParameterError, match="needs method"):
        vehicle.with_overrides({"added_mass": {"method": "spheroid", "meridian_x_ft": x.tolist(),
                                               "meridian_r_ft": r.tolist()}})
