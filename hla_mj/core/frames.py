"""The one place where MuJoCo's frames meet the paper's flight-dynamics frames.

MuJoCo world (``_mj``): x north, y west, z up. Hull body frame in MuJoCo:
x forward, y left, z up (FLU). The paper (and every force model and output of
hla_mj): body axes x forward, y right, z down (FRD, suffix ``_b``); earth
axes x north, y east, z down (NED, suffix ``_e``).

Both pairs differ by the same reflection-free rotation ``S = diag(1, -1, -1)``
(180 deg about x), so a vector converts by flipping its y and z components,
and a rotation matrix by ``S R S``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["S", "flip_yz", "R_ned_from_frd", "euler_from_R", "R_from_euler",
           "quat_mj_from_euler", "euler_from_quat_mj"]

#: The 180-deg rotation about x between MuJoCo (FLU / NWU) and paper (FRD / NED) axes.
S = np.diag([1.0, -1.0, -1.0])


def flip_yz(v: np.ndarray) -> np.ndarray:
    """Convert vectors (..., 3) between FLU and FRD (or NWU and NED) axes."""
    out = np.array(v, dtype=float, copy=True)
    out[..., 1:] *= -1.0
    return out


def R_ned_from_frd(xmat_mj: np.ndarray) -> np.ndarray:
    """Rotation body FRD -> earth NED from MuJoCo's body xmat (FLU -> NWU)."""
    R = np.asarray(xmat_mj, dtype=float).reshape(3, 3)
    return S @ R @ S


def euler_from_R(R: np.ndarray) -> np.ndarray:
    """Euler angles (phi, theta, psi) in rad, 3-2-1 sequence, of R (FRD -> NED)."""
    R = np.asarray(R, dtype=float)
    theta = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([phi, theta, psi], axis=-1)


def R_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation FRD -> NED from 3-2-1 Euler angles in rad."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])


def _quat_from_R(R: np.ndarray) -> np.ndarray:
    import mujoco
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def quat_mj_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """MuJoCo body quaternion (w, x, y, z; FLU -> NWU) for paper Euler angles."""
    return _quat_from_R(S @ R_from_euler(phi, theta, psi) @ S)


def euler_from_quat_mj(quat: np.ndarray) -> np.ndarray:
    """Paper Euler angles (phi, theta, psi) in rad from a MuJoCo body quaternion."""
    import mujoco
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, dtype=float))
    return euler_from_R(S @ m.reshape(3, 3) @ S)
