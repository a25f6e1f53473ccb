"""Time-response plots and metrics: experiment plots, the paper's Fig. 7 and Fig. 8.

:func:`plot_channels` draws any recorded channels of one or more runs
against time (one panel per channel; overlaid runs; optionally as the
change from the trim value). :func:`fig8_overlay` draws the paper's Fig. 8
layout, pitch attitude, pitch rate, airspeed and rate of climb of the
open-loop run (solid) and, when given, the closed-loop run (dotted).
:func:`fig7_plot` draws pitch attitude for the surge-command steps.
:func:`oscillation_metrics` measures the period, damping and peak of the
free oscillation after an input (the Fig. 8 pitch-mode check). All are
headless (matplotlib's Agg backend) and take :class:`~hla_mj.experiments.recorder.Recording`
objects, so ``hla-mj reproduce`` can call them on fresh or saved runs.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from hla_mj.core.plotting import pyplot, save_figure

__all__ = ["plot_channels", "fig7_plot", "oscillation_metrics", "FIG8_CHANNELS"]

#: Fig. 8's panels: pitch attitude, pitch rate, airspeed, rate of climb.
FIG8_CHANNELS = ("theta_deg", "q_deg_s", "airspeed_ft_s", "hdot_ft_s")
_LABELS = {"theta_deg": r"pitch attitude $\theta_h$, deg", "q_deg_s": r"pitch rate $q_h$, deg/s",
           "airspeed_ft_s": r"airspeed $V$, ft/s", "hdot_ft_s": r"rate of climb $\dot{h}_\mathrm{c.g.}$, ft/s"}




def plot_channels(runs: Sequence[tuple[str, object]], channels: Sequence[str], path: str | Path,
                  *, delta: bool = False, title: str = "", styles: Sequence[str] | None = None) -> Path:
    """Panels of channels against ``t_s`` for overlaid runs; writes a PNG.

    Parameters
    ----------
    runs : list of (label, Recording)
    channels : list of str
        One panel each (channels a run lacks are skipped for that run).
    path : path
        PNG to write.
    delta : bool
        Plot the change from each run's first (trim) sample.
    title : str
    styles : list of str, optional
        Matplotlib line styles per run (default solid, dotted, dashed, ...).
    """
    plt = pyplot()
    styles = list(styles) if styles else ["-", ":", "--", "-."]
    n = len(channels)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.9 * n + 0.8), sharex=True, squeeze=False)
    for ax, ch in zip(axes[:, 0], channels):
        for k, (label, rec) in enumerate(runs):
            if ch not in rec:
                continue
            y = rec[ch]
            if delta and len(y):
                y = y - y[0]
            ax.plot(rec["t_s"], y, styles[k % len(styles)], color="k" if len(runs) <= 2 else None,
                    lw=1.3, label=label)
        rec = next((r for _, r in runs if ch in r), None)
        label = _LABELS.get(ch) or (rec.label(ch) if hasattr(rec, "label") else ch)
        ax.set_ylabel(_wrap(label + (" (change)" if delta else "")), fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("time, s")
    if len(runs) > 1:
        axes[0, 0].legend(fontsize=8, loc="best")
    return save_figure(plt, fig, path, suptitle=title, fontsize=10)




def _wrap(text: str, width: int = 28) -> str:
    """A long axis label over lines (the panels are short), formulas kept whole."""
    from hla_mj.core.plotting import math_safe_wrap
    return math_safe_wrap(text, width)


def fig7_plot(runs: Sequence[tuple[str, object]], path: str | Path, channel: str = "theta_deg") -> Path:
    """The paper's Fig. 7: pitch attitude response to surge-command steps, one panel per run."""
    plt = pyplot()
    fig, axes = plt.subplots(len(runs), 1, figsize=(7.5, 2.0 * len(runs) + 0.6), squeeze=False)
    for ax, (label, rec) in zip(axes[:, 0], runs):
        ax.plot(rec["t_s"], rec[channel] - rec[channel][0], "k-", lw=1.3)
        ax.set_title(label, fontsize=9)
        ax.set_ylabel(r"$\Delta\theta_h$, deg", fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("time, s")
    return save_figure(plt, fig, path, fontsize=10,
                       suptitle="Fig. 7: open-loop pitch attitude response to surge-command steps (44 ft/s)")


def oscillation_metrics(t: np.ndarray, y: np.ndarray, t_from: float = 0.0) -> dict:
    """Period, damping and peak of a decaying oscillation in ``y(t)`` after ``t_from``.

    The signal after ``t_from`` is fitted (least squares) by
    ``c + A exp(-sigma (t - t_from)) cos(omega (t - t_from) + phase)``,
    started from the spacing of its extrema.

    Returns
    -------
    dict
        ``period_s``, ``omega_rad_s``, ``damping_ratio`` (of the fitted
        root ``-sigma +- j omega``: ``zeta = sigma / sqrt(sigma^2 +
        omega^2)``), ``peak_abs_delta`` (largest ``|y - y[0]|`` over the
        whole record), ``t_peak_s``, ``fit_rms`` (same unit as y);
        ``period_s`` is None if fewer than two extrema follow ``t_from``.
    """
    from scipy.optimize import least_squares
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    dy = np.abs(y - y[0])
    jp = int(np.argmax(dy))
    out = {"peak_abs_delta": float(dy[jp]), "t_peak_s": float(t[jp]), "period_s": None,
           "omega_rad_s": None, "damping_ratio": None, "fit_rms": None}
    sel = t >= t_from
    ts, ys = t[sel] - t_from, y[sel]
    if ts.size < 8:
        return out
    d = np.diff(ys)
    ext = np.flatnonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0) + 1
    if ext.size < 2:
        return out
    half = float(np.mean(np.diff(ts[ext])))
    w0 = np.pi / half
    c0 = float(ys[-1])
    a0 = float(ys[ext[0]] - c0)
    ph0 = -w0 * ts[ext[0]]

    def res(p):
        c, a, s, w, ph = p
        return c + a * np.exp(-s * ts) * np.cos(w * ts + ph) - ys
    fit = least_squares(res, [c0, a0 * np.exp(0.0), 0.05, w0, ph0],
                        bounds=([-np.inf, -np.inf, -5.0, 0.2 * w0, -np.inf], [np.inf, np.inf, 5.0, 5 * w0, np.inf]))
    c, a, s, w, ph = fit.x
    out.update(period_s=float(2 * np.pi / w), omega_rad_s=float(w),
               damping_ratio=float(s / np.hypot(s, w)), fit_rms=float(np.sqrt(np.mean(fit.fun ** 2))),
               extrema_period_s=float(2 * half))
    return out




