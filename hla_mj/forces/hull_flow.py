"""The hull's potential flow at points around it (interference model, issue 27).

What the hull's displacement flow adds to the air's velocity at the rotor and
propeller hubs, the tail panels and the container: the hull pushes the air
outward ahead of its maximum section, speeds it up around its waist and draws
it inward behind. SI, the paper's body axes (x forward, y right, z down), x
from the c.v.

Model
-----
Inviscid, incompressible flow about the hull's own body of revolution
``r(x)``, in an onset air velocity ``W = -v_rel`` (the air's velocity relative
to the hull at its c.v.; the rotation rates' part is neglected: at the
vehicle's rates it is under 2 % of the hub airspeed), as two superposed
solutions (von Karman, NACA TM 574, 1930, axial sources; Lamb, *Hydrodynamics*,
sec. 105 and 373, whose spheroids they reproduce):

* **Axial flow** ``W_x``: a line of sources on the axis, :data:`SEGMENTS`
  uniform segments of strength ``q_k`` (volume per unit length and time)
  between the ends inset by :data:`END_INSET` of the length (a source line
  reaching the ends of a blunt body is singular there). A segment from
  ``xi_1`` to ``xi_2`` induces at ``(x, rho)`` (``t_i = x - xi_i``,
  ``d_i = sqrt(t_i^2 + rho^2)``)::

      u_x = q / (4 pi) (1/d_2 - 1/d_1),    u_rho = q / (4 pi rho) (t_1/d_1 - t_2/d_2)

* **Cross flow** ``W_y`` (and ``W_z`` by the axial symmetry): a line of
  doublets along the axis pointing along y, segments of density ``m_k``,
  whose potential is ``phi = m y / (4 pi) F``,
  ``F = (t_1/d_1 - t_2/d_2) / rho^2`` (the integral of ``1/d^3``), and the
  velocity its gradient (closed form in :func:`_doublet_segment`).

The strengths are solved at set-up by least squares for zero normal velocity
at :data:`COLLOCATION_FACTOR` times as many surface points as segments
(cosine-spaced toward the ends), one meridian each: the boundary condition is
``-r' u_x + u_rho = W_x r'`` (axial) and ``-r' u_x + u_y = -W_y`` at
``theta = 0`` (cross flow). For a prolate spheroid the exact distributions are
linear (sources) and parabolic (doublets) between the foci, so the segments
reproduce it to the discretisation: the tests compare the velocity at points
off the body with Lamb's closed form in spheroidal coordinates (within 1 % of
the onset speed from 1.05 radii out).

For the step the flow at body-fixed points is linear in ``W``: set-up gives each
point a 3x3 matrix ``G`` with ``u = G W``, so the point's velocity relative to
the air becomes ``v_rel_point - G W = v_rel_point + G v_rel_cv``
(:func:`influence_matrices`, :func:`perturbed_velocity`).
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

__all__ = ["SEGMENTS", "END_INSET", "COLLOCATION_FACTOR", "HullFlow", "solve_hull_flow", "hull_flow_of_profile",
           "perturbation_velocity", "influence_matrices", "perturbed_velocity",
           "spheroid_perturbation_velocity"]

#: Source and doublet segments on the axis.
SEGMENTS = 48
#: Inset of the source line's ends from the hull's ends, as a fraction of the length.
END_INSET = 0.02
#: Surface collocation points per segment (least squares).
COLLOCATION_FACTOR = 3

_jit = njit(cache=True, error_model="numpy")
_FOUR_PI = 4.0 * math.pi


@_jit
def _source_segment(x, rho, xi1, xi2):
    """Axial and radial velocity of a unit source segment (strength 1 per unit length)."""
    t1 = x - xi1
    t2 = x - xi2
    d1 = math.sqrt(t1 * t1 + rho * rho)
    d2 = math.sqrt(t2 * t2 + rho * rho)
    ux = (1.0 / d2 - 1.0 / d1) / _FOUR_PI
    ur = (t1 / d1 - t2 / d2) / (_FOUR_PI * rho) if rho > 0.0 else 0.0
    return ux, ur


@_jit
def _doublet_segment(x, y, z, xi1, xi2):
    """Velocity (ux, uy, uz) of a unit segment of y-doublets, ``phi = y F / (4 pi)``."""
    rho2 = y * y + z * z
    rho = math.sqrt(rho2)
    t1 = x - xi1
    t2 = x - xi2
    d1 = math.sqrt(t1 * t1 + rho2)
    d2 = math.sqrt(t2 * t2 + rho2)
    if rho < 1e-12:
        # on the axis: phi ~ y F with F finite; its y-derivative is the limit of F
        # (t_1/d_1 - t_2/d_2)/rho^2 -> (1/(2 t_2^2) - 1/(2 t_1^2)) sign-aware
        f0 = -0.5 * (math.copysign(1.0, t1) / (t1 * t1) - math.copysign(1.0, t2) / (t2 * t2))
        return 0.0, f0 / _FOUR_PI, 0.0
    F = (t1 / d1 - t2 / d2) / rho2
    dF_dx = 1.0 / (d1 * d1 * d1) - 1.0 / (d2 * d2 * d2)
    dF_drho = -2.0 * F / rho + (t2 / (d2 * d2 * d2) - t1 / (d1 * d1 * d1)) / rho
    ux = y * dF_dx
    uy = F + y * dF_drho * y / rho
    uz = y * dF_drho * z / rho
    return ux / _FOUR_PI, uy / _FOUR_PI, uz / _FOUR_PI


@_jit
def perturbation_velocity(edges, q, m, px, py, pz, wx, wy, wz):
    """The hull's perturbation velocity (m/s, body axes) at ``p`` (m, from the c.v.).

    ``edges`` (n + 1,) the segment ends on the axis, m; ``q`` (n,) the source
    strengths and ``m`` (n,) the doublet densities per unit onset speed (from
    :func:`solve_hull_flow`); ``w`` the onset air velocity relative to the hull,
    m/s. Returns ``(ux, uy, uz)``, to be added to the onset flow.
    """
    rho = math.sqrt(py * py + pz * pz)
    ux = 0.0
    uy = 0.0
    uz = 0.0
    for k in range(q.shape[0]):
        a, r = _source_segment(px, rho, edges[k], edges[k + 1])
        s = q[k] * wx
        ux += s * a
        if rho > 0.0:
            uy += s * r * py / rho
            uz += s * r * pz / rho
        # cross flow along y: doublets along y; along z: the same rotated
        bx, by, bz = _doublet_segment(px, py, pz, edges[k], edges[k + 1])
        cx, cz, cy = _doublet_segment(px, pz, py, edges[k], edges[k + 1])
        ux += m[k] * (wy * bx + wz * cx)
        uy += m[k] * (wy * by + wz * cy)
        uz += m[k] * (wy * bz + wz * cz)
    return ux, uy, uz


class HullFlow:
    """The solved source and doublet lines of one hull (build with :func:`solve_hull_flow`).

    Attributes
    ----------
    edges : ndarray (n + 1,)
        Segment ends on the axis, m from the c.v.
    q, m : ndarray (n,)
        Source strength (m^2/s) and doublet density (m^3/s) per unit onset speed (m/s).
    residual : float
        Largest normal velocity left at the collocation points, over the onset speed.
    """

    def __init__(self, edges, q, m, residual):
        self.edges = edges
        self.q = q
        self.m = m
        self.residual = residual

    def velocity(self, point_b, w_b):
        """Perturbation velocity (3,), m/s, at ``point_b`` (3,), m, for onset ``w_b`` (3,), m/s."""
        p = np.asarray(point_b, dtype=float)
        w = np.asarray(w_b, dtype=float)
        return np.array(perturbation_velocity(self.edges, self.q, self.m, p[0], p[1], p[2],
                                              w[0], w[1], w[2]))


def solve_hull_flow(radius_fn, length, segments=SEGMENTS, inset=END_INSET,
                    factor=COLLOCATION_FACTOR) -> HullFlow:
    """Solve the source and doublet lines of the body of revolution ``radius_fn``.

    Parameters
    ----------
    radius_fn : callable
        ``r(x)`` for ``x`` (m) from -L/2 (tail) to +L/2 (nose), vectorized.
    length : float
        Hull length, m.
    segments, inset, factor
        :data:`SEGMENTS`, :data:`END_INSET`, :data:`COLLOCATION_FACTOR`.
    """
    L = float(length)
    half = 0.5 * L * (1.0 - 2.0 * inset)
    edges = np.linspace(-half, half, segments + 1)
    # collocation: cosine spacing over the whole length (denser toward the ends)
    nc = factor * segments
    th = (np.arange(nc) + 0.5) / nc * math.pi
    xc = -0.5 * L * np.cos(th) * 0.995
    rc = radius_fn(xc)
    h = 1e-4 * L
    drdx = (radius_fn(xc + h) - radius_fn(xc - h)) / (2.0 * h)
    A = np.empty((nc, segments))
    Bm = np.empty((nc, segments))
    for i in range(nc):
        for k in range(segments):
            ux, ur = _source_segment(xc[i], rc[i], edges[k], edges[k + 1])
            A[i, k] = -drdx[i] * ux + ur
            bx, by, _ = _doublet_segment(xc[i], rc[i], 0.0, edges[k], edges[k + 1])
            Bm[i, k] = -drdx[i] * bx + by
    # unit onset flows W_x = 1 and W_y = 1; normalise rows by the normal's length
    nrm = np.sqrt(1.0 + drdx * drdx)
    q = np.linalg.lstsq(A / nrm[:, None], drdx / nrm, rcond=None)[0]
    m = np.linalg.lstsq(Bm / nrm[:, None], -np.ones(nc) / nrm, rcond=None)[0]
    res = max(np.max(np.abs(A @ q - drdx) / nrm), np.max(np.abs(Bm @ m + 1.0) / nrm))
    return HullFlow(edges, q, m, float(res))


@functools.lru_cache(maxsize=16)
def hull_flow_of_profile(length: float, diameter: float, exponent: float) -> HullFlow:
    """The solved flow of the hull profile ``r = R (1 - |2 s / L - 1|^n)^(1/n)``
    (:func:`hla_mj.core.geometry.hull_radius`), cached by its three numbers (set-up)."""
    from hla_mj.core.geometry import hull_radius
    L = float(length)
    return solve_hull_flow(lambda x: hull_radius(0.5 * L - np.asarray(x), L, diameter, exponent), L)


def influence_matrices(flow: HullFlow, points_b) -> np.ndarray:
    """Per point (n, 3) the 3x3 matrix ``G`` with perturbation ``u = G W``, ``W`` the onset
    air velocity relative to the hull (unit columns: the flow for ``W = e_j``)."""
    P = np.atleast_2d(np.asarray(points_b, dtype=float))
    G = np.empty((P.shape[0], 3, 3))
    for i, p in enumerate(P):
        for j in range(3):
            e = np.zeros(3)
            e[j] = 1.0
            G[i, :, j] = flow.velocity(p, e)
    return G


@_jit
def perturbed_velocity(G, v_rel_cv, v_rel_points, out):
    """Each point's velocity relative to the air with the hull's flow:
    ``out[i] = v_rel_points[i] + G[i] v_rel_cv`` (the onset air velocity is ``-v_rel_cv``)."""
    for i in range(G.shape[0]):
        for a in range(3):
            s = v_rel_points[i, a]
            for b in range(3):
                s += G[i, a, b] * v_rel_cv[b]
            out[i, a] = s


# ---------------------------------------------------------------- the closed form (tests)
def _q1(z):
    return 0.5 * z * math.log((z + 1.0) / (z - 1.0)) - 1.0


def _q11(z):
    return math.sqrt(z * z - 1.0) * (0.5 * math.log((z + 1.0) / (z - 1.0)) - z / (z * z - 1.0))


def spheroid_perturbation_velocity(a, b, point_b, w_b, h=1e-6):
    """Lamb's closed form (Hydrodynamics, sec. 105): the perturbation velocity of a prolate
    spheroid (semi-axes ``a`` along x, ``b``) in the onset flow ``w_b`` at ``point_b``.

    Axial: ``phi = A Q_1(zeta) P_1(mu)``, cross: ``phi = B Q_1^1(zeta) P_1^1(mu) cos omega``
    in spheroidal coordinates ``x = c mu zeta``, ``rho = c sqrt((zeta^2-1)(1-mu^2))``,
    ``c = sqrt(a^2 - b^2)``, the constants from zero normal velocity at ``zeta_0 = a/c``.
    The velocity is the potential's gradient by central differences of step ``h`` (m).
    """
    c = math.sqrt(a * a - b * b)
    z0 = a / c
    dq1 = 0.5 * math.log((z0 + 1) / (z0 - 1)) - z0 / (z0 * z0 - 1)
    A = -c / dq1
    d = 1e-7
    dq11 = (_q11(z0 + d) - _q11(z0 - d)) / (2 * d)
    B = -c * (z0 / math.sqrt(z0 * z0 - 1)) / dq11
    wx, wy, wz = (float(v) for v in w_b)

    def phi(x, y, z):
        rho = math.hypot(y, z)
        r1 = math.sqrt((x + c) ** 2 + rho * rho)
        r2 = math.sqrt((x - c) ** 2 + rho * rho)
        ze = (r1 + r2) / (2 * c)
        mu = (r1 - r2) / (2 * c)
        ax = A * _q1(ze) * mu
        s = math.sqrt(max(1.0 - mu * mu, 0.0))
        cr = B * _q11(ze) * s
        return wx * ax + cr * ((wy * y + wz * z) / rho if rho > 0 else 0.0)

    x, y, z = (float(v) for v in point_b)
    return np.array([(phi(x + h, y, z) - phi(x - h, y, z)) / (2 * h),
                     (phi(x, y + h, z) - phi(x, y - h, z)) / (2 * h),
                     (phi(x, y, z + h) - phi(x, y, z - h)) / (2 * h)])
