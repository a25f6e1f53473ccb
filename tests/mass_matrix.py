"""Test helpers shared by the apparent-mass tests: MuJoCo's own mass matrix of a ship's
current positions, without the apparent mass the force callback patches in; the rigid
body's 6 x 6 about the c.v."""
import mujoco
import numpy as np


def bare_mass_matrix(ship) -> np.ndarray:
    """MuJoCo's mass matrix of the current positions without the apparent mass (a scratch
    MjData's position stage: no callback runs there)."""
    m = ship.model
    d2 = mujoco.MjData(m)
    d2.qpos[:] = ship.data.qpos
    mujoco.mj_fwdPosition(m, d2)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d2, M)
    return M


def rigid_body_matrix(mp: dict) -> np.ndarray:
    """The rigid vehicle's 6 x 6 about the c.v. in body axes (u v w p q r) from
    ``Airship.mass_properties()``: mass, c.g. offset ``r`` (its coupling ``m [r x]``) and the
    inertia about the c.v."""
    m, r = mp["mass"], np.asarray(mp["cg_b"], float)
    rx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * rx
    M[3:, :3] = m * rx
    M[3:, 3:] = mp["inertia_b"] - m * rx @ rx
    return M
