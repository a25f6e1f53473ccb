"""Quasi-steady viscous aerodynamics of the bare hull (tail off).

The inviscid potential-flow loads of the hull, including the Munk moment
``(m33 - m11) u w``, belong to :mod:`hla_mj.forces.added_mass`. This module adds
what viscosity changes, so that the total hull load is::

    Kirchhoff velocity terms (added_mass)  +  hull_forces (this module)

and :func:`hull_forces` returns the sum of

1. **Axial drag** ``X = -1/2 rho C_D0 Vol^(2/3) u |u|`` (Hoerner, Fluid-
   Dynamic Drag, ch. 6): ``q C_D0 Vol^(2/3)`` at zero incidence, falling as
   ``cos^2`` of the incidence, reversing in reverse flow.

2. **Viscous cross-flow** (Allen & Perkins, NACA TR 1048, 1951): each strip
   ``dx`` of the hull of radius ``r(x)`` is a finite-length cylinder in the
   local cross-flow ``c(x) = (v + r x, w - q x)`` (body-axis y, z components
   of the station's velocity relative to the air, ``x`` forward of the
   c.v.)::

       df = -eta C_dc (rho / 2) 2 r(x) |c(x)| c(x) dx

   The rotation terms ``r x`` and ``-q x`` give the hull damping; because
   ``|c| c`` is quadratic, the damping moment's slope ``dM/dq`` is
   ``-2 eta C_dc rho |w| int r x^2 dx`` — zero in axial flight and growing
   with incidence (the paper's "w_h alpha and v_h q dependency in the hull
   damping model", Fig. 2d). Integrated with ``n`` Gauss-Legendre stations.

3. **Viscous modification of the potential flow** (Jones & DeLaurier,
   J. Aircraft 20(2), 1983): slender-body theory gives each strip the
   normal force ``f = u d(m' c)/dx`` with ``m' = k rho S(x)``; it sums to
   zero force and to Munk's moment. Separation on the aft body destroys it
   behind the separation station ``x_s``. Keeping the strips upstream of
   ``x_s`` only and integrating analytically (upstream = forward part for
   ``u > 0``, aft part for ``u < 0``)::

       F_yz = -k rho S_s (|u| c0 + u x_s c1)
       G    =  k rho [u (x_s S_s + V_f) c0 + |u| (x_s^2 S_s + Q_f) c1]

   with ``c0 = (v, w)``, ``c1 = (r, -q)``, ``S_s = S(x_s)``, ``V_f`` and
   ``Q_f`` the volume and first volume moment of the hull ahead of
   ``x_s``, and the moment ``M = G_z``, ``N = -G_y``. The module returns
   these truncated potential loads minus the full Munk moment that
   :mod:`hla_mj.forces.added_mass` applies (weighted by regime, item 4), so that
   the sum is the truncated (Jones & DeLaurier) potential flow. This gives a net hull lift, cuts Munk's destabilizing moment
   (by 43 % for the example hull at ``x_s`` = 0.8 L) and adds a linear
   pitch/yaw damping ``-k rho |u| (x_s^2 S_s + Q_f) q`` present in axial
   flight. ``k = (m33 - m11) / (rho Vol)`` is the same coefficient as the
   Munk moment's (``k2 - k1`` of the [added_mass] method, the hull's own meridian's
   or Lamb's spheroid's, times the [added_mass] factors).

4. **Regimes**: attached flow (the above) up to the total incidence
   ``alpha_1`` (stall / vortex breakdown, the paper: ~35 deg), predominantly
   cross-flow beyond ``alpha_2``: there the forebody's potential lift is
   taken as destroyed by separation (``g = 0``) and only the fraction
   ``f_cf`` of the Munk moment is kept (``f_cf = 0``: fully separated, only
   the cross-flow remains, whose centre of pressure, the planform centroid,
   is the c.v. of this fore-aft symmetric hull; ``f_cf = 1``: Jorgensen,
   NASA TR R-474, 1977, who keeps the slender-body potential term at every
   incidence). The returned potential part is
   ``g (F, G) + ((1 - g) f_cf - 1) Munk``. Between the regimes ``g`` falls
   by a C1 smoothstep of the incidence. The incidence is the total cross-flow
   angle ``atan2(sqrt(v^2 + w^2), |u|)`` in [0, 90 deg], so pitch and yaw
   are exactly equal and reverse flow mirrors forward flow.

Every term is a smooth (C1) function of the velocities and is zero at zero
airspeed and rate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from hla_mj.core.compiled import batch, cached_record, hyp, jit, jit_batch, params_dtype, smoothstep_down
from hla_mj.core.geometry import hull_radius
from hla_mj.core.units import DEG, FT, FT3
from hla_mj.core.validation import ParameterError, get_float, get_int, get_str
from hla_mj.forces.added_mass import lamb_coefficients
from hla_mj.forces.apparent_mass_shape import HULL_METHODS, hull_unit_solution, read_meridian

__all__ = ["HullAeroParams", "HULL", "MAX_STRIPS", "hull_record", "hull_loads", "potential_weight_at", "hull_forces",
           "potential_weight"]


#: Strip stations the compiled hull holds at most.
MAX_STRIPS = 64


@dataclass(frozen=True, eq=False)
class HullAeroParams:
    """Parameters of the viscous hull model, SI.

    Attributes
    ----------
    length, diameter : float
        Hull length and maximum diameter, m.
    volume : float
        Hull volume, m^3.
    axial_drag_coefficient : float
        ``C_D0`` on ``volume^(2/3)``.
    crossflow_drag_coefficient, crossflow_efficiency : float
        Allen & Perkins ``C_dc`` of the circular sections and the finite-length
        factor ``eta``.
    separation_station : float
        Jones & DeLaurier separation station, fraction of the length from the
        leading end (nose in forward flight).
    alpha_1, alpha_2 : float
        End of attached flow and start of predominantly cross-flow, rad.
    munk_factor : float
        ``(m33 - m11) / (rho volume)``, the potential-flow coefficient of the
        Munk moment in :mod:`hla_mj.forces.added_mass`.
    profile_exponent : float
        Exponent n of the hull meridian profile (:func:`hla_mj.core.geometry.hull_radius`).
    crossflow_munk_fraction : float
        Fraction ``f_cf`` of the Munk moment kept in the cross-flow regime.
    x_stations : ndarray (n,)
        Strip-integration stations, m forward of the c.v.
    planform_weights : ndarray (n,)
        Weights ``b_i`` with ``sum b_i f(x_i) ~ int 2 r(x) f(x) dx``, m^2
        (scaled so that ``sum b_i`` is the exact planform area).
    x_sep, area_sep, jd_c0, jd_c1 : float
        ``x_s`` (m, negative: aft), ``S_s`` (m^2), ``x_s S_s + V_f`` (m^3) and
        ``x_s^2 S_s + Q_f`` (m^4) of the Jones & DeLaurier truncation.
    strip_count : int
        Number of strip stations (at most :data:`MAX_STRIPS`).
    """

    length: float
    diameter: float
    volume: float
    axial_drag_coefficient: float
    crossflow_drag_coefficient: float
    crossflow_efficiency: float
    separation_station: float
    alpha_1: float
    alpha_2: float
    munk_factor: float
    profile_exponent: float
    crossflow_munk_fraction: float
    x_stations: np.ndarray = field(repr=False)
    planform_weights: np.ndarray = field(repr=False)
    x_sep: float = 0.0
    area_sep: float = 0.0
    jd_c0: float = 0.0
    jd_c1: float = 0.0
    strip_count: int = 0

    # ------------------------------------------------------------------
    @classmethod
    def build(cls, *, length: float, diameter: float, volume: float, profile_exponent: float,
              axial_drag_coefficient: float, crossflow_drag_coefficient: float,
              crossflow_efficiency: float, separation_station: float, alpha_1: float,
              alpha_2: float, munk_factor: float, crossflow_munk_fraction: float = 0.0,
              strip_count: int = 20) -> "HullAeroParams":
        """Derive the strip and truncation integrals from SI inputs.

        Parameters are as the class attributes (SI, angles in rad);
        ``strip_count`` is the number of Gauss-Legendre stations.
        """
        L, n = length, profile_exponent
        half = 0.5 * L
        # Strip stations and planform weights.
        xi, wg = np.polynomial.legendre.leggauss(strip_count)
        x = half * xi
        r = hull_radius(half - x, L, diameter, n)
        b = 2.0 * r * wg * half
        s_fine = np.linspace(0.0, L, 200001)
        r_fine = hull_radius(s_fine, L, diameter, n)
        planform = float(np.trapezoid(2.0 * r_fine, s_fine))
        b = b * (planform / b.sum())
        # Jones & DeLaurier truncation integrals, with the section areas
        # scaled so that the profile holds exactly the stated volume.
        x_fine = half - s_fine
        area = np.pi * r_fine ** 2
        scale = volume / float(np.trapezoid(area, s_fine))
        area *= scale
        x_s = half - separation_station * L
        area_s = float(scale * np.pi * hull_radius(half - x_s, L, diameter, n) ** 2)
        fwd = x_fine >= x_s
        xf, af = x_fine[fwd][::-1], area[fwd][::-1]
        v_f = float(np.trapezoid(af, xf))
        q_f = float(np.trapezoid(af * xf, xf))
        jd0 = x_s * area_s + v_f
        jd1 = x_s * x_s * area_s + q_f
        return cls(length=L, diameter=diameter, volume=volume,
                   axial_drag_coefficient=axial_drag_coefficient,
                   crossflow_drag_coefficient=crossflow_drag_coefficient,
                   crossflow_efficiency=crossflow_efficiency,
                   separation_station=separation_station, alpha_1=alpha_1, alpha_2=alpha_2,
                   munk_factor=munk_factor, profile_exponent=n,
                   crossflow_munk_fraction=crossflow_munk_fraction, x_stations=x,
                   planform_weights=b, x_sep=x_s, area_sep=area_s, jd_c0=jd0, jd_c1=jd1,
                   strip_count=strip_count)

    @classmethod
    def from_toml(cls, section: Mapping[str, Any], hull_section: Mapping[str, Any],
                  added_mass_section: Mapping[str, Any] | None = None, *,
                  path: str = "hull_aero", hull_path: str = "hull",
                  added_mass_path: str = "added_mass") -> "HullAeroParams":
        """Read ``[hull_aero]`` (with ``[hull]`` and ``[added_mass]``) of a vehicle file.

        Parameters
        ----------
        section : mapping
            The ``[hull_aero]`` table (paper units, unit in the key).
        hull_section : mapping
            The ``[hull]`` table: ``length_ft``, ``diameter_ft``,
            ``volume_ft3``, ``profile_exponent``.
        added_mass_section : mapping, optional
            The ``[added_mass]`` table; its ``axial_factor`` and
            ``transverse_factor`` scale Lamb's ``k1``, ``k2`` exactly as
            :func:`hla_mj.forces.added_mass.spheroid_added_mass` does, so that the
            Munk moment this model modifies is the one applied there.
            Absent: factors 1.
        path, hull_path, added_mass_path : str
            Dotted paths used in error messages.

        Raises
        ------
        ParameterError
            Naming the field and the accepted range.
        """
        h = hull_section
        length = get_float(h, "length_ft", hull_path, 10.0, 2000.0, unit="ft") * FT
        diameter = get_float(h, "diameter_ft", hull_path, 1.0, 2000.0, unit="ft") * FT
        if not length > diameter:
            raise ParameterError(f"{hull_path}.length_ft: must exceed diameter_ft "
                                 f"(prolate hull), got {length / FT:g} <= {diameter / FT:g}")
        volume = get_float(h, "volume_ft3", hull_path, 1e3, 1e9, unit="ft3") * FT3
        n = get_float(h, "profile_exponent", hull_path, 1.0, 10.0, lo_open=True)
        s = section
        cd0 = get_float(s, "axial_drag_coefficient", path, 0.005, 0.2)
        cdc = get_float(s, "crossflow_drag_coefficient", path, 0.1, 2.0)
        eta = get_float(s, "crossflow_efficiency", path, 0.1, 1.0)
        sep = get_float(s, "separation_station", path, 0.5, 1.0)
        a1 = get_float(s, "alpha_1_deg", path, 5.0, 80.0, unit="deg")
        a2 = get_float(s, "alpha_2_deg", path, 10.0, 90.0, unit="deg")
        if not a2 >= a1 + 2.0:
            raise ParameterError(f"{path}.alpha_2_deg: {a2:g} must exceed alpha_1_deg "
                                 f"({a1:g}) by at least 2 deg")
        fcf = get_float(s, "crossflow_munk_fraction", path, 0.0, 1.0)
        nstrip = get_int(s, "strip_count", path, 8, 64, default=20)
        fa = ft = 1.0
        method, panels, meridian = "spheroid", 240, None
        if added_mass_section is not None:
            fa = get_float(added_mass_section, "axial_factor", added_mass_path, 0.0, 3.0, default=1.0)
            ft = get_float(added_mass_section, "transverse_factor", added_mass_path, 0.0, 3.0,
                           default=1.0)
            method = get_str(added_mass_section, "method", added_mass_path, tuple(HULL_METHODS))
            panels = get_int(added_mass_section, "panel_count", added_mass_path, 60, 800, default=240)
            meridian = read_meridian(added_mass_section, added_mass_path, method, length, volume)
        if method == "panel":
            # the same coefficients as the hull's matrix (hla_mj.vehicle.apparent_mass):
            # (m33 - m11) / (rho Vol) of the hull's own meridian (or the one given as points)
            M1, _, _ = hull_unit_solution(length, diameter, n, panels, meridian)
            k1, k2 = M1[0, 0] / volume, M1[2, 2] / volume
        else:
            k1, k2, _ = lamb_coefficients(length / diameter)
        return cls.build(length=length, diameter=diameter, volume=volume, profile_exponent=n,
                         axial_drag_coefficient=cd0, crossflow_drag_coefficient=cdc,
                         crossflow_efficiency=eta, separation_station=sep,
                         alpha_1=a1 * DEG, alpha_2=a2 * DEG, munk_factor=ft * k2 - fa * k1,
                         crossflow_munk_fraction=fcf, strip_count=nstrip)


#: The hull's compiled parameters, by the names of :class:`HullAeroParams`.
HULL = params_dtype(HullAeroParams, {"x_stations": MAX_STRIPS, "planform_weights": MAX_STRIPS})


def hull_record(p: HullAeroParams):
    """``p`` as a :data:`HULL` record (built once per parameter object)."""
    return cached_record(p, HULL)


@jit
def potential_weight_at(h, u, v, w):
    """Regime weight ``g`` of the potential-flow loads (1 attached, 0 cross-flow): the C1
    smoothstep of the total incidence ``atan2(sqrt(v^2 + w^2), |u|)`` from ``alpha_1`` to
    ``alpha_2`` (the module's item 4)."""
    return smoothstep_down(math.atan2(hyp(v, w), abs(u)), h.alpha_1, h.alpha_2)


@jit
def hull_loads(h, u, v, w, p, q, r, rho, F, M, strips):
    """Viscous hull force ``F`` and moment ``M`` about the c.v. (paper body axes, N and
    N m) of one state: the module's items 1 to 4, term by term. ``h`` a :data:`HULL`
    record; ``(u, v, w)`` the c.v.'s velocity relative to the air, ``(p, q, r)`` the body
    rates, ``rho`` the air density. ``strips`` (:data:`MAX_STRIPS`, 2) receives each
    strip's viscous cross-flow force (body y, z; N) at its station ``h.x_stations[i]``
    (item 2, strip by strip: the loads :mod:`hla_mj.forces.hull_stations` integrates)."""
    au = abs(u)
    # 1. Axial drag, -1/2 C_D0 Vol^(2/3) u |u| (per unit density).
    X = -0.5 * h.axial_drag_coefficient * h.volume ** (2.0 / 3.0) * (u * au)
    # 2. Allen & Perkins viscous cross-flow: strip i at x_i sees c_i = (v + r x_i, w - q x_i)
    #    and feels -eta C_dc / 2 b_i |c_i| c_i; its moment about the c.v. is x cross f.
    k_cf = 0.5 * h.crossflow_efficiency * h.crossflow_drag_coefficient
    Y_cf = Z_cf = M_cf = N_cf = 0.0
    for i in range(int(h.strip_count)):
        x = h.x_stations[i]
        b = h.planform_weights[i]
        cy = v + r * x
        cz = w - q * x
        c = hyp(cy, cz)
        fy = -k_cf * b * c * cy
        fz = -k_cf * b * c * cz
        strips[i, 0] = fy * rho
        strips[i, 1] = fz * rho
        Y_cf += fy
        Z_cf += fz
        M_cf -= x * fz
        N_cf += x * fy
    # 3. Jones & DeLaurier potential flow truncated at x_s, with c0 = (v, w), c1 = (r, -q):
    #    F = -k S_s (|u| c0 + u x_s c1),  G = k [(x_s S_s + V_f) u c0 + (x_s^2 S_s + Q_f) |u| c1],
    #    and Munk's moment (of hla_mj.forces.added_mass) as G_munk = k Vol u c0.
    k = h.munk_factor
    Y_jd = -k * h.area_sep * (au * v + u * h.x_sep * r)
    Z_jd = -k * h.area_sep * (au * w - u * h.x_sep * q)
    Gy_jd = k * (h.jd_c0 * u * v + h.jd_c1 * au * r)
    Gz_jd = k * (h.jd_c0 * u * w - h.jd_c1 * au * q)
    Gy_munk = k * h.volume * u * v
    Gz_munk = k * h.volume * u * w
    # 4. Regimes: g = 1 attached, 0 cross-flow; the potential part is
    #    g (F, G) + ((1 - g) f_cf - 1) G_munk.
    g = potential_weight_at(h, u, v, w)
    f_munk = (1.0 - g) * h.crossflow_munk_fraction - 1.0
    Gy = g * Gy_jd + f_munk * Gy_munk
    Gz = g * Gz_jd + f_munk * Gz_munk
    F[0] = X * rho
    F[1] = (g * Y_jd + Y_cf) * rho
    F[2] = (g * Z_jd + Z_cf) * rho
    M[0] = 0.0
    M[1] = (Gz + M_cf) * rho                 # M = G_z
    M[2] = (-Gy + N_cf) * rho                # N = -G_y


@jit_batch
def _hull_batch(h, V, W, rho, F, M):
    strips = np.empty((MAX_STRIPS, 2))
    for j in range(V.shape[0]):
        hull_loads(h, V[j, 0], V[j, 1], V[j, 2], W[j, 0], W[j, 1], W[j, 2], rho[j], F[j], M[j], strips)


@jit_batch
def _weight_batch(h, V, g):
    for j in range(V.shape[0]):
        g[j] = potential_weight_at(h, V[j, 0], V[j, 1], V[j, 2])


def potential_weight(p: HullAeroParams, v_rel_b: np.ndarray) -> np.ndarray:
    """Regime weight ``g`` of the potential-flow loads (1 attached, 0 cross-flow).

    Parameters
    ----------
    p : HullAeroParams
    v_rel_b : array (..., 3)
        Velocity of the c.v. relative to the air, body axes, m/s.

    Returns
    -------
    ndarray (...)
        ``g`` in [0, 1], a C1 function of the total incidence.
    """
    shape, (v,) = batch((v_rel_b, True))
    g = np.empty(v.shape[0])
    _weight_batch(hull_record(p), v, g)
    return g.reshape(shape)


def hull_forces(p: HullAeroParams, v_rel_b: np.ndarray, omega_b: np.ndarray,
                rho: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Viscous quasi-steady hull force and moment about the c.v.

    Parameters
    ----------
    p : HullAeroParams
    v_rel_b : array (..., 3)
        Velocity of the hull c.v. relative to the local air, body axes
        (x forward, y right, z down), m/s.
    omega_b : array (..., 3)
        Body angular velocity (p, q, r), rad/s.
    rho : float or array (...)
        Air density, kg/m^3.

    Returns
    -------
    force_b : ndarray (..., 3)
        Force on the hull, N, body axes.
    moment_b : ndarray (..., 3)
        Moment about the c.v., N m, body axes. Excludes the inviscid Munk
        moment of :func:`hla_mj.forces.added_mass.kirchhoff_velocity_terms`, which
        must be added to it (this function's moment already contains the
        correction that turns it into the separated-flow value).
    """
    shape, (v, om, r) = batch((v_rel_b, True), (omega_b, True), (rho, False))
    F = np.empty(v.shape)
    M = np.empty(v.shape)
    _hull_batch(hull_record(p), v, om, r, F, M)
    return F.reshape(shape + (3,)), M.reshape(shape + (3,))
