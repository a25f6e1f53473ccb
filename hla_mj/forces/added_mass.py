"""Apparent (added) mass and inertia of the hull, and its Kirchhoff terms.

The hull moving through air drags air with it. For a body in potential flow
the fluid's kinetic energy is ``T = 1/2 nu^T M_A nu`` with ``nu = (v, omega)``
the body-axis velocity of the c.v. relative to the air, and Kirchhoff's
equations give the force and moment the air exerts on the body::

    F = -(d/dt)(M11 v) - omega x (M11 v)
    M = -(d/dt)(M22 omega) - omega x (M22 omega) - v x (M11 v)

(d/dt of body-axis components). The acceleration terms belong in the mass
matrix; ``hla_mj.simulation.airship`` solves them in the same step as MuJoCo's own inertia.
The velocity terms (including the Munk moment ``-v x (M11 v)``) are
:func:`kirchhoff_loads` (diagonal) and :func:`kirchhoff_loads_6x6` (a full matrix, the
coupling of bodies off the reference point), both through
:func:`kirchhoff_momentum_loads`; :func:`frame_term_loads` and
:func:`generalized_apparent_mass` are what the compiled step needs to carry a 6 x 6 in
MuJoCo's mass matrix.

For an ellipsoid of revolution the added-mass matrix about its centre is
diagonal: ``M11 = diag(k1, k2, k2) rho V`` and ``M22 = diag(0, k', k') I_f``
with ``I_f = rho V (a^2 + b^2) / 5`` the displaced fluid's transverse inertia
(Lamb, Hydrodynamics, 6th ed., sec. 373).
"""
from __future__ import annotations

import numpy as np

from hla_mj.core.compiled import batch, jit, jit_batch

__all__ = ["lamb_coefficients", "spheroid_added_mass", "kirchhoff_momentum_loads", "kirchhoff_loads",
           "kirchhoff_loads_6x6", "frame_term_loads", "plate_couples_removed", "generalized_apparent_mass",
           "kirchhoff_velocity_terms", "kirchhoff_velocity_terms_6x6"]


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
def kirchhoff_momentum_loads(P0, P1, P2, H0, H1, H2, u, v, w, p, q, r, F, M):
    """Kirchhoff's velocity-dependent force ``F`` and moment ``M`` of the fluid's momentum
    ``P`` and angular momentum ``H`` (body axes, about the reference point):
    ``F = -omega x P``, ``M = -omega x H - v x P`` (Lamb, Hydrodynamics, sec. 124; Newman,
    Marine Hydrodynamics, sec. 4.13). The acceleration terms are in MuJoCo's mass matrix."""
    F[0] = -(q * P2 - r * P1)
    F[1] = -(r * P0 - p * P2)
    F[2] = -(p * P1 - q * P0)
    M[0] = -(q * H2 - r * H1) - (v * P2 - w * P1)
    M[1] = -(r * H0 - p * H2) - (w * P0 - u * P2)
    M[2] = -(p * H1 - q * H0) - (u * P1 - v * P0)


@jit
def kirchhoff_loads(m11, m22, m33, i44, i55, i66, u, v, w, p, q, r, F, M):
    """Velocity-dependent added-mass (Kirchhoff) force ``F`` and moment ``M`` of one state,
    diagonal ``M_A``: ``-omega x (M11 v)`` and ``-omega x (M22 omega) - v x (M11 v)`` (the
    last term the Munk moment)."""
    kirchhoff_momentum_loads(m11 * u, m22 * v, m33 * w, i44 * p, i55 * q, i66 * r,
                             u, v, w, p, q, r, F, M)


@jit
def kirchhoff_loads_6x6(A, u, v, w, p, q, r, F, M):
    """Kirchhoff's velocity terms of a full 6 x 6 ``A`` (body axes, u v w p q r, about the
    reference point): ``P = A[:3] nu``, ``H = A[3:] nu`` with ``nu = (v, omega)``, then
    :func:`kirchhoff_momentum_loads`. With a diagonal ``A`` this is :func:`kirchhoff_loads`
    (the same arithmetic: the zero terms add nothing)."""
    P0 = A[0, 0] * u + A[0, 1] * v + A[0, 2] * w + A[0, 3] * p + A[0, 4] * q + A[0, 5] * r
    P1 = A[1, 0] * u + A[1, 1] * v + A[1, 2] * w + A[1, 3] * p + A[1, 4] * q + A[1, 5] * r
    P2 = A[2, 0] * u + A[2, 1] * v + A[2, 2] * w + A[2, 3] * p + A[2, 4] * q + A[2, 5] * r
    H0 = A[3, 0] * u + A[3, 1] * v + A[3, 2] * w + A[3, 3] * p + A[3, 4] * q + A[3, 5] * r
    H1 = A[4, 0] * u + A[4, 1] * v + A[4, 2] * w + A[4, 3] * p + A[4, 4] * q + A[4, 5] * r
    H2 = A[5, 0] * u + A[5, 1] * v + A[5, 2] * w + A[5, 3] * p + A[5, 4] * q + A[5, 5] * r
    kirchhoff_momentum_loads(P0, P1, P2, H0, H1, H2, u, v, w, p, q, r, F, M)


@jit
def frame_term_loads(A, u, v, w, p, q, r, F, M):
    """Add the frame term of an apparent mass carried in MuJoCo's mass matrix to ``F``,
    ``M``: ``A[:, :3] (omega x v)``.

    MuJoCo's generalized acceleration of a free joint is the world-frame acceleration
    ``a`` of its origin (and the body-frame ``d omega / dt``), and the patch adds
    ``J^T A J`` (:func:`generalized_apparent_mass`), i.e. ``A (R^T a, d omega/dt)``. The
    fluid's reaction is ``-A (dv/dt, d omega/dt)`` with ``dv/dt = R^T a - omega x v`` the
    body-axis rate of the body-axis velocity (relative to a steady wind), so the
    difference ``+A[:, :3] (omega x v)`` is a force."""
    g0 = q * w - r * v
    g1 = r * u - p * w
    g2 = p * v - q * u
    F[0] += A[0, 0] * g0 + A[0, 1] * g1 + A[0, 2] * g2
    F[1] += A[1, 0] * g0 + A[1, 1] * g1 + A[1, 2] * g2
    F[2] += A[2, 0] * g0 + A[2, 1] * g1 + A[2, 2] * g2
    M[0] += A[3, 0] * g0 + A[3, 1] * g1 + A[3, 2] * g2
    M[1] += A[4, 0] * g0 + A[4, 1] * g1 + A[4, 2] * g2
    M[2] += A[5, 0] * g0 + A[5, 1] * g1 + A[5, 2] * g2


@jit
def plate_couples_removed(m_n, normal, point, u, v, w, p, q, r, M):
    """Add to ``M`` the negative of flat plates' own Kirchhoff couples ``-v_p x P_p``:
    plate ``i`` of normal apparent mass ``m_n[i]`` along ``normal[i]`` at ``point[i]``
    (from the reference point, body axes) moves at ``v_p = v + omega x r_p`` and carries
    ``P_p = m_n (v_p . n) n``. Kirchhoff's terms of the plates' matrices moved to the
    reference point (:func:`kirchhoff_loads_6x6`) contain these couples; a lifting-surface
    model whose lift acts at the quarter chord carries them already (thin-airfoil theory:
    the steady moment about mid-chord is ``L c / 4 = m_n U^2 alpha`` per unit span,
    Theodorsen's steady limit), so the step takes them out once
    (:meth:`hla_mj.vehicle.apparent_mass.ApparentMass.tail_plates_in_step`)."""
    for i in range(m_n.shape[0]):
        rx, ry, rz = point[i, 0], point[i, 1], point[i, 2]
        vp0 = u + (q * rz - r * ry)
        vp1 = v + (r * rx - p * rz)
        vp2 = w + (p * ry - q * rx)
        n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
        P = m_n[i] * (vp0 * n0 + vp1 * n1 + vp2 * n2)
        M[0] += P * (vp1 * n2 - vp2 * n1)             # + v_p x (P n)
        M[1] += P * (vp2 * n0 - vp0 * n2)
        M[2] += P * (vp0 * n1 - vp1 * n0)


@jit
def generalized_apparent_mass(R, A, out):
    """The lower triangle of ``J^T A_mj J`` row by row (21 entries,
    :data:`hla_mj.simulation.apparent_mass.PATCHED` order) into ``out``: the apparent
    mass on a free joint whose generalized velocity is the world-frame translation of the
    reference point and the body-frame rotation, ``J = diag(R^T, I)``.

    ``A`` is the 6 x 6 about the reference point in the paper's body axes (x forward, y
    right, z down); ``R`` the body's MuJoCo rotation (its frame x forward, y left, z up,
    to the world), so ``A_mj = s_i s_j A_ij`` with ``s = (+, -, -, +, -, -)``. The blocks
    are ``R A11 R^T``, ``A21 R^T`` and ``A22``."""
    k = 0
    for i in range(6):
        si = 1.0 if (i == 0 or i == 3) else -1.0
        for j in range(i + 1):
            acc = 0.0
            if i < 3:
                for a in range(3):
                    sa = 1.0 if a == 0 else -1.0
                    for b in range(3):
                        sb = 1.0 if b == 0 else -1.0
                        acc += R[i, a] * (sa * sb * A[a, b]) * R[j, b]
            elif j < 3:
                for b in range(3):
                    sb = 1.0 if b == 0 else -1.0
                    acc += (si * sb * A[i, b]) * R[j, b]
            else:
                sj = 1.0 if j == 3 else -1.0
                acc = si * sj * A[i, j]
            out[k] = acc
            k += 1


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


@jit_batch
def _kirchhoff_6x6_batch(A, V, W, F, M):
    for j in range(V.shape[0]):
        kirchhoff_loads_6x6(A[j], V[j, 0], V[j, 1], V[j, 2], W[j, 0], W[j, 1], W[j, 2], F[j], M[j])


def kirchhoff_velocity_terms_6x6(M: np.ndarray, v_rel_b: np.ndarray,
                                 omega_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity-dependent added-mass force and moment of a full 6 x 6 ``M_A``
    (:func:`kirchhoff_loads_6x6`, what the compiled step evaluates).

    With the fluid's momentum ``P = M11 v + M12 omega`` and angular momentum
    ``H = M21 v + M22 omega`` (body axes, about the reference point), Kirchhoff's
    equations give ``F = -omega x P`` and ``M = -omega x H - v x P`` besides the
    acceleration terms (Lamb, Hydrodynamics, sec. 124; Newman, Marine Hydrodynamics,
    sec. 4.13). With a diagonal ``M`` this is :func:`kirchhoff_velocity_terms`.

    Parameters
    ----------
    M : array (..., 6, 6)
        Added-mass matrix about the reference point, body axes (u v w p q r).
    v_rel_b, omega_b : arrays (..., 3)
        Velocity of the reference point relative to the air and the body's rates.

    Returns
    -------
    force_b, moment_b : arrays (..., 3)
    """
    Mx = np.asarray(M, dtype=float)
    shape = np.broadcast_shapes(Mx.shape[:-2], np.shape(v_rel_b)[:-1], np.shape(omega_b)[:-1])
    n = int(np.prod(shape, dtype=np.int64))
    A = np.ascontiguousarray(np.broadcast_to(Mx, shape + (6, 6))).reshape(n, 6, 6)
    _, (v, om) = batch((np.broadcast_to(v_rel_b, shape + (3,)), True),
                       (np.broadcast_to(omega_b, shape + (3,)), True))
    F = np.empty((n, 3))
    Mo = np.empty((n, 3))
    _kirchhoff_6x6_batch(A, v, om, F, Mo)
    return F.reshape(shape + (3,)), Mo.reshape(shape + (3,))
