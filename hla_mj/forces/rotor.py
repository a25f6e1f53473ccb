"""Lift rotor of a lift-propulsion unit (LPU): blade element / momentum theory.

A pure, vectorized, quasi-static model of an articulated rotor whose shaft
points up (along -z of the paper's body axes x forward, y right, z down),
turning at fixed rpm, with collective and body-fixed lateral and
longitudinal cyclic. Every input may carry any leading batch shape
(``(4,)`` for the four rotors of one vehicle, ``(N, 4)`` for N vehicles);
parameters are SI scalars that broadcast.

Model
-----
Blade element theory, small angles, uniform inflow, linear twist, constant
lift slope ``a`` and profile drag ``cd0`` (Johnson, *Helicopter Theory*,
1980, ch. 5; Padfield, *Helicopter Flight Dynamics*, 2007, ch. 3). Blade
pitch ``theta = theta_75 + theta_tw (r/R - 0.75) + theta_1c cos(psi) +
theta_1s sin(psi)``: the collective is the pitch at 75 % radius, so the
twist drops out of the first-harmonic terms.

*Frame of the derivation.* Everything is worked out for a rotor turning
counter-clockwise seen from above (US practice; the advancing blade on the
right), azimuth ``psi`` from the tail in the direction of rotation. A
clockwise rotor is its mirror image in the body x-z plane: y components of
velocities, the roll and yaw rates and the lateral cyclic are mirrored on
the way in, and the lateral tilt, the side force and the roll and yaw
moments on the way out. Cyclic inputs and reported tilts are therefore
body-fixed, independent of the rotation sense, while the lateral flapping
from advance ratio and from pitch rate, and the torque reaction, flip with
it.

*Thrust* in the hub (shaft) plane, in which to first order the flapping
drops out (checked symbolically)::

    C_T = (sigma a / 2) [theta_75 (1/3 + mu^2/2) - theta_tw mu^2 / 8
                         + (mu_x theta_1s + mu_y theta_1c) / 2
                         + (mu_x p/Omega + mu_y q/Omega) / 4 - lambda / 2]

with ``mu_x, mu_y`` the in-plane airspeed (body x, mirrored y) over the tip
speed, valid for any in-plane direction: forward, sideward flight and
crosswind hover are the same rotor problem rotated.

*Inflow.* Uniform, Glauert's forward-flight momentum theory. The mean
induced inflow is ``kappa`` times the momentum value ``u`` (``kappa`` the
induced-power factor, so that the induced power is ``kappa`` times the
ideal one in hover and in forward flight alike)::

    lambda = lambda_c + kappa u,   lambda_c = climb rate / (Omega R)
    u sqrt(mu^2 + (lambda_c + u)^2 + delta^2) = C_T / 2

(with ``kappa`` inside the square root instead, as in
``lambda_i = kappa C_T / (2 sqrt(mu^2 + lambda^2))``, the hover induced
power would be only ``sqrt(kappa)`` times ideal). It is solved by
:data:`NEWTON_ITERATIONS` vectorized Newton steps on ``u``, with the
thrust's dependence on ``lambda`` included, from the exact axial-flight
root followed by one fixed-point step: a fixed sequence of smooth
operations, deterministic and differentiable. ``delta^2`` is an empirical
vortex-ring-state blend. It is zero in hover, in climb and wherever the
axial flow does not oppose the thrust::

    delta^2 = c_vrs lambda_c^2 |C| / (|C| + lambda_c^2)  (lambda_c C < 0)
    C = C_T(lambda = lambda_c) / 2

with ``c_vrs`` = :data:`VRS_BLEND`. In axial descent it gives the normal
working state up to about ``V_c = -v_h``, a peak induced velocity of 1.3
to 1.5 ``v_h`` near ``V_c = -1.3 v_h`` (1.5 at fixed thrust, 1.3 at fixed
collective; measured: about 2 ``v_h``, Leishman, *Principles of Helicopter
Aerodynamics*, 2006, ch. 2), and Glauert's windmill-brake branch below
``V_c = -2.5 v_h`` (within 10 %). It keeps the
momentum equation single-rooted (``c_vrs >= 0.5``), so the solution is
finite and unique in every state. In forward flight ``mu^2`` swamps it.

*Inflow gradient* (the wake skew; Coleman, Feingold & Stempin, NACA WR
L-126, 1945; Pitt & Peters, Vertica 5, 1981): the induced inflow grows
linearly from the front of the disc to the rear, along the in-plane
airflow, ``lambda_i (1 + k_x x cos psi_w)`` with ``psi_w`` the azimuth from
downwind and ``k_x = f tan(chi / 2)``, ``chi = atan(mu / lambda)`` the wake
skew angle; ``f`` = ``inflow_gradient_factor`` (0 uniform inflow, 1
Coleman, 15 pi / 32 Pitt-Peters). In the flap equation's first harmonic it
adds ``i f lambda_i m / (sqrt(mu^2 + lambda^2) + |lambda|)`` to ``G``
below (an inflow ``x (lambda_1c cos psi + lambda_1s sin psi)`` adds
``lambda_1s + i lambda_1c``); along the airflow it leaves thrust and coning
unchanged to this order. It tilts the TPP toward the advancing side by
about ``k_x lambda_i`` (the transverse-flow effect: largest at transition
speeds, zero in hover and fading at high speed).

*Flapping*, quasi-static first harmonic ``beta = beta_0 + beta_1c cos psi
+ beta_1s sin psi`` of a centre-spring equivalent articulated blade (flap
frequency ``nu^2 = 1 + 3 e / (2 (1 - e))`` for hinge offset ``e``, uniform
blade; Padfield sec. 3.2.1), with the aerodynamic and gyroscopic terms of
the body rates ``p, q`` (the rotor lags the shaft: the source of the rotor's
pitch and roll damping). Harmonic balance of::

    beta'' + nu^2 beta = gamma/2 int_0^1 x (u_T^2 theta - u_T u_P) dx
                         + 2 (p cos psi - q sin psi) / Omega

    u_T = x + mu_x sin psi + mu_y cos psi
    u_P = lambda - x (p sin psi + q cos psi)/Omega + x beta'
          + beta (mu_x cos psi - mu_y sin psi)

gives the coning::

    beta_0 = gamma/nu^2 [theta_75 (1 + mu^2)/8 + theta_tw (1/160 - mu^2/96)
                         - lambda/6 + (mu_x theta_1s + mu_y theta_1c)/6
                         + (mu_x p + mu_y q)/(12 Omega)]

and, with complex numbers for the in-plane quantities (``m = mu_x + i mu_y``,
``W = (p + i q)/Omega``, ``C = theta_1s + i theta_1c``, ``B = beta_1s + i
beta_1c``, ``eps = 8 (nu^2 - 1) / gamma``)::

    G = m (2 lambda - 8/3 theta_75 + 4/3 i beta_0) - (1 + mu^2) C
        - m^2/2 conj(C) - (1 + 16 i / gamma) W
    B = [(i - eps) G + i m^2/2 conj(G)] / (1 + eps^2 - mu^4/4)

(the exact solution of the 2x2 first-harmonic system, checked against it
in the tests). The tip-path plane (TPP) tilts forward by ``beta_1c`` and
right by ``-beta_1s``; the code evaluates that tilt directly,
``tau = -i B = [(1 + i eps) G + m^2/2 conj(G)] / (1 + eps^2 - mu^4/4)``.
The Lock number scales with the air density.

*Cyclic inputs* are body-fixed TPP commands: positive longitudinal cyclic
tilts the TPP forward, positive lateral cyclic to the right. The swashplate
is phased by ``atan(eps)`` (at the reference density) so that in hover a
pure cyclic gives a pure tilt of the commanded direction despite the hinge
offset (the usual rigging of articulated rotors).

*Forces and moments on the airframe, at the hub.* Thrust acts along the TPP
normal (the H- and Y-forces of the tilted disc) plus the profile in-plane
drag ``H_0 = sigma cd0 mu / 4 rho A (Omega R)^2`` against the in-plane
airspeed (Johnson 1980, ch. 5). The flap springs give the hub moment
``K_h * tilt`` with ``K_h = N_b (nu^2 - 1) I_b Omega^2 / 2`` (for a uniform
blade ``(nu^2 - 1) I_b Omega^2 ~ e R M_b Omega^2 R_g``: the hinge offset
times the blade's centrifugal force); it rolls and pitches the airframe
toward the TPP tilt. The
shaft torque reaction: the engine drives a counter-clockwise rotor (seen
from above) with a torque about -z_b (up); the airframe feels ``+Q`` about
+z_b (down), i.e. it is driven clockwise seen from above, nose right.
``M_z = direction * Q``: rotors of opposite sense cancel in pairs (the
example vehicle's diagonal pairs turn alike, the two pairs opposite).

*Power* delivered by the shaft, ``P = Q Omega``, is the energy balance of
the modelled forces::

    P = kappa-induced  T lambda_i Omega R
      + profile        sigma cd0 / 8 (1 + K mu^2) rho A (Omega R)^3
      + propulsive     F . v_rel  (work of the rotor force on the airframe,
                                   climb and propulsion; negative when the
                                   air drives the rotor)

``K`` = ``profile_power_mu_factor`` (4.65, Stepniewski & Keys, radial and
reverse flow). The energy dissipated by the profile in-plane drag is in
the profile term, its work on the airframe in the propulsive term.

*Ground effect* (Cheeseman & Bennett, ARC R&M 3021, 1955: the image rotor). A rotor
at height ``z`` above the ground sees the upwash of its mirror image, a source of the
wake's strength at ``2 z``; at the same power its thrust is::

    T / T_inf = k(z) = 1 / (1 - (R / 4 z)^2)

(2.2 % at the pickup's ``z = 1.7 R``; 0.4 % at ``z = 4 R``). The model applies it as a
factor on the induced inflow at the same thrust, ``lambda_i = g kappa u`` with
``g = k^(-3/2)`` inside the momentum solution: in hover, where the induced power is
``T lambda_i`` and ``lambda_i ~ sqrt(T)``, equal power then gives exactly ``T / T_inf =
k`` (tests/test_rotor.py), so the same thrust needs less collective and less power.
Validity: the result is the hover one (in forward flight the wake is swept behind and
Cheeseman & Bennett's own correction weakens it; the airship works near the ground at a
few ft/s); ``z`` is held at or above ``R / 2``, the lowest height of their comparison with
measurements (``k`` = 4/3 there; the formula is singular at ``R / 4``). Above
``ground_effect_fade_start_diameters`` (2 diameters: ``k - 1`` = 0.4 %) the excess
``k - 1`` fades by a C1 smoothstep to zero at ``ground_effect_fade_end_diameters`` (3),
so a rotor in flight is untouched. ``ground_effect = false`` in the vehicle file turns it
off. The hub's height above the ground (MuJoCo's ground plane, world ``z = 0``) is fed in
by the step (:func:`hla_mj.simulation.kernel.evaluate`); Python callers give
``height`` (default: out of ground effect).

Neglected (documented, small at the airship's rates and speeds): tip loss
and radially non-uniform inflow (in ``kappa``), compressibility and stall, blade
weight, lag and flap dynamics (quasi-static), the yaw-rate change of the
rotor speed, induced H-force, root cut-out, the angular acceleration terms
of flapping, TPP-versus-shaft difference of the momentum mass flow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, NamedTuple

import numpy as np

from hla_mj.core import units
from hla_mj.core.compiled import (
    batch,
    cached_record,
    hyp,
    jit,
    jit_batch,
    loads_dtype,
    loads_from,
    new_record,
    params_dtype,
    smoothstep_down,
)
from hla_mj.core.validation import get_bool, get_float, get_int, get_str

__all__ = ["rotor_loads_at_speed", "scale_to_speed", "RotorParams", "RotorLoads", "ROTOR", "ROTOR_OUT", "rotor_record", "rotor_loads",
           "glauert_inflow_at", "glauert_inflow_ground_at", "ground_effect_at", "rotor_forces", "glauert_inflow", "hover_collective",
           "hover_power", "trim_collective", "NEWTON_ITERATIONS", "VRS_BLEND", "RHO_SEA_LEVEL", "hub_loads",
           "tpp_state_loads", "tpp_time_constant", "TPP_STATE_NAMES"]

#: The rotors' flapping states (``[rotor] flapping = "first-order"``; MuJoCo activations after
#: the drive train's): each rotor's TPP tilt from its shaft, forward and right, rad.
TPP_STATE_NAMES = tuple(f"lpu{i + 1}_tpp_tilt_{a}" for i in range(4) for a in ("forward", "right"))

#: Newton steps of the inflow solution (from the exact axial root). Three
#: reach 1e-11 in the normal envelope (|V_c| < 20 ft/s, airspeed < 160 ft/s)
#: and 1e-7 in the worst state tried (thrust ~ 0 in fast axial descent).
NEWTON_ITERATIONS = 3
#: Empirical vortex-ring-state blend factor c_vrs (see the module notes).
VRS_BLEND = 0.6
#: Reference density of the Lock number (ISA sea level), kg/m^3.
RHO_SEA_LEVEL = 1.225
_TINY = 1e-30


@dataclass(frozen=True)
class RotorParams:
    """Rotor parameters, SI (build with :meth:`from_toml`).

    Attributes
    ----------
    diameter : float
        Rotor diameter, m.
    blade_count : int
        Number of blades N_b.
    solidity : float
        Thrust-weighted solidity sigma = N_b c / (pi R).
    tip_speed : float
        Omega R, m/s.
    twist : float
        Linear blade twist root to tip, rad (negative = washout).
    lift_slope : float
        Blade section lift-curve slope a, 1/rad.
    cd0 : float
        Mean profile drag coefficient.
    lock_number : float
        Lock number gamma = rho a c R^4 / I_b at :data:`RHO_SEA_LEVEL`.
    hinge_offset : float
        Flap hinge offset e/R.
    kappa : float
        Induced power factor: mean induced velocity over the momentum value.
    profile_power_mu_factor : float
        K of the profile power (1 + K mu^2).
    inflow_gradient_factor : float
        f of the longitudinal inflow gradient ``k_x = f tan(chi/2)`` (0:
        uniform inflow; 1 Coleman; 15 pi / 32 Pitt-Peters).
    collective_min, collective_max, lateral_cyclic_limit, longitudinal_cyclic_limit : float
        Control limits, rad (for the mixer; the force model does not clip).
    ground_effect : bool
        Cheeseman & Bennett's ground effect on (the module notes).
    ground_effect_fade_start_diameters, ground_effect_fade_end_diameters : float
        Heights of the hub above the ground, in rotor diameters, between which the ground
        effect fades out.
    """

    diameter: float
    blade_count: int
    solidity: float
    tip_speed: float
    twist: float
    lift_slope: float
    cd0: float
    lock_number: float
    hinge_offset: float
    kappa: float
    profile_power_mu_factor: float = 4.65
    inflow_gradient_factor: float = 0.0
    collective_min: float = -2.0 * units.DEG
    collective_max: float = 20.0 * units.DEG
    lateral_cyclic_limit: float = 12.0 * units.DEG
    longitudinal_cyclic_limit: float = 12.0 * units.DEG
    ground_effect: bool = True
    ground_effect_fade_start_diameters: float = 2.0
    ground_effect_fade_end_diameters: float = 3.0
    #: Flapping as states (``[rotor] flapping = "first-order"``: :func:`tpp_state_loads`)
    #: instead of quasi-static (the default, the paper's example's).
    tpp_dynamics: bool = False
    # ---- derived (filled in __post_init__) ----
    radius: float = field(init=False)
    omega: float = field(init=False)           #: rotor speed, rad/s
    disc_area: float = field(init=False)       #: m^2
    chord: float = field(init=False)           #: m
    blade_flap_inertia: float = field(init=False)  #: I_b about the hinge, kg m^2
    nu2: float = field(init=False)             #: flap frequency ratio squared
    hub_stiffness: float = field(init=False)   #: K_h, N m per rad of TPP tilt
    swashplate_phase: float = field(init=False)  #: atan(eps) at RHO_SEA_LEVEL, rad

    def __post_init__(self):
        s = object.__setattr__
        R = 0.5 * self.diameter
        s(self, "radius", R)
        s(self, "omega", self.tip_speed / R)
        s(self, "disc_area", math.pi * R * R)
        s(self, "chord", self.solidity * math.pi * R / self.blade_count)
        Ib = RHO_SEA_LEVEL * self.lift_slope * self.chord * R ** 4 / self.lock_number
        s(self, "blade_flap_inertia", Ib)
        e = self.hinge_offset
        nu2 = 1.0 + 1.5 * e / (1.0 - e)
        s(self, "nu2", nu2)
        kh = 0.5 * self.blade_count * (nu2 - 1.0) * Ib * self.omega ** 2
        s(self, "hub_stiffness", kh)
        eps0 = 8.0 * (nu2 - 1.0) / self.lock_number
        s(self, "swashplate_phase", math.atan(eps0))

    @classmethod
    def from_toml(cls, section: Mapping[str, Any], path: str = "rotor") -> "RotorParams":
        """Read the ``[rotor]`` table (paper units), convert to SI.

        Raises
        ------
        ParameterError
            A field is missing, not a number, not finite or out of range; the
            message names it (``rotor.solidity``) and the accepted range.
        """
        g = get_float
        d = section
        cmin = g(d, "collective_min_deg", path, -10.0, 20.0, unit="deg")
        fs = g(d, "ground_effect_fade_start_diameters", path, 0.5, 10.0, default=2.0)
        return cls(
            diameter=g(d, "diameter_ft", path, 1.0, 300.0, unit="ft") * units.FT,
            blade_count=get_int(d, "blade_count", path, 2, 12),
            solidity=g(d, "solidity", path, 0.0, 0.3, lo_open=True),
            tip_speed=g(d, "tip_speed_ft_s", path, 200.0, 1000.0, unit="ft/s") * units.FT,
            twist=g(d, "twist_deg", path, -30.0, 10.0, unit="deg") * units.DEG,
            lift_slope=g(d, "lift_slope_per_rad", path, 2.0, 7.0, unit="1/rad"),
            cd0=g(d, "profile_drag_coefficient", path, 0.0, 0.05),
            lock_number=g(d, "lock_number", path, 1.0, 20.0),
            hinge_offset=g(d, "hinge_offset_ratio", path, 0.0, 0.2),
            kappa=g(d, "induced_power_factor", path, 1.0, 1.5),
            profile_power_mu_factor=g(d, "profile_power_mu_factor", path, 3.0, 6.0, default=4.65),
            inflow_gradient_factor=g(d, "inflow_gradient_factor", path, 0.0, 2.0, default=0.0),
            collective_min=cmin * units.DEG,
            collective_max=g(d, "collective_max_deg", path, cmin, 30.0, lo_open=True, unit="deg")
            * units.DEG,
            lateral_cyclic_limit=g(d, "lateral_cyclic_limit_deg", path, 0.0, 30.0, lo_open=True,
                                   unit="deg") * units.DEG,
            longitudinal_cyclic_limit=g(d, "longitudinal_cyclic_limit_deg", path, 0.0, 30.0,
                                        lo_open=True, unit="deg") * units.DEG,
            ground_effect=get_bool(d, "ground_effect", path, default=True),
            ground_effect_fade_start_diameters=fs,
            tpp_dynamics=get_str(d, "flapping", path, ("quasi-static", "first-order"),
                                 default="quasi-static") == "first-order",
            ground_effect_fade_end_diameters=g(d, "ground_effect_fade_end_diameters", path, fs, 10.0,
                                               lo_open=True, default=max(3.0, fs + 0.5)),
        )


class RotorLoads(NamedTuple):
    """Output of :func:`rotor_forces`. Every field has the batch shape ``(...)``
    unless stated; angles rad, forces N, moments N m, powers W."""

    force_b: np.ndarray        #: (..., 3) force on the airframe at the hub, body axes
    moment_b: np.ndarray       #: (..., 3) moment on the airframe about the hub, body axes
    thrust: np.ndarray         #: along the TPP normal, positive up
    power: np.ndarray          #: shaft power = Q Omega = induced + profile + parasite
    torque: np.ndarray         #: shaft torque Q (> 0 when the engine drives the rotor), N m
    power_induced: np.ndarray  #: T lambda_i Omega R (kappa included)
    power_profile: np.ndarray  #: sigma cd0/8 (1 + K mu^2) rho A (Omega R)^3
    power_parasite: np.ndarray  #: F . v_rel: climb and propulsive work on the airframe
    inflow_ratio: np.ndarray   #: lambda, total flow down through the disc / (Omega R)
    induced_inflow_ratio: np.ndarray  #: lambda_i (kappa included)
    advance_ratio: np.ndarray  #: mu, in-plane airspeed / (Omega R)
    coning: np.ndarray         #: a0 = beta_0, positive up
    flap_lon: np.ndarray       #: a1: longitudinal TPP tilt from the shaft, positive aft
    flap_lat: np.ndarray       #: lateral TPP tilt from the shaft, positive right
    thrust_coefficient: np.ndarray  #: C_T = T / (rho A (Omega R)^2)
    ground_effect: np.ndarray  #: k = T / T_inf at the same power (1 out of ground effect)

    @property
    def h_force(self) -> np.ndarray:
        """In-plane force on the airframe, positive aft (classical H): ``-force_b[..., 0]``."""
        return -self.force_b[..., 0]

    @property
    def y_force(self) -> np.ndarray:
        """In-plane force on the airframe, positive right: ``force_b[..., 1]``."""
        return self.force_b[..., 1]


#: The rotor's compiled parameters, by the names of :class:`RotorParams`.
ROTOR = params_dtype(RotorParams)
#: A rotor's compiled outputs, by the names of :class:`RotorLoads`.
ROTOR_OUT = loads_dtype(RotorLoads._fields, vectors=("force_b", "moment_b"))


def rotor_record(p: RotorParams):
    """``p`` as a :data:`ROTOR` record (built once per parameter object)."""
    return cached_record(p, ROTOR)


@jit
def ground_effect_at(R, height):
    """Cheeseman & Bennett's thrust ratio at the same power, ``k = 1 / (1 - (R / 4 z)^2)``
    for the hub at ``height`` z (m) above the ground (the module notes): ``z`` held at or
    above ``R / 2``; the excess ``k - 1`` faded out by a C1 smoothstep between the fade
    heights; 1 when ``R.ground_effect`` is off."""
    if R.ground_effect == 0.0:
        return 1.0
    z = max(height, 0.5 * R.radius)
    x = R.radius / (4.0 * z)
    k = 1.0 / (1.0 - x * x)
    fade = smoothstep_down(z, R.ground_effect_fade_start_diameters * R.diameter,
                           R.ground_effect_fade_end_diameters * R.diameter)
    return 1.0 + (k - 1.0) * fade


@jit
def glauert_inflow_at(C, wz, mu2, sa, kappa):
    """Mean induced inflow ``lambda_i = kappa u`` of Glauert's momentum theory.

    ``u sqrt(mu^2 + delta^2 + (u - wz)^2) = C - kappa (sigma a / 8) u`` (``C`` the
    thrust term ``C_T / 2`` at ``lambda = lambda_c``, ``wz = -lambda_c``), with the
    vortex-ring blend ``delta^2 = c_vrs w^2 / (|C| (|C| + wz^2))``, ``w = wz C`` where the
    axial flow opposes the thrust: :data:`NEWTON_ITERATIONS` Newton steps from the exact
    axial-flight root (the module notes). Shared by rotor and propeller.
    """
    kB = kappa * sa / 8.0                         # d(C_T/2)/du through lambda
    w = max(wz * C, _TINY)
    aC = abs(C)
    sm = math.sqrt(mu2 + (w * w) * VRS_BLEND / (aC * (aC + wz * wz) + _TINY))   # sqrt(mu^2 + delta^2)
    # start: the axial-flight root (thrust-sign mirrored)
    bp = wz * math.copysign(0.5, C) + kappa * sa / 16.0
    u = C / (hyp(sm, math.sqrt(bp * bp + aC) - bp) + kB)
    for _ in range(NEWTON_ITERATIONS):
        lam = u - wz
        s = hyp(sm, lam)
        r = u * lam / s
        u = (u * r + C) / (s + r + kB)
    return u * kappa


@jit
def glauert_inflow_ground_at(C, wz, mu2, sa, kappa, g):
    """:func:`glauert_inflow_at` with the induced inflow at the same thrust scaled by the
    ground factor ``g`` (``lambda_i = g kappa u``; ``g = 1`` out of ground effect), the
    momentum solution's Newton steps unchanged otherwise."""
    return glauert_inflow_at(C, wz, mu2, sa, kappa * g)


@jit
def rotor_loads(R, vx, vy, vz, p, q, collective, lat_cyclic, lon_cyclic, direction, rho, height, out):
    """One rotor's loads into ``out`` (a :data:`ROTOR_OUT` record): the module's model,
    term by term. ``R`` a :data:`ROTOR` record; ``(vx, vy, vz)`` the hub's velocity
    relative to the air and ``(p, q)`` the body rates (paper body axes, m/s, rad/s);
    controls in rad; ``direction`` +1 counter-clockwise seen from above, -1 clockwise;
    ``height`` the hub's height above the ground (m; ``inf``: out of ground effect)."""
    d = direction
    th = collective
    sa = R.solidity * R.lift_slope                # sigma a
    tw = R.twist
    # ---- kinematics over the tip speed, mirrored into the counter-clockwise frame
    ivt = 1.0 / R.tip_speed
    nx, ny, nz = vx * ivt, vy * ivt, vz * ivt
    wz = nz                                       # -lambda_c (descent positive)
    m = complex(nx, ny * d)                       # m = mu_x + i mu_y
    mu2 = m.real * m.real + m.imag * m.imag
    W = complex(p * (1.0 / R.omega) * d, q * (1.0 / R.omega))   # W = (p + i q) / Omega
    # C = theta_1s + i theta_1c: the body-fixed TPP command (lon + i lat) through the
    # swashplate phase atan(eps_0), -(1 - i eps_0) / sqrt(1 + eps_0^2)
    eps0 = 8.0 * (R.nu2 - 1.0) / R.lock_number
    C = complex(lon_cyclic, lat_cyclic * d) * (-complex(1.0, -eps0) / math.sqrt(1.0 + eps0 * eps0))
    # ---- thrust without inflow: C_T = (sigma a / 4)(A2 - lambda), with
    #      A2 = theta_75 (mu^2 + 2/3) - theta_tw mu^2 / 4 + Re(conj(m) (C + W / 2))
    A2 = th * (mu2 + 2.0 / 3.0) - mu2 * (tw / 4.0) + (m.conjugate() * (C + W * 0.5)).real
    # ---- inflow (Glauert): lambda_i = kappa u, u s = C_T / 2, lambda = lambda_i - wz
    #      in ground effect the same thrust induces g = k^(-3/2) of it (the module notes)
    k_ge = ground_effect_at(R, height)
    lam_i = glauert_inflow_ground_at((A2 + wz) * (sa / 8.0), wz, mu2, sa, R.kappa, k_ge ** -1.5)
    lam = lam_i - wz
    ct2 = A2 - lam                                # 4 C_T / (sigma a)
    T = ct2 * (0.5 * (0.5 * sa * R.disc_area * R.tip_speed * R.tip_speed) * rho)
    # ---- flapping (Padfield 3.2.1): Lock number gamma, hinge-offset term eps
    gam = R.lock_number / RHO_SEA_LEVEL * rho
    eps = 8.0 * (R.nu2 - 1.0) / gam
    # coning beta_0 = gamma/nu^2 [ct2/6 + theta_75/72 + mu^2 (theta_tw/32 - theta_75/24)
    # + theta_tw/160] (the module's form, with the cyclic and rate terms inside ct2)
    b0 = ((ct2 * 12.0 + th) + mu2 * (tw * 72.0 / 32.0 - th * 3.0) + tw * 72.0 / 160.0) * (gam / (72.0 * R.nu2))
    ac = complex(lam * 2.0 - th * (8.0 / 3.0), b0 * (4.0 / 3.0))  # 2 lambda - 8/3 theta_75 + 4/3 i beta_0
    mh = m * m * 0.5                                                 # m^2 / 2
    # G = m (2 lambda - 8/3 theta_75 + 4/3 i beta_0) - (1 + mu^2) C - m^2/2 conj(C) - (1 + 16 i / gamma) W
    G = m * ac - C * (mu2 + 1.0) - mh * C.conjugate() - W * complex(1.0, 16.0 / gam)
    # longitudinal inflow gradient (wake skew): + i f lambda_i m / (|(mu, lambda)| + |lambda|)
    G += m * (complex(0.0, lam_i * R.inflow_gradient_factor) / (math.sqrt(mu2 + lam * lam) + abs(lam) + _TINY))
    # TPP tilt from the shaft, forward + i right: tau = -i B
    #   = [(1 + i eps) G + m^2/2 conj(G)] / (1 + eps^2 - mu^4/4)
    tau = (G * complex(1.0, eps) + mh * G.conjugate()) / ((1.0 + eps * eps) - mu2 * mu2 * 0.25)
    tx = tau.real
    ty = tau.imag * d
    # ---- power: induced T lambda_i Omega R + profile sigma cd0/8 (1 + K mu^2) rho A (Omega R)^3
    p_i = T * lam_i * R.tip_speed
    p_0 = (mu2 * R.profile_power_mu_factor + 1.0) * (R.solidity * R.cd0 / 8.0 * R.disc_area * R.tip_speed ** 3 * rho)
    hub_loads(R, 1.0, T, tx, ty, abs(tau), vx, vy, vz, p_i, p_0, d, rho, out)
    out.inflow_ratio = lam
    out.induced_inflow_ratio = lam_i
    out.advance_ratio = math.sqrt(mu2)
    out.coning = b0
    out.flap_lon = -tx
    out.flap_lat = ty
    out.thrust_coefficient = ct2 * (0.25 * sa)
    out.ground_effect = k_ge


@jit
def hub_loads(R, s, T, tx, ty, tilt, vx, vy, vz, p_i, p_0, d, rho, out):
    """The loads on the airframe at the hub of a rotor turning at ``s`` times its rated speed
    with its TPP tilted ``tx`` forward, ``ty`` right from the shaft (rad; ``tilt`` their
    magnitude), thrust ``T``, induced and profile powers ``p_i``, ``p_0`` (W) and hub velocity
    ``(vx, vy, vz)`` (m/s, relative to the air) into ``out``: the thrust along the TPP normal
    ``(tx, ty, -1) / |.|``, the profile H-force ``-sigma cd0 / 4 rho A (Omega R)^2 mu`` (in
    plane, Johnson ch. 5); the power ``p_i + p_0 +`` the parasite ``F . v_rel``, the torque
    ``Q = P / Omega``; the hub moment ``K_h`` (``~ Omega^2``) times the tilt (right, -forward)
    and the torque reaction ``direction Q`` about z. :func:`rotor_loads` (``s = 1``, its
    quasi-static tilt) and :func:`tpp_state_loads` (the tilt a state) share it."""
    ts = R.tip_speed * s
    iv = 1.0 / ts
    nx, ny = vx * iv, vy * iv
    kd = 0.25 * R.solidity * R.cd0 * R.disc_area * ts * ts * rho
    sc = T / hyp(1.0, tilt)
    F = out.force_b
    F[0] = tx * sc - nx * kd
    F[1] = ty * sc - ny * kd
    F[2] = -sc
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * (1.0 / (R.omega * s))
    kh = R.hub_stiffness * (s * s)
    M = out.moment_b
    M[0] = ty * kh
    M[1] = tx * -kh
    M[2] = Q * d
    out.thrust = T
    out.power = P
    out.torque = Q
    out.power_induced = p_i
    out.power_profile = p_0
    out.power_parasite = p_p


@jit
def tpp_time_constant(R, speed_ratio, rho):
    """The first-order TPP time constant ``16 / (gamma Omega)``, s (Chen, NASA TM 78575, 1980;
    Padfield 2007 sec. 3.2.1: the flapping's low-frequency response, the aerodynamic flap
    damping ``gamma / 8`` against the gyroscopic ``2 Omega``), the Lock number ``gamma`` at
    the air density, ``Omega`` the rotor's speed."""
    return 16.0 / (R.lock_number / RHO_SEA_LEVEL * rho * R.omega * speed_ratio)


@jit
def tpp_state_loads(R, speed_ratio, vx, vy, vz, tilt_x, tilt_y, direction, rho, out, rate):
    """Rotor flapping as states (``[rotor] flapping = "first-order"``): ``out`` holds
    :func:`rotor_loads_at_speed`'s loads of this state with its quasi-static tilt
    ``(-flap_lon, flap_lat)``; the TPP is instead at the state's tilt ``(tilt_x, tilt_y)``
    (forward, right from the shaft, rad), which lags the quasi-static one with the time
    constant of :func:`tpp_time_constant`::

        d tilt / dt = (tilt_quasi_static - tilt) / tau

    (Chen's first-order TPP model: its steady state is the quasi-static flapping, the body
    rates' terms included, and a shaft that starts to turn leaves the disc behind at first,
    ``d tilt / dt = -rate``). Thrust and coning stay quasi-static (to first order the
    flapping drops out of the thrust in the hub plane; coning is faster). Writes the
    loads at the state's tilt (:func:`hub_loads`) and the state's rates ``rate[0:2]``;
    ``flap_lon``, ``flap_lat`` then report the state."""
    tau = tpp_time_constant(R, speed_ratio, rho)
    rate[0] = (-out.flap_lon - tilt_x) / tau
    rate[1] = (out.flap_lat - tilt_y) / tau
    hub_loads(R, speed_ratio, out.thrust, tilt_x, tilt_y, hyp(tilt_x, tilt_y), vx, vy, vz,
              out.power_induced, out.power_profile, direction, rho, out)
    out.flap_lon = -tilt_x
    out.flap_lat = tilt_y


@jit
def rotor_loads_at_speed(R, speed_ratio, vx, vy, vz, p, q, collective, lat_cyclic, lon_cyclic,
                         direction, rho, height, out):
    """:func:`rotor_loads` of the rotor turning at ``speed_ratio`` times its rated speed
    (the rotor-rpm control point, issue 27), by dynamic similarity: every term of the
    model is a function of the velocities and rates over ``Omega R`` and ``Omega`` (``mu``,
    ``lambda``, ``p / Omega``; the hub stiffness ``K_h ~ Omega^2``, the Lock number and the
    ground effect's ``z / R`` do not depend on it), so at ``s Omega`` the ratios are those
    at ``Omega`` for ``v / s`` and ``(p, q) / s``, and forces, moments, thrust and torque
    scale by ``s^2``, the powers by ``s^3``. ``speed_ratio = 1`` is :func:`rotor_loads`
    exactly (checked against the model rebuilt at the new tip speed in the tests)."""
    si = 1.0 / speed_ratio
    rotor_loads(R, vx * si, vy * si, vz * si, p * si, q * si, collective, lat_cyclic, lon_cyclic,
                direction, rho, height, out)
    scale_to_speed(out, speed_ratio)


@jit
def scale_to_speed(out, speed_ratio):
    """Scale a rotor's or propeller's output record (:data:`ROTOR_OUT`,
    :data:`~hla_mj.forces.propeller.PROPELLER_OUT`) computed at ``v / s`` to the speed
    ratio ``s``: forces, moments, thrust and torque by ``s^2``, the powers by ``s^3``
    (dynamic similarity, :func:`rotor_loads_at_speed`); nothing at ``s = 1``."""
    if speed_ratio != 1.0:
        s2 = speed_ratio * speed_ratio
        s3 = s2 * speed_ratio
        for k in range(3):
            out.force_b[k] *= s2
            out.moment_b[k] *= s2
        out.thrust *= s2
        out.torque *= s2
        out.power *= s3
        out.power_induced *= s3
        out.power_profile *= s3
        out.power_parasite *= s3


@jit_batch
def _rotor_batch(R, V, Om, th, lat, lon, d, rho, h, out):
    for j in range(V.shape[0]):
        rotor_loads(R, V[j, 0], V[j, 1], V[j, 2], Om[j, 0], Om[j, 1], th[j], lat[j], lon[j], d[j],
                    rho[j], h[j], out[j])


@jit_batch
def _inflow_batch(C, wz, mu2, sa, kappa, out):
    for j in range(C.shape[0]):
        out[j] = glauert_inflow_at(C[j], wz[j], mu2[j], sa, kappa)


def rotor_forces(params: RotorParams, v_rel_b, omega_b, collective, lat_cyclic, lon_cyclic,
                 direction, rho, height=math.inf) -> RotorLoads:
    """Quasi-static loads of a batch of rotors.

    Parameters
    ----------
    params : RotorParams
    v_rel_b : array_like, (..., 3)
        Hub velocity relative to the local air, body axes (x forward, y right,
        z down), m/s. ``v_rel_b[..., 2] > 0`` is descending.
    omega_b : array_like, (..., 3) or (3,)
        Body angular rates p, q, r, rad/s.
    collective : array_like, (...)
        Blade pitch at 75 % radius, rad.
    lat_cyclic : array_like, (...)
        Lateral cyclic, rad; positive tilts the TPP to the right (+y).
    lon_cyclic : array_like, (...)
        Longitudinal cyclic, rad; positive tilts the TPP forward (+x).
    direction : array_like, (...)
        +1 counter-clockwise seen from above, -1 clockwise.
    rho : float or array_like, (...)
        Air density, kg/m^3.
    height : float or array_like, (...)
        Height of the hub above the ground, m (ground effect); default out of it.

    Returns
    -------
    RotorLoads
        Forces, moments, powers, inflow and flapping (see its fields).

    Notes
    -----
    The batch shape is that of ``v_rel_b[..., 0] * direction`` and, if
    larger, of ``collective``; the other inputs broadcast to it.
    """
    shape, (v, om, th, lat, lon, d, r, h) = batch(
        (v_rel_b, True), (omega_b, True), (collective, False), (lat_cyclic, False),
        (lon_cyclic, False), (direction, False), (rho, False), (height, False))
    out = new_record(ROTOR_OUT, v.shape[0])
    _rotor_batch(rotor_record(params), v, om, th, lat, lon, d, r, h, out)
    return loads_from(RotorLoads, out, shape)


def glauert_inflow(C, wz, mu2, sa, kappa):
    """Mean induced inflow ``lambda_i = kappa u`` of Glauert's momentum theory.

    ``u sqrt(mu^2 + delta^2 + (u - wz)^2) = C - kappa (sigma a / 8) u`` (``C`` the
    thrust term ``C_T / 2`` at ``lambda = lambda_c`` times ..., ``wz = -lambda_c``), with
    the vortex-ring blend ``delta^2 = c_vrs w^2 / (|C| (|C| + wz^2))``, ``w = wz C``
    where the axial flow opposes the thrust: :data:`NEWTON_ITERATIONS` Newton steps from
    the exact axial-flight root (the module notes). Shared by rotor and propeller.
    """
    shape, (c, w, m2) = batch((C, False), (wz, False), (mu2, False))
    out = np.empty(c.shape[0])
    _inflow_batch(c, w, m2, float(sa), float(kappa), out)
    return out.reshape(shape)


def trim_collective(params: RotorParams, thrust_N, rho, v_rel_b=(0.0, 0.0, 0.0),
                    omega_b=(0.0, 0.0, 0.0), lat_cyclic=0.0, lon_cyclic=0.0, direction=1.0,
                    iterations: int = 4):
    """Collective giving a required thrust, by vectorized Newton steps.

    Starts from the hover closed form (momentum theory with ``kappa``) and
    refines with :func:`rotor_forces` and a centred-difference slope, a
    fixed number of times (no data-dependent loop).

    Parameters
    ----------
    params : RotorParams
    thrust_N : array_like, (...)
        Required thrust, N (along the TPP normal).
    rho : float
        Air density, kg/m^3.
    v_rel_b, omega_b, lat_cyclic, lon_cyclic, direction
        As in :func:`rotor_forces` (broadcast); default hover, no cyclic.
    iterations : int
        Newton steps.

    Returns
    -------
    collective : ndarray, (...)
        Pitch at 75 % radius, rad.
    loads : RotorLoads
        Loads at that collective.
    """
    T = np.asarray(thrust_N, dtype=float)
    v = np.broadcast_to(np.asarray(v_rel_b, dtype=float), T.shape + (3,))
    om = np.broadcast_to(np.asarray(omega_b, dtype=float), T.shape + (3,))
    lat = np.broadcast_to(lat_cyclic, T.shape)
    lon = np.broadcast_to(lon_cyclic, T.shape)
    dr = np.broadcast_to(direction, T.shape)
    sa = params.solidity * params.lift_slope
    ct = T / (rho * params.disc_area * params.tip_speed ** 2)
    li = np.sign(ct) * np.sqrt(0.5 * params.kappa * np.abs(ct))
    th = 3.0 * (2.0 * ct / sa + 0.5 * li)                 # hover closed form
    h = 1e-5
    for _ in range(iterations):
        tp = rotor_forces(params, v, om, th + h, lat, lon, dr, rho).thrust
        tm = rotor_forces(params, v, om, th - h, lat, lon, dr, rho).thrust
        t0 = rotor_forces(params, v, om, th, lat, lon, dr, rho).thrust
        th = th - (t0 - T) * (2.0 * h) / (tp - tm)
    return th, rotor_forces(params, v, om, th, lat, lon, dr, rho)


def hover_collective(params: RotorParams, thrust_N, rho):
    """Hover collective (rad, pitch at 75 % radius) for a thrust (N), vectorized."""
    return trim_collective(params, thrust_N, rho)[0]


def hover_power(params: RotorParams, thrust_N, rho):
    """Hover trim of a batch of rotors.

    Parameters
    ----------
    params : RotorParams
    thrust_N : array_like, (...)
        Thrust per rotor, N.
    rho : float
        Air density, kg/m^3.

    Returns
    -------
    collective : ndarray, (...)
        rad (pitch at 75 % radius).
    power : ndarray, (...)
        Shaft power, W.
    figure_of_merit : ndarray, (...)
        Ideal power T^1.5 / sqrt(2 rho A) over the shaft power.
    """
    th, loads = trim_collective(params, thrust_N, rho)
    T = np.asarray(thrust_N, dtype=float)
    ideal = np.abs(T) ** 1.5 / math.sqrt(2.0 * rho * params.disc_area)
    return th, loads.power, ideal / loads.power
