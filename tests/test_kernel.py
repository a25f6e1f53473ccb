"""The compiled force kernel against the numpy reference (reference equality).

Every check here compares ``Airship(kernel="native")`` with
``Airship(kernel="reference")`` on identical states: the reference is the
readable statement of the physics (:meth:`Airship._callback` and
:mod:`hla_mj.forces`), the kernel must reproduce it. No timing is tested.
"""
from __future__ import annotations

import copy
import math
import warnings
import zlib
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hla_mj.atmosphere.gusts import OneMinusCosineGust
from hla_mj.atmosphere.turbulence import DrydenTurbulence
from hla_mj.atmosphere.wind import WindField
from hla_mj.atmosphere.wind_shift import WindShift
from hla_mj.simulation import airship as airship_mod
from hla_mj.simulation.airship import Airship, set_default_kernel

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "experiments"
CONFIGS = ("unloaded", "loaded", "slung", "payload-only", "moored")
#: Relative tolerance of each load vector against its norm (the issue's 1e-12).
TOL = 1e-12
#: States per configuration: half in calm air, half with every gust type on.
N_STATES = 1000
#: Norm floor, fraction of a vector's largest norm over the sampled states (see _check).
FLOOR = 1e-2
#: What MuJoCo's solver makes of the loads (accelerations, the mast load; keys starting
#: with SOLVED): within TOL_SOLVED. In flight qacc agrees to 1e-14; on the mast MuJoCo's
#: Newton system for the nearly hard coupling (solimp 0.9999) turns loads that agree to
#: 3e-16 into constraint forces that agree to ~1e-12 (the same M + A bit for bit, the same
#: aref; 1.5e-12 at worst here).
SOLVED, TOL_SOLVED = "solved ", 1e-11
#: The wind shifts of _gusty_wind: (angle rad, duration s, start s, groups). The random
#: states' times (0..20 s) fall before, during and after each turn.
SHIFTS = ((math.radians(70.0), 8.0, 6.0, None), (math.radians(-25.0), 5.0, 3.0, ["hull"]))


def _gusty_wind(ship) -> WindField:
    """Steady wind plus every disturbance type and spatial mode (and two wind shifts turning
    the steady wind, one on the hull alone), attached to ``ship``."""
    dists = [
        OneMinusCosineGust(3.0, 20.0, start=-2.0, direction="down", spatial="penetration"),
        OneMinusCosineGust(2.0, 15.0, start=0.0, direction="right", spatial="four_point"),
        OneMinusCosineGust(1.5, 30.0, start=-1.0, direction="north", applies_to="tail"),
        DrydenTurbulence([1.5, 1.2, 1.0], [150.0, 120.0, 80.0], seed=7, spatial="four_point",
                         roll_span=20.0),
        DrydenTurbulence([1.0, 1.0, 0.8], [200.0, 200.0, 100.0], seed=3,
                         applies_to=["rotor", "propeller", "payload"]),
    ] + [WindShift(a, dur, start=t0, applies_to=g) for a, dur, t0, g in SHIFTS]
    wf = WindField([2.0, -1.5, 0.3], dists)
    ship.set_wind(wf)
    for dd in dists:
        dd.attach(ship, airspeed=None if ship.hull_free else 15.0)
    ship.set_wind(wf)
    return wf


def _random_state(ship, rng, kind: int, base: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """qpos, qvel, ctrl, time of one random state of a regime ``kind`` (0..5)."""
    m = ship.model
    qpos = base.copy()
    qvel = np.zeros(m.nv)
    if ship.hull_free:
        a = ship.hull_dof
        qa = m.jnt_qposadr[m.body_jntadr[ship.hull_id]]
        eul = rng.uniform(-1, 1, 3) * np.array([0.5, 0.6, math.pi])
        q = np.zeros(4)
        mujoco.mju_euler2Quat(q, eul, "xyz")
        qpos[qa + 3:qa + 7] = q
        speed = {0: rng.uniform(10, 50), 1: -rng.uniform(2, 30), 2: rng.uniform(5, 30),
                 3: rng.uniform(0, 0.3), 4: rng.uniform(2, 15), 5: rng.uniform(-60, 60)}[kind]
        direction = {0: [1, 0.05 * rng.normal(), 0.05 * rng.normal()],
                     1: [1, 0.1 * rng.normal(), 0.1 * rng.normal()],
                     2: [math.cos(th := rng.uniform(0.4, 1.5)), 0.3 * rng.normal(), math.sin(th)],
                     3: rng.normal(size=3), 4: [0.1 * rng.normal(), 1, 0.1 * rng.normal()],
                     5: rng.normal(size=3)}[kind]
        d = np.asarray(direction, dtype=float)
        qvel[a:a + 3] = speed * d / np.linalg.norm(d)
        qvel[a + 3:a + 6] = rng.normal(size=3) * (0.3 if kind == 5 else 0.05)
        if ship.mooring is not None:
            # the fitting on the masthead (the hull's origin moved), the ground's contacts
            # acting where the attitude puts the envelope or an LPU into it
            Rm = np.zeros(9)
            mujoco.mju_quat2Mat(Rm, q)
            fit = m.site_pos[m.site("mooring_fitting").id]
            qpos[qa:qa + 3] = ship.data.site("masthead").xpos - Rm.reshape(3, 3) @ fit
    if ship.payload_free:
        pa = m.jnt_qposadr[m.body_jntadr[ship.payload_id]]
        b = ship.payload_dof
        qpos[pa:pa + 3] += rng.normal(size=3) * 1.5        # slack and taut cables
        q = qpos[pa + 3:pa + 7] + 0.05 * rng.normal(size=4)
        qpos[pa + 3:pa + 7] = q / np.linalg.norm(q)
        qvel[b:b + 3] = rng.normal(size=3) * 5.0
        qvel[b + 3:b + 6] = rng.normal(size=3) * 0.3
    ctrl = np.zeros(28)
    lim = 0.6 if kind == 5 else 0.15                       # kind 5: controls past their limits
    ctrl[0:6] = rng.uniform(-lim, lim, 6)
    ctrl[6:22] = rng.uniform(-lim, lim, 16)
    ctrl[22:28] = rng.normal(size=6) * 2.0
    return qpos, qvel, ctrl, float(rng.uniform(0.0, 20.0))


def _set(ship, qpos, qvel, ctrl, t) -> None:
    d = ship.data
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    d.ctrl[:] = ctrl
    d.time = t
    mujoco.mj_forward(ship.model, d)


def _vectors(ship) -> dict:
    """Every load the kernel writes, as named vectors (3-vectors, or (4,) per rotor etc.)."""
    L = ship.loads
    out = {}
    for i in range(len(ship.points_b)):
        out[f"v_rel[{i}]"] = L.v_rel_b[i].copy()
        out[f"force[{i}]"] = L.force_b[i].copy()
        out[f"moment[{i}]"] = L.moment_b[i].copy()
    q = ship.data.qfrc_passive
    a = ship.data.qacc                 # MuJoCo's, with the apparent mass in its mass matrix
    for j in range(0, ship.model.nv, 3):
        out[f"qfrc_passive[{j}:{j + 3}]"] = q[j:j + 3].copy()
        out[f"{SOLVED}qacc[{j}:{j + 3}]"] = a[j:j + 3].copy()
    if ship.mooring is not None:
        out[f"{SOLVED}mast_force"] = ship.mast_force().copy()
    out["controls"] = L.controls.copy()
    if L.rotor is not None:
        # force and moment per rotor (3-vectors); each scalar output as the (4,) vector
        # of the four units
        for unit, loads in (("rotor", L.rotor), ("propeller", L.propeller)):
            for name in loads._fields:
                val = np.array(getattr(loads, name), dtype=float)
                if val.ndim == 2:
                    for i in range(4):
                        out[f"{unit}.{name}[{i}]"] = val[i]
                else:
                    out[f"{unit}.{name}"] = val
    if L.cable_tension is not None:
        out["cable_tension"] = np.asarray(L.cable_tension, dtype=float).copy()
    if L.payload_force_b is not None:
        out["payload_force"] = np.asarray(L.payload_force_b).copy()
        out["payload_moment"] = np.asarray(L.payload_moment_b).copy()
    out["buoyancy"] = np.array([L.buoyancy])
    return out


def _check(samples: list, tol: float = TOL) -> tuple[float, str]:
    """Worst ``|kernel - reference| / max(|reference|, FLOOR * largest |reference|)`` of any
    named vector over the samples (pairs of dicts from :func:`_vectors`).

    Each vector is measured against its own norm, floored at :data:`FLOOR` of the
    largest norm that vector takes over the samples: a load that is small because its
    terms cancel (a tail panel's normal velocity across a sideways flow, a rotor's thrust
    through zero) carries the rounding of its inputs, not of its value.
    """
    names = samples[0][0].keys()
    worst, where = 0.0, ""
    for k in names:
        a = np.array([x[k] for x, _ in samples])
        b = np.array([y[k] for _, y in samples])
        nb = np.linalg.norm(b, axis=-1)
        den = np.maximum(np.maximum(nb, np.linalg.norm(a, axis=-1)), FLOOR * nb.max())
        e = np.linalg.norm(a - b, axis=-1)
        r = np.where(e == 0.0, 0.0, e / np.where(den == 0.0, 1.0, den))
        if r.max() > worst:
            worst, where = float(r.max()), k
    return worst, where


@pytest.fixture(scope="module")
def pairs():
    """One kernel-mode and one reference-mode vehicle per configuration."""
    return {c: (Airship(config=c), Airship(config=c, kernel="reference")) for c in CONFIGS}


@pytest.mark.parametrize("config", CONFIGS)
def test_kernel_equals_reference_at_random_states(pairs, config):
    """Reference equality: 1000 random states (cruise, reverse flow, stall, hover,
    sideways, extreme rates with the controls past their limits; slack and taut cables),
    half with a steady wind and every gust type and spatial mode on (uniform,
    penetration, four-point; one-minus-cosine and Dryden with the roll gust; two wind
    shifts, each state's time before, during or after the turns), plus the
    gust ctrl channels: every load vector within 1e-12 of its norm (floored, see
    _check), the clipped controls identical."""
    nat, ref = pairs[config]
    assert nat.kernel == "native" and ref.kernel == "reference"
    rng = np.random.default_rng(zlib.crc32(config.encode()))
    worst, where = 0.0, ""
    worst_solved, where_solved = 0.0, ""
    phases = set()
    for half in (0, 1):
        for s in (nat, ref):
            s.reset()
            if half:
                _gusty_wind(s)
            else:
                s.set_wind(WindField())
        assert nat.kernel == "native"          # every disturbance here is the kernel's
        base = nat.data.qpos.copy()
        taut = slack = 0
        samples = []
        for i in range(N_STATES // 2):
            st = _random_state(nat, rng, i % 6, base)
            _set(nat, *st)
            _set(ref, *st)
            if half:                           # 0 before each turn, 1 turning, 2 after
                phases |= {(k, (st[3] >= t0) + (st[3] > t0 + dur))
                           for k, (_, dur, t0, _) in enumerate(SHIFTS)}
            samples.append((_vectors(nat), _vectors(ref)))
            np.testing.assert_array_equal(nat.loads.clipped, ref.loads.clipped)
            if ref.loads.cable_tension is not None:
                taut += int(np.any(ref.loads.cable_tension > 0))
                slack += int(np.any(ref.loads.cable_tension == 0))
        if nat.payload_free:
            assert taut > 50 and slack > 50          # both cable states were visited
        w, k = _check([({n: v for n, v in x.items() if not n.startswith(SOLVED)},
                        {n: v for n, v in y.items() if not n.startswith(SOLVED)}) for x, y in samples])
        if w > worst:
            worst, where = w, k
        w, k = _check([({n: v for n, v in x.items() if n.startswith(SOLVED)},
                        {n: v for n, v in y.items() if n.startswith(SOLVED)}) for x, y in samples])
        if w > worst_solved:
            worst_solved, where_solved = w, k
    assert phases == {(k, p) for k in range(len(SHIFTS)) for p in (0, 1, 2)}  # before, mid, after
    assert worst <= TOL, f"{config}: {where} differs by {worst:.2e} of its norm"
    assert worst_solved <= TOL_SOLVED, f"{config}: {where_solved} differs by {worst_solved:.2e} of its norm"


def test_clipped_controls_reach_their_limits(pairs):
    """The states include controls clipped at both limits (closed form: raw past the limit)."""
    nat, _ = pairs["unloaded"]
    nat.data.ctrl[:] = 0.0
    nat.data.ctrl[6:22] = np.tile([1.0, -1.0, 1.0, -1.0], 4)
    nat.forward()
    assert set(nat.loads.clipped.tolist()) == {1, -1}
    np.testing.assert_array_equal(nat.loads.controls[::2], nat.mixer.upper[::2])
    nat.reset()


def test_userdata_size_agrees():
    """The size the adapter reserves is the kernel's (the adapter keeps its own copy so
    that a reference-only run never imports numba)."""
    from hla_mj.simulation.kernel_layout import USERDATA_SIZE
    assert airship_mod.USERDATA_SIZE == USERDATA_SIZE


def test_custom_disturbance_falls_back_with_a_warning():
    """A Python disturbance the kernel cannot evaluate: the vehicle uses the reference,
    says so once naming the effect, and computes the reference's loads."""

    class Updraft:
        applies_to = frozenset({"hull"})

        def __call__(self, t, points_e):
            return np.tile([0.0, 0.0, -1.0], (len(points_e), 1))

    ship = Airship(config="unloaded")
    with pytest.warns(RuntimeWarning, match="Updraft"):
        ship.set_wind(WindField(disturbances=[Updraft()]))
    assert ship.kernel == "reference"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ship.step(3)                                   # no further warning
    ref = Airship(config="unloaded", kernel="reference", wind=WindField(disturbances=[Updraft()]))
    ref.step(3)
    np.testing.assert_array_equal(ship.data.qvel, ref.data.qvel)


def test_unattached_gust_raises_like_the_reference():
    """A penetrating gust used before it is attached: both kernels raise the same error."""
    for k in ("native", "reference"):
        ship = Airship(config="unloaded", kernel=k)
        ship.set_wind(WindField(disturbances=[OneMinusCosineGust(1.0, 2.0, spatial="penetration")]))
        assert ship.kernel == k
        with pytest.raises(Exception, match="attach"):
            ship.step(1)


def test_many_vehicles_in_one_process_route_by_model():
    """Two kernel-mode vehicles of different configurations and a reference one, stepped
    interleaved: each equals its own configuration's reference (routing by mjModel,
    and the switch between the native callback and the Python dispatcher)."""
    a = Airship(config="slung")
    b = Airship(config="unloaded")
    ra = Airship(config="slung", kernel="reference")
    rb = Airship(config="unloaded", kernel="reference")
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


# ---------------------------------------------------------------------------- trajectories
#: Seconds of every example experiment compared in the suite (the reference steps at about
#: 2.5 ms a step, so 60 s of 14 examples would take minutes). 6 s cover the one-minus-cosine
#: gusts whole (from 1 s for 4 s), penetration and Dryden turbulence, the flight control
#: system's first response and one lateral pendulum period of the slung payload (5.7 s).
#: The full 60 s comparison is ``python benchmarks/kernel_trajectories.py``: every case
#: within 1e-9 but fig7d (3.7e-9 of 1 ft/s in side velocity, rounding that MuJoCo's
#: quaternion integration turns sideways and the unstable sway-yaw root grows; the
#: reference differs more from itself, 8.0e-9, with its forward speed moved one ulp; see
#: the benchmark's notes).
TRAJ_SECONDS = 6.0
TRAJ_RTOL = 1e-9


def _example_cases() -> list:
    from hla_mj.experiments.batch import folder_cases
    return folder_cases(EXAMPLES)


def run_both(d: dict, seconds: float):
    """The experiment ``d`` (file form) for ``seconds`` with each kernel: two recordings."""
    from hla_mj.experiments.experiment import experiment_from_dict
    from hla_mj.experiments.runner import run_experiment
    d = copy.deepcopy(d)
    d["experiment"]["duration_s"] = seconds
    if "events" in d:           # events after the shortened end are out of the run
        d["events"] = [e for e in d["events"]
                       if e.get("at_s", 0.0) <= seconds and e.get("after_s", 0.0) <= seconds]
    d.pop("video", None)
    d.pop("plots", None)
    if d.get("vehicle", {}).get("config") == "moored" and "turbulence" in d:
        # The turbulence's default altitude is the trimmed ship's, and the two kernels'
        # moored trims agree to round-off only; the Dryden field's noise factor (an
        # eigendecomposition, hla_mj.atmosphere.turbulence._psd_sqrt) turns with a 1-ulp
        # change of it, drawing another field. Pinned near the masthead (100 ft), both
        # kernels fly the same field.
        d["turbulence"].setdefault("altitude_ft", 100.0)
    rec = {}
    for k in ("native", "reference"):
        set_default_kernel(k)
        try:
            exp = experiment_from_dict(d, base_dir=EXAMPLES)
            rec[k] = run_experiment(exp, video=False).recording
        finally:
            set_default_kernel(None)
    return rec["native"], rec["reference"]


def trajectory_error(a, b) -> tuple[float, str]:
    """Worst difference of any recorded channel relative to that channel's largest value,
    or to one of its unit (1 deg, 1 ft/s, 1 lb, ...) when that is larger: a channel that
    stays near zero (the sideslip of a longitudinal run: rounding noise of 1e-12 deg)
    is held to 1e-9 of its unit."""
    assert a.names == b.names and a.n == b.n
    worst, where = 0.0, ""
    for i, name in enumerate(a.names):
        x, y = a.data[:a.n, i], b.data[:b.n, i]
        den = max(np.abs(x).max(), np.abs(y).max(), 1.0)
        e = np.abs(x - y).max() / den
        if e > worst:
            worst, where = e, name
    return worst, where


@pytest.mark.parametrize("name,d", _example_cases(), ids=lambda v: v if isinstance(v, str) else "")
def test_example_experiment_trajectories_match(name, d):
    """Reference equality over time: each example experiment (gusts, penetration,
    turbulence, the flight control system, the slung payload) recorded with the kernel
    and with the reference agrees in every channel to 1e-9 of its largest value."""
    a, b = run_both(d, TRAJ_SECONDS)
    assert a.n > 10
    e, where = trajectory_error(a, b)
    assert e <= TRAJ_RTOL, f"{name}: channel {where} differs by {e:.2e}"


def test_sling_release_and_hookup_follow_the_reference():
    """After release_sling every cable tension is exactly zero in the kernel too, and after
    hookup_sling the cables act again: both kernels step to the same states (reference
    equality)."""
    nat = Airship(config="slung")
    ref = Airship(config="slung", kernel="reference")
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
    matrix): a moored vehicle runs the compiled kernel, without a warning, and steps to the
    states of the reference (reference equality; random states in
    test_kernel_equals_reference_at_random_states, the mooring examples' trajectories in
    test_example_experiment_trajectories_match)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nat = Airship(config="moored")
    ref = Airship(config="moored", kernel="reference")
    assert nat.kernel == "native"
    for s in (nat, ref):
        s.set_flight_state(theta=0.03, phi=0.02, q=0.01)
        s.step(50)
    np.testing.assert_allclose(nat.data.qvel, ref.data.qvel, rtol=0,
                               atol=1e-10 * np.abs(ref.data.qvel).max())
    np.testing.assert_allclose(nat.mast_force(), ref.mast_force(), rtol=1e-10)


#: A free-flight run with the wind turning (issue 18): trimmed at 40 ft/s in a 15 ft/s wind
#: on the nose, the flight control system closed, the wind veering 60 deg over
#: 4 s from 1 s; 8 s cover the steady wind before, the turn and the new wind after.
WIND_SHIFT_RUN = {
    "experiment": {"name": "kernel_wind_shift", "duration_s": 8.0},
    "trim": {"speed_ft_s": 40.0, "wind_ft_s": 15.0, "wind_from_deg": 0.0},
    "controller": {"enabled": True},
    "gusts": [{"type": "wind_shift", "angle_deg": 60.0, "duration_s": 4.0, "start_s": 1.0}],
    "record": {"rate_hz": 20.0, "channels": ["basic", "beta_deg", "hull_wind_n_ft_s",
                                              "hull_wind_e_ft_s"]},
}


@pytest.mark.parametrize("config", ("unloaded", "slung"))
def test_wind_shift_trajectory_matches(config):
    """Reference equality over time with a wind shift in free flight: the kernel evaluates
    it (no fallback to the reference), and every recorded channel agrees with the
    reference's to 1e-9 of its largest value, before, during and after the turn."""
    d = copy.deepcopy(WIND_SHIFT_RUN)
    d["vehicle"] = {"config": config}
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*reference.*", category=RuntimeWarning)
        a, b = run_both(d, WIND_SHIFT_RUN["experiment"]["duration_s"])
    assert a.n > 100
    e, where = trajectory_error(a, b)
    assert e <= TRAJ_RTOL, f"{config}: channel {where} differs by {e:.2e}"
