"""Stage 1a, forces: pure, vectorized force models of the airship's
components, the mixer box that turns six commands into 16 controls, and the
apparent-mass (Kirchhoff) terms (JSBSim's ``models/``: aerodynamics,
buoyant forces, propulsion).

Takes in: parameter objects (SI, each read from its own vehicle-file table)
and arrays of velocities relative to the air, rates and controls.
Gives out: body-axis forces and moments (N, N m). May import: :mod:`hla_mj.core`.

This stage holds the physics. Each model is written once, as a scalar numba function
of one state (``hull_loads``, ``tail_panel_loads``, ``rotor_loads``,
``propeller_loads``, ``payload_loads``, ``flat_plate_drag_at``, ``kirchhoff_loads``,
``cable_tension_at``, ``mix_at``) on its parameters' record (``HULL``, ``ROTOR``, ...:
numpy structured dtypes derived from the parameter dataclasses by name,
:mod:`hla_mj.core.compiled`), with its source in the module docstring. The compiled
step (:mod:`hla_mj.simulation.kernel`) inlines exactly these functions; every Python
caller uses them through the batch wrappers (``hull_forces``, ``rotor_forces``, ...),
functions of arrays with arbitrary leading batch dimensions (one vehicle, four rotors,
N vehicles ...), SI units, body axes x forward, y right, z down. None touches MuJoCo:
:mod:`hla_mj.simulation` is the glue that feeds them each step.

==============  ==============================================  =====================
module          effect                                          owner of
==============  ==============================================  =====================
hull            viscous hull aerodynamics                       axial drag, cross flow,
                                                                damping, stall regimes
tail            vee-tail panels                                 panel lift and drag
rotor           LPU rotors (blade element / momentum)           thrust, H, Y, hub
                                                                moments, torque, flapping
propeller       LPU propellers                                  thrust, torque
parasite        LPUs, outriggers, car (flat-plate area)         their drag
payload         container aerodynamics                          payload loads
cable           sling cables (tension only while taut)          cable tension
==============  ==============================================  =====================

Inviscid added-mass (Kirchhoff) terms, including the Munk moment, belong to
:mod:`hla_mj.forces.added_mass`; buoyancy and gravity to :mod:`hla_mj.simulation.airship` and
MuJoCo.
"""
from __future__ import annotations

from typing import Any, Mapping

__all__ = ["components_from_toml"]


def components_from_toml(raw: Mapping[str, Any]) -> dict:
    """Parse every force-model table of a vehicle TOML with its own reader.

    Returns a dict with keys ``hull``, ``tail``, ``rotor``, ``propeller``,
    ``payload``, ``interference``: the models' frozen parameter objects (SI).
    """
    from hla_mj.core.validation import get_table
    from hla_mj.forces.hull import HullAeroParams
    from hla_mj.forces.interference import InterferenceParams
    from hla_mj.forces.payload import PayloadAeroParams
    from hla_mj.forces.propeller import PropellerParams
    from hla_mj.forces.rotor import RotorParams
    from hla_mj.forces.tail import TailParams

    return {
        "hull": HullAeroParams.from_toml(get_table(raw, "hull_aero", ""),
                                         hull_section=get_table(raw, "hull", ""),
                                         added_mass_section=get_table(raw, "added_mass", "")),
        "tail": TailParams.from_toml(get_table(raw, "tail", ""), hull_section=get_table(raw, "hull", "")),
        "rotor": RotorParams.from_toml(get_table(raw, "rotor", "")),
        "propeller": PropellerParams.from_toml(get_table(raw, "propeller", "")),
        "payload": PayloadAeroParams.from_toml(get_table(raw, "payload", "")),
        "interference": InterferenceParams.from_toml(
            get_table(raw, "interference", "") if "interference" in raw else None),
    }
