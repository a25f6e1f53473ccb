"""The parameters the paper does not give, calibrated by the scripts in ``scripts/``
against its results: one list with ranges and reasons, and its reader.
"""
from __future__ import annotations

import numpy as np

from hla_mj.paper.stages import _vehicle

__all__ = ["CALIBRATED_PARAMETERS", "calibrated_parameters", "calibrated_values"]


#: The calibrated parameters, as scripts/calibrate.py (``PARAMETERS``) and
#: scripts/calibrate_sling.py state them: (vehicle table, key, low, high, why the
#: range is plausible, script, targets). Used when the scripts are not beside the
#: package (an installed copy); a test checks that the two lists agree.
CALIBRATED_PARAMETERS = [
    ("hull", "cg_below_cv_ft", 5.0, 35.0, "keel, car and LPU outriggers below the envelope",
     "scripts/calibrate.py"),
    ("hull_aero", "separation_station", 0.7, 1.0,
     "Jones & DeLaurier separation at 0.7-0.95 L; 1.0 = the paper's form (whole-hull potential moment)",
     "scripts/calibrate.py"),
    ("tail", "efficiency", 0.5, 1.0, "fins in the wake of a fineness-2.3 stern", "scripts/calibrate.py"),
    ("lpu", "x_abs_ft", 30.0, 70.0, "fore-aft hub spacing >= one rotor diameter (56 ft)",
     "scripts/calibrate.py"),
    ("lpu", "y_abs_ft", 60.0, 95.0, "discs clear of the hull at the hub height (checked at load)",
     "scripts/calibrate.py"),
    ("lpu", "z_all_ft", 10.0, 45.0, "outriggers between the hull's equator and its bottom",
     "scripts/calibrate.py"),
    ("rotor", "solidity", 0.06, 0.10, "heavy-lift rotors 0.06-0.10 (Johnson)", "scripts/calibrate.py"),
    ("rotor", "tip_speed_ft_s", 550.0, 750.0, "heavy-lift rotors 650-740 ft/s, quiet rotors to 550",
     "scripts/calibrate.py"),
    ("rotor", "profile_drag_coefficient", 0.008, 0.012,
     "mean blade cd0: smooth modern sections 0.008, production blades of the period to 0.012 (Johnson, Prouty)",
     "scripts/calibrate.py"),
    ("vehicle_drag", "flat_plate_area_ft2", 40.0, 400.0, "LPUs, outriggers, car, hubs",
     "scripts/calibrate.py"),
    ("hull_aero", "axial_drag_coefficient", 0.015, 0.04, "bare hulls of fineness 2-4 (Hoerner)",
     "scripts/calibrate.py"),
    ("mixer", "longitudinal_crossfeed", 0.0, 1.0, "user-selected mixing ratio", "scripts/calibrate.py"),
    ("hull_aero", "crossflow_efficiency", 0.5, 1.0,
     "Allen-Perkins eta, finite cylinder at 90 deg (Hoerner)", "scripts/calibrate.py"),
    ("payload.sling", "hull_apex_x_ft", 6.0, 25.0,
     "keel hard points fore and aft of the c.v., between inside the container's length and a 40-deg "
     "longitudinal cable splay", "scripts/calibrate_sling.py"),
    ("payload.sling", "cg_drop_below_keel_ft", 15.0, 40.0,
     "payload c.g. 15-40 ft below the keel: 10-35 ft sling legs, clear of the hull and rotors",
     "scripts/calibrate_sling.py"),
    ("payload.sling", "stiffness_lb_ft", 5.0e3, 2.0e5,
     "sling legs of 20-30 ft: synthetic-fibre (nylon, polyester: ~5e3-5e4 lb/ft) to wire rope "
     "(~1e5-5e5 lb/ft); Sampath's helicopter slings lie in between", "scripts/calibrate_sling.py"),
    ("payload.sling", "damping_to_stiffness_s", 0.0, 0.08,
     "cable material damping, c/k; the paper's heave vibration zeta ~ 0.2", "scripts/calibrate_sling.py"),
]


_TARGETS = {"scripts/calibrate.py": "Table 2 lines a and b; Fig. 4 headline speeds; Fig. 5 crosswind "
                                    "capability (one parameter set for all)",
            "scripts/calibrate_sling.py": "Table 2 lines d and e; the coupled pitch mode's "
                                          "|theta_p : theta_h| (line c)"}


# ============================================================================ calibrated parameters
def calibrated_parameters(vehicle=None) -> tuple[list[dict], str]:
    """The calibrated parameters, their values in the vehicle file, ranges and sources.

    :data:`CALIBRATED_PARAMETERS` is the one list: ``scripts/calibrate.py`` and
    ``scripts/calibrate_sling.py`` take their ``PARAMETERS`` from it, and the
    values come from the vehicle file (:func:`calibrated_values`).

    Returns
    -------
    rows : list of dict
        ``parameter`` (table.key), ``value``, ``low``, ``high``, ``why``,
        ``script``, ``targets``, ``in_range``.
    source : str
        Where the list came from.
    """
    v = vehicle if vehicle is not None else _vehicle(None)
    vals = calibrated_values(v)
    rows = [_cal_row(f"{table}.{key}", vals[f"{table}.{key}"], lo, hi, why, script)
            for table, key, lo, hi, why, script in CALIBRATED_PARAMETERS]
    return rows, ("hla_mj.paper.calibration.CALIBRATED_PARAMETERS (the list scripts/calibrate.py and "
                  "scripts/calibrate_sling.py fit)")


def _cal_row(name, val, lo, hi, why, script) -> dict:
    return {"parameter": name, "value": val, "low": lo, "high": hi, "why": why, "script": script,
            "targets": _TARGETS[script],
            "in_range": None if val is None else bool(lo - 1e-12 <= val <= hi + 1e-12)}


def calibrated_values(v) -> dict:
    """The vehicle file's value of each calibrated parameter, ``"table.key"`` -> value
    (paper units; the LPU and sling entries are the symmetric layout's one number)."""
    t = v.toml
    s = t["payload"]["sling"]
    zh = float(np.mean(s["hull_points_z_ft"]))
    out = {"lpu.x_abs_ft": abs(t["lpu"]["x_ft"][0]), "lpu.y_abs_ft": abs(t["lpu"]["y_ft"][0]),
           "lpu.z_all_ft": float(t["lpu"]["z_ft"][0]),
           "payload.sling.hull_apex_x_ft": float(np.mean(np.abs(s["hull_points_x_ft"]))),
           "payload.sling.cg_drop_below_keel_ft": float(t["payload"]["cg_z_ft"]) - zh,
           "payload.sling.stiffness_lb_ft": float(s["stiffness_lb_ft"]),
           "payload.sling.damping_to_stiffness_s": float(s["damping_lb_s_ft"]) / float(s["stiffness_lb_ft"])}
    for table, key, *_ in CALIBRATED_PARAMETERS:
        if f"{table}.{key}" not in out:
            out[f"{table}.{key}"] = float(t[table][key])
    return out
