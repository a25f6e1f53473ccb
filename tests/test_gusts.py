"""Gusts and turbulence (hla_mj.atmosphere.gusts): closed forms, MIL-F-8785C, spatial structure."""
import math

import numpy as np
import pytest

from hla_mj import units
from hla_mj.atmosphere.turbulence import DrydenTurbulence, dryden_psd, milspec_scales, roll_gust_psd
from hla_mj.atmosphere.gusts import OneMinusCosineGust, four_point_field, one_minus_cosine
from hla_mj.core.validation import ParameterError
from hla_mj.atmosphere.wind import WindField


@pytest.fixture(scope="module")
def trimmed(vehicle):
    """The unloaded vehicle trimmed at 44 ft/s into a 10 ft/s headwind (airspeed 54 ft/s)."""
    from hla_mj import Airship
    from hla_mj.analysis.trim import trim
    ship = Airship(vehicle, "unloaded")
    op = trim(ship, speed=44.0 * units.FT, wind_speed=10.0 * units.FT)
    op.apply(ship)
    yield ship
    ship.close()


def test_one_minus_cosine_closed_form():
    """Closed form: a uniform 1-cos gust is peak/2 (1 - cos(2 pi (t - t0)/T)) along its
    direction inside [t0, t0 + T], zero outside, with its peak at t0 + T/2."""
    peak, T, t0 = 5.0 * units.FT, 4.0, 1.0
    g = OneMinusCosineGust(peak, T, start=t0, direction="down")
    pts = np.zeros((3, 3))
    for t in np.linspace(-1.0, 7.0, 33):
        expected = 0.5 * peak * (1 - math.cos(2 * math.pi * (t - t0) / T)) if t0 <= t <= t0 + T else 0.0
        np.testing.assert_allclose(g(t, pts), np.tile([0.0, 0.0, expected], (3, 1)), atol=1e-15)
    assert g(t0 + T / 2, pts)[0, 2] == pytest.approx(peak)
    np.testing.assert_allclose(one_minus_cosine([t0 + T / 4], peak, T, t0), [0.5 * peak])
    up = OneMinusCosineGust(peak, T, start=t0, direction=[0.0, 3.0, -4.0])   # normalised
    np.testing.assert_allclose(up(t0 + T / 2, pts[:1]), [[0.0, 0.6 * peak, -0.8 * peak]])


def test_gust_reaches_only_its_groups():
    """Closed form: a tail-only gust adds to the wind at the two tail points and nowhere
    else; 'all' reaches every point."""
    groups = ("hull", "tail", "tail", "rotor", "propeller")
    pts = np.zeros((5, 3))
    tail = OneMinusCosineGust(2.0, 4.0, start=0.0, applies_to=["tail"])
    w = WindField((1.0, 0.0, 0.0), [tail]).bind(groups)(2.0, pts)
    np.testing.assert_allclose(w[:, 2], [0.0, 2.0, 2.0, 0.0, 0.0])
    np.testing.assert_allclose(w[:, 0], 1.0)
    w_all = WindField(disturbances=[OneMinusCosineGust(2.0, 4.0, applies_to="all")]).bind(groups)(2.0, pts)
    np.testing.assert_allclose(w_all[:, 2], 2.0)
    with pytest.raises(ParameterError, match="applies_to"):
        OneMinusCosineGust(2.0, 4.0, applies_to=["fin"])
    with pytest.raises(ParameterError, match="duration"):
        OneMinusCosineGust(2.0, 0.0)


def test_penetration_delay_is_distance_over_airspeed(trimmed):
    """Closed form: a penetrated (frozen) gust reaches a point a distance l behind the nose
    l / V later, V the airspeed (54 ft/s: 44 ft/s over the ground into a 10 ft/s
    headwind, the field drifting with the wind); the nose meets it at its start time."""
    ship = trimmed
    V = 54.0 * units.FT
    T, t0 = 4.0, 1.0
    g = OneMinusCosineGust(1.0, T, start=t0, spatial="penetration").attach(ship)
    assert g.anchor.airspeed == pytest.approx(V, rel=1e-9)
    nose0 = g.anchor.origin_e
    v_ground = 44.0 * units.FT * g.anchor.axis_e
    ls = np.array([0.0, 20.0, 50.0, 120.0])                     # m behind the nose
    ts = np.linspace(0.0, 12.0, 2401)
    peaks = []
    for l in ls:
        vals = np.array([g(t, (nose0 + v_ground * t - l * g.anchor.axis_e)[None, :])[0, 2] for t in ts])
        peaks.append(ts[np.argmax(vals)])
        # the whole profile, shifted by l / V
        np.testing.assert_allclose(vals, one_minus_cosine(ts - l / V, 1.0, T, t0), atol=1e-9)
    np.testing.assert_allclose(np.array(peaks) - peaks[0], ls / V, atol=ts[1] - ts[0])
    assert peaks[0] == pytest.approx(t0 + T / 2, abs=ts[1])


def test_penetration_in_simulation(vehicle):
    """Closed form, through the whole chain (wind field in the callback, recorder): flying
    through a frozen 1-cos gust, the recorded wind at the tail panels peaks
    (x_hull - x_tail) / V after the wind at the hull c.v."""
    from hla_mj.experiments.experiment import Experiment
    from hla_mj.experiments.runner import run_experiment
    V = 44.0 * units.FT
    # starts before t = 0: the nose has met it already, the c.v. meets its peak at 1.7 s
    # (1 cm/s: small enough that the vehicle's response does not change its airspeed)
    g = OneMinusCosineGust(0.01, 2.0, start=-2.0, spatial="penetration")
    exp = Experiment(config="unloaded", trim={"speed": V}, duration=4.5, disturbances=[g],
                     record_channels=["hull_wind_d_ft_s", "tail_right_wind_d_ft_s"], record_rate=100.0)
    rec = run_experiment(exp).recording
    t = rec["t_s"]
    dt_peak = t[np.argmax(rec["tail_right_wind_d_ft_s"])] - t[np.argmax(rec["hull_wind_d_ft_s"])]
    from hla_mj.forces.tail import tail_panel_geometry
    x_tail = tail_panel_geometry(vehicle.components["tail"])["position_b"][0, 0]
    assert dt_peak == pytest.approx(-x_tail / V, abs=0.011)
    assert rec["hull_wind_d_ft_s"].max() == pytest.approx(0.01 / units.FT, rel=1e-3)


def test_four_point_field_closed_form():
    """Closed form: for a linear field u(x, y) = a + b x + c y sampled at the four points
    (nose, tail, right, left), the four-point model returns the field itself at any point,
    the mean at the c.v."""
    L, D = 73.0, 31.0
    a, b, c = np.array([1.0, 2.0, 3.0]), np.array([0.1, -0.2, 0.05]), np.array([-0.03, 0.02, 0.07])
    ref = np.array([[L / 2, 0, 0], [-L / 2, 0, 0], [0, D / 2, 0], [0, -D / 2, 0]])
    vals = a + ref[:, :1] * b + ref[:, 1:2] * c
    pts = np.array([[0.0, 0.0, 0.0], [-29.0, 11.5, -11.5], [17.0, -24.0, 6.7]])
    np.testing.assert_allclose(four_point_field(vals, L, D, pts), a + pts[:, :1] * b + pts[:, 1:2] * c)


def test_four_point_gust_on_vehicle(trimmed):
    """Closed form: with the four-point model, the hull c.v. feels the mean of the gust at
    nose and tail (the sides equal the c.v. for a plane-front gust), and a point at body x
    the linear interpolation between nose and tail values."""
    ship = trimmed
    L = ship.vehicle.hull_length
    g4 = OneMinusCosineGust(1.0, 4.0, start=1.0, spatial="four_point").attach(ship)
    gp = OneMinusCosineGust(1.0, 4.0, start=1.0, spatial="penetration").attach(ship)
    from hla_mj.atmosphere.gusts import _hull_pose
    c, R = _hull_pose(ship)
    nose, tail = c + R @ [L / 2, 0, 0], c + R @ [-L / 2, 0, 0]
    x = -20.0
    p = c + R @ [x, 0, 0]
    t = 2.2
    vn, vt = gp(t, nose[None])[0], gp(t, tail[None])[0]
    np.testing.assert_allclose(g4(t, c[None])[0], 0.5 * (vn + vt), atol=1e-12)
    np.testing.assert_allclose(g4(t, p[None])[0], 0.5 * (vn + vt) + x * (vn - vt) / L, atol=1e-12)


def test_dryden_variance_and_psd():
    """Closed form within statistical tolerance: the generated Dryden field has the
    intensities sigma_u,v,w (variance within 8 %) and follows the MIL-F-8785C spectra
    Phi_u, Phi_v, Phi_w (Welch estimate over 0.1 < L Omega < 3, band mean within 8 %,
    each octave band within 20 %); the roll-gust gradient has the variance of its spectrum."""
    from scipy.integrate import quad
    from scipy.signal import welch
    sigma, L, dx = np.array([1.0, 1.5, 2.0]), np.array([120.0, 80.0, 60.0]), 2.0
    d = DrydenTurbulence(sigma, L, seed=11, dx=dx, roll_span=30.0)
    n = 2 ** 17
    g = d.samples(np.arange(n) * dx)
    np.testing.assert_allclose(g[:, :3].std(0), sigma, rtol=0.08 / 2)    # std: half the variance tolerance
    var_p, _ = quad(lambda om: roll_gust_psd(om, sigma[2], L[2], 30.0), 0, np.inf, limit=200)
    assert g[:, 3].var() == pytest.approx(var_p, rel=0.08)
    for i, comp in enumerate("uvw"):
        f, P = welch(g[:, i], fs=1.0 / dx, nperseg=4096)
        om, phi = 2 * np.pi * f, P / (2 * np.pi)               # per cycle/m -> per rad/m
        ratio = phi / dryden_psd(comp, om, sigma[i], L[i])
        band = (om * L[i] > 0.1) & (om * L[i] < 3.0)
        assert ratio[band].mean() == pytest.approx(1.0, abs=0.08), comp
        for lo in (0.1, 0.2, 0.4, 0.8, 1.6):
            b = (om * L[i] > lo) & (om * L[i] < 2 * lo)
            assert ratio[b].mean() == pytest.approx(1.0, abs=0.2), (comp, lo)
    # the spectra integrate to sigma^2 (the one-sided convention used)
    assert quad(lambda om: dryden_psd("w", om, 2.0, 60.0), 0, np.inf)[0] == pytest.approx(4.0, rel=1e-6)


def test_dryden_seeded_and_order_independent():
    """Reproducibility: the same seed gives the same field bit for bit, whichever points are
    asked for first and however far the field has been generated; another seed differs."""
    kw = dict(sigma=[1.0, 1.0, 1.0], length=[100.0, 100.0, 50.0], dx=0.5)
    a = DrydenTurbulence(seed=5, **kw)
    b = DrydenTurbulence(seed=5, **kw)
    xs = np.linspace(0.0, 5000.0, 777)
    far = a.samples(xs[::-1])[::-1]                 # generates everything at once, reversed
    near = np.concatenate([b.samples(xs[:100]), b.samples(xs[100:])])   # grows in steps
    assert np.array_equal(far, near)
    c = DrydenTurbulence(seed=6, **kw)
    assert not np.allclose(c.samples(xs), far)


def test_milspec_scales_closed_form():
    """Published formulas (MIL-F-8785C sec. 3.7): below 1000 ft L_w = h, L_u = L_v =
    h/(0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20, sigma_u = sigma_w/(0.177 + 0.000823 h)^0.4
    with W20 = 15/30/45 kt; above 2000 ft L = 1750 ft and sigma from the exceedance table
    (severe = 1e-5: 23.0 ft/s at 3750 ft); linear in between."""
    h = 300.0
    s, L = milspec_scales(h * units.FT, "moderate")
    k = 0.177 + 0.000823 * h
    sw = 0.1 * 30.0 * units.KNOT / units.FT
    np.testing.assert_allclose(s / units.FT, [sw / k ** 0.4, sw / k ** 0.4, sw])
    np.testing.assert_allclose(L / units.FT, [h / k ** 1.2, h / k ** 1.2, h])
    s, L = milspec_scales(3750.0 * units.FT, "severe")
    np.testing.assert_allclose(s / units.FT, 23.0)
    np.testing.assert_allclose(L / units.FT, 1750.0)
    s15, L15 = milspec_scales(1500.0 * units.FT, "light")
    s1, L1 = milspec_scales(1000.0 * units.FT, "light")
    s2, L2 = milspec_scales(2000.0 * units.FT, "light")
    np.testing.assert_allclose(s15, 0.5 * (s1 + s2))
    np.testing.assert_allclose(L15, 0.5 * (L1 + L2))
    with pytest.raises(ParameterError, match="severity"):
        milspec_scales(100.0, "extreme")


def test_turbulence_run_bit_reproducible(tmp_path):
    """Reproducibility: two runs of a seeded turbulence experiment give identical recordings,
    bit for bit (also after a save and load); a different seed gives a different run."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    from hla_mj.experiments.recorder import Recording

    def table(seed):
        return {"experiment": {"name": "turb", "duration_s": 1.5, "seed": seed},
                "trim": {"speed_ft_s": 44.0},
                "turbulence": {"severity": "severe", "spatial": "four_point"},
                "record": {"rate_hz": 50.0, "channels": ["basic", "hull_wind_d_ft_s", "tail_left_wind_e_ft_s",
                                                         "rotor1_thrust_lb"]}}
    r1 = run_experiment(experiment_from_dict(table(3)), tmp_path / "a").recording
    r2 = run_experiment(experiment_from_dict(table(3)), tmp_path / "b").recording
    r3 = run_experiment(experiment_from_dict(table(4))).recording
    assert np.array_equal(r1.values, r2.values)
    assert np.array_equal(Recording.load(tmp_path / "a" / "data.parquet").values, r1.values)
    assert np.abs(r1["hull_wind_d_ft_s"]).max() > 0.1
    assert not np.array_equal(r1.values, r3.values)
