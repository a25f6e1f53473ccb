"""Fig. 7: pitch attitude after surge-command steps, the nonlinear 6-DOF run against the
decoupled and the full linear models; the comparison and its figure.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from hla_mj.core import units
from hla_mj.core.plotting import pyplot, save_figure

__all__ = ["Fig7Result", "fig7_comparison", "plot_fig7", "make_fig7"]


# --------------------------------------------------------------------------- Fig. 7
@dataclass
class Fig7Result:
    """Pitch attitude after surge-command steps: nonlinear against decoupled linear."""
    config: str
    speed_ft_s: float
    t_s: np.ndarray
    steps_deg: tuple
    theta_nonlinear_deg: dict     #: step -> (nt,) change of theta, deg
    theta_linear_deg: dict        #: step -> (nt,) decoupled 3-DOF longitudinal model
    theta_linear_full_deg: dict   #: step -> (nt,) full coupled linear model
    errors: dict                  #: step -> error measures
    #: step -> {state: (nt,)} changes of the ``extra_states`` (paper units: ft/s, deg/s,
    #: deg, ft), nonlinear and full coupled linear (empty unless asked for)
    extra_nonlinear: dict = field(default_factory=dict)
    extra_linear_full: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"config": self.config, "speed_ft_s": self.speed_ft_s, "steps_deg": list(self.steps_deg),
                "duration_s": float(self.t_s[-1]), "errors": self.errors}


def fig7_comparison(steps_deg: Sequence[float] = (0.16, 2.0), *, config: str = "unloaded",
                    speed_ft_s: float = 44.0, duration_s: float = 60.0, sample_s: float = 0.1,
                    vehicle=None, extra_states: Sequence[str] = ()) -> Fig7Result:
    """The paper's Fig. 7: theta after a surge-command step, nonlinear and linear.

    The nonlinear response is :meth:`Airship.step` (the model's integrator,
    RK4) from the trimmed state with the surge command stepped at t = 0; the
    linear ones are ``control.forced_response`` of the decoupled 3-DOF
    longitudinal model (u, w, q, theta) and, for reference, of the full
    coupled model, both from the same trim.

    ``extra_states`` (names of :mod:`hla_mj.analysis.linearize` states, e.g. the
    lateral ``v``, ``phi``, ``psi``, ``y_p``, ``phi_p``) are recorded too,
    nonlinear (through :func:`hla_mj.analysis.linearize.state_map`) and full coupled
    linear, as changes from the trim in paper units.

    Returns
    -------
    Fig7Result
        ``errors[step]``: ``max_abs_error_deg`` (decoupled linear minus
        nonlinear), ``peak_nonlinear_deg`` (largest |change of theta|),
        ``relative_error`` (their ratio), ``rms_error_deg``, and the same
        for the full linear model (``..._full``).
    """
    import control

    from hla_mj.analysis.linearize import linearize
    from hla_mj.analysis.trim import trim
    from hla_mj.simulation.airship import Airship
    ship = Airship(vehicle, config=config)
    try:
        op = trim(ship, speed=speed_ft_s * units.FT, check_limits=False)
        lin = linearize(op, ship, states="flight")
        dt = ship.model.opt.timestep
        n_sub = max(1, int(round(sample_s / dt)))
        nt = int(round(duration_s / (n_sub * dt))) + 1
        t = np.arange(nt) * n_sub * dt
        lon = lin.longitudinal(inputs=("cmd_surge",), outputs=("theta",))
        full = lin.system(lin.states, ("cmd_surge",), ("theta",))
        extra = tuple(extra_states)
        if extra:
            from hla_mj.analysis.linear_model import _PAPER_SCALE, STATE_UNITS
            from hla_mj.analysis.linearize import state_map
            ix = [lin.all_states.index(s) for s in extra]
            scale = np.array([_PAPER_SCALE[STATE_UNITS[s]] for s in extra])
            full_x = lin.system(lin.states, ("cmd_surge",), extra)
        nl, li, lf, err, xnl, xlf = {}, {}, {}, {}, {}, {}
        for step in steps_deg:
            op.apply(ship)
            th0 = ship.flight_state()["theta_deg"]
            ship.data.ctrl[0] = op.ctrl[0] + step * units.DEG
            ship.forward()
            th = np.empty(nt)
            th[0] = 0.0
            if extra:
                x0 = state_map(ship, ship.data.qpos, ship.data.qvel)[ix]
                xs = np.zeros((nt, len(extra)))
            for k in range(1, nt):
                ship.step(n_sub)
                th[k] = ship.flight_state()["theta_deg"] - th0
                if extra:
                    xs[k] = state_map(ship, ship.data.qpos, ship.data.qvel)[ix] - x0
            U = np.full(nt, step * units.DEG)
            y = np.squeeze(control.forced_response(lon, T=t, U=U).outputs) / units.DEG
            yf = np.squeeze(control.forced_response(full, T=t, U=U).outputs) / units.DEG
            nl[step], li[step], lf[step] = th, y, yf
            if extra:
                yx = np.atleast_2d(control.forced_response(full_x, T=t, U=U).outputs)
                xnl[step] = {s: xs[:, j] * scale[j] for j, s in enumerate(extra)}
                xlf[step] = {s: yx[j] * scale[j] for j, s in enumerate(extra)}
            peak = float(np.max(np.abs(th)))
            e, ef = y - th, yf - th
            err[step] = {"max_abs_error_deg": float(np.max(np.abs(e))), "peak_nonlinear_deg": peak,
                         "relative_error": float(np.max(np.abs(e)) / peak) if peak > 0 else None,
                         "rms_error_deg": float(np.sqrt(np.mean(e ** 2))),
                         "max_abs_error_full_deg": float(np.max(np.abs(ef))),
                         "relative_error_full": float(np.max(np.abs(ef)) / peak) if peak > 0 else None}
        return Fig7Result(config, float(speed_ft_s), t, tuple(steps_deg), nl, li, lf, err, xnl, xlf)
    finally:
        ship.close()



def plot_fig7(result, path: str | Path) -> Path:
    """Fig. 7: theta after surge-command steps, nonlinear 6-DOF against linear models."""
    plt = pyplot()
    n = len(result.steps_deg)
    fig, axes = plt.subplots(1, n, figsize=(6 * n, 4.5), squeeze=False)
    for ax, step in zip(axes[0], result.steps_deg):
        t = result.t_s
        e = result.errors[step]
        ax.plot(t, result.theta_nonlinear_deg[step], "k-", label="6-DOF nonlinear")
        ax.plot(t, result.theta_linear_deg[step], "r--", label="3-DOF decoupled linear")
        ax.plot(t, result.theta_linear_full_deg[step], "b:", label="6-DOF linear (coupled)")
        ax.set_xlabel("time, s")
        ax.set_ylabel("change of theta, deg")
        ax.set_title(f"surge step {step:g} deg: max error {e['max_abs_error_deg']:.3g} deg "
                     f"({100 * (e['relative_error'] or 0):.1f} % of peak)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(plt, fig, path, dpi=120,
                       suptitle=f"Fig. 7: {result.config} vehicle, {result.speed_ft_s:g} ft/s, open loop (model)")


def make_fig7(path: str | Path, steps_deg=(0.16, 2.0), duration_s: float = 60.0, vehicle=None):
    """Run the Fig. 7 comparison and draw it; returns (path, result)."""
    from hla_mj.paper.fig7 import fig7_comparison
    res = fig7_comparison(steps_deg, duration_s=duration_s, vehicle=vehicle)
    return plot_fig7(res, path), res
