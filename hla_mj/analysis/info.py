"""``hla-mj info``: the vehicle's properties as the model holds them.

Every number is read from the compiled MuJoCo model or computed by hla_mj's
models from the vehicle definition; units are the paper's and every key
names its unit.
"""
from __future__ import annotations

import numpy as np

from hla_mj.core import units
from hla_mj.simulation.airship import Airship
from hla_mj.vehicle.apparent_mass import apparent_mass_report
from hla_mj.vehicle.definition import Vehicle, load_vehicle

__all__ = ["vehicle_info"]


def vehicle_info(vehicle: Vehicle | None = None, config: str = "unloaded", *,
                 performance: bool = True) -> dict:
    """Properties of a vehicle configuration in paper units.

    Positions are body axes (x forward, y right, z down) from the hull nose
    on the hull axis (the nose is x = 0; the c.v. at x = -L/2).

    Returns
    -------
    dict
        ``weight_lb``, ``buoyancy_lb``, ``buoyancy_ratio``, ``cg_ft``,
        ``cv_ft``, ``inertia_slug_ft2`` (3x3 about the c.g.), ``apparent_mass`` (each body's
        6 x 6 about the c.v. and their total), ``added_mass`` (the hull's diagonal),
        ``mujoco_density``; for the slung configurations ``sling``; with a
        payload ``payload_aero`` (container size and coefficients); with
        ``performance`` (free hull only) ``hover_power_hp`` (total and per
        LPU, from a hover trim) and ``control_effectiveness`` (six commands x
        six body accelerations at hover and at 44 ft/s), both None with a
        ``performance_note`` saying why when a trim is beyond the control limits; moored: ``mooring`` (the
        mast and coupling, instead of the performance figures).
    """
    v = vehicle if vehicle is not None else load_vehicle()
    ship = Airship(v, config)
    try:
        out = _info(ship)
        if ship.mooring is not None:
            mo = ship.mooring
            out["mooring"] = {"mast_height_ft": mo.mast_height / units.FT,
                              "fitting_ft": (mo.fitting_b / units.FT).tolist(), "fitting_type": mo.fitting_type,
                              "weak_link_break_load_lb": mo.break_load / units.LBF,
                              "heaviness_lb": mo.heaviness / units.LBF, "lpus": mo.lpus,
                              "static_lift_lb": ship.static_lift / units.LBF,
                              "file": str(mo.path) if mo.path else None}
        elif performance and ship.hull_free:
            from hla_mj.analysis.trim import TrimError
            try:
                out.update(_performance_info(ship))
            except TrimError as e:
                # The vehicle's own figures stand; a ship that cannot hover within its
                # control limits (a light hull lifting more than it weighs) says why.
                out["hover_power_hp"] = None
                out["control_effectiveness"] = None
                out["performance_note"] = f"no trim for the hover and 44 ft/s figures: {e}"
        return out
    finally:
        ship.close()


def _performance_info(ship: Airship) -> dict:
    from hla_mj.analysis.effectiveness import control_effectiveness, effectiveness_summary
    from hla_mj.analysis.trim import trim
    hp = 1.0 / units.HP
    ship.payload_aero = False        # as the paper's performance trims
    hover = trim(ship, speed=0.0)
    rated = ship.vehicle.lpu.engine_power
    out = {"hover_power_hp": {
        "total": hover.total_power * hp,
        **{f"lpu{i + 1}": float(p * hp) for i, p in enumerate(hover.power)},
        "rotor_total": float(hover.rotor_power.sum() * hp),
        "propeller_total": float(hover.propeller_power.sum() * hp),
        "engine_rating_each": rated * hp,
        "margin_each": [float((rated - p) * hp) for p in hover.power],
        "total_available": ship.vehicle.lpu.total_power_available * hp,
    }}
    eff = {}
    for label, op in (("hover", hover), ("44_ft_s", trim(ship, speed=44.0 * units.FT))):
        op.apply(ship)
        eff[label] = effectiveness_summary(*control_effectiveness(ship))
    out["control_effectiveness"] = eff
    ship.payload_aero = True
    return out


def _info(ship: Airship) -> dict:
    v, m = ship.vehicle, ship.model
    mp = ship.mass_properties()
    nose = np.array([0.5 * v.hull_length, 0.0, 0.0])
    mass_total = mp["mass"]
    if ship.payload_free:
        mass_total += float(m.body_mass[ship.payload_id])
    # Weights as Table 1 gives them: the gas inside the envelope included, against the
    # displaced air's weight (weight minus buoyancy is the static heaviness); the gas is
    # part of the inertia below too.
    weight_lb = v.reported_weight(mass_total) / units.LBF
    buoy_lb = v.reported_buoyancy / units.LBF
    am = v.added_mass
    out = {
        "vehicle": v.name,
        "config": ship.config,
        "reference": "hull nose on the hull axis; body axes x forward, y right, z down; weights, c.g. and "
                     "inertia include the gas inside the envelope, buoyancy_lb is the displaced air's weight; "
                     "hull and buoyancy: the vehicle file's values by its names (hla-mj vehicle show)",
        "weight_lb": weight_lb,
        "vehicle_weight_lb": v.reported_weight(mp["mass"]) / units.LBF,
        "lifting_gas_slug": v.gas_mass / units.SLUG,
        "lifting_gas_weight_lb": v.gas_weight / units.LBF,     # derived: volume, gas density, fill
        "displaced_air_weight_lb": v.displaced_air_weight / units.LBF,
        "gross_lift_lb": v.buoyancy / units.LBF,             # displaced air less the gas
        "inertial_mass_slug": mass_total / units.SLUG,
        "buoyancy_lb": buoy_lb,
        "buoyancy_ratio": buoy_lb / weight_lb,
        "static_heaviness_lb": weight_lb - buoy_lb,
        "cg_ft": ((mp["cg_b"] - nose) / units.FT).tolist(),
        "cv_ft": ((-nose) / units.FT).tolist(),
        "cv_above_cg_ft": float(mp["cg_b"][2] / units.FT),
        "inertia_slug_ft2": (mp["inertia_b"] / units.SLUG_FT2).tolist(),
        "hull": {
            "length_ft": v.hull_length / units.FT,
            "diameter_ft": v.hull_diameter / units.FT,
            "volume_ft3": v.hull_volume / units.FT3,
            "structure_weight_lb": float(v.toml["hull"]["structure_weight_lb"]),
            "systems_weight_lb": float(v.toml["hull"].get("systems_weight_lb", 0.0)),
        },
        "buoyancy": {
            "gas_density_slug_ft3": float(v.toml["buoyancy"]["gas_density_slug_ft3"]),
            "gas_fill_fraction": float(v.toml["buoyancy"]["gas_fill_fraction"]),
        },
        "apparent_mass": apparent_mass_report(v.components["apparent_mass"], ship.apparent_mass_matrix(),
                                              ship.rigid_payload),
        "added_mass": {
            "method": am["method"],
            "k1": am["k1"], "k2": am["k2"], "k_prime": am["k_prime"],
            "m11_slug": am["m11"] / units.SLUG, "m22_slug": am["m22"] / units.SLUG,
            "m33_slug": am["m33"] / units.SLUG,
            "i55_slug_ft2": am["i55"] / units.SLUG_FT2, "i66_slug_ft2": am["i66"] / units.SLUG_FT2,
            "transverse_to_vehicle_mass": am["m22"] / mp["mass"],
        },
        "mujoco_density": float(m.opt.density),
        "mujoco": {"nbody": int(m.nbody), "nv": int(m.nv), "nu": int(m.nu),
                   "ntendon": int(m.ntendon), "timestep_s": float(m.opt.timestep),
                   "integrator": v.integrator},
    }
    if v.file_warnings:
        out["vehicle_file_warnings"] = v.file_warnings
    if ship.payload_free:
        sl = v.payload.sling
        out["sling"] = {
            "cables": list(sl.names),
            "hull_points_ft": ((sl.hull_points_b - nose) / units.FT).tolist(),
            "payload_points_ft": (sl.payload_points_p / units.FT).tolist(),
            "payload_points_reference": "payload axes from the payload c.g.",
            "stiffness_lb_ft": sl.stiffness / units.LBF_FT,
            "damping_lb_s_ft": sl.damping / units.LBF_S_FT,
            "rest_length_ft": (sl.rest_length / units.FT).tolist(),
            "static_tension_lb": (sl.static_tension / units.LBF).tolist(),
            "payload_weight_lb": v.payload.mass * v.g / units.LBF,
            "payload_pitch_deg": v.payload.pitch / units.DEG,
        }
        # issue 6 (additive): the hanging pose and the sling's closed forms (hla_mj.analysis.sling)
        from hla_mj.analysis.sling import closed_forms
        out["sling"]["payload_cg_ft"] = ((v.payload.cg_b - nose) / units.FT).tolist()
        out["sling"]["damping_to_stiffness_s"] = sl.damping / sl.stiffness
        out["sling"]["closed_forms"] = closed_forms(v)
    if ship.payload_free or ship.rigid_payload:
        pa = v.components["payload"]
        out["payload_aero"] = {
            "size_ft": (np.array([pa.length, pa.width, pa.height]) / units.FT).tolist(),
            "axial_drag_coefficient": pa.cd_axial, "side_drag_coefficient": pa.cd_side,
            "vertical_drag_coefficient": pa.cd_vertical,
            "transverse_force_slope_per_rad": pa.transverse_slope,
            "transverse_force_limit_deg": float(np.degrees(np.arcsin(pa.transverse_limit))),
            "end_face_area_ft2": pa.width * pa.height / units.FT ** 2,
        }
    return out
