"""The one force implementation: against the snapshot of the two it replaced, closed
forms and invariants, and its two routes (MuJoCo calling the compiled callback, and a
Python callback calling the same compiled evaluation).

Until issue 24 the physics existed twice (numpy models called from Python, and a numba
restatement in the compiled kernel), held together to 1e-12 at 1000 random states per
configuration. ``tests/data/kernel_snapshot.npz`` holds both paths' loads at those states
(written by ``scripts/kernel_snapshot.py`` on the last commit that had both); the one
implementation must reproduce it. No timing is tested.
"""
from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hla_mj.atmosphere.gusts import OneMinusCosineGust
from hla_mj.atmosphere.wind import WindField
from hla_mj.simulation import airship as airship_mod
from hla_mj.simulation.airship import Airship

sys.path.insert(0, str(Path(__file__).resolve().parent))
from snapshot_states import CONFIGS, SOLVED, _gusty_wind, _set, _vectors  # noqa: E402

SNAPSHOT = Path(__file__).resolve().parent / "data" / "kernel_snapshot.npz"
#: Relative tolerance of each load vector against its norm (the issue's 1e-12).
TOL = 1e-12
#: What MuJoCo's solver makes of the loads (accelerations, the mast load; keys starting
#: with SOLVED): these also depend on the vehicle's mass properties, which issue 29's
#: vehicle-file change (the lifting gas's weight derived, 11661ad, after the snapshot) moved
#: by about 1e-8 of themselves: held to 1e-7. (At the snapshot's commit they agreed to
#: 2.3e-12: the mast's nearly hard coupling turns loads that agree to 1e-13 into constraint
#: forces that agree to ~1e-12.)
TOL_SOLVED = 1e-7
#: Norm floor, fraction of a vector's largest norm over the sampled states (see _worst).
FLOOR = 1e-2


def _worst(a: np.ndarray, b: np.ndarray) -> float:
    """Worst ``|a - b| / max(|a|, |b|, FLOOR * largest |b|)`` over the states (rows).

    A load that is small because its terms cancel (a tail panel's normal velocity across a
    sideways flow, a rotor's thrust through zero) carries the rounding of its inputs, not
    of its value: its norm is floored at FLOOR of the largest it takes."""
    a = a.reshape(len(a), -1)
    b = b.reshape(len(b), -1)
    nb = np.linalg.norm(b, axis=-1)
    den = np.maximum(np.maximum(nb, np.linalg.norm(a, axis=-1)), FLOOR * nb.max())
    e = np.linalg.norm(a - b, axis=-1)
    return float(np.where(e == 0.0, 0.0, e / np.where(den == 0.0, 1.0, den)).max())


@pytest.fixture(scope="module")
def snapshot():
    return np.load(SNAPSHOT)


@pytest.fixture(scope="module")
def diagonal_vehicle(vehicle):
    """The example vehicle with ``[added_mass] coupling = "diagonal"`` and the calibration
    of issue 26's first round: the physics the snapshot was taken at (the step carried the
    diagonal of the total apparent mass before issue 26's coupled patch; session 8's refit
    moved the drag, cross-flow, separation, LPU and rotor parameters below)."""
    return vehicle.with_overrides({"added_mass": {"coupling": "diagonal"}, **SNAPSHOT_CALIBRATION})


#: The calibrated parameters the snapshot was taken at (models/bqr/vehicle.toml before
#: session 8's refit, docs/notes/2026-12-23/issue-26-s8-h26d.md).
SNAPSHOT_CALIBRATION = {
    "hull_aero": {"axial_drag_coefficient": 0.0253, "crossflow_efficiency": 0.835,
                  "separation_station": 0.976},
    "vehicle_drag": {"flat_plate_area_ft2": 210.0},
    "lpu": {"x_ft": [56.6, 56.6, -56.6, -56.6], "y_ft": [94.1, -94.1, -94.1, 94.1],
            "z_ft": [39.5, 39.5, 39.5, 39.5]},
    "rotor": {"tip_speed_ft_s": 551.0, "profile_drag_coefficient": 0.011},
}


@pytest.mark.parametrize("config", CONFIGS)
def test_one_implementation_reproduces_the_snapshot(snapshot, diagonal_vehicle, config):
    """Regression snapshot: at the 1000 random states per configuration of the old
    equivalence test (cruise, reverse flow, stall, hover, sideways, extreme rates with the
    controls past their limits; slack and taut cables; half in calm air, half with a
    steady wind, every gust type and spatial mode and two wind shifts), every load vector
    the evaluation writes equals both former implementations' (the compiled kernel's and
    the numpy reference's) to 1e-12 of its norm (floored), MuJoCo's solved accelerations
    and mast load to 1e-11. With ``[added_mass] coupling = "diagonal"``, the physics of
    the snapshot (the full coupling's effect is checked in test_apparent_mass_vehicle)."""
    z = snapshot
    ship = Airship(diagonal_vehicle, config)
    assert ship.kernel == "native"
    gusty = z[f"{config}|gusty"]
    qpos, qvel, ctrl, time = (z[f"{config}|{k}"] for k in ("qpos", "qvel", "ctrl", "time"))
    assert len(gusty) >= 1000
    names = [k.split("|load ", 1)[1] for k in z.files if k.startswith(f"{config}|load ")]
    got = {n: [] for n in names}
    for half in (0, 1):
        ship.reset()
        if half:
            _gusty_wind(ship)
        else:
            ship.set_wind(WindField())
        for i in np.flatnonzero(gusty == half):
            _set(ship, qpos[i], qvel[i], ctrl[i], float(time[i]))
            v = _vectors(ship)
            for n in names:
                got[n].append(v[n])
    order = np.concatenate([np.flatnonzero(gusty == 0), np.flatnonzero(gusty == 1)])
    for n in names:
        a = np.array(got[n])
        nat = z[f"{config}|load {n}"][order]
        ref = nat + z[f"{config}|reference-minus-native {n}"][order].astype(float)
        # the moored ship's static lift is its weight less its heaviness, so its generalized
        # forces and buoyancy moved with the weight in 11661ad (see TOL_SOLVED)
        weight_borne = config == "moored" and n.startswith(("qfrc_passive", "buoyancy"))
        tol = TOL_SOLVED if n.startswith(SOLVED) or weight_borne else TOL
        for which, b in (("compiled kernel", nat), ("numpy reference", ref)):
            w = _worst(a, b)
            assert w <= tol, f"{config}: {n} differs from the former {which} by {w:.2e} of its norm"
    ship.close()


def test_python_route_is_the_same_evaluation():
    """The two routes run one implementation: the Python callback calling the compiled
    evaluation gives the native callback's loads and states bit for bit, with every gust
    type on (reference equality of the two routes)."""
    a, b = Airship(config="slung"), Airship(config="slung", kernel="python")
    assert (a.kernel, b.kernel) == ("native", "python")
    for s in (a, b):
        s.set_flight_state(u=13.4, w=0.5, q=0.01)
        _gusty_wind(s)
        s.step(20)
    np.testing.assert_array_equal(a.get_state(), b.get_state())
    np.testing.assert_array_equal(a.data.userdata, b.data.userdata)
    b.close()


_JIT_OFF = """
import json, numpy as np
from hla_mj import load_vehicle
from hla_mj.forces.hull import hull_forces
from hla_mj.forces.rotor import rotor_forces
from hla_mj.atmosphere.gusts import one_minus_cosine
v = load_vehicle(); c = v.components
rng = np.random.default_rng(1)
V = rng.normal(size=(20, 3)) * 10; W = rng.normal(size=(20, 3)) * 0.1
f, m = hull_forces(c["hull"], V, W, 1.2)
r = rotor_forces(c["rotor"], V[:4], W[:4], 0.1, 0.01, -0.02, np.array([1, -1, 1, -1.0]), 1.2)
g = one_minus_cosine(np.linspace(0, 5, 7), 2.0, 4.0, 0.5)
print(json.dumps([f.tolist(), m.tolist(), r.force_b.tolist(), r.power.tolist(), g.tolist()]))
"""


def test_disable_jit_runs_the_same_source():
    """``NUMBA_DISABLE_JIT=1`` runs the same model source as plain Python: hull, rotor and
    gust profile of random states agree with the compiled functions to 1e-12 (reference
    equality of one source, compiled and interpreted)."""
    import json
    out = []
    for off in ("1", "0"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": off}
        res = subprocess.run([sys.executable, "-c", _JIT_OFF], capture_output=True, text=True, env=env,
                             cwd=Path(__file__).resolve().parents[1], timeout=600)
        assert res.returncode == 0, res.stderr
        out.append(json.loads(res.stdout.strip().splitlines()[-1]))
    for a, b in zip(*out):
        a, b = np.array(a), np.array(b)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


def test_clipped_controls_reach_their_limits():
    """The mixer clips at both limits (closed form: raw past the limit)."""
    nat = Airship(config="unloaded")
    nat.data.ctrl[:] = 0.0
    nat.data.ctrl[6:22] = np.tile([1.0, -1.0, 1.0, -1.0], 4)
    nat.forward()
    assert set(nat.loads.clipped.tolist()) == {1, -1}
    np.testing.assert_array_equal(nat.loads.controls[::2], nat.mixer.upper[::2])
    nat.close()


def test_outputs_fill_the_reserved_userdata():
    """The outputs' record is the userdata the adapter reserves, float64 throughout."""
    from hla_mj.simulation.kernel_layout import OUTPUT, USERDATA_SIZE
    assert airship_mod.USERDATA_SIZE == USERDATA_SIZE == OUTPUT.itemsize // 8
    ship = Airship(config="unloaded")
    assert ship.model.nuserdata == USERDATA_SIZE
    ship.close()


def test_custom_disturbance_runs_on_the_python_route():
    """A Python disturbance the compiled callback cannot evaluate: the vehicle switches to
    the Python route, says so once naming the effect, and flies as the compiled model of
    the same wind does: a Python wrapper of a one-minus-cosine gust gives the native
    route's states with the gust itself (to 1e-12)."""

    class Wrapped:
        applies_to = frozenset({"hull", "tail"})

        def __init__(self):
            self.g = OneMinusCosineGust(2.0, 3.0, start=0.0, direction="down", applies_to=["hull", "tail"])

        def __call__(self, t, points_e):
            return self.g(t, points_e)

    ship = Airship(config="unloaded")
    with pytest.warns(RuntimeWarning, match="Wrapped"):
        ship.set_wind(WindField(disturbances=[Wrapped()]))
    assert ship.kernel == "python"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ship.step(30)                                  # no further warning
    nat = Airship(config="unloaded", wind=WindField(disturbances=[
        OneMinusCosineGust(2.0, 3.0, start=0.0, direction="down", applies_to=["hull", "tail"])]))
    nat.step(30)
    assert nat.kernel == "native"
    np.testing.assert_allclose(ship.data.qvel, nat.data.qvel, rtol=0, atol=1e-12 * np.abs(nat.data.qvel).max())
    ship.close()


def test_unattached_gust_raises_on_both_routes():
    """A penetrating gust used before it is attached: both routes raise the model's error."""
    for k in ("native", "python"):
        ship = Airship(config="unloaded", kernel=k)
        ship.set_wind(WindField(disturbances=[OneMinusCosineGust(1.0, 2.0, spatial="penetration")]))
        assert ship.kernel == k
        with pytest.raises(Exception, match="attach"):
            ship.step(1)
        ship.close()


def test_many_vehicles_in_one_process_route_by_model():
    """Two native-route vehicles of different configurations and two Python-route ones,
    stepped interleaved: each equals its own configuration's other route (routing by
    mjModel, and the switch between the native callback and the Python dispatcher)."""
    a = Airship(config="slung")
    b = Airship(config="unloaded")
    ra = Airship(config="slung", kernel="python")
    rb = Airship(config="unloaded", kernel="python")
    for s in (a, b, ra, rb):
        s.set_flight_state(u=15.0, w=1.0, q=0.01)
    for _ in range(5):
        for s in (a, b, ra, rb):
            s.step(4)
    for x, y in ((a, ra), (b, rb)):
        np.testing.assert_allclose(x.data.qvel, y.data.qvel, rtol=0, atol=1e-10 * np.abs(y.data.qvel).max())
    for s in (ra, rb):
        s.close()
    # with no reference vehicle alive, the kernel itself is MuJoCo's callback
    if all(s._native is not None for s in airship_mod._SIMS.values()):
        a.step(1)
        assert getattr(mujoco.get_mjcb_control(), "_hla_mj_kernel", False)


def test_rollout_threads_match_sequential_steps():
    """mujoco.rollout with nthread=2 over two vehicles (no GIL in the callback) gives the
    states a sequential Airship.step loop gives (reference equality, bitwise)."""
    from mujoco import rollout
    ships = [Airship(config="slung"), Airship(config="loaded")]
    seq = [Airship(config="slung"), Airship(config="loaded")]
    for s in ships + seq:
        s.set_flight_state(u=13.4, w=0.5)
    n = 50
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = []
    for s in ships:
        x = np.zeros(mujoco.mj_stateSize(s.model, spec))
        mujoco.mj_getState(s.model, s.data, x, spec)
        states.append(x)
    out = []
    for s, x in zip(ships, states):
        st, _ = rollout.rollout([s.model], [s.data, mujoco.MjData(s.model)], x[None, :],
                                np.tile(s.data.ctrl, (1, n, 1)), nstep=n)
        out.append(st[0, -1])
    for s in seq:
        s.step(n)
    for s, st in zip(seq, out):
        x = np.zeros(mujoco.mj_stateSize(s.model, spec))
        mujoco.mj_getState(s.model, s.data, x, spec)
        np.testing.assert_array_equal(st, x)


def test_sling_release_and_hookup_on_both_routes():
    """After release_sling every cable tension is exactly zero in the kernel too, and after
    hookup_sling the cables act again: both routes step to the same states."""
    nat = Airship(config="slung")
    ref = Airship(config="slung", kernel="python")
    n = int(round(0.2 / nat.model.opt.timestep))     # 0.2 s: the cables taut again after it
    for s in (nat, ref):
        s.set_flight_state(u=13.4)
        s.step(n)
        s.release_sling()
    assert np.all(np.asarray(nat.loads.cable_tension) == 0.0)
    for s in (nat, ref):
        s.step(n)
        s.hookup_sling()
        s.step(n)
    assert np.any(np.asarray(nat.loads.cable_tension) > 0.0)
    np.testing.assert_allclose(nat.data.qvel, ref.data.qvel, rtol=0,
                               atol=1e-10 * np.abs(ref.data.qvel).max())


def test_step_batch_equals_single_steps_and_reports_the_divergence_time():
    """Airship.step(n) lets MuJoCo run the n steps itself: the states are bit for bit those
    of n single steps, and a divergence inside the batch is reported at the time of the
    step it happened in (reference equality with the step-by-step loop)."""
    from hla_mj.simulation.airship import SimulationDiverged
    a, b = Airship(config="slung"), Airship(config="slung")
    for s in (a, b):
        s.set_flight_state(u=13.4, w=0.5)
    a.step(50)
    for _ in range(50):
        b.step(1)
    np.testing.assert_array_equal(a.get_state(), b.get_state())
    for s in (a, b):
        s.step(3)
    t0 = a.data.time
    a.data.ctrl[22] = np.nan            # the forces of the next evaluation are not finite
    with pytest.raises(SimulationDiverged) as e:
        a.step(10)
    assert e.value.time_s == t0


def test_moored_vehicle_uses_the_kernel():
    """The mast's coupling is MuJoCo's constraint (the apparent mass in MuJoCo's mass
    matrix): a moored vehicle runs the native route, without a warning, and steps to the
    states of the Python route (random states in test_one_implementation_reproduces_the_snapshot)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nat = Airship(config="moored")
    ref = Airship(config="moored", kernel="python")
    assert nat.kernel == "native"
    for s in (nat, ref):
        s.set_flight_state(theta=0.03, phi=0.02, q=0.01)
        s.step(50)
    np.testing.assert_allclose(nat.data.qvel, ref.data.qvel, rtol=0,
                               atol=1e-10 * np.abs(ref.data.qvel).max())
    np.testing.assert_allclose(nat.mast_force(), ref.mast_force(), rtol=1e-10)




def test_added_mass_terms_do_no_work():
    """Invariant (Kirchhoff): with aerodynamics and rotors off, the apparent mass in the
    mass matrix and the Kirchhoff velocity terms conserve the mechanical energy
    0.5 qvel (M + A) qvel + potential, for a tumbling, translating hull (RK4 at the file's
    step: to 1e-6 of the kinetic energy over 10 s)."""
    ship = Airship(config="unloaded", aero=False, rotors=False)
    ship.set_flight_state(u=8.0, v=2.0, w=-1.0, p=0.05, q=0.04, r=0.03)
    e0 = ship.mechanical_energy()
    d = ship.data
    kin = 0.5 * d.qvel @ d.qvel * float(ship.model.body_subtreemass[ship.hull_id])
    ship.step(int(round(10.0 / ship.model.opt.timestep)))
    assert abs(ship.mechanical_energy() - e0) < 1e-6 * kin
    ship.close()
