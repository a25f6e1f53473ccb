"""Fig. 8: the unloaded vehicle at 44 ft/s meets a one-minus-cosine down-gust on the tail,
open loop against the flight control system; the overlay figure and its table.
"""
from __future__ import annotations

from pathlib import Path

from hla_mj.experiments.response import FIG8_CHANNELS, oscillation_metrics, plot_channels

__all__ = ["fig8_overlay", "fig8_table", "reproduce_fig8"]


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
    from hla_mj.experiments.runner import run_experiment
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
