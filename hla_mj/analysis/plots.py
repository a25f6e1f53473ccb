"""Figures of trimmed performance in the paper's style (Fig. 4 and Fig. 5)."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from hla_mj.core import units
from hla_mj.core.plotting import annotate_apart, pyplot, save_figure

__all__ = ["plot_power", "plot_crosswind"]



def _finish(plt, fig, ax, xlabel: str, ylabel: str, title: str, path: str, labels=()) -> None:
    """Labels, grid and legend in the paper's style, the point labels placed apart
    (``(text, (x, y), colour)``); write the PNG and close the figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    annotate_apart(ax, labels)
    save_figure(plt, fig, path)


def plot_power(curves: Sequence, path: str, title: str = "Power required for trimmed forward flight") -> None:
    """Fig. 4: total power against sea-level axial speed, with the headline speeds.

    The maximum speed is marked where it is reached: on the power-available line when
    power limits it, at the last trimmed point when a control limit does (the sweep's
    next point has no trim, so the curve itself stops short of it)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8))
    labels = []
    for pc in curves:
        v = pc.speeds / units.FT
        p = pc.power / units.HP
        line, = ax.plot(v, p, "-o", ms=3, label=f"{pc.config}")
        ok = np.isfinite(pc.power)
        for spd, mark, name in ((pc.max_range_speed, "^", "max range"),
                                (pc.max_endurance_speed, "v", "max endurance")):
            if np.isfinite(spd) and ok.any():
                y = np.interp(spd, pc.speeds[ok], pc.power[ok]) / units.HP
                ax.plot([spd / units.FT], [y], mark, color=line.get_color(), ms=8)
                labels.append((f"{name} {spd / units.FT:.0f}", (spd / units.FT, y), line.get_color()))
        vmax = pc.max_speed
        if np.isfinite(vmax):
            y = (pc.power_available if pc.max_speed_limited_by == "power" else pc.control_limit_power) / units.HP
            ax.axvline(vmax / units.FT, color=line.get_color(), ls=":", lw=1)
            ax.plot([vmax / units.FT], [y], "s", color=line.get_color(), ms=8)
            by = "power" if pc.max_speed_limited_by == "power" else "control limit"
            labels.append((f"V max {vmax / units.FT:.0f} ft/s ({by})", (vmax / units.FT, y), line.get_color()))
    if curves:
        ax.axhline(curves[0].power_available / units.HP, color="k", ls="--", lw=1,
                   label=f"power available {curves[0].power_available / units.HP:.0f} hp")
    _finish(plt, fig, ax, "axial speed, ft/s", "total power required, hp", title, path, labels)


def plot_crosswind(curves: Sequence, path: str,
                   title: str = "Trimming for hover in a steady crosswind") -> None:
    """Fig. 5: uniform lateral cyclic for zero-roll trim against crosswind speed."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8))
    labels = []
    for cc in curves:
        line, = ax.plot(cc.winds / units.FT, cc.lateral_cyclic / units.DEG, "-o", ms=3, label=cc.config)
        mc = cc.max_crosswind
        if np.isfinite(mc):
            ax.plot([mc / units.FT], [cc.limit / units.DEG], "s", color=line.get_color(), ms=8)
            labels.append((f"{mc / units.FT:.1f} ft/s", (mc / units.FT, cc.limit / units.DEG), line.get_color()))
    if curves:
        lim = curves[0].limit / units.DEG
        ax.axhline(lim, color="k", ls="--", lw=1, label=f"lateral cyclic limit {lim:g} deg")
        # The trims past the limit (limit lifted to trace the curve) grow far beyond it;
        # the axis shows twice the limit, the rest is off the chart.
        data = np.concatenate([c.lateral_cyclic / units.DEG for c in curves])
        data = data[np.isfinite(data)]
        lo = max(min(0.0, float(data.min())) if data.size else 0.0, -2.0 * lim)
        ax.set_ylim(lo - 0.05 * lim, 2.0 * lim)
    _finish(plt, fig, ax, "crosswind, ft/s", "uniform rotor lateral cyclic, deg", title, path, labels)
