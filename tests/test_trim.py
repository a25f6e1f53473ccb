"""Trim: operating points that MuJoCo itself confirms, and honest failures."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hla_mj import Airship, units
from hla_mj.analysis.performance import power_curve
from hla_mj.analysis.trim import TrimError, trim


@pytest.fixture(scope="module")
def ship(vehicle):
    s = Airship(vehicle, "unloaded")
    yield s
    s.close()


@pytest.mark.parametrize("config", ["unloaded", "loaded", "slung"])
def test_trim_residual_in_mujoco(vehicle, config):
    """Closed form (equilibrium): stepping the trimmed state in MuJoCo gives accelerations
    at the residual level, and after 1 s of free flight the velocities and attitude have
    not moved beyond what that residual allows."""
    s = Airship(vehicle, config)
    try:
        op = trim(s, speed=44.0 * units.FT)
        assert op.converged and op.max_residual < 1e-7
        op.apply(s)
        assert np.max(np.abs(s.data.qacc)) < 1e-6
        fs0 = s.flight_state()
        s.step(100)
        fs1 = s.flight_state()
        for k in ("u_ft_s", "v_ft_s", "w_ft_s"):
            assert abs(fs1[k] - fs0[k]) < 1e-3, k
        for k in ("phi_deg", "theta_deg", "psi_deg"):
            assert abs(fs1[k] - fs0[k]) < 1e-3, k
    finally:
        s.close()


@pytest.mark.parametrize("speed_ft_s", [0.0, 44.0, 100.0])
@pytest.mark.parametrize("wind_from_deg", [0.0, 90.0, 180.0, 270.0])
def test_trim_grid_converges(ship, speed_ft_s, wind_from_deg):
    """Regression: trim converges over a grid of speeds and wind directions (5 ft/s wind)
    to MuJoCo's residual level, within the control limits where they allow; where they
    do not (a crosswind at 100 ft/s means 3 deg of sideslip held wings-level by lateral
    cyclic alone) the error names the saturating control, and the point it found had
    converged all the same."""
    try:
        op = trim(ship, speed=speed_ft_s * units.FT, wind_speed=5.0 * units.FT,
                  wind_from=math.radians(wind_from_deg))
    except TrimError as e:
        assert speed_ft_s == 100.0 and wind_from_deg in (90.0, 270.0)
        assert e.control.endswith("lateral_cyclic")
        assert e.point.max_residual < 1e-7
        return
    assert op.max_residual < 1e-7
    assert np.all(op.limit_margin >= 0.0)


def test_crosswind_failure_names_lateral_cyclic(ship):
    """An impossible trim (hover in a crosswind far beyond the lateral-cyclic limit) fails,
    naming the saturating control and its excess; no unconverged point is returned."""
    with pytest.raises(TrimError) as e:
        trim(ship, speed=0.0, wind_speed=45.0 * units.FT, wind_from=math.pi / 2)
    assert "lateral_cyclic" in e.value.control
    assert e.value.excess_deg > 0
    assert "lateral_cyclic" in str(e.value) and "limit" in str(e.value)


def test_operating_point_keyframe(vehicle, ship):
    """The operating point saves as a keyframe; the keyframe restores the trimmed state."""
    from hla_mj.vehicle.mjcf import build_spec, compile_spec
    op = trim(ship, speed=44.0 * units.FT)
    spec = build_spec(vehicle, "unloaded")
    op.add_keyframe(spec, "cruise_44")
    m = compile_spec(spec)
    assert m.nkey == 1
    assert np.allclose(m.key_qpos[0], op.qpos) and np.allclose(m.key_ctrl[0], op.ctrl)


def test_summary_keys_name_units(ship):
    """The JSON keys of a trim name their units, as the command line promises."""
    s = trim(ship, speed=44.0 * units.FT).summary()
    for key in ("converged", "speed_ft_s", "commands_deg", "controls_deg", "attitude_deg", "power_hp",
                "limit_margin_deg", "max_residual_accel"):
        assert key in s
    assert set(s["commands_deg"]) == {"surge", "sway", "heave", "roll", "pitch", "yaw"}
    assert len(s["controls_deg"]) == 16 and "total" in s["power_hp"]


def test_vmax_monotone_with_power_available(vehicle):
    """Closed form (monotonicity): more power available never lowers the maximum speed;
    it rises strictly while power limits it, and the control-limited speed (where trim
    leaves the control limits, refined by bisection) caps it."""
    import dataclasses
    pc = power_curve(vehicle, "unloaded", range(0, 181, 10), show_progress=False)
    vmax, by = [], []
    for frac in (0.6, 0.75, 0.9, 1.0, 1.5):
        c = dataclasses.replace(pc, power_available=frac * pc.power_available)
        vmax.append(c.max_speed)
        by.append(c.max_speed_limited_by)
    assert np.all(np.isfinite(vmax)) and np.all(np.diff(vmax) >= 0), vmax
    assert by[:3] == ["power"] * 3 and np.all(np.diff(vmax[:3]) > 0), (vmax, by)
    assert "longitudinal_cyclic" in by[-1] and vmax[-1] == pc.control_limit_speed, by
    # Hover needs power even unloaded: the buoyancy ratio is below 1.
    assert pc.power[0] > 0.1 * pc.power_available


def test_cli_trim_json_and_failure():
    """The command line: `hla-mj trim --json` prints the point; an impossible trim exits
    non-zero with a one-line reason naming the control."""
    cmd = [sys.executable, "-m", "hla_mj.cli", "trim", "--speed", "44", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["converged"] and data["speed_ft_s"] == 44.0
    bad = [sys.executable, "-m", "hla_mj.cli", "trim", "--speed", "0", "--wind-ft-s", "45",
           "--wind-from-deg", "90", "--json"]
    r = subprocess.run(bad, capture_output=True, text=True)
    assert r.returncode != 0
    assert "lateral_cyclic" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_crossfeed_sweep_rotors_propel_more_efficiently(vehicle):
    """Published statement (conclusion 2, Fig. 4 text): rotors, with their large disc areas,
    propel more efficiently than the propellers at cruise, so at 100 ft/s the power required
    falls as the longitudinal crossfeed gives the rotors more of the surge command."""
    from hla_mj.analysis.performance import crossfeed_sweep
    r = crossfeed_sweep(vehicle, "loaded", (0.0, 0.3, 0.6), (100.0,), show_progress=False)
    p = r["power_hp"][0]
    assert None not in p and p[0] > p[1] > p[2]
    assert r["best_ratio"] == [0.6]
