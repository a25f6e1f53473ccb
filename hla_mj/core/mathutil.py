"""Small array helpers for the per-step hot path.

``numpy.cross`` spends most of its time in argument handling for the small
(3,) and (n, 3) arrays of a physics step; :func:`cross3` does the same
arithmetic in seven array operations.
"""
from __future__ import annotations

import numpy as np

__all__ = ["cross3", "skew"]


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of 3-vectors along the last axis, broadcasting like ``np.cross``.

    ``a[(1,2,0)] b[(2,0,1)] - a[(2,0,1)] b[(1,2,0)]``: four gathers and three
    arithmetic operations, no stacking.
    """
    return a[..., _I1] * b[..., _I2] - a[..., _I2] * b[..., _I1]


def skew(w: np.ndarray) -> np.ndarray:
    """The matrix [w]x with [w]x @ r = w x r, for a single 3-vector."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
