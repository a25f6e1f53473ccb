"""Rotor and propeller speed dynamics of a lift-propulsion unit (issue 27).

Each LPU's engine drives its rotor and its propeller; their speeds (the
paper's rotor-rpm and propeller-rpm control points) are set by a governor.
Plain numba functions for the derivative (callable from compiled code) and a
parameter class read from a ``[drive_train]`` table. SI.

Model
-----
Per shaft ``j`` (rotor, propeller) of one LPU, speed ``Omega_j``, governor
integrator ``x_j``::

    J_j dOmega_j/dt = Q_e,j - Q_load,j(Omega_j)
    Q_cmd,j = K_p,j (Omega_set,j - Omega_j) + x_j
    dx_j/dt = K_i,j (Omega_set,j - Omega_j)       (held while the engine limits)

``Q_load`` is the rotor's (propeller's) own shaft torque from the rotor model
at that speed (:mod:`hla_mj.forces.rotor`: ``Q = P / Omega`` with the
induced, profile and propulsive powers of blade-element / momentum theory at
the tip speed ``Omega R``), so torque and power are the rotor model's. The
engine limit: each shaft's torque at most ``torque_limit_factor`` times its
rated torque ``P_avail / Omega_rated`` (gearbox / shaft rating), and the two
shafts' power together at most the engine's power available ``P_avail``
(the Fig. 4 rating: ``lpu.total_power_available_hp`` over the LPU count);
where the demand exceeds it both shafts' torques scale down alike.

*Inertias.* The rotor's polar inertia is its blades' flap inertia about the
hinge (a uniform blade hinged near the shaft: ``I_polar ~ I_flap``, both
``M_b R^2 / 3``), ``N_b I_b`` with ``I_b = rho a c R^4 / gamma`` from the Lock
number (the rotor model's own blade), times ``drive_inertia_factor`` for hub,
shafts, gearbox and the engine's power turbine referred to the rotor (1.1 to
1.3 for helicopter drive trains: Padfield, *Helicopter Flight Dynamics*, 2007,
sec. 3.2.6). The propeller's: ``propeller_inertia_kg_m2``.

*Governor gains* from the closed loop ``J s^2 + K_p s + K_i`` (the rotor's
own torque slope adds damping): ``K_p = 2 zeta omega_g J``,
``K_i = omega_g^2 J``, with the bandwidth ``omega_g`` and damping ``zeta`` of
the file (turboshaft rotor-speed governors: 1 to 3 rad/s; Padfield sec.
3.2.6).

*Energy* (checked by the tests): the engine's power is the shafts' load power
plus the rate of change of the drive train's kinetic energy,
``Q_e Omega = Q_load Omega + d/dt (J Omega^2 / 2)``, exactly, by the
equation of motion.

*In the step* (``[drive_train] enabled = true``; off by default, so the speed control
points set the speeds directly as before): the speed controls are the governors' set
points, clipped to the file's speed range (``rotor_speed_min_percent`` ...
``propeller_speed_max_percent`` of rated; the clip applies with the drive train off too,
like the fins' deflection limit), and each LPU's rotor and propeller speed and governor
integrator are states of the simulation (MuJoCo activations, :data:`STATE_NAMES`;
:func:`drive_train_rates` gives their rates from the rotor and propeller models' shaft
torques of the same evaluation). The airframe feels the engine's torque on each shaft
(``Q_e``), not the aerodynamic one: the difference ``J dOmega/dt`` is the reaction of
the shaft's spin-up.

Neglected: the engine's own spool lag (its torque follows the governor at
once: the power-turbine lag, 0.1 to 0.3 s, is under the governor's time
constant), the drive train's torsional flexibility and lag dampers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.compiled import jit, params_dtype
from hla_mj.core.validation import get_bool, get_float

__all__ = ["DriveTrainParams", "DRIVE_TRAIN", "STATE_NAMES", "N_STATES", "shaft_derivatives",
           "engine_torques", "rotor_polar_inertia", "governor_trim", "at_speed", "speed_set_points",
           "drive_train_rates"]

_jit = jit

#: The drive train's states in the step (MuJoCo activations, in this order): each LPU's rotor
#: speed and propeller speed above rated (rad/s), then the rotor governors' and the propeller
#: governors' integrators (N m; the engine torque at zero speed error).
STATE_NAMES = (tuple(f"lpu{i + 1}_rotor_speed" for i in range(4))
               + tuple(f"lpu{i + 1}_propeller_speed" for i in range(4))
               + tuple(f"lpu{i + 1}_rotor_governor" for i in range(4))
               + tuple(f"lpu{i + 1}_propeller_governor" for i in range(4)))
N_STATES = len(STATE_NAMES)


def rotor_polar_inertia(rotor_params, factor: float) -> float:
    """Rotor's polar inertia with the drive train referred to it, kg m^2:
    ``factor * N_b * I_b`` (module notes)."""
    return factor * rotor_params.blade_count * rotor_params.blade_flap_inertia


@dataclass(frozen=True)
class DriveTrainParams:
    """Drive-train parameters of one LPU, SI (build with :meth:`build` or :meth:`from_toml`).

    Attributes
    ----------
    inertia : ndarray (2,)
        Polar inertia of the rotor and the propeller shafts, kg m^2.
    omega_rated : ndarray (2,)
        Rated (set-point) speed of each, rad/s.
    power_available : float
        Engine power available, W.
    torque_limit : ndarray (2,)
        Largest torque of each shaft, N m.
    kp, ki : ndarray (2,)
        Governor gains, N m s and N m.
    speed_min, speed_max : ndarray (2,)
        The speed control points' range (the governors' set points), rotor and propeller,
        rad/s above rated (negative: below).
    enabled : bool
        The speeds and governors are states of the step (else the speed controls set the
        speeds directly).
    """

    inertia: np.ndarray
    omega_rated: np.ndarray
    power_available: float
    torque_limit: np.ndarray
    kp: np.ndarray
    ki: np.ndarray
    speed_min: np.ndarray = None
    speed_max: np.ndarray = None
    enabled: bool = False

    def __post_init__(self):
        if self.speed_min is None:
            object.__setattr__(self, "speed_min", -0.20 * np.asarray(self.omega_rated, dtype=float))
        if self.speed_max is None:
            object.__setattr__(self, "speed_max", 0.15 * np.asarray(self.omega_rated, dtype=float))

    @classmethod
    def build(cls, *, rotor_inertia, propeller_inertia, rotor_omega, propeller_omega,
              power_available, torque_limit_factor=1.2, bandwidth=2.0, damping=0.7,
              speed_range_percent=((80.0, 115.0), (80.0, 115.0)), enabled=False):
        J = np.array([rotor_inertia, propeller_inertia], dtype=float)
        om = np.array([rotor_omega, propeller_omega], dtype=float)
        rng = np.asarray(speed_range_percent, dtype=float) / 100.0 - 1.0
        return cls(inertia=J, omega_rated=om, power_available=float(power_available),
                   torque_limit=torque_limit_factor * power_available / om,
                   kp=2.0 * damping * bandwidth * J, ki=bandwidth * bandwidth * J,
                   speed_min=rng[:, 0] * om, speed_max=rng[:, 1] * om, enabled=bool(enabled))

    @classmethod
    def from_toml(cls, section: Mapping[str, Any], rotor_params, propeller_params,
                  power_available_W: float, path: str = "drive_train") -> "DriveTrainParams":
        """Read a ``[drive_train]`` table (paper units; every key has a default, the
        source of each in the module notes)."""
        s = section
        f = get_float(s, "drive_inertia_factor", path, 1.0, 2.0, default=1.2)
        jp = get_float(s, "propeller_inertia_slug_ft2", path, 1.0, 5000.0, default=150.0,
                       unit="slug ft2") * units.SLUG_FT2
        tl = get_float(s, "torque_limit_factor", path, 1.0, 2.0, default=1.2)
        bw = get_float(s, "governor_bandwidth_rad_s", path, 0.1, 20.0, default=2.0, unit="rad/s")
        z = get_float(s, "governor_damping", path, 0.2, 2.0, default=0.7)
        rng = []
        for shaft in ("rotor", "propeller"):
            lo = get_float(s, f"{shaft}_speed_min_percent", path, 50.0, 100.0, default=80.0, unit="%")
            hi = get_float(s, f"{shaft}_speed_max_percent", path, 100.0, 130.0, default=115.0, unit="%")
            rng.append((lo, hi))
        on = get_bool(s, "enabled", path, default=False)
        return cls.build(rotor_inertia=rotor_polar_inertia(rotor_params, f), propeller_inertia=jp,
                         rotor_omega=rotor_params.omega, propeller_omega=propeller_params.omega,
                         power_available=power_available_W, torque_limit_factor=tl,
                         bandwidth=bw, damping=z, speed_range_percent=rng, enabled=on)


@_jit
def engine_torques(omega, x, omega_set, kp, torque_limit, power_available, q_out):
    """The engine's torque on each shaft (2,) into ``q_out``; returns the limiting factor.

    The governor's demand ``K_p (Omega_set - Omega) + x`` clipped to ``[0,
    torque_limit]`` on each shaft, then both scaled by ``s = min(1, P_avail /
    sum Q Omega)``. Returns ``s`` times 1 if no torque limit acted, else ``-s``
    (negative: a limit acted, the integrators hold).
    """
    limited = False
    p = 0.0
    for j in range(2):
        q = kp[j] * (omega_set[j] - omega[j]) + x[j]
        if q > torque_limit[j]:
            q = torque_limit[j]
            limited = True
        elif q < 0.0:
            q = 0.0
            limited = True
        q_out[j] = q
        p += q * omega[j]
    s = 1.0
    if p > power_available:
        s = power_available / p
        limited = True
        for j in range(2):
            q_out[j] *= s
    return -s if limited else s


@_jit
def shaft_derivatives(omega, x, omega_set, q_load, inertia, kp, ki, torque_limit,
                      power_available, d_omega, d_x, q_engine):
    """Derivatives of the two shafts' speeds and governor integrators.

    Parameters
    ----------
    omega, x, omega_set, q_load : arrays (2,)
        Shaft speeds (rad/s), governor integrators (N m), set points (rad/s) and
        the load torques at ``omega`` (N m; the rotor and propeller models').
    inertia, kp, ki, torque_limit : arrays (2,)
        :class:`DriveTrainParams` fields.
    power_available : float
        W.
    d_omega, d_x, q_engine : arrays (2,)
        Outputs: ``dOmega/dt`` (rad/s^2), ``dx/dt`` (N m/s) and the engine torques (N m).

    Returns
    -------
    float
        The engine's power, W.
    """
    s = engine_torques(omega, x, omega_set, kp, torque_limit, power_available, q_engine)
    p = 0.0
    for j in range(2):
        d_omega[j] = (q_engine[j] - q_load[j]) / inertia[j]
        d_x[j] = ki[j] * (omega_set[j] - omega[j]) if s > 0.0 else 0.0
        p += q_engine[j] * omega[j]
    return p


#: The record the compiled step reads (``VEHICLE.drive_train``).
DRIVE_TRAIN = params_dtype(DriveTrainParams, {n: (2,) for n in (
    "inertia", "omega_rated", "torque_limit", "kp", "ki", "speed_min", "speed_max")})


@_jit
def speed_set_points(D, extra):
    """Clip the speed control points (``extra[3:7]`` the rotors', ``extra[7:11]`` the
    propellers', rad/s above rated: ``OUTPUT.extra_controls`` as applied) to the file's
    range ``[speed_min, speed_max]``, in place."""
    for k in range(8):
        j = 0 if k < 4 else 1
        v = extra[3 + k]
        if v < D.speed_min[j]:
            v = D.speed_min[j]
        elif v > D.speed_max[j]:
            v = D.speed_max[j]
        extra[3 + k] = v


@_jit
def drive_train_rates(D, act, extra, q_load, act_dot, q_engine, engine_power, speed, w):
    """The drive train's state rates of one evaluation (every LPU), by
    :func:`shaft_derivatives`.

    Parameters
    ----------
    D : DRIVE_TRAIN record
    act : array (16,)
        The states (:data:`STATE_NAMES`): speeds above rated (rad/s), integrators (N m).
    extra : array (11,)
        The applied other control points (``OUTPUT.extra_controls``): ``[3:11]`` the set
        points above rated (rad/s, clipped by :func:`speed_set_points`).
    q_load : array (8,)
        The rotors' (``[0:4]``) and propellers' (``[4:8]``) shaft torques at the current
        speeds (the rotor and propeller models'), N m.
    act_dot, q_engine, engine_power, speed : arrays (16,), (8,), (4,), (8,)
        Outputs: the states' rates; the engine torque on each shaft (N m); each engine's
        power (W); each shaft's speed (rad/s).
    w : array (7, 2)
        Scratch.
    """
    for i in range(4):
        for j in range(2):
            k = 4 * j + i
            w[0, j] = D.omega_rated[j] + act[k]
            w[1, j] = act[8 + k]
            w[2, j] = D.omega_rated[j] + extra[3 + k]
            w[3, j] = q_load[k]
        engine_power[i] = shaft_derivatives(w[0], w[1], w[2], w[3], D.inertia, D.kp, D.ki,
                                            D.torque_limit, D.power_available, w[4], w[5], w[6])
        for j in range(2):
            k = 4 * j + i
            act_dot[k] = w[4, j]
            act_dot[8 + k] = w[5, j]
            q_engine[k] = w[6, j]
            speed[k] = w[0, j]


def governor_trim(q_load) -> np.ndarray:
    """The integrators' trim values: at the set speed the engine gives the load torque."""
    return np.asarray(q_load, dtype=float).copy()


def at_speed(params, omega: float):
    """A copy of rotor (or propeller) parameters turning at ``omega`` (rad/s): the tip speed
    ``omega R`` and everything derived from it (hub stiffness ~ Omega^2), the blades and the
    Lock number unchanged."""
    import dataclasses
    return dataclasses.replace(params, tip_speed=float(omega) * 0.5 * params.diameter)
