"""Quasi-steady aerodynamics of the slung cargo container.

Of the same form as the tail-off hull model (the paper: "potential flow
moments, and viscous drag and damping loads"):

* viscous drag: axial drag on the end face, and cross-flow drag of the side
  and bottom faces integrated in strips along the container, with the local
  cross-flow velocity including rotation (``v + r x``, ``w - q x``), so the
  pitch and yaw damping come from the same strips and grow with incidence;
* potential-flow (Munk) moment and Kirchhoff terms of the box's own apparent mass
  (:func:`hla_mj.forces.apparent_mass_shape.box_added_mass`, DNV-RP-C205's rectangular
  prisms; before issue 26 the equivalent prolate spheroid's), from
  :func:`hla_mj.forces.added_mass.kirchhoff_velocity_terms` (a rigid container whose matrix
  the vehicle's 6 x 6 carries, ``[added_mass] coupling = "full"``, has them there
  instead: its record's ``added_mass_diag`` is packed as zero);
* the sharp-edged box's transverse force at small incidence (the
  quasi-steady galloping force of Den Hartog and Parkinson): at a small
  cross-flow angle ``s = v / V`` (and ``w / V``) the shear layers shed at
  the front face's edges sit closer to the windward side face than to the
  leeward one, and its suction pushes the box *along* its cross-flow
  motion::

      Y = 1/2 rho V^2 S_end C_F(v / V),   C_F(s) = a1 s (1 - s^2 / s0^2)^2   (|s| < s0)

  on the end face ``S_end = width * height``, ``a1`` the slope at zero
  incidence (positive: destabilizing, the galloping sign), vanishing with
  zero slope at ``s0`` (beyond it the cross-flow drag above takes over).
  Of the container's quasi-steady loads it is the one that can make its
  pendulum as unstable as the paper's Table 2 line d lateral pendulum (the
  drag terms give no damping at zero incidence; the Munk moment, through
  the stiff sling yaw, about a thousandth of it); its value is the vehicle
  file's. Acts at the c.g.

Every load is a smooth function of the velocities, zero at zero airspeed.

The payload's own added mass (1.0 / 3.1 / 2.8 slug along / across / down against its
1243 slug) enters the hull's mass matrix when the container is rigidly attached
(:mod:`hla_mj.vehicle.apparent_mass`); slung, its own free joint's block of MuJoCo's mass
matrix carries it (0.2 % of the payload mass), and the step adds its Kirchhoff and frame
terms there (``[added_mass] coupling = "full"``; with ``"diagonal"`` its acceleration terms
are neglected and its Kirchhoff terms are the ones below).
Coefficients: cargo-container wind-tunnel data as used for helicopter slung
loads (Sampath 1980, the paper's ref. 18), in the vehicle file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.compiled import batch, cached_record, jit, jit_batch, params_dtype
from hla_mj.core.validation import get_float, get_table
from hla_mj.forces.added_mass import kirchhoff_loads
from hla_mj.forces.apparent_mass_shape import box_added_mass

__all__ = ["PayloadAeroParams", "PAYLOAD", "payload_record", "payload_loads", "payload_forces"]

# Gauss-Legendre stations for the strip integrals along the container.
_XG, _WG = np.polynomial.legendre.leggauss(6)


@dataclass(frozen=True)
class PayloadAeroParams:
    """Container aerodynamic parameters (SI)."""
    length: float          #: m
    width: float           #: m
    height: float          #: m
    cd_axial: float        #: on width x height
    cd_side: float         #: on length x height
    cd_vertical: float     #: on length x width
    transverse_slope: float  #: a1, per unit s = sin(cross-flow angle), on width x height
    transverse_limit: float  #: s0 = sin(angle where the transverse force vanishes)
    added_mass_diag: np.ndarray  #: (6,) per unit air density, m^3 and m^5
    x_st: np.ndarray       #: (6,) strip stations, m
    w_st: np.ndarray       #: (6,) strip weights, m

    @classmethod
    def from_toml(cls, section: Mapping, path: str = "payload") -> "PayloadAeroParams":
        """Read ``[payload]`` and ``[payload.aero]`` (paper units)."""
        L = get_float(section, "length_ft", path, 0.5, 200.0, unit="ft") * units.FT
        w = get_float(section, "width_ft", path, 0.5, 200.0, unit="ft") * units.FT
        h = get_float(section, "height_ft", path, 0.5, 200.0, unit="ft") * units.FT
        a = get_table(section, "aero", path)
        ap = f"{path}.aero"
        cda = get_float(a, "axial_drag_coefficient", ap, 0.0, 3.0)
        cds = get_float(a, "side_drag_coefficient", ap, 0.0, 3.0)
        cdv = get_float(a, "vertical_drag_coefficient", ap, 0.0, 3.0)
        a1 = get_float(a, "transverse_force_slope_per_rad", ap, -5.0, 5.0, unit="1/rad")
        s0 = np.sin(get_float(a, "transverse_force_limit_deg", ap, 1.0, 45.0, unit="deg") * units.DEG)
        # The box's own apparent mass per unit density (DNV-RP-C205 coefficients,
        # hla_mj.forces.apparent_mass_shape.box_added_mass): diagonal about its centre.
        diag = np.diag(box_added_mass(L, w, h, rho=1.0)["matrix"]).copy()
        return cls(L, w, h, cda, cds, cdv, a1, float(s0), diag, 0.5 * L * _XG, 0.5 * L * _WG)


#: The container's compiled parameters, by the names of :class:`PayloadAeroParams`.
PAYLOAD = params_dtype(PayloadAeroParams, {"added_mass_diag": 6, "x_st": 6, "w_st": 6})


def payload_record(p: PayloadAeroParams):
    """``p`` as a :data:`PAYLOAD` record (built once per parameter object)."""
    return cached_record(p, PAYLOAD)


#: No flow beyond the c.g.'s at the strips (:func:`payload_loads`: a uniform stream).
_UNIFORM = np.zeros(6)


@jit
def payload_loads(y, u, v, w, p, q, r, rho, F, M):
    """Aerodynamic force ``F`` and moment ``M`` on the container about its c.g. (payload
    axes, N and N m) of one state: the module's items, term by term. ``y`` a
    :data:`PAYLOAD` record; ``(u, v, w)`` the c.g.'s velocity relative to the air,
    ``(p, q, r)`` the payload's rates. The air is a uniform stream
    (:func:`payload_loads_in_flow` with no excess at the strips)."""
    payload_loads_in_flow(y, u, v, w, p, q, r, rho, _UNIFORM, _UNIFORM, F, M)


@jit
def payload_loads_in_flow(y, u, v, w, p, q, r, rho, ay, az, F, M):
    """:func:`payload_loads` in a non-uniform stream (a rotor wake): ``ay``, ``az`` (6,) the
    air's velocity at each cross-flow strip beyond the c.g.'s, along the container's y and z
    axes (m/s), which that strip's cross flow sees (``(u, v, w)`` is the c.g.'s velocity
    relative to the air there, the rest of the terms' velocity)."""
    # 1. Cross-flow drag in strips: the strip at x_i sees (v + r x_i, w - q x_i), less the
    #    air's excess velocity there, and its side and bottom faces feel
    #    -1/2 rho C_D (face height) dx_i |c| c.
    Y = Z = N = Mm = 0.0
    for i in range(6):
        x = y.x_st[i]
        cy = v + r * x - ay[i]
        cz = w - q * x - az[i]
        k_side = -0.5 * y.cd_side * y.height * y.w_st[i]        # side faces, length x height
        k_bottom = -0.5 * y.cd_vertical * y.width * y.w_st[i]   # top and bottom, length x width
        fy = abs(cy) * cy * k_side
        fz = abs(cz) * cz * k_bottom
        Y += fy
        Z += fz
        N += fy * x                                   # x cross f: N = sum x f_y
        Mm += fz * x                                  #            M = -sum x f_z
    Y *= rho
    Z *= rho
    N *= rho
    Mm *= rho
    # 2. Transverse (galloping) force on the end face S_end = width height:
    #    1/2 rho S_end a1 V^2 s (1 - s^2/s0^2)^2 with s = (v, w) / V, zero beyond s0.
    V = math.sqrt(u * u + (v * v + w * w))
    s0sq = y.transverse_limit * y.transverse_limit
    sy = v / max(V, 1e-9)
    sz = w / max(V, 1e-9)
    gy = max(1.0 - (sy * sy) / s0sq, 0.0)
    gz = max(1.0 - (sz * sz) / s0sq, 0.0)
    kt = rho * (0.5 * y.width * y.height * y.transverse_slope)
    Y += kt * V * v * (gy * gy)
    Z += kt * V * w * (gz * gz)
    # 3. Potential flow of the equivalent spheroid (Kirchhoff terms, the Munk moment) and
    #    the end-face pressure drag -1/2 rho C_D,axial (width height) |u| u.
    D = y.added_mass_diag
    kirchhoff_loads(rho * D[0], rho * D[1], rho * D[2], rho * D[3], rho * D[4], rho * D[5],
                    u, v, w, p, q, r, F, M)
    F[0] -= (0.5 * rho * y.cd_axial * y.width * y.height) * abs(u) * u
    F[1] += Y
    F[2] += Z
    M[1] -= Mm
    M[2] += N


@jit_batch
def _payload_batch(y, V, W, rho, F, M):
    for j in range(V.shape[0]):
        payload_loads(y, V[j, 0], V[j, 1], V[j, 2], W[j, 0], W[j, 1], W[j, 2], rho[j], F[j], M[j])


def payload_forces(p: PayloadAeroParams, v_rel_b: np.ndarray, omega_b: np.ndarray,
                   rho: float) -> tuple[np.ndarray, np.ndarray]:
    """Aerodynamic force and moment on the container about its c.g.

    Parameters
    ----------
    p : PayloadAeroParams
    v_rel_b : array (..., 3)
        Velocity of the payload c.g. relative to the local air, payload axes
        (x forward, y right, z down), m/s.
    omega_b : array (..., 3)
        Payload angular velocity, payload axes, rad/s.
    rho : float
        Air density, kg/m^3.

    Returns
    -------
    force_b, moment_b : arrays (..., 3)
        N and N m about the c.g., payload axes.
    """
    shape, (v, om, r) = batch((v_rel_b, True), (omega_b, True), (rho, False))
    F = np.empty(v.shape)
    M = np.empty(v.shape)
    _payload_batch(payload_record(p), v, om, r, F, M)
    return F.reshape(shape + (3,)), M.reshape(shape + (3,))
