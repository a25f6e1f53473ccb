"""Trimmed performance: power required (the paper's Fig. 4) and crosswind hover (Fig. 5).

Every point is a converged :func:`hla_mj.analysis.trim.trim` of the MuJoCo model.
Power is the engines' shaft power, rotors plus propellers, summed over the
four LPUs. As in the paper, the trim for performance neglects the payload's
aerodynamics (``payload_aero=False``); the rigidly attached payload still
adds its weight.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hla_mj.analysis.trim import TrimError, trim
from hla_mj.core import units
from hla_mj.core.progress import progress
from hla_mj.simulation.airship import Airship
from hla_mj.vehicle.definition import Vehicle, load_vehicle

__all__ = ["PowerCurve", "CrosswindCurve", "power_curve", "crosswind_curve", "crossfeed_sweep"]




@dataclass
class PowerCurve:
    """Power required against axial speed (SI inside; see :meth:`summary`)."""
    config: str
    speeds: np.ndarray          #: m/s
    power: np.ndarray           #: W (nan where trim failed)
    rotor_power: np.ndarray     #: W
    propeller_power: np.ndarray  #: W
    power_available: float      #: W
    failures: dict
    #: Speed beyond which no trim exists within the control limits (m/s; nan if
    #: the sweep met none above the minimum-power speed), and the reason.
    control_limit_speed: float = float("nan")
    control_limit_reason: str = ""
    control_limit_power: float = float("nan")   #: W, power required at that speed
    #: Whether the trims included the payload's aerodynamics (False: the paper's convention).
    payload_aero: bool = False

    def _interp_max_speed(self) -> float:
        """Largest speed where power equals the power available (linear interpolation
        over the sweep and, where trim ends at a control limit, the last trimmed point)."""
        p, v = self.power, self.speeds
        if math.isfinite(self.control_limit_speed) and math.isfinite(self.control_limit_power):
            k = int(np.searchsorted(v, self.control_limit_speed))
            v = np.insert(v, k, self.control_limit_speed)
            p = np.insert(p, k, self.control_limit_power)
        ok = np.isfinite(p)
        above = np.flatnonzero(ok & (p > self.power_available))
        below = np.flatnonzero(ok & (p <= self.power_available))
        if below.size == 0:
            return float("nan")
        # First crossing above the minimum-power speed.
        i_min = int(np.nanargmin(p))
        cross = [i for i in above if i > i_min]
        if not cross:
            return float("nan")  # not reached within the sweep
        j = cross[0]
        i = j - 1
        return float(v[i] + (self.power_available - p[i]) * (v[j] - v[i]) / (p[j] - p[i]))

    @property
    def power_limited_speed(self) -> float:
        """Speed at which the power required reaches the power available, m/s."""
        return self._interp_max_speed()

    @property
    def max_speed(self) -> float:
        """Maximum trimmed speed, m/s: the power-limited speed or, if lower, the
        control-limited one (:attr:`max_speed_limited_by` says which); nan if
        neither is reached within the sweep."""
        return float(np.fmin(self.power_limited_speed, self.control_limit_speed))

    @property
    def max_speed_limited_by(self) -> str:
        """``"power"``, the control limit's reason, or ``""`` (not reached)."""
        pw, cl = self.power_limited_speed, self.control_limit_speed
        if math.isfinite(cl) and not pw <= cl:
            return self.control_limit_reason
        return "power" if math.isfinite(pw) else ""

    @property
    def max_endurance_speed(self) -> float:
        """Speed of minimum power, m/s (parabolic refinement around the minimum)."""
        return _refine_min(self.speeds, self.power)

    @property
    def max_range_speed(self) -> float:
        """Speed of minimum power per speed (tangent from the origin), m/s."""
        v, p = self.speeds, self.power
        ok = np.isfinite(p) & (v > 0)
        return _refine_min(v[ok], p[ok] / v[ok])

    def summary(self) -> dict:
        hp = 1.0 / units.HP
        ft = 1.0 / units.FT
        return {
            "config": self.config,
            "payload_aero": self.payload_aero,
            "speeds_ft_s": (self.speeds * ft).tolist(),
            "power_hp": [None if not math.isfinite(x) else x * hp for x in self.power],
            "rotor_power_hp": [None if not math.isfinite(x) else x * hp for x in self.rotor_power],
            "propeller_power_hp": [None if not math.isfinite(x) else x * hp for x in self.propeller_power],
            "power_available_hp": self.power_available * hp,
            "hover_power_hp": float(self.power[0] * hp) if self.speeds[0] == 0 else None,
            "max_speed_ft_s": _nan_none(self.max_speed * ft),
            "max_speed_limited_by": self.max_speed_limited_by,
            "power_limited_speed_ft_s": _nan_none(self.power_limited_speed * ft),
            "control_limited_speed_ft_s": _nan_none(self.control_limit_speed * ft),
            "max_range_speed_ft_s": _nan_none(self.max_range_speed * ft),
            "max_endurance_speed_ft_s": _nan_none(self.max_endurance_speed * ft),
            "trim_failures": {f"{k / units.FT:g}": v for k, v in self.failures.items()},
            "all_trimmed": not self.failures and bool(np.all(np.isfinite(self.power))),
        }


def _nan_none(x: float):
    return None if not math.isfinite(x) else float(x)


def _refine_min(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        return float("nan")
    i = int(np.argmin(y))
    if 0 < i < x.size - 1:
        x0, x1, x2 = x[i - 1:i + 2]
        y0, y1, y2 = y[i - 1:i + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
        if a > 0:
            return float(-b / (2 * a))
    return float(x[i])


def _ship(vehicle: Vehicle | None, config: str, payload_aero: bool) -> Airship:
    v = vehicle if vehicle is not None else load_vehicle()
    ship = Airship(v, config)
    if not payload_aero:
        ship.payload_aero = False
    return ship


def power_curve(vehicle: Vehicle | None = None, config: str = "unloaded",
                speeds_ft_s: Sequence[float] = tuple(range(0, 165, 5)), *,
                crossfeed: float | None = None, payload_aero: bool = False,
                show_progress: bool | None = None) -> PowerCurve:
    """Power required against sea-level axial speed (the paper's Fig. 4).

    Parameters
    ----------
    vehicle : Vehicle, optional
    config : {"unloaded", "loaded", "slung"}
    speeds_ft_s : sequence of float
        Axial speeds, ft/s.
    crossfeed : float, optional
        Longitudinal crossfeed ratio (rotor cyclic per propeller collective in
        the surge channel); default the vehicle file's.
    payload_aero : bool
        Include the payload's aerodynamics (the paper neglects it here).
    """
    ship = _ship(vehicle, config, payload_aero)
    if crossfeed is not None:
        ship.mixer = ship.vehicle.mixer.with_crossfeed(crossfeed)
    try:
        v = np.asarray(speeds_ft_s, dtype=float) * units.FT
        P, Pr, Pp = (np.full(v.size, np.nan) for _ in range(3))
        fails = {}
        guess = None
        for i in progress(range(v.size), f"power {config}", show_progress):
            try:
                op = trim(ship, speed=float(v[i]), initial_commands=guess)
                guess = op.commands
                P[i], Pr[i], Pp[i] = op.total_power, op.rotor_power.sum(), op.propeller_power.sum()
            except TrimError as e:
                fails[float(v[i])] = str(e)
        limit, reason, p_limit = _control_limit(ship, v, P, fails)
        return PowerCurve(config, v, P, Pr, Pp, ship.vehicle.lpu.total_power_available, fails,
                          limit, reason, p_limit, payload_aero=payload_aero)
    finally:
        ship.close()


def _control_limit(ship: Airship, v: np.ndarray, P: np.ndarray, fails: dict,
                   tol: float = 0.05 * units.FT) -> tuple[float, str, float]:
    """Refine, by bisection on trim, the first speed above the minimum-power
    speed where trim leaves the control limits: (speed m/s, reason, power W at
    that speed), or (nan, "", nan) if the sweep has none."""
    none = (float("nan"), "", float("nan"))
    ok = np.flatnonzero(np.isfinite(P))
    if ok.size == 0:
        return none
    i_min = ok[int(np.argmin(P[ok]))]
    bad = [i for i in range(i_min + 1, v.size) if not np.isfinite(P[i])]
    if not bad or not np.isfinite(P[bad[0] - 1]):
        return none
    lo, hi = float(v[bad[0] - 1]), float(v[bad[0]])
    reason, p_lo = fails[hi], float(P[bad[0] - 1])
    guess = None
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        try:
            op = trim(ship, speed=mid, initial_commands=guess)
            guess, lo, p_lo = op.commands, mid, op.total_power
        except TrimError as e:
            hi, reason = mid, str(e)
    return lo, reason, p_lo


@dataclass
class CrosswindCurve:
    """Uniform lateral cyclic for upright hover against crosswind speed."""
    config: str
    winds: np.ndarray            #: m/s
    lateral_cyclic: np.ndarray   #: rad (mean of the four rotors)
    limit: float                 #: rad
    failures: dict
    #: Whether the trims included the payload's aerodynamics (False: the paper's convention).
    payload_aero: bool = False

    @property
    def max_crosswind(self) -> float:
        """Crosswind at which the lateral cyclic reaches its limit, m/s (interpolated)."""
        c, w = np.abs(self.lateral_cyclic), self.winds
        ok = np.isfinite(c)
        c, w = c[ok], w[ok]
        above = np.flatnonzero(c >= self.limit)
        if above.size == 0:
            return float("nan")
        j = int(above[0])
        if j == 0:
            return float(w[0])
        return float(w[j - 1] + (self.limit - c[j - 1]) * (w[j] - w[j - 1]) / (c[j] - c[j - 1]))

    def summary(self) -> dict:
        deg = 1.0 / units.DEG
        return {
            "config": self.config,
            "payload_aero": self.payload_aero,
            "crosswind_ft_s": (self.winds / units.FT).tolist(),
            "lateral_cyclic_deg": [None if not math.isfinite(x) else x * deg for x in self.lateral_cyclic],
            "lateral_cyclic_limit_deg": self.limit * deg,
            "max_crosswind_ft_s": _nan_none(self.max_crosswind / units.FT),
            "trim_failures": {f"{k / units.FT:g}": v for k, v in self.failures.items()},
            "all_trimmed": not self.failures and bool(np.all(np.isfinite(self.lateral_cyclic))),
        }


def crosswind_curve(vehicle: Vehicle | None = None, config: str = "unloaded",
                    winds_ft_s: Sequence[float] = tuple(range(0, 31, 2)), *,
                    from_deg: float = 90.0, payload_aero: bool = False,
                    show_progress: bool | None = None) -> CrosswindCurve:
    """Lateral cyclic for zero-roll hover in a steady crosswind (the paper's Fig. 5).

    Trims with the lateral-cyclic limit lifted to trace the curve past it;
    the capability is where the curve crosses the limit.
    """
    ship = _ship(vehicle, config, payload_aero)
    try:
        w = np.asarray(winds_ft_s, dtype=float) * units.FT
        if w.size and not (np.all(np.isfinite(w)) and np.all(w >= 0.0)):
            from hla_mj.core.validation import ParameterError
            raise ParameterError(f"winds_ft_s: crosswind speeds must be finite and >= 0 (the direction is "
                                 f"from_deg), got {np.asarray(winds_ft_s).tolist()}")
        lat = np.full(w.size, np.nan)
        fails = {}
        guess = None
        idx = slice(1, 16, 4)            # the four rotor lateral cyclics
        for i in progress(range(w.size), f"crosswind {config}", show_progress):
            try:
                op = trim(ship, speed=0.0, wind_speed=float(w[i]), wind_from=math.radians(from_deg),
                          initial_commands=guess, check_limits=False)
                guess = op.commands
                lat[i] = float(np.mean(op.controls[idx]))
            except TrimError as e:
                fails[float(w[i])] = str(e)
        return CrosswindCurve(config, w, lat, float(ship.mixer.upper[1]), fails, payload_aero)
    finally:
        ship.close()


def crossfeed_sweep(vehicle: Vehicle | None = None, config: str = "unloaded",
                    ratios: Sequence[float] = (0.0, 0.15, 0.3, 0.45, 0.6),
                    speeds_ft_s: Sequence[float] = (44.0, 100.0, 140.0), *,
                    show_progress: bool | None = None) -> dict:
    """Power required against the longitudinal crossfeed ratio (the paper's conclusion 2).

    Each point is a trim with the mixer's rotor-cyclic share of the surge
    channel set to the ratio; a trim beyond a control limit gives ``None``
    with the reason.

    Returns
    -------
    dict
        ``ratios``, ``speeds_ft_s``, ``power_hp`` (speeds x ratios, None where no
        trim), ``rotor_power_hp``, ``propeller_power_hp``, ``best_ratio`` per speed
        and ``failures``.
    """
    ship = _ship(vehicle, config, payload_aero=False)
    base = ship.vehicle.mixer
    hp = 1.0 / units.HP
    P = [[None] * len(ratios) for _ in speeds_ft_s]
    Pr = [[None] * len(ratios) for _ in speeds_ft_s]
    Pp = [[None] * len(ratios) for _ in speeds_ft_s]
    fails = {}
    try:
        cells = [(i, j) for i in range(len(speeds_ft_s)) for j in range(len(ratios))]
        for i, j in progress(cells, f"crossfeed {config}", show_progress):
            ship.mixer = base.with_crossfeed(float(ratios[j]))
            try:
                op = trim(ship, speed=float(speeds_ft_s[i]) * units.FT)
                P[i][j] = op.total_power * hp
                Pr[i][j] = float(op.rotor_power.sum() * hp)
                Pp[i][j] = float(op.propeller_power.sum() * hp)
            except TrimError as e:
                fails[f"{speeds_ft_s[i]:g} ft/s, ratio {ratios[j]:g}"] = str(e)
    finally:
        ship.close()
    best = []
    for row in P:
        ok = [(p, r) for p, r in zip(row, ratios) if p is not None]
        best.append(min(ok)[1] if ok else None)
    return {"config": config, "payload_aero": False, "ratios": [float(r) for r in ratios],
            "speeds_ft_s": [float(s) for s in speeds_ft_s], "power_hp": P, "rotor_power_hp": Pr,
            "propeller_power_hp": Pp, "best_ratio": best,
            "file_ratio": float(base.longitudinal_crossfeed), "failures": fails,
            "all_trimmed": not fails and all(p is not None for row in P for p in row)}












