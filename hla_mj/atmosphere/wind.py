"""The wind field: steady wind plus time- and position-dependent disturbances.

The wind is the velocity of the air over the ground in earth axes (x north,
y east, z down; m/s). Each component of the vehicle evaluates it at its own
point (hull c.v., each tail panel, each rotor and propeller hub, payload),
so a disturbance can hit one part alone: a disturbance names the point
groups it applies to (``"hull"``, ``"tail"``, ``"rotor"``, ``"propeller"``,
``"payload"``; ``None`` = all).
"""
from __future__ import annotations

from typing import Callable, Iterable, Protocol, Sequence

import numpy as np

from hla_mj.core import units

__all__ = ["WindField", "Disturbance", "GROUPS", "wind_from"]

#: Point groups known to the adapter.
GROUPS = ("hull", "tail", "rotor", "propeller", "payload")


class Disturbance(Protocol):
    """A time- and position-dependent wind component.

    ``applies_to`` is a set of group names or ``None`` (every point);
    calling it with time (s) and points (N, 3) in earth axes (m) returns the
    wind velocity (N, 3) in earth axes (m/s).
    """
    applies_to: frozenset | None

    def __call__(self, t: float, points_e: np.ndarray) -> np.ndarray: ...


def wind_from(speed: float, from_deg: float, heading_deg: float = 0.0) -> np.ndarray:
    """Steady horizontal wind vector (earth axes, m/s).

    Parameters
    ----------
    speed : float
        Wind speed, m/s.
    from_deg : float
        Direction the wind blows FROM, relative to the nose (0 = headwind,
        90 = from the right), deg.
    heading_deg : float
        Vehicle heading psi, deg (0 = north).
    """
    ang = (heading_deg + from_deg) * units.DEG
    return -speed * np.array([np.cos(ang), np.sin(ang), 0.0])


class WindField:
    """Steady wind plus disturbances, evaluated at many points at once.

    Parameters
    ----------
    steady_e : array (3,)
        Steady wind, earth axes (x north, y east, z down), m/s.
    disturbances : iterable of Disturbance
        Time- and position-dependent parts, added to the steady wind.
    """

    def __init__(self, steady_e: Sequence[float] = (0.0, 0.0, 0.0),
                 disturbances: Iterable[Disturbance] = ()):
        self.steady_e = np.asarray(steady_e, dtype=float).reshape(3)
        self.disturbances = list(disturbances)

    def add(self, disturbance: Disturbance) -> "WindField":
        """Add a disturbance; returns self."""
        self.disturbances.append(disturbance)
        return self

    @property
    def is_calm(self) -> bool:
        """True if there is no wind at all (lets the adapter skip the work)."""
        return not self.disturbances and not np.any(self.steady_e)

    def bind(self, groups: Sequence[str]) -> Callable[[float, np.ndarray], np.ndarray]:
        """An evaluator for a fixed list of point groups (one name per point).

        The returned function ``f(t, points_e) -> wind_e (N, 3)`` has the
        group masks precomputed, for use in the per-step hot path.
        """
        groups = tuple(groups)
        for g in groups:
            if g not in GROUPS:
                raise ValueError(f"wind group {g!r} is not one of {list(GROUPS)}")
        n = len(groups)
        out = np.empty((n, 3))
        steady = self.steady_e
        masks = []
        for dist in self.disturbances:
            sel = dist.applies_to
            idx = np.arange(n) if sel is None else np.array(
                [i for i, g in enumerate(groups) if g in sel], dtype=int)
            masks.append((dist, idx))

        def evaluate(t: float, points_e: np.ndarray) -> np.ndarray:
            out[:] = steady
            for dist, idx in masks:
                if idx.size:
                    out[idx] += dist(t, points_e[idx])
            return out

        return evaluate
