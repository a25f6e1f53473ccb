"""Interference survey of a vehicle at its trims (issue 27; beyond the paper).

What the interference models (:mod:`hla_mj.forces.rotor_wake`,
:mod:`hla_mj.forces.hull_flow`) give at the vehicle's own trimmed operating
points, before they are part of the simulation's step:

* each rotor's wake: its download on the hull's top, on the container's top,
  the wake velocity at the tail panels and at the other rotors' hubs, and
  where the wake passes the tail station as the speed grows;
* the hull's potential flow at every rotor and propeller hub and tail panel;
* the rotors' power at the trim's thrusts with both (each rotor's hub
  velocity changed by the hull's flow and the other rotors' wakes, its
  collective re-solved for the same thrust): a first-order estimate of the
  power change, not a re-trim of the vehicle.

Everything in SI; :func:`survey_table` gives paper units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hla_mj.core import units
from hla_mj.forces import rotor_wake as rw
from hla_mj.forces.hull_flow import hull_flow_of_profile, influence_matrices
from hla_mj.forces.rotor import rotor_forces, trim_collective

__all__ = ["InterferencePoint", "hull_flow_of", "survey", "survey_table", "tail_passage", "LPU_PLAN",
           "lpu_plan_elements"]

# LPU_PLAN and lpu_plan_elements live with the wake model (hla_mj.forces.rotor_wake), which
# the compiled step's download uses too; re-exported here.
LPU_PLAN, lpu_plan_elements = rw.LPU_PLAN, rw.lpu_plan_elements


def hull_flow_of(vehicle):
    """The solved potential flow of the vehicle's hull profile (cached per profile)."""
    return hull_flow_of_profile(vehicle.hull_length, vehicle.hull_diameter, vehicle.hull_profile_exponent)


@dataclass
class InterferencePoint:
    """The survey at one trimmed speed (SI; per rotor arrays (4,))."""
    speed: float
    rotor_thrust: np.ndarray
    induced_velocity: np.ndarray
    hull_download: np.ndarray          #: N, each rotor's wake on the hull top
    container_download: np.ndarray     #: N, on the container's top (0 unloaded)
    lpu_download: np.ndarray           #: N, each rotor's wake on its own nacelle and outrigger
    tail_wake_velocity: np.ndarray     #: (4, 2) m/s at each tail panel a.c.
    hub_wake_velocity: np.ndarray      #: (4,) m/s at each hub from the other rotors
    hull_flow_at_hubs: np.ndarray      #: (4, 3) m/s, the hull's perturbation at the rotor hubs
    hull_flow_at_tail: np.ndarray      #: (2, 3) m/s at the tail panels' a.c.
    tail_passage_depth: np.ndarray     #: (4,) m, the wake centre's depth below the tail a.c. there
    rotor_power: np.ndarray            #: W, at the trim
    rotor_power_interference: np.ndarray  #: W, same thrust, with the wakes and the hull flow


def tail_passage(hub, v_rel, v_i, radius, x_tail, max_depth=400.0):
    """Depth (m) below the hub at which the wake centre reaches the station ``x_tail``, or
    nan if it does not within ``max_depth`` (bisection on :func:`wake_centre`)."""
    def dx(z):
        return hub[0] + rw.wake_centre(z, v_rel[0], v_rel[1], v_rel[2], v_i, radius)[0] - x_tail
    if dx(1e-3) * dx(max_depth) > 0.0:
        return math.nan
    lo, hi = 1e-3, max_depth
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if dx(lo) * dx(mid) <= 0.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def survey(vehicle, op, flow=None, download_cd=None) -> InterferencePoint:
    """The interference survey at a trimmed operating point ``op`` of ``vehicle``.

    ``download_cd``: the drag coefficient of the hull's and the container's top
    in the wake (default: the hull's cross-flow ``eta C_dc`` of [hull_aero],
    the coefficient its strips use).
    """
    rp = vehicle.components["rotor"]
    tail = vehicle.components["tail"]
    hubs = vehicle.lpu.rotor_hub_b
    rho = vehicle.rho
    R = rp.radius
    if flow is None:
        flow = hull_flow_of(vehicle)
    ha = vehicle.toml.get("hull_aero", {})
    cd = download_cd if download_cd is not None else \
        float(ha.get("crossflow_drag_coefficient", 1.2)) * float(ha.get("crossflow_efficiency", 1.0))
    V = op.condition.speed
    th = op.condition.theta
    v_rel = np.array([V * math.cos(th), 0.0, V * math.sin(th)])   # level flight, body axes
    ctrl = op.controls.reshape(4, 4)
    d = vehicle.lpu.rotor_direction
    T = op.rotor_thrust
    loads = rotor_forces(rp, np.tile(v_rel, (4, 1)), np.zeros(3), ctrl[:, 0], ctrl[:, 1], ctrl[:, 2],
                         d, rho)
    v_i = loads.induced_inflow_ratio * rp.tip_speed
    ex, ey, ez, ea = rw.hull_top_elements(vehicle.hull_length, vehicle.hull_diameter,
                                          vehicle.hull_profile_exponent)
    buf = np.empty_like(ex)
    hull_dl = np.array([rw.download_on_elements(ex, ey, ez, ea, cd, rho, *hubs[i], *v_rel, v_i[i], R, buf)
                        for i in range(4)])
    if op.config in ("slung", "loaded") and vehicle.payload is not None:
        p = vehicle.payload
        cx, cy, cz = p.cg_b
        Lc, Wc, Hc = p.size
        nx, ny = 10, 4
        px = cx + (np.arange(nx) + 0.5) / nx * Lc - 0.5 * Lc
        py = cy + (np.arange(ny) + 0.5) / ny * Wc - 0.5 * Wc
        PX, PY = np.meshgrid(px, py, indexing="ij")
        PX, PY = PX.ravel(), PY.ravel()
        PZ = np.full(PX.shape, cz - 0.5 * Hc)
        PA = np.full(PX.shape, Lc * Wc / PX.size)
        b2 = np.empty_like(PX)
        cdl = float(vehicle.toml["payload"]["aero"].get("vertical_drag_coefficient", 1.2))
        cont = np.array([rw.download_on_elements(PX, PY, PZ, PA, cdl, rho, *hubs[i], *v_rel, v_i[i], R, b2)
                         for i in range(4)])
    else:
        cont = np.zeros(4)
    lpu_dl = np.zeros(4)
    for i in range(4):
        X, Y, Z, A = lpu_plan_elements(vehicle, i)
        lpu_dl[i] = rw.download_on_elements(X, Y, Z, A, LPU_PLAN["cd"], rho, *hubs[i], *v_rel, v_i[i], R,
                                            np.empty_like(X))
    tail_w = np.array([[rw.wake_velocity_at(*tail.position_b[k], *hubs[i], *v_rel, v_i[i], R)
                        for k in range(2)] for i in range(4)])
    hub_w = np.array([sum(rw.wake_velocity_at(*hubs[i], *hubs[j], *v_rel, v_i[j], R)
                          for j in range(4) if j != i) for i in range(4)])
    G_h = influence_matrices(flow, hubs)
    G_t = influence_matrices(flow, tail.position_b)
    u_h = G_h @ (-v_rel)
    u_t = G_t @ (-v_rel)
    depth = np.array([tail_passage(hubs[i], v_rel, v_i[i], R, tail.ac_x) for i in range(4)])
    tail_depth = depth + hubs[:, 2] - tail.position_b[0, 2]
    # power at the same thrust with the hub's velocity changed: v_rel_hub = v_rel - u (the air
    # moves by u more), and the other wakes' downwash w adds to the hub's climb-like inflow
    v_int = np.tile(v_rel, (4, 1)) - u_h
    v_int[:, 2] -= hub_w
    _, l_int = trim_collective(rp, T, rho, v_int, np.zeros(3), ctrl[:, 1], ctrl[:, 2], d)
    return InterferencePoint(speed=V, rotor_thrust=T, induced_velocity=v_i, hull_download=hull_dl,
                             container_download=cont, lpu_download=lpu_dl, tail_wake_velocity=tail_w,
                             hub_wake_velocity=hub_w, hull_flow_at_hubs=u_h, hull_flow_at_tail=u_t,
                             tail_passage_depth=tail_depth, rotor_power=loads.power,
                             rotor_power_interference=l_int.power)


def survey_table(points) -> list[dict]:
    """Rows in paper units (ft/s, lb, hp, ft) of a list of :class:`InterferencePoint`."""
    ft, lb, hp = units.FT, units.LBF, units.HP
    rows = []
    for p in points:
        T = float(p.rotor_thrust.sum())
        dl = float(p.hull_download.sum() + p.container_download.sum())
        rows.append({
            "speed_ft_s": p.speed / ft,
            "rotor_thrust_lb": T / lb,
            "induced_velocity_ft_s": float(p.induced_velocity.mean()) / ft,
            "hull_download_lb": float(p.hull_download.sum()) / lb,
            "container_download_lb": float(p.container_download.sum()) / lb,
            "lpu_download_lb": float(p.lpu_download.sum()) / lb,
            "lpu_download_pct_thrust": 100.0 * float(p.lpu_download.sum()) / T if T > 0 else math.nan,
            "download_pct_thrust": 100.0 * dl / T if T > 0 else math.nan,
            "tail_wake_velocity_max_ft_s": float(p.tail_wake_velocity.max()) / ft,
            "hub_wake_velocity_ft_s": (p.hub_wake_velocity / ft).round(2).tolist(),
            "hull_flow_at_front_hubs_ft_s": (p.hull_flow_at_hubs[0] / ft).round(2).tolist(),
            "hull_flow_at_rear_hubs_ft_s": (p.hull_flow_at_hubs[3] / ft).round(2).tolist(),
            "hull_flow_at_tail_ft_s": (p.hull_flow_at_tail[0] / ft).round(2).tolist(),
            "wake_below_tail_ft": (p.tail_passage_depth / ft).round(1).tolist(),
            "rotor_power_hp": float(p.rotor_power.sum()) / hp,
            "rotor_power_interference_hp": float(p.rotor_power_interference.sum()) / hp,
        })
    return rows
