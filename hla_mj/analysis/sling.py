"""Closed forms of the slung payload: statics and small oscillations under a held hull.

The payload hangs on four massless elastic cables (``[payload.sling]``:
hull points in hull axes from the c.v., payload points in payload axes from
its c.g., stiffness ``k`` and damping ``c`` each). This module gives what
follows from that geometry alone, without the MuJoCo model, so that the
model's results can be checked against it and the sling calibrated quickly
(:mod:`scripts.calibrate_sling`):

* **statics** (:func:`static_tensions`, :func:`static_stretch`): the
  tensions that hold the payload's weight at its pose, ``sum T_i e_i = -W``
  and ``sum r_i x T_i e_i = 0`` (``e_i`` the unit vector from payload point
  to hull point, ``r_i`` the payload point from the c.g.), and each
  cable's stretch ``T_i / k``;
* **vertical bounce** (:func:`vertical_stiffness`, :func:`bounce_frequency`):
  ``k_v = sum k cos^2(gamma_i)``, ``gamma_i`` the cable's angle to the
  vertical, and ``omega = sqrt(k_v / m_p)``;
* **pendulum modes in the rigid-cable limit** (:func:`longitudinal_pendulum`,
  :func:`lateral_pendulum`): longitudinally each fore or aft cable pair is a
  rigid link in the x-z plane from its hull point to its payload points, so
  the payload is the coupler of a four-bar linkage (parallel links: a
  translating pendulum, ``omega^2 = g / l``; a trapezoid: the payload pitches
  as it swings, solved exactly from the linkage's kinematics). Laterally,
  with an inverted vee fore and aft (each pair meets at one hull point), the
  payload can only rotate about the line through the two hull apexes: a
  compound pendulum ``omega^2 = m g (rho_z - (n . rho) n_z) / (n^T I n + m
  |n x rho|^2)`` with ``n`` the unit axis and ``rho`` the c.g. from it;
* **the linear 6-DOF sling** (:func:`sling_modes`): mass, stiffness
  (elastic, geometric from the tensions, gravity) and damping matrices of
  the payload on its cables under a held level hull, aerodynamics off, and
  its six named modes (the paper's Table 2 line d without the payload
  aerodynamics). Because every cable has the same ``k`` and ``c``, the cable
  damping is stiffness-proportional, so a mode held by the cables alone has
  ``zeta / omega = c / (2 k)``: the paper's line d (heave 0.187 / 9.338,
  roll 0.304 / 15.60, pitch 0.332 / 16.59, all 0.020 s) shows that its
  cables too had ``c / k = 0.040 s``;
* **coupled heave vibration** (:func:`heave_mass_ratio`): with the hull free
  the payload's vertical vibration moves the vehicle out of phase with
  amplitude ratio ``|w_h : w_p| = m_p / (m_v + m_33)`` (conservation of the
  pair's vertical momentum; hull added mass ``m_33``); the paper: 0.175.

:func:`payload_aero_effect` measures the payload aerodynamics' effect on the
trimmed power (the paper: below 2 % at 44 ft/s).

All inputs and outputs are SI unless a key names another unit. Axes: the
paper's hull body axes (x forward, y right, z down) from the hull c.v.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hla_mj.core import units
from hla_mj.forces.cable import cable_tension
from hla_mj.vehicle.definition import Vehicle

__all__ = ["SlingPose", "hanging_pose", "static_tensions", "static_stretch", "vertical_stiffness",
           "bounce_frequency", "longitudinal_pendulum", "lateral_pendulum", "SlingModes", "sling_modes",
           "heave_mass_ratio", "payload_aero_effect", "closed_forms", "PAIRS"]

#: Cable pairs (indices into the sling's four cables): fore, aft.
PAIRS = ((0, 1), (2, 3))


def _rot_y(theta: float) -> np.ndarray:
    """Payload axes -> hull axes for a pitch ``theta`` (FRD, nose up +)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rotvec(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues), (3,) -> (3, 3)."""
    a = float(np.linalg.norm(phi))
    K = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(a) / a * K + (1.0 - math.cos(a)) / (a * a) * (K @ K)


@dataclass(frozen=True)
class SlingPose:
    """The payload at a pose under a level, held hull (SI, hull axes FRD from the c.v.).

    Attributes
    ----------
    cg : ndarray (3,)
        Payload c.g., m.
    R : ndarray (3, 3)
        Payload axes -> hull axes.
    hull_points : ndarray (4, 3)
        Hull attach points, m.
    attach : ndarray (4, 3)
        Payload attach points, m.
    r : ndarray (4, 3)
        Payload attach points from the payload c.g., m.
    e : ndarray (4, 3)
        Unit vectors from each payload point to its hull point.
    length : ndarray (4,)
        Cable lengths at the pose, m.
    rest_length : ndarray (4,)
        Unstretched lengths, m.
    mass : float
        kg.
    inertia : ndarray (3, 3)
        Payload inertia about its c.g. in hull axes, kg m^2.
    stiffness, damping : float
        Each cable, N/m and N s/m.
    """
    cg: np.ndarray
    R: np.ndarray
    hull_points: np.ndarray
    attach: np.ndarray
    r: np.ndarray
    e: np.ndarray
    length: np.ndarray
    rest_length: np.ndarray
    mass: float
    inertia: np.ndarray
    stiffness: float
    damping: float

    @property
    def drop(self) -> float:
        """Height of the payload c.g. below the mean hull attach point, m."""
        return float(self.cg[2] - np.mean(self.hull_points[:, 2]))


def hanging_pose(vehicle: Vehicle, offset: np.ndarray | None = None,
                 rotation: np.ndarray | None = None) -> SlingPose:
    """The payload's nominal hanging pose (``payload.cg_z_ft``, ``pitch_deg``), or one near it.

    Parameters
    ----------
    vehicle : Vehicle
    offset : array (3,), optional
        Displacement of the c.g. from the nominal pose, hull axes, m.
    rotation : array (3,), optional
        Rotation vector from the nominal attitude, hull axes, rad.
    """
    p = vehicle.payload
    sl = p.sling
    R = _rot_y(p.pitch)
    if rotation is not None:
        R = _rotvec(np.asarray(rotation, float)) @ R
    cg = p.cg_b + (np.zeros(3) if offset is None else np.asarray(offset, float))
    r = sl.payload_points_p @ R.T
    attach = cg + r
    d = sl.hull_points_b - attach
    L = np.linalg.norm(d, axis=1)
    return SlingPose(cg, R, sl.hull_points_b, attach, r, d / L[:, None], L, sl.rest_length, p.mass,
                     R @ np.diag(p.inertia) @ R.T, sl.stiffness, sl.damping)


def static_tensions(pose: SlingPose, weight: float) -> tuple[np.ndarray, float]:
    """Cable tensions that hold a payload weight at a pose.

    Solves ``sum T_i e_i = (0, 0, -W)`` and ``sum r_i x T_i e_i = 0`` (six
    equations, four tensions; consistent at an equilibrium pose).

    Parameters
    ----------
    pose : SlingPose
    weight : float
        Net downward load on the payload (weight less its buoyancy), N.

    Returns
    -------
    tension : ndarray (4,)
        N.
    residual : float
        Norm of the unbalanced wrench relative to the weight (0 at an equilibrium).
    """
    A = np.vstack([pose.e.T, np.cross(pose.r, pose.e).T])
    b = np.array([0.0, 0.0, -weight, 0.0, 0.0, 0.0])
    T, *_ = np.linalg.lstsq(A, b, rcond=None)
    return T, float(np.linalg.norm(A @ T - b) / weight)


def static_stretch(vehicle: Vehicle, weight: float | None = None,
                   pose: SlingPose | None = None) -> np.ndarray:
    """Stretch of each cable beyond its rest length under the payload's weight, m.

    ``T_i / k`` with the tensions of :func:`static_tensions`.

    Parameters
    ----------
    vehicle : Vehicle
    weight : float, optional
        Net load, N (default: the payload weight ``m_p g``; less its buoyancy
        ``rho g V_box`` when the buoyancy is on in the model).
    pose : SlingPose, optional
        Default: the nominal hanging pose.

    Returns
    -------
    ndarray (4,)
    """
    pose = pose if pose is not None else hanging_pose(vehicle)
    W = vehicle.payload.mass * vehicle.g if weight is None else float(weight)
    T, _ = static_tensions(pose, W)
    return T / pose.stiffness


def vertical_stiffness(vehicle: Vehicle) -> float:
    """``k_v = sum_i k cos^2(gamma_i)``: the cables' vertical stiffness, N/m.

    ``gamma_i`` is cable i's angle to the vertical at the hanging pose (the
    tension's geometric stiffness ``T / L sin^2 gamma``, under 2 % of it for
    this sling, is left out, as in the closed form of the issue).
    """
    pose = hanging_pose(vehicle)
    return float(np.sum(pose.stiffness * pose.e[:, 2] ** 2))


def bounce_frequency(vehicle: Vehicle) -> float:
    """Vertical bounce frequency ``sqrt(k_v / m_p)`` of the payload under a held hull, rad/s."""
    return math.sqrt(vertical_stiffness(vehicle) / vehicle.payload.mass)


def _check_symmetric(pose: SlingPose) -> None:
    for i, j in PAIRS:
        hp, ap = pose.hull_points, pose.attach
        if not (np.allclose(hp[i] * [1, -1, 1], hp[j], atol=1e-9)
                and np.allclose(ap[i] * [1, -1, 1] + [0, 2 * pose.cg[1], 0], ap[j], atol=1e-9)):
            raise ValueError("sling: the closed forms need each cable pair mirror-symmetric about "
                             "the payload's x-z plane")


def longitudinal_pendulum(vehicle: Vehicle) -> dict:
    """Longitudinal pendulum in the rigid-cable limit: the x-z four-bar linkage.

    Each pair (fore, aft) is a rigid link in the x-z plane from its hull
    point(s) ``H`` to the midpoint ``P`` of its payload points; the payload
    is the coupler ``P_f P_a``. The linkage has one degree of freedom, the
    fore link's angle ``a``; the frequency is ``omega^2 = V''(0) / M(0)``
    with the potential ``V = -m g z_cg`` (z down) and the effective inertia
    ``M = m |d cg / d a|^2 + I_yy (d theta / d a)^2``, differentiated
    numerically from the exact kinematics. Parallel equal links (a
    rectangle) give ``omega^2 = g / l``.

    Returns
    -------
    dict
        ``omega_rad_s``; ``link_length_m`` (fore, aft); ``parallel_link_omega_rad_s``
        (``sqrt(g / l)`` with the mean link length, for reference);
        ``pitch_per_swing_rad_m`` (payload pitch per metre of c.g. swing:
        zero for parallel links).
    """
    pose = hanging_pose(vehicle)
    _check_symmetric(pose)
    xz = [0, 2]
    H = [pose.hull_points[list(p)].mean(0)[xz] for p in PAIRS]
    P = [pose.attach[list(p)].mean(0)[xz] for p in PAIRS]
    cg0 = pose.cg[xz]
    lf, la = (float(np.linalg.norm(P[k] - H[k])) for k in range(2))
    cpl = float(np.linalg.norm(P[0] - P[1]))
    m, g = pose.mass, vehicle.g
    Iyy = float(pose.inertia[1, 1])

    def rot(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s], [s, c]])

    def config(a):
        pf = H[0] + rot(a) @ (P[0] - H[0])
        # aft payload point: on the circle about H_a (radius la) at coupler distance from pf
        d = H[1] - pf
        dd = float(np.linalg.norm(d))
        x = (cpl ** 2 - la ** 2 + dd ** 2) / (2 * dd)
        hgt = math.sqrt(max(cpl ** 2 - x ** 2, 0.0))
        base = pf + x * d / dd
        perp = np.array([-d[1], d[0]]) / dd
        cands = [base + hgt * perp, base - hgt * perp]
        pa = min(cands, key=lambda q: float(np.linalg.norm(q - P[1])))
        v0, v1 = P[1] - P[0], pa - pf
        dth = math.atan2(v0[0] * v1[1] - v0[1] * v1[0], float(v0 @ v1))
        cg = pf + rot(dth) @ (cg0 - P[0])
        return cg, dth

    h = 1e-4
    (c_p, t_p), (c_0, _t_0), (c_m, t_m) = config(h), config(0.0), config(-h)
    V = lambda c: -m * g * c[1]
    Vpp = (V(c_p) - 2 * V(c_0) + V(c_m)) / (h * h)
    dc = (c_p - c_m) / (2 * h)
    dt = (t_p - t_m) / (2 * h)
    Meff = m * float(dc @ dc) + Iyy * dt * dt
    lbar = 0.5 * (lf + la)
    return {"omega_rad_s": math.sqrt(max(Vpp, 0.0) / Meff), "link_length_m": (lf, la),
            "parallel_link_omega_rad_s": math.sqrt(g / lbar),
            # the x-z rotation above is about +y' = -y (FRD): sign-free magnitude reported
            "pitch_per_swing_rad_m": float(abs(dt) / math.sqrt(float(dc @ dc)))}


def lateral_pendulum(vehicle: Vehicle) -> dict:
    """Lateral pendulum in the rigid-cable limit: rotation about the hull apex line.

    With an inverted vee fore and aft (each cable pair meets at one hull
    point) the rigid payload can only turn about the line through the two
    apexes ``A_f``, ``A_a``: a compound pendulum of axis ``n = (A_f - A_a) /
    |A_f - A_a|`` with the c.g. at ``rho = cg - A_a``::

        omega^2 = m g (rho_z - (n . rho) n_z) / (n^T I n + m |n x rho|^2)

    (z down; ``I`` the payload inertia about its c.g., hull axes).

    Returns
    -------
    dict
        ``omega_rad_s``, ``axis`` (n), ``cg_below_axis_m`` (``|n x rho|``).

    Raises
    ------
    ValueError
        If a pair does not meet at one hull point (not an inverted vee).
    """
    pose = hanging_pose(vehicle)
    _check_symmetric(pose)
    apex = []
    for i, j in PAIRS:
        if not np.allclose(pose.hull_points[i], pose.hull_points[j], atol=1e-9):
            raise ValueError("lateral_pendulum: the closed form is for inverted vees (each cable pair "
                             "meeting at one hull point)")
        apex.append(pose.hull_points[i])
    n = apex[0] - apex[1]
    n = n / np.linalg.norm(n)
    rho = pose.cg - apex[1]
    m, g = pose.mass, vehicle.g
    num = m * g * (rho[2] - float(n @ rho) * n[2])
    arm = np.cross(n, rho)
    den = float(n @ pose.inertia @ n) + m * float(arm @ arm)
    return {"omega_rad_s": math.sqrt(max(num, 0.0) / den), "axis": n.tolist(),
            "cg_below_axis_m": float(np.linalg.norm(arm))}


# --------------------------------------------------------------------------- linear 6-DOF sling
@dataclass
class SlingModes:
    """Linear dynamics of the payload on its cables under a held level hull, no aerodynamics.

    Coordinates ``q`` (6,): c.g. displacement (hull axes, m) and rotation
    vector (hull axes, rad) from the equilibrium; ``M q'' + C q' + K q = 0``.

    Attributes
    ----------
    M, C, K : ndarray (6, 6)
        Mass (kg, kg m^2), damping and stiffness matrices (SI).
    eigenvalues : ndarray (12,), complex
        Roots, 1/s.
    modes : dict
        Name -> {"zeta", "omega_rad_s", "eigenvalue", "shape"}: the paper's
        six payload modes (names as :data:`hla_mj.analysis.modes.PAYLOAD_MODE_NAMES`).
    tension : ndarray (4,)
        Cable tensions at the equilibrium, N.
    """
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    eigenvalues: np.ndarray
    modes: dict
    tension: np.ndarray

    def table(self) -> dict:
        """``{name: [zeta, omega_rad_s]}``."""
        return {k: [v["zeta"], v["omega_rad_s"]] for k, v in self.modes.items()}


def _wrench(vehicle: Vehicle, q: np.ndarray, qd: np.ndarray, weight: float) -> np.ndarray:
    """Generalized force on the payload (force, moment about the c.g.; hull axes), N and N m."""
    pose = hanging_pose(vehicle, q[:3], q[3:])
    vel = qd[:3][None, :] + np.cross(qd[3:], pose.r)       # attach point velocities
    rate = -np.einsum("ij,ij->i", pose.e, vel)             # dL/dt
    T = cable_tension(pose.length, rate, pose.rest_length, pose.stiffness, pose.damping)
    F = (T[:, None] * pose.e).sum(0) + np.array([0.0, 0.0, weight])
    Mo = np.cross(pose.r, T[:, None] * pose.e).sum(0)
    return np.concatenate([F, Mo])


def sling_modes(vehicle: Vehicle, *, weight: float | None = None, damping: bool = True) -> SlingModes:
    """The payload's six modes on its cables under a held hull (aerodynamics off).

    The equilibrium is found first (Newton on the static wrench, from the
    nominal pose); ``K = -dQ/dq`` and ``C = -dQ/dq'`` are centred
    differences of the exact cable law (:func:`hla_mj.forces.cable.cable_tension`)
    and gravity, so ``K`` holds the elastic, the tensions' geometric and the
    gravity stiffness. Names, as :mod:`hla_mj.analysis.modes`: the longitudinal
    block (x, z, pitch) gives ``heave vibration`` (most z), then
    ``longitudinal pendulum`` (slower) and ``pitch vibration``; the lateral
    block (y, roll, yaw) ``yaw vibration`` (most yaw), ``lateral pendulum``
    and ``roll vibration``. Translations are weighed against rotations over
    the sling drop.

    Parameters
    ----------
    vehicle : Vehicle
    weight : float, optional
        Net load, N (default ``m_p g``).
    damping : bool
        Cable damping on (default).
    """
    W = vehicle.payload.mass * vehicle.g if weight is None else float(weight)
    z6 = np.zeros(6)
    q0 = np.zeros(6)
    h = 1e-6

    def jac(fun, x):
        J = np.zeros((6, 6))
        for j in range(6):
            dx = np.zeros(6)
            dx[j] = h
            J[:, j] = (fun(x + dx) - fun(x - dx)) / (2 * h)
        return J

    for _ in range(20):
        f = _wrench(vehicle, q0, z6, W)
        if np.max(np.abs(f)) < 1e-9 * W:
            break
        q0 = q0 - np.linalg.solve(jac(lambda x: _wrench(vehicle, x, z6, W), q0), f)
    K = -jac(lambda x: _wrench(vehicle, x, z6, W), q0)
    C = -jac(lambda v: _wrench(vehicle, q0, v, W), z6) if damping else np.zeros((6, 6))
    pose = hanging_pose(vehicle, q0[:3], q0[3:])
    M = np.zeros((6, 6))
    M[:3, :3] = pose.mass * np.eye(3)
    M[3:, 3:] = pose.inertia
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Mi @ K, -Mi @ C]])
    lam, V = np.linalg.eig(A)
    drop = max(pose.drop, 1.0)
    wscale = np.array([1 / drop] * 3 + [1.0] * 3)
    cands = []
    for k in np.flatnonzero(lam.imag > 1e-9):
        x = np.abs(V[:6, k]) * wscale
        x = x / x.max()
        cands.append((complex(lam[k]), x))
    lon_idx = [0, 2, 4]                      # u, w, q of the payload; the rest is lateral
    share = lambda x, idx: float(np.sum(x[idx] ** 2) / np.sum(x ** 2))
    cands.sort(key=lambda c: -share(c[1], lon_idx))
    lon, lat = cands[:3], cands[3:]
    out = {}

    def put(name, c):
        l, x = c
        w = abs(l)
        out[name] = {"zeta": float(-l.real / w), "omega_rad_s": float(w), "eigenvalue": l,
                     "shape": {k: round(float(v), 4) for k, v in zip(("x", "y", "z", "roll", "pitch", "yaw"), x)}}

    for group, key, single, pair in ((lon, 2, "heave vibration", ("longitudinal pendulum", "pitch vibration")),
                                     (lat, 5, "yaw vibration", ("lateral pendulum", "roll vibration"))):
        if not group:
            continue
        s = max(group, key=lambda c: c[1][key])
        put(single, s)
        rest = sorted([c for c in group if c is not s], key=lambda c: abs(c[0]))
        for nm, c in zip(pair, rest):
            put(nm, c)
    T = cable_tension(pose.length, np.zeros(4), pose.rest_length, pose.stiffness, 0.0)
    order = ("lateral pendulum", "longitudinal pendulum", "yaw vibration", "heave vibration",
             "roll vibration", "pitch vibration")
    return SlingModes(M, C, K, lam, {k: out[k] for k in order if k in out}, T)


# --------------------------------------------------------------------------- coupled heave vibration
def heave_mass_ratio(vehicle: Vehicle, *, include_gas: bool = True) -> dict:
    """Payload mass over the vehicle's effective mass for z-axis motion.

    ``m_p / (m_v + m_33)``: ``m_v`` the vehicle (hull structure, systems and
    the four LPUs), ``m_33`` the hull's vertical added mass. In the coupled
    heave vibration the pair's vertical momentum is conserved (the cables are
    internal; gravity, buoyancy and the slow aerodynamic and rotor forces do
    not act at 10 rad/s), so ``|w_h : w_p|`` equals this ratio (the paper:
    0.179 against 0.175).

    Parameters
    ----------
    include_gas : bool
        Add the mass of the gas inside the envelope to the vehicle's (default:
        it moves with the hull and the model's hull inertia includes it).

    Returns
    -------
    dict
        ``ratio``, ``payload_mass_slug``, ``vehicle_mass_slug``,
        ``added_mass_m33_slug``, ``gas_mass_slug``.
    """
    mv = vehicle.hull_mass + 4 * vehicle.lpu.mass
    # the z apparent mass the hull's joint carries with the payload slung: hull, tail
    # panels, rotor discs (hla_mj.vehicle.apparent_mass)
    m33 = float(vehicle.components["apparent_mass"].total(False)[2, 2])
    gas = vehicle.gas_mass
    den = mv + m33 + (gas if include_gas else 0.0)
    s = units.SLUG
    return {"ratio": vehicle.payload.mass / den, "payload_mass_slug": vehicle.payload.mass / s,
            "vehicle_mass_slug": mv / s, "added_mass_m33_slug": m33 / s, "gas_mass_slug": gas / s,
            "gas_included": include_gas}


# --------------------------------------------------------------------------- performance
def payload_aero_effect(vehicle: Vehicle | None = None, speed_ft_s: float = 44.0) -> dict:
    """Effect of the payload aerodynamics on the trimmed power at a speed.

    Trims the ``slung`` and the ``loaded`` vehicle at ``speed_ft_s`` (level,
    alpha = 0) with the payload aerodynamics on and off
    (``Airship.payload_aero``) and compares the total shaft power.

    Returns
    -------
    dict
        Per configuration ``{"power_with_payload_aero_hp", "power_without_hp",
        "change_percent"}`` and ``max_abs_change_percent``; the paper's bound
        ``paper_bound_percent`` (2).
    """
    from hla_mj.analysis.trim import trim
    from hla_mj.simulation.airship import Airship
    from hla_mj.vehicle.definition import load_vehicle
    v = vehicle if vehicle is not None else load_vehicle()
    out: dict = {"speed_ft_s": float(speed_ft_s), "paper_bound_percent": 2.0}
    worst = 0.0
    for config in ("slung", "loaded"):
        ship = Airship(v, config)
        try:
            ship.payload_aero = False
            p0 = trim(ship, speed=speed_ft_s * units.FT, check_limits=False).total_power
            ship.payload_aero = True
            p1 = trim(ship, speed=speed_ft_s * units.FT, check_limits=False).total_power
        finally:
            ship.close()
        ch = 100.0 * (p1 - p0) / p0
        worst = max(worst, abs(ch))
        out[config] = {"power_with_payload_aero_hp": p1 / units.HP, "power_without_hp": p0 / units.HP,
                       "change_percent": ch}
    out["max_abs_change_percent"] = worst
    return out


def closed_forms(vehicle: Vehicle) -> dict:
    """Every closed form of this module for a vehicle, paper units (for reports and ``info``)."""
    pose = hanging_pose(vehicle)
    W = vehicle.payload.mass * vehicle.g
    T, _ = static_tensions(pose, W)
    notes = []
    try:   # the pendulum closed forms assume a mirror-symmetric sling; others get None
        lon = longitudinal_pendulum(vehicle)
    except ValueError as e:
        lon = {"omega_rad_s": None, "parallel_link_omega_rad_s": None}
        notes.append(str(e))
    try:
        lat = lateral_pendulum(vehicle)
    except ValueError as e:
        lat = None
        notes.append(str(e))
    sm = sling_modes(vehicle)
    ang = np.degrees(np.arccos(np.clip(np.abs(pose.e[:, 2]), 0.0, 1.0)))
    return {
        "cable_angle_to_vertical_deg": ang.tolist(),
        "cable_length_ft": (pose.length / units.FT).tolist(),
        "static_tension_lb": (T / units.LBF).tolist(),
        "static_stretch_ft": (T / pose.stiffness / units.FT).tolist(),
        "vertical_stiffness_lb_ft": vertical_stiffness(vehicle) / units.LBF_FT,
        "bounce_omega_rad_s": bounce_frequency(vehicle),
        "longitudinal_pendulum_omega_rad_s": lon["omega_rad_s"],
        "longitudinal_parallel_link_omega_rad_s": lon["parallel_link_omega_rad_s"],
        "lateral_pendulum_omega_rad_s": None if lat is None else lat["omega_rad_s"],
        "cg_below_apex_line_ft": None if lat is None else lat["cg_below_axis_m"] / units.FT,
        "damping_to_stiffness_s": pose.damping / pose.stiffness,
        "sling_modes_no_aero": sm.table(),
        "heave_mass_ratio": heave_mass_ratio(vehicle)["ratio"],
        "heave_mass_ratio_without_gas": heave_mass_ratio(vehicle, include_gas=False)["ratio"],
        **({"not_applicable": sorted(set(notes))} if notes else {}),
    }
