"""Parasite drag of the parts that are neither hull nor tail nor rotor (LPU
nacelles, outriggers, car), each an equivalent flat-plate area ``f = D / q``."""
from __future__ import annotations

import math

import numpy as np

from hla_mj.core.compiled import batch, jit, jit_batch

__all__ = ["flat_plate_drag_at", "flat_plate_drag"]


@jit
def flat_plate_drag_at(area, vx, vy, vz, rho, F):
    """Add the drag ``-1/2 rho f |v| v`` of an equivalent flat-plate area ``f`` (m^2), for
    the velocity ``(vx, vy, vz)`` relative to the air, to ``F`` (N)."""
    c = -0.5 * rho * area * math.sqrt(vx * vx + vy * vy + vz * vz)
    F[0] += c * vx
    F[1] += c * vy
    F[2] += c * vz


@jit_batch
def _drag_batch(A, V, rho, F):
    for j in range(V.shape[0]):
        flat_plate_drag_at(A[j], V[j, 0], V[j, 1], V[j, 2], rho[j], F[j])


def flat_plate_drag(area: float | np.ndarray, v_rel_b: np.ndarray, rho: float) -> np.ndarray:
    """Drag ``-1/2 rho f |v| v`` of an equivalent flat-plate area.

    Parameters
    ----------
    area : float or array (...)
        Equivalent flat-plate (drag) area f, m^2.
    v_rel_b : array (..., 3)
        Velocity relative to the air, body axes, m/s.
    rho : float
        Air density, kg/m^3.

    Returns
    -------
    force_b : array (..., 3)
        N, opposite to ``v_rel_b``.
    """
    shape, (a, v, r) = batch((area, False), (v_rel_b, True), (rho, False))
    F = np.zeros(v.shape)
    _drag_batch(a, v, r, F)
    return F.reshape(shape + (3,))
