"""The memory layouts the compiled kernel (:mod:`hla_mj.simulation.kernel`) shares
with Python: the ``B_*`` slots of a vehicle's parameter block, the ``D_*`` slots of a
disturbance in it, and the ``U_*`` slots of the outputs in ``mjData.userdata``."""
from __future__ import annotations

import math

import numpy as np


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
B_OFF_QFRC_PASSIVE, B_OFF_M = _b(), _b()
B_OFF_TEN_LENGTH, B_OFF_TEN_VELOCITY, B_OFF_TEN_J = _b(), _b(), _b()
B_OFF_USERDATA = _b()
B_NV, B_NBODY, B_NTENDON, B_NUSERDATA = _b(), _b(), _b(), _b()
#: the mass matrix's stored entries (m.nC); d.M's indices of the hull-block entries the
#: apparent mass fills (hla_mj.simulation.apparent_mass.PATCHED); 1 if mj_projectConstraint
#: must run again after the patch (dual solver, diagexact)
B_NM, B_M_IDX, B_M_PROJECT = _b(), _b(9), _b()
B_HULL_ID, B_HULL_FREE, B_HULL_DOF = _b(), _b(), _b()
B_PAY_ID, B_PAY_FREE, B_PAY_DOF, B_RIGID_PAY, B_NPTS = _b(), _b(), _b(), _b(), _b()
B_NCABLE, B_CABLE_ID = _b(), _b(4)
B_EN_AERO, B_EN_ROTORS, B_EN_BUOY, B_EN_AM, B_PAY_AERO = _b(), _b(), _b(), _b(), _b()
#: 1 while the sling is attached (Airship.release_sling: every cable tension exactly 0)
B_SLING = _b()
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
#: D_TYPE: 0 inactive (not attached), 1 one-minus-cosine gust, 2 Dryden turbulence, 3 wind shift
D_TYPE, D_SPATIAL, D_GROUPS, D_T0, D_ORIGIN, D_AXIS, D_LAT, D_FWD = 0, 1, 2, 7, 8, 11, 14, 17
D_V, D_WIND, D_L, D_D, D_PEAK, D_DUR, D_START, D_DIR = 20, 21, 24, 25, 26, 27, 28, 29
D_GRID, D_ROWS, D_NOUT, D_DX, D_X0 = 32, 33, 34, 35, 36
#: a wind shift (type 3) keeps its start and duration in D_START, D_DUR, its turn (rad)
#: in D_ANGLE and the steady wind it turns (NED, m/s) in D_BASE..D_BASE + 2
D_ANGLE, D_BASE = 37, 29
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
#: the hull's mass-matrix entries as the callback last patched them (M + A; see
#: hla_mj.simulation.apparent_mass): equal bit for bit, d.M already holds the apparent mass
U_M_PATCHED = _u(9)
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


