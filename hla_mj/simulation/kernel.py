"""The force evaluation of one step, compiled: MuJoCo glue that calls the one
implementation of each force and wind model.

:func:`evaluate` is one evaluation of every hla_mj force for one vehicle: it reads the
state from ``mjData``'s arrays, calls the models of :mod:`hla_mj.forces` and
:mod:`hla_mj.atmosphere` (the same functions every Python caller uses; numba inlines
them here), writes the generalized forces to ``qfrc_passive``, the loads to the
:data:`~hla_mj.simulation.kernel_layout.OUTPUT` record in ``mjData.userdata``, and adds
the hull's apparent mass into MuJoCo's mass matrix. It holds no physics of its own:
frames, sums about the c.v., the cables' generalized forces, the mass-matrix patch.

:data:`kernel` is MuJoCo's control callback in native code, a numba ``@cfunc`` with the
signature ``void(const mjModel*, mjData*)`` installed with
``mujoco.set_mjcb_control(kernel.ctypes)``: no Python, and no GIL, runs inside
``mj_step`` (MuJoCo's python docs, "Callbacks"). It finds the vehicle's block (the
:data:`~hla_mj.simulation.kernel_layout.VEHICLE` record) by the ``mjModel`` it is called
with (:mod:`~hla_mj.simulation.kernel_native`), views the ``mjData`` arrays through the
pointer offsets of the block, and calls :func:`evaluate`. The Python route
(``Airship(kernel="python")``, for debugging and for a user's own Python wind
disturbances) calls the same :func:`evaluate` from a Python ``mjcb_control``; with
``NUMBA_DISABLE_JIT=1`` that is plain Python, line by line.

Each evaluation:

1. the velocity of every component point relative to the air: the wind field at each
   point at the evaluation's own time (:func:`hla_mj.atmosphere.field.wind_at`), plus the
   gust ``ctrl`` channels 22..27;
2. hull, tail, parasite, payload aerodynamics, the mixer with its limits, rotors and
   propellers, the Kirchhoff velocity terms;
3. the sum about the hull origin (the c.v.), buoyancy, the slung payload's aerodynamics
   and the cable tensions through the tendon Jacobian;
4. the hull's apparent mass into ``mjData.M`` (:mod:`~hla_mj.simulation.apparent_mass`),
   re-factorized by the caller.
"""
from __future__ import annotations

import numpy as np
from numba import carray, cfunc, njit, types

from hla_mj.atmosphere.field import wind_at
from hla_mj.core._native import address_of, as_f64p, as_record_p
from hla_mj.forces.added_mass import (
    frame_term_loads,
    generalized_apparent_mass,
    kirchhoff_loads_6x6,
    plate_couples_removed,
)
from hla_mj.forces.cable import cable_elastic_energy_at, cable_tension_at
from hla_mj.forces.drive_train import N_STATES, drive_train_rates, speed_set_points
from hla_mj.forces.hull import hull_loads
from hla_mj.forces.hull_stations import constraint_station_loads, hull_station_loads
from hla_mj.forces.mixer import mix_at, mix_extra_at
from hla_mj.forces.parasite import flat_plate_drag_at
from hla_mj.forces.payload import payload_loads, payload_loads_in_flow
from hla_mj.forces.propeller import propeller_loads_at_speed
from hla_mj.forces.rotor import rotor_loads_at_speed, tpp_state_loads
from hla_mj.forces.rotor_wake import wake_centre, wake_download_loads, wake_velocity_about, wake_velocity_at
from hla_mj.forces.tail import flap_incidence_at, tail_panel_loads
from hla_mj.simulation.kernel_layout import (
    CTRL_FIN,
    MAX_ACT,
    N_CTRL,
    N_PATCHED,
    OUTPUT_T,
    SCRATCH,
    SCRATCH_T,
    U_ACT_DOT,
    VEHICLE_T,
)
from hla_mj.simulation.kernel_native import (
    lookup,
    mj_factorM,
    mj_freeStack,
    mj_markStack,
    mj_projectConstraint,
    mj_stackAllocNum,
    pointer_at,
    userdata_offset,
)
from hla_mj.simulation.work import component_powers, integrate_work

__all__ = ["evaluate", "kernel", "act_dyn"]

_SCRATCH_DOUBLES = SCRATCH.itemsize // 8

# The compile below is numba's, once per copy of the package (cached after): say so when it runs.
from hla_mj.simulation.kernel_cache import compile_notice  # noqa: E402

_notice = compile_notice(__file__)


@njit(cache=True, error_model="numpy")
def evaluate(B, U, S, qvel, xmat, xpos, ctrl, t, qfp, ten_length, ten_velocity, ten_J, Mm, bias, act):
    """Every hla_mj force of one evaluation (see the module notes).

    ``B`` the vehicle's :data:`~hla_mj.simulation.kernel_layout.VEHICLE` record, ``U`` its
    :data:`~hla_mj.simulation.kernel_layout.OUTPUT` record (in ``mjData.userdata``), ``S``
    a :data:`~hla_mj.simulation.kernel_layout.SCRATCH` record; then ``mjData``'s arrays
    (``xmat`` (nbody, 9), ``xpos`` (nbody, 3), ``ten_J`` (ntendon, nv), ``bias`` its
    ``qfrc_bias``, ``act`` its ``B.n_act`` activations: the drive train's states when
    ``B.drive_train.enabled``, then the rotors' flapping states when
    ``B.rotor.tpp_dynamics``), ``t`` its time.

    Returns
    -------
    bool
        True if the apparent mass was added to ``Mm`` (``mjData.M``): the caller
        re-factorizes (``mj_factorM``, and ``mj_projectConstraint`` if ``B.M_project``).
    """
    U.calls += 1.0
    U.payload_wake_velocity = 0.0
    nv = B.nv
    qf = S.qf
    for i in range(nv):
        qf[i] = 0.0
    R, Rn, f3, m3 = S.R, S.Rn, S.f3, S.m3
    Vf, Fp, Mp = U.v_rel_b, U.force_b, U.moment_b
    rho = B.rho
    hid = B.hull_id
    free = B.hull_free != 0
    a = B.hull_dof
    if free:
        for i in range(3):
            for j in range(3):
                R[i, j] = xmat[hid, 3 * i + j]
        vo0, vo1, vo2 = qvel[a], qvel[a + 1], qvel[a + 2]
        w0, w1, w2 = qvel[a + 3], qvel[a + 4], qvel[a + 5]
    else:
        for i in range(3):
            for j in range(3):
                R[i, j] = B.R_fixed[i, j]
        vo0 = vo1 = vo2 = w0 = w1 = w2 = 0.0
    npts = B.n_points
    # ---- 1. velocity of every point relative to the air (hull FLU axes, then paper axes)
    bv0 = vo0 * R[0, 0] + vo1 * R[1, 0] + vo2 * R[2, 0]          # R^T v_o
    bv1 = vo0 * R[0, 1] + vo1 * R[1, 1] + vo2 * R[2, 1]
    bv2 = vo0 * R[0, 2] + vo1 * R[1, 2] + vo2 * R[2, 2]
    wind_on = B.wind.blows != 0.0 or B.extra_wind_on != 0.0
    hx, hy, hz = xpos[hid, 0], xpos[hid, 1], xpos[hid, 2]
    wind = S.wind
    if wind_on:
        # the hull pose in NED: c.v. = xpos * FLIP, rotation body -> NED = (R * FLIP).T * FLIP
        S.c[0], S.c[1], S.c[2] = hx, -hy, -hz
        for i in range(3):
            fi = 1.0 if i == 0 else -1.0
            for j in range(3):
                fj = 1.0 if j == 0 else -1.0
                Rn[i, j] = R[j, i] * fj * fi
        pts = S.pts
        points_ned(B, R, hx, hy, hz, pts)
        wind_at(B.wind, U.wind_report, t, pts, B.point_group, 0, npts, S.c, Rn, wind, S.ref, S.val,
                S.samp)
        if B.extra_wind_on != 0.0:
            for i in range(npts):
                for k in range(3):
                    wind[i, k] += B.extra_wind_e[i, k]
    for i in range(npts):
        rx, ry, rz = B.r_vel_flu[i, 0], B.r_vel_flu[i, 1], B.r_vel_flu[i, 2]
        V0 = bv0 + (w1 * rz - w2 * ry)
        V1 = bv1 + (w2 * rx - w0 * rz)
        V2 = bv2 + (w0 * ry - w1 * rx)
        if wind_on:
            e0, e1, e2 = wind[i, 0], -wind[i, 1], -wind[i, 2]
            V0 -= e0 * R[0, 0] + e1 * R[1, 0] + e2 * R[2, 0]
            V1 -= e0 * R[0, 1] + e1 * R[1, 1] + e2 * R[2, 1]
            V2 -= e0 * R[0, 2] + e1 * R[1, 2] + e2 * R[2, 2]
        Vf[i, 0] = V0
        Vf[i, 1] = -V1
        Vf[i, 2] = -V2
        for k in range(3):
            Fp[i, k] = 0.0
            Mp[i, k] = 0.0
    # the gust ctrl channels: 22..24 at the hull, rotors and propellers, 25..27 at the tail
    for i in range(11):
        c0 = 25 if (i == 1 or i == 2) else 22
        for k in range(3):
            Vf[i, k] -= ctrl[c0 + k]
    # interference: the hull's potential flow at the tail panels and the hubs, G v_rel_cv
    # (hla_mj.forces.hull_flow; [interference] hull_flow)
    if B.hull_flow_on != 0.0:
        c0, c1, c2 = Vf[0, 0], Vf[0, 1], Vf[0, 2]
        for i in range(1, min(npts, 11)):
            G = B.hull_flow_G[i]
            for k in range(3):
                Vf[i, k] += G[k, 0] * c0 + G[k, 1] * c1 + G[k, 2] * c2
    p, q, r = w0, -w1, -w2                      # paper body rates

    # ---- 2. force models, paper axes
    aero = B.aero_on != 0.0
    pay_aero = B.payload_aero_on != 0.0
    if aero:
        hull_loads(B.hull, Vf[0, 0], Vf[0, 1], Vf[0, 2], p, q, r, rho, Fp[0], Mp[0], U.hull_strips)
        for i in range(7, 11):
            flat_plate_drag_at(B.lpu_drag_area, Vf[i, 0], Vf[i, 1], Vf[i, 2], rho, Fp[i])
    # mixer: controls = clip(M cmd + direct, lower, upper)
    for k in range(6):
        S.commands[k] = ctrl[k]
    for k in range(16):
        S.direct[k] = ctrl[6 + k]
    mix_at(B.mixer, S.commands, S.direct, U.controls, U.clipped)
    # the other 11 control points (fins, rotor and propeller speeds): direct + mixed
    mix_extra_at(B.mixer, S.commands, ctrl, CTRL_FIN, U.extra_controls)
    # the speeds: the control points clipped to the file's range; with the drive train the
    # shafts' speeds are its states and the control points its governors' set points
    speed_set_points(B.drive_train, U.extra_controls)
    drive = B.drive_train.enabled != 0.0
    tpp = B.rotor.tpp_dynamics != 0.0
    for k in range(8):
        s_k = act[k] if drive else U.extra_controls[3 + k]
        S.speed_ratio[k] = 1.0 + s_k / (B.rotor.omega if k < 4 else B.propeller.omega)
    if B.rotors_on != 0.0:
        for i in range(4):
            j = 3 + i
            out = U.rotor[i]
            # the hub's height above the ground plane (world z = 0): xpos + R r_flu, up
            height = hz + (R[2, 0] * B.r_flu[j, 0] + R[2, 1] * B.r_flu[j, 1] + R[2, 2] * B.r_flu[j, 2])
            # the rotor's speed: rated + the control point or the drive train's state (rad/s)
            rotor_loads_at_speed(B.rotor, S.speed_ratio[i], Vf[j, 0], Vf[j, 1], Vf[j, 2], p, q, U.controls[4 * i],
                                 U.controls[4 * i + 1], U.controls[4 * i + 2], B.rotor_direction[i],
                                 rho, height, out)
            if tpp:
                # the flapping as states: the TPP at its state's tilt, lagging the quasi-static
                a0 = B.tpp_offset + 2 * i
                U.tpp_quasi_static[2 * i] = -out.flap_lon
                U.tpp_quasi_static[2 * i + 1] = out.flap_lat
                tpp_state_loads(B.rotor, S.speed_ratio[i], Vf[j, 0], Vf[j, 1], Vf[j, 2], act[a0],
                                act[a0 + 1], B.rotor_direction[i], rho, out, U.act_dot[a0:a0 + 2])
            for k in range(3):
                Fp[j, k] += out.force_b[k]
                Mp[j, k] += out.moment_b[k]
        if B.rotor_wake_on != 0.0:
            rotor_wake_interference(B, U, S, Vf, Fp[0], Mp[0], rho)
    # a rigid container (after the rotors: their wakes may reach it; its loads are its own)
    if aero and B.rigid_payload != 0 and pay_aero:
        Q = B.R_payload_hull   # payload -> hull (FRD); v @ Q, omega @ Q into payload axes
        wake = B.container_wake_on != 0.0 and B.rotors_on != 0.0
        if wake:
            # [interference] container_wake: its c.g. and x axis in hull paper axes, the hull's
            # z on its y and z axes; the air moves down at w: the point's v_rel up
            U.payload_wake_velocity = container_wake(
                B, U, S, Vf, B.r_flu[11, 0], -B.r_flu[11, 1], -B.r_flu[11, 2], Q[0, 0], Q[1, 0], Q[2, 1], Q[2, 2],
                S.wake_ay, S.wake_az)
            Vf[11, 2] -= U.payload_wake_velocity
        pu = Vf[11, 0] * Q[0, 0] + Vf[11, 1] * Q[1, 0] + Vf[11, 2] * Q[2, 0]
        pv = Vf[11, 0] * Q[0, 1] + Vf[11, 1] * Q[1, 1] + Vf[11, 2] * Q[2, 1]
        pz = Vf[11, 0] * Q[0, 2] + Vf[11, 1] * Q[1, 2] + Vf[11, 2] * Q[2, 2]
        pp = p * Q[0, 0] + q * Q[1, 0] + r * Q[2, 0]
        pq = p * Q[0, 1] + q * Q[1, 1] + r * Q[2, 1]
        pr = p * Q[0, 2] + q * Q[1, 2] + r * Q[2, 2]
        if wake:
            payload_loads_in_flow(B.payload, pu, pv, pz, pp, pq, pr, rho, S.wake_ay, S.wake_az, f3, m3)
        else:
            payload_loads(B.payload, pu, pv, pz, pp, pq, pr, rho, f3, m3)
        for k in range(3):
            Fp[11, k] += Q[k, 0] * f3[0] + Q[k, 1] * f3[1] + Q[k, 2] * f3[2]
            Mp[11, k] += Q[k, 0] * m3[0] + Q[k, 1] * m3[1] + Q[k, 2] * m3[2]
    # the tail panels (after the rotors: their wakes may reach the panels)
    if aero:
        for i in range(2):
            # the fin control points: each panel's trailing-edge surface
            fl = flap_incidence_at(B.tail, i, U.extra_controls[0], U.extra_controls[1],
                                   U.extra_controls[2])
            tail_panel_loads(B.tail, i, Vf[1 + i, 0], Vf[1 + i, 1], Vf[1 + i, 2], rho, Fp[1 + i],
                             Mp[1 + i], fl)
    if B.rotors_on != 0.0:
        for i in range(4):
            j = 7 + i
            out = U.propeller[i]
            propeller_loads_at_speed(B.propeller, S.speed_ratio[4 + i], Vf[j, 0], Vf[j, 1], Vf[j, 2],
                                     U.controls[4 * i + 3], B.propeller_direction[i], rho, out)
            for k in range(3):
                Fp[j, k] += out.force_b[k]
                Mp[j, k] += out.moment_b[k]
    if drive:
        drive_train_step(B, U, S, Mp, act)
    if tpp and B.rotors_on == 0.0:
        for k in range(8):
            U.act_dot[B.tpp_offset + k] = 0.0                # a still rotor's disc stays put
    am_on = B.added_mass_on != 0.0
    if am_on and free:
        u0, v0, ww0 = Vf[0, 0], Vf[0, 1], Vf[0, 2]
        kirchhoff_loads_6x6(B.added_mass, u0, v0, ww0, p, q, r, f3, m3)
        # and the frame term of what the mass matrix carries: MuJoCo's qacc is inertial
        frame_term_loads(B.added_mass, u0, v0, ww0, p, q, r, f3, m3)
        if aero and B.tail_plate_couple_removed != 0.0:
            # the tail plates' own Munk couples: their lift at the a.c. carries them
            plate_couples_removed(B.tail_plate_mass, B.tail_plate_normal, B.tail_plate_point,
                                  u0, v0, ww0, p, q, r, m3)
        for k in range(3):
            Fp[0, k] += f3[k]
            Mp[0, k] += m3[k]

    # ---- 3. sum about the hull origin (the c.v.), MuJoCo axes
    Ft0 = Ft1 = Ft2 = Mt0 = Mt1 = Mt2 = 0.0
    for i in range(npts):
        fx, fy, fz = Fp[i, 0], -Fp[i, 1], -Fp[i, 2]
        rx, ry, rz = B.r_flu[i, 0], B.r_flu[i, 1], B.r_flu[i, 2]
        Ft0 += fx
        Ft1 += fy
        Ft2 += fz
        Mt0 += (ry * fz - rz * fy) + Mp[i, 0]
        Mt1 += (rz * fx - rx * fz) - Mp[i, 1]
        Mt2 += (rx * fy - ry * fx) - Mp[i, 2]
    buoy_on = B.buoyancy_on != 0.0
    if free:
        qf[a] = R[0, 0] * Ft0 + R[0, 1] * Ft1 + R[0, 2] * Ft2
        qf[a + 1] = R[1, 0] * Ft0 + R[1, 1] * Ft1 + R[1, 2] * Ft2
        qf[a + 2] = R[2, 0] * Ft0 + R[2, 1] * Ft1 + R[2, 2] * Ft2
        qf[a + 3] = Mt0
        qf[a + 4] = Mt1
        qf[a + 5] = Mt2
        if buoy_on:
            qf[a + 2] += B.static_lift
    U.buoyancy = B.static_lift if buoy_on else 0.0

    # ---- the payload on its sling
    if B.payload_free != 0:
        pid = B.payload_id
        b = B.payload_dof
        pam_on = am_on and B.payload_added_mass_on != 0
        for k in range(3):
            U.payload_force_b[k] = 0.0
            U.payload_moment_b[k] = 0.0
        if (aero and pay_aero) or pam_on:
            X = xmat[pid]
            vx, vy, vz = qvel[b], qvel[b + 1], qvel[b + 2]
            pu = vx * X[0] + vy * X[3] + vz * X[6]
            pv = vx * X[1] + vy * X[4] + vz * X[7]
            pz = vx * X[2] + vy * X[5] + vz * X[8]
            if wind_on:
                pts = S.pts
                pts[0, 0] = xpos[pid, 0]
                pts[0, 1] = -xpos[pid, 1]
                pts[0, 2] = -xpos[pid, 2]
                wind_at(B.wind, U.wind_report, t, pts, B.point_group, 12, 1, S.c, Rn, wind, S.ref,
                        S.val, S.samp)
                if B.extra_wind_on != 0.0:
                    for k in range(3):
                        wind[0, k] += B.extra_wind_e[12, k]
                e0, e1, e2 = wind[0, 0], -wind[0, 1], -wind[0, 2]
                pu -= e0 * X[0] + e1 * X[3] + e2 * X[6]
                pv -= e0 * X[1] + e1 * X[4] + e2 * X[7]
                pz -= e0 * X[2] + e1 * X[5] + e2 * X[8]
            wake = B.container_wake_on != 0.0 and B.rotors_on != 0.0 and aero and pay_aero
            if wake:
                # [interference] container_wake: the c.g. and the container's x axis in hull
                # paper axes (R^T of world offsets, flipped), the hull's z (down) on the
                # container's axes (FLU: X^T of -R's third column)
                o0, o1, o2 = xpos[pid, 0] - hx, xpos[pid, 1] - hy, xpos[pid, 2] - hz
                d0 = -(R[0, 2] * X[0] + R[1, 2] * X[3] + R[2, 2] * X[6])
                d1 = -(R[0, 2] * X[1] + R[1, 2] * X[4] + R[2, 2] * X[7])
                d2 = -(R[0, 2] * X[2] + R[1, 2] * X[5] + R[2, 2] * X[8])
                ww = container_wake(
                    B, U, S, Vf, R[0, 0] * o0 + R[1, 0] * o1 + R[2, 0] * o2,
                    -(R[0, 1] * o0 + R[1, 1] * o1 + R[2, 1] * o2), -(R[0, 2] * o0 + R[1, 2] * o1 + R[2, 2] * o2),
                    R[0, 0] * X[0] + R[1, 0] * X[3] + R[2, 0] * X[6],
                    -(R[0, 1] * X[0] + R[1, 1] * X[3] + R[2, 1] * X[6]), -d1, -d2, S.wake_ay, S.wake_az)
                U.payload_wake_velocity = ww
                pu -= ww * d0                      # the air moves at ww along the hull's z
                pv -= ww * d1
                pz -= ww * d2
            pp, pq, pr = qvel[b + 3], -qvel[b + 4], -qvel[b + 5]
            if aero and pay_aero:
                if wake:
                    payload_loads_in_flow(B.payload, pu, -pv, -pz, pp, pq, pr, rho, S.wake_ay, S.wake_az,
                                          f3, m3)
                else:
                    payload_loads(B.payload, pu, -pv, -pz, pp, pq, pr, rho, f3, m3)
                for k in range(3):
                    U.payload_force_b[k] = f3[k]
                    U.payload_moment_b[k] = m3[k]
            if pam_on:
                # the container's apparent mass on its own body (its mass-matrix block below):
                # Kirchhoff's velocity terms and the frame term, payload axes at its c.g.
                kirchhoff_loads_6x6(B.payload_added_mass, pu, -pv, -pz, pp, pq, pr, f3, m3)
                frame_term_loads(B.payload_added_mass, pu, -pv, -pz, pp, pq, pr, f3, m3)
                for k in range(3):
                    U.payload_force_b[k] += f3[k]
                    U.payload_moment_b[k] += m3[k]
            for k in range(3):
                f3[k] = U.payload_force_b[k]
                m3[k] = U.payload_moment_b[k]
            g0, g1, g2 = f3[0], -f3[1], -f3[2]
            for k in range(3):
                qf[b + k] += X[3 * k] * g0 + X[3 * k + 1] * g1 + X[3 * k + 2] * g2
            qf[b + 3] += m3[0]
            qf[b + 4] -= m3[1]
            qf[b + 5] -= m3[2]
        if buoy_on:
            qf[b + 2] += B.payload_static_lift
        attached = B.sling_attached != 0.0
        for c in range(B.n_cables):
            tid = B.cable_id[c]
            T = cable_tension_at(ten_length[tid], ten_velocity[tid], B.cable_rest_length[c],
                                 B.cable_stiffness[c], B.cable_damping[c])
            if not attached:
                T = 0.0                       # released: every cable carries exactly nothing
            U.cable_tension[c] = T
            # cable by cable (not T @ J: BLAS's order leaves the mirror pairs' rounding as a
            # side force that the unstable sway-yaw root grows)
            for j in range(nv):
                qf[j] -= T * ten_J[tid, j]

    for i in range(nv):
        qfp[i] = qf[i]
    # ---- each component's power and work (hla_mj.simulation.work)
    component_powers(B, U, S, bv0, bv1, bv2, w0, w1, w2, qvel, xmat, ten_velocity)
    integrate_work(B, U, t)

    # ---- 4. the apparent mass into MuJoCo's own mass matrix, once per position stage
    #      (hla_mj.simulation.apparent_mass): d.M still holding the entries of the last
    #      patch means the position stage was skipped since
    patched = False
    if am_on and free:
        # J^T M_A J on the lower triangle of the hull's block (apparent_mass.PATCHED)
        patched = add_apparent_mass(Mm, B.M_index, U.M_patched, R, B.added_mass, S.A)
    if am_on and B.payload_added_mass_on != 0 and B.payload_free != 0:
        # the slung container's own, on its free joint (its c.g., its axes)
        Rp = S.Rp
        X = xmat[B.payload_id]
        for i in range(3):
            for j in range(3):
                Rp[i, j] = X[3 * i + j]
        if add_apparent_mass(Mm, B.payload_M_index, U.payload_M_patched, Rp, B.payload_added_mass, S.A):
            patched = True
    # ---- 5. the hull's structural loads at its stations, when asked for
    if B.hull_stations.on != 0.0 and free:
        hull_structure(B, U, S, qf, bias, Mm, R, w0, w1, w2, ten_J, aero)
        mechanical_energies(B, U, qvel, xpos, xmat, Mm, ten_length, R)
    return patched


@njit(cache=True, error_model="numpy")
def _block_energy(Mm, idx, v, a):
    """``v^T M v / 2`` of the 6 x 6 block of ``d.M`` at the lower-triangle indices ``idx``,
    for the free joint at dof ``a`` (an index < 0: an entry MuJoCo does not store, zero)."""
    e = 0.0
    k = 0
    for i in range(6):
        for j in range(i + 1):
            n = int(idx[k])
            k += 1
            if n < 0:
                continue
            e += (0.5 if i == j else 1.0) * Mm[n] * v[a + i] * v[a + j]
    return e


@njit(cache=True, error_model="numpy")
def mechanical_energies(B, U, qvel, xpos, xmat, Mm, ten_length, R):
    """The mechanical energy by component into ``U.energy`` (J): [0] the hull's bodies' kinetic
    energy (rigid), [1] the apparent mass's (``qvel^T (M + A) qvel / 2`` of the hull's block of
    ``d.M`` less [0]), [2] the hull's weights' potential, [3] its buoyancy's, [4] the slung
    payload's kinetic, [5] its weight's and [6] its buoyancy's potential, [7] the sling's
    elastic energy (:func:`~hla_mj.forces.cable.cable_elastic_energy_at`), [8] their sum.
    Potentials from the world origin, along gravity (``m g z``; ``-B z`` for a lift B)."""
    st = B.hull_stations
    E = U.energy
    a = B.hull_dof
    gw = st.gravity
    g = (gw[0] * gw[0] + gw[1] * gw[1] + gw[2] * gw[2]) ** 0.5
    total = _block_energy(Mm, st.M_index, qvel, a)
    # rigid: m |v|^2 / 2 + m v.(w x c) + w.I_o w / 2, body axes (paper: cg, I_o; v, w flipped)
    v0 = qvel[a] * R[0, 0] + qvel[a + 1] * R[1, 0] + qvel[a + 2] * R[2, 0]
    v1 = -(qvel[a] * R[0, 1] + qvel[a + 1] * R[1, 1] + qvel[a + 2] * R[2, 1])
    v2 = -(qvel[a] * R[0, 2] + qvel[a + 1] * R[1, 2] + qvel[a + 2] * R[2, 2])
    w0, w1, w2 = qvel[a + 3], -qvel[a + 4], -qvel[a + 5]
    c, I, m = st.cg, st.inertia_o, st.mass
    wc0 = w1 * c[2] - w2 * c[1]
    wc1 = w2 * c[0] - w0 * c[2]
    wc2 = w0 * c[1] - w1 * c[0]
    Iw0 = I[0, 0] * w0 + I[0, 1] * w1 + I[0, 2] * w2
    Iw1 = I[1, 0] * w0 + I[1, 1] * w1 + I[1, 2] * w2
    Iw2 = I[2, 0] * w0 + I[2, 1] * w1 + I[2, 2] * w2
    E[0] = (0.5 * m * (v0 * v0 + v1 * v1 + v2 * v2) + m * (v0 * wc0 + v1 * wc1 + v2 * wc2)
            + 0.5 * (w0 * Iw0 + w1 * Iw1 + w2 * Iw2))
    E[1] = total - E[0]
    h = B.hull_id
    zc = zo = 0.0
    for k in range(3):
        ck = xpos[h, k] + (R[k, 0] * c[0] - R[k, 1] * c[1] - R[k, 2] * c[2])   # c.g. (c flipped to FLU)
        zc -= gw[k] * ck / g
        zo -= gw[k] * xpos[h, k] / g
    E[2] = m * g * zc
    E[3] = -(B.static_lift if B.buoyancy_on != 0.0 else 0.0) * zo
    E[4] = E[5] = E[6] = E[7] = 0.0
    if B.payload_free != 0:
        b = B.payload_dof
        p = B.payload_id
        E[4] = _block_energy(Mm, st.payload_M_index, qvel, b)
        zc = zo = 0.0
        pc = st.payload_cg
        for k in range(3):
            ck = xpos[p, k] + (xmat[p, 3 * k] * pc[0] + xmat[p, 3 * k + 1] * pc[1] + xmat[p, 3 * k + 2] * pc[2])
            zc -= gw[k] * ck / g
            zo -= gw[k] * xpos[p, k] / g
        E[5] = st.payload_mass * g * zc
        E[6] = -(B.payload_static_lift if B.buoyancy_on != 0.0 else 0.0) * zo
        if B.sling_attached != 0.0:
            for ci in range(B.n_cables):
                E[7] += cable_elastic_energy_at(ten_length[B.cable_id[ci]], B.cable_rest_length[ci],
                                                B.cable_stiffness[ci])
    E[8] = E[0] + E[1] + E[2] + E[3] + E[4] + E[5] + E[6] + E[7]


@njit(cache=True, error_model="numpy")
def hull_structure(B, U, S, qf, bias, Mm, R, w0, w1, w2, ten_J, aero):
    """The hull's station loads of this evaluation (:mod:`hla_mj.forces.hull_stations`),
    with the accelerations of MuJoCo's own equations of motion on the hull's free joint,
    ``(M + A) qacc = qfrc_passive - qfrc_bias`` (``d.M`` holding the apparent mass), and the
    apparent mass's reaction ``-A qacc = M_rigid qacc - (qfrc_passive - qfrc_bias)``
    (``M_rigid`` the hull's bodies' own); every vector in paper body axes."""
    st = B.hull_stations
    a = B.hull_dof
    Mh, x, v = S.st_M, S.st_x, S.st_v
    k = 0
    for i in range(6):
        for j in range(i + 1):
            Mh[i, j] = Mm[int(st.M_index[k])]
            k += 1
    for i in range(6):
        x[i] = qf[a + i] - bias[a + i]
        x[6 + i] = x[i]
    # Cholesky of the symmetric positive definite block (lower triangle), then the solve
    for j in range(6):
        d = Mh[j, j]
        for k in range(j):
            d -= Mh[j, k] * Mh[j, k]
        d = d ** 0.5
        Mh[j, j] = d
        for i in range(j + 1, 6):
            e = Mh[i, j]
            for k in range(j):
                e -= Mh[i, k] * Mh[j, k]
            Mh[i, j] = e / d
    for i in range(6):
        e = x[6 + i]
        for k in range(i):
            e -= Mh[i, k] * x[6 + k]
        x[6 + i] = e / Mh[i, i]
    for i in range(5, -1, -1):
        e = x[6 + i]
        for k in range(i + 1, 6):
            e -= Mh[k, i] * x[6 + k]
        x[6 + i] = e / Mh[i, i]
    # into paper body axes: world -> hull FLU (R^T), FLU -> FRD (y, z flipped)
    gw = st.gravity
    for i in range(3):
        f = 1.0 if i == 0 else -1.0
        v[0, i] = f * (R[0, i] * x[6] + R[1, i] * x[7] + R[2, i] * x[8])          # a_cv
        v[1, i] = f * x[9 + i]                                                   # alpha
        v[3, i] = f * (R[0, i] * gw[0] + R[1, i] * gw[1] + R[2, i] * gw[2])      # g
        v[4, i] = f * R[2, i] * (B.static_lift if B.buoyancy_on != 0.0 else 0.0)  # buoyancy
        v[7, i] = f * (R[0, i] * x[0] + R[1, i] * x[1] + R[2, i] * x[2])          # Q - b, force
    v[2, 0], v[2, 1], v[2, 2] = w0, -w1, -w2                                     # omega
    # -A qacc = M_rigid qacc - (Q - b): force m (a + alpha x c), moment I_o alpha + m c x a
    m, c, Io = st.mass, st.cg, st.inertia_o
    a0, al = v[0], v[1]
    v[5, 0] = m * (a0[0] + al[1] * c[2] - al[2] * c[1]) - v[7, 0]
    v[5, 1] = m * (a0[1] + al[2] * c[0] - al[0] * c[2]) - v[7, 1]
    v[5, 2] = m * (a0[2] + al[0] * c[1] - al[1] * c[0]) - v[7, 2]
    for i in range(3):
        f = 1.0 if i == 0 else -1.0
        v[6, i] = (Io[i, 0] * al[0] + Io[i, 1] * al[1] + Io[i, 2] * al[2]) - f * x[3 + i]
    v[6, 0] += m * (c[1] * a0[2] - c[2] * a0[1])
    v[6, 1] += m * (c[2] * a0[0] - c[0] * a0[2])
    v[6, 2] += m * (c[0] * a0[1] - c[1] * a0[0])
    # the cables' forces on the hull (-T J, world) and the points, paper axes
    ncab = B.n_cables if B.payload_free != 0 else 0
    cab = S.st_cab
    for ci in range(ncab):
        T = U.cable_tension[ci]
        tid = B.cable_id[ci]
        for i in range(3):
            f = 1.0 if i == 0 else -1.0
            cab[ci, i] = -T * f * (R[0, i] * ten_J[tid, a] + R[1, i] * ten_J[tid, a + 1]
                                   + R[2, i] * ten_J[tid, a + 2])
    npts = B.n_points
    for i in range(npts):
        S.st_r[i, 0] = B.r_flu[i, 0]
        S.st_r[i, 1] = -B.r_flu[i, 1]
        S.st_r[i, 2] = -B.r_flu[i, 2]
    if not aero:
        for i in range(U.hull_strips.shape[0]):
            U.hull_strips[i, 0] = 0.0
            U.hull_strips[i, 1] = 0.0
    hull_station_loads(st, B.hull, U.hull_strips, U.force_b, U.moment_b, S.st_r, npts, v[4], cab, ncab,
                       v[0], v[1], v[2], v[3], v[5], v[6], S.st_J, U.hull_stations, U.hull_bays)
    for i in range(3):
        U.hull_relief[i] = v[0, i]
        U.hull_relief[3 + i] = v[1, i]
        U.hull_relief[6 + i] = v[5, i]
        U.hull_relief[9 + i] = v[6, i]


@njit(cache=True, error_model="numpy")
def drive_train_step(B, U, S, Mp, act):
    """[drive_train] enabled (:mod:`hla_mj.forces.drive_train`): the rates of its states from
    the rotors' and propellers' shaft torques of this evaluation into ``U.act_dot`` (which
    MuJoCo's activation dynamics return: :data:`act_dyn`), and the engine's torque reaction
    on the airframe in place of the aerodynamic one (``+ direction (Q_e - Q)`` about each
    rotor's z, ``- direction (Q_e - Q)`` about each propeller's x: the signs of the rotor's
    and the propeller's own torque reactions). Nothing turns with the rotors off."""
    if B.rotors_on == 0.0:
        for k in range(N_STATES):
            U.act_dot[k] = 0.0
        for k in range(8):
            U.shaft_speed[k] = B.drive_train.omega_rated[k // 4] + act[k]
            U.engine_torque[k] = 0.0
        for i in range(4):
            U.engine_power[i] = 0.0
        return
    for i in range(4):
        S.q_load[i] = U.rotor[i].torque
        S.q_load[4 + i] = U.propeller[i].torque
    drive_train_rates(B.drive_train, act, U.extra_controls, S.q_load, U.act_dot, U.engine_torque,
                      U.engine_power, U.shaft_speed, S.dt_work)
    for i in range(4):
        Mp[3 + i, 2] += (U.engine_torque[i] - S.q_load[i]) * B.rotor_direction[i]
        Mp[7 + i, 0] -= (U.engine_torque[4 + i] - S.q_load[4 + i]) * B.propeller_direction[i]


@njit(cache=True, error_model="numpy")
def hull_constraint_loads(B, U, qacc, qfrc_c, xmat, xpos, pts, frc, trq, n):
    """The constraints' part of the hull's station loads (after MuJoCo's constraint solve of the
    evaluation that computed them, :func:`hull_structure`): the constraint forces ``frc``,
    ``trq`` at ``pts`` (n, 3; world, :func:`hla_mj.simulation.constraint_loads.hull_constraint_points`),
    the inertia of the constraints' share of the acceleration (MuJoCo's constrained ``qacc``
    less the one the station model solved for) and the apparent mass's reaction to it
    (``M_rigid dqacc - Q_c``, ``Q_c`` the constraint force ``qfrc_constraint`` on the hull's
    dofs); the accelerations and reaction in ``hull_relief`` become the constrained ones."""
    st = B.hull_stations
    a = B.hull_dof
    h = B.hull_id
    X = xmat[h]
    o = xpos[h]
    da0, dal, qf, qm = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        f = 1.0 if i == 0 else -1.0
        da0[i] = f * (X[i] * qacc[a] + X[3 + i] * qacc[a + 1] + X[6 + i] * qacc[a + 2]) - U.hull_relief[i]
        dal[i] = f * qacc[a + 3 + i] - U.hull_relief[3 + i]
        qf[i] = f * (X[i] * qfrc_c[a] + X[3 + i] * qfrc_c[a + 1] + X[6 + i] * qfrc_c[a + 2])
        qm[i] = f * qfrc_c[a + 3 + i]
    m, c, Io = st.mass, st.cg, st.inertia_o
    amf = np.empty(3)
    amm = np.empty(3)
    amf[0] = m * (da0[0] + dal[1] * c[2] - dal[2] * c[1]) - qf[0]
    amf[1] = m * (da0[1] + dal[2] * c[0] - dal[0] * c[2]) - qf[1]
    amf[2] = m * (da0[2] + dal[0] * c[1] - dal[1] * c[0]) - qf[2]
    for i in range(3):
        amm[i] = (Io[i, 0] * dal[0] + Io[i, 1] * dal[1] + Io[i, 2] * dal[2]) - qm[i]
    amm[0] += m * (c[1] * da0[2] - c[2] * da0[1])
    amm[1] += m * (c[2] * da0[0] - c[0] * da0[2])
    amm[2] += m * (c[0] * da0[1] - c[1] * da0[0])
    P = np.empty((max(n, 1), 3))
    Fb = np.empty((max(n, 1), 3))
    Tb = np.empty((max(n, 1), 3))
    for j in range(n):
        for i in range(3):
            f = 1.0 if i == 0 else -1.0
            d0, d1, d2 = pts[j, 0] - o[0], pts[j, 1] - o[1], pts[j, 2] - o[2]
            P[j, i] = f * (X[i] * d0 + X[3 + i] * d1 + X[6 + i] * d2)
            Fb[j, i] = f * (X[i] * frc[j, 0] + X[3 + i] * frc[j, 1] + X[6 + i] * frc[j, 2])
            Tb[j, i] = f * (X[i] * trq[j, 0] + X[3 + i] * trq[j, 1] + X[6 + i] * trq[j, 2])
    work = np.empty(U.hull_stations.shape)
    constraint_station_loads(st, da0, dal, amf, amm, P, Fb, Tb, n, np.empty((3, 3)), work, U.hull_stations)
    for i in range(3):
        U.hull_relief[i] += da0[i]
        U.hull_relief[3 + i] += dal[i]
        U.hull_relief[6 + i] += amf[i]
        U.hull_relief[9 + i] += amm[i]


@njit(cache=True, error_model="numpy")
def rotor_wake_interference(B, U, S, Vf, F0, M0, rho):
    """[interference] rotor_wake (:mod:`hla_mj.forces.rotor_wake`): each rotor's wake,
    from its induced velocity of this evaluation, as the download on the hull's top and
    the LPUs' structure (added to the c.v.'s load ``F0``, ``M0``) and as the downward
    velocity of the air at the tail panels' a.c. and the propeller hubs (in ``Vf``).
    The rotor hubs (one height) never lie below another disc: no rotor-on-rotor term."""
    Rr = B.rotor.radius
    for k in range(12):
        U.wake_velocity[k] = 0.0
    for i in range(4):
        j = 3 + i
        vi = induced_velocity(B, U, S, i)
        hx, hy, hz = B.r_flu[j, 0], -B.r_flu[j, 1], -B.r_flu[j, 2]
        vx, vy, vz = Vf[j, 0], Vf[j, 1], Vf[j, 2]
        U.wake_download[i] = wake_download_loads(B.wake, rho, hx, hy, hz, vx, vy, vz, vi, Rr, F0, M0)
        for k in (1, 2, 7, 8, 9, 10):
            w = wake_velocity_at(B.r_flu[k, 0], -B.r_flu[k, 1], -B.r_flu[k, 2], hx, hy, hz, vx, vy,
                                 vz, vi, Rr)
            U.wake_velocity[k] += w
            Vf[k, 2] -= w                      # the air moves down at w: the point's v_rel up


@njit(cache=True, error_model="numpy")
def induced_velocity(B, U, S, i):
    """Rotor ``i``'s induced velocity at its disc in this evaluation, m/s: its inflow ratio
    times the tip speed at the rotor's speed (``S.speed_ratio``, this evaluation's)."""
    return U.rotor[i].induced_inflow_ratio * B.rotor.tip_speed * S.speed_ratio[i]


@njit(cache=True, error_model="numpy")
def container_wake(B, U, S, Vf, cx, cy, cz, ex, ey, dy, dz, ay, az):
    """[interference] container_wake (:mod:`hla_mj.forces.rotor_wake`): the rotors' wakes at
    the payload container. Returns the downward wake velocity (m/s, along the hull's z) at
    its c.g. ``c`` (m, hull paper axes from the c.v.); writes into ``ay``, ``az`` (6,) each
    cross-flow strip's excess over the c.g.'s, resolved on the container's y and z axes
    (``dy``, ``dz``: the hull's z there), the strips at ``c + x_st e`` (``e`` the container's
    x axis in hull axes). Each wake's section is taken at the c.g.'s depth (one centreline
    per rotor: the container's 20 ft pitched 3 deg spans 1 ft of the wake's depth; ``e``'s
    z part is not needed)."""
    Rr = B.rotor.radius
    w_cg = 0.0
    for k in range(6):
        az[k] = 0.0
    for i in range(4):
        j = 3 + i
        vi = induced_velocity(B, U, S, i)
        hz = -B.r_flu[j, 2]
        depth = cz - hz
        if vi <= 0.0 or depth <= 0.0:
            continue
        dx, dyy, s = wake_centre(depth, Vf[j, 0], Vf[j, 1], Vf[j, 2], vi, Rr)
        ox, oy = B.r_flu[j, 0] + dx, -B.r_flu[j, 1] + dyy
        w_cg += wake_velocity_about(cx, cy, ox, oy, s, vi, Rr)
        for k in range(6):
            xk = B.payload.x_st[k]
            az[k] += wake_velocity_about(cx + ex * xk, cy + ey * xk, ox, oy, s, vi, Rr)
    for k in range(6):
        e = az[k] - w_cg
        ay[k] = e * dy
        az[k] = e * dz
    return w_cg


@njit(cache=True, error_model="numpy")
def add_apparent_mass(Mm, index, last, R, M_A, A):
    """Add ``J^T M_A J`` (:func:`~hla_mj.forces.added_mass.generalized_apparent_mass`, the
    free joint's rotation ``R``) at ``d.M``'s entries ``index`` (a block's lower triangle),
    unless they still hold ``last``, the entries as the last patch left them, bit for bit
    (the position stage was skipped since). True if it added."""
    for k in range(N_PATCHED):
        if Mm[index[k]] != last[k]:
            generalized_apparent_mass(R, M_A, A)
            for j in range(N_PATCHED):
                Mm[index[j]] += A[j]
            return True
    return False


@njit(cache=True, error_model="numpy")
def points_ned(B, R, hx, hy, hz, pts):
    """Every component point's position in NED (m) into ``pts``: the hull origin (MuJoCo
    ``xpos``) plus ``R r_flu``, flipped to north-east-down."""
    for i in range(B.n_points):
        rx, ry, rz = B.r_flu[i, 0], B.r_flu[i, 1], B.r_flu[i, 2]
        pts[i, 0] = hx + (R[0, 0] * rx + R[0, 1] * ry + R[0, 2] * rz)
        pts[i, 1] = -(hy + (R[1, 0] * rx + R[1, 1] * ry + R[1, 2] * rz))
        pts[i, 2] = -(hz + (R[2, 0] * rx + R[2, 1] * ry + R[2, 2] * rz))


@njit(cache=True, error_model="numpy")
def record_ud_M_patched(B, U, Mm):
    """Keep the patched entries of ``d.M`` (after the caller's re-factorization)."""
    if B.hull_free != 0:
        for k in range(N_PATCHED):
            U.M_patched[k] = Mm[B.M_index[k]]
    if B.payload_added_mass_on != 0 and B.payload_free != 0:
        for k in range(N_PATCHED):
            U.payload_M_patched[k] = Mm[B.payload_M_index[k]]


@cfunc(types.void(types.voidptr, types.voidptr), cache=True, nopython=True, error_model="numpy")
def kernel(m, d):
    """MuJoCo control callback: every hla_mj force of one evaluation into qfrc_passive."""
    blk = lookup(address_of(m))
    if blk == 0:
        return
    B = carray(as_record_p(blk, VEHICLE_T), 1)[0]
    dp = address_of(d)
    off = B.data_offset
    nv, nbody, nten = B.nv, B.nbody, B.ntendon
    U = carray(as_record_p(pointer_at(dp, off.userdata), OUTPUT_T), 1)[0]
    qvel = carray(as_f64p(pointer_at(dp, off.qvel)), nv)
    xmat = carray(as_f64p(pointer_at(dp, off.xmat)), (nbody, 9))
    xpos = carray(as_f64p(pointer_at(dp, off.xpos)), (nbody, 3))
    ctrl = carray(as_f64p(pointer_at(dp, off.ctrl)), N_CTRL)
    qfp = carray(as_f64p(pointer_at(dp, off.qfrc_passive)), nv)
    t = carray(as_f64p(dp + off.time), 1)[0]
    Mm = carray(as_f64p(pointer_at(dp, off.M)), B.nM)
    bias = carray(as_f64p(pointer_at(dp, off.qfrc_bias)), nv)
    if nten > 0:
        tl = carray(as_f64p(pointer_at(dp, off.ten_length)), nten)
        tv = carray(as_f64p(pointer_at(dp, off.ten_velocity)), nten)
        tJ = carray(as_f64p(pointer_at(dp, off.ten_J)), (nten, nv))
    else:
        tl = carray(as_f64p(pointer_at(dp, off.qvel)), 0)
        tv = tl
        tJ = carray(as_f64p(pointer_at(dp, off.qvel)), (0, nv))
    if B.n_act > 0:
        act = carray(as_f64p(pointer_at(dp, off.act)), B.n_act)
    else:
        act = carray(as_f64p(pointer_at(dp, off.qvel)), 0)
    mj_markStack(d)
    S = carray(as_record_p(address_of(mj_stackAllocNum(d, _SCRATCH_DOUBLES)), SCRATCH_T), 1)[0]
    if evaluate(B, U, S, qvel, xmat, xpos, ctrl, t, qfp, tl, tv, tJ, Mm, bias, act):
        mj_factorM(m, d)
        if B.M_project != 0:
            mj_projectConstraint(m, d)
        record_ud_M_patched(B, U, Mm)
    mj_freeStack(d)


@cfunc(types.float64(types.voidptr, types.voidptr, types.int32), cache=True, nopython=True,
       error_model="numpy")
def act_dyn(m, d, i):
    """MuJoCo's ``mjcb_act_dyn`` (user activation dynamics) in native code: actuator ``i``'s
    ``act_dot``, the rate :func:`evaluate` computed for it in this forward pass (the control
    callback runs before ``mj_fwdActuation``: MuJoCo's pipeline, computation/index.rst).
    hla_mj's only user-dynamics actuators are the drive train's and the flapping states,
    actuators ``N_CTRL + k``; their rates are in ``mjData.userdata`` (``OUTPUT.act_dot``), found by the
    userdata pointer's offset in ``mjData`` (:func:`kernel_native.userdata_offset`)."""
    ud = carray(as_f64p(pointer_at(address_of(d), userdata_offset())), U_ACT_DOT + MAX_ACT)
    return ud[U_ACT_DOT + i - N_CTRL]


_notice.done()
