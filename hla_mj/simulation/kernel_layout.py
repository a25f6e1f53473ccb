"""The records the compiled step shares with Python (MuJoCo glue): one vehicle's
parameters (:data:`VEHICLE`, the *block*), the outputs it writes to ``mjData.userdata``
(:data:`OUTPUT`) and its scratch on MuJoCo's stack (:data:`SCRATCH`).

Every field is declared here once, by name; the force and wind models' own records
(:data:`~hla_mj.forces.hull.HULL`, :data:`~hla_mj.forces.rotor.ROTOR`, ...,
:data:`~hla_mj.atmosphere.field.WIND`) are declared by their modules, from their
parameter dataclasses, and nest in :data:`VEHICLE` unchanged. The memory layout (byte
offsets) is numpy's for these dtypes: no slot is numbered by hand.
"""
from __future__ import annotations

import numpy as np
from numba import from_dtype

from hla_mj.atmosphere.field import MAX_DISTURBANCES, WIND
from hla_mj.forces.drive_train import DRIVE_TRAIN, N_STATES
from hla_mj.forces.hull import HULL, MAX_STRIPS
from hla_mj.forces.hull_stations import COMPONENTS, HULL_STATIONS, MAX_BAYS, MAX_CUTS
from hla_mj.forces.mixer import MIXER
from hla_mj.forces.payload import PAYLOAD
from hla_mj.forces.propeller import PROPELLER, PROPELLER_OUT
from hla_mj.forces.rotor import ROTOR, ROTOR_OUT, TPP_STATE_NAMES
from hla_mj.forces.rotor_wake import WAKE
from hla_mj.forces.tail import TAIL

__all__ = ["MAX_ACT", "N_CTRL", "CTRL_FIN", "CTRL_ROTOR_SPEED", "CTRL_PROPELLER_SPEED", "VEHICLE", "OUTPUT", "SCRATCH",
           "USERDATA_SIZE", "MAX_POINTS", "N_WORK", "W_PAYLOAD", "W_SLING", "MAX_NV", "MAX_CABLES", "DATA_FIELDS", "N_PATCHED", "VEHICLE_T",
           "OUTPUT_T", "SCRATCH_T"]

_f8, _i8 = np.float64, np.int64
#: ``ctrl`` channels (hla_mj.vehicle.mjcf.CTRL_NAMES): 6 commands, 16 direct controls, 6
#: gusts, then the fin commands (from CTRL_FIN) and the rotor and propeller speeds above
#: rated (from CTRL_ROTOR_SPEED, CTRL_PROPELLER_SPEED; issue 27).
N_CTRL, CTRL_FIN, CTRL_ROTOR_SPEED, CTRL_PROPELLER_SPEED = 39, 28, 31, 35
#: MuJoCo activations the step handles at most: the drive trains' states, then the rotors'
#: flapping states (hla_mj.forces.drive_train.STATE_NAMES, hla_mj.forces.rotor.TPP_STATE_NAMES).
MAX_ACT = N_STATES + len(TPP_STATE_NAMES)
#: Component points at most: hull c.v., two tail panels, four rotor and four propeller
#: hubs, the rigid payload (hla_mj.simulation.points), and the slung payload's c.g.
MAX_POINTS = 13
#: The components whose load power and work the step integrates (hla_mj.simulation.work):
#: the component points (their rows of MAX_POINTS but the last), a slung container's own
#: loads and the sling cables.
N_WORK = MAX_POINTS + 1
W_PAYLOAD, W_SLING = MAX_POINTS - 1, MAX_POINTS
#: Degrees of freedom and sling cables the compiled step handles at most.
MAX_NV, MAX_CABLES = 32, 4
#: Entries of the hull's 6 x 6 mass-matrix block the apparent mass fills: its lower
#: triangle (hla_mj.simulation.apparent_mass.PATCHED).
N_PATCHED = 21
#: The ``mjData`` arrays the step reads, found once per vehicle (byte offsets of their
#: pointers in the struct; ``time`` the offset of the double itself).
DATA_FIELDS = ("qvel", "xmat", "xpos", "ctrl", "time", "qfrc_passive", "M", "ten_length",
               "ten_velocity", "ten_J", "userdata", "qfrc_bias", "act")

#: One vehicle's parameters: MuJoCo's sizes and indices (set-up), the switches, the
#: vehicle's own constants and each model's record.
VEHICLE = np.dtype([
    ("data_offset", np.dtype([(f, _i8) for f in DATA_FIELDS])),
    ("nv", _i8), ("nbody", _i8), ("ntendon", _i8), ("nM", _i8),
    # d.M's indices of the hull-block entries the apparent mass fills
    # (hla_mj.simulation.apparent_mass.PATCHED); 1 if mj_projectConstraint must run again
    ("M_index", _i8, N_PATCHED), ("M_project", _i8),
    ("hull_id", _i8), ("hull_free", _i8), ("hull_dof", _i8),
    ("payload_id", _i8), ("payload_free", _i8), ("payload_dof", _i8), ("rigid_payload", _i8),
    ("n_points", _i8), ("n_cables", _i8), ("cable_id", _i8, MAX_CABLES),
    # switches (Airship.enable, payload_aero; 0 after Airship.release_sling)
    ("aero_on", _f8), ("rotors_on", _f8), ("buoyancy_on", _f8), ("added_mass_on", _f8),
    ("payload_aero_on", _f8), ("sling_attached", _f8),
    # the vehicle: air density, static lifts (N), LPU flat-plate drag area (m^2, each)
    ("rho", _f8), ("static_lift", _f8), ("payload_static_lift", _f8), ("lpu_drag_area", _f8),
    # points (hull FLU axes from the c.v., m): where each load acts, whose velocity it sees
    ("r_flu", _f8, (MAX_POINTS, 3)), ("r_vel_flu", _f8, (MAX_POINTS, 3)),
    # each point's wind group (hla_mj.atmosphere.wind.GROUPS index)
    ("point_group", _f8, MAX_POINTS),
    ("R_fixed", _f8, (3, 3)),                 # the hull's attitude when it has no joint
    # the apparent mass about the c.v. (paper body axes, u v w p q r; SI) the hull's joint
    # carries in MuJoCo's mass matrix, with its frame and Kirchhoff velocity terms
    # ([added_mass] coupling: hla_mj.vehicle.apparent_mass.ApparentMass.in_step)
    ("added_mass", _f8, (6, 6)),
    # a free (slung) container's own apparent mass about its c.g. (its paper axes), on its
    # free joint: d.M's indices of its block, 1 if on
    ("payload_added_mass", _f8, (6, 6)), ("payload_M_index", _i8, N_PATCHED),
    ("payload_added_mass_on", _i8),
    # the tail plates whose own Kirchhoff couple the step removes when the aerodynamics are
    # on (their lift carries it; ApparentMass.tail_plates_in_step): normal apparent mass
    # (kg), normal, mid-chord point from the c.v. (m; paper body axes); 1.0 if on
    ("tail_plate_mass", _f8, 2), ("tail_plate_normal", _f8, (2, 3)),
    ("tail_plate_point", _f8, (2, 3)), ("tail_plate_couple_removed", _f8),
    ("rotor_direction", _f8, 4), ("propeller_direction", _f8, 4),
    ("R_payload_hull", _f8, (3, 3)),          # rigid payload axes -> hull (FRD)
    ("cable_rest_length", _f8, MAX_CABLES), ("cable_stiffness", _f8, MAX_CABLES),
    ("cable_damping", _f8, MAX_CABLES),
    # wind at the points from disturbances evaluated in Python (the Python route only)
    ("extra_wind_on", _f8), ("extra_wind_e", _f8, (MAX_POINTS, 3)),
    # interference ([interference] hull_flow): the hull's potential flow at each point, the
    # 3x3 matrix G (paper axes) adding G v_rel_cv to the point's velocity relative to the air
    ("hull_flow_on", _f8), ("hull_flow_G", _f8, (MAX_POINTS, 3, 3)),
    # interference ([interference] rotor_wake): the rotor wakes' download elements
    # (hla_mj.forces.rotor_wake.WAKE) and the switch
    ("rotor_wake_on", _f8), ("wake", WAKE),
    # interference ([interference] container_wake): the wakes' velocity at the container
    ("container_wake_on", _f8),
    # the models
    ("hull", HULL), ("tail", TAIL), ("rotor", ROTOR), ("propeller", PROPELLER),
    ("payload", PAYLOAD), ("mixer", MIXER), ("wind", WIND),
    ("hull_stations", HULL_STATIONS),
    # the LPUs' drive trains ([drive_train]; hla_mj.forces.drive_train): speed range, and
    # when enabled the speeds and governors as states (mjData.act)
    ("drive_train", DRIVE_TRAIN),
    # the activations: how many (0 without the drive train and the flapping states), and the
    # first of the flapping states ([rotor] flapping = "first-order"; after the drive train's)
    ("n_act", _i8), ("tpp_offset", _i8),
    # the integrator (hla_mj.simulation.work.integrate_work): the model's time step (s), 1.0
    # for RK4's four stages (0.0: a one-stage integrator)
    ("timestep", _f8), ("rk4_stages", _f8),
], align=True)

#: The outputs of one evaluation, in ``mjData.userdata`` (so every ``MjData``, and each
#: ``mujoco.rollout`` thread, has its own): the loads the recorder reads.
OUTPUT = np.dtype([
    ("v_rel_b", _f8, (12, 3)), ("force_b", _f8, (12, 3)), ("moment_b", _f8, (12, 3)),
    ("controls", _f8, 16), ("clipped", _f8, 16),
    ("rotor", ROTOR_OUT, 4), ("propeller", PROPELLER_OUT, 4),
    ("cable_tension", _f8, MAX_CABLES), ("payload_force_b", _f8, 3),
    ("payload_moment_b", _f8, 3), ("buoyancy", _f8),
    # wind_report[0]: 0 ok, 1 turbulence asked beyond the generated field, 2 before its
    # start; wind_report[1 + k]: the highest grid row disturbance k was asked for
    ("wind_report", _f8, 1 + MAX_DISTURBANCES),
    ("calls", _f8),
    # the hull's mass-matrix entries as the step last patched them (M + A;
    # hla_mj.simulation.apparent_mass): equal bit for bit, d.M already holds the apparent mass
    ("M_patched", _f8, N_PATCHED),
    # the same for the free container's block
    ("payload_M_patched", _f8, N_PATCHED),
    # the hull's structural loads (hla_mj.forces.hull_stations; while hull_stations.on): each
    # strip's cross-flow force (y, z), the running loads (component, cut, N V_y V_z T M_y M_z),
    # the hull's spread aerodynamic rest per bay, and the accelerations and apparent-mass
    # reaction they used (a_cv, alpha, -A a force, moment)
    ("hull_strips", _f8, (MAX_STRIPS, 2)), ("hull_stations", _f8, (len(COMPONENTS), MAX_CUTS, 6)),
    ("hull_bays", _f8, (MAX_BAYS, 3)), ("hull_relief", _f8, 12),
    # the mechanical energy by component, J (kernel.mechanical_energies; with the station loads)
    ("energy", _f8, 9),
    # [interference] rotor_wake: each rotor's wake download on the hull's top and the LPUs'
    # structure, N (down), and the wake velocity (down, m/s) at each point it reaches
    ("wake_download", _f8, 4), ("wake_velocity", _f8, 12),
    # the other 11 control points as applied (direct + mixed; issue 27): fin commands
    # (rad), rotor speeds, propeller speeds above rated (rad/s) (forces.mixer.mix_extra_at)
    ("extra_controls", _f8, 11),
    # [drive_train] enabled: the rates of its states (mjData.act, hla_mj.forces.drive_train
    # STATE_NAMES; MuJoCo's mjcb_act_dyn returns them), each shaft's speed (rad/s) and engine
    # torque (N m; rotors 0-3, propellers 4-7), each engine's power (W)
    ("act_dot", _f8, MAX_ACT), ("shaft_speed", _f8, 8), ("engine_torque", _f8, 8),
    ("engine_power", _f8, 4),
    # [interference] container_wake: the wakes' velocity (down the hull's z, m/s) at the
    # container's c.g.
    ("payload_wake_velocity", _f8),
    # [rotor] flapping = "first-order": each rotor's quasi-static TPP tilt (forward, right,
    # rad), which its state lags (hla_mj.forces.rotor.tpp_state_loads)
    ("tpp_quasi_static", _f8, 8),
    # each component's load power (W) and its work (J) since the run's start, and the last
    # four evaluations' times and powers the work's quadrature uses (hla_mj.simulation.work)
    ("load_power", _f8, N_WORK), ("work", _f8, N_WORK), ("work_times", _f8, 4),
    ("work_powers", _f8, (4, N_WORK)),
    # the power of the hull's and the slung container's apparent-mass frame terms at their
    # inertial velocities (W): the apparent mass's kinetic energy's rate that MuJoCo's mass
    # matrix leaves out, part of the hull's and container's load power, not of their work
    ("apparent_mass_power", _f8, 2),
])
#: Doubles of ``mjData.userdata`` the outputs take.
USERDATA_SIZE = OUTPUT.itemsize // 8
assert OUTPUT.itemsize == 8 * USERDATA_SIZE and all(
    OUTPUT.fields[n][0].base.kind in "fV" for n in OUTPUT.names)

#: The step's scratch (on MuJoCo's stack in the compiled callback).
SCRATCH = np.dtype([
    ("qf", _f8, MAX_NV), ("pts", _f8, (MAX_POINTS, 3)), ("wind", _f8, (MAX_POINTS, 3)),
    ("ref", _f8, (4, 3)), ("val", _f8, 3), ("samp", _f8, 4), ("f3", _f8, 3), ("m3", _f8, 3),
    ("R", _f8, (3, 3)), ("Rn", _f8, (3, 3)), ("c", _f8, 3), ("A", _f8, N_PATCHED), ("Rp", _f8, (3, 3)),
    ("commands", _f8, 6), ("direct", _f8, 16),
    ("st_M", _f8, (6, 6)), ("st_x", _f8, 12), ("st_v", _f8, (8, 3)), ("st_cab", _f8, (MAX_CABLES, 3)),
    ("st_J", _f8, (3, 3)), ("st_r", _f8, (MAX_POINTS, 3)),
    ("speed_ratio", _f8, 8), ("q_load", _f8, 8), ("dt_work", _f8, (7, 2)),
    ("wake_ay", _f8, 6), ("wake_az", _f8, 6), ("am_f", _f8, 3), ("am_m", _f8, 3),
])

VEHICLE_T, OUTPUT_T, SCRATCH_T = from_dtype(VEHICLE), from_dtype(OUTPUT), from_dtype(SCRATCH)


# ---------------------------------------------------------------------------- flat views
def userdata_index(*path) -> int:
    """The index in ``mjData.userdata`` (doubles) of an :data:`OUTPUT` field, derived from
    the declaration: ``userdata_index("force_b")`` its first element,
    ``userdata_index("rotor", 2, "power")`` rotor 2's power. For compiled code that reads
    the userdata as a flat array (the run loop)."""
    dt, off = OUTPUT, 0
    i = 0
    while i < len(path):
        name = path[i]
        sub, o = dt.fields[name][:2]
        off += o
        i += 1
        if sub.subdtype is not None and i < len(path) and isinstance(path[i], int):
            base, _ = sub.subdtype
            off += path[i] * base.itemsize
            sub = base
            i += 1
        dt = sub.base if sub.subdtype is not None else sub
    return off // 8


#: Flat userdata indices of the loads (derived from :data:`OUTPUT`; see :func:`userdata_index`).
U_VREL, U_FORCE, U_MOMENT = userdata_index("v_rel_b"), userdata_index("force_b"), userdata_index("moment_b")
U_CONTROLS, U_CLIPPED = userdata_index("controls"), userdata_index("clipped")
U_CABLE_T, U_BUOY = userdata_index("cable_tension"), userdata_index("buoyancy")
U_PAY_F, U_PAY_M = userdata_index("payload_force_b"), userdata_index("payload_moment_b")
U_STATUS = userdata_index("wind_report")
U_GRID_TOP = U_STATUS + 1
#: A rotor's and a propeller's output records: first index and stride (doubles).
U_ROT, U_ROT_STRIDE = userdata_index("rotor"), ROTOR_OUT.itemsize // 8
U_PROP, U_PROP_STRIDE = userdata_index("propeller"), PROPELLER_OUT.itemsize // 8
#: The drive train's state rates (mjcb_act_dyn reads them here: actuator ``N_CTRL + k``'s).
U_ACT_DOT = userdata_index("act_dot")
