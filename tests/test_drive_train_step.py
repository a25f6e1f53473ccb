"""The drive trains in the step ([drive_train] enabled; hla_mj.forces.drive_train, issue 27):
each LPU's rotor and propeller speed and governor integrator are MuJoCo activations whose
rates the compiled step computes (mjcb_act_dyn returns them), the speed control points are
the governors' set points."""
from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from hla_mj import Airship
from hla_mj.analysis.linearize import linearize
from hla_mj.analysis.trim import TrimCondition, trim
from hla_mj.core import units
from hla_mj.forces.drive_train import STATE_NAMES
from hla_mj.simulation.kernel_layout import CTRL_PROPELLER_SPEED, CTRL_ROTOR_SPEED, N_CTRL
from hla_mj.vehicle.definition import load_vehicle
from hla_mj.vehicle.mjcf import CTRL_NAMES


@pytest.fixture(scope="module")
def vehicle_on():
    return load_vehicle().with_overrides({"drive_train": {"enabled": True}})


def _ship(vehicle, config):
    s = Airship(vehicle, config=config)
    return s


def _collective(ship, deg):
    """Every rotor's collective at ``deg`` (direct controls), the drive trains settled there."""
    for i in range(4):
        ship.data.ctrl[6 + 4 * i] = np.radians(deg)
    ship.settle_rotor_states()


def _forward(ship):
    mujoco.mj_forward(ship.model, ship.data)
    return ship._forces.out


def test_off_is_todays_model_bit_for_bit(tmp_path):
    """Regression (bit for bit): the vehicle file with ``[drive_train] enabled = false`` builds
    today's model (no activations, the 39 ctrl channels) and steps exactly as the same file
    without the table, through a speed-control step (set directly, as before). The kernel
    snapshot test (test_kernel.py) pins the step itself to its stored snapshot."""
    import hla_mj.vehicle.definition as definition
    src = definition.load_vehicle().path.read_text()
    stripped = re.sub(r"\n\[drive_train\]\n(?:(?!\n\[).)*", "\n", src, flags=re.S)
    assert "[drive_train]" in src and "[drive_train]" not in stripped
    p = tmp_path / "vehicle.toml"
    p.write_text(stripped)
    runs = []
    for v in (load_vehicle(), load_vehicle(p)):
        s = _ship(v, "unloaded")
        assert s.model.na == 0 and s.model.nu == N_CTRL and not s.drive_train
        s.set_flight_state(u=13.0)
        s.data.ctrl[CTRL_ROTOR_SPEED + 1] = 0.04 * v.components["rotor"].omega
        s.step(40)
        runs.append(s.get_state())
        s.close()
    assert np.array_equal(runs[0], runs[1])


def test_speed_control_points_clipped_to_the_file_range(vehicle_on):
    """The speed control points are clipped to ``[drive_train]``'s range (80 to 115 % of rated
    by default), like the fins to their deflection limit, with the drive train off and on
    (then as the governors' set points)."""
    for v in (load_vehicle(), vehicle_on):
        D = v.components["drive_train"]
        s = _ship(v, "unloaded")
        s.data.ctrl[CTRL_ROTOR_SPEED] = 0.5 * D.omega_rated[0]
        s.data.ctrl[CTRL_PROPELLER_SPEED + 2] = -0.5 * D.omega_rated[1]
        s.data.ctrl[CTRL_ROTOR_SPEED + 3] = 0.1 * D.omega_rated[0]
        out = _forward(s)
        assert out.extra_controls[3] == pytest.approx(0.15 * D.omega_rated[0], rel=1e-12)
        assert out.extra_controls[7 + 2] == pytest.approx(-0.20 * D.omega_rated[1], rel=1e-12)
        assert out.extra_controls[3 + 3] == pytest.approx(0.1 * D.omega_rated[0], rel=1e-12)
        s.close()


def test_neutral_speeds_leave_the_trim_unchanged(vehicle_on):
    """Closed form of the equilibrium: with the speed control points at 0 the trim (44 ft/s,
    unloaded) with the drive train is today's, commands and power to 1e-12; the point holds
    the shafts at rated speed and each governor at its shaft's load torque, so every state
    rate, the drive train's included, is zero there."""
    cond = TrimCondition(speed=44.0 * units.FT)
    pts = []
    for v in (load_vehicle(), vehicle_on):
        s = _ship(v, "unloaded")
        op = trim(s, cond)
        assert op.converged
        pts.append((s, op))
    (s0, p0), (s1, p1) = pts
    np.testing.assert_allclose(p1.commands, p0.commands, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p1.power, p0.power, rtol=1e-12)
    assert p0.act is None and p1.act.shape == (16,)
    np.testing.assert_array_equal(p1.act[:8], 0.0)
    np.testing.assert_allclose(p1.act[8:12], p1.rotor_power / s1.vehicle.components["rotor"].omega, rtol=1e-12)
    p1.apply(s1)
    out = _forward(s1)
    assert np.max(np.abs(out.act_dot)) < 1e-9
    assert np.max(np.abs(s1.data.qacc)) < 1e-6
    for s, _ in pts:
        s.close()


def test_hover_thrust_follows_rpm_squared_through_the_governor(vehicle_on):
    """Closed forms, hover at fixed collective (the hull held, still air: payload-only):
    after a set-point step of +6 % (rotors 1, 2) and -8 % (rotors 3, 4) each rotor's thrust is
    ``T0 (Omega / Omega_0)^2`` at every instant of the transient (1e-9), and the PI governor
    brings the speed to its set point without a steady error (no droop: 1e-6 of rated
    after 12 s; bandwidth 2 rad/s, damping 0.7 and more from the rotor's torque slope)."""
    s = _ship(vehicle_on, "payload-only")
    D = vehicle_on.components["drive_train"]
    om0 = D.omega_rated[0]
    _collective(s, 8.0)
    out = _forward(s)
    T0 = out.rotor["thrust"].copy()
    assert np.all(T0 > 1e4)
    steps = np.array([0.06, 0.06, -0.08, -0.08])
    s.data.ctrl[CTRL_ROTOR_SPEED:CTRL_ROTOR_SPEED + 4] = steps * om0
    worst = 0.0
    for _ in range(480):
        s.step(1)
        out = _forward(s)
        ratio = (out.shaft_speed[:4] / om0) ** 2
        worst = max(worst, float(np.max(np.abs(out.rotor["thrust"] / (T0 * ratio) - 1.0))))
    assert worst < 1e-9                      # (a NaN would fail the comparisons below)
    assert np.all(np.isfinite(out.rotor["thrust"]))
    np.testing.assert_allclose(out.shaft_speed[:4] / om0, 1.0 + steps, atol=1e-6)
    np.testing.assert_allclose(s.data.act[:4], steps * om0, atol=1e-5)
    s.close()


def _energy_residual(ship, op, D, dt, steps=(0.12, 0.10), duration=6.0):
    m, d = ship.model, ship.data
    op.apply(ship)
    m.opt.timestep = dt
    d.ctrl[CTRL_ROTOR_SPEED:CTRL_ROTOR_SPEED + 4] = steps[0] * D.omega_rated[0]
    d.ctrl[CTRL_PROPELLER_SPEED:CTRL_PROPELLER_SPEED + 4] = steps[1] * D.omega_rated[1]
    out = _forward(ship)
    J = np.repeat(D.inertia, 4)
    rows = []
    for k in range(int(round(duration / dt)) + 1):
        if k:
            mujoco.mj_step(m, d)
            out = _forward(ship)
        load = out.rotor["power"].sum() + out.propeller["power"].sum()
        rows.append((d.time, out.engine_power.sum(), load, 0.5 * (J * out.shaft_speed ** 2).sum(),
                     out.engine_power.max()))
    r = np.array(rows)
    engine, load = np.trapezoid(r[:, 1], r[:, 0]), np.trapezoid(r[:, 2], r[:, 0])
    dK = r[-1, 3] - r[0, 3]
    return (engine - load - dK) / dK, r[:, 4].max()


@pytest.mark.parametrize("config", ["unloaded", "slung"])
def test_energy_balance_in_the_step(vehicle_on, config):
    """Energy balance (issue 27): the engines' work = the rotors' and propellers' shaft work
    (the rotor and propeller models' powers) + the change of the drive trains' kinetic energy
    ``J Omega^2 / 2``, over a rotor and propeller speed step of the trimmed ship in hover,
    sampled at every step and integrated by the trapezoid rule: the residual is the
    integration's error.

    * unloaded, +4 % / +4 %: the engines stay below their limits (smooth): second order
      (halving the step divides it by 3 to 5; measured 4.00 twice over) and below 5e-4 of
      the kinetic energy's change at 0.025 s (measured 1.9e-4);
    * slung, +12 % / +10 %: the step runs into the engines' power limit (Fig. 4's 1525 hp
      each), where the governors' torque has a kink: below 5e-4 at both steps (measured
      4.8e-6 and 1e-7; where the kink falls between samples sets the halving ratio, so no
      order is claimed there)."""
    s = _ship(vehicle_on, config)
    D = vehicle_on.components["drive_train"]
    op = trim(s, TrimCondition(speed=0.0))
    dt0 = s.model.opt.timestep
    steps = (0.12, 0.10) if config == "slung" else (0.04, 0.04)
    e1, peak = _energy_residual(s, op, D, dt0, steps)
    e2, _ = _energy_residual(s, op, D, dt0 / 2, steps)
    assert abs(e1) < 5e-4 and abs(e2) < 5e-4
    if config == "slung":
        assert peak == pytest.approx(D.power_available, rel=1e-9)      # the limit acted
    else:
        assert peak < 0.95 * D.power_available
        assert 3.0 < e1 / e2 < 5.0
    s.close()


@pytest.mark.filterwarnings("ignore::hla_mj.analysis.linearize.OperatingPointWarning")
def test_linearization_names_the_drive_states_and_keeps_27_control_columns(vehicle_on):
    """Closed form of the governed shaft (hull held, hover, payload-only): A's block of each
    rotor's speed and governor is ``[[-(K_p + dQ/dOmega)/J, 1/J], [-K_i, 0]]`` with the rotor
    model's ``dQ/dOmega = 2 Q / Omega`` at fixed collective (Q ~ Omega^2), and B's speed
    column ``(K_p / J, K_i)``; B keeps one column per ctrl channel (the state actuators carry
    no input), A one named row per drive-train state."""
    s = _ship(vehicle_on, "payload-only")
    D = vehicle_on.components["drive_train"]
    _collective(s, 8.0)
    lin = linearize(None, s, states="all", inputs="all")
    assert lin.B_full.shape[1] == len(CTRL_NAMES) == N_CTRL
    assert all(n in lin.all_states for n in STATE_NAMES)
    Q = _forward(s).rotor["torque"][1]
    assert Q > 1e3
    om = D.omega_rated[0]
    a = lin.submodel(states=["lpu2_rotor_speed", "lpu2_rotor_governor"], inputs=["ctl_lpu2_rotor_speed"])
    expect = np.array([[-(D.kp[0] + 2.0 * Q / om) / D.inertia[0], 1.0 / D.inertia[0]], [-D.ki[0], 0.0]])
    np.testing.assert_allclose(a.A, expect, rtol=1e-5, atol=1e-6 * np.abs(expect).max())
    np.testing.assert_allclose(a.B[:, 0], [D.kp[0] / D.inertia[0], D.ki[0]], rtol=1e-6)
    s.close()


def test_drive_train_channels_are_recorded(vehicle_on):
    """Regression of the recorder's view: the drive-train channels (rpm, engine torque,
    power, governor) equal the step's outputs in their units."""
    from hla_mj.experiments.recorder import Catalogue
    s = _ship(vehicle_on, "unloaded")
    cat = Catalogue(s)
    names = cat.select(["drive_train"])
    assert "lpu1_rotor_speed_rpm" in names and "lpu3_engine_power_hp" in names
    out = _forward(s)
    vals = cat.sources["drive_train"].fn(s)
    ch = cat.channels["lpu2_propeller_speed_rpm"]
    assert vals[ch.index] * ch.scale == pytest.approx(out.shaft_speed[5] / units.RPM, rel=1e-12)
    ch = cat.channels["lpu4_rotor_governor_ft_lb"]
    assert vals[ch.index] * ch.scale == pytest.approx(s.data.act[11] / units.FT_LBF, rel=1e-12)
    s.close()


def test_experiment_file_steps_a_governor_set_point():
    """An experiment file with the drive train on (vehicle overrides): a 5 rpm rotor-speed
    step is the governor's set point; the recorded shaft speed starts at rated (the trim
    settled the drive train), follows it (the PI loop's settling: within 1 % of the step
    after 4 s, bandwidth 2 rad/s, damping 0.7) and the engine power rises with it."""
    from hla_mj.experiments.runner import run_experiment
    t = {"experiment": {"name": "governor_step", "duration_s": 5.0},
         "vehicle": {"config": "unloaded", "overrides": {"drive_train": {"enabled": True}}},
         "trim": {"speed_ft_s": 44.0},
         "inputs": [{"type": "step", "channel": "lpu1_rotor_speed", "start_s": 0.5, "amplitude_rpm": 5.0}],
         "record": {"rate_hz": 10.0, "channels": ["inputs", "drive_train"]}}
    rec = run_experiment(t, progress=False).recording
    rated = load_vehicle().components["rotor"].omega / units.RPM
    rpm = np.asarray(rec["lpu1_rotor_speed_rpm"])
    assert rpm[0] == pytest.approx(rated, rel=1e-12)
    assert abs(rpm[-1] - (rated + 5.0)) < 0.05
    assert np.asarray(rec["lpu2_rotor_speed_rpm"])[-1] == pytest.approx(rated, abs=0.05)
    p = np.asarray(rec["lpu1_engine_power_hp"])
    assert p[-1] > p[0] * (1.0 + 5.0 / rated) ** 2
