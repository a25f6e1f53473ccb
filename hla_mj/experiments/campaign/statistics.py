"""Campaign statistics: summary numbers, exceedance probabilities with Wilson intervals."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:
    from hla_mj.experiments.campaign.metrics import Metric

__all__ = ["describe", "mean_interval", "wilson_interval", "exceedance", "Z95"]

Z95 = 1.959963984540054      #: standard normal quantile of the 95 % two-sided interval


# ---------------------------------------------------------------------------- statistics
def describe(values: Sequence[float]) -> dict:
    """Count, mean, standard deviation (n - 1), min, 5/50/95th percentiles, max of the finite values."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return {"n": 0, **{k: math.nan for k in ("mean", "std", "min", "p5", "p50", "p95", "max")}}
    p5, p50, p95 = np.percentile(x, [5, 50, 95])
    return {"n": n, "mean": float(x.mean()), "std": float(x.std(ddof=1)) if n > 1 else math.nan,
            "min": float(x.min()), "p5": float(p5), "p50": float(p50), "p95": float(p95),
            "max": float(x.max())}


def mean_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean of the finite values (95 % by default):
    ``mean -+ t_{(1+level)/2, n-1} s / sqrt(n)``; nan for fewer than two values.

    The interval of a Monte Carlo campaign's mean response (an RMS over seeds):
    exact for normally distributed values and, by the central limit theorem,
    close for the few tens of seeds such studies run.
    """
    from scipy.stats import t as student_t
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n < 2:
        return (math.nan, math.nan)
    h = float(student_t.ppf(0.5 * (1.0 + level), n - 1)) * float(x.std(ddof=1)) / math.sqrt(n)
    m = float(x.mean())
    return (m - h, m + h)


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n`` (95 % by default).

    Chosen over the normal (Wald) interval because it keeps its coverage for
    the small and extreme proportions exceedance studies have (it does not
    collapse to zero width at ``k = 0``).
    """
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def exceedance(m: "Metric", values: np.ndarray, diverged: int = 0) -> dict:
    """Exceedance of ``m.limit``: count, runs, probability and its 95 % Wilson interval.

    ``values`` are the metric over the ok runs (non-finite values are not
    counted); ``diverged`` runs count as exceeding (the conservative reading
    of a run that left the flight envelope).
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    k = int(m.exceeds(x).sum()) + int(diverged)
    n = int(x.size) + int(diverged)
    lo, hi = wilson_interval(k, n)
    return {"k": k, "n": n, "p": k / n if n else math.nan, "ci_low": lo, "ci_high": hi}


