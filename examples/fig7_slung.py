"""Reproduce the paper's Fig. 7c and 7d: the slung vehicle's pitch attitude after surge steps.

The vehicle with its slung payload is trimmed at 44 ft/s and the surge
command stepped by 0.2 deg (Fig. 7c) and 10 deg (Fig. 7d), controls
otherwise fixed. The 6-DOF nonlinear response (MuJoCo, RK4) is compared
with the decoupled 3-DOF linear model (hull u, w, q, theta with the
payload's longitudinal states) and with the full coupled linear model. The
paper: "During the first 15 s, the comparison is good, with the large
command response exhibiting some nonlinearity ... Thereafter, the response
of the linearized system diverges from the nonlinear system. This
divergence was traced to the coupling between longitudinal and the
lateral-directional degrees of freedom". For the large step the lateral
states (hull v, p, r, phi, psi and the payload's y, phi, psi) are drawn too,
nonlinear and full linear.

Usage::

    python examples/fig7_slung.py [out_dir] [vehicle.toml] [--quick]

Writes ``fig7_slung.png`` (theta, both steps) and ``fig7_slung_lateral.png``
into ``out/`` (current folder) by default and prints the comparison (about a
minute: two 60-s nonlinear runs; ``--quick``: 5 s each, a smoke test).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hla_mj import load_vehicle
from hla_mj.paper.fig7 import fig7_comparison
from hla_mj.paper.fig7 import plot_fig7

STEPS_DEG = (0.2, 10.0)
LATERAL = ("v", "p", "r", "phi", "psi", "y_p", "phi_p", "psi_p")
_UNIT = {"v": "ft/s", "p": "deg/s", "r": "deg/s", "phi": "deg", "psi": "deg", "y_p": "ft",
         "phi_p": "deg", "psi_p": "deg"}
_LABEL = {"v": "hull v", "p": "hull p", "r": "hull r", "phi": "hull phi", "psi": "hull psi",
          "y_p": "payload y rel. hull", "phi_p": "payload phi", "psi_p": "payload psi"}


def summary(res, window_s: float = 15.0) -> dict:
    """Errors of the decoupled linear theta within and after the first ``window_s`` s, and
    the lateral states' largest excursions (nonlinear and full linear), per step."""
    t = res.t_s
    early = t <= window_s
    out = {}
    for s in res.steps_deg:
        nl, li = res.theta_nonlinear_deg[s], res.theta_linear_deg[s]
        e = li - nl
        pk_e = float(np.max(np.abs(nl[early])))
        pk = float(np.max(np.abs(nl)))
        d = {"first_window_max_error_deg": float(np.max(np.abs(e[early]))),
             "first_window_peak_deg": pk_e,
             "first_window_relative_error": float(np.max(np.abs(e[early])) / pk_e) if pk_e else None,
             "whole_run_max_error_deg": float(np.max(np.abs(e))),
             "whole_run_peak_deg": pk,
             "theta_end_nonlinear_deg": float(nl[-1]), "theta_end_linear_deg": float(li[-1])}
        if s in res.extra_nonlinear:
            d["lateral_peak_nonlinear"] = {f"{k}_{_UNIT[k]}": float(np.max(np.abs(v)))
                                           for k, v in res.extra_nonlinear[s].items()}
            d["lateral_peak_linear_full"] = {f"{k}_{_UNIT[k]}": float(np.max(np.abs(v)))
                                             for k, v in res.extra_linear_full[s].items()}
        out[s] = d
    return out


def plot_lateral(res, step: float, path: Path) -> Path:
    """The lateral states after the surge step ``step``: nonlinear against full linear."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5), sharex=True)
    for ax, k in zip(axes.ravel(), LATERAL):
        ax.plot(res.t_s, res.extra_nonlinear[step][k], "k-", label="6-DOF nonlinear")
        ax.plot(res.t_s, res.extra_linear_full[step][k], "b:", label="6-DOF linear (coupled)")
        ax.axvline(15.0, color="0.6", lw=0.6)
        ax.set_title(f"{_LABEL[k]}, {_UNIT[k]}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time, s")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Fig. 7d (model): lateral states after a {step:g} deg surge step, slung, "
                 f"{res.speed_ft_s:g} ft/s (the decoupled longitudinal model has none)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    argv = [a for a in argv if a != "--quick"]
    out = Path(argv[1]) if len(argv) > 1 else Path("out")
    out.mkdir(parents=True, exist_ok=True)
    vehicle = load_vehicle(argv[2]) if len(argv) > 2 else None
    res = fig7_comparison(STEPS_DEG, config="slung", duration_s=5.0 if quick else 60.0, vehicle=vehicle,
                          extra_states=LATERAL)
    p1 = plot_fig7(res, out / "fig7_slung.png")
    p2 = plot_lateral(res, STEPS_DEG[-1], out / "fig7_slung_lateral.png")
    print(f"wrote {p1}\nwrote {p2}")
    for s, d in summary(res).items():
        print(f"surge step {s:g} deg:")
        for k, v in d.items():
            if isinstance(v, dict):
                print(f"  {k}: " + ", ".join(f"{a} {b:.3g}" for a, b in v.items()))
            else:
                print(f"  {k}: {v:.4g}" if isinstance(v, float) else f"  {k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
