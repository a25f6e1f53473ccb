"""The Python side of the compiled kernel (:mod:`hla_mj.simulation.kernel`): the
``mjData`` field offsets, the parameter block packed from an Airship, what it can
represent of a wind field, and the views of the outputs the recorder reads
(:class:`NativeForces`)."""
from __future__ import annotations

import ctypes
import functools
import math
import os
import re

import mujoco
import numpy as np

from hla_mj.simulation.kernel_layout import (
    _GROUP_INDEX,
    B_AM,
    B_BUOY,
    B_CAB_C,
    B_CAB_K,
    B_CAB_L0,
    B_CABLE_ID,
    B_DIST,
    B_DRAG_AREA,
    B_EN_AERO,
    B_EN_AM,
    B_EN_BUOY,
    B_EN_ROTORS,
    B_H_A1,
    B_H_A2,
    B_H_AREA_S,
    B_H_B,
    B_H_CD0,
    B_H_ETACDC,
    B_H_FCF,
    B_H_JD0,
    B_H_JD1,
    B_H_MUNK,
    B_H_N,
    B_H_VOL,
    B_H_X,
    B_H_X_S,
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
    B_NDIST,
    B_NM,
    B_NPTS,
    B_NTENDON,
    B_NUSERDATA,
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
    B_P_CD0A,
    B_P_CT,
    B_P_INV_OM,
    B_P_INV_VT,
    B_P_KA,
    B_P_KAPPA,
    B_P_KB,
    B_P_KBH,
    B_P_N,
    B_P_P0,
    B_P_SA4,
    B_P_TW,
    B_P_VT,
    B_PAY_AERO,
    B_PAY_BUOY,
    B_PAY_DOF,
    B_PAY_FREE,
    B_PAY_ID,
    B_PDIR,
    B_R_CT,
    B_R_FIXED,
    B_R_FLU,
    B_R_IGRAD,
    B_R_INV_OM,
    B_R_INV_VT,
    B_R_KA,
    B_R_KAPPA,
    B_R_KB,
    B_R_KBH,
    B_R_KD,
    B_R_KH,
    B_R_LOCK,
    B_R_NU2,
    B_R_NU2M1,
    B_R_P0,
    B_R_P0K,
    B_R_PHASE_IM,
    B_R_PHASE_RE,
    B_R_SA4,
    B_R_TW,
    B_R_VEL_FLU,
    B_R_VT,
    B_RDIR,
    B_RHO,
    B_RIGID_PAY,
    B_RP_REL,
    B_SLING,
    B_STEADY,
    B_T_A,
    B_T_A1P,
    B_T_A2P,
    B_T_AREA,
    B_T_CD0,
    B_T_CHORD,
    B_T_CN90,
    B_T_KI,
    B_T_NORMAL,
    B_WIND_ON,
    B_Y_CDA,
    B_Y_DIAG,
    B_Y_H,
    B_Y_K,
    B_Y_KX,
    B_Y_S0,
    B_Y_TK,
    B_Y_W,
    B_Y_X,
    BLOCK_SIZE,
    D_ANGLE,
    D_AXIS,
    D_BASE,
    D_D,
    D_DIR,
    D_DUR,
    D_DX,
    D_FWD,
    D_GRID,
    D_GROUPS,
    D_L,
    D_LAT,
    D_NOUT,
    D_ORIGIN,
    D_PEAK,
    D_ROWS,
    D_SIZE,
    D_SPATIAL,
    D_START,
    D_T0,
    D_TYPE,
    D_V,
    D_WIND,
    D_X0,
    MAX_DIST,
    PROP_FIELDS,
    ROTOR_FIELDS,
    U_BUOY,
    U_CABLE_T,
    U_CLIPPED,
    U_CONTROLS,
    U_FORCE,
    U_GRID_TOP,
    U_MOMENT,
    U_PAY_F,
    U_PAY_M,
    U_PROP_F,
    U_PROP_M,
    U_PROP_S,
    U_ROT_F,
    U_ROT_M,
    U_ROT_S,
    U_STATUS,
    U_VREL,
    USERDATA_SIZE,
)
from hla_mj.simulation.kernel_native import register, unregister

__all__ = ["data_offsets", "representable", "pack_wind", "pack_mixer", "pack_enable", "pack_block", "NativeForces"]

# ---------------------------------------------------------------------------- Python side
_DATA_POINTER_FIELDS = {B_OFF_QVEL: "qvel", B_OFF_XMAT: "xmat", B_OFF_XPOS: "xpos",
                        B_OFF_CTRL: "ctrl", B_OFF_QFRC_PASSIVE: "qfrc_passive", B_OFF_M: "M",
                        B_OFF_TEN_LENGTH: "ten_length", B_OFF_TEN_VELOCITY: "ten_velocity",
                        B_OFF_TEN_J: "ten_J", B_OFF_USERDATA: "userdata"}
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
    needed = {B_OFF_QVEL, B_OFF_XMAT, B_OFF_XPOS, B_OFF_CTRL, B_OFF_QFRC_PASSIVE, B_OFF_M,
              B_OFF_USERDATA}
    if model.ntendon:
        needed |= {B_OFF_TEN_LENGTH, B_OFF_TEN_VELOCITY, B_OFF_TEN_J}
    targets = {slot: getattr(data, _DATA_POINTER_FIELDS[slot]).ctypes.data for slot in needed}
    # Read the struct forward in small chunks and stop at the first consistent layout: never
    # past it (mjData is a few hundred kB, often a mapping of its own: reading beyond its end
    # faults). A chunk that holds qvel's pointer ends inside the pointer run that follows it.
    qi = order.index("qvel")
    chunk = 256
    out = None
    pos = 0
    while out is None:
        if pos >= _SCAN_BYTES:
            raise RuntimeError("mjData: no struct layout consistent with mjdata.h found")
        words = _struct_words(base + pos, chunk)
        for h in np.flatnonzero(words == targets[B_OFF_QVEL]):
            run0 = pos + int(h) * 8 - 8 * qi
            if run0 < 0:
                continue
            offs = {slot: run0 + 8 * order.index(_DATA_POINTER_FIELDS[slot]) for slot in needed}
            if all(_struct_words(base + o, 8)[0] == targets[slot] for slot, o in offs.items()):
                out = {slot: offs.get(slot, -1) for slot in _DATA_POINTER_FIELDS}
                break
        pos += chunk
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
    from hla_mj.atmosphere.wind_shift import WindShift
    if len(wind.disturbances) > MAX_DIST:
        return f"more than {MAX_DIST} wind disturbances"
    for dist in wind.disturbances:
        name = type(dist).__name__
        if type(dist) not in (OneMinusCosineGust, DrydenTurbulence, WindShift):
            return f"the wind disturbance {name}"
    return None


def _ready(dist) -> bool:
    """False for a disturbance that cannot be evaluated yet (not attached): the reference
    raises when asked for it, and so does :meth:`NativeForces.check_ready`."""
    if getattr(dist, "needs_attach", False):
        return False                    # a wind shift with no steady wind to turn yet
    if (getattr(dist, "needs_anchor", False) and dist.anchor is None) \
            or getattr(dist, "direction_e", 0) is None:
        return False
    return True


def _attachment(dist):
    """What attaching ``dist`` sets (a gust's anchor, a wind shift's steady wind): a new
    object after each attach, so :meth:`NativeForces.wind_stale` sees a re-attach."""
    from hla_mj.atmosphere.wind_shift import WindShift
    return dist.base_e if isinstance(dist, WindShift) else dist.anchor


def pack_wind(B: np.ndarray, wind) -> list:
    """Write the wind field into block ``B``; returns the arrays the block points to
    (the caller keeps them alive)."""
    from hla_mj.atmosphere.turbulence import DrydenTurbulence
    from hla_mj.atmosphere.wind_shift import WindShift
    keep = []
    B[B_DIST:B_DIST + MAX_DIST * D_SIZE] = 0.0
    B[B_STEADY:B_STEADY + 3] = wind.steady_e
    B[B_WIND_ON] = 0.0 if wind.is_calm else 1.0
    B[B_NDIST] = len(wind.disturbances)
    for k, dist in enumerate(wind.disturbances):
        o = B_DIST + k * D_SIZE
        if not _ready(dist):
            continue                    # type 0: inactive until attached
        for g, gi in _GROUP_INDEX.items():
            B[o + D_GROUPS + gi] = 1.0 if dist.applies_to is None or g in dist.applies_to else 0.0
        if isinstance(dist, WindShift):
            B[o + D_TYPE] = 3           # uniform in space (D_SPATIAL 0), at the evaluation's time
            B[o + D_ANGLE] = dist.angle
            B[o + D_DUR] = dist.duration
            B[o + D_START] = dist.start
            B[o + D_BASE:o + D_BASE + 3] = dist.base_e
            continue
        B[o + D_SPATIAL] = ("uniform", "penetration", "four_point").index(dist.spatial)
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
    B[B_NM] = m.nC
    if ship.hull_free:
        B[B_M_IDX:B_M_IDX + 9] = ship._M_idx
    B[B_M_PROJECT] = ship._M_project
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
    k = -0.5 * np.outer([y.cd_side * y.height, y.cd_vertical * y.width], y.w_st)   # per strip and face
    B[B_Y_K:B_Y_K + 12] = k.ravel()
    B[B_Y_KX:B_Y_KX + 12] = (k * y.x_st).ravel()
    B[B_Y_TK], B[B_Y_S0] = 0.5 * y.width * y.height * y.transverse_slope, y.transverse_limit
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
        self._anchors = [_attachment(dist) for dist in wind.disturbances]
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
        return any(_attachment(dist) is not a for dist, a in zip(w.disturbances, self._anchors))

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
