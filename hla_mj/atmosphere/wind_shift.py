"""A wind shift: the steady wind's direction turns by a set angle over a set time.

The wind over the ground keeps its speed and turns about the vertical at a
constant rate from ``start`` to ``start + duration`` (a linear ramp of the
direction, the simplest shift with a set duration; a front passing a mast
turns the wind over tens of seconds), then holds the new direction. As a
disturbance of :class:`hla_mj.atmosphere.wind.WindField` it returns the
difference from the steady wind, uniform in space (every point group, or the
ones named). Positive angles veer the wind (clockwise seen from above: a wind
from the north turns to come from the east).

The steady wind it turns is given (``base_e``) or taken from the vehicle's wind
field when attached (:meth:`WindShift.attach`, as the experiment runner does),
so it works in free flight as on the mast.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from hla_mj.atmosphere.field import KIND_WIND_SHIFT, disturbance_wind
from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_range

__all__ = ["WindShift"]


class WindShift:
    """Turn the steady wind by ``angle`` over ``duration`` from ``start``.

    Parameters
    ----------
    angle : float
        Total turn, rad (positive: veering, clockwise seen from above).
    duration : float
        s (> 0).
    start : float
        s.
    base_e : array (3,), optional
        The steady wind it turns, NED earth axes, m/s; default: the wind field's
        steady wind at :meth:`attach`.
    applies_to : sequence of str, optional
        Point groups (default all).
    """

    def __init__(self, angle: float, duration: float, start: float = 0.0,
                 base_e: Sequence[float] | None = None, applies_to=None):
        self.angle = check_range(angle, "angle_deg", -2 * math.pi, 2 * math.pi)
        self.duration = check_range(duration, "duration_s", 0.0, 1e5, lo_open=True, unit="s")
        self.start = check_range(start, "start_s", 0.0, 1e5, unit="s")
        self.base_e = None if base_e is None else np.asarray(base_e, dtype=float).reshape(3)
        self.applies_to = None if applies_to is None else frozenset(applies_to)

    @property
    def needs_attach(self) -> bool:
        return self.base_e is None

    def attach(self, ship, airspeed=None) -> "WindShift":
        """Take the steady wind of ``ship``'s wind field as the wind to turn (if none was given)."""
        if self.base_e is None:
            self.base_e = np.asarray(ship.wind.steady_e, dtype=float).copy()
        return self

    def ready(self) -> bool:
        """False until there is a steady wind to turn."""
        return self.base_e is not None

    def pack(self, rec) -> None:
        """Write the shift into its compiled record (:data:`hla_mj.atmosphere.field.DISTURBANCE`)."""
        rec.kind = KIND_WIND_SHIFT
        rec.spatial = 0                  # uniform in space, at the evaluation's time
        rec.angle = self.angle
        rec.duration = self.duration
        rec.start = self.start
        rec.base_e[:] = self.base_e

    def __call__(self, t: float, points_e: np.ndarray) -> np.ndarray:
        if self.base_e is None:
            raise ParameterError("wind shift: no steady wind to turn; give base_e or attach it to a vehicle")
        return disturbance_wind(self, t, points_e, None)

    def describe(self) -> dict:
        return {"type": "wind_shift", "angle_deg": self.angle / units.DEG, "duration_s": self.duration,
                "start_s": self.start,
                "base_ft_s": None if self.base_e is None else (self.base_e / units.FT).tolist(),
                "apply_to": "all" if self.applies_to is None else sorted(self.applies_to)}
