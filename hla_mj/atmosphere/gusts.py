"""Discrete gusts and continuous turbulence as wind-field disturbances.

Every class here is a :class:`hla_mj.atmosphere.wind.Disturbance`: it has
``applies_to`` (a frozenset of point groups of :data:`hla_mj.atmosphere.wind.GROUPS`,
or ``None`` for every point) and is called with the time and the component
points in earth axes (NED, m), returning the air velocity there (NED, m/s).
Add them to a :class:`~hla_mj.atmosphere.wind.WindField`; the adapter evaluates them at
the hull c.v., the two tail panels, the rotor and propeller hubs (and the
payload), inside every force evaluation (all four RK4 stages see the field
at their own time and positions).

Spatial structure
-----------------
Each disturbance is a function of a *gust time* ``tau`` of each point, and
``spatial`` chooses how ``tau`` follows from the point's position:

``"uniform"``
    ``tau = t`` at every point it applies to: the gust is the same over the
    vehicle (with ``applies_to`` it can hit one group alone: the paper's
    "isolated tail gust, no hull gradients" of Fig. 8).
``"penetration"``
    A frozen field carried by the steady wind (Taylor's hypothesis). At
    :meth:`~GustDisturbance.attach` the disturbance notes the nose position,
    the direction of the vehicle's velocity relative to the air and the
    airspeed ``V``; a point at air-mass distance ``xi`` ahead of the nose's
    position at attach time has ``tau = t0 + xi / V``. The nose meets the
    gust first; a point a distance ``l`` behind it meets the same gust
    value ``l / V`` later (gust penetration delay).
``"four_point"``
    The four-point gust model. My reading of the paper's ref. 11 (Tischler,
    Jex and Ringland, AIAA LTA conference 1981), whose text is not at hand:
    the disturbance field is sampled at four points of the hull, the nose
    and tail (``x = +-L/2``) and the two sides (``y = +-D/2``) of the
    c.v. station, each with its own penetration time (and lateral
    position); their mean stands for the gust at the c.v. and their
    differences for the gust gradients ``d(u, v, w)/dx`` (nose minus tail
    over ``L``) and ``d(u, v, w)/dy`` (right minus left over ``D``). Every
    component point then gets the linear field ``mean + G_x x_i + G_y y_i``
    at its body-axis position: the tail and the rotors feel the gradients
    through their local airspeeds, the hull c.v. the hull-averaged gust.
    (The hull's own damping terms use the body rates; feeding them the
    equivalent gust rates ``q_g = dw/dx``, ``r_g = -dv/dx``, ``p_g = -dw/dy``
    needs a change in :mod:`hla_mj.simulation.airship`, not made here.)

Dryden turbulence
-----------------
:class:`DrydenTurbulence` is the MIL-F-8785C (and MIL-HDBK-1797) Dryden
form as a frozen spatial field along the flight path, generated once per
run from a seed on a fine grid in the along-path coordinate ``xi`` by the
*exact* discretization of the Dryden shaping filters (Van Loan), started
from their stationary distribution, and interpolated linearly at each
point's ``xi``. Because the field is a function of position (not of how
often the callback is called) the RK4 stages and any recording see one
consistent field, and a run is bit-reproducible from its seed. One-sided
spectra (spatial frequency ``Omega``, rad/m; ``int_0^inf Phi dOmega =
sigma^2``)::

    Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
    Phi_v = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2
    Phi_w = sigma_w^2 (L_w / pi) (1 + 3 (L_w Omega)^2) / (1 + (L_w Omega)^2)^2

and, with ``roll_span`` ``b`` set, the lateral gradient of ``w`` (the roll
gust ``p_g``) ``Phi_p = sigma_w^2 / L_w 0.8 (pi L_w / 4 b)^(1/3) /
(1 + (4 b Omega / pi)^2)``, which gives the field a lateral structure the
four-point model sees. ``u`` is along the horizontal flight direction,
``v`` to its right, ``w`` down (MIL-F-8785C's low-altitude axes, aligned
with the flight path). :func:`milspec_scales` gives the scale lengths and
intensities from altitude and severity (MIL-F-8785C sec. 3.7, Fig. 7 and
10: low altitude ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``,
``sigma_w = 0.1 W_20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823
h)^0.4``, h in ft; above 2000 ft ``L = 1750 ft`` and the intensities of
the probability-of-exceedance table; linear in between). MIL-HDBK-1797
writes the same spectra with ``L_v = L_u / 2`` and ``L_w = h / 2`` and a
factor 2 inside: the same field.

Units: SI everywhere (m, s, m/s, rad); the experiment files give paper
units and convert.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hla_mj.atmosphere.field import (
    KIND_ONE_MINUS_COSINE,
    _four_point_batch,
    _omc_batch,
    disturbance_wind,
)
from hla_mj.atmosphere.wind import GROUPS
from hla_mj.core import units
from hla_mj.core.compiled import batch
from hla_mj.core.validation import ParameterError, check_range

__all__ = ["GustAnchor", "GustDisturbance", "OneMinusCosineGust", "SPATIAL_MODES", "one_minus_cosine", "four_point_field", "four_point_reference_b", "anchor_from_ship", "direction_vector"]

#: How a disturbance varies over the vehicle (see the module notes).
SPATIAL_MODES = ("uniform", "penetration", "four_point")


_FLIP = np.array([1.0, -1.0, -1.0])
#: Minimum airspeed for a frozen field, m/s (below it the field does not move past the vehicle).
MIN_AIRSPEED = 0.5

_EARTH_DIRECTIONS = {"down": (0, 0, 1), "up": (0, 0, -1), "north": (1, 0, 0), "south": (-1, 0, 0),
                     "east": (0, 1, 0), "west": (0, -1, 0)}
_BODY_DIRECTIONS = ("forward", "aft", "right", "left")


# ---------------------------------------------------------------------------- closed forms
def one_minus_cosine(t: np.ndarray, peak: float, duration: float, start: float = 0.0) -> np.ndarray:
    """The one-minus-cosine profile ``peak/2 (1 - cos(2 pi (t - start)/duration))``.

    Parameters
    ----------
    t : array (...)
        Time (or gust time), s.
    peak : float
        Maximum value (reached at ``start + duration/2``), any unit.
    duration : float
        Length of the gust, s (> 0).
    start : float
        Time at which it begins, s.

    Returns
    -------
    array (...)
        The profile; zero before ``start`` and after ``start + duration``.
    """
    shape, (tt,) = batch((t, False))
    out = np.empty(tt.shape[0])
    _omc_batch(tt, float(peak), float(duration), float(start), out)
    return out.reshape(shape)


def four_point_reference_b(length: float, diameter: float) -> np.ndarray:
    """The four points of the four-point gust model, hull body axes from the c.v., m.

    Rows: nose ``(L/2, 0, 0)``, tail ``(-L/2, 0, 0)``, right ``(0, D/2, 0)``,
    left ``(0, -D/2, 0)``.
    """
    a, b = 0.5 * length, 0.5 * diameter
    return np.array([[a, 0.0, 0.0], [-a, 0.0, 0.0], [0.0, b, 0.0], [0.0, -b, 0.0]])


def four_point_field(values: np.ndarray, length: float, diameter: float,
                     points_b: np.ndarray) -> np.ndarray:
    """The four-point model's linear gust field at body-axis points.

    Parameters
    ----------
    values : array (4, 3)
        Gust velocity at nose, tail, right and left (any axes, m/s).
    length, diameter : float
        Distance nose-tail and right-left of the four points, m.
    points_b : array (N, 3)
        Where to evaluate: body axes from the c.v., m.

    Returns
    -------
    array (N, 3)
        ``mean + G_x x + G_y y`` with ``mean`` the average of the four,
        ``G_x = (nose - tail) / L``, ``G_y = (right - left) / D``.
    """
    v = np.ascontiguousarray(values, dtype=float).reshape(4, 3)
    p = np.ascontiguousarray(points_b, dtype=float).reshape(-1, 3)
    out = np.empty(p.shape)
    _four_point_batch(v, float(length), float(diameter), p, out)
    return out


def direction_vector(direction: str | Sequence[float], anchor: "GustAnchor | None" = None,
                     path: str = "direction") -> np.ndarray:
    """Unit vector (NED) the gust air moves along.

    ``direction`` is a NED vector, an earth direction (``"down"``, ``"up"``,
    ``"north"``, ``"south"``, ``"east"``, ``"west"``), or one relative to
    the vehicle's horizontal flight direction at attach time
    (``"forward"``, ``"aft"`` = a head-on gust, ``"right"``, ``"left"``),
    which needs ``anchor``.
    """
    if isinstance(direction, str):
        if direction in _EARTH_DIRECTIONS:
            return np.array(_EARTH_DIRECTIONS[direction], dtype=float)
        if direction in _BODY_DIRECTIONS:
            if anchor is None:
                raise ParameterError(f"{path}: {direction!r} is relative to the vehicle; attach the "
                                     f"gust to the vehicle first (run_experiment does)")
            return {"forward": anchor.forward_e, "aft": -anchor.forward_e,
                    "right": anchor.lateral_e, "left": -anchor.lateral_e}[direction].copy()
        raise ParameterError(f"{path}: {direction!r} is not one of "
                             f"{list(_EARTH_DIRECTIONS) + list(_BODY_DIRECTIONS)} or a NED vector")
    v = np.asarray(direction, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0.0:
        raise ParameterError(f"{path}: expected a non-zero NED vector of 3 numbers, got {direction!r}")
    return v / np.linalg.norm(v)


# ---------------------------------------------------------------------------- anchoring
@dataclass(frozen=True)
class GustAnchor:
    """Where a frozen field is pinned to the air mass (SI, NED).

    Attributes
    ----------
    t0 : float
        Time of attachment, s.
    origin_e : ndarray (3,)
        Nose position at ``t0``, m.
    axis_e : ndarray (3,)
        Unit vector of the vehicle's velocity relative to the air.
    forward_e, lateral_e : ndarray (3,)
        Horizontal flight direction and its right-hand horizontal normal.
    airspeed : float
        m/s.
    wind_e : ndarray (3,)
        Steady wind carrying the field, m/s.
    """
    t0: float
    origin_e: np.ndarray
    axis_e: np.ndarray
    forward_e: np.ndarray
    lateral_e: np.ndarray
    airspeed: float
    wind_e: np.ndarray


def _hull_pose(ship) -> tuple[np.ndarray, np.ndarray]:
    """Hull c.v. position (NED, m) and rotation FRD -> NED of the ship now."""
    d = ship.data
    if ship.hull_free:
        R = d.xmat[ship.hull_id].reshape(3, 3)
    else:
        R = ship._R_fixed
    return d.xpos[ship.hull_id] * _FLIP, (R * _FLIP).T * _FLIP  # S R S


def anchor_from_ship(ship, airspeed: float | None = None) -> GustAnchor:
    """Anchor a frozen field to the air mass at the ship's present state.

    The origin is the nose (hull c.v. plus half the hull length forward);
    the axis is the direction of the c.v.'s velocity relative to the steady
    wind (or the nose direction if that is below :data:`MIN_AIRSPEED`).

    Parameters
    ----------
    ship : hla_mj.simulation.airship.Airship
    airspeed : float, optional
        Override of the airspeed, m/s (e.g. for a hover study).
    """
    c, R = _hull_pose(ship)
    d = ship.data
    if ship.hull_free:
        a = ship.hull_dof
        v_e = d.qvel[a:a + 3] * _FLIP
    else:
        v_e = np.zeros(3)
    wind = np.asarray(ship.wind.steady_e, dtype=float).copy()
    rel = v_e - wind
    V = float(np.linalg.norm(rel))
    nose = R[:, 0]
    axis = rel / V if V >= MIN_AIRSPEED else nose.copy()
    if airspeed is not None:
        V = check_range(airspeed, "airspeed", MIN_AIRSPEED, 1000.0, unit="m/s")
    fwd = np.array([axis[0], axis[1], 0.0])
    if np.linalg.norm(fwd) < 1e-6:
        fwd = np.array([nose[0], nose[1], 0.0])
    fwd /= np.linalg.norm(fwd)
    lat = np.cross([0.0, 0.0, 1.0], fwd)
    origin = c + R @ np.array([0.5 * ship.vehicle.hull_length, 0.0, 0.0])
    return GustAnchor(float(d.time), origin, axis, fwd, lat, V, wind)


def _groups(applies_to, path: str) -> frozenset | None:
    if applies_to is None or applies_to == "all":
        return None
    if isinstance(applies_to, str):
        applies_to = (applies_to,)
    if not isinstance(applies_to, (list, tuple)) or not all(isinstance(g, str) for g in applies_to):
        raise ParameterError(f"{path}: expected 'all' or a list of {list(GROUPS)}, got {applies_to!r}"[:300])
    out = frozenset(applies_to)
    bad = [g for g in out if g not in GROUPS]
    if bad or not out:
        raise ParameterError(f"{path}: {sorted(bad) if bad else 'empty'} — expected 'all' or a list "
                             f"of {list(GROUPS)}")
    return out


# ---------------------------------------------------------------------------- base class
class GustDisturbance:
    """Base of the disturbances: spatial structure and anchoring.

    Subclasses write their parameters into the compiled record (``pack``); the model,
    a function of the gust time ``tau`` (s) and lateral air-mass position ``eta`` (m,
    right of the flight path) of each point, is in :mod:`hla_mj.atmosphere.field`.

    Parameters
    ----------
    applies_to : None, "all", str or iterable of str
        Point groups (:data:`hla_mj.atmosphere.wind.GROUPS`); ``None``/``"all"`` = every point.
    spatial : {"uniform", "penetration", "four_point"}
    """

    def __init__(self, applies_to=None, spatial: str = "uniform"):
        self.applies_to = _groups(applies_to, "applies_to")
        if spatial not in SPATIAL_MODES:
            raise ParameterError(f"spatial: {spatial!r} is not one of {list(SPATIAL_MODES)}")
        self.spatial = spatial
        self.anchor: GustAnchor | None = None
        self._ship = None
        self._ref_b = None

    @property
    def needs_anchor(self) -> bool:
        """True if the disturbance must be attached to a vehicle before use."""
        return self.spatial != "uniform"

    def attach(self, ship, airspeed: float | None = None) -> "GustDisturbance":
        """Pin the disturbance to the ship's present state (time, nose, airspeed).

        :func:`hla_mj.experiments.runner.run_experiment` calls it at the start of the
        run. Returns self.
        """
        if airspeed is None:
            airspeed = getattr(self, "airspeed_override", None)
        self.anchor = anchor_from_ship(ship, airspeed)
        self._ship = ship
        v = ship.vehicle
        self._L, self._D = v.hull_length, v.hull_diameter
        self._ref_b = four_point_reference_b(self._L, self._D)
        self._on_attach()
        changed = getattr(ship, "_wind_changed", None)   # the compiled kernel holds a copy
        if changed is not None:
            changed()
        return self

    def _on_attach(self) -> None:
        pass

    def _require_anchor(self) -> GustAnchor:
        if self.anchor is None:
            raise ParameterError(f"{type(self).__name__} with spatial = {self.spatial!r} must be "
                                 f"attached to a vehicle first: call .attach(ship)")
        return self.anchor

    def pack(self, rec) -> None:
        """Write this disturbance's parameters into its compiled record ``rec``
        (:data:`hla_mj.atmosphere.field.DISTURBANCE`), by name."""
        rec.spatial = SPATIAL_MODES.index(self.spatial)
        an = self.anchor
        if an is not None:
            rec.t0 = an.t0
            rec.origin_e[:] = an.origin_e
            rec.axis_e[:] = an.axis_e
            rec.lateral_e[:] = an.lateral_e
            rec.forward_e[:] = an.forward_e
            rec.airspeed = an.airspeed
            rec.wind_e[:] = an.wind_e
            rec.hull_length = self._L
            rec.hull_diameter = self._D

    def ready(self) -> bool:
        """False until the disturbance can be evaluated (attached, if it must be)."""
        return not (self.needs_anchor and self.anchor is None)

    def __call__(self, t: float, points_e: np.ndarray) -> np.ndarray:
        """Air velocity (N, 3) NED m/s at points (N, 3) NED m and time t (s): the compiled
        model (:func:`hla_mj.atmosphere.field.disturbance_wind`)."""
        if self.spatial != "uniform":
            self._require_anchor()
        pose = _hull_pose(self._ship) if self.spatial == "four_point" else None
        return disturbance_wind(self, t, points_e, pose)

    def describe(self) -> dict:
        """Parameters in paper units (for metadata)."""
        return {"type": type(self).__name__, "spatial": self.spatial,
                "applies_to": "all" if self.applies_to is None else sorted(self.applies_to)}


# ---------------------------------------------------------------------------- 1 - cos gust
class OneMinusCosineGust(GustDisturbance):
    """A discrete one-minus-cosine gust.

    Parameters
    ----------
    peak : float
        Maximum gust velocity, m/s (may be negative to reverse ``direction``).
    duration : float
        Length in gust time, s (> 0). With ``spatial="penetration"`` the
        gust's length in the air is ``airspeed * duration``.
    start : float
        Gust time it begins at (the time the nose meets it when penetrating), s.
    direction : str or array (3,)
        Direction the air moves (see :func:`direction_vector`); default down
        (a downdraft).
    applies_to, spatial :
        See :class:`GustDisturbance`.

    Examples
    --------
    The paper's Fig. 8 tail gust, 5 ft/s for 4 s on the tail panels only:

    >>> from hla_mj import units
    >>> g = OneMinusCosineGust(5 * units.FT, 4.0, start=1.0, applies_to="tail")
    """

    def __init__(self, peak: float, duration: float, start: float = 0.0,
                 direction: str | Sequence[float] = "down", applies_to=None,
                 spatial: str = "uniform"):
        super().__init__(applies_to, spatial)
        self.peak = check_range(peak, "peak", -200.0, 200.0, unit="m/s")
        self.duration = check_range(duration, "duration", 0.0, 1e5, lo_open=True, unit="s")
        self.start = check_range(start, "start", -1e6, 1e6, unit="s")
        self._direction_spec = direction
        self.direction_e = (None if isinstance(direction, str) and direction in _BODY_DIRECTIONS
                            else direction_vector(direction))

    def _on_attach(self) -> None:
        self.direction_e = direction_vector(self._direction_spec, self.anchor)

    def ready(self) -> bool:
        return super().ready() and self.direction_e is not None

    def __call__(self, t: float, points_e: np.ndarray) -> np.ndarray:
        if self.direction_e is None:
            direction_vector(self._direction_spec, None)   # raises the explanation
        return super().__call__(t, points_e)

    def pack(self, rec) -> None:
        super().pack(rec)
        rec.kind = KIND_ONE_MINUS_COSINE
        rec.peak = self.peak
        rec.duration = self.duration
        rec.start = self.start
        rec.direction_e[:] = self.direction_e

    def describe(self) -> dict:
        return {**super().describe(), "peak_ft_s": self.peak / units.FT, "duration_s": self.duration,
                "start_s": self.start,
                "direction": (self._direction_spec if isinstance(self._direction_spec, str)
                              else list(map(float, self._direction_spec)))}








