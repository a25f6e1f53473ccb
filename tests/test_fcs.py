"""Flight control system (hla_mj.control.fcs): the six loops, their limits and the closed loop.

Closed-loop runs use a 0.05-s physics step (RK4; the controller samples every step) to
keep the suite fast: the loops' bandwidths are below 1 rad/s and the slung payload's
fastest mode is ~16 rad/s, well inside RK4's range at that step (the linear-vs-nonlinear
comparison below is the check that the step is fine).
"""
import math

import control
import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.control.controller_file import CHANNELS, MEASUREMENTS, REFERENCES, controller_from_dict, load_controller
from hla_mj.control.fcs import FlightControlSystem
from hla_mj.analysis.closed_loop import closed_loop_matrix, closed_loop_system
from hla_mj.analysis.trim import trim
from hla_mj.core.validation import ParameterError

DT = 0.05
DEG, FT = units.DEG, units.FT


def _ship(vehicle, config, speed_ft_s, dt=DT):
    ship = Airship(vehicle, config)
    ship.model.opt.timestep = dt
    op = trim(ship, speed=speed_ft_s * FT)
    return ship, op


@pytest.fixture(scope="module")
def cruise(vehicle):
    """Unloaded vehicle trimmed at 44 ft/s (the paper's Table 2 condition)."""
    ship, op = _ship(vehicle, "unloaded", 44.0)
    yield ship, op
    ship.close()


def _run(ship, fcs, seconds, record=()):
    """Step the closed loop; return the controller's update times and its chosen
    internals at each update (the measurements are those of the update's instant)."""
    n = int(round(seconds / ship.model.opt.timestep))
    t = np.zeros(n)
    rec = {k: np.zeros((n,) + np.shape(fcs.internals[k])) for k in record}
    for k in range(n):
        t[k] = ship.data.time
        fcs.step(ship)
        for name in record:
            rec[name][k] = fcs.internals[name]
        ship.step()
    return t, rec


def _crossing(t, y, level):
    """First time y reaches level, linearly interpolated between samples."""
    k = int(np.argmax(y >= level))
    assert k > 0 and y[k] >= level
    return t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1])


def test_trim_initialised_loop_leaves_trimmed_vehicle_at_rest(cruise):
    """Closed form: at the trim every error is zero and each integrator starts at its
    channel's trim command, so the first commands equal the trim commands exactly and
    the trimmed vehicle stays at rest (20 s: velocities and attitude within 1e-4 ft/s,
    deg of the trim; the integrators move by no more than the trim residual needs)."""
    ship, op = cruise
    op.apply(ship)
    fcs = FlightControlSystem(ship=ship)
    fcs.reset(op)
    fs0 = ship.flight_state()
    fcs.step(ship)
    assert np.array_equal(ship.data.ctrl[0:6], op.commands)
    assert np.all(fcs.internals["error"] == 0.0)
    _, rec = _run(ship, fcs, 20.0, ("integrator", "hold"))
    fs1 = ship.flight_state()
    for k in ("u_ft_s", "v_ft_s", "w_ft_s", "p_deg_s", "q_deg_s", "r_deg_s", "phi_deg", "theta_deg",
              "psi_deg"):
        assert abs(fs1[k] - fs0[k]) < 1e-4, k
    assert np.max(np.abs(rec["integrator"] - op.commands)) < 1e-5 * DEG
    assert not np.any(rec["hold"])


def test_pitch_step_zero_steady_state_error_and_linear_agreement(cruise):
    """Closed form and model consistency, 1-deg pitch-attitude command at 44 ft/s:
    (a) the integral path gives the closed-loop linear model unit DC gain from the
    pitch reference to the pitch attitude (exact) and the nonlinear run ends (60 s
    after the step) with |error| < 0.01 deg; (b) the nonlinear closed-loop response
    follows the closed-loop linear model (plant linearization interconnected with
    the linear controller, integrator states included) within 1 % of the step
    (RMS; 2 % at most) and its rise times to 50 % and 90 %, set by the dominant
    closed-loop roots, within 2 %."""
    ship, op = cruise
    fcs = FlightControlSystem(ship=ship)
    cl = closed_loop_system(op, ship, fcs)
    op.apply(ship)
    fcs.reset(op)
    t0, amp = 1.0, 1.0 * DEG
    fcs.add_reference_step(t0, relative=True, theta=amp)
    t, rec = _run(ship, fcs, 61.0, ("measurement", "error"))
    it = MEASUREMENTS.index("theta")
    y_nl = (rec["measurement"][:, it] - fcs._ref0[REFERENCES.index("theta")]) / amp
    g = cl.sys["m_theta", "ref_theta"]
    assert abs(g.dcgain() - 1.0) < 1e-9
    assert abs(rec["error"][-1, CHANNELS.index("pitch")]) < 0.01 * DEG
    after = t >= t0 + 1e-9
    tl = t[after] - t0
    y_l = np.ravel(control.step_response(g, T=tl).outputs)
    yn = y_nl[after]
    assert np.sqrt(np.mean((yn - y_l) ** 2)) < 0.01
    assert np.max(np.abs(yn - y_l)) < 0.02
    for level in (0.5, 0.9):             # rise times, set by the dominant closed-loop roots
        tn, tlin = _crossing(tl, yn, level), _crossing(tl, y_l, level)
        assert abs(tn - tlin) <= 0.02 * tlin, level


def test_integrator_hold_at_output_limit(cruise):
    """Closed form (the paper's rule) and a stated bound, 40-deg heading command at 44 ft/s
    (the yaw loop's proportional path alone asks for three times its 12-deg output
    limit): while the input is removed the integrator does not move at all (no
    windup); it is restored only when its input changes sign (no longer drives into
    the limit last reached); it never leaves its limits. After the command returns to the trim heading, the loop recovers with an
    overshoot past the trim no larger than the loop's own linear step overshoot (from
    the closed-loop linear model) plus 5 % of the excursion."""
    ship, op = cruise
    fcs = FlightControlSystem(ship=ship)
    cl = closed_loop_system(op, ship, fcs)
    op.apply(ship)
    fcs.reset(op)
    j = CHANNELS.index("yaw")
    s = fcs.gains(fcs.internals["airspeed"][0])
    amp, t_back = 40.0 * DEG, 31.0
    fcs.add_reference_step(1.0, relative=True, psi=amp)
    fcs.add_reference_step(t_back, relative=True, psi=0.0)
    t, rec = _run(ship, fcs, 65.0, ("integrator", "hold", "output_saturated", "integrator_limited",
                                    "output", "error", "measurement"))
    I, hold, err = rec["integrator"][:, j], rec["hold"][:, j], rec["error"][:, j]
    sat, lim = rec["output_saturated"][:, j], rec["integrator_limited"][:, j]
    assert np.any(sat > 0) and np.any(sat < 0)                       # both limits were reached
    assert np.allclose(rec["output"][sat > 0, j], s["out_hi"][j])
    # input removed during update k: held before and after it (and not re-held by the
    # integrator limit within it)
    held = np.flatnonzero((hold[1:] != 0) & (hold[1:] == hold[:-1]) & (lim[1:] == 0)) + 1
    assert held.size > 20
    assert np.all(I[held] == I[held - 1])
    released = np.flatnonzero((hold[:-1] != 0) & (hold[1:] == 0)) + 1
    assert released.size >= 2
    # released only when the input no longer pushes into the limit last encountered
    # (the held one, or one the output reached in that very update)
    h = np.where(sat[released] != 0, sat[released], hold[released - 1])
    assert np.all(np.sign(err[released]) == -h)
    # and never held while the input points away from the limit
    assert not np.any((hold != 0) & (np.sign(err) == -hold))
    assert np.all(I >= s["int_lo"][j] - 1e-12) and np.all(I <= s["int_hi"][j] + 1e-12)
    psi = rec["measurement"][:, MEASUREMENTS.index("psi")] - fcs._ref0[REFERENCES.index("psi")]
    k_back = np.searchsorted(t, t_back)
    excursion = psi[k_back]
    overshoot = -np.min(psi[k_back:]) / excursion
    y = np.ravel(control.step_response(cl.sys["m_psi", "ref_psi"], T=np.linspace(0.0, 150.0, 3001)).outputs)
    assert excursion > 0.9 * amp
    assert overshoot <= (y.max() - 1.0) + 0.05
    assert abs(psi[-1]) < 0.1 * excursion                             # and it is coming back


def test_interconnect_matches_algebra_and_default_gains_stabilise(vehicle):
    """Model consistency and the issue's stability target (a regression of the design
    script's output: re-run scripts/design_gains.py after recalibrating the vehicle):
    the control.interconnect closed loop has the plant states plus the six integrator
    states and the same roots as the direct algebra; with the default controller file
    every closed-loop root of the unloaded, loaded and slung vehicle is stable at 0, 44
    and 100 ft/s, including the open loop's divergent roots."""
    for config in ("unloaded", "loaded", "slung"):
        ship = Airship(vehicle, config)
        fcs = FlightControlSystem(ship=ship)
        try:
            for V in (0.0, 44.0, 100.0):
                op = trim(ship, speed=V * FT)
                cl = closed_loop_system(op, ship, fcs)
                assert cl.sys.nstates == len(cl.plant.select(False)[3]) + 6
                assert cl.states[-6:] == tuple(f"i_{c}" for c in CHANNELS)
                A, _ = closed_loop_matrix(cl.plant, fcs.gains(cl.plant.airspeed))
                ev = np.sort_complex(np.linalg.eigvals(A))
                assert np.allclose(np.sort_complex(cl.poles), ev, atol=1e-9)
                assert cl.stable, (config, V, cl.poles[:3])
                assert np.max(cl.poles.real) < 0.0
                if config == "slung":
                    assert cl.payload_modes and all(c is not None for _, c in cl.payload_modes)
        finally:
            ship.close()


def test_closed_loop_modes_named_from_the_open_loop(vehicle):
    """Regression: the named closed-loop modes (root locus in the loop gain from the open
    loop's named modes, for ``hla-mj modes --closed-loop``) cover every closed-loop root
    once (pairs count twice), carry the open loop's payload-mode names for the slung
    vehicle, and serialize to JSON like the open-loop analysis."""
    import json
    from hla_mj.analysis.closed_loop import closed_loop_analysis
    an = closed_loop_analysis("slung", 44.0, vehicle=vehicle)
    ms = an.modes
    n = sum(2 if m.kind == "oscillatory" else 1 for m in ms)
    assert n == an.closed_loop.sys.nstates
    ev = np.sort_complex(np.concatenate([[m.eigenvalue, np.conj(m.eigenvalue)] if m.kind == "oscillatory"
                                         else [m.eigenvalue] for m in ms]))
    assert np.allclose(ev, np.sort_complex(an.closed_loop.poles), atol=1e-8)
    names = " ".join(m.name for m in ms)
    for nm in ("lateral pendulum", "longitudinal pendulum", "pitch", "roll"):
        assert nm in names
    d = json.loads(json.dumps(an.as_dict()))
    assert d["closed_loop"] is True and d["stable"] is True and len(d["modes"]) == len(ms)


def test_pendulum_fraction_finds_the_six_payload_modes(vehicle):
    """Regression (consistency of two classifications): with the relative attitude
    counted at the sling drop, hla_mj.control.fcs.pendulum_fraction puts each of the six payload
    modes that hla_mj.analysis.modes names structurally (pendulums, yaw, heave, roll and pitch
    vibrations) at >= 0.5 and every vehicle mode below it, for the slung vehicle at 44
    and 72 ft/s (counting the c.g. motion only, the yaw vibration, a twist on the cables,
    fell below it at 72 ft/s and the design check took it for a hull mode)."""
    from hla_mj.analysis.closed_loop import pendulum_fraction
    from hla_mj.analysis.modes import PAYLOAD_MODE_NAMES, analyze
    for speed in (44.0, 72.0):
        an = analyze("slung", speed, vehicle=vehicle, shares=False)
        lin = an.lin
        keep = [i for i, n in enumerate(lin.all_states) if n not in ("x", "y", "h")]
        A = lin.A_full[np.ix_(keep, keep)]
        st = [lin.all_states[i] for i in keep]
        lam, frac = pendulum_fraction(A, st, arm_m=lin.payload_ref_length)
        for m in an.modes:
            if m.kind == "neutral":
                continue
            k = int(np.argmin(np.abs(lam - m.eigenvalue)))
            if m.name in PAYLOAD_MODE_NAMES:
                assert frac[k] >= 0.5, (speed, m.name, frac[k])
            else:
                assert frac[k] < 0.5, (speed, m.name, frac[k])


def test_position_hold_station_keeping(vehicle):
    """Model consistency, hover station keeping: with position hold the closed loop
    includes the position states and is stable, and a 1-ft north position command
    in the nonlinear run follows the linear closed-loop model within 3 % of the step
    (RMS, 40 s; the error grows with the step, 4 % at 3 ft: the lightly loaded unloaded
    rotors and the propellers near zero airspeed are nonlinear in the hover drift
    speeds); without position hold the same model leaves the position free."""
    ship, op = _ship(vehicle, "unloaded", 0.0)
    try:
        fcs = FlightControlSystem(ship=ship, position_hold=True)
        cl = closed_loop_system(op, ship, fcs)
        assert {"x", "y", "h"} <= set(cl.states) and cl.stable
        assert "x" not in closed_loop_system(op, ship, fcs, position_hold=False).states
        op.apply(ship)
        fcs.reset(op)
        amp = 1.0 * FT
        fcs.add_reference_step(0.0, relative=True, north=amp)
        t, rec = _run(ship, fcs, 40.0, ("measurement",))
        y_nl = (rec["measurement"][:, MEASUREMENTS.index("north")] - fcs._ref0[REFERENCES.index("north")]) / amp
        y_l = np.ravel(control.step_response(cl.sys["m_north", "ref_north"], T=t).outputs)
        assert np.sqrt(np.mean((y_nl - y_l) ** 2)) < 0.03
        assert y_nl[-1] > 0.5
    finally:
        ship.close()


def test_sensors_location_orientation_and_sample_hold(cruise):
    """Closed form: a velocity sensor at r reads v_cg + omega x (r - r_cg) in its own
    axes; a rate sensor yawed 90 deg reads (q, -p, r); an attitude sensor pitched by 2
    deg reads theta + 2 deg at wings level; with a 0.2-s sample time the commands are
    updated every 4th 0.05-s step and held in between (zero-order hold)."""
    ship, op = cruise
    base = load_controller()
    from dataclasses import replace
    from hla_mj.control.controller_file import SensorDef
    r = np.array([30.0, -10.0, 20.0]) * FT
    sens = {"attitude": SensorDef(np.zeros(3), np.array([0.0, 2.0 * DEG, 0.0])),
            "rate": SensorDef(np.zeros(3), np.array([0.0, 0.0, 90.0 * DEG])),
            "velocity": SensorDef(r)}
    fcs = FlightControlSystem(replace(base, sensors=sens), ship=ship)
    w = np.array([0.01, -0.02, 0.015])
    ship.set_flight_state(u=13.0, v=0.5, w=-0.3, p=w[0], q=w[1], r=w[2], theta=0.05)
    m = fcs.measure()
    r_cg = ship.cg_flu * np.array([1.0, -1.0, -1.0])
    v_exp = np.array([13.0, 0.5, -0.3]) + np.cross(w, r - r_cg)
    assert np.allclose(m[6:9], v_exp, atol=1e-9)
    assert np.allclose(m[3:6], [w[1], -w[0], w[2]], atol=1e-12)
    assert abs(m[1] - (0.05 + 2.0 * DEG)) < 1e-12 and abs(m[0]) < 1e-12
    op.apply(ship)
    fcs = FlightControlSystem(ship=ship, sample_time=0.2)
    fcs.reset(op)
    fcs.set_reference(relative=True, theta=1.0 * DEG)
    cmds = []
    for _ in range(12):
        fcs.step(ship)
        cmds.append(ship.data.ctrl[4])
        ship.step()
    cmds = np.array(cmds)
    changes = np.flatnonzero(np.diff(cmds) != 0.0) + 1
    assert list(changes) == [4, 8]


def test_crossfeed_and_schedule(cruise):
    """Closed form: a crossfeed X adds X (y - y_trim) to the other channel (roll into yaw,
    0.5 deg/deg); scheduled gains interpolate linearly in airspeed between the
    breakpoints and hold beyond them."""
    ship, op = cruise
    raw = _default_raw()
    raw["crossfeed"] = {"roll_to_yaw_deg_per_deg": 0.5}
    p = controller_from_dict(raw)
    op.apply(ship)
    fcs = FlightControlSystem(p, ship=ship)
    fcs.reset(op)
    fcs.set_reference(relative=True, phi=2.0 * DEG)
    fcs.step(ship)
    I = fcs.internals
    dy = I["output"] - op.commands
    assert abs(dy[CHANNELS.index("roll")]) > 0
    assert math.isclose(I["command"][5] - op.commands[5], dy[5] + 0.5 * dy[3], rel_tol=1e-12)
    bp = p.airspeed
    mid = 0.5 * (bp[0] + bp[1])
    assert np.allclose(p.at(mid)["kp"], 0.5 * (p.kp[0] + p.kp[1]))
    assert np.allclose(p.at(bp[-1] + 50.0)["kd"], p.kd[-1])
    assert np.allclose(p.at(-1.0)["ki"], p.ki[0])


def _default_raw():
    import tomllib
    from hla_mj.control.controller_file import default_controller_path
    with open(default_controller_path(), "rb") as f:
        return tomllib.load(f)


@pytest.mark.parametrize("edit, field", [
    (lambda r: r["loops"]["pitch"].__setitem__("attitude_gain_deg_per_deg", -1.0),
     "loops.pitch.attitude_gain_deg_per_deg"),
    (lambda r: r["loops"]["roll"].__setitem__("rate_gain_deg_per_deg_per_s", [0.1, 0.2]),
     "loops.roll.rate_gain_deg_per_deg_per_s"),
    (lambda r: r["loops"]["yaw"].__setitem__("output_limits_deg", [5.0, -5.0]), "loops.yaw.output_limits_deg"),
    (lambda r: r["loops"]["surge"].__setitem__("velocity_gain_deg_per_ft", 1.0), "loops.surge"),
    (lambda r: r["crossfeed"].__setitem__("roll_to_roll_deg_per_deg", 1.0), "crossfeed.roll_to_roll"),
    (lambda r: r["sensors"]["velocity"].__setitem__("position_ft", "nose"), "sensors.velocity.position_ft"),
])
def test_controller_file_errors_name_the_field(edit, field):
    """Regression: a bad controller file raises ParameterError naming the field (and the
    accepted range or form)."""
    raw = _default_raw()
    edit(raw)
    with pytest.raises(ParameterError) as e:
        controller_from_dict(raw)
    assert field in str(e.value)
