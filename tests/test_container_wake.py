"""The rotor wakes on the payload container in the step ([interference] container_wake, issue 27).

Checks: a container (slung or rigid) under a rotor in hover takes the download of its own
cross-flow drag in the wake, ``1/2 rho C_D A (v_i g(s))^2`` (closed form: the momentum
wake's velocity ``v_i (1 + s / sqrt(s^2 + R^2))`` at the depth ``s`` below the disc, the
rotor's own induced velocity ``v_i`` of the same evaluation); half in the wake, each strip
takes its own wake velocity (independent solution: the strip sum with the wake evaluated
at every strip's own position); the example's container, between the four wakes, sees
nothing (its loads bit for bit those with the switch off, hover and 44 ft/s).
"""
import math

import mujoco
import numpy as np
import pytest

from hla_mj.analysis.trim import trim
from hla_mj.core import units
from hla_mj.forces.payload import payload_forces
from hla_mj.forces.rotor_wake import wake_velocity_at
from hla_mj.simulation.airship import Airship
from hla_mj.vehicle.definition import load_vehicle

_FLIP = np.array([1.0, -1.0, -1.0])


def _vehicle(on=True):
    return load_vehicle().with_overrides({"interference": {"container_wake": on}})


def _frd(R, x_world):
    """A world (z-up) vector in hull paper axes."""
    return (R.T @ x_world) * _FLIP


def _slung_under_rotor(ship, dx_hull=0.0):
    """Slung hover trim, then the container moved (its free joint) so that its c.g. lies
    ``dx_hull`` (m, hull x) from under rotor 1's hub at its own depth; returns the outputs."""
    trim(ship, speed=0.0)
    m, d = ship.model, ship.data
    R = d.xmat[ship.hull_id].reshape(3, 3)
    pid = ship.payload_id
    c_b = _frd(R, d.xpos[pid] - d.xpos[ship.hull_id])
    hub = ship.points_b[3]
    target_b = np.array([hub[0] + dx_hull, hub[1], c_b[2]])
    pa = m.jnt_qposadr[m.body_jntadr[pid]]
    d.qpos[pa:pa + 3] = d.xpos[ship.hull_id] + R @ (target_b * _FLIP)
    mujoco.mj_forward(m, d)
    return ship._forces.out, R, target_b


def _hull_z_on_payload(R, X):
    """The hull's z axis (down) on the container's paper axes."""
    return (X.T @ (R @ np.array([0.0, 0.0, -1.0]))) * _FLIP


def test_slung_container_under_a_rotor_closed_form():
    """Closed form: in hover, the container's c.g. under rotor 1 at depth s below the disc,
    its whole plan inside the wake's core: the wake velocity at its c.g. is v_i g(s) (the
    vertical wake), its aerodynamic force that of the container in the uniform stream
    -w d (payload_forces, the Python API; d the hull's z on its axes), and the download
    along its z axis 1/2 rho C_D,vertical L W (w d_z)^2 (its strips' cross-flow drag)."""
    ship = Airship(_vehicle(), "slung")
    try:
        out, R, c_b = _slung_under_rotor(ship)
        v = ship.vehicle
        rp = v.components["rotor"]
        vi = out.rotor[0].induced_inflow_ratio * rp.tip_speed
        s = c_b[2] - ship.points_b[3][2]
        w = vi * (1.0 + s / math.sqrt(s * s + rp.radius ** 2))
        assert s > 10.0 and out.payload_wake_velocity == pytest.approx(w, rel=1e-12)
        X = ship.data.xmat[ship.payload_id].reshape(3, 3)
        dz = _hull_z_on_payload(R, X)
        p = v.components["payload"]
        F = np.array(out.payload_force_b)
        F_api, _ = payload_forces(p, -w * dz, np.zeros(3), v.rho)
        assert np.allclose(F, F_api, rtol=1e-9, atol=1e-9 * np.abs(F_api).max())
        closed = 0.5 * v.rho * p.cd_vertical * p.length * p.width * (w * dz[2]) ** 2
        assert F[2] == pytest.approx(closed, rel=1e-9)
        assert closed / units.LBF > 500.0          # a real load: ~1,000 lb on 160 ft^2
    finally:
        ship.close()


def test_slung_container_half_in_the_wake_strip_by_strip():
    """Independent solution: the container's c.g. on the edge of rotor 1's wake (along hull
    x), so that the strips toward the hub lie in the wake and the others outside: the
    download is the strip sum of 1/2 rho C_D W dx_k (w_k d_z)^2 with each strip's wake
    velocity w_k from wake_velocity_at at the strip's own position (within 5e-3: the step
    takes each wake's section at the c.g.'s depth, 0.15 m from the end strips' own, where
    the edge is steep), and to 1e-9 with the strips' wake velocities taken at the c.g.'s
    depth, as the step states it does."""
    ship = Airship(_vehicle(), "slung")
    try:
        trim(ship, speed=0.0)
        v = ship.vehicle
        rp = v.components["rotor"]
        out = ship._forces.out
        vi = out.rotor[0].induced_inflow_ratio * rp.tip_speed
        R = ship.data.xmat[ship.hull_id].reshape(3, 3)
        c_b = _frd(R, ship.data.xpos[ship.payload_id] - ship.data.xpos[ship.hull_id])
        s = c_b[2] - ship.points_b[3][2]
        r_w = rp.radius / math.sqrt(1.0 + s / math.sqrt(s * s + rp.radius ** 2))
        out, R, c_b = _slung_under_rotor(ship, dx_hull=r_w)
        X = ship.data.xmat[ship.payload_id].reshape(3, 3)
        dz = _hull_z_on_payload(R, X)
        e_b = _frd(R, X[:, 0])                        # the container's x axis, hull paper axes
        p = v.components["payload"]
        hub = ship.points_b[3]
        wk = np.array([wake_velocity_at(*(c_b + x * e_b), *hub, 0.0, 0.0, 0.0, vi, rp.radius)
                       for x in p.x_st])
        assert wk.max() > 0.9 * vi and wk.min() == 0.0
        expect = np.sum(0.5 * v.rho * p.cd_vertical * p.width * p.w_st * (wk * dz[2]) ** 2)
        assert out.payload_force_b[2] == pytest.approx(expect, rel=5e-3)
        w_at_cg_depth = np.array([wake_velocity_at(*(c_b + x * e_b)[:2], c_b[2], *hub, 0.0, 0.0, 0.0, vi,
                                                   rp.radius) for x in p.x_st])
        cz = -(w_at_cg_depth * dz[2])
        cy = -(w_at_cg_depth * dz[1])
        assert abs(cy).max() < 1e-12 * vi
        same_depth = -np.sum(0.5 * v.rho * p.cd_vertical * p.width * p.w_st * cz * np.abs(cz))
        assert out.payload_force_b[2] == pytest.approx(same_depth, rel=1e-9)
    finally:
        ship.close()


def test_rigid_container_under_a_rotor_closed_form():
    """Closed form, the rigid container (loaded): its point moved under rotor 1 (in the
    step's vehicle block), hover: its force in hull axes is Q F(-w d) of the uniform stream
    (payload_forces; Q its axes to the hull's), w = v_i g(s) at its depth."""
    ship = Airship(_vehicle(), "loaded")
    try:
        trim(ship, speed=0.0)
        B = ship._forces.block
        hub = ship.points_b[3]
        for f in ("r_flu", "r_vel_flu"):
            B[f][11, 0], B[f][11, 1] = hub[0], -hub[1]
        mujoco.mj_forward(ship.model, ship.data)
        out = ship._forces.out
        v = ship.vehicle
        rp = v.components["rotor"]
        vi = out.rotor[0].induced_inflow_ratio * rp.tip_speed
        s = -B["r_flu"][11, 2] - hub[2]
        w = vi * (1.0 + s / math.sqrt(s * s + rp.radius ** 2))
        assert s > 1.0 and out.payload_wake_velocity == pytest.approx(w, rel=1e-12)
        Q = np.array(B["R_payload_hull"])
        F_api, _ = payload_forces(v.components["payload"], -w * Q[2], np.zeros(3), v.rho)
        assert np.allclose(out.force_b[11], Q @ F_api, rtol=1e-9, atol=1e-9 * np.abs(F_api).max())
    finally:
        ship.close()


@pytest.mark.parametrize("speed_ft_s", [0.0, 44.0])
def test_example_container_between_the_wakes_sees_nothing(speed_ft_s):
    """Regression: the example's container hangs between the four wakes: at the slung trim
    (hover, 44 ft/s) its loads with container_wake on are bit for bit those with it off."""
    loads = []
    for on in (False, True):
        ship = Airship(_vehicle(on), "slung")
        try:
            trim(ship, speed=speed_ft_s * units.FT)
            out = ship._forces.out
            loads.append((np.array(out.payload_force_b), np.array(out.payload_moment_b),
                          float(out.payload_wake_velocity), ship.data.qacc.copy()))
        finally:
            ship.close()
    (f0, m0, w0, a0), (f1, m1, w1, a1) = loads
    assert w0 == 0.0 and w1 == 0.0
    assert np.array_equal(f0, f1) and np.array_equal(m0, m1) and np.array_equal(a0, a1)
