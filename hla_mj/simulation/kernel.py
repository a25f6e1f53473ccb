"""The force model of one evaluation, compiled: MuJoCo's control callback in native code.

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
   cosine gusts and Dryden turbulence, uniform, penetrating or four-point;
   plus the gust ``ctrl`` channels 22..27);
2. hull, tail, rotor (flapping, inflow gradient), propeller, payload and
   parasite aerodynamics, the mixer with its limits;
3. buoyancy, cable tensions through the tendon Jacobian, the Kirchhoff
   velocity terms;
4. the added-mass solve ``(M + A) qacc = f`` with MuJoCo's own mass matrix
   (``mj_fullM``) and Cholesky (``mju_cholFactor``, ``mju_cholSolve``),
   called from the kernel by symbol in MuJoCo's shared library.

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
* **Scratch** (the mass matrix and the solve) comes from MuJoCo's own stack
  in the ``mjData`` (``mj_markStack``/``mj_stackAllocNum``/``mj_freeStack``).

Compilation is cached on disk by numba (``cache=True``, in ``__pycache__``
beside this file, or numba's user cache directory if that is not writable):
the first use on a machine compiles (about 20 s on one core), later imports
load the cache (about 0.5 s with numba's own import).
"""
from __future__ import annotations

import ctypes
import functools
import glob
import math
import os
import re

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

__all__ = ["kernel", "pack_block", "data_offsets", "register", "unregister", "BLOCK_SIZE",
           "USERDATA_SIZE", "MAX_DIST", "representable", "NativeForces"]


# ---------------------------------------------------------------------------- MuJoCo symbols
def _mujoco_library() -> str:
    here = os.path.dirname(mujoco.__file__)
    for pat in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        hits = sorted(glob.glob(os.path.join(here, pat)))
        if hits:
            return hits[0]
    raise ImportError(f"MuJoCo's shared library not found in {here}")


llvm.load_library_permanently(_mujoco_library())

_f64p = types.CPointer(types.float64)
_mj_fullM = types.ExternalFunction("mj_fullM", types.void(types.voidptr, types.voidptr, _f64p))
_mju_cholFactor = types.ExternalFunction("mju_cholFactor",
                                         types.int32(_f64p, types.int32, types.float64))
_mju_cholSolve = types.ExternalFunction("mju_cholSolve",
                                        types.void(_f64p, _f64p, _f64p, types.int32))
_mj_markStack = types.ExternalFunction("mj_markStack", types.void(types.voidptr))
_mj_freeStack = types.ExternalFunction("mj_freeStack", types.void(types.voidptr))
_mj_stackAllocNum = types.ExternalFunction("mj_stackAllocNum", _f64p(types.voidptr, types.uint64))
_mj_applyFT = types.ExternalFunction("mj_applyFT", types.void(types.voidptr, types.voidptr, _f64p,
                                                              _f64p, _f64p, types.int32, _f64p))

# ---------------------------------------------------------------------------- the routing table
#: Vehicles the table holds at most.
MAX_VEHICLES = 512
_TABLE_SYMBOL = "hla_mj_kernel_routing_table"
#: [0] number of entries n; then n pairs (mjModel address, block address).
_TABLE = np.zeros(1 + 2 * MAX_VEHICLES, dtype=np.int64)
llvm.add_symbol(_TABLE_SYMBOL, _TABLE.ctypes.data)


@intrinsic
def _table_address(typingctx):
    def codegen(context, builder, signature, args):
        mod = builder.module
        gv = mod.globals.get(_TABLE_SYMBOL)
        if gv is None:
            gv = ir.GlobalVariable(mod, ir.IntType(64), _TABLE_SYMBOL)
            gv.linkage = "external"
        return builder.ptrtoint(gv, ir.IntType(64))
    return types.int64(), codegen


@intrinsic
def _addr(typingctx, p):
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], ir.IntType(64))
    return types.int64(p), codegen


@intrinsic
def _as_f64p(typingctx, a):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.DoubleType().as_pointer())
    return _f64p(a), codegen


@intrinsic
def _as_i64p(typingctx, a):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(64).as_pointer())
    return types.CPointer(types.int64)(a), codegen


def register(model_address: int, block: np.ndarray) -> None:
    """Route ``mjModel`` at ``model_address`` to ``block`` (kept alive by the caller)."""
    unregister(model_address)
    n = int(_TABLE[0])
    if n >= MAX_VEHICLES:
        raise RuntimeError(f"more than {MAX_VEHICLES} kernel-mode vehicles alive in one process")
    _TABLE[1 + 2 * n] = model_address
    _TABLE[2 + 2 * n] = block.ctypes.data
    _TABLE[0] = n + 1


def unregister(model_address: int) -> None:
    """Remove a model from the routing table (no-op if absent)."""
    n = int(_TABLE[0])
    for i in range(n):
        if _TABLE[1 + 2 * i] == model_address:
            last = n - 1
            _TABLE[1 + 2 * i] = _TABLE[1 + 2 * last]
            _TABLE[2 + 2 * i] = _TABLE[2 + 2 * last]
            _TABLE[1 + 2 * last] = 0
            _TABLE[2 + 2 * last] = 0
            _TABLE[0] = last
            return


# ---------------------------------------------------------------------------- layouts
class _Slots:
    def __init__(self):
        self.n = 0

    def __call__(self, size: int = 1) -> int:
        at = self.n
        self.n += size
        return at


_b = _Slots()
# mjData pointer-field offsets (bytes) and the double field `time`
B_OFF_QVEL, B_OFF_XMAT, B_OFF_XPOS, B_OFF_CTRL, B_OFF_TIME = _b(), _b(), _b(), _b(), _b()
B_OFF_QFRC_PASSIVE, B_OFF_QFRC_BIAS, B_OFF_QFRC_APPLIED = _b(), _b(), _b()
B_OFF_XFRC_APPLIED, B_OFF_TEN_LENGTH, B_OFF_TEN_VELOCITY, B_OFF_TEN_J = _b(), _b(), _b(), _b()
B_OFF_USERDATA, B_OFF_XIPOS = _b(), _b()
B_NV, B_NBODY, B_NTENDON, B_NUSERDATA = _b(), _b(), _b(), _b()
B_HULL_ID, B_HULL_FREE, B_HULL_DOF = _b(), _b(), _b()
B_PAY_ID, B_PAY_FREE, B_PAY_DOF, B_RIGID_PAY, B_NPTS = _b(), _b(), _b(), _b(), _b()
B_NCABLE, B_CABLE_ID = _b(), _b(4)
B_EN_AERO, B_EN_ROTORS, B_EN_BUOY, B_EN_AM, B_PAY_AERO = _b(), _b(), _b(), _b(), _b()
#: 1 while the sling is attached (Airship.release_sling: every cable tension exactly 0)
B_SLING = _b()
#: 1 if only the hull's own 6 dofs share its kinematic tree (its mass-matrix block stands alone)
B_AM_BLOCK = _b()
B_RHO, B_BUOY, B_PAY_BUOY, B_DRAG_AREA = _b(), _b(), _b(), _b()
B_R_FLU, B_R_VEL_FLU, B_R_FIXED, B_AM = _b(36), _b(36), _b(9), _b(6)
B_RDIR, B_PDIR, B_RP_REL = _b(4), _b(4), _b(9)
B_CAB_L0, B_CAB_K, B_CAB_C = _b(4), _b(4), _b(4)
# hull
B_H_N, B_H_X, B_H_B = _b(), _b(64), _b(64)
B_H_CD0, B_H_VOL, B_H_ETACDC, B_H_MUNK, B_H_AREA_S, B_H_X_S = _b(), _b(), _b(), _b(), _b(), _b()
B_H_JD0, B_H_JD1, B_H_FCF, B_H_A1, B_H_A2 = _b(), _b(), _b(), _b(), _b()
# tail
B_T_NORMAL, B_T_AREA, B_T_CD0, B_T_CN90, B_T_A, B_T_KI = _b(6), _b(), _b(), _b(), _b(), _b()
B_T_CHORD, B_T_A1P, B_T_A2P = _b(), _b(), _b()
# rotor
B_R_INV_VT, B_R_INV_OM, B_R_PHASE_RE, B_R_PHASE_IM, B_R_TW = _b(), _b(), _b(), _b(), _b()
B_R_KA, B_R_KB, B_R_KBH, B_R_KAPPA, B_R_VT, B_R_IGRAD = _b(), _b(), _b(), _b(), _b(), _b()
B_R_KD, B_R_KH, B_R_CT, B_R_P0, B_R_LOCK, B_R_NU2, B_R_NU2M1 = (_b(), _b(), _b(), _b(), _b(),
                                                                _b(), _b())
B_R_SA4, B_R_P0K = _b(), _b()
# propeller
B_P_INV_VT, B_P_INV_OM, B_P_TW, B_P_KA, B_P_KB, B_P_KBH = _b(), _b(), _b(), _b(), _b(), _b()
B_P_KAPPA, B_P_VT, B_P_SA4, B_P_CD0A, B_P_CT, B_P_P0, B_P_N = (_b(), _b(), _b(), _b(), _b(),
                                                              _b(), _b())
# payload aerodynamics
B_Y_W, B_Y_H, B_Y_CDA, B_Y_X, B_Y_K, B_Y_KX = _b(), _b(), _b(), _b(6), _b(12), _b(12)
B_Y_TK, B_Y_S0, B_Y_DIAG = _b(), _b(), _b(6)
# mixer
B_MIX, B_MIX_LO, B_MIX_HI = _b(96), _b(16), _b(16)
# wind
MAX_DIST = 8
D_TYPE, D_SPATIAL, D_GROUPS, D_T0, D_ORIGIN, D_AXIS, D_LAT, D_FWD = 0, 1, 2, 7, 8, 11, 14, 17
D_V, D_WIND, D_L, D_D, D_PEAK, D_DUR, D_START, D_DIR = 20, 21, 24, 25, 26, 27, 28, 29
D_GRID, D_ROWS, D_NOUT, D_DX, D_X0 = 32, 33, 34, 35, 36
D_SIZE = 40
B_WIND_ON, B_STEADY, B_NDIST, B_DIST = _b(), _b(3), _b(), _b(MAX_DIST * D_SIZE)
BLOCK_SIZE = _b.n
del _b

_u = _Slots()
U_VREL, U_FORCE, U_MOMENT, U_CONTROLS, U_CLIPPED = _u(36), _u(36), _u(36), _u(16), _u(16)
U_ROT_F, U_ROT_M, U_ROT_S = _u(12), _u(12), _u(13 * 4)
U_PROP_F, U_PROP_M, U_PROP_S = _u(12), _u(12), _u(10 * 4)
U_CABLE_T, U_PAY_F, U_PAY_M, U_BUOY = _u(4), _u(3), _u(3), _u()
#: 0 ok; 1 turbulence asked beyond the generated field; 2 before its start
U_STATUS = _u()
#: per disturbance: the highest grid row a turbulence field was asked for
U_GRID_TOP = _u(MAX_DIST)
U_CALLS = _u()
USERDATA_SIZE = _u.n
del _u

#: Field order of the rotor's scalar outputs (each (4,)) in U_ROT_S: RotorLoads names.
ROTOR_FIELDS = ("thrust", "power", "torque", "power_induced", "power_profile", "power_parasite",
                "inflow_ratio", "induced_inflow_ratio", "advance_ratio", "coning", "flap_lon",
                "flap_lat", "thrust_coefficient")
PROP_FIELDS = ("thrust", "power", "torque", "power_induced", "power_profile", "power_parasite",
               "inflow_ratio", "induced_inflow_ratio", "advance_ratio", "thrust_coefficient")

# groups of the 12 component points (hull 0, tail 1, rotor 2, propeller 3, payload 4)
_POINT_GROUP = np.array([0, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4])
_GROUP_INDEX = {"hull": 0, "tail": 1, "rotor": 2, "propeller": 3, "payload": 4}
_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------- the kernel
_jit = njit(cache=True, inline="always", error_model="numpy")


@_jit
def ramp_t(angle, a1, a2):
    """The clamped ramp ``t`` in [0, 1] from ``a1`` to ``a2``, formed as ``numpy.interp``
    forms it (slope times offset)."""
    if angle < a1:
        return 0.0
    if angle >= a2:
        return 1.0
    return (1.0 / (a2 - a1)) * (angle - a1)


@_jit
def smooth_down(angle, a1, a2):
    """1 below ``a1``, 0 above ``a2``, the C1 cubic ``1 - t^2 (3 - 2 t)`` between."""
    t = ramp_t(angle, a1, a2)
    return 1.0 - t * t * (3.0 - 2.0 * t)


@_jit
def dist_field(B, o, tau, eta, out, j):
    """Disturbance at block offset ``o``: its field at gust time ``tau`` (s) and lateral
    air-mass position ``eta`` (m) into ``out[3 j: 3 j + 3]`` (NED, m/s).

    Returns (status, grid row asked for): status 0 ok, 1 past the generated
    turbulence field, 2 before its start.
    """
    if int(B[o + D_TYPE]) == 1:
        # one-minus-cosine (hla_mj.atmosphere.gusts.one_minus_cosine)
        s = (tau - B[o + D_START]) / B[o + D_DUR]
        mag = 0.5 * B[o + D_PEAK] * (1.0 - math.cos(_TWO_PI * s)) if 0.0 <= s <= 1.0 else 0.0
        out[3 * j] = mag * B[o + D_DIR]
        out[3 * j + 1] = mag * B[o + D_DIR + 1]
        out[3 * j + 2] = mag * B[o + D_DIR + 2]
        return 0, 0
    # Dryden (DrydenTurbulence._field): linear interpolation on the generated grid
    xi = B[o + D_V] * (tau - B[o + D_T0])
    s = (xi - B[o + D_X0]) / B[o + D_DX]
    nout = int(B[o + D_NOUT])
    rows = int(B[o + D_ROWS])
    g = carray(_as_f64p(int(B[o + D_GRID])), rows * nout)
    status = 0
    if s < 0.0:
        status = 2
        s = 0.0
    i = int(math.floor(s))
    top = i + 2
    if top > rows:
        status = 1
        i = rows - 2
    f = s - i
    r0 = i * nout
    r1 = r0 + nout
    gu = g[r0] * (1.0 - f) + g[r1] * f
    gv = g[r0 + 1] * (1.0 - f) + g[r1 + 1] * f
    gw = g[r0 + 2] * (1.0 - f) + g[r1 + 2] * f
    if nout == 4:
        gw = gw + eta * (g[r0 + 3] * (1.0 - f) + g[r1 + 3] * f)
    for k in range(3):
        out[3 * j + k] = gu * B[o + D_FWD + k] + gv * B[o + D_LAT + k]
    out[3 * j + 2] += gw
    return status, top


@_jit
def tau_eta(B, o, t, px, py, pz):
    """Gust time and lateral position of a point (NED) in a frozen field (penetration)."""
    dt = t - B[o + D_T0]
    rx = px - B[o + D_ORIGIN] - B[o + D_WIND] * dt
    ry = py - B[o + D_ORIGIN + 1] - B[o + D_WIND + 1] * dt
    rz = pz - B[o + D_ORIGIN + 2] - B[o + D_WIND + 2] * dt
    tau = B[o + D_T0] + (rx * B[o + D_AXIS] + ry * B[o + D_AXIS + 1]
                         + rz * B[o + D_AXIS + 2]) / B[o + D_V]
    eta = rx * B[o + D_LAT] + ry * B[o + D_LAT + 1] + rz * B[o + D_LAT + 2]
    return tau, eta


@_jit
def record(U, k, st, top):
    if st != 0 and U[U_STATUS] == 0.0:
        U[U_STATUS] = st
    if top > U[U_GRID_TOP + k]:
        U[U_GRID_TOP + k] = top


@_jit
def wind_at(B, U, t, pts, groups, g0, npts, cx, cy, cz, Rn, out, tmp):
    """The wind field (hla_mj.wind.WindField) at points, NED.

    ``pts[3 j: 3 j + 3]`` (NED, m) of group ``groups[g0 + j]``, j < npts ->
    ``out[3 j: 3 j + 3]`` (NED, m/s). ``(cx, cy, cz)`` and ``Rn`` (row-major
    3x3) are the hull c.v. and the matrix of :func:`hla_mj.atmosphere.gusts._hull_pose`
    for the four-point model; ``tmp`` (15) is scratch.
    """
    for j in range(npts):
        out[3 * j] = B[B_STEADY]
        out[3 * j + 1] = B[B_STEADY + 1]
        out[3 * j + 2] = B[B_STEADY + 2]
    for k in range(int(B[B_NDIST])):
        o = B_DIST + k * D_SIZE
        if B[o + D_TYPE] == 0.0:
            continue
        hit = False
        for j in range(npts):
            if B[o + D_GROUPS + groups[g0 + j]] != 0.0:
                hit = True
        if not hit:
            continue
        sp = int(B[o + D_SPATIAL])
        if sp == 2:
            # four-point: nose, tail, right, left, each at its own penetration time
            L = B[o + D_L]
            D = B[o + D_D]
            for qq in range(4):
                bx = 0.5 * L if qq == 0 else (-0.5 * L if qq == 1 else 0.0)
                by = 0.5 * D if qq == 2 else (-0.5 * D if qq == 3 else 0.0)
                ex = cx + (bx * Rn[0] + by * Rn[1])          # c + ref_b @ Rn.T
                ey = cy + (bx * Rn[3] + by * Rn[4])
                ez = cz + (bx * Rn[6] + by * Rn[7])
                tau, eta = tau_eta(B, o, t, ex, ey, ez)
                st, top = dist_field(B, o, tau, eta, tmp, qq)
                record(U, k, st, top)
        for j in range(npts):
            if B[o + D_GROUPS + groups[g0 + j]] == 0.0:
                continue
            if sp == 0:
                st, top = dist_field(B, o, t, 0.0, tmp, 4)
                record(U, k, st, top)
            elif sp == 1:
                tau, eta = tau_eta(B, o, t, pts[3 * j], pts[3 * j + 1], pts[3 * j + 2])
                st, top = dist_field(B, o, tau, eta, tmp, 4)
                record(U, k, st, top)
            else:
                # mean + G_x x + G_y y at the body-axis position (pts - c) @ Rn
                dx = pts[3 * j] - cx
                dy = pts[3 * j + 1] - cy
                dz = pts[3 * j + 2] - cz
                xb = dx * Rn[0] + dy * Rn[3] + dz * Rn[6]
                yb = dx * Rn[1] + dy * Rn[4] + dz * Rn[7]
                L = B[o + D_L]
                D = B[o + D_D]
                for c in range(3):
                    mean = (tmp[c] + tmp[3 + c] + tmp[6 + c] + tmp[9 + c]) / 4.0
                    gx = (tmp[c] - tmp[3 + c]) / L
                    gy = (tmp[6 + c] - tmp[9 + c]) / D
                    tmp[12 + c] = mean + xb * gx + yb * gy
            out[3 * j] += tmp[12]
            out[3 * j + 1] += tmp[13]
            out[3 * j + 2] += tmp[14]


@_jit
def hull(B, u, v, w, p, q, r, rho, F, M):
    """Viscous hull loads (hla_mj.forces.hull), paper axes, about the c.v."""
    n = int(B[B_H_N])
    eta_half = 0.5 * B[B_H_ETACDC]
    fy = fz = my = mz = 0.0
    for i in range(n):
        x = B[B_H_X + i]
        b = B[B_H_B + i]
        cy = v + r * x
        cz = w - q * x
        h = _hyp(cy, cz)
        fy += -eta_half * b * cy * h
        fz += -eta_half * b * cz * h
        my += eta_half * b * x * cy * h
        mz += eta_half * b * x * cz * h
    au = abs(u)
    k = B[B_H_MUNK]
    # Jones & DeLaurier truncated potential flow, with the Munk removal
    jfy = -k * B[B_H_AREA_S] * (au * v + u * B[B_H_X_S] * r)
    jfz = -k * B[B_H_AREA_S] * (au * w - u * B[B_H_X_S] * q)
    c_jd = k * (B[B_H_JD0] - B[B_H_FCF] * B[B_H_VOL])
    jgy = c_jd * u * v + k * B[B_H_JD1] * au * r
    jgz = c_jd * u * w - k * B[B_H_JD1] * au * q
    c_mr = k * (B[B_H_FCF] - 1.0) * B[B_H_VOL]
    g = smooth_down(math.atan2(_hyp(v, w), au), B[B_H_A1], B[B_H_A2])
    hy = jgy * g + c_mr * u * v + my
    hz = jgz * g + c_mr * u * w + mz
    F[0] = -0.5 * B[B_H_CD0] * B[B_H_VOL] ** (2.0 / 3.0) * (u * au) * rho
    F[1] = (jfy * g + fy) * rho
    F[2] = (jfz * g + fz) * rho
    M[0] = 0.0
    M[1] = hz * rho
    M[2] = -hy * rho

@_jit
def tail_panel(B, i, vx, vy, vz, rho, F, M):
    nx, ny, nz = B[B_T_NORMAL + 3 * i], B[B_T_NORMAL + 3 * i + 1], B[B_T_NORMAL + 3 * i + 2]
    u = vx
    wn = vx * nx + vy * ny + vz * nz
    au = abs(u)
    aw = abs(wn)
    v2sq = u * u + wn * wn + 1e-24
    V2 = math.sqrt(v2sq)
    t = ramp_t(math.atan2(aw, au), B[B_T_A1P], B[B_T_A2P])
    sep = t * t * (3.0 - 2.0 * t)              # 1 - W, formed without cancellation
    W = 1.0 - sep
    cl = (B[B_T_A] * u) * wn / v2sq
    fcx = -B[B_T_CD0] * au * u
    fcz = -B[B_T_CN90] * aw * wn
    cd = B[B_T_CD0] + B[B_T_KI] * cl * cl
    fax = V2 * cl * wn - V2 * cd * u
    faz = -V2 * cl * u - V2 * cd * wn
    qs = 0.5 * B[B_T_AREA] * rho
    f0 = (fcx + W * (fax - fcx)) * qs
    f1 = (fcz + W * (faz - fcz)) * qs
    F[0] = f0 + f1 * nx
    F[1] = f1 * ny
    F[2] = f1 * nz
    dx = B[B_T_CHORD] * (0.25 * sep + 0.5 * W * (1.0 if u < 0.0 else 0.0))
    M[0] = 0.0
    M[1] = dx * f1 * nz
    M[2] = -dx * f1 * ny

@_jit
def _hyp(a, b):
    """sqrt(a^2 + b^2) (numpy's hypot in the reference: equal to an ulp, several times faster)."""
    return math.sqrt(a * a + b * b)


@_jit
def inflow(C, wz, mu2, kB, kBh, kappa):
    """Glauert momentum inflow by the fixed Newton steps of hla_mj.forces.rotor."""
    w_ = max(wz * C, 1e-30)
    aC = abs(C)
    sm = math.sqrt(mu2 + (w_ * w_) * 0.6 / (aC * (aC + wz * wz) + 1e-30))
    bp = wz * math.copysign(0.5, C) + kBh
    u = C / (_hyp(sm, math.sqrt(bp * bp + aC) - bp) + kB)
    for _ in range(3):
        lam = u - wz
        s = _hyp(sm, lam)
        rr = u * lam / s
        u = (u * rr + C) / (s + rr + kB)
    return u * kappa


@_jit
def _add_unit_loads(Fp, Mp, U, j, uf, um, f3, m3):
    """A rotor's or propeller's force and moment: onto its point's (at ``j``) and into its
    outputs (at ``uf``, ``um``)."""
    for k in range(3):
        Fp[j + k] += f3[k]
        Mp[j + k] += m3[k]
        U[uf + k] = f3[k]
        U[um + k] = m3[k]


@_jit
def _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi):
    """The outputs a rotor and a propeller share, unit ``i`` at ``U[s + 4 k]``
    (the field order of :data:`ROTOR_FIELDS` / :data:`PROP_FIELDS`)."""
    U[s] = T
    U[s + 4] = P
    U[s + 8] = Q
    U[s + 12] = p_i
    U[s + 16] = p_0
    U[s + 20] = p_p
    U[s + 24] = lam
    U[s + 28] = qi


@_jit
def rotor(B, U, i, vx, vy, vz, p, q, th, lat, lon, d, rho, F, M):
    """One rotor (hla_mj.forces.rotor.rotor_forces), writes its outputs to U.

    The in-plane quantities are complex numbers in the reference; here their real and
    imaginary parts, multiplied as numpy multiplies them."""
    ivt = B[B_R_INV_VT]
    nx, ny, nz = vx * ivt, vy * ivt, vz * ivt
    mr = nx                                   # m = mu_x + i mu_y (counter-clockwise frame)
    wz = nz
    mi = ny * d
    mu2 = mr * mr + mi * mi
    Wr = p * B[B_R_INV_OM] * d                 # W = (p + i q) / Omega
    Wi = q * B[B_R_INV_OM]
    ar, ai = lon, lat * d                     # C = (lon + i lat) * neg_phase
    br, bi = B[B_R_PHASE_RE], B[B_R_PHASE_IM]
    Cr = ar * br - ai * bi
    Ci = ar * bi + ai * br
    # A2 = th (mu2 + 2/3) - mu2 tw/4 + Re(conj(m) (C + W/2))
    xr = Cr + Wr * 0.5
    xi = Ci + Wi * 0.5
    A2 = (th * (mu2 + 2.0 / 3.0) - mu2 * (B[B_R_TW] / 4.0)) + (mr * xr - (-mi) * xi)
    Cth = (A2 + wz) * B[B_R_KA]
    qi = inflow(Cth, wz, mu2, B[B_R_KB], B[B_R_KBH], B[B_R_KAPPA])
    lam = qi - wz
    ct2 = A2 - lam
    T = ct2 * (0.5 * B[B_R_CT] * rho)
    gam = B[B_R_LOCK] * rho
    eps = 8.0 * B[B_R_NU2M1] / gam
    tw = B[B_R_TW]
    b0 = (((ct2 * 12.0 + th) + mu2 * (tw * 72.0 / 32.0 - th * 3.0) + tw * 72.0 / 160.0)
          * (gam / (72.0 * B[B_R_NU2])))
    acr = lam * 2.0 - th * (8.0 / 3.0)
    aci = b0 * (4.0 / 3.0)
    # mh = m m / 2
    mmr = mr * mr - mi * mi
    mmi = mr * mi + mi * mr
    mhr = mmr * 0.5 - mmi * 0.0
    mhi = mmr * 0.0 + mmi * 0.5
    # G = m ac - C (mu2 + 1) - mh conj(C) - W (1 + 16 i / gam)
    g1r = mr * acr - mi * aci
    g1i = mr * aci + mi * acr
    k1 = mu2 + 1.0
    g2r = Cr * k1 - Ci * 0.0
    g2i = Cr * 0.0 + Ci * k1
    g3r = mhr * Cr - mhi * (-Ci)
    g3i = mhr * (-Ci) + mhi * Cr
    gy = 16.0 / gam
    g4r = Wr * 1.0 - Wi * gy
    g4i = Wr * gy + Wi * 1.0
    Gr = ((g1r - g2r) - g3r) - g4r
    Gi = ((g1i - g2i) - g3i) - g4i
    # inflow gradient: G += m (q i f / (|(mu, lambda)| + |lambda| + tiny))
    den = math.sqrt(mu2 + lam * lam) + abs(lam) + 1e-30
    hr = (qi * 0.0 - 0.0 * B[B_R_IGRAD]) / den
    hi = (qi * B[B_R_IGRAD] + 0.0 * 0.0) / den
    Gr += mr * hr - mi * hi
    Gi += mr * hi + mi * hr
    # tau = (G (1 + i eps) + mh conj(G)) / ((1 + eps^2) - mu2^2 / 4)
    t1r = Gr * 1.0 - Gi * eps
    t1i = Gr * eps + Gi * 1.0
    t2r = mhr * Gr - mhi * (-Gi)
    t2i = mhr * (-Gi) + mhi * Gr
    dd = (1.0 + eps * eps) - mu2 * mu2 * 0.25
    tx = (t1r + t2r) / dd
    tyc = (t1i + t2i) / dd
    ty = tyc * d
    sc = T / _hyp(1.0, _hyp(tx, tyc))
    kd = B[B_R_KD] * rho
    F[0] = tx * sc - nx * kd
    F[1] = ty * sc - ny * kd
    F[2] = -1.0 * sc - nz * 0.0
    vt = B[B_R_VT]
    p_i = T * qi * vt
    p_0 = (mu2 * B[B_R_P0K] + 1.0) * (B[B_R_P0] * rho)
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * B[B_R_INV_OM]
    kh = B[B_R_KH]
    M[0] = ty * kh
    M[1] = tx * -kh
    M[2] = Q * d
    s = U_ROT_S + i
    _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi)
    U[s + 32] = math.sqrt(mu2)
    U[s + 36] = b0
    U[s + 40] = -tx
    U[s + 44] = ty
    U[s + 48] = ct2 * B[B_R_SA4]


@_jit
def propeller(B, U, i, vx, vy, vz, th, d, rho, F, M):
    """One propeller (hla_mj.forces.propeller.propeller_forces), outputs to U."""
    ivt = B[B_P_INV_VT]
    nx, ny, nz = vx * ivt, vy * ivt, vz * ivt
    wz = -nx
    mu2 = ny * ny + nz * nz
    A2 = th * (mu2 + 2.0 / 3.0) - mu2 * (B[B_P_TW] / 4.0)
    C = (A2 + wz) * B[B_P_KA]
    qi = inflow(C, wz, mu2, B[B_P_KB], B[B_P_KBH], B[B_P_KAPPA])
    lam = qi - wz
    ct2 = A2 - lam
    T = ct2 * (B[B_P_CT] * rho)
    cn = (lam * (th - B[B_P_TW] / 4.0) + B[B_P_CD0A]) * (B[B_P_N] * rho)
    F[0] = T
    F[1] = -ny * cn
    F[2] = -nz * cn
    p_i = T * qi * B[B_P_VT]
    p_0 = (mu2 * 3.0 + 1.0) * (B[B_P_P0] * rho)
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * B[B_P_INV_OM]
    M[0] = -Q * d
    M[1] = 0.0
    M[2] = 0.0
    s = U_PROP_S + i
    _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi)
    U[s + 32] = wz * (-math.pi)
    U[s + 36] = ct2 * B[B_P_SA4]

@_jit
def kirchhoff(m1, m2, m3, j1, j2, j3, u, v, w, p, q, r, F, M):
    """-omega x (M11 v), -omega x (M22 omega) - v x (M11 v)."""
    a, b, c = m1 * u, m2 * v, m3 * w
    F[0] = -(q * c - r * b)
    F[1] = -(r * a - p * c)
    F[2] = -(p * b - q * a)
    ja, jb, jc = j1 * p, j2 * q, j3 * r
    M[0] = -(q * jc - r * jb) - (v * c - w * b)
    M[1] = -(r * ja - p * jc) - (w * a - u * c)
    M[2] = -(p * jb - q * ja) - (u * b - v * a)

@_jit
def payload(B, u, v, w, p, q, r, rho, F, M):
    """Container loads (hla_mj.forces.payload.payload_forces), payload axes."""
    fy = fz = mzy0 = mzy1 = 0.0
    for i in range(6):
        x = B[B_Y_X + i]
        cy = v + r * x
        cz = w - q * x
        ay = abs(cy) * cy
        az = abs(cz) * cz
        fy += ay * B[B_Y_K + i]
        fz += az * B[B_Y_K + 6 + i]
        mzy0 += ay * B[B_Y_KX + i]
        mzy1 += az * B[B_Y_KX + 6 + i]
    fy *= rho
    fz *= rho
    mzy0 *= rho
    mzy1 *= rho
    V = math.sqrt(u * u + (v * v + w * w))
    Vm = max(V, 1e-9)
    s0sq = B[B_Y_S0] * B[B_Y_S0]
    sy = v / Vm
    sz = w / Vm
    gy = max(1.0 - (sy * sy) / s0sq, 0.0)
    gz = max(1.0 - (sz * sz) / s0sq, 0.0)
    fy += (rho * B[B_Y_TK]) * V * v * (gy * gy)
    fz += (rho * B[B_Y_TK]) * V * w * (gz * gz)
    D = B_Y_DIAG
    kirchhoff(rho * B[D], rho * B[D + 1], rho * B[D + 2], rho * B[D + 3], rho * B[D + 4],
              rho * B[D + 5], u, v, w, p, q, r, F, M)
    F[0] -= (0.5 * rho * B[B_Y_CDA] * B[B_Y_W] * B[B_Y_H]) * abs(u) * u
    F[1] += fy
    F[2] += fz
    M[1] -= mzy1
    M[2] += mzy0

@_jit
def _ptr_at(dp, off):
    """The pointer stored at byte offset ``off`` of the struct at ``dp``."""
    return carray(_as_i64p(dp + off), 1)[0]


@_jit
def _lookup(ma):
    tab = carray(_as_i64p(_table_address()), 1 + 2 * MAX_VEHICLES)
    for e in range(tab[0]):
        if tab[1 + 2 * e] == ma:
            return tab[2 + 2 * e]
    return 0


# scratch layout (doubles, on MuJoCo's stack)
_S_QF, _S_V, _S_F, _S_M, _S_PW, _S_WIND, _S_TMP = 0, 16, 52, 88, 124, 160, 196
_S_F3, _S_M3, _S_RN, _S_R, _S_A, _S_SIZE = 211, 214, 217, 226, 235, 244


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

    # ---- 4. added mass: the exact solve (M + A) qacc = f with MuJoCo's mass matrix
    if am_on and free:
        bias = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_QFRC_BIAS]))), nv)
        appl = carray(_as_f64p(_ptr_at(dp, int(B[B_OFF_QFRC_APPLIED]))), nv)
        xfrc_p = _ptr_at(dp, int(B[B_OFF_XFRC_APPLIED]))
        xfrc = carray(_as_f64p(xfrc_p), 6 * nbody)
        pM = _mj_stackAllocNum(d, nv * nv)
        pf = _mj_stackAllocNum(d, nv)
        px = _mj_stackAllocNum(d, nv)
        f = carray(pf, nv)
        x = carray(px, nv)
        for i in range(nv):
            f[i] = qf[i] - bias[i] + appl[i]
        anyx = False
        for i in range(6 * nbody):
            if xfrc[i] != 0.0:
                anyx = True
                break
        if anyx:
            xipos_p = _ptr_at(dp, int(B[B_OFF_XIPOS]))
            pg = _mj_stackAllocNum(d, nv)
            g = carray(pg, nv)
            for i in range(nv):
                g[i] = 0.0
            for bb in range(nbody):
                nz = False
                for k in range(6):
                    if xfrc[6 * bb + k] != 0.0:
                        nz = True
                if nz:
                    _mj_applyFT(m, d, _as_f64p(xfrc_p + 8 * 6 * bb), _as_f64p(xfrc_p + 8 * (6 * bb + 3)),
                                _as_f64p(xipos_p + 8 * 3 * bb), bb, pg)
            for i in range(nv):
                f[i] = f[i] + g[i]
        _mj_fullM(m, d, pM)
        Mf = carray(pM, nv * nv)
        # A: R diag(m11, m22, m33) R^T on the translation, diag(i44, i55, i66) on the rotation
        for i in range(3):
            for j in range(3):
                A[3 * i + j] = (R[3 * i] * am0 * R[3 * j] + R[3 * i + 1] * am1 * R[3 * j + 1]
                                + R[3 * i + 2] * am2 * R[3 * j + 2])
        if B[B_AM_BLOCK] != 0.0:
            # No other dof shares the hull's tree: M (and M + A) is block diagonal, and
            # the hull's accelerations are those of its own 6 x 6 block.
            pH = _mj_stackAllocNum(d, 36)
            pf6 = _mj_stackAllocNum(d, 6)
            px6 = _mj_stackAllocNum(d, 6)
            H = carray(pH, 36)
            f6 = carray(pf6, 6)
            x6 = carray(px6, 6)
            for i in range(6):
                f6[i] = f[a + i]
                for j in range(6):
                    H[6 * i + j] = Mf[(a + i) * nv + a + j]
            for i in range(3):
                for j in range(3):
                    H[6 * i + j] += A[3 * i + j]
            H[21] += am3
            H[28] += am4
            H[35] += am5
            _mju_cholFactor(pH, 6, 0.0)
            _mju_cholSolve(px6, pH, pf6, 6)
            for i in range(6):
                x[a + i] = x6[i]
        else:
            for i in range(3):
                for j in range(3):
                    Mf[(a + i) * nv + a + j] += A[3 * i + j]
            Mf[(a + 3) * nv + a + 3] += am3
            Mf[(a + 4) * nv + a + 4] += am4
            Mf[(a + 5) * nv + a + 5] += am5
            _mju_cholFactor(pM, nv, 0.0)
            _mju_cholSolve(px, pM, pf, nv)
        for i in range(3):
            qf[a + i] -= A[3 * i] * x[a] + A[3 * i + 1] * x[a + 1] + A[3 * i + 2] * x[a + 2]
        qf[a + 3] -= am3 * x[a + 3]
        qf[a + 4] -= am4 * x[a + 4]
        qf[a + 5] -= am5 * x[a + 5]
    for i in range(nv):
        qfp[i] = qf[i]
    _mj_freeStack(d)


# ---------------------------------------------------------------------------- Python side
_DATA_POINTER_FIELDS = {B_OFF_QVEL: "qvel", B_OFF_XMAT: "xmat", B_OFF_XPOS: "xpos",
                        B_OFF_CTRL: "ctrl", B_OFF_QFRC_PASSIVE: "qfrc_passive",
                        B_OFF_QFRC_BIAS: "qfrc_bias", B_OFF_QFRC_APPLIED: "qfrc_applied",
                        B_OFF_XFRC_APPLIED: "xfrc_applied", B_OFF_TEN_LENGTH: "ten_length",
                        B_OFF_TEN_VELOCITY: "ten_velocity", B_OFF_TEN_J: "ten_J",
                        B_OFF_USERDATA: "userdata", B_OFF_XIPOS: "xipos"}
#: Bytes of the mjData struct scanned for its pointer fields.
_SCAN_BYTES = 1 << 20


def _struct_words(address: int, nbytes: int) -> np.ndarray:
    return np.frombuffer((ctypes.c_int64 * (nbytes // 8)).from_address(address), dtype=np.int64)


def data_offsets(model: mujoco.MjModel, data: mujoco.MjData) -> dict:
    """Byte offsets in the ``mjData`` struct of the fields the kernel reads.

    The pointer fields of ``mjData`` follow one another in the order MuJoCo's shipped
    header ``mjdata.h`` declares them. The struct's position of that run is found from
    ``qvel``: each 8-byte word of the struct holding the address of the bindings'
    ``data.qvel`` array is a candidate, and the one for which every field the kernel
    reads holds exactly its bindings' array address (``data.xmat.ctypes.data``, ...)
    is taken. ``time`` is found by a probe value written and restored.

    Returns
    -------
    dict
        Block slot -> byte offset (-1 for a field of zero size, which the kernel skips).

    Raises
    ------
    RuntimeError
        No consistent layout was found.
    """
    order = _header_order()
    base = data._address
    needed = {B_OFF_QVEL, B_OFF_XMAT, B_OFF_XPOS, B_OFF_CTRL, B_OFF_QFRC_PASSIVE,
              B_OFF_QFRC_BIAS, B_OFF_QFRC_APPLIED, B_OFF_XFRC_APPLIED, B_OFF_USERDATA,
              B_OFF_XIPOS}
    if model.ntendon:
        needed |= {B_OFF_TEN_LENGTH, B_OFF_TEN_VELOCITY, B_OFF_TEN_J}
    targets = {slot: getattr(data, _DATA_POINTER_FIELDS[slot]).ctypes.data for slot in needed}
    span = 8 * len(order)
    nbytes = 1 << 12
    while True:
        words = _struct_words(base, nbytes + span)
        cands = np.flatnonzero(words[:nbytes // 8] == targets[B_OFF_QVEL])
        for c in cands:
            run0 = int(c) * 8 - 8 * order.index("qvel")
            if run0 < 0:
                continue
            offs = {slot: run0 + 8 * order.index(_DATA_POINTER_FIELDS[slot]) for slot in needed}
            if all(words[o // 8] == targets[slot] for slot, o in offs.items()):
                out = {slot: offs.get(slot, -1) for slot in _DATA_POINTER_FIELDS}
                break
        else:
            if nbytes >= _SCAN_BYTES:
                raise RuntimeError("mjData: no struct layout consistent with mjdata.h found")
            nbytes *= 2
            continue
        break
    # time: a double field; find it by a probe value
    saved = data.time
    probe = 1234.5678910111213
    data.time = probe
    pw = np.frombuffer(np.float64(probe).tobytes(), dtype=np.int64)[0]
    hits = np.flatnonzero(_struct_words(base, out[B_OFF_QVEL]) == pw)
    data.time = saved
    if hits.size != 1:
        raise RuntimeError(f"mjData.time: found {hits.size} times in the struct")
    out[B_OFF_TIME] = int(hits[0]) * 8
    return out


@functools.lru_cache(maxsize=1)
def _header_order() -> list:
    """Pointer fields of ``mjData`` in declaration order, read from MuJoCo's shipped header."""
    path = os.path.join(os.path.dirname(mujoco.__file__), "include", "mujoco", "mjdata.h")
    with open(path) as fh:
        text = fh.read()
    body = text[text.index("struct mjData_"):]
    return re.findall(r"^\s*\w+\*\s+(\w+);", body, flags=re.M)


def representable(wind) -> str | None:
    """None if the kernel can evaluate ``wind``; else the name of the effect it cannot."""
    from hla_mj.atmosphere.gusts import OneMinusCosineGust
    from hla_mj.atmosphere.turbulence import DrydenTurbulence
    if len(wind.disturbances) > MAX_DIST:
        return f"more than {MAX_DIST} wind disturbances"
    for dist in wind.disturbances:
        name = type(dist).__name__
        if type(dist) not in (OneMinusCosineGust, DrydenTurbulence):
            return f"the wind disturbance {name}"
    return None


def _ready(dist) -> bool:
    """False for a disturbance that cannot be evaluated yet (not attached): the reference
    raises when asked for it, and so does :meth:`NativeForces.check_ready`."""
    if (dist.needs_anchor and dist.anchor is None) or getattr(dist, "direction_e", 0) is None:
        return False
    return True


def pack_wind(B: np.ndarray, wind) -> list:
    """Write the wind field into block ``B``; returns the arrays the block points to
    (the caller keeps them alive)."""
    from hla_mj.atmosphere.turbulence import DrydenTurbulence
    keep = []
    B[B_DIST:B_DIST + MAX_DIST * D_SIZE] = 0.0
    B[B_STEADY:B_STEADY + 3] = wind.steady_e
    B[B_WIND_ON] = 0.0 if wind.is_calm else 1.0
    B[B_NDIST] = len(wind.disturbances)
    for k, dist in enumerate(wind.disturbances):
        o = B_DIST + k * D_SIZE
        if not _ready(dist):
            continue                    # type 0: inactive until attached
        B[o + D_SPATIAL] = ("uniform", "penetration", "four_point").index(dist.spatial)
        for g, gi in _GROUP_INDEX.items():
            B[o + D_GROUPS + gi] = 1.0 if dist.applies_to is None or g in dist.applies_to else 0.0
        an = dist.anchor
        if an is not None:
            B[o + D_T0] = an.t0
            B[o + D_ORIGIN:o + D_ORIGIN + 3] = an.origin_e
            B[o + D_AXIS:o + D_AXIS + 3] = an.axis_e
            B[o + D_LAT:o + D_LAT + 3] = an.lateral_e
            B[o + D_FWD:o + D_FWD + 3] = an.forward_e
            B[o + D_V] = an.airspeed
            B[o + D_WIND:o + D_WIND + 3] = an.wind_e
            B[o + D_L] = dist._L
            B[o + D_D] = dist._D
        if isinstance(dist, DrydenTurbulence):
            B[o + D_TYPE] = 2
            grid = np.ascontiguousarray(dist._grid, dtype=float)
            if grid.shape[0] < 2:
                dist._extend(2)
                grid = np.ascontiguousarray(dist._grid, dtype=float)
            keep.append(grid)
            B[o + D_GRID] = grid.ctypes.data
            B[o + D_ROWS] = grid.shape[0]
            B[o + D_NOUT] = dist.n_out
            B[o + D_DX] = dist.dx
            B[o + D_X0] = dist._x0
        else:
            B[o + D_TYPE] = 1
            B[o + D_PEAK] = dist.peak
            B[o + D_DUR] = dist.duration
            B[o + D_START] = dist.start
            B[o + D_DIR:o + D_DIR + 3] = dist.direction_e
    return keep


def pack_mixer(B: np.ndarray, mixer) -> None:
    """Write the mixer (matrix and limits) into block ``B``."""
    B[B_MIX:B_MIX + 96] = np.asarray(mixer.matrix, dtype=float).reshape(96)
    B[B_MIX_LO:B_MIX_LO + 16] = mixer.lower
    B[B_MIX_HI:B_MIX_HI + 16] = mixer.upper


def pack_enable(B: np.ndarray, enable: dict, payload_aero: bool, sling_attached: bool = True) -> None:
    """Write the on/off switches into block ``B``."""
    B[B_EN_AERO] = bool(enable["aero"])
    B[B_EN_ROTORS] = bool(enable["rotors"])
    B[B_EN_BUOY] = bool(enable["buoyancy"])
    B[B_EN_AM] = bool(enable["added_mass"])
    B[B_PAY_AERO] = bool(payload_aero)
    B[B_SLING] = bool(sling_attached)


def pack_block(ship) -> np.ndarray:
    """Every parameter of ``ship`` (an :class:`hla_mj.simulation.airship.Airship`) in a new block.

    The force-model parameters are read from the models' public, physical
    attributes (SI), so that the kernel and the reference share one source.
    The wind is written separately (:func:`pack_wind`).
    """
    m, d, v = ship.model, ship.data, ship.vehicle
    B = np.zeros(BLOCK_SIZE)
    for slot, off in data_offsets(m, d).items():
        B[slot] = off
    B[B_NV], B[B_NBODY], B[B_NTENDON], B[B_NUSERDATA] = m.nv, m.nbody, m.ntendon, m.nuserdata
    B[B_HULL_ID], B[B_HULL_FREE], B[B_HULL_DOF] = ship.hull_id, ship.hull_free, ship.hull_dof
    B[B_PAY_ID], B[B_PAY_FREE], B[B_PAY_DOF] = ship.payload_id, ship.payload_free, ship.payload_dof
    B[B_RIGID_PAY] = ship.rigid_payload
    if ship.hull_free:
        root = m.body_rootid[ship.hull_id]
        B[B_AM_BLOCK] = int(np.sum(m.body_rootid[m.dof_bodyid] == root)) == 6
    n = len(ship.points_b)
    B[B_NPTS] = n
    B[B_R_FLU:B_R_FLU + 3 * n] = ship._r_flu.ravel()
    B[B_R_VEL_FLU:B_R_VEL_FLU + 3 * n] = ship._r_vel_flu.ravel()
    if ship._R_fixed is not None:
        B[B_R_FIXED:B_R_FIXED + 9] = ship._R_fixed.ravel()
    B[B_AM:B_AM + 6] = ship._am
    B[B_RDIR:B_RDIR + 4] = ship._rdir
    B[B_PDIR:B_PDIR + 4] = ship._pdir
    B[B_RP_REL:B_RP_REL + 9] = ship._Rp_rel.ravel()
    B[B_RHO], B[B_BUOY], B[B_PAY_BUOY] = ship._rho, ship._buoy, ship._payload_buoy
    B[B_DRAG_AREA] = ship._drag_area
    ids = list(ship.cable_ids)
    B[B_NCABLE] = len(ids)
    if ids:
        sl = v.payload.sling
        B[B_CABLE_ID:B_CABLE_ID + len(ids)] = ids
        B[B_CAB_L0:B_CAB_L0 + len(ids)] = np.broadcast_to(sl.rest_length, len(ids))
        B[B_CAB_K:B_CAB_K + len(ids)] = np.broadcast_to(sl.stiffness, len(ids))
        B[B_CAB_C:B_CAB_C + len(ids)] = np.broadcast_to(sl.damping, len(ids))
    # hull (hla_mj.forces.hull)
    h = ship._hull_p
    ns = h.x_stations.size
    if ns > 64:
        raise ValueError("hull strip_count above 64")
    B[B_H_N] = ns
    B[B_H_X:B_H_X + ns] = h.x_stations
    B[B_H_B:B_H_B + ns] = h.planform_weights
    B[B_H_CD0], B[B_H_VOL] = h.axial_drag_coefficient, h.volume
    B[B_H_ETACDC] = h.crossflow_efficiency * h.crossflow_drag_coefficient
    B[B_H_MUNK], B[B_H_AREA_S], B[B_H_X_S] = h.munk_factor, h.area_sep, h.x_sep
    B[B_H_JD0], B[B_H_JD1], B[B_H_FCF] = h.jd_c0, h.jd_c1, h.crossflow_munk_fraction
    B[B_H_A1], B[B_H_A2] = h.alpha_1, h.alpha_2
    # tail (hla_mj.forces.tail)
    tp = ship._tail_p
    B[B_T_NORMAL:B_T_NORMAL + 6] = np.asarray(tp.normal_b).ravel()
    B[B_T_AREA], B[B_T_CD0] = tp.panel_area, tp.profile_drag_coefficient
    B[B_T_CN90], B[B_T_A] = tp.normal_force_coefficient_90, tp.lift_slope
    B[B_T_KI] = 1.0 / (math.pi * tp.end_plate_factor * tp.aspect_ratio * tp.span_efficiency)
    B[B_T_CHORD], B[B_T_A1P], B[B_T_A2P] = tp.chord, tp.alpha_1_panel, tp.alpha_2_panel
    # rotor (hla_mj.forces.rotor)
    rp = ship._rotor_p
    sa = rp.solidity * rp.lift_slope
    eps0 = 8.0 * (rp.nu2 - 1.0) / rp.lock_number
    ph = -complex(1.0, -eps0) / math.sqrt(1.0 + eps0 * eps0)
    B[B_R_INV_VT], B[B_R_INV_OM] = 1.0 / rp.tip_speed, 1.0 / rp.omega
    B[B_R_PHASE_RE], B[B_R_PHASE_IM] = ph.real, ph.imag
    B[B_R_TW], B[B_R_KA], B[B_R_KB] = rp.twist, sa / 8.0, rp.kappa * sa / 8.0
    B[B_R_KBH], B[B_R_KAPPA], B[B_R_VT] = rp.kappa * sa / 16.0, rp.kappa, rp.tip_speed
    B[B_R_IGRAD] = rp.inflow_gradient_factor
    B[B_R_KD] = 0.25 * rp.solidity * rp.cd0 * rp.disc_area * rp.tip_speed ** 2
    B[B_R_KH] = rp.hub_stiffness
    B[B_R_CT] = 0.5 * sa * rp.disc_area * rp.tip_speed ** 2
    B[B_R_P0] = rp.solidity * rp.cd0 / 8.0 * rp.disc_area * rp.tip_speed ** 3
    B[B_R_LOCK] = rp.lock_number / _rotor_rho_ref()
    B[B_R_NU2], B[B_R_NU2M1], B[B_R_SA4] = rp.nu2, rp.nu2 - 1.0, 0.25 * sa
    B[B_R_P0K] = rp.profile_power_mu_factor
    # propeller (hla_mj.forces.propeller)
    pp = ship._prop_p
    sa = pp.solidity * pp.lift_slope
    B[B_P_INV_VT], B[B_P_INV_OM], B[B_P_TW] = 1.0 / pp.tip_speed, 1.0 / pp.omega, pp.twist
    B[B_P_KA], B[B_P_KB], B[B_P_KBH] = sa / 8.0, pp.kappa * sa / 8.0, pp.kappa * sa / 16.0
    B[B_P_KAPPA], B[B_P_VT], B[B_P_SA4] = pp.kappa, pp.tip_speed, 0.25 * sa
    B[B_P_CD0A] = pp.cd0 / pp.lift_slope
    B[B_P_CT] = 0.25 * sa * pp.disc_area * pp.tip_speed ** 2
    B[B_P_P0] = pp.solidity * pp.cd0 / 8.0 * pp.disc_area * pp.tip_speed ** 3
    B[B_P_N] = 0.25 * sa * pp.disc_area * pp.tip_speed ** 2
    # payload aerodynamics (hla_mj.forces.payload)
    y = ship._payload_p
    B[B_Y_W], B[B_Y_H], B[B_Y_CDA] = y.width, y.height, y.cd_axial
    B[B_Y_X:B_Y_X + 6] = y.x_st
    B[B_Y_K:B_Y_K + 12] = np.asarray(y.strip_k).ravel()
    B[B_Y_KX:B_Y_KX + 12] = np.asarray(y.strip_kx).ravel()
    B[B_Y_TK], B[B_Y_S0] = y.transverse_k, y.transverse_limit
    B[B_Y_DIAG:B_Y_DIAG + 6] = y.added_mass_diag
    pack_mixer(B, ship.mixer)
    pack_enable(B, ship.enable, ship.payload_aero, ship._sling_attached)
    return B


def _rotor_rho_ref() -> float:
    from hla_mj.forces.rotor import RHO_SEA_LEVEL
    return RHO_SEA_LEVEL


class _KernelLoads:
    """:class:`hla_mj.simulation.airship.ComponentLoads` read from the kernel's outputs in ``mjData.userdata``.

    The arrays are views of what the last evaluation wrote (``clipped`` is
    converted to int8 on reading); copy them to keep a value.
    """

    def __init__(self, ship, userdata: np.ndarray):
        n = len(ship.points_b)
        U = userdata
        self._ship = ship
        self._U = U
        self.v_rel_b = U[U_VREL:U_VREL + 3 * n].reshape(n, 3)
        self.force_b = U[U_FORCE:U_FORCE + 3 * n].reshape(n, 3)
        self.moment_b = U[U_MOMENT:U_MOMENT + 3 * n].reshape(n, 3)
        self.controls = U[U_CONTROLS:U_CONTROLS + 16]
        from hla_mj.forces.propeller import PropellerLoads
        from hla_mj.forces.rotor import RotorLoads
        rs = U[U_ROT_S:U_ROT_S + 52].reshape(13, 4)
        ps = U[U_PROP_S:U_PROP_S + 40].reshape(10, 4)
        self._rotor = RotorLoads(U[U_ROT_F:U_ROT_F + 12].reshape(4, 3),
                                 U[U_ROT_M:U_ROT_M + 12].reshape(4, 3),
                                 **{f: rs[i] for i, f in enumerate(ROTOR_FIELDS)})
        self._prop = PropellerLoads(U[U_PROP_F:U_PROP_F + 12].reshape(4, 3),
                                    U[U_PROP_M:U_PROP_M + 12].reshape(4, 3),
                                    **{f: ps[i] for i, f in enumerate(PROP_FIELDS)})
        self._cable = U[U_CABLE_T:U_CABLE_T + len(ship.cable_ids)]
        self._pf = U[U_PAY_F:U_PAY_F + 3]
        self._pm = U[U_PAY_M:U_PAY_M + 3]

    @property
    def clipped(self) -> np.ndarray:
        return self._U[U_CLIPPED:U_CLIPPED + 16].astype(np.int8)

    @property
    def rotor(self):
        return self._rotor if self._ship.enable["rotors"] else None

    @property
    def propeller(self):
        return self._prop if self._ship.enable["rotors"] else None

    @property
    def cable_tension(self):
        return self._cable if self._ship.payload_free else None

    @property
    def _payload_on(self) -> bool:
        s = self._ship
        return s.payload_free and s.enable["aero"] and s.payload_aero

    @property
    def payload_force_b(self):
        return self._pf if self._payload_on else None

    @property
    def payload_moment_b(self):
        return self._pm if self._payload_on else None

    @property
    def buoyancy(self) -> float:
        return float(self._U[U_BUOY])


class NativeForces:
    """One vehicle's link to the kernel: its block, routing entry, outputs and wind.

    Parameters
    ----------
    ship : hla_mj.simulation.airship.Airship
        Built with ``model.nuserdata >= USERDATA_SIZE``.
    """

    #: Grid rows of turbulence kept generated ahead of the farthest row asked for.
    GRID_MARGIN = 4096

    def __init__(self, ship):
        m, d = ship.model, ship.data
        if m.nuserdata < USERDATA_SIZE:
            raise ValueError(f"the model reserves {m.nuserdata} userdata; the kernel needs "
                             f"{USERDATA_SIZE}")
        if d.ten_J.size != m.ntendon * m.nv:
            raise ValueError("the kernel reads a dense tendon Jacobian")
        self.ship = ship
        self.block = pack_block(ship)
        self._keep: list = []
        self._turb: list = []
        self.userdata = d.userdata
        self.loads = _KernelLoads(ship, self.userdata)
        self._address = m._address
        register(self._address, self.block)

    def close(self) -> None:
        unregister(self._address)

    def set_mixer(self, mixer) -> None:
        pack_mixer(self.block, mixer)

    def set_enable(self) -> None:
        s = self.ship
        pack_enable(self.block, s.enable, s.payload_aero, s._sling_attached)

    def set_wind(self, wind) -> None:
        """Write ``wind`` (checked with :func:`representable` by the caller)."""
        from hla_mj.atmosphere.turbulence import DrydenTurbulence
        self._turb = [(k, dist) for k, dist in enumerate(wind.disturbances)
                      if isinstance(dist, DrydenTurbulence)]
        self._wind = wind
        self._anchors = [dist.anchor for dist in wind.disturbances]
        self.userdata[U_STATUS] = 0.0
        self.userdata[U_GRID_TOP:U_GRID_TOP + MAX_DIST] = 0.0
        for _, dist in self._turb:
            if dist.anchor is not None:
                self._ensure_grid(dist, self.GRID_MARGIN)
        self._keep = pack_wind(self.block, wind)

    def _ensure_grid(self, dist, rows: int) -> bool:
        if dist._grid.shape[0] < rows:
            dist._extend(rows)
            return True
        return False

    def check_ready(self, t: float) -> None:
        """Raise the reference's error for a disturbance that is not ready (not attached)."""
        for dist in self._wind.disturbances:
            if not _ready(dist):
                dist(t, np.zeros((1, 3)))

    def wind_stale(self) -> bool:
        """True if a disturbance was re-attached or its field regenerated since packing."""
        w = self._wind
        return any(dist.anchor is not a for dist, a in zip(w.disturbances, self._anchors))

    def after_step(self) -> None:
        """Keep the turbulence fields generated ahead of the vehicle; raise on a miss."""
        U = self.userdata
        if U[U_STATUS] != 0.0:
            st = int(U[U_STATUS])
            U[U_STATUS] = 0.0
            from hla_mj.core.validation import ParameterError
            raise ParameterError("turbulence field asked for before its start" if st == 2 else
                                 "turbulence field asked for beyond the rows generated ahead "
                                 "(raise NativeForces.GRID_MARGIN)")
        grew = False
        for k, dist in self._turb:
            o = B_DIST + k * D_SIZE
            need = int(U[U_GRID_TOP + k]) + self.GRID_MARGIN
            if need > self.block[o + D_ROWS] or dist._grid.ctypes.data != self.block[o + D_GRID]:
                self._ensure_grid(dist, need)
                grew = True
        if grew:
            self._keep = pack_wind(self.block, self._wind)
