"""Vehicle definition: load, validate and convert a vehicle TOML file.

A vehicle file (``models/<vehicle>/vehicle.toml``) holds every parameter in
the paper's units with the unit in the key. :func:`load_vehicle` reads it,
checks every field (a missing, non-numeric, non-finite or out-of-range value
raises :class:`~hla_mj.core.validation.ParameterError` naming the field and the
accepted range), converts to SI once, and derives what follows from it
(buoyancy, added mass, cable rest lengths). Positions are body axes of the
paper (x forward, y right, z down) measured from the hull centre of volume.
"""
from __future__ import annotations

import copy
import math
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.geometry import hull_volume
from hla_mj.core.validation import (
    CheckedTable,
    ParameterError,
    check_file_name,
    check_structure,
    get_bool,
    get_float,
    get_int,
    get_str,
    get_table,
    get_vec,
)
from hla_mj.forces.apparent_mass_shape import read_meridian
from hla_mj.forces.mixer import MixerParams
from hla_mj.vehicle.apparent_mass import COUPLINGS as AM_COUPLINGS
from hla_mj.vehicle.apparent_mass import METHODS as AM_METHODS
from hla_mj.vehicle.apparent_mass import TAIL_MUNK_COUPLES as AM_TAIL_MUNK
from hla_mj.vehicle.apparent_mass import apparent_mass_from_definition, hull_apparent_mass

__all__ = ["CONFIGURATIONS", "Vehicle", "VehicleFileWarning", "PayloadDef", "SlingDef", "LPUDef", "load_vehicle",
           "default_vehicle_path", "models_dir"]

CONFIGURATIONS = ("unloaded", "loaded", "slung", "payload-only", "moored")


def models_dir() -> Path:
    """Folder of the built-in vehicle models (installed as ``hla_mj.models``)."""
    try:
        p = Path(str(resources.files("hla_mj.models")))
        if (p / "bqr" / "vehicle.toml").exists():
            return p
    except ModuleNotFoundError:  # running from a source tree without install
        pass
    return Path(__file__).resolve().parents[2] / "models"   # the source tree's top-level models/


def default_vehicle_path() -> Path:
    """The built-in example vehicle (the paper's BQR)."""
    return models_dir() / "bqr" / "vehicle.toml"


@dataclass(frozen=True)
class LPUDef:
    """The four lift-propulsion units (SI, body axes from the c.v.)."""
    mass: float                       #: kg, each
    cg_b: np.ndarray                  #: (4, 3) m, LPU c.g.
    inertia: float                    #: kg m^2, each, about its c.g. (isotropic)
    rotor_hub_b: np.ndarray           #: (4, 3) m
    prop_hub_b: np.ndarray            #: (4, 3) m
    rotor_direction: np.ndarray       #: (4,) +1 counter-clockwise from above
    prop_direction: np.ndarray        #: (4,) +1 clockwise from behind
    engine_power: float               #: W, each
    total_power_available: float      #: W


@dataclass(frozen=True)
class SlingDef:
    """Cables between hull and payload (SI)."""
    names: tuple
    hull_points_b: np.ndarray         #: (4, 3) m, hull axes from the c.v.
    payload_points_p: np.ndarray      #: (4, 3) m, payload axes from its c.g.
    stiffness: float                  #: N/m, each cable
    damping: float                    #: N s/m, each cable
    rest_length: np.ndarray           #: (4,) m, unstretched lengths (derived)
    static_tension: np.ndarray        #: (4,) N at the nominal hanging pose (derived)
    break_load: float = float("inf")  #: N, each cable (the weak link of a hook-up)


@dataclass(frozen=True)
class PayloadDef:
    """The slung cargo container (SI)."""
    mass: float                       #: kg
    size: np.ndarray                  #: (3,) m, length, width, height
    inertia: np.ndarray               #: (3,) kg m^2, principal, uniform box
    cg_b: np.ndarray                  #: (3,) m, c.g. of the hanging pose in hull axes from the c.v.
    pitch: float                      #: rad, nominal (negative = nose down)
    aero: Mapping[str, Any]
    sling: SlingDef


@dataclass(frozen=True)
class Vehicle:
    """A validated vehicle definition in SI units.

    Attributes
    ----------
    path : Path
        The TOML file it came from.
    toml : dict
        The raw tables (paper units), for component models' own readers.
    rho : float
        Air density, kg/m^3.
    g : float
        Gravity, m/s^2.
    hull_length, hull_diameter, hull_volume : float
        m, m, m^3.
    hull_mass : float
        kg: ``hull.structure_weight_lb`` and ``hull.systems_weight_lb``; the lifting gas
        is not in it (its mass, ``gas_mass``, follows from volume, gas density and fill).
    hull_cg_b : ndarray (3,)
        Hull structure c.g. from the c.v., m.
    hull_inertia : ndarray (3,)
        Principal moments of the hull structure about its c.g., kg m^2.
    buoyancy : float
        Gross static lift (displaced air minus gas), N, acting at the c.v.
    gas_mass : float
        Mass of the gas inside the envelope, kg: part of the hull's inertia.
    displaced_air_weight : float
        Weight of the air the hull displaces, N: the force applied at the c.v.
        (with gravity on the gas mass it nets the gross lift).
    added_mass : dict
        The hull's, from :func:`hla_mj.vehicle.apparent_mass.hull_apparent_mass` (SI):
        ``matrix`` (6 x 6 about the c.v.), its ``diag``, ``method``, k1, k2, k'.
        ``components["apparent_mass"]`` holds every body's
        (:class:`~hla_mj.vehicle.apparent_mass.ApparentMass`).
    lpu : LPUDef
    payload : PayloadDef
    mixer : MixerParams
    timestep : float
        s.
    integrator : str
    """
    path: Path
    toml: Mapping[str, Any]
    rho: float
    g: float
    hull_length: float
    hull_diameter: float
    hull_volume: float
    hull_profile_exponent: float
    hull_mass: float
    hull_cg_b: np.ndarray
    hull_inertia: np.ndarray
    gas_density: float
    buoyancy: float
    gas_mass: float
    displaced_air_weight: float
    added_mass: Mapping[str, Any]
    vehicle_drag_area: float
    lpu: LPUDef
    payload: PayloadDef
    mixer: MixerParams
    timestep: float
    integrator: str
    components: Mapping[str, Any] = field(default_factory=dict)
    #: ``{dotted key: "given" | "inherited" | "derived: <how>"}`` for every value of
    #: :attr:`toml` (:mod:`hla_mj.vehicle.derive`; ``hla-mj vehicle show``).
    provenance: Mapping[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.toml.get("vehicle", {}).get("name", self.path.stem))

    def reported_weight(self, inertial_mass: float) -> float:
        """Weight, N, as Table 1 gives weights, of a vehicle whose inertial mass (the gas
        inside the envelope included) is ``inertial_mass`` kg: the gas is in it."""
        return inertial_mass * self.g

    @property
    def reported_buoyancy(self) -> float:
        """Buoyancy, N, paired with :meth:`reported_weight` (weights holding the gas): the
        displaced air's weight. Weight minus buoyancy is the static heaviness."""
        return self.displaced_air_weight

    @property
    def gas_weight(self) -> float:
        """Weight of the gas inside the envelope, N (derived: volume, gas density, fill)."""
        return self.gas_mass * self.g

    @property
    def file_warnings(self) -> list[str]:
        """``"key: why"`` for each inherited value kept although what it depends on changed
        (the structure weight of a resized hull); ``info`` and ``vehicle show`` print them."""
        from hla_mj.vehicle.derive import KEPT
        return [f"{k}: {st}" for k, st in self.provenance.items() if st.startswith(KEPT)]

    def with_overrides(self, overrides: Mapping[str, Mapping[str, Any]]) -> "Vehicle":
        """A new vehicle with some TOML fields replaced (paper units), re-validated.

        ``overrides`` maps a dotted table path to ``{key: value}``, e.g.
        ``{"hull": {"cg_below_cv_ft": 15.0}, "payload.sling": {...}}``.
        """
        from hla_mj.vehicle.derive import resolve_layers
        layer: dict = {}
        for table, kv in overrides.items():
            t = layer
            for part in str(table).split("."):
                t = t.setdefault(part, {})
                if not isinstance(t, dict):
                    raise ParameterError(f"{table}: {part!r} is a value, not a table of the vehicle file")
            if not isinstance(kv, Mapping):
                raise ParameterError(f"{table}: expected {{key = value}}, got {kv!r}")
            t.update(copy.deepcopy(dict(kv)))
        raw, prov = resolve_layers(self.toml, self.provenance, layer)   # what follows from a change, follows
        return _with_provenance(vehicle_from_dict(raw, self.path), prov)


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Load and validate a vehicle TOML file (default: the built-in BQR).

    The file may extend another (``extends = "bqr"`` or a path) and leave out what
    follows from other values; :func:`hla_mj.vehicle.derive.resolve_vehicle_file`
    merges and derives before the validation.
    """
    from hla_mj.vehicle.derive import resolve_vehicle_file
    p = Path(path) if path is not None else default_vehicle_path()
    raw, prov = resolve_vehicle_file(p, models_dir())
    v = _with_provenance(vehicle_from_dict(raw, p), prov)
    for w in v.file_warnings:
        warnings.warn(f"{p}: {w}", VehicleFileWarning, stacklevel=2)
    return v


class VehicleFileWarning(UserWarning):
    """A vehicle file kept an inherited value although what it depends on changed
    (:data:`hla_mj.vehicle.derive.KEPT`): the run goes on, the designer is told."""


def _with_provenance(v: Vehicle, prov: Mapping[str, str]) -> Vehicle:
    object.__setattr__(v, "provenance", dict(prov))
    return v


def _box_inertia(m: float, lx: float, ly: float, lz: float) -> np.ndarray:
    return m / 12.0 * np.array([ly * ly + lz * lz, lx * lx + lz * lz, lx * lx + ly * ly])


def _rot_y(theta: float) -> np.ndarray:
    """Rotation payload axes -> hull axes for a pitch angle theta (FRD, nose up +)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


#: Top-level keys of a vehicle file read elsewhere than here (``extends``: the file a
#: vehicle file builds on, resolved before validation).
_TOP_LEVEL_EXTRA = ("extends",)


def vehicle_from_dict(raw: Mapping[str, Any], path: Path) -> Vehicle:
    """Validate a parsed vehicle TOML (paper units) and convert it to SI.

    Every key of the file must be one a reader asks for: a misspelt or unknown
    key or table raises :class:`ParameterError` with the closest known name.
    """
    plain = raw.data if isinstance(raw, CheckedTable) else raw
    check_structure(plain, "")
    raw = CheckedTable(plain, label="vehicle file").accept(*_TOP_LEVEL_EXTRA)
    _vehicle_table(raw, Path(path))
    env = get_table(raw, "environment", "")
    rho = get_float(env, "air_density_slug_ft3", "environment", 1e-4, 0.003, unit="slug/ft^3") * units.SLUG_FT3
    g = get_float(env, "gravity_ft_s2", "environment", 30.0, 34.0, unit="ft/s^2") * units.FT

    h = get_table(raw, "hull", "")
    L = get_float(h, "length_ft", "hull", 10.0, 2000.0, unit="ft") * units.FT
    D = get_float(h, "diameter_ft", "hull", 1.0, L / units.FT, hi_open=True, unit="ft") * units.FT
    V = get_float(h, "volume_ft3", "hull", 1e3, 1e9, unit="ft^3") * units.FT3
    n_prof = get_float(h, "profile_exponent", "hull", 1.5, 6.0)
    v_prof = hull_volume(L, D, n_prof)
    if abs(v_prof / V - 1.0) > 0.005:
        raise ParameterError(
            f"hull.profile_exponent: {n_prof:g} gives a profile volume of {v_prof / units.FT3:.4g} ft^3, "
            f"more than 0.5 % from hull.volume_ft3 = {V / units.FT3:.4g} ft^3; {_exponent_hint(L, D, V)}")
    _refuse_gas_in_hull_weight(plain)
    m_h = (get_float(h, "structure_weight_lb", "hull", 1.0, 1e7, unit="lb")
           + get_float(h, "systems_weight_lb", "hull", 0.0, 1e6, unit="lb")) * units.LBM
    cg_below = get_float(h, "cg_below_cv_ft", "hull", -0.5 * D / units.FT, 0.5 * D / units.FT, unit="ft") * units.FT
    cg_aft = get_float(h, "cg_aft_of_cv_ft", "hull", -0.25 * L / units.FT, 0.25 * L / units.FT, unit="ft") * units.FT
    kx = get_float(h, "radius_of_gyration_x_ft", "hull", 0.0, 0.5 * D / units.FT, lo_open=True, unit="ft") * units.FT
    ky = get_float(h, "radius_of_gyration_y_ft", "hull", 0.0, 0.5 * L / units.FT, lo_open=True, unit="ft") * units.FT
    kz = get_float(h, "radius_of_gyration_z_ft", "hull", 0.0, 0.5 * L / units.FT, lo_open=True, unit="ft") * units.FT
    _check_inertia_triangle((kx, ky, kz))

    b = get_table(raw, "buoyancy", "")
    rho_gas = get_float(b, "gas_density_slug_ft3", "buoyancy", 0.0, rho / units.SLUG_FT3, hi_open=True,
                        unit="slug/ft^3") * units.SLUG_FT3
    fill = get_float(b, "gas_fill_fraction", "buoyancy", 0.0, 1.0, lo_open=True)
    buoyancy = (rho - rho_gas) * g * V * fill
    # The gas inside the envelope (lifting gas, and ballonet air where not full)
    # moves with the hull: it adds to the inertia, and its weight to gravity, while
    # the displaced air's weight acts up at the c.v.; the net is the gross lift.
    gas_mass = (rho_gas * fill + rho * (1.0 - fill)) * V
    displaced_air_weight = rho * g * V
    hull_inertia = m_h * np.array([kx * kx, ky * ky, kz * kz])

    am = get_table(raw, "added_mass", "")
    am_method = get_str(am, "method", "added_mass", tuple(AM_METHODS))
    fac = tuple(get_float(am, k, "added_mass", 0.0, 2.0)
                for k in ("axial_factor", "transverse_factor", "rotational_factor"))
    am_tail = get_bool(am, "tail", "added_mass", False)
    am_payload = get_bool(am, "payload", "added_mass", False)
    am_panels = get_int(am, "panel_count", "added_mass", 60, 800, default=240)
    am_rotor = get_float(am, "rotor_disc_factor", "added_mass", 0.0, 1.0, default=0.0)
    am_coupling = get_str(am, "coupling", "added_mass", AM_COUPLINGS, default="full")
    am_tail_munk = get_str(am, "tail_munk_couple", "added_mass", AM_TAIL_MUNK, default="lift")
    am_meridian = read_meridian(am, "added_mass", am_method, L, V)
    added = hull_apparent_mass(am_method, L, D, n_prof, V, rho, fac, am_panels, am_meridian)

    vd = get_table(raw, "vehicle_drag", "")
    drag_area = get_float(vd, "flat_plate_area_ft2", "vehicle_drag", 0.0, 5000.0, unit="ft^2") * units.FT2

    lp = get_table(raw, "lpu", "")
    get_int(lp, "count", "lpu", 4, 4)
    half_l_ft = 0.5 * L / units.FT
    span_ft = 3.0 * L / units.FT
    x = get_vec(lp, "x_ft", "lpu", 4, -half_l_ft, half_l_ft, unit="ft")
    y = get_vec(lp, "y_ft", "lpu", 4, -span_ft, span_ft, unit="ft")
    z = get_vec(lp, "z_ft", "lpu", 4, -span_ft, span_ft, unit="ft")
    lpu_cg = np.stack([x, y, z], axis=1) * units.FT
    rh = get_vec(lp, "rotor_hub_offset_ft", "lpu", 3, -50.0, 50.0, unit="ft") * units.FT
    ph = get_vec(lp, "propeller_hub_offset_ft", "lpu", 3, -50.0, 50.0, unit="ft") * units.FT
    rdir = get_vec(lp, "rotor_direction", "lpu", 4, -1.0, 1.0)
    pdir = get_vec(lp, "propeller_direction", "lpu", 4, -1.0, 1.0)
    for name, arr in (("rotor_direction", rdir), ("propeller_direction", pdir)):
        if not np.all(np.abs(arr) == 1.0):
            raise ParameterError(f"lpu.{name}: each entry must be +1 or -1, got {arr.tolist()}")
    m_l = get_float(lp, "weight_lb", "lpu", 1.0, 1e6, unit="lb") * units.LBM
    k_l = get_float(lp, "radius_of_gyration_ft", "lpu", 0.0, 100.0, lo_open=True, unit="ft") * units.FT
    lpu = LPUDef(
        mass=m_l, cg_b=lpu_cg, inertia=m_l * k_l * k_l,
        rotor_hub_b=lpu_cg + rh, prop_hub_b=lpu_cg + ph,
        rotor_direction=rdir, prop_direction=pdir,
        engine_power=get_float(lp, "engine_power_hp", "lpu", 1.0, 1e5, unit="hp") * units.HP,
        total_power_available=get_float(lp, "total_power_available_hp", "lpu", 1.0, 4e5, unit="hp") * units.HP,
    )

    _check_rotor_clearance(raw, lpu, L, D, n_prof)
    payload = _payload_from_dict(raw, g, L, D)

    mixer = MixerParams.from_toml(get_table(raw, "mixer", ""), get_table(raw, "rotor", ""),
                                  get_table(raw, "propeller", ""))
    sim = get_table(raw, "simulation", "")
    dt = get_float(sim, "timestep_s", "simulation", 1e-4, 0.05, unit="s")
    integ = get_str(sim, "integrator", "simulation", ("RK4", "Euler"))

    object.__setattr__(payload, "aero", payload.aero.data)
    components = _component_params(raw)
    # the LPUs' drive trains (hla_mj.forces.drive_train; [drive_train], off by default): each
    # engine's power available is Fig. 4's rating shared by the LPUs
    from hla_mj.forces.drive_train import DriveTrainParams
    components["drive_train"] = DriveTrainParams.from_toml(
        get_table(raw, "drive_train", "") if "drive_train" in raw else {}, components["rotor"],
        components["propeller"], lpu.total_power_available / 4.0)
    from types import SimpleNamespace

    from hla_mj.vehicle.ground import ground_params
    ground_params(SimpleNamespace(toml=raw, timestep=dt))    # [ground] checked now, not at the first contact
    raw.reject_unread()
    veh = Vehicle(path=Path(path), toml=plain, rho=rho, g=g, hull_length=L, hull_diameter=D,
                  hull_volume=V, hull_profile_exponent=n_prof, hull_mass=m_h,
                  hull_cg_b=np.array([-cg_aft, 0.0, cg_below]), hull_inertia=hull_inertia,
                  gas_density=rho_gas, buoyancy=buoyancy, gas_mass=gas_mass,
                  displaced_air_weight=displaced_air_weight, added_mass=added,
                  vehicle_drag_area=drag_area, lpu=lpu, payload=payload, mixer=mixer,
                  timestep=dt, integrator=integ)
    components["apparent_mass"] = apparent_mass_from_definition(
        method=am_method, length=L, diameter=D, exponent=n_prof, volume=V, rho=rho, factors=fac,
        tail_params=components["tail"], payload_size=payload.size, payload_cg_b=payload.cg_b,
        payload_pitch=payload.pitch, with_tail=am_tail, with_payload=am_payload, n_panels=am_panels,
        rotor_hubs_b=lpu.rotor_hub_b, rotor_radius=components["rotor"].radius, rotor_disc_factor=am_rotor,
        coupling=am_coupling, meridian=am_meridian, tail_munk_couple=am_tail_munk)
    object.__setattr__(veh, "components", components)
    return veh


def _refuse_gas_in_hull_weight(plain: Mapping[str, Any]) -> None:
    """The old pair ``hull.weight_lb`` + ``buoyancy.hull_weight_includes_gas`` gave one name two
    meanings (structure alone, or structure and gas); refused, naming the key that replaced it
    and, where the file says enough, the value to write."""
    h, b = plain.get("hull", {}), plain.get("buoyancy", {})
    h, b = (h if isinstance(h, Mapping) else {}), (b if isinstance(b, Mapping) else {})
    if "weight_lb" not in h and "hull_weight_includes_gas" not in b:
        return
    w, inc = h.get("weight_lb"), b.get("hull_weight_includes_gas", False) is True
    hint = ""
    try:
        rho = float(plain["environment"]["air_density_slug_ft3"])
        rho_g, fill, V = float(b["gas_density_slug_ft3"]), float(b["gas_fill_fraction"]), float(h["volume_ft3"])
        gas_lb = (rho_g * fill + rho * (1.0 - fill)) * V * units.SLUG / units.LBM
        if isinstance(w, (int, float)) and not isinstance(w, bool):
            hint = (f"; this file's weight_lb = {w:g} with hull_weight_includes_gas = {str(inc).lower()} is "
                    f"hull.structure_weight_lb = {w - gas_lb if inc else w:.8g} (the gas, {gas_lb:.8g} lb, "
                    f"{'taken out' if inc else 'not in it'})")
    except (KeyError, TypeError, ValueError):
        pass
    raise ParameterError("hull.weight_lb and buoyancy.hull_weight_includes_gas: replaced by "
                         "hull.structure_weight_lb, the structure without the lifting gas (the gas weight is "
                         "derived from hull.volume_ft3, buoyancy.gas_density_slug_ft3 and gas_fill_fraction)"
                         + hint)


def _exponent_hint(L: float, D: float, V: float) -> str:
    """What to write for hull.profile_exponent so that the profile holds V."""
    from hla_mj.core.geometry import profile_exponent_for_volume
    try:
        n = profile_exponent_for_volume(L, D, V)
    except ValueError as e:
        return f"{e} ft^3: change hull.volume_ft3 or hull.diameter_ft"
    return f"n = {n:.5g} holds it (or write profile_exponent = \"derived\", or leave it out)"


def _vehicle_table(raw: Mapping[str, Any], path: Path) -> None:
    """Check ``[vehicle]``: name, configurations, and the MJCF skeleton and scene files
    (beside the vehicle file, or the built-in model's of that name, as
    :func:`hla_mj.vehicle.mjcf.mjcf_path` finds them), so that no command fails
    later in MuJoCo's parser."""
    vt = get_table(raw, "vehicle", "")
    get_str(vt, "name", "vehicle", default="")
    confs = vt.get("configurations", list(CONFIGURATIONS))
    if not isinstance(confs, list) or not confs or any(c not in CONFIGURATIONS for c in confs):
        raise ParameterError(f"vehicle.configurations: expected a list of {list(CONFIGURATIONS)}, got {confs!r}")
    for key, dflt in (("mjcf", "bqr.xml"), ("scene", "scene.xml")):
        f = check_file_name(get_str(vt, key, "vehicle", default=dflt), f"vehicle.{key}")
        fp = Path(path).parent / f
        if not fp.is_file() and not (default_vehicle_path().parent / f).is_file():   # beside it, or the package's
            raise ParameterError(f"vehicle.{key}: {fp} " + ("is a folder" if fp.is_dir() else "not found")
                                 + " (a file name relative to the vehicle file's folder, or one of the "
                                   "built-in model's)")


def _check_inertia_triangle(k: tuple) -> None:
    """Principal moments must satisfy the triangle inequality (I_a <= I_b + I_c): with
    one mass, k_a^2 <= k_b^2 + k_c^2 for the radii of gyration (MuJoCo's compiler
    rejects any other body)."""
    names = ("radius_of_gyration_x_ft", "radius_of_gyration_y_ft", "radius_of_gyration_z_ft")
    k2 = np.square(k)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        if k2[a] > k2[b] + k2[c] * (1.0 + 1e-12):
            lim = math.sqrt(k2[b] + k2[c]) / units.FT
            raise ParameterError(
                f"hull.{names[a]}: {k[a] / units.FT:g} ft breaks the inertia triangle inequality with "
                f"hull.{names[b]} and hull.{names[c]}: accepted up to sqrt(k_{'xyz'[b]}^2 + k_{'xyz'[c]}^2)"
                f" = {lim:.4g} ft")


def _check_rotor_clearance(raw: Mapping[str, Any], lpu: "LPUDef", L: float, D: float,
                           n_prof: float) -> None:
    """Each rotor disc must clear the hull and the other discs (a plausibility bound).

    The disc (hub-height plane, radius R) clears the hull if, over the
    stations it spans, the hull's half-width at the hub height stays inside
    the disc's inner edge; two discs clear each other if their hubs are more
    than 2R apart.
    """
    from hla_mj.core.geometry import hull_radius
    R = 0.5 * get_float(get_table(raw, "rotor", ""), "diameter_ft", "rotor", 1.0, 300.0, unit="ft") * units.FT
    for i, (x, y, z) in enumerate(lpu.rotor_hub_b):
        s = 0.5 * L - np.linspace(x - R, x + R, 41)
        r = hull_radius(np.clip(s, 0.0, L), L, D, n_prof)
        half = np.sqrt(np.clip(r * r - z * z, 0.0, None)).max()
        if abs(y) - R < half:
            raise ParameterError(
                f"lpu.y_ft: rotor {i + 1}'s disc (hub y = {y / units.FT:.1f} ft, radius {R / units.FT:.1f} ft) "
                f"cuts the hull, whose half-width at the hub height is {half / units.FT:.1f} ft; "
                f"accepted |y| >= {(half + R) / units.FT:.1f} ft at this hub height")
    hubs = lpu.rotor_hub_b
    d = np.linalg.norm(hubs[:, None, :] - hubs[None, :, :], axis=-1) + np.eye(4) * 1e9
    if d.min() < 2 * R:
        raise ParameterError(f"lpu.x_ft / lpu.y_ft: two rotor discs overlap (hubs {d.min() / units.FT:.1f} ft "
                             f"apart, accepted >= {2 * R / units.FT:.1f} ft)")


def _component_params(raw: Mapping[str, Any]) -> dict:
    """Parse the force-model tables with each model's own checked reader."""
    from hla_mj.forces import components_from_toml
    return components_from_toml(raw)


def _payload_from_dict(raw: Mapping[str, Any], g: float, L: float, D: float) -> PayloadDef:
    p = get_table(raw, "payload", "")
    m = get_float(p, "weight_lb", "payload", 1.0, 1e7, unit="lb") * units.LBM
    size = np.array([get_float(p, k, "payload", 0.5, 200.0, unit="ft")
                     for k in ("length_ft", "width_ft", "height_ft")]) * units.FT
    pitch = get_float(p, "pitch_deg", "payload", -30.0, 30.0, unit="deg") * units.DEG
    cg = np.array([get_float(p, "cg_x_ft", "payload", -0.5 * L / units.FT, 0.5 * L / units.FT, unit="ft"),
                   0.0,
                   get_float(p, "cg_z_ft", "payload", 0.5 * D / units.FT, 10 * D / units.FT,
                             lo_open=True, unit="ft")]) * units.FT
    aero = get_table(p, "aero", "payload")
    for k in ("axial_drag_coefficient", "side_drag_coefficient", "vertical_drag_coefficient"):
        get_float(aero, k, "payload.aero", 0.0, 3.0)
    s = get_table(p, "sling", "payload")
    names = s.get("cable_names")
    if not (isinstance(names, list) and len(names) == 4 and all(isinstance(n, str) and n for n in names)):
        raise ParameterError(f"payload.sling.cable_names: expected a list of 4 names, got {names!r}")
    if len(set(names)) != 4:
        raise ParameterError(f"payload.sling.cable_names: names must be unique, got {names!r}")
    bad = [n for n in names if not all(ch.isalnum() or ch == "_" for ch in n)]
    if bad:
        raise ParameterError(f"payload.sling.cable_names: {bad[0]!r}: use letters, digits and '_' only "
                             f"(the names become MuJoCo and channel names)")
    big = 10 * L / units.FT
    hp = np.stack([get_vec(s, f"hull_points_{a}_ft", "payload.sling", 4, -big, big, unit="ft")
                   for a in "xyz"], axis=1) * units.FT
    pp = np.stack([get_vec(s, f"payload_points_{a}_ft", "payload.sling", 4, -big, big, unit="ft")
                   for a in "xyz"], axis=1) * units.FT
    k = get_float(s, "stiffness_lb_ft", "payload.sling", 100.0, 1e8, unit="lb/ft") * units.LBF_FT
    c = get_float(s, "damping_lb_s_ft", "payload.sling", 0.0, 1e6, unit="lb s/ft") * units.LBF_S_FT
    rest, tension, cg = _sling_statics(hp, pp, cg, pitch, m * g, k)
    brk = get_float(s, "break_load_lb", "payload.sling", 1.0, 1e8, unit="lb", default=math.inf) * units.LBF
    if brk <= float(np.max(tension)):
        raise ParameterError(f"payload.sling.break_load_lb: {brk / units.LBF:.0f} lb does not carry the static "
                             f"leg tension {np.max(tension) / units.LBF:.0f} lb; accepted: above it")
    sling = SlingDef(tuple(names), hp, pp, k, c, rest, tension, brk)
    return PayloadDef(m, size, _box_inertia(m, *size), cg, pitch, aero, sling)


def _sling_statics(hull_pts: np.ndarray, pay_pts: np.ndarray, cg: np.ndarray, pitch: float,
                   weight: float, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cable tensions, rest lengths and the c.g. of the payload's hanging pose.

    The payload hangs with pitch ``pitch`` (hull level) at the height of
    ``cg``; its fore-aft position is the one where the cables' tensions can
    balance its weight with no moment (found by a 1-D root search; a
    symmetric sling leaves it at ``cg``). Each rest length is the stretched
    length at that pose less tension / k, so the pose is an equilibrium.

    Returns
    -------
    rest_length (4,) m, tension (4,) N, cg (3,) m.
    """
    Rp = _rot_y(pitch)
    target = np.array([0.0, 0.0, -weight, 0.0, 0.0, 0.0])

    def solve(dx: float):
        c = cg + np.array([dx, 0.0, 0.0])
        attach = c + pay_pts @ Rp.T                 # payload points in hull axes
        d = hull_pts - attach                       # payload point -> hull point
        length = np.linalg.norm(d, axis=1)
        if np.any(length <= 0.0):
            raise ParameterError("payload.sling: a hull attach point coincides with its payload point")
        e = d / length[:, None]
        # Cables pull the payload towards the hull (along e); with the weight
        # (0, 0, +W) in z-down axes: sum T e = (0, 0, -W), sum r x T e = 0.
        A = np.vstack([e.T, np.cross(attach - c, e).T])   # (6, 4)
        rows = [1, 2, 3, 4, 5]                             # all but the fore-aft force
        T, *_ = np.linalg.lstsq(A[rows], target[rows], rcond=None)
        return A, T, length, c

    def fx(dx: float) -> float:
        A, T, _, _ = solve(dx)
        return float(A[0] @ T)

    span = float(np.ptp(pay_pts[:, 0]) + np.ptp(hull_pts[:, 0]) + 1.0)
    dx = 0.0
    if abs(fx(0.0)) > 1e-9 * weight:
        # Bisection (fx is continuous across the bracket; 60 halvings of the bracket reach
        # rounding): a vehicle load does not import scipy.optimize (0.4 s) for this one root.
        lo, hi = -span, span
        f_lo = fx(lo)
        if not (f_lo * fx(hi) <= 0.0):
            raise ParameterError("payload.sling: no fore-aft position lets the cables hold the payload "
                                 "at payload.pitch_deg; change the attach points or the pitch")
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            f_mid = fx(mid)
            if (f_mid <= 0.0) == (f_lo <= 0.0):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        dx = 0.5 * (lo + hi)
    A, T, length, c = solve(dx)
    resid = A @ T - target
    if np.any(T <= 0.0) or np.linalg.norm(resid) > 1e-6 * weight:
        raise ParameterError(
            "payload.sling: the cables cannot hold the payload at its nominal pose "
            f"(payload.cg_z_ft, payload.pitch_deg) with tension only; tensions {np.round(T / units.LBF)} lb")
    return length - T / k, T, c
