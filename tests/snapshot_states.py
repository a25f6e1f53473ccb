"""The random states of the kernel snapshot (tests/data/kernel_snapshot.npz): the
configurations, the gusty wind and the random states the kernel's reference-equality
tests used before the two implementations merged (issue 24), and every load the force
evaluation writes, as named vectors. Shared by ``scripts/kernel_snapshot.py`` (which
wrote the snapshot) and ``tests/test_kernel.py`` (which checks the one implementation
against it)."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from hla_mj.atmosphere.gusts import OneMinusCosineGust
from hla_mj.atmosphere.turbulence import DrydenTurbulence
from hla_mj.atmosphere.wind import WindField
from hla_mj.atmosphere.wind_shift import WindShift

CONFIGS = ("unloaded", "loaded", "slung", "payload-only", "moored")
#: States per configuration: half in calm air, half with every gust type on.
N_STATES = 1000
#: What MuJoCo's solver makes of the loads (accelerations, the mast load): keys starting so.
SOLVED = "solved "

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
    # the snapshot's states hold the 28 channels of before issue 27's control points; the
    # other 11 (fins, rotor and propeller speeds) at their neutral 0
    d.ctrl[:] = 0.0
    d.ctrl[:len(ctrl)] = ctrl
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


