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

The study re-trimmed with the fins (:func:`mixing_selection`): the 16-control mixer
against the fins added at speed (ganged into the pitch and yaw commands, trimmed with the
elevator and rudder free by :func:`hla_mj.analysis.trim.trim`'s minimum-norm allocation),
each command's margin each way as the acceleration it still gives, and the control (or
tail surface) that saturates first.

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

__all__ = ["command_margins", "MixingPoint", "mixing_point", "mixing_table", "FIN_DEFAULTS",
           "ganged_fin_gains", "acceleration_per_command", "SelectionPoint", "selection_point",
           "mixing_selection", "selection_table", "SURFACE_NAMES", "FIN_SPEED_FT_S"]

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


# ----------------------------------------------------------------------------------------
# The mixing selection re-trimmed: the 16-control mixer against fins added at speed
# ----------------------------------------------------------------------------------------
#: The commands' acceleration axes (paper body axes; heave positive up): index into
#: (u-dot, v-dot, w-dot, p-dot, q-dot, r-dot) and the sign that makes a positive command's
#: acceleration positive.
_AXIS = {"surge": (0, 1.0), "sway": (1, 1.0), "heave": (2, -1.0), "roll": (3, 1.0),
         "pitch": (4, 1.0), "yaw": (5, 1.0)}
#: The tail surfaces' names (panel 0 right, 1 left: hla_mj.forces.tail).
SURFACE_NAMES = ("right ruddervator", "left ruddervator")
#: From this speed (ft/s) up the fins are mixed in (study B): below it their dynamic
#: pressure (under 2.3 lb/ft^2 at 44 ft/s) makes them worth little against the rotors.
FIN_SPEED_FT_S = 44.0


def ganged_fin_gains(mixer, flap_limit: float) -> dict:
    """The ``[mixer]`` fin gains that gang the fins with the rotor controls (study B): the
    elevator (rudder) reaches the surfaces' limit when the pitch (yaw) command reaches the
    travel of the rotor controls it drives from the middle of their ranges, so that the
    fins and the rotor controls run out of travel together. rad of fin per rad of command."""
    half = 0.5 * (np.asarray(mixer.upper) - np.asarray(mixer.lower))
    out = {}
    for key, cmd in (("fin_pitch_gain", "pitch"), ("fin_yaw_gain", "yaw")):
        k = np.asarray(mixer.matrix)[:, COMMANDS.index(cmd)]
        travel = float(np.min(half[k != 0] / np.abs(k[k != 0])))
        out[key] = flap_limit / travel
    return out


def acceleration_per_command(ship, op, h: float = 1e-4) -> np.ndarray:
    """Each command's acceleration along its own axis per rad of command at the operating
    point ``op`` (6,; m/s^2 and rad/s^2, paper body axes, heave up), central differences of
    MuJoCo's accelerations (the fins and speeds as the mixer drives them)."""
    import mujoco
    m, d = ship.model, ship.data
    a = ship.hull_dof
    flip = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])   # MuJoCo (world-level, FLU body) to paper
    out = np.zeros(6)
    for k, c in enumerate(COMMANDS):
        i, sgn = _AXIS[c]
        acc = []
        for s in (h, -h):
            op.apply(ship)
            d.ctrl[k] += s
            mujoco.mj_forward(m, d)
            acc.append(flip[i] * d.qacc[a + i])
        out[k] = sgn * (acc[0] - acc[1]) / (2 * h)
    op.apply(ship)
    return out


@dataclass
class SelectionPoint:
    """One trim of the mixing selection study (SI)."""
    config: str
    mixer: str                   #: "16-control" or "fins at speed"
    speed: float                 #: m/s
    commands: np.ndarray         #: (6,) rad, at trim
    fins: np.ndarray             #: (3,) rad, fin commands at trim (elevator, rudder, aileron)
    power: float                 #: W
    tightest: str                #: the control (or surface) nearest its limit at trim
    tightest_margin: float       #: rad
    margin: np.ndarray           #: (6, 2) rad of command, each way
    which: list                  #: (6, 2) names of the control that saturates first
    accel: np.ndarray            #: (6,) acceleration per rad of command (m/s^2, rad/s^2)


def selection_point(ship, op, label: str) -> SelectionPoint:
    """Margins at the trim ``op`` of ``ship`` (its mixer, fins mixed in by its gains): the
    16 LPU controls and the two tail surfaces (their deflections ``K_fin`` times the fin
    commands, limits the surfaces') as one linear mixer, :func:`command_margins`."""
    mx = ship.mixer
    tail = ship.vehicle.components["tail"]
    Kf = np.asarray(tail.fin_mixer)
    lim = float(tail.flap_limit)
    matrix = np.vstack([mx.matrix, Kf @ np.asarray(mx.extra_matrix)[0:3]])
    lower = np.concatenate([mx.lower, [-lim, -lim]])
    upper = np.concatenate([mx.upper, [lim, lim]])
    now = np.concatenate([op.controls, Kf @ op.control_points[16:19]])
    margin, which = command_margins(matrix, lower, upper, now)
    names = list(CONTROL_NAMES) + list(SURFACE_NAMES)
    room = np.minimum(now - lower, upper - now)
    t = int(np.argmin(room))
    return SelectionPoint(
        config=op.config, mixer=label, speed=op.condition.speed, commands=op.commands.copy(),
        fins=op.control_points[16:19].copy(), power=op.total_power, tightest=names[t],
        tightest_margin=float(room[t]), margin=margin,
        which=[[names[i] if i >= 0 else None for i in row] for row in which],
        accel=acceleration_per_command(ship, op))


def mixing_selection(vehicle, configs=("unloaded", "slung"), speeds_ft_s=(0.0, 44.0, 80.0, 110.0, 140.0),
                     fin_speed_ft_s: float = FIN_SPEED_FT_S, failed: dict | None = None) -> list:
    """The control mixing selection study (issue 27; the paper's abstract: "trim
    calculations show the importance of control mixing selection"), re-trimmed.

    At each speed, two mixers: (A) the vehicle's 16-control mixer, trimmed on its six
    commands; (B) from ``fin_speed_ft_s`` up, the fins added: elevator and rudder mixed into
    the pitch and yaw commands by :func:`ganged_fin_gains` and trimmed with the elevator and
    rudder free (:func:`hla_mj.analysis.trim.trim`'s minimum-norm allocation: the fins take
    the share of the steady moments their effectiveness and travel give them). The aileron
    is left out: on a two-panel vee it moves the surfaces as the rudder does. Returns a list
    of :class:`SelectionPoint`; trims that fail go to ``failed`` (label -> message).
    """
    from hla_mj.analysis.trim import TrimError, trim
    from hla_mj.core import units
    from hla_mj.simulation.airship import Airship
    tail = vehicle.components["tail"]
    gains = ganged_fin_gains(vehicle.mixer, float(tail.flap_limit))
    finned = vehicle.with_overrides({"mixer": gains})
    points = []
    for cfg in configs:
        for label, veh in (("16-control", vehicle), ("fins at speed", finned)):
            ship = Airship(veh, config=cfg)
            try:
                for V in speeds_ft_s:
                    if label != "16-control" and V < fin_speed_ft_s:
                        continue
                    free = ("fin_elevator", "fin_rudder") if label != "16-control" else ()
                    try:
                        op = trim(ship, speed=V * units.FT, free_controls=free)
                    except TrimError as e:
                        if failed is not None:
                            failed[f"{cfg} {label} {V:g} ft/s"] = str(e)
                        continue
                    points.append(selection_point(ship, op, label))
            finally:
                ship.close()
    return points


def selection_table(points) -> list[dict]:
    """Rows in paper units of :func:`mixing_selection`'s points: each command's margin each
    way as the acceleration it still gives (ft/s^2 for surge, sway, heave; deg/s^2 for
    roll, pitch, yaw) and the control that saturates first."""
    from hla_mj.core import units
    rows = []
    for p in points:
        r = {"config": p.config, "mixer": p.mixer, "speed_ft_s": round(p.speed / units.FT, 1),
             "power_hp": round(p.power / units.HP, 1),
             "pitch_command_deg": round(float(p.commands[4] / units.DEG), 3),
             "elevator_deg": round(float(p.fins[0] / units.DEG), 3),
             "tightest": p.tightest, "tightest_margin_deg": round(p.tightest_margin / units.DEG, 2)}
        for k, c in enumerate(COMMANDS):
            scale = 1.0 / units.FT if k < 3 else 1.0 / units.DEG
            unit = "ft_s2" if k < 3 else "deg_s2"
            for j, side in enumerate(("+", "-")):
                r[f"{c}{side}_{unit}"] = round(float(p.margin[k, j] * p.accel[k] * scale), 4)
                r[f"{c}{side}_saturates"] = p.which[k][j]
        rows.append(r)
    return rows
