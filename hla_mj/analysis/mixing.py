"""Control mixing selection: trim control margins over the speed range (issue 27; beyond the paper).

The paper's abstract: "trim calculations show the importance of control mixing
selection". At each trimmed speed this gives, for the vehicle's mixer:

* each of the six commands' margin each way: how far (deg of command) the
  command can move from its trim value, positive and negative, before one of
  the controls it drives reaches its limit, and which control that is (the
  mixer is linear: ``controls = K commands``, so the first control to saturate
  along command ``k`` is ``argmin_i (limit distance_i / |K_ik|)`` over the
  controls the command moves the right way);
* the trim's tightest control (smallest distance to a limit);
* with fins added at speed (the fin mixer of :mod:`hla_mj.forces.fin_flap`):
  the pitch and yaw moment the two ruddervators give at their deflection
  limit against the moment the rotors' remaining pitch (differential
  collective) and yaw (differential propeller collective and cyclic)
  command margin gives. The fins' moment is the tail model's attached-flow
  lift slope times the flap's incidence change at the trim's dynamic
  pressure; the rotors' is each control's force slope from the rotor and
  propeller models at the trim (central differences), through the hub arms.
  Quasi-static moment authorities at the trim, not a re-trim with fins.

Everything in SI inside; :func:`mixing_table` gives paper units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hla_mj.core import units
from hla_mj.forces.fin_flap import fin_mixing_matrix, flap_effectiveness, flap_incidence
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES
from hla_mj.forces.propeller import propeller_forces
from hla_mj.forces.rotor import rotor_forces

__all__ = ["command_margins", "MixingPoint", "mixing_point", "mixing_table", "FIN_DEFAULTS"]

#: Fin surfaces assumed on the example's ruddervators (no such table in the vehicle file
#: yet): 30 % chord (typical airship elevators and rudders, 25 to 35 %), thin-airfoil
#: correction 0.8 (DATCOM 6.1.1.1, plain flaps of 15 to 40 % chord), limit 25 deg.
FIN_DEFAULTS = {"chord_fraction": 0.30, "correction": 0.80, "limit_deg": 25.0}


def command_margins(matrix, lower, upper, controls):
    """Margins (6, 2) of each command (rad of command; column 0 positive, 1 negative) and
    the index (6, 2) of the control that saturates first (-1: the command moves none)."""
    K = np.asarray(matrix, dtype=float)
    up = np.asarray(upper) - np.asarray(controls)
    dn = np.asarray(controls) - np.asarray(lower)
    margin = np.full((K.shape[1], 2), np.inf)
    which = np.full((K.shape[1], 2), -1, dtype=int)
    for k in range(K.shape[1]):
        for j, s in enumerate((1.0, -1.0)):
            g = s * K[:, k]
            room = np.where(g > 0, up / np.where(g > 0, g, 1.0),
                            np.where(g < 0, dn / np.where(g < 0, -g, 1.0), np.inf))
            i = int(np.argmin(room))
            if np.isfinite(room[i]):
                margin[k, j], which[k, j] = room[i], i
    return margin, which


@dataclass
class MixingPoint:
    """Margins at one trimmed speed (SI)."""
    config: str
    speed: float
    margin: np.ndarray          #: (6, 2) rad of command
    which: np.ndarray           #: (6, 2) control index
    tightest: int               #: control index with the smallest trim margin
    tightest_margin: float      #: rad
    pitch_moment_rotors: float  #: N m, the pitch command's remaining margin (nose up)
    pitch_moment_fins: float    #: N m, the fins at their limit (either way)
    yaw_moment_rotors: float    #: N m, the yaw command's remaining margin (nose right)
    yaw_moment_fins: float      #: N m


def _slopes(vehicle, op, v_rel):
    """d(force)/d(control) at the hubs (4 LPUs x 4 controls x 3) by central differences."""
    rp, pp = vehicle.components["rotor"], vehicle.components["propeller"]
    c = op.controls.reshape(4, 4)
    dr, dp = vehicle.lpu.rotor_direction, vehicle.lpu.prop_direction
    h = 1e-4
    S = np.zeros((4, 4, 3))
    V = np.tile(v_rel, (4, 1))
    for k in range(3):
        e = np.zeros((4, 3))
        e[:, k] = h
        fp = rotor_forces(rp, V, np.zeros(3), c[:, 0] + e[:, 0], c[:, 1] + e[:, 1], c[:, 2] + e[:, 2], dr,
                          vehicle.rho).force_b
        fm = rotor_forces(rp, V, np.zeros(3), c[:, 0] - e[:, 0], c[:, 1] - e[:, 1], c[:, 2] - e[:, 2], dr,
                          vehicle.rho).force_b
        S[:, k] = (fp - fm) / (2 * h)
    fp = propeller_forces(pp, V, np.zeros(3), c[:, 3] + h, dp, vehicle.rho).force_b
    fm = propeller_forces(pp, V, np.zeros(3), c[:, 3] - h, dp, vehicle.rho).force_b
    S[:, 3] = (fp - fm) / (2 * h)
    return S


def mixing_point(vehicle, op, mixer=None, fins=FIN_DEFAULTS) -> MixingPoint:
    """Margins and moment authorities at the trimmed operating point ``op``."""
    m = mixer if mixer is not None else vehicle.mixer
    margin, which = command_margins(m.matrix, m.lower, m.upper, op.controls)
    tight = int(np.argmin(op.limit_margin))
    V = op.condition.speed
    th = op.condition.theta
    v_rel = np.array([V * math.cos(th), 0.0, V * math.sin(th)])
    S = _slopes(vehicle, op, v_rel)
    hubs = np.stack([vehicle.lpu.rotor_hub_b] * 3 + [vehicle.lpu.prop_hub_b], axis=1)   # (4, 4, 3)
    cg = np.zeros(3)   # moments about the c.v.: the arms of the hubs
    mom = np.cross(hubs - cg, S)                       # (4 lpu, 4 control, 3) per rad of control
    K = m.matrix.reshape(4, 4, 6)
    per_cmd = np.einsum("ikc,ikj->jc", mom, K)         # (6 commands, 3): moment per rad of command
    ip, iy = COMMANDS.index("pitch"), COMMANDS.index("yaw")
    tail = vehicle.components["tail"]
    q = 0.5 * vehicle.rho * V * V
    tau = flap_effectiveness(fins["chord_fraction"])
    dal = flap_incidence(fins["limit_deg"] * units.DEG, tau, fins["correction"])
    Kf = fin_mixing_matrix(tail.normal_b, tail.position_b)
    f_panel = q * tail.panel_area * tail.lift_slope * dal        # along -n of each panel
    mf = np.zeros((3, 3))
    for c in range(3):
        mf[c] = sum(np.cross(tail.position_b[i], -tail.normal_b[i]) * f_panel * Kf[i, c] for i in range(2))
    return MixingPoint(config=op.config, speed=V, margin=margin, which=which, tightest=tight,
                       tightest_margin=float(op.limit_margin[tight]),
                       pitch_moment_rotors=float(abs(per_cmd[ip, 1]) * margin[ip, 0]),
                       pitch_moment_fins=float(abs(mf[0, 1])),
                       yaw_moment_rotors=float(abs(per_cmd[iy, 2]) * margin[iy, 0]),
                       yaw_moment_fins=float(abs(mf[1, 2])))


def mixing_table(points) -> list[dict]:
    """Rows in paper units (ft/s, deg, ft lb) of a list of :class:`MixingPoint`."""
    deg = 1.0 / units.DEG
    ftlb = 1.0 / units.FT_LBF
    rows = []
    for p in points:
        r = {"config": p.config, "speed_ft_s": round(p.speed / units.FT, 1),
             "tightest_control": CONTROL_NAMES[p.tightest],
             "tightest_margin_deg": round(p.tightest_margin * deg, 2)}
        for k, c in enumerate(COMMANDS):
            for j, side in enumerate(("+", "-")):
                i = p.which[k, j]
                r[f"{c}{side}_margin_deg"] = round(float(p.margin[k, j] * deg), 2)
                r[f"{c}{side}_saturates"] = CONTROL_NAMES[i] if i >= 0 else None
        r["pitch_moment_rotors_ft_lb"] = round(p.pitch_moment_rotors * ftlb)
        r["pitch_moment_fins_ft_lb"] = round(p.pitch_moment_fins * ftlb)
        r["yaw_moment_rotors_ft_lb"] = round(p.yaw_moment_rotors * ftlb)
        r["yaw_moment_fins_ft_lb"] = round(p.yaw_moment_fins * ftlb)
        rows.append(r)
    return rows
