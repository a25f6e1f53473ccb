"""The paper's 27 control points in the step (issue 27): fins and rotor / propeller speeds.

Checks: at their neutral values (0) the new channels leave the loads those of the
force models' own Python API (the kernel snapshot test holds the trims); a rotor and a
propeller turning above rated give the loads of the model rebuilt at that tip speed
(hla_mj.forces.drive_train.at_speed: an independent solution; in hover at fixed
collective T ~ rpm^2, P ~ rpm^3, the closed form); a fin command changes each panel's
normal force by the thin-airfoil closed form q S a eta tau K delta (attached flow);
linearize's B has a named column for each of the 27.
"""
import math

import mujoco
import numpy as np
import pytest

from hla_mj.analysis.linearize import linearize
from hla_mj.analysis.trim import trim
from hla_mj.core import units
from hla_mj.forces.drive_train import at_speed
from hla_mj.forces.mixer import ALL_CONTROL_NAMES
from hla_mj.forces.propeller import propeller_forces
from hla_mj.forces.rotor import rotor_forces
from hla_mj.simulation.airship import Airship
from hla_mj.simulation.kernel_layout import CTRL_FIN, CTRL_PROPELLER_SPEED, CTRL_ROTOR_SPEED, N_CTRL
from hla_mj.vehicle.mjcf import CTRL_NAMES, EXTRA_CTRL


@pytest.fixture(scope="module")
def trimmed():
    ship = Airship(config="unloaded")
    op = trim(ship, speed=44.0 * units.FT)
    yield ship, op
    ship.close()


def _loads_at(ship, op, extra=None):
    op.apply(ship)
    if extra:
        for k, x in extra.items():
            ship.data.ctrl[k] = x
    mujoco.mj_forward(ship.model, ship.data)
    return ship._forces.out


def test_channel_layout():
    """The ctrl layout names the 27 control points once each; the step's indices agree."""
    assert len(CTRL_NAMES) == N_CTRL and EXTRA_CTRL == CTRL_FIN
    assert len(ALL_CONTROL_NAMES) == 27 and len(set(ALL_CONTROL_NAMES)) == 27
    assert all(f"ctl_{c}" in CTRL_NAMES for c in ALL_CONTROL_NAMES)
    assert CTRL_NAMES[CTRL_ROTOR_SPEED] == "ctl_lpu1_rotor_speed"
    assert CTRL_NAMES[CTRL_PROPELLER_SPEED] == "ctl_lpu1_propeller_speed"


def test_neutral_controls_leave_the_models_loads(trimmed):
    """Regression against the force models' Python API: at the trim, with fins and speeds
    at 0 (their neutral), each rotor's and propeller's loads in the step are those of
    rotor_forces / propeller_forces at the step's own hub velocities (rated speed), and
    the trim holds (accelerations within the trim's tolerance)."""
    ship, op = trimmed
    assert np.all(op.ctrl[EXTRA_CTRL:] == 0.0)
    U = _loads_at(ship, op)
    v = ship.vehicle
    V = np.array(U.v_rel_b[3:7])
    c = np.array(U.controls).reshape(4, 4)
    w = np.zeros(3)                                     # level trim: no body rates
    rl = rotor_forces(v.components["rotor"], V, w, c[:, 0], c[:, 1], c[:, 2], v.lpu.rotor_direction, v.rho)
    assert np.allclose([U.rotor[i].thrust for i in range(4)], rl.thrust, rtol=1e-12)
    pl = propeller_forces(v.components["propeller"], np.array(U.v_rel_b[7:11]), w, c[:, 3],
                          ship._pdir, v.rho)
    assert np.allclose([U.propeller[i].thrust for i in range(4)], pl.thrust, rtol=1e-12)
    assert np.max(np.abs(ship.data.qacc[:6])) < 1e-6


@pytest.mark.parametrize("ratio", [0.9, 1.05])
def test_rotor_and_propeller_speed_match_the_model_at_that_speed(trimmed, ratio):
    """Independent solution: LPU 1's rotor and LPU 2's propeller at ``ratio`` times rated
    speed give the loads of the models rebuilt at that tip speed (at_speed), to 1e-9."""
    ship, op = trimmed
    v = ship.vehicle
    rp, pp = v.components["rotor"], v.components["propeller"]
    U = _loads_at(ship, op, {CTRL_ROTOR_SPEED: (ratio - 1.0) * rp.omega,
                             CTRL_PROPELLER_SPEED + 1: (ratio - 1.0) * pp.omega})
    c = np.array(U.controls).reshape(4, 4)
    w = np.zeros(3)
    r0 = rotor_forces(at_speed(rp, ratio * rp.omega), np.array(U.v_rel_b[3]), w, c[0, 0], c[0, 1], c[0, 2],
                      v.lpu.rotor_direction[0], v.rho)
    out = U.rotor[0]
    assert out.thrust == pytest.approx(float(r0.thrust), rel=1e-9)
    assert out.power == pytest.approx(float(r0.power), rel=1e-9)
    assert np.allclose(out.force_b, r0.force_b, rtol=1e-9, atol=1e-6)
    assert np.allclose(out.moment_b, r0.moment_b, rtol=1e-9, atol=1e-3)
    p1 = propeller_forces(at_speed(pp, ratio * pp.omega), np.array(U.v_rel_b[8]), w, c[1, 3],
                          ship._pdir[1], v.rho)
    assert U.propeller[1].thrust == pytest.approx(float(p1.thrust), rel=1e-9)
    assert U.propeller[1].power == pytest.approx(float(p1.power), rel=1e-9)


def test_hover_thrust_scales_with_rpm_squared():
    """Closed form: in still-air hover at fixed collective the step's rotor thrust goes as
    the rotor speed squared and its power as the cube."""
    ship = Airship(config="unloaded")
    try:
        op = trim(ship, speed=0.0)
        rp = ship.vehicle.components["rotor"]
        T0 = _loads_at(ship, op).rotor[2].thrust
        P0 = ship._forces.out.rotor[2].power
        U = _loads_at(ship, op, {CTRL_ROTOR_SPEED + 2: 0.1 * rp.omega})
        assert U.rotor[2].thrust == pytest.approx(1.1 ** 2 * T0, rel=1e-9)
        assert U.rotor[2].power == pytest.approx(1.1 ** 3 * P0, rel=1e-9)
    finally:
        ship.close()


def test_fin_commands_thin_airfoil_closed_form(trimmed):
    """Closed form: a small elevator command d changes each panel's normal force (attached
    flow) by -q S a eta_delta tau K_i d cos^2(alpha_p) (thin-airfoil flap theory on the panel's
    own slope); elevator gives a nose-down pitching moment, rudder a nose-left yaw moment."""
    ship, op = trimmed
    t = ship.vehicle.components["tail"]
    U0 = _loads_at(ship, op)
    F0 = np.array(U0.force_b[1:3])
    V = np.array(U0.v_rel_b[1:3])
    d = 1e-4
    U = _loads_at(ship, op, {CTRL_FIN: d})
    F1 = np.array(U.force_b[1:3])
    for i in range(2):
        n = t.normal_b[i]
        u, wn = V[i, 0], V[i] @ n
        q = 0.5 * ship.vehicle.rho * (u * u + wn * wn)
        cos2 = u * u / (u * u + wn * wn)
        dfn = (F1[i] - F0[i]) @ n
        expect = -q * t.panel_area * t.lift_slope * t.flap_correction * t.flap_effectiveness * \
            t.fin_mixer[i, 0] * d * cos2
        assert dfn == pytest.approx(expect, rel=2e-3)
    r = ship.points_b[1:3]
    M = sum(np.cross(r[i], F1[i] - F0[i]) for i in range(2))
    assert M[1] < 0.0                                   # nose down
    U = _loads_at(ship, op, {CTRL_FIN + 1: d})
    Mr = sum(np.cross(r[i], np.array(U.force_b[1 + i]) - F0[i]) for i in range(2))
    assert Mr[2] < 0.0                                  # nose left
    assert t.flap_effectiveness == pytest.approx(1 - (math.acos(2 * 0.3 - 1) - math.sin(math.acos(2 * 0.3 - 1))) / math.pi)


def test_linearize_B_has_the_27_control_points(trimmed):
    """B (paper states x ctrl channels) names a column for each of the 27 control points;
    the elevator drives q-dot nose down, a rotor's speed drives w-dot up (more thrust),
    a propeller's speed drives u-dot forward."""
    ship, op = trimmed
    lin = linearize(op, ship, states="flight", inputs="control_points")
    assert tuple(lin.inputs) == tuple(f"ctl_{c}" for c in ALL_CONTROL_NAMES)
    B = np.asarray(lin.B)
    st = list(lin.states)
    assert B.shape == (len(st), 27)
    j = list(lin.inputs).index
    assert B[st.index("q"), j("ctl_fin_elevator")] < 0.0
    assert B[st.index("w"), j("ctl_lpu1_rotor_speed")] < 0.0
    assert B[st.index("u"), j("ctl_lpu1_propeller_speed")] > 0.0


def test_mixer_subsets_and_fins_in_the_mixer():
    """The mixer takes a subset of the controls ([mixer] controls: the rows of the others are
    0, they keep their direct input) and mixes the fins and rotor speeds in by their gains:
    in the step the applied fin commands are the direct inputs plus the gains times the
    commands (elevator = -gain pitch: nose up as the pitch command), and the default mixer
    (the example's 16 controls) drives none of them."""
    from hla_mj.core.validation import ParameterError
    from hla_mj.forces.mixer import CONTROL_NAMES, COMMANDS
    from hla_mj.vehicle.definition import load_vehicle
    v = load_vehicle()
    assert np.all(v.mixer.extra_matrix == 0.0) and np.all(v.mixer.active == 1.0)
    keep = [n for n in CONTROL_NAMES if not n.endswith("lateral_cyclic")]
    vs = v.with_overrides({"mixer": {"controls": keep, "fin_pitch_gain": 2.0, "fin_yaw_gain": 1.5,
                                     "rotor_speed_heave_gain_rpm_per_deg": 1.0}})
    m = vs.mixer
    for i, n in enumerate(CONTROL_NAMES):
        assert np.array_equal(m.matrix[i], v.mixer.matrix[i] if n in keep else np.zeros(6))
    assert m.extra_matrix[0, COMMANDS.index("pitch")] == -2.0
    assert m.extra_matrix[1, COMMANDS.index("yaw")] == -1.5
    assert np.allclose(m.extra_matrix[3:7, COMMANDS.index("heave")], units.RPM / units.DEG)
    with pytest.raises(ParameterError, match="mixer.controls"):
        _ = v.with_overrides({"mixer": {"controls": ["lpu9_rotor_collective"]}}).mixer
    ship = Airship(vs, "unloaded")
    try:
        ship.data.ctrl[:] = 0.0
        ship.data.ctrl[COMMANDS.index("pitch")] = 0.01
        ship.data.ctrl[COMMANDS.index("heave")] = 0.02
        ship.data.ctrl[CTRL_FIN + 2] = 0.003            # a direct aileron input
        mujoco.mj_forward(ship.model, ship.data)
        e = np.array(ship._forces.out.extra_controls)
        assert e[0] == pytest.approx(-0.02) and e[2] == pytest.approx(0.003)
        assert np.allclose(e[3:7], 0.02 * units.RPM / units.DEG) and np.all(e[7:] == 0.0)
    finally:
        ship.close()


def test_speed_and_fin_channels_in_an_experiment_file():
    """An experiment file drives the new channels: a rotor-speed step's amplitude in rpm
    (amplitude_rpm, converted once at load), a fin step in deg; the recorder's ctrl group
    shows them in rpm and deg (regression of the units: each recorded value equals the input)."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    t = {"experiment": {"name": "speed_step", "duration_s": 0.5},
         "vehicle": {"config": "unloaded"}, "trim": {"speed_ft_s": 44.0},
         "inputs": [{"type": "step", "channel": "lpu1_rotor_speed", "start_s": 0.1, "amplitude_rpm": 5.0},
                    {"type": "step", "channel": "fin_elevator", "start_s": 0.1, "amplitude_deg": 2.0}],
         "record": {"rate_hz": 20.0, "channels": ["inputs"]}}
    exp = experiment_from_dict(t)
    assert exp.inputs[0].amplitude == pytest.approx(5.0 * units.RPM)
    assert exp.inputs[1].amplitude == pytest.approx(2.0 * units.DEG)
    rec = run_experiment(t, progress=False).recording
    assert rec["ctl_lpu1_rotor_speed_rpm"][-1] == pytest.approx(5.0)
    assert rec["ctl_fin_elevator_deg"][-1] == pytest.approx(2.0)
    assert rec["ctl_lpu1_rotor_speed_rpm"][0] == 0.0
