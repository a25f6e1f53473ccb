"""Modes: the paper's notation, naming from eigenvectors, damping shares, Table 2, Fig. 6, CLI."""
import json
import math

import numpy as np
import pytest

from hla_mj.analysis.linear_model import LinearModel
from hla_mj.analysis.modes import PAYLOAD_MODE_NAMES, VEHICLE_MODE_NAMES, analyze, modes
from hla_mj.paper.table2 import _within, compare_table2
from hla_mj.analysis.sweep import speed_sweep
from mass_matrix import rigid_body_matrix

_DOMINANT = {"surge": {"surge"}, "heave": {"heave"}, "pitch": {"pitch"}, "roll": {"roll"},
             "sway-yaw 1": {"yaw", "sway"}, "sway-yaw 2": {"yaw", "sway"},
             "lateral pendulum": {"payload y", "payload roll"}, "longitudinal pendulum": {"payload x"},
             "yaw vibration": {"payload yaw"}, "heave vibration": {"payload z"},
             "roll vibration": {"payload roll"}, "pitch vibration": {"payload pitch"}}


@pytest.fixture(scope="module")
def analyses():
    """Trim, linear model and modes at 44 ft/s: unloaded, payload only and slung."""
    return {c: analyze(c, 44.0, check_limits=False) for c in ("unloaded", "payload-only", "slung")}


def _toy(A: np.ndarray, states) -> LinearModel:
    n = len(states)
    return LinearModel(np.asarray(A, float), np.zeros((n, 28)), tuple(states), tuple(states), (),
                       "unloaded", 10.0, np.zeros(3))


def test_notation_closed_form():
    """Closed form of the paper's notation: a pitch oscillator s^2 + 2 zeta omega s + omega^2
    gives [zeta, omega] and time to half amplitude 0.693/(zeta omega); a real root
    s = -1/T gives (1/T) and 0.693 T; an unstable root the time to double amplitude."""
    z, w = 0.107, 0.273
    ms = modes(_toy([[-2 * z * w, -w * w], [1.0, 0.0]], ("q", "theta")))
    p = ms["pitch"]
    assert p.kind == "oscillatory"
    assert p.zeta == pytest.approx(z, rel=1e-12) and p.omega == pytest.approx(w, rel=1e-12)
    assert p.time_to_half_s == pytest.approx(math.log(2) / (z * w), rel=1e-12)
    assert p.notation() == "[0.107, 0.273]"
    ms = modes(_toy([[-0.0245]], ("u",)))
    assert ms["surge"].inv_T == pytest.approx(0.0245) and ms["surge"].time_to_half_s == pytest.approx(0.693 / 0.0245, rel=1e-3)
    ms = modes(_toy([[0.175]], ("v",)))
    d = ms["sway-yaw 1"].as_dict()
    assert d["inv_T_1_s"] == pytest.approx(-0.175) and d["time_to_double_amplitude_s"] == pytest.approx(0.693 / 0.175, rel=1e-3)


def test_vehicle_mode_names_unloaded(analyses):
    """Naming on the published configuration (unloaded, 44 ft/s): the six vehicle names
    of the issue are present, each named mode's eigenvector is dominated by the right
    degree of freedom, longitudinal modes lie in u, w, theta and lateral ones in v, phi,
    psi, sway-yaw 1 is the less stable real root, and the zero roots are named for
    position and heading. Structure only (values depend on the calibration)."""
    ms = analyses["unloaded"].modes
    names = ms.names()
    assert set(VEHICLE_MODE_NAMES) <= set(names)
    assert {"north position", "east position", "altitude", "heading"} <= set(names)
    assert len(names) == len(set(names))
    for nm in VEHICLE_MODE_NAMES:
        m = ms[nm]
        top = max(m.participation, key=m.participation.get)
        assert top in _DOMINANT[nm], (nm, m.participation)
        assert m.oscillatory == (nm in ("pitch", "roll"))
    assert ms["sway-yaw 1"].eigenvalue.real >= ms["sway-yaw 2"].eigenvalue.real
    for nm in ("surge", "heave", "pitch"):
        assert ms[nm].group == "longitudinal"
    for nm in ("sway-yaw 1", "sway-yaw 2", "roll"):
        assert ms[nm].group == "lateral"
    # the eigenvalue count: 12 states -> 4 real + 2 pairs + 4 neutral roots
    n = sum(2 if m.oscillatory else 1 for m in ms)
    assert n == 12


def test_damping_shares_add_up(analyses):
    """Exactness of the damping split: for every vehicle mode the components'
    contributions to the decay rate (Rayleigh quotients of the component matrices) sum to
    -Re s, and the shares of each classical damping derivative sum to 1."""
    for m in analyses["unloaded"].modes:
        if m.kind == "neutral":
            continue
        assert sum(m.decay_rate_contribution.values()) == pytest.approx(-m.eigenvalue.real, rel=1e-9, abs=1e-12)
        ds = {k: v for k, v in m.derivative_share.items() if isinstance(v, float) and k != "value_1_s"}
        assert sum(ds.values()) == pytest.approx(1.0, abs=1e-9)
    # The rotors damp the pitch mode; their share may exceed 1 where the hull's Munk moment
    # takes damping away (negative share).
    assert analyses["unloaded"].modes["pitch"].damping_share["rotors"] > 0.0


def test_payload_mode_names(analyses):
    """Naming of the payload modes: payload only (Table 2 line d) has exactly the six
    payload names, each dominated by the right relative motion, pendulums slower than
    the vibrations; slung (lines c and e) has all six vehicle and six payload names and
    the payload modes move the hull little (out of phase)."""
    ms = analyses["payload-only"].modes
    assert set(ms.names()) == set(PAYLOAD_MODE_NAMES)
    for nm in PAYLOAD_MODE_NAMES:
        m = ms[nm]
        assert m.oscillatory
        assert max(m.participation, key=m.participation.get) in _DOMINANT[nm], (nm, m.participation)
    slow = max(ms[n].omega for n in ("lateral pendulum", "longitudinal pendulum"))
    assert slow < min(ms[n].omega for n in ("yaw vibration", "heave vibration", "roll vibration",
                                             "pitch vibration"))
    sl = analyses["slung"].modes
    assert set(VEHICLE_MODE_NAMES) | set(PAYLOAD_MODE_NAMES) <= set(sl.names())
    hv = sl["heave vibration"].modal_ratios
    assert 0.0 < hv["w_h_to_w_p"] < 0.5
    assert abs(hv["w_h_leads_w_p_deg"]) > 90.0                 # out of phase
    assert len(sl["pitch"].modal_ratios["alpha_h_theta_h_theta_p"]) == 3


def test_phases_wrapped(analyses):
    """Every modal phase ("x leads y") is in (-180, 180] deg: a lag prints as a negative
    lead (the unloaded pitch mode's theta-w phase printed as 331 deg, which is -29);
    the wrap itself against closed forms."""
    from hla_mj.analysis.modes import wrap_phase_deg
    assert [wrap_phase_deg(x) for x in (331.0, 180.0, -180.0, 540.0, -29.0, 0.0)] == \
        [-29.0, 180.0, 180.0, 180.0, -29.0, 0.0]
    n = 0
    for an in analyses.values():
        for m in an.modes:
            for k, v in m.modal_ratios.items():
                if "leads" in k and v is not None:
                    assert -180.0 < v <= 180.0, (m.name, k, v)
                    n += 1
    assert n >= 3


def test_heave_vibration_modal_ratio_follows_the_mass_ratio_rule(analyses):
    """Consistency with the paper's rule (Sec. III, Table 2 line e): in the coupled heave
    vibration the hull's heave over the payload's, |w_h : w_p|, is the payload mass over
    the vehicle's effective z-mass (its mass and the z apparent mass its free joint
    carries: hull, tail panels) within 5 %, as the paper's own pair is (0.179 against
    0.175, 2 %); and the ratio is within 10 % of the paper's 0.179."""
    from hla_mj import Airship
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle()
    ratio = analyses["slung"].modes["heave vibration"].modal_ratios["w_h_to_w_p"]
    ship = Airship(v, "slung")
    try:
        m_vehicle = ship.mass_properties()["mass"]
        m33 = ship.apparent_mass_matrix()[2, 2]
    finally:
        ship.close()
    rule = v.payload.mass / (m_vehicle + m33)
    assert ratio == pytest.approx(rule, rel=0.05)
    assert ratio == pytest.approx(0.179, rel=0.10)


def test_coupled_lateral_pendulum_is_the_pendulum_on_the_free_hull(analyses):
    """Closed form (two rigid bodies): the coupled lateral pendulum (Table 2 line e) is the
    payload-only pendulum (line d, the hull held) hung from a free hull: the payload mass
    on a spring ``m_p w_d^2`` from the sling's hull points (x_s, z_s below the c.v.), the
    hull's lateral (v, p, r) mass matrix about the c.v. (rigid body and the apparent mass
    its joint carries), its roll stiffness ``W h + W_p z_s``: the higher root of that
    4 x 4 within 2 % of the model's line e. (So the model's e lies above its d by the
    hull's participation, sqrt(1 + m_p / M_eff) at the suspension point: the paper's e,
    6 % below its d, is outside what a free rigid hull allows.)"""
    from hla_mj import Airship
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle()
    w_d = analyses["payload-only"].modes["lateral pendulum"].omega
    w_e = analyses["slung"].modes["lateral pendulum"].omega
    ship = Airship(v, "slung")
    try:
        mp = ship.mass_properties()
        MA = ship.apparent_mass_matrix()
    finally:
        ship.close()
    m, r = mp["mass"], np.asarray(mp["cg_b"], float)
    M = rigid_body_matrix(mp)
    lat = [1, 3, 5]
    m_p = v.payload.mass
    apex = v.payload.sling.hull_points_b
    x_s, z_s = apex[:, 0].mean(), apex[:, 2].mean()
    c = np.array([1.0, -z_s, x_s, -1.0])          # suspension's lateral motion minus the payload's
    K = m_p * w_d ** 2 * np.outer(c, c)
    K[1, 1] += v.g * (m * r[2] + m_p * z_s)
    MM = np.zeros((4, 4))
    MM[:3, :3] = (M + MA)[np.ix_(lat, lat)]
    MM[3, 3] = m_p
    w = np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(MM, K)).real))
    assert w_e == pytest.approx(w, rel=0.02)
    assert w_e > 1.05 * w_d


def test_table2_rule_and_rows(analyses):
    """The issue's rule as coded (closed form): omega and 1/T within 20 %, zeta within
    0.05 or 25 %, same stability sign; and the comparison rows for lines a, d, e cover
    every published cell, each marked by that rule."""
    assert _within("omega", 0.273, 0.32)[2] and not _within("omega", 0.273, 0.33)[2]
    assert _within("inv_T", -0.175, -0.2)[2] and not _within("inv_T", -0.175, 0.01)[2]
    assert _within("zeta", 0.107, 0.156)[2] and not _within("zeta", 0.107, 0.16)[2]
    assert _within("zeta", 0.371, 0.46)[2]                       # 25 % of 0.371 > 0.05
    assert not _within("zeta", -0.004, 0.003)[2]                  # within 0.05 but unstable/stable
    an = {"unloaded": analyses["unloaded"], "payload-only": analyses["payload-only"],
          "slung": analyses["slung"]}
    cmp = compare_table2("ade", analyses=an)
    from hla_mj.paper.published import published
    t2 = published()["table2"]
    n_cells = sum(2 if isinstance(v, list) else 1
                  for k in ("a_unloaded", "d_slung_load_only", "e_coupled_payload_modes")
                  for v in t2[k].values())
    cells = [r for r in cmp.rows if r["ok"] is not None]
    assert len(cells) == n_cells
    for r in cells:
        assert r["ok"] == _within({"zeta": "zeta", "omega_rad_s": "omega"}.get(r["quantity"], "inv_T"),
                                  r["paper"], r["model"])[2]
    assert "within tolerance" in cmp.table()


def test_speed_sweep_and_plot(tmp_path):
    """Fig. 6 machinery (structure, not calibrated values): a sweep at 0, 44 and 100
    ft/s names the vehicle modes at each speed (pitch as one pair or as pitch 1 and 2),
    checks the paper's trends and draws the plot."""
    from hla_mj.analysis.plots_modes import plot_fig6
    sw = speed_sweep([0.0, 44.0, 100.0], progress=False)
    assert not sw.failures
    for ms in sw.modes:
        names = {m["name"] for m in ms}
        assert {"surge", "heave", "roll", "sway-yaw 1", "sway-yaw 2"} <= names
        assert "pitch" in names or {"pitch 1", "pitch 2"} <= names
    from hla_mj.paper.fig6 import fig6_trends   # the trends are the paper's (hla_mj.paper)
    assert set(fig6_trends(sw)) >= {"surge_inv_T_grows", "pitch_unstable_from_ft_s"}
    out = plot_fig6(sw, tmp_path / "fig6.png")
    assert out.stat().st_size > 10_000


def test_fig6_root_colours_distinct():
    """Fig. 6 draws each root in its own colour: every pair of the eight differs by at
    least 0.3 in RGB (Euclidean, 0-1 scale); pitch, pitch 1 and pitch 2 were three
    near-identical reds (tab:red twice and darkred)."""
    from matplotlib.colors import to_rgb

    from hla_mj.analysis.plots_modes import _COLOURS
    rgb = {k: np.array(to_rgb(c)) for k, c in _COLOURS.items()}
    names = list(rgb)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert np.linalg.norm(rgb[a] - rgb[b]) > 0.3, (a, b)


def test_cli_modes_json(capsys, analyses):
    """CLI contract: ``hla-mj modes --config unloaded --speed 44 --dt 0.005 --json`` prints
    ``modes`` with name, eigenvalue [re, im] and inv_T_1_s or zeta and omega_rad_s, plus
    modal_ratios; the roots at the halved timestep equal the default ones within 1 %."""
    from hla_mj.cli import main
    assert main(["modes", "--config", "unloaded", "--speed", "44", "--dt", "0.005", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["timestep_s"] == 0.005
    ref = analyses["unloaded"].modes
    for m in out["modes"]:
        assert {"name", "eigenvalue", "modal_ratios"} <= set(m)
        assert ("inv_T_1_s" in m) != ("zeta" in m and "omega_rad_s" in m)
        if m["name"] in VEHICLE_MODE_NAMES:
            lam = complex(*m["eigenvalue"])
            assert abs(lam - ref[m["name"]].eigenvalue) <= 0.01 * abs(lam)
