"""Parasite drag of the parts that are neither hull nor tail nor rotor (LPU
nacelles, outriggers, car), each an equivalent flat-plate area ``f = D / q``."""
from __future__ import annotations

import numpy as np

__all__ = ["flat_plate_drag"]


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
    v = np.asarray(v_rel_b, dtype=float)
    speed = np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])
    return (-0.5 * rho * np.asarray(area) * speed)[..., None] * v
