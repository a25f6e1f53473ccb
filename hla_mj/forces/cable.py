"""Sling cables: massless spring-dampers that pull only while stretched."""
from __future__ import annotations

import numpy as np

from hla_mj.core.compiled import jit, jit_batch

__all__ = ["cable_tension_at", "cable_tension"]


@jit
def cable_tension_at(length, rate, rest_length, stiffness, damping):
    """Tension of one elastic cable, never negative: ``max(0, k (L - L0) + c dL/dt)``
    while ``L > L0``, else 0 (a slack cable exerts no force, and the damper cannot make a
    taut cable push while it shortens quickly). N."""
    stretch = length - rest_length
    t = stiffness * stretch + damping * rate
    return max(t, 0.0) if stretch > 0.0 else 0.0


@jit
def cable_elastic_energy_at(length, rest_length, stiffness):
    """Elastic energy stored in one cable, ``k (L - L0)^2 / 2`` while ``L > L0``, else 0
    (the spring of :func:`cable_tension_at`), J."""
    stretch = length - rest_length
    return 0.5 * stiffness * stretch * stretch if stretch > 0.0 else 0.0


@jit_batch
def _tension_batch(L, R, L0, K, C, out):
    for j in range(L.shape[0]):
        out[j] = cable_tension_at(L[j], R[j], L0[j], K[j], C[j])


def cable_tension(length: np.ndarray, rate: np.ndarray, rest_length: np.ndarray,
                  stiffness: float | np.ndarray, damping: float | np.ndarray) -> np.ndarray:
    """Tension of elastic cables, never negative (:func:`cable_tension_at`, batched).

    Parameters
    ----------
    length, rate : arrays (...)
        Cable length (m) and its rate of change (m/s).
    rest_length : array (...)
        Unstretched length L0, m.
    stiffness, damping : float or arrays (...)
        k (N/m) and c (N s/m).

    Returns
    -------
    tension : array (...)
        N, >= 0.
    """
    args = [np.asarray(a, dtype=float) for a in (length, rate, rest_length, stiffness, damping)]
    shape = np.broadcast_shapes(*(a.shape for a in args))
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape)).reshape(-1) for a in args]
    out = np.empty(flat[0].shape[0])
    _tension_batch(*flat, out)
    return out.reshape(shape)
