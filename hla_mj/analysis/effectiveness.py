"""Control effectiveness: body accelerations per unit mixer command.

At an operating point, the derivative of the vehicle c.g.'s body-axis
linear accelerations (du/dt, dv/dt, dw/dt) and of the angular accelerations
(dp/dt, dq/dt, dr/dt) with respect to each of the six mixer commands, by
centred differences of MuJoCo's own accelerations (the added mass included,
as everywhere).
"""
from __future__ import annotations

import mujoco
import numpy as np

from hla_mj.core import units
from hla_mj.forces.mixer import COMMANDS
from hla_mj.simulation.airship import Airship

__all__ = ["control_effectiveness", "effectiveness_summary", "cross_coupling", "AXES"]

#: Output axes, in the order of :data:`hla_mj.forces.mixer.COMMANDS` (surge->u, ...).
AXES = ("u", "v", "w", "p", "q", "r")
_FLIP = np.array([1.0, -1.0, -1.0])


def _body_accel(ship: Airship) -> np.ndarray:
    d = ship.data
    a = ship.hull_dof
    R = d.xmat[ship.hull_id].reshape(3, 3)
    w = d.qvel[a + 3:a + 6]
    al = d.qacc[a + 3:a + 6]
    r = ship.cg_flu
    lin = R.T @ d.qacc[a:a + 3] + np.cross(al, r) + np.cross(w, np.cross(w, r))
    return np.concatenate([lin * _FLIP, al * _FLIP])


def _wrench_cg(ship: Airship) -> np.ndarray:
    """Total model force and moment about the vehicle c.g. (paper axes), added mass excluded."""
    L = ship.loads
    r = ship.points_b - ship.cg_flu * _FLIP
    F = L.force_b.sum(0)
    M = (np.cross(r, L.force_b) + L.moment_b).sum(0)
    return np.concatenate([F, M])


def control_effectiveness(ship: Airship, eps: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """Body accelerations per rad of command, coupled and decoupled.

    Returns
    -------
    E : ndarray (6, 6)
        MuJoCo's accelerations of the vehicle c.g.: rows du/dt, dv/dt, dw/dt
        (m/s^2) and dp/dt, dq/dt, dr/dt (rad/s^2), paper body axes; columns
        surge, sway, heave, roll, pitch, yaw commands. It includes the
        dynamic coupling of a c.g. below the c.v. and of the added mass (a
        rolling moment also accelerates the c.g. sideways).
    E_decoupled : ndarray (6, 6)
        The commands' force and moment about the c.g. divided by the diagonal
        of the effective mass (mass plus added mass, inertia plus added
        inertia): the mixer's own cross-coupling, without the rigid-body one.

    The ship must be at its operating point (e.g. after ``OperatingPoint.apply``).
    """
    if not ship.hull_free:
        raise ValueError("control effectiveness needs a free hull (not payload-only)")
    d = ship.data
    E = np.zeros((6, 6))
    W = np.zeros((6, 6))
    c0 = d.ctrl[0:6].copy()
    try:
        for j in range(6):
            d.ctrl[j] = c0[j] + eps
            mujoco.mj_forward(ship.model, d)
            ap, wp = _body_accel(ship), _wrench_cg(ship)
            d.ctrl[j] = c0[j] - eps
            mujoco.mj_forward(ship.model, d)
            am, wm = _body_accel(ship), _wrench_cg(ship)
            d.ctrl[j] = c0[j]
            E[:, j] = (ap - am) / (2 * eps)
            W[:, j] = (wp - wm) / (2 * eps)
    finally:
        d.ctrl[0:6] = c0
        mujoco.mj_forward(ship.model, d)
    mp = ship.mass_properties()
    am_diag = np.asarray(ship.vehicle.added_mass["diag"])
    eff = np.concatenate([mp["mass"] + am_diag[:3], np.diag(mp["inertia_b"]) + am_diag[3:]])
    return E, W / eff[:, None]


def cross_coupling(E: np.ndarray) -> np.ndarray:
    """``ratio[i, j] = |E[i, j]| / |E[i, i]|``: command j's effect on axis i
    relative to axis i's own command (diagonal dominance: off-diagonals < 1)."""
    diag = np.abs(np.diag(E))
    return np.abs(E) / np.where(diag > 0, diag, np.inf)[:, None]


def effectiveness_summary(E: np.ndarray, E_decoupled: np.ndarray) -> dict:
    """Both matrices in paper units (per deg of command) with their coupling ratios."""
    # linear rows: m/s^2 per rad -> ft/s^2 per deg; angular rows: rad/s^2 per rad = deg/s^2 per deg
    conv = np.array([units.DEG / units.FT] * 3 + [1.0] * 3)[:, None]
    rows = [f"d{a}_dt_{u}" for a, u in zip(AXES, ["ft_s2_per_deg"] * 3 + ["deg_s2_per_deg"] * 3)]
    out = {"rows": rows, "columns": list(COMMANDS)}
    for key, M in (("acceleration", E), ("decoupled", E_decoupled)):
        r = cross_coupling(M)
        out[key] = {"matrix": (M * conv).tolist(), "cross_coupling_ratio": r.tolist(),
                    "max_cross_coupling_ratio": float(np.max(r - np.diag(np.diag(r))))}
    return out
