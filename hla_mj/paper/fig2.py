"""The paper's Fig. 2: quasi-steady hull and tail loads of the example vehicle.

"Samples of simulated forces and moments": a) Z (Y) force, b) static
pitching (yawing) moment about the c.v., c) static rolling moment due to
sideslip, d) hull-alone damping moment, at 50 ft/s. The hull's moment is
the inviscid Munk moment (:func:`hla_mj.forces.added_mass.kirchhoff_velocity_terms`)
plus the viscous model (:func:`hla_mj.forces.hull.hull_forces`), the tail's
the two panels' forces about the c.v.

:func:`fig2_data` computes the curves (paper units), :func:`make_fig2`
draws them into a PNG (headless).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hla_mj.core.units import DEG, FT, FT3, FT_LBF, LBF, SLUG_FT3
from hla_mj.forces.added_mass import kirchhoff_velocity_terms, spheroid_added_mass
from hla_mj.forces.hull import HullAeroParams, hull_forces
from hla_mj.forces.tail import TailParams, tail_loads_about_cv

__all__ = ["AeroSetup", "aero_setup", "fig2_data", "make_fig2", "FIG2_SPEED_FT_S"]

FIG2_SPEED_FT_S = 50.0          #: the paper's Fig. 2 flight speed


@dataclass(frozen=True)
class AeroSetup:
    """What Fig. 2 needs of a vehicle: SI parameters and air density."""

    hull: HullAeroParams
    tail: TailParams
    added_mass_diag: np.ndarray   #: (6,) kg, kg m^2
    rho: float                    #: kg/m^3


def aero_setup(vehicle_toml_path: str | Path | None = None) -> AeroSetup:
    """Read the hull, tail and added-mass parameters of a vehicle file (default: the
    installed built-in BQR), resolved as :func:`hla_mj.vehicle.definition.load_vehicle`
    resolves it (``extends`` followed, derived values filled in)."""
    from hla_mj.vehicle.definition import load_vehicle
    raw: dict[str, Any] = dict(load_vehicle(vehicle_toml_path).toml)
    hull = HullAeroParams.from_toml(raw["hull_aero"], raw["hull"], raw["added_mass"])
    tail = TailParams.from_toml(raw["tail"], hull_section=raw["hull"])
    rho = float(raw["environment"]["air_density_slug_ft3"]) * SLUG_FT3
    am = raw["added_mass"]
    diag = spheroid_added_mass(hull.length, hull.diameter, float(raw["hull"]["volume_ft3"]) * FT3,
                               rho, (am.get("axial_factor", 1.0), am.get("transverse_factor", 1.0),
                                     am.get("rotational_factor", 1.0)))["diag"]
    return AeroSetup(hull=hull, tail=tail, added_mass_diag=np.asarray(diag), rho=rho)


def hull_total_loads(s: AeroSetup, v_b: np.ndarray, omega_b: np.ndarray):
    """Hull force (N) and moment (N m) about the c.v.: Kirchhoff velocity terms + viscous."""
    fk, mk = kirchhoff_velocity_terms(s.added_mass_diag, v_b, omega_b)
    fv, mv = hull_forces(s.hull, v_b, omega_b, s.rho)
    return fk + fv, mk + mv


def fig2_data(setup: AeroSetup | None = None, speed_ft_s: float = FIG2_SPEED_FT_S,
              n: int = 361, rates_deg_s: np.ndarray | None = None,
              damping_alphas_deg=(0.0, 10.0, 20.0, 30.0)) -> dict:
    """Curves of Fig. 2 in paper units (deg, lb, ft lb, deg/s).

    Returns
    -------
    dict
        ``alpha_deg`` (n,); ``z_hull``, ``z_tail``, ``z_total`` (lb);
        ``m_hull``, ``m_hull_munk``, ``m_tail``, ``m_total`` (ft lb);
        ``beta_deg`` (n,), ``l_tail`` (ft lb) rolling moment, ``n_total``
        (ft lb) yawing moment; ``q_deg_s`` (m,), ``damping`` dict alpha ->
        hull pitching moment (ft lb) vs q.
    """
    s = setup or aero_setup()
    V = speed_ft_s * FT
    a = np.linspace(-90.0, 90.0, n)
    ar = a * DEG
    zero = np.zeros((n, 3))
    v_pitch = V * np.stack([np.cos(ar), np.zeros(n), np.sin(ar)], -1)
    v_yaw = V * np.stack([np.cos(ar), np.sin(ar), np.zeros(n)], -1)
    fh, mh = hull_total_loads(s, v_pitch, zero)
    _, mk = kirchhoff_velocity_terms(s.added_mass_diag, v_pitch, zero)
    ft, mt = tail_loads_about_cv(s.tail, v_pitch, zero, s.rho)
    _, mty = tail_loads_about_cv(s.tail, v_yaw, zero, s.rho)
    _, mhy = hull_total_loads(s, v_yaw, zero)
    q = np.linspace(-12.0, 12.0, 97) if rates_deg_s is None else np.asarray(rates_deg_s, float)
    damping = {}
    for al in damping_alphas_deg:
        vb = V * np.array([np.cos(al * DEG), 0.0, np.sin(al * DEG)])
        om = np.stack([np.zeros_like(q), q * DEG, np.zeros_like(q)], -1)
        _, md = hull_total_loads(s, np.broadcast_to(vb, om.shape), om)
        damping[float(al)] = md[:, 1] / FT_LBF
    return {
        "speed_ft_s": speed_ft_s, "alpha_deg": a,
        "z_hull": fh[:, 2] / LBF, "z_tail": ft[:, 2] / LBF, "z_total": (fh + ft)[:, 2] / LBF,
        "m_hull": mh[:, 1] / FT_LBF, "m_hull_munk": mk[:, 1] / FT_LBF,
        "m_tail": mt[:, 1] / FT_LBF, "m_total": (mh + mt)[:, 1] / FT_LBF,
        "beta_deg": a, "l_tail": mty[:, 0] / FT_LBF, "n_total": (mhy + mty)[:, 2] / FT_LBF,
        "q_deg_s": q, "damping": damping,
        "alpha_1_deg": s.tail.alpha_1 / DEG, "alpha_2_deg": s.tail.alpha_2 / DEG,
    }


def make_fig2(path: str | Path = "examples/out/fig2.png", vehicle_toml_path: str | Path | None = None,
              data: dict | None = None) -> Path:
    """Draw Fig. 2 (four panels) into a PNG and return its path."""
    from hla_mj.core.plotting import pyplot, save_figure
    plt = pyplot()

    d = data or fig2_data(aero_setup(vehicle_toml_path))
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    a, a1, a2 = d["alpha_deg"], d["alpha_1_deg"], d["alpha_2_deg"]

    def marks(axx):
        for x in (-a2, -a1, a1, a2):
            axx.axvline(x, color="0.8", lw=0.8, ls=":", zorder=0)
        axx.axhline(0.0, color="0.6", lw=0.6)
        axx.axvline(0.0, color="0.6", lw=0.6)
        axx.grid(alpha=0.3)

    x = ax[0, 0]
    x.plot(a, d["z_hull"] / 1e3, label="hull")
    x.plot(a, d["z_tail"] / 1e3, label="tail")
    x.plot(a, d["z_total"] / 1e3, "k", lw=1.6, label="total")
    x.set(xlabel="alpha (beta), deg", ylabel="Z (Y) force, 1000 lb", title="a) Z (Y) force")
    marks(x)
    x.legend()

    x = ax[0, 1]
    x.plot(a, d["m_hull"] / 1e6, label="hull (Munk + viscous)")
    x.plot(a, d["m_hull_munk"] / 1e6, ls="--", color="C0", lw=0.8, label="hull, Munk only")
    x.plot(a, d["m_tail"] / 1e6, label="tail")
    x.plot(a, d["m_total"] / 1e6, "k", lw=1.6, label="total")
    x.set(xlabel="alpha (beta), deg", ylabel="M (N), 10^6 ft lb",
          title="b) static pitching (yawing) moment about c.v.")
    marks(x)
    x.legend(fontsize=8)

    x = ax[1, 0]
    x.plot(d["beta_deg"], d["l_tail"] / 1e6, "C1", label="tail (vee)")
    x.set(xlabel="beta, deg", ylabel="L, 10^6 ft lb", title="c) static rolling moment")
    marks(x)
    x.legend()

    x = ax[1, 1]
    for al, m in d["damping"].items():
        x.plot(d["q_deg_s"], m / 1e6, label=f"alpha = {al:g} deg")
    x.axhline(0.0, color="0.6", lw=0.6)
    x.axvline(0.0, color="0.6", lw=0.6)
    x.grid(alpha=0.3)
    x.set(xlabel="q (r), deg/s", ylabel="M (N), 10^6 ft lb", title="d) damping moment, hull alone")
    x.legend(fontsize=8)

    return save_figure(plt, fig, path, dpi=110,
                       suptitle=f"Quasi-steady aerodynamics of the example BQR at {d['speed_ft_s']:g} ft/s "
                                "(cf. the paper's Fig. 2)")
