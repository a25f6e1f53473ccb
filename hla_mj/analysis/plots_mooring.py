"""Plots of the moored ship against wind speed: mast load and attitude, moored modes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hla_mj.core.plotting import pyplot, save_figure

__all__ = ["plot_mast_load", "plot_moored_modes", "plot_yaw_hold"]


def plot_mast_load(sweep, path: str | Path) -> Path:
    """Mast load (downwind, crosswind, up, total; lb) and riding attitude (sideslip, pitch, roll; deg)
    of the riding equilibrium against wind speed (a :class:`~hla_mj.analysis.mooring.MooredSweep`)."""
    plt = pyplot()
    V = sweep.speeds_ft_s
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, c in (("total", "k"), ("downwind", "tab:blue"), ("crosswind", "tab:orange"), ("up", "tab:green")):
        ax.plot(V, sweep.series(k), "o-", color=c, label=k)
    h = sweep.series("downwind", "head")
    ax.plot(V, h, "s--", color="tab:blue", alpha=0.6, label="downwind, head to wind")
    ax.set_xlabel("wind speed, ft/s")
    ax.set_ylabel("mast load, lb (the ship's force on the masthead)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    for k, c in (("sideslip_deg", "tab:red"), ("theta_deg", "tab:blue"), ("phi_deg", "tab:purple")):
        bx.plot(V, sweep.series(k), "o-", color=c, label=k.replace("_deg", ""))
    bx.set_xlabel("wind speed, ft/s")
    bx.set_ylabel("riding attitude, deg")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    return save_figure(plt, fig, path, suptitle="Moored on the mast: riding equilibrium against wind speed")


def plot_moored_modes(sweep, path: str | Path) -> Path:
    """Moored modes against wind speed: real parts and frequencies at the riding equilibrium
    (solid) and at head to wind (dashed)."""
    plt = pyplot()
    V = sweep.speeds_ft_s
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    cols = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for which, ls in (("riding", "o-"), ("head", "s--")):
        for i, n in enumerate(sweep.mode_names(which)):
            re, im = sweep.mode_series(n, "re", which), sweep.mode_series(n, "im", which)
            n_pts = int(np.isfinite(np.asarray(re, dtype=float)).sum())
            if n_pts == 0:
                continue
            # a root named at one wind speed only (still air's two neutral weathervane roots,
            # under every other curve's first point) is drawn but kept out of the legend
            lab = f"{n} ({'riding' if which == 'riding' else 'head to wind'})" if n_pts > 1 else "_nolegend_"
            ax.plot(V, re, ls, color=cols[i % len(cols)], label=lab, alpha=1.0 if which == "riding" else 0.6)
            bx.plot(V, np.abs(im), ls, color=cols[i % len(cols)], label=lab,
                    alpha=1.0 if which == "riding" else 0.6)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("wind speed, ft/s")
    ax.set_ylabel("real part, 1/s (> 0 unstable)")
    bx.set_xlabel("wind speed, ft/s")
    bx.set_ylabel("damped frequency, rad/s")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    bx.grid(alpha=0.3)
    return save_figure(plt, fig, path, suptitle="Moored modes against wind speed (LPUs off)")


def plot_yaw_hold(runs: dict, path: str | Path, offset_deg: float | None = None) -> Path:
    """Heading and sideslip against time of moored runs started off head to wind
    (``runs``: label -> recording with ``t_s``, ``psi_deg``, ``beta_deg``), e.g. the yaw
    loop closed and open (``examples/experiments/mooring_yaw_hold.toml``)."""
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for (label, rec), c in zip(runs.items(), ("tab:blue", "tab:red", "tab:green", "tab:purple")):
        t = rec["t_s"]
        ax.plot(t, (np.asarray(rec["psi_deg"]) + 180.0) % 360.0 - 180.0, color=c, label=label)
        bx.plot(t, rec["beta_deg"], color=c, label=label)
    for x in (ax, bx):
        x.axhline(0.0, color="k", lw=0.8)
        x.set_xlabel("time, s")
        x.grid(alpha=0.3)
        x.legend(fontsize=8)
    if offset_deg is not None:
        ax.axhline(offset_deg, color="gray", ls=":", lw=0.8)
    ax.set_ylabel("heading from the wind's direction, deg")
    bx.set_ylabel("sideslip, deg")
    return save_figure(plt, fig, path, suptitle="Moored, LPUs holding: started off head to wind")
