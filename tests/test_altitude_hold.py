"""The flight control system's altitude hold (``altitude_hold``; hla_mj.control.fcs):
the update's two paths against their closed form, the linear controller against the
interconnected closed loop, the controller file's keys, and the acceleration experiment's
altitude excursion with the hold on."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.analysis.closed_loop import closed_loop_matrix, closed_loop_system
from hla_mj.analysis.trim import trim
from hla_mj.control.controller_file import load_controller
from hla_mj.control.fcs import FlightControlSystem
from hla_mj.core.validation import ParameterError

FT, DEG = units.FT, units.DEG
ROOT = Path(__file__).resolve().parents[1]


def test_default_off_and_channel_only_when_on():
    """Regression: the example controller file leaves the altitude hold off (every result
    flown before flies the same) and carries designed altitude gains (heave at hover,
    pitch in cruise); the recorder's ``fcs_altitude_pitch_offset_deg`` exists only when on."""
    p = load_controller()
    assert not p.altitude_hold
    assert p.kh[0, 2] > 0.0 and p.kh[0, 4] == 0.0                 # hover: heave only
    assert p.kh[-3, 4] > 0.0                                      # 100 ft/s: the pitch path
    assert np.all(p.kh[:, [0, 1, 3, 5]] == 0.0)
    ship = Airship(config="unloaded")
    try:
        names = [n for n, _, _ in FlightControlSystem(ship=ship).channel_slots()]
        assert "fcs_altitude_pitch_offset_deg" not in names
        names = [n for n, _, _ in FlightControlSystem(ship=ship, altitude_hold=True).channel_slots()]
        assert "fcs_altitude_pitch_offset_deg" in names
    finally:
        ship.close()


def test_update_paths_closed_form():
    """Closed form of one update at 100 ft/s (unloaded) with the hull 3 ft under its
    altitude reference: the heave loop's velocity command is the climb rate
    ``-clip(Kh_heave e_h)`` (m/s down), the pitch error the attitude offset
    ``clip(Kh_pitch e_h)``, at the schedule's gains; with the hold off both are zero."""
    ship = Airship(config="unloaded")
    try:
        op = trim(ship, speed=100.0 * FT)
        for on in (False, True):
            op.apply(ship)
            fcs = FlightControlSystem(ship=ship, altitude_hold=on)
            fcs.reset(op)
            fcs.set_reference(relative=True, h=3.0 * FT)
            fcs.step(ship)
            I = fcs.internals
            s = fcs.gains(float(I["airspeed"][0]))
            e_h = 3.0 * FT
            if on:
                vc = -min(s["kh"][2] * e_h, s["vlim"][2])
                th = min(s["kh"][4] * e_h, s["vlim"][4])
                assert I["velocity_command"][2] == pytest.approx(fcs.reference[2] + vc, abs=1e-12)
                assert I["altitude_pitch_offset"][0] == pytest.approx(th, rel=1e-12)
                assert I["error"][4] == pytest.approx(th, abs=1e-9)       # theta at trim
                assert th > 0.0
            else:
                assert I["velocity_command"][2] == pytest.approx(fcs.reference[2], abs=1e-12)
                assert I["error"][4] == pytest.approx(0.0, abs=1e-9)
    finally:
        ship.close()


@pytest.mark.parametrize("config,speed", [("slung", 0.0), ("loaded", 100.0)])
def test_linear_controller_interconnect_and_stable(config, speed):
    """Model consistency: with the altitude hold the control.interconnect closed loop keeps
    the altitude state (x, y dropped) and has the roots of the direct algebra; with the
    example's designed gains it is stable, and its altitude mode is no longer the neutral
    root of the hold-off loop (design_altitude.py: every root Re <= -0.005 1/s)."""
    ship = Airship(config=config)
    try:
        op = trim(ship, speed=speed * FT)
        fcs = FlightControlSystem(ship=ship, altitude_hold=True)
        cl = closed_loop_system(op, ship, fcs)
        assert "h" in cl.plant.select(False, True)[3] and "x" not in cl.plant.select(False, True)[3]
        assert cl.sys.nstates == len(cl.plant.select(False, True)[3]) + 6
        A, _ = closed_loop_matrix(cl.plant, fcs.gains(cl.plant.airspeed), fcs._en, altitude_hold=True)
        assert np.allclose(np.sort_complex(cl.poles), np.sort_complex(np.linalg.eigvals(A)), atol=1e-9)
        assert np.max(cl.poles.real) <= -0.005
    finally:
        ship.close()


def test_controller_file_keys():
    """Bad input: the altitude gain is accepted on the heave and pitch loops only, and a roll
    or yaw altitude key is refused naming the field; ``[controller] altitude_hold`` is read."""
    import tomllib
    from hla_mj.control.controller_file import controller_from_dict, default_controller_path
    raw = tomllib.loads(default_controller_path().read_text())
    raw["controller"]["altitude_hold"] = True
    assert controller_from_dict(raw).altitude_hold
    raw["loops"]["roll"]["altitude_gain_deg_per_ft"] = 0.01
    with pytest.raises(ParameterError, match="loops.roll.altitude_gain_deg_per_ft"):
        controller_from_dict(raw)


def test_acceleration_experiment_holds_altitude(tmp_path):
    """The example experiment (slung, hover -> 100 ft/s -> hover under the scheduled FCS
    with altitude_hold = true) keeps the hull within 5 ft of its altitude (the hold off:
    58 ft, issue 28's first round) and within 1 deg of its pitch attitude, and completes."""
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "slung_accelerate.py"),
                          str(ROOT / "examples" / "experiments" / "slung_accelerate.toml"),
                          "--out", str(tmp_path / "acc")], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads((tmp_path / "acc" / "excursions.json").read_text())
    assert r["completed"] and r["max_airspeed_ft_s"] > 99.0
    assert r["altitude_excursion_ft"] <= 5.0
    assert r["attitude_excursion_deg"]["theta"] <= 1.0
    assert math.isfinite(r["payload_swing"]["angle_deg"])


def test_cli_altitude_hold_flags(capsys):
    """The command line: ``hla-mj modes --closed-loop --altitude-hold`` and ``margins
    --altitude-hold`` close the hold (the closed loop gains the altitude state h), and
    ``--altitude-hold`` without ``--closed-loop`` is refused, not ignored (exit 2)."""
    from hla_mj.cli import main
    assert main(["modes", "--closed-loop", "--altitude-hold", "--config", "unloaded", "--speed", "44",
                 "--json"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert main(["modes", "--closed-loop", "--config", "unloaded", "--speed", "44", "--json"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert on["stable"] and "h" in on["states"] and "h" not in off["states"]
    assert len(on["states"]) == len(off["states"]) + 1
    assert main(["modes", "--altitude-hold", "--config", "unloaded"]) == 2
    assert "--altitude-hold" in capsys.readouterr().err
    assert main(["margins", "--config", "unloaded", "--speed", "44", "--altitude-hold", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["closed_loop_stable"]
