"""The power and the work of each component (hla_mj.simulation.work; issue 25's "energy
and work by component").

* closed form: the components' powers and the static lifts' add up to MuJoCo's own
  generalized-force power ``qfrc_passive . qvel`` (every force the step applies);
* independent solution: in flight (no mast, no ground) the mechanical energy the step's
  energy evaluation gives (kinetic with the apparent mass, the weights' and static lifts'
  potentials; the sling's elastic energy left out, the sling's work carries it) changes by
  the work's sum, to the integrator's error, with the aerodynamics, rotors, apparent mass
  and a steady wind on; the apparent mass's ideal part does no work (still air, all else
  off: the energy is conserved and every work is zero);
* the same work from MuJoCo's batched stepping as from single steps (bit for bit), the work
  untouched by a linearization, and the recorded channels of a run (compiled loop) closing
  the same balance row by row.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hla_mj.atmosphere.wind import WindField
from hla_mj.simulation.airship import Airship
from hla_mj.simulation.kernel_layout import W_PAYLOAD, W_SLING


@pytest.fixture(scope="module")
def slung():
    s = Airship(config="slung")
    yield s
    s.close()


def _disturb(ship):
    d, a = ship.data, ship.hull_dof
    d.qvel[a:a + 6] += [3.0, -0.5, 0.3, 0.01, -0.02, 0.015]
    if ship.payload_free:
        d.qvel[ship.payload_dof:ship.payload_dof + 3] += [0.2, 0.1, -0.3]
    mujoco.mj_forward(ship.model, d)


def _energy(ship):
    """Kinetic + potential energy less the sling's elastic energy (J), from the step's own
    energy evaluation (checked against Airship.mechanical_energy in test_hull_stations)."""
    ship.hull_station_loads()
    E = ship._forces.out.energy
    return float(E[8] - E[7])


def test_powers_add_up_to_the_generalized_force_power(slung):
    """Closed form: sum of the component powers + the static lifts' power (B w_z of hull and
    container) = qfrc_passive . qvel, MuJoCo's power of everything the step applied."""
    s = slung
    s.reset()
    _disturb(s)
    d, out = s.data, s._forces.out
    P = np.array(out.load_power)
    lift = s._buoy * d.qvel[s.hull_dof + 2] + s._payload_buoy * d.qvel[s.payload_dof + 2]
    ref = float(d.qfrc_passive @ d.qvel)
    assert abs(ref) > 1e3
    assert P.sum() + lift == pytest.approx(ref, rel=1e-12)
    assert P[W_SLING] != 0.0 and P[W_PAYLOAD] != 0.0 and P[0] != 0.0


@pytest.mark.parametrize("config", ["unloaded", "slung"])
def test_energy_changes_by_the_work(config):
    """Independent solution: 10 s of flight from a disturbed state with surge and heave
    commands in a steady 5.9 m/s wind (aerodynamics, rotors, propellers, apparent mass, the
    sling): the energy's change equals the work's sum to 1e-6 of the work done (measured
    2e-12 unloaded, 3e-8 slung, the sling's taut/slack kinks in the RK4 steps), the
    components' works are each finite and most are not zero."""
    s = Airship(config=config)
    try:
        s.set_wind(WindField((5.0, 3.0, 0.5), []))
        _disturb(s)
        E0 = _energy(s)
        s.reset_work()
        s.data.ctrl[0], s.data.ctrl[2] = 0.1, 0.05
        s.step(400)
        W = np.array(s._forces.out.work)
        dE = _energy(s) - E0
        assert np.all(np.isfinite(W)) and np.count_nonzero(W) >= 11
        assert abs(dE - W.sum()) <= 1e-6 * np.abs(W).sum()
    finally:
        s.close()


def test_apparent_mass_does_no_work():
    """Closed form: with only the apparent mass (and the static lift balancing nothing: no
    aerodynamics, rotors or wind), the hull's energy 0.5 nu^T (M + A) nu + potentials is
    conserved and the hull's work is zero (Kirchhoff's terms are workless; the frame term's
    power is the apparent mass's kinetic energy's, left out of the work)."""
    s = Airship(config="unloaded")
    try:
        for k in ("aero", "rotors"):
            s.enable[k] = False
        s._forces.set_enable()
        _disturb(s)
        E0 = _energy(s)
        s.reset_work()
        s.step(400)
        out = s._forces.out
        assert abs(_energy(s) - E0) < 1e-9 * abs(E0)
        assert abs(out.work[0]) < 1e-9 * abs(E0)
        assert abs(out.load_power[0]) > 10.0 and abs(out.apparent_mass_power[0]) > 10.0
    finally:
        s.close()


def test_batched_steps_and_linearization_leave_the_same_work(slung):
    """Regression: MuJoCo's batched stepping (Airship.step(n)) integrates the same work as n
    single steps, bit for bit; a linearization in between (finite-difference steps from
    perturbed states) leaves it as it was."""
    from hla_mj.analysis.linearize import continuous_jacobians
    s = slung
    s.reset()
    _disturb(s)
    st = s.get_state()
    s.reset_work()
    s.step(80)
    W = np.array(s._forces.out.work)
    s.set_state(st)
    s.reset_work()
    for _ in range(40):
        s.step()
    continuous_jacobians(s.model, s.data)
    for _ in range(40):
        s.step()
    assert np.array_equal(np.array(s._forces.out.work), W)


def test_recorded_work_closes_the_energy_balance():
    """Independent solution through the recorder: a slung run on the compiled loop (trim at
    44 ft/s, a pitch doublet and a tail gust, the "energy" group at 20 Hz): every work
    channel starts at zero, and at every row the recorded energy's change (mechanical less the
    sling's elastic energy) equals work_total_ft_lb to 1e-6 of the work done."""
    from hla_mj.experiments.runner import run_experiment
    t = {"experiment": {"name": "work", "duration_s": 6.0}, "vehicle": {"config": "slung"},
         "trim": {"speed_ft_s": 44.0},
         "inputs": [{"type": "doublet", "channel": "pitch", "start_s": 0.3, "width_s": 1.0,
                     "amplitude_deg": 3.0}],
         "record": {"rate_hz": 20.0, "channels": ["energy"]}}
    res = run_experiment(t)
    assert res.summary["run_loop"] == "compiled"
    r = res.recording
    col = {n: r.values[:, i] for i, n in enumerate(r.names)}
    works = [n for n in r.names if n.startswith("work_") and n != "work_total_ft_lb"]
    assert {"work_hull_ft_lb", "work_payload_ft_lb", "work_sling_ft_lb", "work_rotor1_ft_lb"} <= set(works)
    assert all(col[n][0] == 0.0 for n in works + ["work_total_ft_lb"])
    E = col["energy_mechanical_ft_lb"] - col["energy_sling_elastic_ft_lb"]
    scale = sum(np.abs(col[n]) for n in works)
    assert scale[-1] > 1e4
    assert np.all(np.abs((E - E[0]) - col["work_total_ft_lb"]) <= 1e-6 * scale + 1e-9)
    total = sum(col[n] for n in works)
    np.testing.assert_allclose(total, col["work_total_ft_lb"], rtol=1e-12, atol=1e-9)


def test_one_stage_integrator_adds_h_times_the_step_start_power():
    """Closed form of the quadrature with a one-stage integrator ([simulation] integrator =
    "Euler"): after n steps and one more evaluation, the work is sum_k h P(x_k), the power of
    the evaluation at each step's start (MuJoCo's Euler takes the rates there), summed here
    from the load powers the evaluations wrote."""
    from hla_mj.vehicle import load_vehicle
    s = Airship(load_vehicle().with_overrides({"simulation": {"integrator": "Euler"}}), config="unloaded")
    try:
        m, d, out = s.model, s.data, s._forces.out
        assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
        _disturb(s)
        s.reset_work()
        h = m.opt.timestep
        ref = np.zeros_like(np.array(out.work))
        for _ in range(50):
            mujoco.mj_forward(m, d)             # the state the step starts from, as it evaluates it
            ref += h * (np.array(out.load_power) - np.r_[out.apparent_mass_power[0], np.zeros(len(ref) - 1)])
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)                 # the evaluation one step later adds the last step
        np.testing.assert_allclose(np.array(out.work), ref, rtol=1e-12, atol=1e-9)
        assert abs(ref[0]) > 1.0
    finally:
        s.close()
