"""Rotor flapping as states ([rotor] flapping = "first-order"; hla_mj.forces.rotor
tpp_state_loads, issue 27): each rotor's TPP tilt lags its quasi-static tilt with Chen's
time constant 16 / (gamma Omega), as MuJoCo activations whose rates the step computes."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hla_mj import Airship
from hla_mj.analysis.linearize import linearize
from hla_mj.analysis.trim import TrimCondition, trim
from hla_mj.core import units
from hla_mj.forces.rotor import RHO_SEA_LEVEL, TPP_STATE_NAMES, rotor_forces
from hla_mj.vehicle.definition import load_vehicle


@pytest.fixture(scope="module")
def vehicle_fo():
    return load_vehicle().with_overrides({"rotor": {"flapping": "first-order"}})


def _forward(ship):
    mujoco.mj_forward(ship.model, ship.data)
    return ship._forces.out


def _tau(ship):
    r = ship.vehicle.components["rotor"]
    return 16.0 / (r.lock_number * ship.vehicle.rho / RHO_SEA_LEVEL * r.omega)


def test_default_is_quasi_static_and_a_settled_state_gives_its_loads(vehicle_fo):
    """Independent solution: quasi-static by default (no activations); with the flapping
    states at their quasi-static tilts (settled, 44 ft/s, a roll rate and cyclic on) every
    rotor's loads equal the quasi-static model's own (rotor_forces, the Python API) to 1e-12
    of the thrust, and the states' rates are zero."""
    assert Airship(load_vehicle(), config="unloaded").model.na == 0
    s = Airship(vehicle_fo, config="unloaded")
    assert s.model.na == 8 and s.flapping_states
    for i in range(4):
        s.data.ctrl[6 + 4 * i] = math.radians(6.0)
        s.data.ctrl[6 + 4 * i + 2] = math.radians(1.5 * (i + 1))
    s.set_flight_state(u=13.4, v=0.5, p=0.02, q=-0.01)
    out = _forward(s)
    assert np.max(np.abs(out.act_dot[:8])) < 1e-12
    L = s.loads
    ref = rotor_forces(s.vehicle.components["rotor"], L.v_rel_b[3:7], np.array([0.02, -0.01, 0.0]),
                       L.controls[0::4], L.controls[1::4], L.controls[2::4], s.vehicle.lpu.rotor_direction,
                       s.vehicle.rho, np.full(4, np.inf))
    T = np.asarray(ref.thrust)
    np.testing.assert_allclose(out.rotor["force_b"], ref.force_b, atol=1e-12 * T.max())
    np.testing.assert_allclose(out.rotor["moment_b"], ref.moment_b, atol=1e-12 * T.max())
    np.testing.assert_allclose(out.rotor["power"], ref.power, rtol=1e-12)
    s.close()


def test_tilt_settles_to_the_quasi_static_flapping_with_chens_time_constant(vehicle_fo):
    """Closed form: hull held in still air (payload-only), a 2 deg longitudinal cyclic step on
    rotor 1 moves its quasi-static tilt at once; the state follows
    ``x(t) = x_qs + (x_0 - x_qs) exp(-t / tau)``, ``tau = 16 / (gamma Omega)`` (0.105 s here),
    to 1e-4 of the step (RK4 at 0.025 s), the other rotors unmoved; the hub moment follows
    the state ``K_h tilt``."""
    s = Airship(vehicle_fo, config="payload-only")
    for i in range(4):
        s.data.ctrl[6 + 4 * i] = math.radians(8.0)
    s.settle_rotor_states()
    x0 = s.data.act[:8].copy()
    s.data.ctrl[6 + 2] += math.radians(2.0)
    out = _forward(s)
    qs = out.tpp_quasi_static.copy()
    assert abs(qs[0] - x0[0]) > math.radians(1.5)               # the quasi-static tilt moved
    np.testing.assert_allclose(qs[2:], x0[2:], atol=1e-15)
    tau = _tau(s)
    assert tau == pytest.approx(0.105, abs=0.005)
    dt = s.model.opt.timestep
    worst = 0.0
    for k in range(1, 25):
        s.step(1)
        t = k * dt
        expect = qs + (x0 - qs) * math.exp(-t / tau)
        worst = max(worst, float(np.max(np.abs(s.data.act[:8] - expect))))
    assert worst < 1e-4 * abs(qs[0] - x0[0])
    out = _forward(s)
    kh = s.vehicle.components["rotor"].hub_stiffness
    assert out.rotor["moment_b"][0][1] == pytest.approx(-kh * s.data.act[0], rel=1e-12)
    s.close()


def test_neutral_flapping_states_leave_the_trim_unchanged(vehicle_fo):
    """Closed form of the equilibrium: the trim at 44 ft/s (unloaded) with the flapping states
    is the quasi-static trim (commands to 1e-10 rad): the states sit at the quasi-static tilt
    (their rates zero), so every load is the quasi-static one."""
    cond = TrimCondition(speed=44.0 * units.FT)
    ops = []
    for v in (load_vehicle(), vehicle_fo):
        s = Airship(v, config="unloaded")
        ops.append((s, trim(s, cond)))
    (s0, p0), (s1, p1) = ops
    np.testing.assert_allclose(p1.commands, p0.commands, rtol=0, atol=1e-10)
    np.testing.assert_allclose(p1.power, p0.power, rtol=1e-10)
    p1.apply(s1)
    out = _forward(s1)
    assert np.max(np.abs(out.act_dot[:8])) < 1e-9
    for s, _ in ops:
        s.close()


def test_linearization_gives_the_flapping_roots(vehicle_fo):
    """Closed form: the hull held in still air (payload-only), the quasi-static tilt does not
    depend on the tilt, so A's flapping block is ``-I / tau`` (eight real roots at
    ``-gamma Omega / 16``), named by TPP_STATE_NAMES; B gives the cyclic's ``d x_qs / d
    theta / tau``."""
    import warnings
    s = Airship(vehicle_fo, config="payload-only")
    for i in range(4):
        s.data.ctrl[6 + 4 * i] = math.radians(8.0)
    s.settle_rotor_states()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # the payload hangs free: not an equilibrium
        lin = linearize(None, s, states="all", inputs="all")
    sub = lin.submodel(states=list(TPP_STATE_NAMES), inputs=["ctl_lpu1_rotor_longitudinal_cyclic"])
    tau = _tau(s)
    np.testing.assert_allclose(sub.A, -np.eye(8) / tau, atol=1e-6 / tau)
    # B: the quasi-static tilt's change per rad of cyclic (central differences of the step's
    # own quasi-static tilt) over tau
    dq = []
    for h in (1e-5, -1e-5):
        s.data.ctrl[6 + 2] += h
        dq.append(_forward(s).tpp_quasi_static[:2].copy())
        s.data.ctrl[6 + 2] -= h
    slope = (dq[0] - dq[1]) / 2e-5
    assert slope[0] > 0.9
    np.testing.assert_allclose(sub.B[:2, 0], slope / tau, rtol=1e-4, atol=1e-6 / tau)
    np.testing.assert_allclose(sub.B[2:, 0], 0.0, atol=1e-6 / tau)
    s.close()


def test_modes_name_the_rotor_roots_apart():
    """Closed forms and a regression (unloaded, 44 ft/s, both rotor-state models on): the
    modal analysis names the six vehicle modes as with the defaults (each root within 1 %: the
    rotor states move them by < 0.1 % here, scripts/flapping_roots.py) and the 16 rotor roots
    apart (group "rotor"): 8 flapping roots at ``-1 / tau`` (0.5 %) and 4 governor pairs (rotor
    and propeller shafts) at ``|s| = sqrt(K_i / J) = omega_g = 2 rad/s`` (1 %: the shaft's
    torque slope changes only their damping); the damping shares still add up."""
    from hla_mj.analysis.modes import VEHICLE_MODE_NAMES, analyze
    v = load_vehicle()
    both = v.with_overrides({"rotor": {"flapping": "first-order"}, "drive_train": {"enabled": True}})
    a0 = analyze("unloaded", 44.0, vehicle=v, shares=False)
    a1 = analyze("unloaded", 44.0, vehicle=both)
    for name in VEHICLE_MODE_NAMES:
        z0, z1 = a0.modes.get(name).eigenvalue, a1.modes.get(name).eigenvalue
        assert abs(z1 - z0) < 0.01 * abs(z0), name
    rot = [m for m in a1.modes if m.group == "rotor"]
    flap = [m.eigenvalue for m in rot if m.name.startswith("flapping")]
    gov = [m.eigenvalue for m in rot if m.name.startswith("drive train")]
    roots = {k: sum(2 if m.kind == "oscillatory" else 1 for m in rot if m.name.startswith(k))
             for k in ("flapping", "drive train")}
    assert roots == {"flapping": 8, "drive train": 16}
    s = Airship(both, config="unloaded")
    tau = _tau(s)
    s.close()
    assert all(abs(z.real * tau + 1.0) < 5e-3 and abs(z.imag) * tau < 5e-3 for z in flap)
    wg = both.components["drive_train"]
    assert sum(1 for z in gov if z.imag > 0) == 8
    assert all(abs(abs(z) - math.sqrt(wg.ki[0] / wg.inertia[0])) < 0.02 for z in gov)
    roll = a1.modes.get("roll")
    assert sum(roll.damping_share.values()) == pytest.approx(1.0, abs=1e-6)


def test_closed_loop_with_the_rotor_states():
    """Regression against the defaults (unloaded, 44 ft/s, the vehicle's flight control
    system): with both rotor-state models the closed loop is built (the rotor states reach no
    sensor) and its roots below 0.5 rad/s stay within 1 % of the defaults' (measured: 0.4 %;
    scripts/flapping_roots.py --closed-loop)."""
    from hla_mj.analysis.closed_loop import closed_loop_system
    from hla_mj.analysis.trim import trimmed
    v = load_vehicle()
    both = v.with_overrides({"rotor": {"flapping": "first-order"}, "drive_train": {"enabled": True}})
    roots = []
    for veh in (v, both):
        with trimmed("unloaded", 44.0, vehicle=veh, check_limits=False) as (ship, op):
            w = np.linalg.eigvals(np.asarray(closed_loop_system(op, ship).sys.A))
        roots.append(np.sort_complex(w[(np.abs(w) < 0.5) & (np.abs(w) > 1e-6)]))
    assert roots[0].size == roots[1].size > 6
    np.testing.assert_allclose(roots[1], roots[0], rtol=0.01)
