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

from hla_mj.analysis.plots import pyplot, save_figure

__all__ = ["plot_channels", "fig8_overlay", "fig7_plot", "oscillation_metrics", "fig8_table",
           "reproduce_fig8", "FIG8_CHANNELS"]

#: Fig. 8's panels: pitch attitude, pitch rate, airspeed, rate of climb.
FIG8_CHANNELS = ("theta_deg", "q_deg_s", "airspeed_ft_s", "hdot_ft_s")
_LABELS = {"theta_deg": r"pitch attitude $\theta_h$, deg", "q_deg_s": r"pitch rate $q_h$, deg/s",
           "airspeed_ft_s": r"airspeed $V$, ft/s", "hdot_ft_s": r"rate of climb $\dot h_{c.g.}$, ft/s"}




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
        unit = next((r.units[r.names.index(ch)] for _, r in runs if ch in r), "")
        ax.set_ylabel(_LABELS.get(ch, f"{ch} ({unit})") + (" (change)" if delta else ""), fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("time, s")
    if len(runs) > 1:
        axes[0, 0].legend(fontsize=8, loc="best")
    return save_figure(plt, fig, path, suptitle=title, fontsize=10)


def fig8_overlay(open_loop, closed_loop=None, path: str | Path = "fig8.png", *,
                 note: str | None = None) -> Path:
    """The paper's Fig. 8: open loop (solid) and closed loop (dotted) response to the tail gust.

    Parameters
    ----------
    open_loop : Recording
        Must hold ``t_s`` and :data:`FIG8_CHANNELS`.
    closed_loop : Recording, optional
        The closed-loop run; omitted (with a note in the title) while the
        flight control system does not exist.
    path : path
        PNG.
    note : str, optional
        Extra title line.
    """
    runs = [("open loop", open_loop)]
    if closed_loop is not None:
        runs.append(("closed loop", closed_loop))
    t = "Fig. 8: response to a 5 ft/s, 4 s 1-cos tail down-gust (unloaded, 44 ft/s)"
    if closed_loop is None:
        t += "\nclosed loop: flight control system not available yet"
    if note:
        t += "\n" + note
    return plot_channels(runs, FIG8_CHANNELS, path, delta=False, title=t, styles=["-", ":"])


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


def fig8_table(closed_loop: bool = False, duration_s: float = 60.0) -> dict:
    """The Fig. 8 experiment as an experiment table (the form of the TOML files).

    The unloaded vehicle trimmed at 44 ft/s meets a one-minus-cosine downdraft of
    5 ft/s peak and 4 s duration on the tail panels only, starting at 1 s;
    ``closed_loop`` turns the flight control system on. The same experiment
    is ``examples/experiments/fig8_open_loop.toml`` and ``fig8_closed_loop.toml``.
    """
    name = "fig8_closed_loop" if closed_loop else "fig8_open_loop"
    return {
        "experiment": {"name": name, "duration_s": float(duration_s),
                       "description": "Fig. 8: 5 ft/s, 4 s 1-cos tail down-gust, unloaded, 44 ft/s, "
                                      + ("closed loop" if closed_loop else "open loop")},
        "vehicle": {"config": "unloaded"},
        "trim": {"speed_ft_s": 44.0},
        "controller": {"enabled": bool(closed_loop)},
        "gusts": [{"type": "one_minus_cosine", "peak_ft_s": 5.0, "duration_s": 4.0, "start_s": 1.0,
                   "direction": "down", "apply_to": ["tail"], "spatial": "uniform"}],
        "record": {"rate_hz": 20.0, "channels": ["basic", "alpha_deg"]},
        "plots": [{"name": "fig8", "channels": list(FIG8_CHANNELS)}],
    }


def reproduce_fig8(out: str | Path, *, open_loop=None, closed_loop=None, video: bool = False,
                   progress: bool | None = None, controller=None) -> dict:
    """Run the Fig. 8 pair and draw the overlay; returns the metrics (paper units).

    Parameters
    ----------
    out : path
        Folder: ``open_loop/`` and ``closed_loop/`` result folders and ``fig8.png``.
    open_loop, closed_loop : path or dict, optional
        Experiment files or tables (default :func:`fig8_table`).
    video : bool
        Also write the open-loop video.
    progress : bool, optional
        Progress bars (default: on a terminal).
    controller : hla_mj.experiments.experiment.Controller, optional
        The flight control system for the closed-loop run. Without one (until
        issue 7), the closed-loop run is skipped and said so, never imitated.

    Returns
    -------
    dict
        ``open_loop``: :func:`oscillation_metrics` of theta after the gust
        (``period_s``, ``damping_ratio``, ``peak_abs_delta`` deg, ...) and the
        run time; ``closed_loop``: the same, with the closed-to-open peak ratio;
        ``figure``: the PNG.
    """
    from hla_mj.experiments.experiment import run_experiment
    out = Path(out)
    res_o = run_experiment(open_loop if open_loop is not None else fig8_table(False), out / "open_loop",
                           video=video, progress=progress)
    gust_end = 5.0
    rec = res_o.recording
    m_o = oscillation_metrics(rec["t_s"], rec["theta_deg"], t_from=gust_end)
    result = {"open_loop": {**m_o, "wall_time_s": res_o.summary["wall_time_s"],
                            "stop_reason": res_o.stop_reason}}
    res_c = run_experiment(closed_loop if closed_loop is not None else fig8_table(True),
                           out / "closed_loop", controller=controller, progress=progress)
    closed = res_c.recording
    m_c = oscillation_metrics(closed["t_s"], closed["theta_deg"], t_from=gust_end)
    result["closed_loop"] = {**m_c, "wall_time_s": res_c.summary["wall_time_s"],
                             "peak_ratio_closed_to_open": m_c["peak_abs_delta"] / m_o["peak_abs_delta"]}
    note = (f"open loop: theta peak {m_o['peak_abs_delta']:.2f} deg, pitch period "
            + (f"{m_o['period_s']:.1f} s, damping ratio {m_o['damping_ratio']:.2f}"
               if m_o["period_s"] else "n/a"))
    result["figure"] = str(fig8_overlay(rec, closed, out / "fig8.png", note=note))
    return result
