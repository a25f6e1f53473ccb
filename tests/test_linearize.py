"""Linearization: continuous time, the paper's states, closed forms and the nonlinear model."""
import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.analysis.linear_model import FLIGHT_STATES, LinearModel
from hla_mj.analysis.linearize import component_jacobians, linearize
from hla_mj.analysis.modes import modes
from hla_mj.analysis.trim import trim
from mass_matrix import rigid_body_matrix

V44 = 44.0 * units.FT


@pytest.fixture(scope="module")
def unloaded44():
    """The unloaded vehicle trimmed at 44 ft/s, and its linear model."""
    ship = Airship(config="unloaded")
    op = trim(ship, speed=V44)
    lin = linearize(op, ship)
    yield ship, op, lin
    ship.close()


def _roots(lin: LinearModel) -> np.ndarray:
    ms = modes(lin)
    return np.array([m.eigenvalue for m in ms if m.kind != "neutral"])


def test_timestep_independence(unloaded44):
    """Regression property (issue 5): the continuous-time model comes from the exact
    inversion of the Euler step, so halving and quartering the physics timestep (and
    re-trimming) moves no root by more than 1 % (in fact only by rounding)."""
    ship, op, lin = unloaded44
    ref = _roots(lin)
    dt0 = ship.model.opt.timestep
    try:
        for f in (0.5, 0.25):
            ship.model.opt.timestep = dt0 * f
            lam = _roots(linearize(trim(ship, speed=V44), ship))
            assert len(lam) == len(ref)
            for l0 in ref:
                assert np.min(np.abs(lam - l0)) <= 0.01 * abs(l0)
    finally:
        ship.model.opt.timestep = dt0


def test_kinematic_rows(unloaded44):
    """Closed form (kinematics about a level trim at speed U0): phi' = p, theta' = q,
    psi' = r, x' = u, y' = v + U0 psi, h' = -w + U0 theta. Checks the change of
    coordinates from MuJoCo's world-axis velocity and body rotation vector."""
    _, _, lin = unloaded44
    A, s = lin.A_full, lin.all_states
    U0 = lin.airspeed
    assert U0 == pytest.approx(V44, rel=1e-9)
    expect = {("phi", "p"): 1, ("theta", "q"): 1, ("psi", "r"): 1, ("x", "u"): 1, ("y", "v"): 1,
              ("y", "psi"): U0, ("h", "w"): -1, ("h", "theta"): U0}
    for row in ("phi", "theta", "psi", "x", "y", "h"):
        for j, col in enumerate(s):
            want = expect.get((row, col), 0.0)
            assert A[s.index(row), j] == pytest.approx(want, abs=1e-6 * max(1.0, abs(want)))


def test_roll_closed_form_buoyant_hull(vehicle):
    """Closed form: the neutrally buoyant hull (gravity scaled so weight = buoyancy),
    aerodynamics and rotors off, at rest. Buoyancy B acts at the c.v., the c.g. is h
    below it. Sway, roll and yaw couple through the mass matrix about the c.v., the rigid
    body's (m, its c.g. offset r, its inertia) plus the apparent mass M_A (the hull's m22 at
    the c.v., the tail panels' and rotor discs' off it: their roll inertia and sway-roll,
    roll-yaw coupling); the stiffness is B h on roll only, so exactly
    omega^2 = B h (M^-1)_pp, and the mode shape is M^-1 e_p: the roll centre lies
    (M^-1)_vp / (M^-1)_pp below the c.v. (with M_A = diag: m h / (m + m22), between c.v.
    and c.g.)."""
    ship = Airship(vehicle, "unloaded", aero=False, rotors=False)
    try:
        mp = ship.mass_properties()
        m, h = mp["mass"], mp["cg_b"][2]
        B = vehicle.displaced_air_weight     # the force at the c.v.; gravity acts on all of m,
        ship.model.opt.gravity[:] = [0.0, 0.0, -B / m]   # the gas in the envelope included
        ship.set_flight_state()
        assert np.max(np.abs(ship.data.qacc)) < 1e-9          # an equilibrium
        lin = linearize(None, ship, states="flight")
        roll = modes(lin)["roll"]
        M = rigid_body_matrix(mp)
        MA = ship.apparent_mass_matrix()
        lat = [1, 3, 5]                                  # v, p, r
        Ix = mp["inertia_b"][0, 0]
        Mi = np.linalg.inv((M + MA)[np.ix_(lat, lat)])
        omega = np.sqrt(B * h * Mi[1, 1])
        assert roll.omega == pytest.approx(omega, rel=1e-5)
        # the linearization sees the coupling of the bodies off the c.v. (the tail's m24,
        # m46, the rotor discs'): the diagonal of M_A alone predicts another frequency
        assert np.abs(MA[np.ix_(lat, lat)] - np.diag(np.diag(MA)[lat])).max() > 0.0
        omega_diag = np.sqrt(B * h * np.linalg.inv((M + np.diag(np.diag(MA)))[np.ix_(lat, lat)])[1, 1])
        assert abs(omega_diag / omega - 1.0) > 1e-3
        assert abs(roll.zeta) < 1e-6
        centre_ft = Mi[0, 1] / Mi[1, 1] / units.FT
        assert roll.modal_ratios["roll_center_below_cv_ft"] == pytest.approx(centre_ft, rel=1e-4)
        # without added mass the hull rolls about its c.g.
        ship.enable["added_mass"] = False
        lin0 = linearize(None, ship, states="flight")
        assert modes(lin0)["roll"].omega == pytest.approx(np.sqrt(B * h / Ix), rel=1e-5)
    finally:
        ship.close()


def test_free_response_matches_nonlinear(unloaded44):
    """Linear against nonlinear: from the 44-ft/s trim, a tiny perturbation of w, v, q
    and p; the full linear model's free response (control.initial_response) follows the
    RK4 nonlinear simulation (flight_state) for 6 s within 2 % of each state's
    largest excursion. (The surge speed u is excited only weakly, so its excursion
    carries the second-order terms: its error relative to the excursion scales with the
    perturbation, 4.8 % at four times these amplitudes, 1.3 % here.)"""
    import control
    ship, op, lin = unloaded44
    op.apply(ship)
    d = {"w": 0.005, "v": 0.005, "q": 2.5e-5, "p": 2.5e-5}    # m/s, rad/s
    ship.set_flight_state(u=V44, **d)
    n, every = 12, int(round(0.5 / ship.model.opt.timestep))     # 12 samples of 0.5 s
    keys = ("u_ft_s", "v_ft_s", "w_ft_s", "p_deg_s", "q_deg_s", "r_deg_s", "phi_deg", "theta_deg", "psi_deg")
    conv = np.array([units.FT] * 3 + [units.DEG] * 6)
    nl = []
    for k in range(n + 1):
        if k:
            ship.step(every)
        fs = ship.flight_state()
        nl.append(np.array([fs[c] for c in keys]) * conv)
    nl = np.array(nl) - np.array([V44, 0, 0, 0, 0, 0, 0, 0, 0])
    sys = lin.system(FLIGHT_STATES)
    x0 = np.array([d.get(s, 0.0) for s in FLIGHT_STATES])
    t = np.arange(n + 1) * every * ship.model.opt.timestep
    y = control.initial_response(sys, T=t, X0=x0).outputs.T
    scale = np.max(np.abs(nl), axis=0)
    for j, s in enumerate(FLIGHT_STATES):
        assert np.max(np.abs(y[:, j] - nl[:, j])) <= 0.02 * scale[j] + 1e-12, s


def test_component_split_matches_switching_off(unloaded44):
    """Consistency of two independent paths: the rotors' part of the damping columns
    (u..r) of A from the component split (their generalized forces differenced through
    the augmented mass matrix) equals the change of A when the rotors are switched off at
    the same state (velocity columns carry no mass-matrix term)."""
    ship, op, lin = unloaded44
    parts = component_jacobians(lin, ship)
    total = sum(parts.values())
    assert np.allclose(total, lin.A_full, atol=1e-12)
    try:
        ship.enable["rotors"] = False
        off = linearize(op, ship)
    finally:
        ship.enable["rotors"] = True
    cols = [lin.all_states.index(s) for s in ("u", "v", "w", "p", "q", "r")]
    rotor_props = parts["rotors"] + parts["propellers"]
    diff = lin.A_full[:, cols] - off.A_full[:, cols]
    assert np.allclose(rotor_props[:, cols], diff, atol=1e-6 * np.abs(diff).max())


def test_state_space_views(unloaded44):
    """Regression snapshot of the structure: StateSpace views have the documented
    states and inputs; the decoupled models are the sub-blocks of the full matrix; the
    transfer function theta/cmd_surge of the longitudinal model has the longitudinal
    model's poles; paper units scale the matrices consistently."""
    _, _, lin = unloaded44
    assert lin.commands.ninputs == 6 and lin.controls.ninputs == 16 and lin.gusts.ninputs == 6
    lon = lin.longitudinal(inputs="commands")
    assert [lon.state_labels[i] for i in range(lon.nstates)] == ["u", "w", "q", "theta"]
    i = [lin.all_states.index(s) for s in ("u", "w", "q", "theta")]
    assert np.array_equal(lon.A, lin.A_full[np.ix_(i, i)])
    lat = lin.lateral()
    assert lat.nstates == 5
    tf = lin.transfer_function("theta", "cmd_surge", model="longitudinal")
    assert np.allclose(np.sort_complex(tf.poles()), np.sort_complex(np.linalg.eigvals(lon.A)), atol=1e-6)
    mag, _ = lin.frequency_response("theta", "gust_tail_w", [0.1, 0.3], model="longitudinal")
    assert mag.shape == (2,) and np.all(mag > 0)
    pu = lin.in_paper_units()
    assert np.allclose(np.sort_complex(np.linalg.eigvals(pu.A)), np.sort_complex(np.linalg.eigvals(lin.A)))
    iu, iw = lin.all_states.index("u"), lin.all_states.index("theta")
    assert pu.A_full[iu, iw] == pytest.approx(lin.A_full[iu, iw] / units.FT * units.DEG)


def test_gust_columns_match_nonlinear_gust(unloaded44):
    """Linear against nonlinear, gust input: a small (0.1 ft/s) 4-s one-minus-cosine
    down-gust on the tail alone, as a wind-field disturbance in the nonlinear simulation
    and through the linear model's ``gust_tail_w`` column (control.forced_response): the
    pitch attitude and the vertical velocity agree for 20 s within 3 % of their peaks."""
    import control
    from hla_mj.atmosphere.gusts import OneMinusCosineGust
    from hla_mj.atmosphere.wind import WindField
    ship, op, lin = unloaded44
    op.apply(ship)
    peak, dur = 0.1 * units.FT, 4.0
    ship.set_wind(WindField(disturbances=[OneMinusCosineGust(peak, dur, start=0.0, applies_to="tail")]))
    try:
        every, n = 20, 100                          # 0.2 s samples, 20 s
        keys = ("theta_deg", "w_ft_s")
        nl = []
        for k in range(n + 1):
            if k:
                ship.step(every)
            fs = ship.flight_state()
            nl.append([fs["theta_deg"] * units.DEG, fs["w_ft_s"] * units.FT])
        nl = np.array(nl) - np.array(nl[0])
        t = np.arange(n + 1) * every * ship.model.opt.timestep
        g = np.where(t < dur, 0.5 * peak * (1.0 - np.cos(2.0 * np.pi * t / dur)), 0.0)
        sys = lin.system(FLIGHT_STATES, inputs=("gust_tail_w",), outputs=("theta", "w"))
        y = control.forced_response(sys, T=t, U=g).outputs.T
        for j, key in enumerate(keys):
            scale = np.max(np.abs(nl[:, j]))
            assert scale > 0
            assert np.max(np.abs(y[:, j] - nl[:, j])) <= 0.03 * scale, key
    finally:
        ship.set_wind(WindField())
