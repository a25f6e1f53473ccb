"""Quasi-steady aerodynamics of the 45-deg vee-tail, panel by panel.

Each of the two panels (0 = right, 1 = left) is a low-aspect-ratio lifting
surface rooted on the hull above its axis (upright vee, dihedral ``Gamma``),
with span direction ``s`` and normal ``n`` (both perpendicular to body x)::

    s_0 = (0,  cos G, -sin G)    n_0 = (0,  sin G, cos G)
    s_1 = (0, -cos G, -sin G)    n_1 = (0, -sin G, cos G)

Only the velocity in the panel's chord plane (x, n) matters (independence
principle): ``u_p = V.x``, ``w_p = V.n``, panel angle of attack
``alpha_p = atan2(w_p, u_p)`` (the paper's ``tan^-1(w/u)``). The panel force
lies in that plane, so it is always normal to the span.

Attached flow (panel incidence below ``alpha_1p``):
    ``C_L = a sin(alpha_p) cos(alpha_p)``, ``C_D = C_D0 + C_L^2 / (pi A_e e)``
    with the Helmbold / DATCOM 4.1.3.2 low-aspect-ratio lift slope
    ``a = eta_t 2 pi A_e / (2 + sqrt(A_e^2 + 4))``, ``A_e = k_ep A`` (the hull
    as end plate, DATCOM 4.3.1.2), ``eta_t`` the efficiency in the hull's
    boundary layer. ``sin cos`` makes reverse flow behave as forward flow
    with the plate reversed.
Cross-flow (beyond ``alpha_2p``):
    flat-plate normal force ``-1/2 rho S C_N90 |w_p| w_p n`` (Hoerner,
    Fluid-Dynamic Drag ch. 3 / Fluid-Dynamic Lift ch. 4) plus skin friction
    ``-1/2 rho S C_D0 |u_p| u_p x``.
Between them a C1 smoothstep in the folded incidence
``atan2(|w_p|, |u_p|)`` blends the two; past ``alpha_1p`` the normal force
falls (stall / vortex breakdown), giving the breaks of the paper's Fig. 2.

The paper defines ``alpha_1``, ``alpha_2`` as *tail* (assembly) angles,
``tan^-1(w_t / u_t)``. A panel of the 45-deg vee sees
``tan alpha_p = tan alpha cos G`` in pitch and ``tan beta sin G`` in yaw, so
the panel angles are ``alpha_ip = atan(tan(alpha_i) cos G)`` (26.3 and
45.3 deg for 35 and 55 deg): the assembly stalls at the paper's 35 deg in
pitch and in yaw alike.

Centre of pressure: at the panel a.c. (quarter mean chord) in attached
forward flow, at three-quarter chord in attached reverse flow, at
mid-chord in the cross-flow regime. The returned panel moment about the
a.c. is that offset times the normal force (zero at small incidence).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from hla_mj.core.compiled import cached_record, jit, jit_batch, params_dtype, ramp
from hla_mj.core.units import DEG, FT, FT2
from hla_mj.core.validation import ParameterError, get_float, get_str
from hla_mj.forces.fin_flap import fin_deflection, fin_mixing_matrix, flap_effectiveness, flap_incidence

__all__ = ["TailParams", "TAIL", "tail_record", "tail_panel_loads", "flap_incidence_at", "tail_forces", "tail_panel_geometry", "tail_loads_about_cv",
           "helmbold_lift_slope"]


def helmbold_lift_slope(aspect_ratio: float) -> float:
    """Helmbold's low-aspect-ratio lift slope, per rad (DATCOM 4.1.3.2, M = 0).

    ``2 pi A / (2 + sqrt(A^2 + 4))``: ``pi A / 2`` for ``A -> 0`` (slender
    wing), ``2 pi`` for ``A -> inf``.
    """
    a = float(aspect_ratio)
    return 2.0 * math.pi * a / (2.0 + math.sqrt(a * a + 4.0))


@dataclass(frozen=True, eq=False)
class TailParams:
    """Vee-tail parameters, SI.

    Attributes
    ----------
    panel_area : float
        Exposed area of one panel, m^2.
    dihedral : float
        Panel dihedral above the horizontal, rad.
    aspect_ratio, end_plate_factor : float
        Exposed panel aspect ratio and the hull's end-plate multiplier.
    efficiency : float
        Lift efficiency ``eta_t`` (hull boundary layer / wake).
    span_efficiency : float
        Induced-drag span efficiency ``e``.
    lift_slope : float
        Panel lift slope ``a`` on the panel area, per rad (efficiency included).
    normal_force_coefficient_90, profile_drag_coefficient : float
        Flat-plate ``C_N90`` and zero-lift ``C_D0``.
    alpha_1, alpha_2 : float
        Assembly (the paper's) stall and cross-flow angles, rad.
    alpha_1_panel, alpha_2_panel : float
        The corresponding panel incidences, rad.
    ac_x, ac_radius : float
        A.c. station forward of the c.v. (negative: aft) and its distance from
        the hull axis, m.
    span, chord : float
        Exposed span and mean chord of a panel, m.
    position_b, normal_b, span_direction_b : ndarray (2, 3)
        A.c. positions relative to the c.v., panel normals and span directions
        in body axes (row 0 right panel, row 1 left panel).
    kinematics : {"panel", "station"}
        Where each panel's airspeed is taken. ``"panel"``: at its own a.c.
        (rigid-body kinematics; a roll rate gives the panels normal velocity
        and the tail roll damping). ``"station"``: at the tail station on the
        hull axis, ``(ac_x, 0, 0)``: pitch and yaw rates act through the tail
        arm, the roll rate does not reach the panels (a single tail incidence
        and sideslip, the classical airship tail model). Either way the forces
        act at the panel a.c. (the vee's rolling moment due to sideslip).
    velocity_point_b : ndarray (2, 3)
        The points whose velocity each panel sees, relative to the c.v., m.
    """

    panel_area: float
    dihedral: float
    aspect_ratio: float
    end_plate_factor: float
    efficiency: float
    span_efficiency: float
    lift_slope: float
    normal_force_coefficient_90: float
    profile_drag_coefficient: float
    alpha_1: float
    alpha_2: float
    alpha_1_panel: float
    alpha_2_panel: float
    ac_x: float
    ac_radius: float
    span: float
    chord: float
    position_b: np.ndarray = field(repr=False)
    normal_b: np.ndarray = field(repr=False)
    span_direction_b: np.ndarray = field(repr=False)
    kinematics: str = "panel"
    velocity_point_b: np.ndarray = field(default=None, repr=False)
    #: Trailing-edge surfaces (the paper's fin control points, issue 27;
    #: hla_mj.forces.fin_flap): chord fraction ``c_f / c``, the correction ``eta_delta`` to
    #: thin-airfoil theory, the deflection limit (rad), the effectiveness ``tau`` (derived),
    #: and the fin mixer (2, 3) from (elevator, rudder, aileron) to each panel's deflection.
    flap_chord_fraction: float = 0.30
    flap_correction: float = 0.80
    flap_limit: float = 25.0 * DEG
    flap_effectiveness: float = 0.0
    fin_mixer: np.ndarray = field(default=None, repr=False)

    @classmethod
    def build(cls, *, total_area: float, dihedral: float, aspect_ratio: float,
              end_plate_factor: float, efficiency: float, span_efficiency: float,
              normal_force_coefficient_90: float, profile_drag_coefficient: float,
              alpha_1: float, alpha_2: float, ac_x: float, ac_radius: float,
              kinematics: str = "panel", flap_chord_fraction: float = 0.30,
              flap_correction: float = 0.80, flap_limit: float = 25.0 * DEG) -> "TailParams":
        """Derive the panel geometry and coefficients from SI inputs (angles in rad)."""
        s_p = 0.5 * total_area
        cg, sg = math.cos(dihedral), math.sin(dihedral)
        a_eff = end_plate_factor * aspect_ratio
        a = efficiency * helmbold_lift_slope(a_eff)
        a1p = math.atan(math.tan(alpha_1) * cg)
        a2p = math.atan(math.tan(alpha_2) * cg)
        span_dir = np.array([[0.0, cg, -sg], [0.0, -cg, -sg]])
        normal = np.array([[0.0, sg, cg], [0.0, -sg, cg]])
        pos = np.array([[ac_x, 0.0, 0.0]] * 2) + ac_radius * span_dir
        if kinematics not in ("panel", "station"):
            raise ParameterError(f"tail.kinematics: expected one of ['panel', 'station'], got {kinematics!r}")
        vel_pt = pos.copy() if kinematics == "panel" else np.array([[ac_x, 0.0, 0.0]] * 2)
        return cls(panel_area=s_p, dihedral=dihedral, aspect_ratio=aspect_ratio,
                   end_plate_factor=end_plate_factor, efficiency=efficiency,
                   span_efficiency=span_efficiency, lift_slope=a,
                   normal_force_coefficient_90=normal_force_coefficient_90,
                   profile_drag_coefficient=profile_drag_coefficient,
                   alpha_1=alpha_1, alpha_2=alpha_2, alpha_1_panel=a1p, alpha_2_panel=a2p,
                   ac_x=ac_x, ac_radius=ac_radius, span=math.sqrt(aspect_ratio * s_p),
                   chord=math.sqrt(s_p / aspect_ratio), position_b=pos, normal_b=normal,
                   span_direction_b=span_dir, kinematics=kinematics, velocity_point_b=vel_pt,
                   flap_chord_fraction=flap_chord_fraction, flap_correction=flap_correction,
                   flap_limit=flap_limit, flap_effectiveness=float(flap_effectiveness(flap_chord_fraction)),
                   fin_mixer=fin_mixing_matrix(normal, pos))

    @classmethod
    def from_toml(cls, section: Mapping[str, Any], hull_section: Mapping[str, Any] | None = None,
                  *, path: str = "tail", hull_path: str = "hull") -> "TailParams":
        """Read the ``[tail]`` table of a vehicle file (paper units, unit in the key).

        Parameters
        ----------
        section : mapping
            The ``[tail]`` table.
        hull_section : mapping, optional
            The ``[hull]`` table; when given, the a.c. must lie within the
            hull's length and outside its radius there.
        path, hull_path : str
            Dotted paths used in error messages.

        Raises
        ------
        ParameterError
            Naming the field and the accepted range.
        """
        s = section
        area = get_float(s, "total_area_ft2", path, 0.0, 1e6, lo_open=True, unit="ft2") * FT2
        gam = get_float(s, "dihedral_deg", path, 10.0, 80.0, unit="deg")
        ar = get_float(s, "panel_aspect_ratio", path, 0.3, 6.0)
        kep = get_float(s, "end_plate_factor", path, 1.0, 2.0)
        eff = get_float(s, "efficiency", path, 0.5, 1.0)
        e = get_float(s, "span_efficiency", path, 0.5, 1.0)
        cn90 = get_float(s, "normal_force_coefficient_90", path, 0.8, 2.0)
        cd0 = get_float(s, "profile_drag_coefficient", path, 0.0, 0.1)
        a1 = get_float(s, "alpha_1_deg", path, 5.0, 80.0, unit="deg")
        a2 = get_float(s, "alpha_2_deg", path, 10.0, 89.0, unit="deg")
        if not a2 >= a1 + 2.0:
            raise ParameterError(f"{path}.alpha_2_deg: {a2:g} must exceed alpha_1_deg "
                                 f"({a1:g}) by at least 2 deg")
        x_ac = get_float(s, "ac_x_ft", path, -2000.0, 2000.0, unit="ft")
        r_ac = get_float(s, "ac_radius_ft", path, 0.0, 1000.0, lo_open=True, unit="ft")
        if hull_section is not None:
            from hla_mj.core.geometry import hull_radius
            length = get_float(hull_section, "length_ft", hull_path, 10.0, 2000.0)
            dia = get_float(hull_section, "diameter_ft", hull_path, 1.0, 2000.0)
            n = get_float(hull_section, "profile_exponent", hull_path, 1.0, 10.0, lo_open=True)
            if not -0.5 * length <= x_ac <= 0.5 * length:
                raise ParameterError(f"{path}.ac_x_ft: {x_ac:g} is outside the hull, accepted "
                                     f"range [{-0.5 * length:g}, {0.5 * length:g}] ft")
            r_h = float(hull_radius(0.5 * length - x_ac, length, dia, n))
            if not r_ac > r_h:
                raise ParameterError(f"{path}.ac_radius_ft: {r_ac:g} must exceed the hull "
                                     f"radius {r_h:.1f} ft at ac_x_ft")
        kin = get_str(s, "kinematics", path, ("panel", "station"), default="panel")
        # the fins' trailing-edge surfaces (defaults: 30 % chord, typical airship elevators
        # and rudders 25-35 %; DATCOM 6.1.1.1's 0.8; 25 deg)
        ef = get_float(s, "flap_chord_fraction", path, 0.0, 1.0, default=0.30)
        ec = get_float(s, "flap_correction", path, 0.0, 1.0, default=0.80)
        el = get_float(s, "flap_limit_deg", path, 0.0, 40.0, unit="deg", default=25.0)
        return cls.build(flap_chord_fraction=ef, flap_correction=ec, flap_limit=el * DEG,
                         total_area=area, dihedral=gam * DEG, aspect_ratio=ar,
                         end_plate_factor=kep, efficiency=eff, span_efficiency=e,
                         normal_force_coefficient_90=cn90, profile_drag_coefficient=cd0,
                         alpha_1=a1 * DEG, alpha_2=a2 * DEG, ac_x=x_ac * FT, ac_radius=r_ac * FT,
                         kinematics=kin)


def tail_panel_geometry(p: TailParams) -> dict:
    """Where the adapter puts the panel sites.

    Returns
    -------
    dict
        ``position_b`` (2, 3): a.c. positions relative to the c.v., m, body
        axes (row 0 right panel, row 1 left); ``normal_b`` (2, 3) and
        ``span_direction_b`` (2, 3): unit vectors; ``span``, ``chord`` (m)
        and ``area`` (m^2) of one panel; ``velocity_point_b`` (2, 3): the
        points whose velocity the panels see (``TailParams.kinematics``).
    """
    return {"position_b": p.position_b.copy(), "normal_b": p.normal_b.copy(),
            "velocity_point_b": p.velocity_point_b.copy(),
            "span_direction_b": p.span_direction_b.copy(), "span": p.span,
            "chord": p.chord, "area": p.panel_area}


#: The tail's compiled parameters, by the names of :class:`TailParams` (``normal_b`` the
#: two panels' normals, row 0 right, 1 left).
TAIL = params_dtype(TailParams, {"normal_b": (2, 3), "fin_mixer": (2, 3)})


def tail_record(p: TailParams):
    """``p`` as a :data:`TAIL` record (built once per parameter object)."""
    return cached_record(p, TAIL)


@jit
def tail_panel_loads(t, i, vx, vy, vz, rho, F, M, flap=0.0):
    """Force ``F`` at panel ``i``'s a.c. and its moment ``M`` about it (paper body axes,
    N and N m) for the panel's velocity ``(vx, vy, vz)`` relative to the air: the module's
    model, term by term. ``t`` a :data:`TAIL` record; ``flap`` the incidence change of the
    panel's trailing-edge surface, rad (:func:`flap_incidence_at`)."""
    nx, ny, nz = t.normal_b[i, 0], t.normal_b[i, 1], t.normal_b[i, 2]
    # Independence principle: only the chord-plane velocity (u_p, w_p) = (V.x, V.n) acts.
    u = vx
    wn = vx * nx + vy * ny + vz * nz
    au = abs(u)
    aw = abs(wn)
    v2sq = u * u + wn * wn + 1e-24                 # |V_p|^2 (1e-24: finite at rest)
    V = math.sqrt(v2sq)
    # Regimes: attached weight W = 1 - t^2 (3 - 2 t), t the folded incidence
    # atan2(|w_p|, |u_p|) ramped from 0 at alpha_1p to 1 at alpha_2p (a C1 smoothstep).
    s = ramp(math.atan2(aw, au), t.alpha_1_panel, t.alpha_2_panel)
    sep = s * s * (3.0 - 2.0 * s)                  # 1 - W, formed without cancellation
    W = 1.0 - sep
    # Attached flow: C_L = a sin(alpha_p) cos(alpha_p) = a u_p w_p / V_p^2 (Helmbold /
    # DATCOM 4.1.3.2 slope); C_D = C_D0 + C_L^2 / (pi A_e e), A_e = k_ep A.
    cl = (t.lift_slope * u) * wn / v2sq
    if flap != 0.0:
        # the surface raises the attached-flow incidence by eta_delta tau delta
        # (hla_mj.forces.fin_flap): C_L = a (sin a_p cos a_p + delta_alpha cos^2 a_p)
        cl += t.lift_slope * flap * (u * u) / v2sq
    cd = t.profile_drag_coefficient + cl * cl / (math.pi * t.end_plate_factor * t.aspect_ratio
                                                 * t.span_efficiency)
    # Lift normal to the panel's velocity, drag against it, per unit 1/2 rho S:
    # V_p (C_L (w_p, -u_p) - C_D (u_p, w_p)).
    fx_att = V * cl * wn - V * cd * u
    fn_att = -V * cl * u - V * cd * wn
    # Cross-flow (Hoerner): skin friction -C_D0 |u_p| u_p along x, flat-plate normal
    # force -C_N90 |w_p| w_p along n.
    fx_cf = -t.profile_drag_coefficient * au * u
    fn_cf = -t.normal_force_coefficient_90 * aw * wn
    qs = 0.5 * t.panel_area * rho
    fx = (fx_cf + W * (fx_att - fx_cf)) * qs
    fn = (fn_cf + W * (fn_att - fn_cf)) * qs
    F[0] = fx + fn * nx
    F[1] = fn * ny
    F[2] = fn * nz
    # Centre of pressure aft of the a.c. by dx = c (0.25 (1 - W) + 0.5 W [u_p < 0]):
    # mid-chord in cross-flow, three-quarter chord in attached reverse flow. The normal
    # force there gives the moment dx (x cross n) f_n = dx f_n (0, n_z, -n_y).
    dx = t.chord * (0.25 * sep + 0.5 * W * (1.0 if u < 0.0 else 0.0))
    M[0] = 0.0
    M[1] = dx * fn * nz
    M[2] = -dx * fn * ny


@jit
def flap_incidence_at(t, i, elevator, rudder, aileron):
    """Panel ``i``'s incidence change (rad) for the fin commands (elevator, rudder,
    aileron; rad): its deflection ``clip(K_i . (de, dr, da), -limit, limit)`` through the fin
    mixer ``K`` (:func:`hla_mj.forces.fin_flap.fin_mixing_matrix`) times ``eta_delta tau``
    (:func:`hla_mj.forces.fin_flap.flap_effectiveness`, thin-airfoil theory, Glauert)."""
    d = fin_deflection(t.fin_mixer, i, elevator, rudder, aileron, t.flap_limit)
    return flap_incidence(d, t.flap_effectiveness, t.flap_correction)


@jit_batch
def _tail_batch(t, V, rho, F, M):
    for j in range(V.shape[0]):
        tail_panel_loads(t, j % 2, V[j, 0], V[j, 1], V[j, 2], rho[j // 2], F[j], M[j])


def tail_forces(p: TailParams, v_rel_panels_b: np.ndarray,
                rho: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force at each panel's a.c. and the panel moment about it.

    Parameters
    ----------
    p : TailParams
    v_rel_panels_b : array (..., 2, 3)
        Velocity of each panel's a.c. relative to the local air (rotation
        and local wind included), body axes, m/s. Row 0 right, 1 left.
    rho : float or array (...)
        Air density, kg/m^3.

    Returns
    -------
    force_b : ndarray (..., 2, 3)
        Aerodynamic force on each panel, N, body axes, acting at its a.c.
    moment_b : ndarray (..., 2, 3)
        Moment of each panel about its own a.c., N m, body axes (from the
        centre-of-pressure shift in stall, cross-flow and reverse flow).
    """
    v = np.asarray(v_rel_panels_b, dtype=float)
    if v.shape[-2:] != (2, 3):
        raise ValueError(f"v_rel_panels_b: shape {v.shape}, expected (..., 2, 3)")
    shape, (vb, r) = _panels_batch(v, rho)
    F = np.empty(vb.shape)
    M = np.empty(vb.shape)
    _tail_batch(tail_record(p), vb, r, F, M)
    return F.reshape(shape + (2, 3)), M.reshape(shape + (2, 3))


def _panels_batch(v, rho):
    """The (..., 2, 3) panel velocities and the density broadcast to one flat batch."""
    shape = np.broadcast_shapes(v.shape[:-2], np.shape(rho))
    vb = np.ascontiguousarray(np.broadcast_to(v, shape + (2, 3))).reshape(-1, 3)
    r = np.ascontiguousarray(np.broadcast_to(np.asarray(rho, dtype=float), shape)).reshape(-1)
    return shape, (vb, r)


def tail_loads_about_cv(p: TailParams, v_rel_cv_b: np.ndarray, omega_b: np.ndarray,
                        rho: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total tail force and moment about the c.v. for a rigid vehicle in uniform air.

    Convenience for plots, tests and linearization (the simulation adapter
    calls :func:`tail_forces` with the site velocities itself).

    Parameters
    ----------
    v_rel_cv_b : array (..., 3)
        Velocity of the c.v. relative to the air, body axes, m/s.
    omega_b : array (..., 3)
        Body angular velocity, rad/s.
    rho : float or array (...)
        Air density, kg/m^3.

    Returns
    -------
    force_b, moment_b : ndarray (..., 3)
        N and N m about the c.v., body axes.
    """
    v = np.asarray(v_rel_cv_b, dtype=float)[..., None, :]
    om = np.asarray(omega_b, dtype=float)[..., None, :]
    vp = v + np.cross(om, p.velocity_point_b)
    f, m = tail_forces(p, vp, rho)
    return f.sum(-2), (np.cross(p.position_b, f) + m).sum(-2)
