"""Propeller of a lift-propulsion unit: blade element / momentum theory.

A pure, vectorized, quasi-static model of a fixed-rpm, variable-pitch,
rigid-bladed propeller whose shaft points forward (+x of the paper's body
axes x forward, y right, z down); thrust is positive forward. Inputs carry
any leading batch shape; parameters are SI scalars.

Model (the rotor's method, :mod:`hla_mj.forces.rotor`, on a rigid disc)
-----------------------------------------------------------------------
Small-angle blade elements, uniform inflow, linear twist, constant lift
slope and profile drag. The collective is the blade pitch at 75 % radius
measured from the section zero-lift line. The axial flow is the hub
velocity along x relative to the air, ``lambda_c = u / (Omega R)`` (the
advance ratio ``J = V / (n D) = pi lambda_c``); the in-plane (edgewise)
flow is the y-z hub velocity, ``mu``. Then (checked symbolically)::

    C_T = (sigma a / 2) [theta_75 (1/3 + mu^2/2) - theta_tw mu^2 / 8 - lambda / 2]
    C_Q = (sigma / 2) [a lambda (theta_75 / 3 - lambda / 2) + cd0 (1 + mu^2) / 4]
    C_N = -(sigma / 4) [cd0 + a lambda (theta_75 - theta_tw / 4)] mu   (in-plane)

``lambda = lambda_c + lambda_i``, ``lambda_i = kappa u`` with ``u`` from
Glauert's momentum equation ``u sqrt(mu^2 + delta^2 + (lambda_c + u)^2) =
C_T / 2``, the same vortex-ring blend ``delta`` and the same fixed Newton
steps as the rotor (here ``delta`` matters in reverse thrust at forward
speed, the propeller's "descent"). ``C_N`` is the propeller normal force
(the "fin effect" of a propeller in non-axial flow; Ribner 1945, NACA
reports on propellers in yaw):
it opposes the edgewise motion of the hub. The energy balance holds
exactly within the model::

    P = Q Omega = T lambda_i Omega R                     (induced)
                + sigma cd0 / 8 (1 + 3 mu^2) rho A (Omega R)^3   (profile)
                + F . v_rel                              (parasite/propulsive)

The zero-thrust collective exists at every advance ratio,
``theta_0T = (lambda_c / 2 + theta_tw mu^2 / 8) / (1/3 + mu^2/2)``, and the
power there is the profile power (tens of hp), see
:func:`zero_thrust_collective`.

Torque reaction: ``direction`` +1 turns clockwise seen from behind, i.e.
about +x_b; the engine torque on the propeller is +Q about +x_b and the
airframe feels ``-Q``: ``M_x = -direction * Q``. Opposite pairs cancel.

Neglected (small at the airship's speeds): compressibility, stall, tip
loss and swirl (in ``kappa``), blade section inflow angles beyond the
small-angle theory (the inflow angle at 75 % radius is 15 deg at the
airship's top speed), hub moments and gyroscopic moments of the rigid disc
in non-axial flow or under body rates (``omega_b`` enters only through the
hub velocity, which the caller supplies), the slipstream on the hull.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, NamedTuple

import numpy as np

from hla_mj.core import units
from hla_mj.core.compiled import batch, cached_record, jit, jit_batch, loads_dtype, loads_from, new_record, params_dtype
from hla_mj.core.validation import get_float, get_int
from hla_mj.forces.rotor import glauert_inflow_at, scale_to_speed

__all__ = ["propeller_loads_at_speed", "PropellerParams", "PropellerLoads", "PROPELLER", "PROPELLER_OUT", "propeller_record",
           "propeller_loads", "propeller_forces", "zero_thrust_collective",
           "propeller_static_power"]


@dataclass(frozen=True)
class PropellerParams:
    """Propeller parameters, SI (build with :meth:`from_toml`).

    Attributes
    ----------
    diameter : float
        m.
    blade_count : int
    solidity : float
        sigma = N_b c / (pi R) (thrust-weighted).
    tip_speed : float
        Omega R, m/s.
    twist : float
        Linear geometric twist root to tip, rad.
    lift_slope : float
        1/rad.
    cd0 : float
        Mean profile drag coefficient.
    kappa : float
        Induced power factor.
    collective_min, collective_max : float
        Limits of the pitch at 75 % radius, rad (for the mixer).
    """

    diameter: float
    blade_count: int
    solidity: float
    tip_speed: float
    twist: float
    lift_slope: float
    cd0: float
    kappa: float
    collective_min: float = -10.0 * units.DEG
    collective_max: float = 40.0 * units.DEG
    radius: float = field(init=False)
    omega: float = field(init=False)          #: rad/s
    disc_area: float = field(init=False)      #: m^2

    def __post_init__(self):
        s = object.__setattr__
        R = 0.5 * self.diameter
        s(self, "radius", R)
        s(self, "omega", self.tip_speed / R)
        s(self, "disc_area", math.pi * R * R)

    @classmethod
    def from_toml(cls, section: Mapping[str, Any], path: str = "propeller") -> "PropellerParams":
        """Read the ``[propeller]`` table (paper units), convert to SI.

        Raises
        ------
        ParameterError
            Missing, non-numeric, non-finite or out-of-range field, named
            (``propeller.solidity``) with the accepted range.
        """
        g = get_float
        d = section
        cmin = g(d, "collective_min_deg", path, -30.0, 30.0, unit="deg")
        return cls(
            diameter=g(d, "diameter_ft", path, 1.0, 50.0, unit="ft") * units.FT,
            blade_count=get_int(d, "blade_count", path, 2, 12),
            solidity=g(d, "solidity", path, 0.0, 0.4, lo_open=True),
            tip_speed=g(d, "tip_speed_ft_s", path, 200.0, 1000.0, unit="ft/s") * units.FT,
            twist=g(d, "twist_deg", path, -60.0, 10.0, unit="deg") * units.DEG,
            lift_slope=g(d, "lift_slope_per_rad", path, 2.0, 7.0, unit="1/rad"),
            cd0=g(d, "profile_drag_coefficient", path, 0.0, 0.05),
            kappa=g(d, "induced_power_factor", path, 1.0, 1.5),
            collective_min=cmin * units.DEG,
            collective_max=g(d, "collective_max_deg", path, cmin, 60.0, lo_open=True, unit="deg")
            * units.DEG,
        )


class PropellerLoads(NamedTuple):
    """Output of :func:`propeller_forces` (batch shape ``(...)`` unless stated;
    N, N m, W)."""

    force_b: np.ndarray        #: (..., 3) force on the airframe at the hub, body axes
    moment_b: np.ndarray       #: (..., 3) torque reaction about the hub, body axes
    thrust: np.ndarray         #: along +x_b, positive forward
    power: np.ndarray          #: shaft power Q Omega
    torque: np.ndarray         #: shaft torque Q, N m
    power_induced: np.ndarray  #: T lambda_i Omega R
    power_profile: np.ndarray  #: sigma cd0/8 (1 + 3 mu^2) rho A (Omega R)^3
    power_parasite: np.ndarray  #: F . v_rel (propulsive work on the airframe)
    inflow_ratio: np.ndarray   #: lambda = (u + v_i) / (Omega R), axial flow through the disc
    induced_inflow_ratio: np.ndarray  #: lambda_i
    advance_ratio: np.ndarray  #: J = u / (n D) = pi lambda_c
    thrust_coefficient: np.ndarray  #: C_T = T / (rho A (Omega R)^2)


#: The propeller's compiled parameters, by the names of :class:`PropellerParams`.
PROPELLER = params_dtype(PropellerParams)
#: A propeller's compiled outputs, by the names of :class:`PropellerLoads`.
PROPELLER_OUT = loads_dtype(PropellerLoads._fields, vectors=("force_b", "moment_b"))


def propeller_record(p: PropellerParams):
    """``p`` as a :data:`PROPELLER` record (built once per parameter object)."""
    return cached_record(p, PROPELLER)


@jit
def propeller_loads(P_, vx, vy, vz, collective, direction, rho, out):
    """One propeller's loads into ``out`` (a :data:`PROPELLER_OUT` record): the module's
    model, term by term. ``P_`` a :data:`PROPELLER` record; ``(vx, vy, vz)`` the hub's
    velocity relative to the air (paper body axes, m/s); collective in rad; ``direction``
    +1 clockwise seen from behind."""
    th = collective
    sa = P_.solidity * P_.lift_slope                # sigma a
    # ---- kinematics over the tip speed: axial flow along +x, edgewise in y-z
    ivt = 1.0 / P_.tip_speed
    wz = -(vx * ivt)                                # -lambda_c (the rotor's "descent")
    mu_y, mu_z = vy * ivt, vz * ivt
    mu2 = mu_y * mu_y + mu_z * mu_z
    # ---- thrust without inflow: C_T = (sigma a / 4)(A2 - lambda),
    #      A2 = theta_75 (mu^2 + 2/3) - theta_tw mu^2 / 4
    A2 = th * (mu2 + 2.0 / 3.0) - mu2 * (P_.twist / 4.0)
    # ---- inflow (Glauert, the rotor's): lambda = lambda_c + lambda_i
    lam_i = glauert_inflow_at((A2 + wz) * (sa / 8.0), wz, mu2, sa, P_.kappa)
    lam = lam_i - wz
    ct2 = A2 - lam                                  # 4 C_T / (sigma a)
    k = (0.25 * sa * P_.disc_area * P_.tip_speed * P_.tip_speed) * rho
    T = ct2 * k
    # ---- normal force (Ribner): N = -(sigma a / 4) rho A (Omega R)^2 (cd0/a + lambda
    #      (theta_75 - theta_tw/4)) mu, against the edgewise motion
    cn = (lam * (th - P_.twist / 4.0) + P_.cd0 / P_.lift_slope) * k
    F = out.force_b
    F[0] = T
    F[1] = -mu_y * cn
    F[2] = -mu_z * cn
    # ---- power: induced T lambda_i Omega R + profile sigma cd0/8 (1 + 3 mu^2) rho A (Omega R)^3
    #      + propulsive F . v_rel; torque Q = P / Omega, reacted as -direction Q about x
    p_i = T * lam_i * P_.tip_speed
    p_0 = (mu2 * 3.0 + 1.0) * (P_.solidity * P_.cd0 / 8.0 * P_.disc_area * P_.tip_speed ** 3 * rho)
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * (1.0 / P_.omega)
    M = out.moment_b
    M[0] = -Q * direction
    M[1] = 0.0
    M[2] = 0.0
    out.thrust = T
    out.power = P
    out.torque = Q
    out.power_induced = p_i
    out.power_profile = p_0
    out.power_parasite = p_p
    out.inflow_ratio = lam
    out.induced_inflow_ratio = lam_i
    out.advance_ratio = wz * (-math.pi)
    out.thrust_coefficient = ct2 * (0.25 * sa)


@jit
def propeller_loads_at_speed(P_, speed_ratio, vx, vy, vz, collective, direction, rho, out):
    """:func:`propeller_loads` of the propeller turning at ``speed_ratio`` times its rated
    speed (the propeller-rpm control point, issue 27), by dynamic similarity as
    :func:`hla_mj.forces.rotor.rotor_loads_at_speed`: the ratios at ``v / s``, forces,
    moments, thrust and torque times ``s^2``, powers times ``s^3``."""
    si = 1.0 / speed_ratio
    propeller_loads(P_, vx * si, vy * si, vz * si, collective, direction, rho, out)
    scale_to_speed(out, speed_ratio)


@jit_batch
def _propeller_batch(P_, V, th, d, rho, out):
    for j in range(V.shape[0]):
        propeller_loads(P_, V[j, 0], V[j, 1], V[j, 2], th[j], d[j], rho[j], out[j])


def propeller_forces(params: PropellerParams, v_rel_b, omega_b, collective, direction,
                     rho) -> PropellerLoads:
    """Quasi-static loads of a batch of propellers.

    Parameters
    ----------
    params : PropellerParams
    v_rel_b : array_like, (..., 3)
        Hub velocity relative to the local air, body axes, m/s (x > 0: moving
        forward, the propeller's axial inflow).
    omega_b : array_like, (..., 3) or (3,)
        Body rates, rad/s. Unused (rigid disc, gyroscopic moments neglected);
        kept for the adapter's uniform call.
    collective : array_like, (...)
        Blade pitch at 75 % radius from zero lift, rad.
    direction : array_like, (...)
        +1 clockwise seen from behind (rotation about +x_b), -1 the other way.
    rho : float or array_like
        Air density, kg/m^3.

    Returns
    -------
    PropellerLoads
    """
    shape, (v, th, d, r) = batch((v_rel_b, True), (collective, False), (direction, False),
                                 (rho, False))
    out = new_record(PROPELLER_OUT, v.shape[0])
    _propeller_batch(propeller_record(params), v, th, d, r, out)
    return loads_from(PropellerLoads, out, shape)


def zero_thrust_collective(params: PropellerParams, v_rel_b=(0.0, 0.0, 0.0)):
    """Collective (rad, pitch at 75 % radius) giving zero thrust, closed form.

    At zero thrust the induced inflow vanishes, so ``lambda = lambda_c`` and
    ``theta = (lambda_c / 2 + theta_tw mu^2 / 8) / (1/3 + mu^2 / 2)``.

    Parameters
    ----------
    params : PropellerParams
    v_rel_b : array_like, (..., 3)
        Hub velocity relative to the air, body axes, m/s.
    """
    vn = np.asarray(v_rel_b, dtype=float) / params.tip_speed
    mu2 = vn[..., 1] ** 2 + vn[..., 2] ** 2
    return (0.5 * vn[..., 0] + params.twist * mu2 / 8.0) / (1.0 / 3.0 + 0.5 * mu2)


def propeller_static_power(params: PropellerParams, rho, v_rel_b=(0.0, 0.0, 0.0)):
    """Shaft power (W) at the zero-thrust collective ("idle"), e.g. in hover."""
    th = zero_thrust_collective(params, v_rel_b)
    v = np.broadcast_to(np.asarray(v_rel_b, dtype=float), np.shape(th) + (3,))
    return propeller_forces(params, v, np.zeros(3), th, np.ones(np.shape(th)), rho).power
