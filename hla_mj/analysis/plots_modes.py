"""Plots of the paper's Fig. 6 (mode migration with speed) and Fig. 7 (step responses).

:func:`plot_fig6` draws a :class:`hla_mj.analysis.sweep.SpeedSweep`, :func:`plot_fig7`
a :class:`hla_mj.paper.fig7.Fig7Result`, each into a PNG (headless, Agg).
:func:`make_fig6` and :func:`make_fig7` compute and draw in one call (for
``hla-mj reproduce``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hla_mj.core.plotting import annotate_apart, pyplot, save_figure

__all__ = ["plot_fig6", "make_fig6"]

_VEHICLE = ("surge", "heave", "pitch", "pitch 1", "pitch 2", "sway-yaw 1", "sway-yaw 2", "roll")
# one colour per root, distinct from every other (pitch 1 and 2 are the real pair the
# pitch oscillation splits into at speed: pink and brown, beside its red)
_COLOURS = {"surge": "tab:blue", "heave": "tab:orange", "pitch": "tab:red", "pitch 1": "tab:pink",
            "pitch 2": "tab:brown", "sway-yaw 1": "tab:green", "sway-yaw 2": "tab:olive", "roll": "tab:purple"}
_MARKERS = {"pitch 1": "^-", "pitch 2": "v-"}




def plot_fig6(sweep, path: str | Path) -> Path:
    """Fig. 6: roots of the unloaded vehicle against speed.

    Left: the s-plane, each named root's path, the oscillatory ones with the speed
    marked at their ends and at 60 ft/s, the real ones at their top speed (they all
    start near the origin at hover). Middle: 1/T of the real roots against speed.
    Right: zeta (left axis) and omega (right axis) of the pitch and roll pairs.
    """
    plt = pyplot()
    V = sweep.speeds_ft_s
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 5))
    labels = []
    for name in _VEHICLE:
        re, im = sweep.series(name, "re"), sweep.series(name, "im")
        ok = np.isfinite(re)
        if not ok.any():
            continue
        c = _COLOURS[name]
        ax.plot(re[ok], im[ok], _MARKERS.get(name, "o-"), ms=3, color=c, label=name)
        idx = np.flatnonzero(ok)
        if name in ("pitch", "roll"):
            ax.plot(re[ok], -im[ok], "o-", ms=3, color=c)
            # the ends and 60 ft/s
            for i in dict.fromkeys([int(idx[0]), *(int(i) for i in idx if V[i] == 60.0), int(idx[-1])]):
                labels.append((f"{V[i]:g}", (re[i], im[i]), c))
        else:
            # real roots all start near the origin at hover: the top speed only
            i = int(idx[-1])
            labels.append((f"{V[i]:g}", (re[i], 0.0), c))
    ax.axvline(0.0, color="k", lw=0.6)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("real part, 1/s")
    ax.set_ylabel("imaginary part, rad/s")
    ax.set_title("roots, speed in ft/s")
    ax.legend(fontsize=7)
    ax.margins(x=0.08, y=0.15)                 # room for the labels of the outermost roots
    for name in ("surge", "heave", "sway-yaw 1", "sway-yaw 2", "pitch 1", "pitch 2"):
        y = sweep.series(name, "inv_T_1_s")
        if np.isfinite(y).any():
            bx.plot(V, y, _MARKERS.get(name, "o-"), ms=3, color=_COLOURS[name], label=f"1/T {name}")
    bx.axhline(0.0, color="k", lw=0.6)
    bx.set_xlabel("speed, ft/s")
    bx.set_ylabel("1/T, 1/s (negative: divergent)")
    bx.set_title("real roots")
    bx.legend(fontsize=7)
    wx = cx.twinx()
    for name in ("pitch", "roll"):
        z, w = sweep.series(name, "zeta"), sweep.series(name, "omega_rad_s")
        cx.plot(V, z, "o-", ms=3, color=_COLOURS[name], label=f"zeta {name}")
        wx.plot(V, w, "s--", ms=3, color=_COLOURS[name], alpha=0.6, label=f"omega {name}")
    cx.axhline(0.0, color="k", lw=0.6)
    cx.set_xlabel("speed, ft/s")
    cx.set_ylabel("damping ratio zeta (solid)")
    wx.set_ylabel("natural frequency omega, rad/s (dashed)")
    wx.set_ylim(bottom=0.0)
    cx.set_title("oscillatory roots")
    h1, l1 = cx.get_legend_handles_labels()
    h2, l2 = wx.get_legend_handles_labels()
    cx.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower left")
    fig.suptitle(f"Fig. 6: migration of the {sweep.config} HLA's modes with speed (model)")
    annotate_apart(ax, labels)                 # after the layout: the boxes of the saved figure
    return save_figure(plt, fig, path, dpi=120,
                       suptitle=f"Fig. 6: migration of the {sweep.config} HLA's modes with speed (model)")




def make_fig6(path: str | Path, speeds_ft_s=tuple(range(0, 141, 10)), vehicle=None):
    """Compute the sweep and draw Fig. 6; returns (path, sweep)."""
    from hla_mj.analysis.sweep import speed_sweep
    sw = speed_sweep(speeds_ft_s, "unloaded", vehicle=vehicle)
    return plot_fig6(sw, path), sw


