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

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_range
from hla_mj.atmosphere.wind import GROUPS

__all__ = ["GustAnchor", "GustDisturbance", "OneMinusCosineGust", "DrydenTurbulence",
           "SPATIAL_MODES", "SEVERITIES", "one_minus_cosine", "milspec_scales",
           "dryden_psd", "roll_gust_psd", "four_point_field", "four_point_reference_b",
           "anchor_from_ship", "direction_vector"]

#: How a disturbance varies over the vehicle (see the module notes).
SPATIAL_MODES = ("uniform", "penetration", "four_point")
#: Turbulence severities and their MIL-F-8785C probability of exceedance
#: (medium/high altitude) and wind speed at 20 ft (low altitude, knots).
SEVERITIES = {"light": ("1e-2", 15.0), "moderate": ("1e-3", 30.0), "severe": ("1e-5", 45.0)}

# MIL-F-8785C Fig. 7: turbulence intensity (ft/s) against altitude (ft) for
# each probability of exceedance (medium/high altitude, above 2000 ft).
_POE_ALT_FT = np.array([500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0,
                        55000.0, 65000.0, 75000.0, 80000.0])
_POE_SIGMA_FT_S = {
    "2e-1": [3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "1e-1": [4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "1e-2": [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    "1e-3": [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    "1e-4": [11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1],
    "1e-5": [15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1],
    "1e-6": [18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2],
}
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
    s = (np.asarray(t, dtype=float) - start) / duration
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 0.5 * peak * (1.0 - np.cos(2.0 * np.pi * s)), 0.0)


def dryden_psd(component: str, omega: np.ndarray, sigma: float, length: float) -> np.ndarray:
    """One-sided Dryden spectrum ``Phi(Omega)`` of MIL-F-8785C.

    Parameters
    ----------
    component : {"u", "v", "w"}
    omega : array
        Spatial frequency, rad/m.
    sigma : float
        Intensity, m/s.
    length : float
        Scale length, m.

    Returns
    -------
    array
        (m/s)^2 per rad/m; its integral over ``[0, inf)`` is ``sigma^2``.
    """
    x2 = (length * np.asarray(omega, dtype=float)) ** 2
    if component == "u":
        return sigma ** 2 * (2.0 * length / np.pi) / (1.0 + x2)
    if component in ("v", "w"):
        return sigma ** 2 * (length / np.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
    raise ValueError(f"component must be 'u', 'v' or 'w', got {component!r}")


def roll_gust_psd(omega: np.ndarray, sigma_w: float, length_w: float, span: float) -> np.ndarray:
    """One-sided spectrum of the roll gust ``p_g`` (lateral gradient of w), MIL-F-8785C.

    Returns (1/s)^2 per rad/m for spatial frequency ``omega`` (rad/m).
    """
    om = np.asarray(omega, dtype=float)
    return (sigma_w ** 2 / length_w * 0.8 * (np.pi * length_w / (4.0 * span)) ** (1.0 / 3.0)
            / (1.0 + (4.0 * span * om / np.pi) ** 2))


def _roll_gust_variance(sigma_w: float, length_w: float, span: float) -> float:
    return (sigma_w ** 2 / length_w * 0.8 * (np.pi * length_w / (4.0 * span)) ** (1.0 / 3.0)
            * np.pi ** 2 / (8.0 * span))


def milspec_scales(altitude: float, severity: str = "moderate", wind_20ft: float | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Dryden intensities and scale lengths from altitude and severity (MIL-F-8785C).

    Parameters
    ----------
    altitude : float
        Height above ground, m (clipped below at 10 ft as the specification does).
    severity : str
        ``"light"``, ``"moderate"`` or ``"severe"``, or a probability of
        exceedance ``"2e-1"`` ... ``"1e-6"`` (medium/high altitude table).
    wind_20ft : float, optional
        Wind speed at 20 ft, m/s, for the low-altitude intensities (default:
        15, 30, 45 knots for light, moderate, severe).

    Returns
    -------
    sigma : ndarray (3,)
        Intensities of u, v, w, m/s.
    length : ndarray (3,)
        Scale lengths of u, v, w, m.
    """
    check_range(altitude, "turbulence.altitude", 0.0, 80000.0 * units.FT, unit="m")
    if severity in SEVERITIES:
        poe, w20_kt = SEVERITIES[severity]
    elif severity in _POE_SIGMA_FT_S:
        poe, w20_kt = severity, None
    else:
        raise ParameterError(f"turbulence.severity: {severity!r} is not one of "
                             f"{list(SEVERITIES) + list(_POE_SIGMA_FT_S)}")
    if wind_20ft is not None:
        w20 = check_range(wind_20ft, "turbulence.wind_20ft", 0.0, 100.0, unit="m/s") / units.FT
    elif w20_kt is not None:
        w20 = w20_kt * units.KNOT / units.FT
    else:
        w20 = None
    h = max(altitude / units.FT, 10.0)

    def low(hh: float) -> tuple[np.ndarray, np.ndarray]:
        if w20 is None:
            raise ParameterError("turbulence.wind_20ft: needed below 2000 ft when the severity is "
                                 "given as a probability of exceedance")
        k = 0.177 + 0.000823 * hh
        sw = 0.1 * w20
        su = sw / k ** 0.4
        lu = hh / k ** 1.2
        return np.array([su, su, sw]), np.array([lu, lu, hh])

    def high(hh: float) -> tuple[np.ndarray, np.ndarray]:
        s = float(np.interp(hh, _POE_ALT_FT, _POE_SIGMA_FT_S[poe]))
        return np.full(3, s), np.full(3, 1750.0)

    if h <= 1000.0:
        s, l = low(h)
    elif h >= 2000.0:
        s, l = high(h)
    else:
        f = (h - 1000.0) / 1000.0
        s0, l0 = low(1000.0)
        s1, l1 = high(2000.0)
        s, l = (1 - f) * s0 + f * s1, (1 - f) * l0 + f * l1
    return s * units.FT, l * units.FT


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
    v = np.asarray(values, dtype=float)
    mean = v.mean(axis=0)
    gx = (v[0] - v[1]) / length
    gy = (v[2] - v[3]) / diameter
    p = np.asarray(points_b, dtype=float)
    return mean + p[:, 0:1] * gx + p[:, 1:2] * gy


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
    ship : hla_mj.Airship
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
    out = frozenset(applies_to)
    bad = [g for g in out if g not in GROUPS]
    if bad or not out:
        raise ParameterError(f"{path}: {sorted(bad) if bad else 'empty'} — expected 'all' or a list "
                             f"of {list(GROUPS)}")
    return out


# ---------------------------------------------------------------------------- base class
class GustDisturbance:
    """Base of the disturbances: spatial structure and anchoring.

    Subclasses implement ``_field(tau, eta) -> (N, 3)`` NED m/s, a function
    of the gust time ``tau`` (s) and lateral air-mass position ``eta`` (m,
    right of the flight path) of each point.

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

        :func:`hla_mj.experiments.experiment.run_experiment` calls it at the start of the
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
        return self

    def _on_attach(self) -> None:
        pass

    def _require_anchor(self) -> GustAnchor:
        if self.anchor is None:
            raise ParameterError(f"{type(self).__name__} with spatial = {self.spatial!r} must be "
                                 f"attached to a vehicle first: call .attach(ship)")
        return self.anchor

    def _tau_eta(self, t: float, points_e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        an = self.anchor
        rel = points_e - an.origin_e - an.wind_e * (t - an.t0)
        return an.t0 + (rel @ an.axis_e) / an.airspeed, rel @ an.lateral_e

    def __call__(self, t: float, points_e: np.ndarray) -> np.ndarray:
        """Air velocity (N, 3) NED m/s at points (N, 3) NED m and time t (s)."""
        pts = np.asarray(points_e, dtype=float).reshape(-1, 3)
        n = pts.shape[0]
        if self.spatial == "uniform":
            return self._field(np.full(n, float(t)), np.zeros(n))
        self._require_anchor()
        if self.spatial == "penetration":
            return self._field(*self._tau_eta(t, pts))
        # four-point: sample at the hull's four points, then the linear field
        c, R = _hull_pose(self._ship)
        ref_e = c + self._ref_b @ R.T
        vals = self._field(*self._tau_eta(t, ref_e))
        return four_point_field(vals, self._L, self._D, (pts - c) @ R)

    def _field(self, tau: np.ndarray, eta: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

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

    def _field(self, tau: np.ndarray, eta: np.ndarray) -> np.ndarray:
        if self.direction_e is None:
            direction_vector(self._direction_spec, None)   # raises the explanation
        mag = one_minus_cosine(tau, self.peak, self.duration, self.start)
        return mag[:, None] * self.direction_e

    def describe(self) -> dict:
        return {**super().describe(), "peak_ft_s": self.peak / units.FT, "duration_s": self.duration,
                "start_s": self.start,
                "direction": (self._direction_spec if isinstance(self._direction_spec, str)
                              else list(map(float, self._direction_spec)))}


# ---------------------------------------------------------------------------- Dryden
def _shaping_systems(sigma: np.ndarray, length: np.ndarray, roll: tuple | None):
    """Block-diagonal continuous spatial state-space (A, B, C) of the shaping filters.

    Outputs: u, v, w (m/s) and, if ``roll``, the roll gust (1/s). Each block
    is scaled so its stationary output variance is exactly its intensity
    squared (white-noise input of unit intensity).
    """
    from scipy.linalg import solve_continuous_lyapunov
    blocks = []
    # u: first order, correlation length L_u
    blocks.append((np.array([[-1.0 / length[0]]]), np.array([[1.0]]), np.array([[1.0]]), sigma[0]))
    for i in (1, 2):  # v, w: (1 + sqrt3 L s) / (1 + L s)^2
        L = length[i]
        A = np.array([[0.0, 1.0], [-1.0 / L ** 2, -2.0 / L]])
        B = np.array([[0.0], [1.0]])
        C = np.array([[1.0, math.sqrt(3.0) * L]])
        blocks.append((A, B, C, sigma[i]))
    if roll is not None:
        s_p, l_p = roll
        blocks.append((np.array([[-1.0 / l_p]]), np.array([[1.0]]), np.array([[1.0]]), s_p))
    n = sum(b[0].shape[0] for b in blocks)
    m = len(blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    C = np.zeros((m, n))
    i = 0
    for k, (a, b, c, s) in enumerate(blocks):
        j = i + a.shape[0]
        P = solve_continuous_lyapunov(a, -b @ b.T)
        var = float((c @ P @ c.T)[0, 0])
        A[i:j, i:j] = a
        B[i:j, k:k + 1] = b
        C[k:k + 1, i:j] = c * (s / math.sqrt(var) if var > 0 else 0.0)
        i = j
    return A, B, C


def _discretize(A: np.ndarray, B: np.ndarray, h: float):
    """Exact discretization (Van Loan): x+ = Ad x + chol(Qd) n, n ~ N(0, I)."""
    from scipy.linalg import expm, solve_continuous_lyapunov
    n = A.shape[0]
    Q = B @ B.T
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Q
    M[n:, n:] = A.T
    E = expm(M * h)
    Ad = E[n:, n:].T
    Qd = Ad @ E[:n, n:]
    P = solve_continuous_lyapunov(A, -Q)
    return Ad, _psd_sqrt(Qd), _psd_sqrt(P)


def _psd_sqrt(S: np.ndarray) -> np.ndarray:
    """A square root ``L`` with ``L L^T = S`` of a symmetric positive semidefinite matrix."""
    w, V = np.linalg.eigh(0.5 * (S + S.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


class DrydenTurbulence(GustDisturbance):
    """Dryden continuous turbulence (MIL-F-8785C / MIL-HDBK-1797), seeded.

    Parameters
    ----------
    sigma : array (3,)
        Intensities of u, v, w, m/s.
    length : array (3,)
        Scale lengths of u, v, w, m.
    seed : int
        Seed of the field (NumPy PCG64); the same seed gives the same field,
        bit for bit.
    applies_to, spatial :
        See :class:`GustDisturbance` (default: every point, penetration).
    roll_span : float, optional
        Span ``b`` (m) of the roll-gust spectrum; when set, ``w`` varies
        linearly across the path with the roll-gust gradient (seen by the
        four-point model). The natural choice for the hull is its diameter.
    airspeed : float, optional
        Airspeed used to move through the field, m/s (default: the vehicle's
        at attach time).
    dx : float, optional
        Grid spacing of the field along the path, m (default: the smallest
        scale length / 100, within [0.05, 1] m).

    Notes
    -----
    The field is generated in chunks of :attr:`CHUNK` grid points, always in
    order from the same start, so that its values do not depend on how far
    the run goes or in which order points are asked for.
    """

    CHUNK = 4096

    def __init__(self, sigma: Sequence[float], length: Sequence[float], seed: int = 0,
                 applies_to=None, spatial: str = "penetration", roll_span: float | None = None,
                 airspeed: float | None = None, dx: float | None = None):
        super().__init__(applies_to, spatial)
        sig = np.asarray(sigma, dtype=float).reshape(-1)
        lng = np.asarray(length, dtype=float).reshape(-1)
        if sig.shape != (3,) or lng.shape != (3,):
            raise ParameterError("sigma and length: expected 3 numbers each (u, v, w)")
        self.sigma = np.array([check_range(s, f"sigma[{i}]", 0.0, 100.0, unit="m/s")
                               for i, s in enumerate(sig)])
        self.length = np.array([check_range(s, f"length[{i}]", 0.1, 1e5, unit="m")
                                for i, s in enumerate(lng)])
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed: expected a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.roll_span = (None if roll_span is None else
                          check_range(roll_span, "roll_span", 0.1, 1e4, unit="m"))
        self.airspeed_override = (None if airspeed is None else
                                  check_range(airspeed, "airspeed", MIN_AIRSPEED, 1000.0, unit="m/s"))
        scales = [*self.length] + ([4.0 * self.roll_span / np.pi] if self.roll_span else [])
        self.dx = (float(np.clip(min(scales) / 100.0, 0.05, 1.0)) if dx is None
                   else check_range(dx, "dx", 1e-4, 100.0, lo_open=False, unit="m"))
        roll = None
        if self.roll_span is not None:
            roll = (math.sqrt(_roll_gust_variance(self.sigma[2], self.length[2], self.roll_span)),
                    4.0 * self.roll_span / np.pi)
        A, B, self._C = _shaping_systems(self.sigma, self.length, roll)
        self._Ad, self._Lq, self._Lp = _discretize(A, B, self.dx)
        self.n_out = self._C.shape[0]
        self._x0 = 0.0          # along-path coordinate of grid point 0, m
        self.reset_field()

    @classmethod
    def from_milspec(cls, altitude: float, severity: str = "moderate",
                     wind_20ft: float | None = None, **kw) -> "DrydenTurbulence":
        """Intensities and scale lengths from :func:`milspec_scales`; other keywords as the class."""
        s, l = milspec_scales(altitude, severity, wind_20ft)
        return cls(s, l, **kw)

    def reset_field(self, x0: float | None = None) -> None:
        """Restart the field from the seed (grid point 0 at ``x0`` m)."""
        if x0 is not None:
            self._x0 = float(x0)
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        self._state = self._Lp @ self._rng.standard_normal(self._Ad.shape[0])
        self._grid = np.empty((0, self.n_out))

    def _extend(self, n_needed: int) -> None:
        chunks = [self._grid]
        have = self._grid.shape[0]
        Ad, Lq, C = self._Ad, self._Lq, self._C
        x = self._state
        while have < n_needed:
            noise = self._rng.standard_normal((self.CHUNK, Ad.shape[0])) @ Lq.T
            states = np.empty((self.CHUNK, Ad.shape[0]))
            for k in range(self.CHUNK):        # generation, not the per-step hot path
                states[k] = x
                x = Ad @ x + noise[k]
            chunks.append(states @ C.T)
            have += self.CHUNK
        self._state = x
        self._grid = np.concatenate(chunks)

    def samples(self, xi: np.ndarray) -> np.ndarray:
        """The field (N, n_out) at along-path positions ``xi`` (m): u, v, w [, roll gust].

        Linear interpolation on the generated grid (extended on demand).
        """
        s = (np.asarray(xi, dtype=float) - self._x0) / self.dx
        if s.size and s.min() < 0.0:
            raise ParameterError(f"turbulence field asked for at {float(np.min(xi)):.1f} m, before its "
                                 f"start {self._x0:.1f} m")
        i = np.floor(s).astype(np.int64)
        top = int(i.max()) + 2 if s.size else 0
        if top > self._grid.shape[0]:
            self._extend(top)
        f = (s - i)[:, None]
        g = self._grid
        return g[i] * (1.0 - f) + g[i + 1] * f

    def _on_attach(self) -> None:
        an = self.anchor
        if an.airspeed < MIN_AIRSPEED:
            raise ParameterError(f"turbulence: the airspeed at the start is {an.airspeed:.2f} m/s; a "
                                 f"frozen field needs at least {MIN_AIRSPEED} m/s (give airspeed_ft_s)")
        # Start the grid behind the rearmost point of the vehicle.
        self.reset_field(-(2.0 * self._L + 200.0))

    def _field(self, tau: np.ndarray, eta: np.ndarray) -> np.ndarray:
        an = self._require_anchor()
        xi = an.airspeed * (tau - an.t0)
        g = self.samples(xi)
        w = g[:, 2] + (eta * g[:, 3] if self.n_out == 4 else 0.0)
        return g[:, 0:1] * an.forward_e + g[:, 1:2] * an.lateral_e + w[:, None] * np.array([0.0, 0.0, 1.0])

    @property
    def needs_anchor(self) -> bool:
        return True

    def describe(self) -> dict:
        return {**super().describe(), "sigma_ft_s": (self.sigma / units.FT).tolist(),
                "length_ft": (self.length / units.FT).tolist(), "seed": self.seed,
                "roll_span_ft": None if self.roll_span is None else self.roll_span / units.FT,
                "dx_ft": self.dx / units.FT}
