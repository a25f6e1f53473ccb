"""Trim with every control point (issue 27): fins and rotor / propeller speeds in trim.

Checks: the fins and speeds held at their neutral values give today's trim bit for bit
(regression: the 16-control mixer's trim); a trim with the fins free is an equilibrium that
MuJoCo confirms (closed form: zero accelerations, and a free flight that does not drift);
the allocation is the minimum of its stated cost (independent solution: re-trims with the
elevator held either side of the optimum cost more); a held schedule (a fin deflection, a
rotor speed) is applied and trimmed about; bad names and limits fail with clear errors.
"""
import numpy as np
import pytest

from hla_mj.analysis.trim import TrimError, control_travel, trim
from hla_mj.core import units
from hla_mj.core.validation import ParameterError
from hla_mj.forces.mixer import FIN_CONTROL_NAMES, SPEED_CONTROL_NAMES
from hla_mj.simulation.airship import Airship

NEW = FIN_CONTROL_NAMES + SPEED_CONTROL_NAMES
V110 = 110.0 * units.FT


@pytest.fixture(scope="module")
def ship():
    s = Airship(config="unloaded")
    yield s
    s.close()


def _cost(ship, op):
    """The allocation's cost (hla_mj.analysis.trim module notes), from the point alone:
    the moment commands' deflections and the fins over their travel, squared."""
    s = control_travel(ship)
    A = np.vstack([ship.mixer.matrix, ship.mixer.extra_matrix])
    d = A[:, 3:6] @ op.commands[3:6]
    d[16:19] += op.control_points[16:19] - (ship.mixer.extra_matrix @ op.commands)[:3]
    return float(np.sum((d / s) ** 2))


@pytest.mark.parametrize("speed_ft_s", [0.0, 110.0])
def test_neutral_fins_and_speeds_leave_the_trim_unchanged(ship, speed_ft_s):
    """Regression: the 11 new control points held at their neutral values (fins 0, rated
    speeds) give the 16-control mixer's trim bit for bit; freed but made ~infinitely costly
    (travel 1e-9) they stay at neutral and the trim is the same to 1e-9 rad."""
    V = speed_ft_s * units.FT
    base = trim(ship, speed=V)
    held = trim(ship, speed=V, held_controls={n: 0.0 for n in NEW})
    assert np.array_equal(held.ctrl, base.ctrl) and np.array_equal(held.qpos, base.qpos)
    assert np.array_equal(held.control_points, base.control_points)
    assert np.all(base.control_points[16:] == 0.0)
    stiff = trim(ship, speed=V, free_controls=NEW, travel={n: 1e-9 for n in NEW})
    assert stiff.max_residual < 1e-7
    assert np.max(np.abs(stiff.commands - base.commands)) < 1e-9
    assert np.max(np.abs(stiff.control_points[16:])) < 1e-9


def test_trim_with_fins_is_an_equilibrium(ship):
    """Closed form (equilibrium): at 110 ft/s the trim with the fins free puts the elevator
    to work (it takes part of the steady pitching moment from the rotors' differential
    collective); MuJoCo's accelerations there are at the residual level and 1 s of free
    flight leaves speed and attitude where they were."""
    base = trim(ship, speed=V110)
    op = trim(ship, speed=V110, free_controls=FIN_CONTROL_NAMES)
    assert op.converged and op.max_residual < 1e-7
    assert op.extras["allocation"] == "minimum-norm allocation converged"
    de = op.control_points[16]
    assert abs(de) > 0.1 * units.DEG
    # the elevator shares the pitch command's job: the differential collective shrinks
    assert abs(op.commands[4]) < abs(base.commands[4])
    assert np.sign(de) == -np.sign(base.commands[4])      # + elevator is nose down
    assert abs(op.control_points[17]) < 1e-12 and abs(op.control_points[18]) < 1e-12   # symmetric flight
    op.apply(ship)
    assert np.max(np.abs(ship.data.qacc)) < 1e-6
    fs0 = ship.flight_state()
    ship.step(100)
    fs1 = ship.flight_state()
    for k in ("u_ft_s", "w_ft_s", "theta_deg", "phi_deg", "psi_deg"):
        assert abs(fs1[k] - fs0[k]) < 1e-3, k


def test_allocation_is_the_cost_minimum(ship):
    """Independent solution: trims with the elevator held 0.3 deg either side of the
    allocation's value (the six commands solving the rest) each cost more than the
    allocation's own trim, and the cost's one-dimensional minimum through them (a parabola)
    lies at the allocation's elevator to 2 % of the offset."""
    op = trim(ship, speed=V110, free_controls=["fin_elevator"])
    de = op.control_points[16]
    h = 0.3 * units.DEG
    costs = []
    for x in (de - h, de, de + h):
        p = trim(ship, speed=V110, held_controls={"fin_elevator": x})
        costs.append(_cost(ship, p))
    c_m, c_0, c_p = costs
    assert c_m > c_0 and c_p > c_0
    assert _cost(ship, op) == pytest.approx(c_0, rel=1e-6)
    vertex = 0.5 * h * (c_m - c_p) / (c_m - 2 * c_0 + c_p)
    assert abs(vertex) < 0.02 * h


def test_held_schedule_and_free_speeds():
    """A held schedule is applied and trimmed about: the elevator at +5 deg (nose down) makes
    the pitch command more nose-up than without; every rotor at +2 % of rated speed lowers
    the heave command (more thrust per degree of collective, T ~ Omega^2); with the rotor
    speeds free (slung hover) the trim converges with each speed within its band."""
    s = Airship(config="slung")
    try:
        base = trim(s, speed=44.0 * units.FT)
        fin = trim(s, speed=44.0 * units.FT, held_controls={"fin_elevator": 5.0 * units.DEG})
        assert fin.control_points[16] == pytest.approx(5.0 * units.DEG)
        assert fin.commands[4] > base.commands[4]
        rated = s.vehicle.components["rotor"].omega
        fast = trim(s, speed=44.0 * units.FT,
                    held_controls={f"lpu{i}_rotor_speed": 0.02 * rated for i in range(1, 5)})
        assert fast.commands[2] < base.commands[2]
        assert np.allclose(fast.control_points[19:23], 0.02 * rated)
        hover = trim(s, speed=0.0, free_controls=SPEED_CONTROL_NAMES[:4])
        assert hover.max_residual < 1e-7
        assert np.all(hover.control_point_margin[19:23] > 0.0)
    finally:
        s.close()


def test_bad_control_names_and_fin_limit(ship):
    """Bad input: an unknown control point names the field and the accepted names; a fin held
    beyond its surfaces' limit, a rotor speed beyond [drive_train]'s range (130 % of rated,
    the range's top 115 %), are reported as the saturating control."""
    with pytest.raises(ParameterError, match=r"trim.free_controls: 'fin_canard'.*accepted"):
        trim(ship, speed=V110, free_controls=["fin_canard"])
    with pytest.raises(ParameterError, match="trim.held_controls.fin_rudder"):
        trim(ship, speed=V110, held_controls={"fin_rudder": float("nan")})
    with pytest.raises(ParameterError, match="trim.travel.fin_rudder"):
        trim(ship, speed=V110, free_controls=["fin_rudder"], travel={"fin_rudder": 0.0})
    with pytest.raises(TrimError, match="fin_elevator") as e:
        trim(ship, speed=V110, held_controls={"fin_elevator": 30.0 * units.DEG})
    assert e.value.control == "fin_elevator" and e.value.excess_deg == pytest.approx(5.0)
    rated = ship.vehicle.components["rotor"].omega
    with pytest.raises(TrimError, match="lpu2_rotor_speed.*drive_train") as e:
        trim(ship, speed=V110, held_controls={"lpu2_rotor_speed": 0.3 * rated})
    assert e.value.control == "lpu2_rotor_speed"


def test_cli_free_and_held_controls(capsys):
    """The command line: `hla-mj trim --free-controls ... --hold NAME_UNIT=VALUE` gives the
    Python API's point (regression: the same elevator, the held values in the file's units)
    and a bad --hold names the option and the accepted form."""
    import json

    from hla_mj.cli import main
    assert main(["trim", "--speed", "110", "--free-controls", "fin_elevator", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    s = Airship(config="unloaded")
    try:
        op = trim(s, speed=V110, free_controls=["fin_elevator"])
    finally:
        s.close()
    assert d["fins_deg"]["fin_elevator"] == pytest.approx(op.control_points[16] / units.DEG, rel=1e-9)
    assert main(["trim", "--speed", "44", "--hold", "fin_rudder_deg=1.5", "--hold",
                 "lpu3_propeller_speed_rpm=20", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["fins_deg"]["fin_rudder"] == pytest.approx(1.5)
    assert d["speeds_above_rated_rpm"]["lpu3_propeller_speed"] == pytest.approx(20.0)
    assert main(["trim", "--speed", "44", "--hold", "fin_rudder_rpm=1"]) != 0
    assert "--hold 'fin_rudder_rpm=1'" in capsys.readouterr().err


def test_experiment_file_trims_with_fins(tmp_path):
    """An experiment file's [trim] takes free_controls and held (units in the names, converted
    once): the run starts from the trim with the elevator free and the rudder held (the
    recorded fin channels at their trim values, regression against the Python API's trim);
    a wrong unit names the field."""
    from hla_mj.experiments.experiment import load_experiment
    from hla_mj.experiments.runner import run_experiment
    f = tmp_path / "fins.toml"
    f.write_text('[experiment]\nname = "fins"\nduration_s = 1.0\n[vehicle]\nconfig = "unloaded"\n'
                 '[trim]\nspeed_ft_s = 110.0\nfree_controls = ["fin_elevator"]\n'
                 'held = { fin_rudder_deg = 0.5 }\n[record]\nchannels = ["basic", "inputs"]\n')
    rec = run_experiment(load_experiment(f), progress=False).recording
    s = Airship(config="unloaded")
    try:
        op = trim(s, speed=V110, free_controls=["fin_elevator"], held_controls={"fin_rudder": 0.5 * units.DEG})
    finally:
        s.close()
    assert rec["ctl_fin_elevator_deg"][0] == pytest.approx(op.ctrl[28] / units.DEG, rel=1e-9)
    assert rec["ctl_fin_rudder_deg"][0] == pytest.approx(0.5)
    f.write_text(f.read_text().replace("fin_rudder_deg", "fin_rudder_rpm"))
    with pytest.raises(ParameterError, match="trim.held.fin_rudder_rpm"):
        load_experiment(f)


def test_free_speeds_with_the_drive_train():
    """Closed form (equilibrium) with [drive_train] enabled: the speed control points are the
    governors' set points; a slung hover trim with the rotor speeds free converges, each
    shaft's state settles at its set point (the governed steady state), and MuJoCo's
    accelerations and the drive trains' rates there are at the residual level."""
    from hla_mj.vehicle.definition import load_vehicle
    s = Airship(load_vehicle().with_overrides({"drive_train": {"enabled": True}}), "slung")
    try:
        op = trim(s, speed=0.0, free_controls=SPEED_CONTROL_NAMES[:4])
        assert op.max_residual < 1e-7 and op.act is not None
        assert np.allclose(op.act[:4], op.control_points[19:23], atol=1e-9)
        op.apply(s)
        assert np.max(np.abs(s.data.qacc)) < 1e-6
        assert np.max(np.abs(np.array(s._forces.out.act_dot)[:8])) < 1e-6
    finally:
        s.close()
