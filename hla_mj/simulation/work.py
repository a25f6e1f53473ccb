"""The power and the work of each component's loads, from the force evaluation itself.

Every evaluation (:func:`hla_mj.simulation.kernel.evaluate`) ends with
:func:`component_powers`: the power of each component's loads on the bodies it acts on,
``F . v + M . omega`` (``v`` the inertial velocity of the point the load acts at,
``omega`` the body's rate), into ``OUTPUT.load_power`` (W):

* slots ``0 .. n_points - 1``: the component points (hull c.v., tail panels, rotor and
  propeller hubs, a rigid container: :mod:`hla_mj.simulation.points`). The hull's slot
  carries its aerodynamics and the apparent mass's Kirchhoff and frame terms (the inertial
  part of the air's reaction that MuJoCo's mass matrix does not: their power is the rate
  of change of the apparent mass's kinetic energy in still air);
* :data:`W_PAYLOAD`: a slung container's own loads (its aerodynamics and apparent mass);
* :data:`W_SLING`: the sling cables' pull on hull and container together,
  ``-sum T_c dL_c/dt`` (its elastic part is the rate of the stored energy
  ``OUTPUT.energy[7]``, the rest the cables' damping).

Gravity and the static lifts are not here: they are potentials in ``OUTPUT.energy``
(:func:`hla_mj.simulation.kernel.mechanical_energies`). Neither are MuJoCo's
constraint forces (the mast, the ground), which MuJoCo computes after this callback.

:func:`integrate_work` then integrates the powers into ``OUTPUT.work`` (J) with the
integrator's own quadrature, as MuJoCo integrates an activation whose rate is the power:
the evaluations of one RK4 step are recognised by their times (``t``, ``t + h/2``,
``t + h/2``, ``t + h``: MuJoCo's stages, in order, whatever else evaluates between the
steps) and weighted ``h/6 (P1 + 2 P2 + 2 P3 + P4)``; a one-stage integrator (Euler,
implicit) adds ``h P`` of the last evaluation at a time one step before the current one.
So with no other forces, the mechanical energy's change equals the work's sum to the
integrator's truncation error (:mod:`tests.test_work_by_component`). The work is not a
MuJoCo state: the linearization does not see it, and :meth:`Airship.reset_work` (the
runner, at each run's start) zeroes it.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from hla_mj.forces.added_mass import frame_term_loads
from hla_mj.simulation.kernel_layout import N_WORK, USERDATA_SIZE, W_PAYLOAD, W_SLING, userdata_index

__all__ = ["component_powers", "integrate_work", "reset_work", "work_block", "N_WORK", "W_PAYLOAD", "W_SLING"]


def work_block(data) -> slice:
    """The doubles of ``data.userdata`` the work's integration keeps (``OUTPUT.work``, its
    evaluations' times and powers); empty if ``data`` carries no kernel outputs."""
    if data.userdata.size < USERDATA_SIZE:
        return slice(0, 0)
    return slice(userdata_index("work"), userdata_index("work_powers") + 4 * N_WORK)


@njit(cache=True, error_model="numpy")
def _frame_term_power(A, u, v, w, p, q, r, F, M):
    """The power of the frame term :func:`~hla_mj.forces.added_mass.frame_term_loads` of
    apparent mass ``A`` at the body's inertial velocity ``(u v w, p q r)`` (paper body axes):
    the rate of change of ``nu^T A nu / 2`` that MuJoCo's mass matrix leaves out (Kirchhoff's
    velocity terms at the same velocity do no work: ``-(omega x P).v - (v x P + omega x H).omega
    = 0``). ``F``, ``M`` scratch."""
    for k in range(3):
        F[k] = 0.0
        M[k] = 0.0
    frame_term_loads(A, u, v, w, p, q, r, F, M)
    return F[0] * u + F[1] * v + F[2] * w + M[0] * p + M[1] * q + M[2] * r


@njit(cache=True, error_model="numpy")
def component_powers(B, U, S, bv0, bv1, bv2, w0, w1, w2, qvel, xmat, ten_velocity):
    """Each component's load power of this evaluation into ``U.load_power`` (W).

    ``bv`` the hull origin's inertial velocity in its body axes (FLU, ``R^T v_o``, as the
    evaluation computed it), ``w`` its body rates (FLU); the point loads ``U.force_b``, ``U.moment_b`` (paper axes),
    the container's ``U.payload_force_b``, ``U.payload_moment_b`` (its paper axes) and the
    cable tensions ``U.cable_tension`` as this evaluation wrote them.
    """
    P = U.load_power
    for i in range(N_WORK):
        P[i] = 0.0
    U.apparent_mass_power[0] = U.apparent_mass_power[1] = 0.0
    am_on = B.added_mass_on != 0.0
    Fp, Mp = U.force_b, U.moment_b
    if B.hull_free != 0:
        for i in range(min(B.n_points, W_PAYLOAD)):
            rx, ry, rz = B.r_flu[i, 0], B.r_flu[i, 1], B.r_flu[i, 2]
            u0 = bv0 + (w1 * rz - w2 * ry)                  # the point's velocity, paper axes
            u1 = -(bv1 + (w2 * rx - w0 * rz))
            u2 = -(bv2 + (w0 * ry - w1 * rx))
            P[i] = (Fp[i, 0] * u0 + Fp[i, 1] * u1 + Fp[i, 2] * u2) + (Mp[i, 0] * w0 - Mp[i, 1] * w1
                                                                    - Mp[i, 2] * w2)
        if am_on:
            U.apparent_mass_power[0] = _frame_term_power(B.added_mass, bv0, -bv1, -bv2, w0, -w1, -w2,
                                                         S.am_f, S.am_m)
    if B.payload_free != 0:
        b = B.payload_dof
        X = xmat[B.payload_id]
        vx, vy, vz = qvel[b], qvel[b + 1], qvel[b + 2]
        pu = vx * X[0] + vy * X[3] + vz * X[6]              # its c.g.'s velocity, its FLU axes
        pv = vx * X[1] + vy * X[4] + vz * X[7]
        pz = vx * X[2] + vy * X[5] + vz * X[8]
        f, m = U.payload_force_b, U.payload_moment_b
        P[W_PAYLOAD] = (f[0] * pu - f[1] * pv - f[2] * pz) + (m[0] * qvel[b + 3] - m[1] * qvel[b + 4]
                                                             - m[2] * qvel[b + 5])
        if am_on and B.payload_added_mass_on != 0:
            U.apparent_mass_power[1] = _frame_term_power(B.payload_added_mass, pu, -pv, -pz, qvel[b + 3],
                                                         -qvel[b + 4], -qvel[b + 5], S.am_f, S.am_m)
        s = 0.0
        for c in range(B.n_cables):
            s -= U.cable_tension[c] * ten_velocity[B.cable_id[c]]
        P[W_SLING] = s


@njit(cache=True, error_model="numpy")
def integrate_work(B, U, t):
    """Add this evaluation's ``U.load_power`` to the work ``U.work`` by the integrator's
    quadrature (see the module notes), the hull's and the container's less their apparent
    masses' ideal part ``U.apparent_mass_power`` (their kinetic energy, ``U.energy``): the last four evaluations' times and powers are kept
    in ``U.work_times`` and ``U.work_powers``, newest last."""
    T, Pw, P = U.work_times, U.work_powers, U.load_power
    for s in range(3):
        T[s] = T[s + 1]
        for i in range(N_WORK):
            Pw[s, i] = Pw[s + 1, i]
    T[3] = t
    for i in range(N_WORK):
        Pw[3, i] = P[i]
    Pw[3, 0] -= U.apparent_mass_power[0]             # the hull's and the container's work: their
    Pw[3, W_PAYLOAD] -= U.apparent_mass_power[1]     # apparent masses' ideal part is kinetic energy
    W = U.work
    if B.rk4_stages != 0.0:
        # RK4's stages at t, t + h/2, t + h/2, t + h (h from the times themselves: a time
        # step changed after set-up is still recognised)
        half = T[1] - T[0]
        tol = 1e-6 * half
        if half > 0.0 and abs(T[2] - T[1]) < tol and abs(T[3] - T[2] - half) < tol:
            h = 2.0 * half
            for i in range(N_WORK):
                W[i] += h / 6.0 * (Pw[0, i] + 2.0 * Pw[1, i] + 2.0 * Pw[2, i] + Pw[3, i])
            T[0] = T[1] = T[2] = np.nan
    else:
        h = B.timestep
        if abs(T[3] - T[2] - h) < 1e-6 * h:
            for i in range(N_WORK):
                W[i] += h * Pw[2, i]
            T[2] = np.nan


@njit(cache=True, error_model="numpy")
def reset_work(U):
    """Zero the work and forget the evaluations it was integrating."""
    for i in range(N_WORK):
        U.work[i] = 0.0
    for s in range(4):
        U.work_times[s] = np.nan
