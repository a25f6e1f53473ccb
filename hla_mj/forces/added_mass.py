"""Apparent (added) mass and inertia of the hull, and its Kirchhoff terms.

The hull moving through air drags air with it. For a body in potential flow
the fluid's kinetic energy is ``T = 1/2 nu^T M_A nu`` with ``nu = (v, omega)``
the body-axis velocity of the c.v. relative to the air, and Kirchhoff's
equations give the force and moment the air exerts on the body::

    F = -(d/dt)(M11 v) - omega x (M11 v)
    M = -(d/dt)(M22 omega) - omega x (M22 omega) - v x (M11 v)

(d/dt of body-axis components). The acceleration terms belong in the mass
matrix; ``hla_mj.simulation.airship`` solves them in the same step as MuJoCo's own inertia.
The velocity terms (including the Munk moment ``-v x (M11 v)``) are the
pure function :func:`kirchhoff_velocity_terms`.

For an ellipsoid of revolution the added-mass matrix about its centre is
diagonal: ``M11 = diag(k1, k2, k2) rho V`` and ``M22 = diag(0, k', k') I_f``
with ``I_f = rho V (a^2 + b^2) / 5`` the displaced fluid's transverse inertia
(Lamb, Hydrodynamics, 6th ed., sec. 373).
"""
from __future__ import annotations

import numpy as np

from hla_mj.core.compiled import batch, jit, jit_batch
from hla_mj.core.mathutil import cross3

__all__ = ["lamb_coefficients", "spheroid_added_mass", "kirchhoff_loads", "kirchhoff_velocity_terms",
           "kirchhoff_velocity_terms_6x6"]


def lamb_coefficients(fineness: float) -> tuple[float, float, float]:
    """Lamb's inertia coefficients of a prolate spheroid.

    Parameters
    ----------
    fineness : float
        Length / diameter, a / b > 1.

    Returns
    -------
    k1, k2, k_prime : float
        Axial, transverse and rotational coefficients (dimensionless).
    """
    if not fineness > 1.0:
        raise ValueError(f"fineness: {fineness:g} must be > 1 for a prolate spheroid")
    e = np.sqrt(1.0 - 1.0 / fineness ** 2)
    lg = np.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e ** 3 * (0.5 * lg - e)
    beta0 = 1.0 / e ** 2 - (1.0 - e * e) / (2.0 * e ** 3) * lg
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    kp = e ** 4 * (beta0 - alpha0) / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)))
    return float(k1), float(k2), float(kp)


def spheroid_added_mass(length: float, diameter: float, volume: float, rho: float,
                        factors: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> dict:
    """Added masses (kg) and inertias (kg m^2) of the hull about its c.v.

    Parameters
    ----------
    length, diameter : float
        Hull length and diameter, m.
    volume : float
        Hull volume, m^3 (the real hull's, which may exceed the spheroid's).
    rho : float
        Air density, kg/m^3.
    factors : (axial, transverse, rotational)
        Multipliers on Lamb's values (1 = Lamb).

    Returns
    -------
    dict
        ``k1``, ``k2``, ``k_prime``, ``m11``, ``m22``, ``m33`` (kg), ``i44``,
        ``i55``, ``i66`` (kg m^2) and ``diag`` (6,), the body-axis diagonal.
    """
    k1, k2, kp = lamb_coefficients(length / diameter)
    a, b = 0.5 * length, 0.5 * diameter
    m_f = rho * volume
    i_f = m_f * (a * a + b * b) / 5.0
    fa, ft, fr = factors
    m11, m22 = fa * k1 * m_f, ft * k2 * m_f
    i55 = fr * kp * i_f
    diag = np.array([m11, m22, m22, 0.0, i55, i55])
    return {"k1": k1, "k2": k2, "k_prime": kp, "m11": m11, "m22": m22, "m33": m22,
            "i44": 0.0, "i55": i55, "i66": i55, "displaced_air_mass": m_f,
            "displaced_air_inertia": i_f, "diag": diag}


@jit
def kirchhoff_loads(m11, m22, m33, i44, i55, i66, u, v, w, p, q, r, F, M):
    """Velocity-dependent added-mass (Kirchhoff) force ``F`` and moment ``M`` of one state,
    diagonal ``M_A``: ``-omega x (M11 v)`` and ``-omega x (M22 omega) - v x (M11 v)`` (the
    last term the Munk moment)."""
    a, b, c = m11 * u, m22 * v, m33 * w                # M11 v
    ja, jb, jc = i44 * p, i55 * q, i66 * r             # M22 omega
    F[0] = -(q * c - r * b)
    F[1] = -(r * a - p * c)
    F[2] = -(p * b - q * a)
    M[0] = -(q * jc - r * jb) - (v * c - w * b)
    M[1] = -(r * ja - p * jc) - (w * a - u * c)
    M[2] = -(p * jb - q * ja) - (u * b - v * a)


@jit_batch
def _kirchhoff_batch(D, V, W, F, M):
    for j in range(V.shape[0]):
        kirchhoff_loads(D[j, 0], D[j, 1], D[j, 2], D[j, 3], D[j, 4], D[j, 5], V[j, 0], V[j, 1],
                        V[j, 2], W[j, 0], W[j, 1], W[j, 2], F[j], M[j])


def kirchhoff_velocity_terms(diag: np.ndarray, v_rel_b: np.ndarray,
                             omega_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity-dependent added-mass force and moment on the body, at the c.v.

    Parameters
    ----------
    diag : array (6,)
        Diagonal of the added-mass matrix ``(m11, m22, m33, i44, i55, i66)``.
    v_rel_b : array (..., 3)
        Velocity of the c.v. relative to the air, body axes, m/s.
    omega_b : array (..., 3)
        Body angular velocity, rad/s.

    Returns
    -------
    force_b, moment_b : arrays (..., 3)
        ``-omega x (M11 v)`` and ``-omega x (M22 omega) - v x (M11 v)``, in
        N and N m, same axes as the inputs. The moment's last term is the
        Munk moment: for ``v = (u, 0, w)`` it is ``(m33 - m11) u w`` about y,
        nose-up for positive angle of attack (destabilizing).
    """
    dg = np.asarray(diag, dtype=float)
    shape = np.broadcast_shapes(dg.shape[:-1], np.shape(v_rel_b)[:-1], np.shape(omega_b)[:-1])
    n = int(np.prod(shape, dtype=np.int64))
    D = np.ascontiguousarray(np.broadcast_to(dg, shape + (6,))).reshape(n, 6)
    _, (v, om) = batch((np.broadcast_to(v_rel_b, shape + (3,)), True),
                       (np.broadcast_to(omega_b, shape + (3,)), True))
    F = np.empty((n, 3))
    M = np.empty((n, 3))
    _kirchhoff_batch(D, v, om, F, M)
    return F.reshape(shape + (3,)), M.reshape(shape + (3,))


def kirchhoff_velocity_terms_6x6(M: np.ndarray, v_rel_b: np.ndarray,
                                 omega_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity-dependent added-mass force and moment of a full 6 x 6 ``M_A``.

    With the fluid's momentum ``P = M11 v + M12 omega`` and angular momentum
    ``H = M21 v + M22 omega`` (body axes, about the reference point), Kirchhoff's
    equations give ``F = -omega x P`` and ``M = -omega x H - v x P`` besides the
    acceleration terms (Lamb, Hydrodynamics, sec. 124; Newman, Marine Hydrodynamics,
    sec. 4.13). With a diagonal ``M`` this is :func:`kirchhoff_velocity_terms`.

    Parameters
    ----------
    M : array (6, 6)
        Added-mass matrix about the reference point, body axes (u v w p q r).
    v_rel_b, omega_b : arrays (3,)
        Velocity of the reference point relative to the air and the body's rates.

    Returns
    -------
    force_b, moment_b : arrays (3,)
    """
    M = np.asarray(M, float)
    nu = np.concatenate([np.asarray(v_rel_b, float), np.asarray(omega_b, float)])
    P = M[:3] @ nu
    H = M[3:] @ nu
    return -cross3(omega_b, P), -cross3(omega_b, H) - cross3(v_rel_b, P)
