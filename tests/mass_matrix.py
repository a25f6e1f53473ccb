"""Test helper shared by the apparent-mass tests: MuJoCo's own mass matrix of a ship's
current positions, without the apparent mass the force callback patches in."""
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
