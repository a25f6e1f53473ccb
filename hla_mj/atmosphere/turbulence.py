"""Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797 forms): spectra, the low-altitude scales
and intensities, and the shaping filters driven by seeded white noise, as a wind-field
disturbance.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from hla_mj.atmosphere.field import FIELD_BEFORE, FIELD_BEYOND, KIND_DRYDEN, _samples_batch
from hla_mj.atmosphere.gusts import MIN_AIRSPEED, GustDisturbance
from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_range

__all__ = ["SEVERITIES", "dryden_psd", "roll_gust_psd", "milspec_scales", "DrydenTurbulence"]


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

    def pack(self, rec) -> None:
        super().pack(rec)
        rec.kind = KIND_DRYDEN
        if self._grid.shape[0] < 2:
            self._extend(2)
        self._grid = np.ascontiguousarray(self._grid, dtype=float)
        rec.grid = self._grid.ctypes.data
        rec.rows = self._grid.shape[0]
        rec.n_out = self.n_out
        rec.dx = self.dx
        rec.x0 = self._x0

    def samples(self, xi: np.ndarray) -> np.ndarray:
        """The field (N, n_out) at along-path positions ``xi`` (m): u, v, w [, roll gust].

        Linear interpolation on the generated grid (extended on demand), the compiled
        :func:`hla_mj.atmosphere.field.dryden_samples_at`.
        """
        from hla_mj.atmosphere.field import DISTURBANCE
        from hla_mj.core.compiled import new_record
        x = np.ascontiguousarray(xi, dtype=float).reshape(-1)
        out = np.empty((x.size, self.n_out))
        rec = new_record(DISTURBANCE)
        while True:
            self.pack(rec)
            status, top = _samples_batch(rec, x, out)
            if status == FIELD_BEFORE:
                raise ParameterError(f"turbulence field asked for at {float(np.min(xi)):.1f} m, before its "
                                     f"start {self._x0:.1f} m")
            if status != FIELD_BEYOND:
                return out
            self._extend(top)

    def _on_attach(self) -> None:
        an = self.anchor
        if an.airspeed < MIN_AIRSPEED:
            raise ParameterError(f"turbulence: the airspeed at the start is {an.airspeed:.2f} m/s; a "
                                 f"frozen field needs at least {MIN_AIRSPEED} m/s (give airspeed_ft_s)")
        # Start the grid behind the rearmost point of the vehicle.
        self.reset_field(-(2.0 * self._L + 200.0))

    @property
    def needs_anchor(self) -> bool:
        return True

    def describe(self) -> dict:
        return {**super().describe(), "sigma_ft_s": (self.sigma / units.FT).tolist(),
                "length_ft": (self.length / units.FT).tolist(), "seed": self.seed,
                "roll_span_ft": None if self.roll_span is None else self.roll_span / units.FT,
                "dx_ft": self.dx / units.FT}
