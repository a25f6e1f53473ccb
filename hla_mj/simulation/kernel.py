"""The force model of one evaluation, compiled: MuJoCo's control callback in native code
(the callback itself; its layouts, MuJoCo symbols, force models and Python side live in
:mod:`~hla_mj.simulation.kernel_layout`, :mod:`~hla_mj.simulation.kernel_native`,
:mod:`~hla_mj.simulation.kernel_physics` and :mod:`~hla_mj.simulation.kernel_packing`).

:class:`hla_mj.simulation.airship.Airship` evaluates its forces in ``mjcb_control``. The
reference path is Python (:meth:`Airship._callback` calling the numpy force
models of :mod:`hla_mj.forces`); this module is the same computation as one
numba ``@cfunc`` with MuJoCo's callback signature ``void(const mjModel*,
mjData*)``, installed with ``mujoco.set_mjcb_control(kernel.ctypes)`` so that
MuJoCo calls it directly: no Python, and no GIL, runs inside ``mj_step``
(MuJoCo's python docs, "Callbacks").

Each evaluation, exactly as the reference:

1. the velocity of every component point relative to the air (the wind
   field at each point at the evaluation's own time: steady wind, one-minus-
   cosine gusts and Dryden turbulence, uniform, penetrating or four-point, and
   the wind shift (the steady wind turning); plus the gust ``ctrl`` channels
   22..27);
2. hull, tail, rotor (flapping, inflow gradient), propeller, payload and
   parasite aerodynamics, the mixer with its limits;
3. buoyancy, cable tensions through the tendon Jacobian, the Kirchhoff
   velocity terms;
4. the hull's apparent mass added into MuJoCo's own mass matrix ``mjData.M`` and
   re-factorized (``mj_factorM``, called from the kernel by symbol in MuJoCo's
   shared library; :mod:`~hla_mj.simulation.apparent_mass`), so that MuJoCo's smooth
   acceleration and its constraint solver (the mast's coupling, the ground's
   contacts) work with ``M + A``.

Where the kernel finds things
-----------------------------
* **Parameters** live in one float64 array per vehicle (the *block*, laid out
  by the ``B_*`` slots below and filled by :func:`pack_block`), owned by the
  :class:`~hla_mj.simulation.airship.Airship`. Integers (offsets, indices, flags) are stored
  as exactly representable doubles.
* **Routing**: MuJoCo's callback is one global pointer. The kernel finds the
  block of the ``mjModel`` it is called with in a small native table (the
  model pointer and block address of every live kernel-mode vehicle), which
  the compiled code reaches through a linker symbol registered with
  llvmlite; a model not in the table is left alone. Many vehicles in one
  process, and many ``MjData`` of one model (``mujoco.rollout`` with
  ``nthread > 1``), work without the GIL.
* **mjData fields** are read through pointer-field offsets of the ``mjData``
  struct, found once per vehicle by :func:`data_offsets` by matching the
  bindings' array addresses against the struct's memory (each must match
  exactly one slot), stored in the block.
* **Outputs** (the loads the recorder reads: per-point velocities, forces
  and moments, clipped controls, rotor and propeller loads, cable tensions,
  payload loads) are written each evaluation to ``mjData.userdata`` (laid
  out by the ``U_*`` slots), so every ``MjData`` has its own, and
  :class:`~hla_mj.simulation.airship.Airship` exposes them as views.
* **Scratch** comes from MuJoCo's own stack
  in the ``mjData`` (``mj_markStack``/``mj_stackAllocNum``/``mj_freeStack``).

Compilation is cached on disk by numba (``cache=True``, in ``__pycache__``
beside this file, or numba's user cache directory if that is not writable):
the first use on a machine compiles (about 20 s on one core), later imports
load the cache (about 0.5 s with numba's own import). Numba keys the callback's cache on
this file alone (its time stamp and size), not on the inlined models of
:mod:`~hla_mj.simulation.kernel_physics`: a change there must come with a change here.
"""
from __future__ import annotations

import math

from numba import carray, cfunc, types

from hla_mj.simulation.kernel_layout import (
    _POINT_GROUP,
    B_AM,
    B_BUOY,
    B_CAB_C,
    B_CAB_K,
    B_CAB_L0,
    B_CABLE_ID,
    B_DRAG_AREA,
    B_EN_AERO,
    B_EN_AM,
    B_EN_BUOY,
    B_EN_ROTORS,
    B_HULL_DOF,
    B_HULL_FREE,
    B_HULL_ID,
    B_M_IDX,
    B_M_PROJECT,
    B_MIX,
    B_MIX_HI,
    B_MIX_LO,
    B_NBODY,
    B_NCABLE,
    B_NM,
    B_NPTS,
    B_NTENDON,
    B_NV,
    B_OFF_CTRL,
    B_OFF_M,
    B_OFF_QFRC_PASSIVE,
    B_OFF_QVEL,
    B_OFF_TEN_J,
    B_OFF_TEN_LENGTH,
    B_OFF_TEN_VELOCITY,
    B_OFF_TIME,
    B_OFF_USERDATA,
    B_OFF_XMAT,
    B_OFF_XPOS,
    B_PAY_AERO,
    B_PAY_BUOY,
    B_PAY_DOF,
    B_PAY_FREE,
    B_PAY_ID,
    B_PDIR,
    B_R_FIXED,
    B_R_FLU,
    B_R_VEL_FLU,
    B_RDIR,
    B_RHO,
    B_RIGID_PAY,
    B_RP_REL,
    B_SLING,
    B_WIND_ON,
    BLOCK_SIZE,
    U_BUOY,
    U_CABLE_T,
    U_CALLS,
    U_CLIPPED,
    U_CONTROLS,
    U_FORCE,
    U_M_PATCHED,
    U_MOMENT,
    U_PAY_F,
    U_PAY_M,
    U_PROP_F,
    U_PROP_M,
    U_ROT_F,
    U_ROT_M,
    U_VREL,
    USERDATA_SIZE,
)
from hla_mj.simulation.kernel_native import (
    _addr,
    _as_f64p,
    _mj_factorM,
    _mj_freeStack,
    _mj_markStack,
    _mj_projectConstraint,
    _mj_stackAllocNum,
)
from hla_mj.simulation.kernel_physics import (
    _S_A,
    _S_F,
    _S_F3,
    _S_M,
    _S_M3,
    _S_PW,
    _S_QF,
    _S_R,
    _S_RN,
    _S_SIZE,
    _S_TMP,
    _S_V,
    _S_WIND,
    _add_unit_loads,
    _lookup,
    _ptr_at,
    hull,
    kirchhoff,
    payload,
    propeller,
    rotor,
    tail_panel,
    wind_at,
)

__all__ = ["kernel"]

# The compile below is numba's, once per copy of the package (cached after): say so when it runs.
from hla_mj.simulation.kernel_cache import compile_notice  # noqa: E402

_notice = compile_notice(__file__)


@cfunc(types.void(types.voidptr, types.voidptr), cache=True, nopython=True, error_model="numpy")
def kernel(m, d):
    """MuJoCo control callback: every hla_mj force of one evaluation into qfrc_passive."""
    blk = _lookup(_addr(m))
    if blk == 0:
        return
    B = carray(_as_f64p(blk), BLOCK_SIZE)
    dp = _addr(d)
    nv = int(B[B_NV])
    U = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_USERDATA]))), USERDATA_SIZE)
    qvel = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_QVEL]))), nv)
    nbody = int(B[B_NBODY])
    xmat = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_XMAT]))), 9 * nbody)
    xpos = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_XPOS]))), 3 * nbody)
    ctrl = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_CTRL]))), 28)
    qfp = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_QFRC_PASSIVE]))), nv)
    t = carray(_as_f64p(dp + int(B[B_OFF_TIME])), 1)[0]
    rho = B[B_RHO]
    U[U_CALLS] += 1.0

    _mj_markStack(d)
    S = carray(_mj_stackAllocNum(d, _S_SIZE), _S_SIZE)
    for i in range(_S_SIZE):
        S[i] = 0.0
    qf = S[_S_QF:_S_QF + nv]
    Vf = S[_S_V:_S_V + 36]
    Fp = S[_S_F:_S_F + 36]
    Mp = S[_S_M:_S_M + 36]
    pw = S[_S_PW:_S_PW + 36]
    wind = S[_S_WIND:_S_WIND + 36]
    tmp = S[_S_TMP:_S_TMP + 15]
    f3 = S[_S_F3:_S_F3 + 3]
    m3 = S[_S_M3:_S_M3 + 3]
    Rn = S[_S_RN:_S_RN + 9]
    R = S[_S_R:_S_R + 9]
    A = S[_S_A:_S_A + 9]

    hid = int(B[B_HULL_ID])
    free = B[B_HULL_FREE] != 0.0
    a = int(B[B_HULL_DOF])
    if free:
        for k in range(9):
            R[k] = xmat[9 * hid + k]
        vo0, vo1, vo2 = qvel[a], qvel[a + 1], qvel[a + 2]
        w0, w1, w2 = qvel[a + 3], qvel[a + 4], qvel[a + 5]
    else:
        for k in range(9):
            R[k] = B[B_R_FIXED + k]
        vo0 = vo1 = vo2 = w0 = w1 = w2 = 0.0
    npts = int(B[B_NPTS])
    # ---- 1. velocity of every point relative to the air (hull FLU axes, then paper axes)
    bv0 = vo0 * R[0] + vo1 * R[3] + vo2 * R[6]          # R^T v_o
    bv1 = vo0 * R[1] + vo1 * R[4] + vo2 * R[7]
    bv2 = vo0 * R[2] + vo1 * R[5] + vo2 * R[8]
    wind_on = B[B_WIND_ON] != 0.0
    hx, hy, hz = xpos[3 * hid], xpos[3 * hid + 1], xpos[3 * hid + 2]
    if wind_on:
        # the hull pose of hla_mj.atmosphere.gusts._hull_pose: c = xpos * FLIP, (R * FLIP).T * FLIP
        for i in range(3):
            fi = 1.0 if i == 0 else -1.0
            for j in range(3):
                fj = 1.0 if j == 0 else -1.0
                Rn[3 * i + j] = R[3 * j + i] * fj * fi
        for i in range(npts):
            rx, ry, rz = B[B_R_FLU + 3 * i], B[B_R_FLU + 3 * i + 1], B[B_R_FLU + 3 * i + 2]
            pw[3 * i] = hx + (R[0] * rx + R[1] * ry + R[2] * rz)
            pw[3 * i + 1] = -(hy + (R[3] * rx + R[4] * ry + R[5] * rz))
            pw[3 * i + 2] = -(hz + (R[6] * rx + R[7] * ry + R[8] * rz))
        wind_at(B, U, t, pw, _POINT_GROUP, 0, npts, hx, -hy, -hz, Rn, wind, tmp)
    for i in range(npts):
        rx = B[B_R_VEL_FLU + 3 * i]
        ry = B[B_R_VEL_FLU + 3 * i + 1]
        rz = B[B_R_VEL_FLU + 3 * i + 2]
        V0 = bv0 + (w1 * rz - w2 * ry)
        V1 = bv1 + (w2 * rx - w0 * rz)
        V2 = bv2 + (w0 * ry - w1 * rx)
        if wind_on:
            e0, e1, e2 = wind[3 * i], -wind[3 * i + 1], -wind[3 * i + 2]
            V0 -= e0 * R[0] + e1 * R[3] + e2 * R[6]
            V1 -= e0 * R[1] + e1 * R[4] + e2 * R[7]
            V2 -= e0 * R[2] + e1 * R[5] + e2 * R[8]
        Vf[3 * i] = V0
        Vf[3 * i + 1] = -V1
        Vf[3 * i + 2] = -V2
    # the gust ctrl channels: 22..24 at the hull, rotors and propellers, 25..27 at the tail
    for i in range(11):
        c0 = 25 if (i == 1 or i == 2) else 22
        Vf[3 * i] -= ctrl[c0]
        Vf[3 * i + 1] -= ctrl[c0 + 1]
        Vf[3 * i + 2] -= ctrl[c0 + 2]
    p, q, r = w0, -w1, -w2                      # paper body rates
    for i in range(3 * npts):
        U[U_VREL + i] = Vf[i]

    # ---- 2. force models, paper axes
    aero = B[B_EN_AERO] != 0.0
    pay_aero = B[B_PAY_AERO] != 0.0
    if aero:
        hull(B, Vf[0], Vf[1], Vf[2], p, q, r, rho, f3, m3)
        for k in range(3):
            Fp[k] = f3[k]
            Mp[k] = m3[k]
        for i in range(2):
            j = 3 * (1 + i)
            tail_panel(B, i, Vf[j], Vf[j + 1], Vf[j + 2], rho, f3, m3)
            for k in range(3):
                Fp[j + k] = f3[k]
                Mp[j + k] = m3[k]
        da = B[B_DRAG_AREA]
        for i in range(7, 11):
            j = 3 * i
            sp = math.sqrt(Vf[j] * Vf[j] + Vf[j + 1] * Vf[j + 1] + Vf[j + 2] * Vf[j + 2])
            c = -0.5 * rho * da * sp
            for k in range(3):
                Fp[j + k] += c * Vf[j + k]
        if B[B_RIGID_PAY] != 0.0 and pay_aero:
            Q = B_RP_REL        # payload -> hull (FRD), row-major; v @ Rp_rel, omega @ Rp_rel
            j = 33
            pu = Vf[j] * B[Q] + Vf[j + 1] * B[Q + 3] + Vf[j + 2] * B[Q + 6]
            pv = Vf[j] * B[Q + 1] + Vf[j + 1] * B[Q + 4] + Vf[j + 2] * B[Q + 7]
            pz = Vf[j] * B[Q + 2] + Vf[j + 1] * B[Q + 5] + Vf[j + 2] * B[Q + 8]
            pp = p * B[Q] + q * B[Q + 3] + r * B[Q + 6]
            pq = p * B[Q + 1] + q * B[Q + 4] + r * B[Q + 7]
            pr = p * B[Q + 2] + q * B[Q + 5] + r * B[Q + 8]
            payload(B, pu, pv, pz, pp, pq, pr, rho, f3, m3)
            for k in range(3):
                Fp[j + k] += B[Q + 3 * k] * f3[0] + B[Q + 3 * k + 1] * f3[1] + B[Q + 3 * k + 2] * f3[2]
                Mp[j + k] += B[Q + 3 * k] * m3[0] + B[Q + 3 * k + 1] * m3[1] + B[Q + 3 * k + 2] * m3[2]
    # mixer: controls = clip(M cmd + direct, lower, upper)
    for i in range(16):
        raw = 0.0
        for j in range(6):
            raw += ctrl[j] * B[B_MIX + 6 * i + j]
        raw = raw + ctrl[6 + i]
        lo = B[B_MIX_LO + i]
        hi = B[B_MIX_HI + i]
        U[U_CONTROLS + i] = min(max(raw, lo), hi)
        U[U_CLIPPED + i] = (1.0 if raw > hi else 0.0) - (1.0 if raw < lo else 0.0)
    if B[B_EN_ROTORS] != 0.0:
        for i in range(4):
            j = 3 * (3 + i)
            rotor(B, U, i, Vf[j], Vf[j + 1], Vf[j + 2], p, q,
                  U[U_CONTROLS + 4 * i], U[U_CONTROLS + 4 * i + 1], U[U_CONTROLS + 4 * i + 2],
                  B[B_RDIR + i], rho, f3, m3)
            _add_unit_loads(Fp, Mp, U, j, U_ROT_F + 3 * i, U_ROT_M + 3 * i, f3, m3)
        for i in range(4):
            j = 3 * (7 + i)
            propeller(B, U, i, Vf[j], Vf[j + 1], Vf[j + 2], U[U_CONTROLS + 4 * i + 3],
                      B[B_PDIR + i], rho, f3, m3)
            _add_unit_loads(Fp, Mp, U, j, U_PROP_F + 3 * i, U_PROP_M + 3 * i, f3, m3)
    am_on = B[B_EN_AM] != 0.0
    am0, am1, am2 = B[B_AM], B[B_AM + 1], B[B_AM + 2]
    am3, am4, am5 = B[B_AM + 3], B[B_AM + 4], B[B_AM + 5]
    if am_on and free:
        u0, v0, ww0 = Vf[0], Vf[1], Vf[2]
        kirchhoff(am0, am1, am2, am3, am4, am5, u0, v0, ww0, p, q, r, f3, m3)
        # and the frame term M11 (omega x v_r): MuJoCo's qacc is inertial
        Fp[0] += f3[0] + am0 * (q * ww0 - r * v0)
        Fp[1] += f3[1] + am1 * (r * u0 - p * ww0)
        Fp[2] += f3[2] + am2 * (p * v0 - q * u0)
        for k in range(3):
            Mp[k] += m3[k]
    for i in range(3 * npts):
        U[U_FORCE + i] = Fp[i]
        U[U_MOMENT + i] = Mp[i]

    # ---- 3. sum about the hull origin (the c.v.), MuJoCo axes
    Ft0 = Ft1 = Ft2 = Mt0 = Mt1 = Mt2 = 0.0
    for i in range(npts):
        fx, fy, fz = Fp[3 * i], -Fp[3 * i + 1], -Fp[3 * i + 2]
        rx, ry, rz = B[B_R_FLU + 3 * i], B[B_R_FLU + 3 * i + 1], B[B_R_FLU + 3 * i + 2]
        Ft0 += fx
        Ft1 += fy
        Ft2 += fz
        Mt0 += (ry * fz - rz * fy) + Mp[3 * i]
        Mt1 += (rz * fx - rx * fz) - Mp[3 * i + 1]
        Mt2 += (rx * fy - ry * fx) - Mp[3 * i + 2]
    buoy_on = B[B_EN_BUOY] != 0.0
    if free:
        qf[a] = R[0] * Ft0 + R[1] * Ft1 + R[2] * Ft2
        qf[a + 1] = R[3] * Ft0 + R[4] * Ft1 + R[5] * Ft2
        qf[a + 2] = R[6] * Ft0 + R[7] * Ft1 + R[8] * Ft2
        qf[a + 3] = Mt0
        qf[a + 4] = Mt1
        qf[a + 5] = Mt2
        if buoy_on:
            qf[a + 2] += B[B_BUOY]
    U[U_BUOY] = B[B_BUOY] if buoy_on else 0.0

    # ---- the payload on its sling
    if B[B_PAY_FREE] != 0.0:
        pid = int(B[B_PAY_ID])
        b = int(B[B_PAY_DOF])
        o = 9 * pid
        if aero and pay_aero:
            vx, vy, vz = qvel[b], qvel[b + 1], qvel[b + 2]
            pu = vx * xmat[o] + vy * xmat[o + 3] + vz * xmat[o + 6]
            pv = vx * xmat[o + 1] + vy * xmat[o + 4] + vz * xmat[o + 7]
            pz = vx * xmat[o + 2] + vy * xmat[o + 5] + vz * xmat[o + 8]
            if wind_on:
                pw[0] = xpos[3 * pid]
                pw[1] = -xpos[3 * pid + 1]
                pw[2] = -xpos[3 * pid + 2]
                wind_at(B, U, t, pw, _POINT_GROUP, 11, 1, hx, -hy, -hz, Rn, wind, tmp)
                e0, e1, e2 = wind[0], -wind[1], -wind[2]
                pu -= e0 * xmat[o] + e1 * xmat[o + 3] + e2 * xmat[o + 6]
                pv -= e0 * xmat[o + 1] + e1 * xmat[o + 4] + e2 * xmat[o + 7]
                pz -= e0 * xmat[o + 2] + e1 * xmat[o + 5] + e2 * xmat[o + 8]
            payload(B, pu, -pv, -pz, qvel[b + 3], -qvel[b + 4], -qvel[b + 5], rho, f3, m3)
            for k in range(3):
                U[U_PAY_F + k] = f3[k]
                U[U_PAY_M + k] = m3[k]
            g0, g1, g2 = f3[0], -f3[1], -f3[2]
            for k in range(3):
                qf[b + k] += xmat[o + 3 * k] * g0 + xmat[o + 3 * k + 1] * g1 + xmat[o + 3 * k + 2] * g2
            qf[b + 3] += m3[0]
            qf[b + 4] -= m3[1]
            qf[b + 5] -= m3[2]
        if buoy_on:
            qf[b + 2] += B[B_PAY_BUOY]
        nten = int(B[B_NTENDON])
        tl = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_TEN_LENGTH]))), nten)
        tv = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_TEN_VELOCITY]))), nten)
        tJ = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_TEN_J]))), nten * nv)
        attached = B[B_SLING] != 0.0
        for c in range(int(B[B_NCABLE])):
            tid = int(B[B_CABLE_ID + c])
            stretch = tl[tid] - B[B_CAB_L0 + c]
            T = B[B_CAB_K + c] * stretch + B[B_CAB_C + c] * tv[tid]
            T = max(T, 0.0) if stretch > 0.0 else 0.0
            if not attached:
                T = 0.0                       # released: every cable carries exactly nothing
            U[U_CABLE_T + c] = T
            for j in range(nv):
                qf[j] -= T * tJ[tid * nv + j]

    for i in range(nv):
        qfp[i] = qf[i]

    # ---- 4. the apparent mass into MuJoCo's own mass matrix, re-factorized, once per
    #      position stage (hla_mj.simulation.apparent_mass): d.M still holding the
    #      entries of the last patch means the position stage was skipped since
    if am_on and free:
        Mm = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_M]))), int(B[B_NM]))
        same = True
        for k in range(9):
            if Mm[int(B[B_M_IDX + k])] != U[U_M_PATCHED + k]:
                same = False
                break
        if not same:
            # R diag(m11, m22, m33) R^T (lower triangle, apparent_mass.PATCHED order), then
            # diag(i44, i55, i66)
            k = 0
            for i in range(3):
                for j in range(i + 1):
                    A[k] = (R[3 * i] * am0 * R[3 * j] + R[3 * i + 1] * am1 * R[3 * j + 1]
                            + R[3 * i + 2] * am2 * R[3 * j + 2])
                    k += 1
            A[6], A[7], A[8] = am3, am4, am5
            for k in range(9):
                Mm[int(B[B_M_IDX + k])] += A[k]
            _mj_factorM(m, d)
            if B[B_M_PROJECT] != 0.0:
                _mj_projectConstraint(m, d)
            for k in range(9):
                U[U_M_PATCHED + k] = Mm[int(B[B_M_IDX + k])]
    _mj_freeStack(d)


_notice.done()
