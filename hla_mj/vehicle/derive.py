"""Vehicle files that extend another, and the parameters that follow from others.

A vehicle file may start with ``extends = "bqr"`` (a built-in vehicle under
``models/``) or ``extends = "path/to/vehicle.toml"`` (relative to the file), then
give only what changes: tables are merged key by key (deep), a value given
replaces the inherited one (arrays whole). The result is an ordinary vehicle
table, validated by :func:`hla_mj.vehicle.definition.vehicle_from_dict` as if
written out in full.

Parameters that follow from others are *derived* when the file does not give
them, when it writes the string ``"derived"`` for them, or when they are
inherited and the file changes what they follow from (an inherited value
would be stale: a longer hull keeps its tail at the same fraction of its
length, not at the parent's feet). Each derivation is one function below:

``hull.profile_exponent``
    the exponent n of the meridian profile ``r = R (1 - |2s/L - 1|^n)^(1/n)``
    whose volume is ``hull.volume_ft3`` with the hull's length and diameter
    (:func:`hla_mj.core.geometry.profile_exponent_for_volume`).
``hull.radius_of_gyration_{x,y,z}_ft``
    the envelope as a thin shell of uniform areal density on its own profile
    (:func:`hla_mj.core.geometry.thin_shell_radii_of_gyration`). For the BQR
    (240 x 103 ft, n = 2.5005) this gives 45.3 / 73.8 / 73.8 ft, which the BQR
    file takes (issue 26; it gave the thin spheroid's 42.0 / 75.4 before, -7.3 % /
    +2.1 %).
``tail.ac_x_ft``
    from ``tail.ac_station_fraction`` (the a.c. station aft of the nose as a
    fraction of the hull length, 0 nose, 1 tail), or the parent's fraction.
``tail.ac_radius_ft``
    the hull radius at the tail station plus the parent's spanwise a.c.
    position (a fraction of the panel span from the root, 0.42 if none):
    the panels' roots stay on the hull surface.
``lpu.x_ft``
    from ``lpu.station_fraction`` (4 values, fractions of the length aft of
    the nose) or the parent's fractions.
``lpu.z_ft``, ``hull.cg_below_cv_ft``, ``payload.sling.hull_points_z_ft``
    scaled with the hull diameter (the LPUs, the keel and the structure's c.g.
    keep their height as a fraction of the diameter).
``lpu.y_ft``
    the hull's half-width at the hub height plus the rotor radius plus the
    parent's clearance between disc tip and hull.
``payload.cg_z_ft``
    the parent's hang below the sling's hull points, below the new points.
``hull.structure_weight_lb``
    only when the file writes ``"derived"`` for it: the parent's structure weight scaled
    with the envelope's surface area (the same areal density, the rule of the thin-shell
    radii of gyration above; :func:`hla_mj.core.geometry.hull_surface_area`). Inherited
    as it is otherwise, also when the hull's size changes: the structure of a bigger hull
    is the designer's number, not a rule's. That case is flagged: its status reads
    ``inherited; kept although the hull's size changed ...`` and :func:`resolve_vehicle_file`'s
    caller warns (:data:`KEPT`). The lifting gas is never inherited: its weight follows from
    the volume, the gas density and the fill.

:func:`resolve_vehicle_file` returns the merged table and, for every leaf
value, whether it is ``given`` (in this file), ``inherited`` (from the file it
extends) or ``derived`` (and how), for ``hla-mj vehicle show``.
"""
from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hla_mj.core.geometry import (
    hull_radius,
    hull_surface_area,
    profile_exponent_for_volume,
    thin_shell_radii_of_gyration,
)
from hla_mj.core.validation import ParameterError, check_file_name, read_toml

#: Longest chain of vehicle files extending each other (the built-in ones chain 1 or 2).
MAX_EXTENDS = 16

__all__ = ["DERIVED", "KEPT", "resolve_vehicle_file", "resolve_layers", "builtin_vehicle", "flatten"]

#: The string a vehicle file writes for a value it wants derived.
DERIVED = "derived"

#: Status prefix of an inherited value kept although what it depends on changed (a warning).
KEPT = "inherited; kept although"

#: Status of a leaf value: given in the file, inherited from the file it extends, derived.
GIVEN, INHERITED = "given", "inherited"

#: Keys consumed by the resolution (not vehicle parameters themselves).
_FRACTION_KEYS = {("tail", "ac_station_fraction"), ("lpu", "station_fraction")}

#: Default spanwise a.c. position of a tail panel, fraction of the span from the root
#: (the BQR file's 42 %).
_TAIL_AC_SPAN_FRACTION = 0.42


def builtin_vehicle(name: str, models: Path) -> Path:
    """The vehicle file of a built-in vehicle (``<models>/<name>/vehicle.toml``)."""
    p = models / name / "vehicle.toml"
    if not p.exists():
        known = sorted(d.name for d in models.iterdir() if (d / "vehicle.toml").exists())
        raise ParameterError(f"extends: {name!r} is neither a built-in vehicle ({', '.join(known)}) "
                             f"nor an existing file")
    return p


def _read(p: Path) -> dict:
    return read_toml(p, "vehicle file")      # a missing file, a folder or bad TOML: ParameterError


def _parent_path(ref: Any, child: Path, models: Path) -> Path:
    if not isinstance(ref, str) or not ref:
        raise ParameterError(f"{child}: extends: expected a built-in vehicle name or a file path, got {ref!r}")
    check_file_name(ref, f"{child}: extends")
    cand = Path(ref).expanduser()
    cand = cand if cand.is_absolute() else child.parent / cand
    if cand.is_file():
        return cand.resolve()
    if "/" not in ref and not ref.endswith(".toml"):
        return builtin_vehicle(ref, models)
    raise ParameterError(f"{child}: extends: {ref!r}: no such vehicle file ({cand})")


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Leaf values of nested tables by dotted path."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping):
            out.update(flatten(v, key))
        else:
            out[key] = v
    return out


def _merge(base: dict, child: Mapping[str, Any]) -> None:
    for k, v in child.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            _merge(base[k], v)
        else:
            base[k] = copy.deepcopy(v)


def resolve_vehicle_file(path: str | Path, models: Path, _seen: tuple = (),
                         files: list | None = None) -> tuple[dict, dict]:
    """Read a vehicle file, following ``extends``, and derive what it leaves out.

    Parameters
    ----------
    path : path
        The vehicle TOML file.
    models : Path
        Folder of the built-in vehicles (``extends = "<name>"`` is ``<models>/<name>/vehicle.toml``).

    Returns
    -------
    raw : dict
        The full vehicle table (paper units), ``extends`` and the fraction keys
        resolved into ordinary keys.
    provenance : dict
        ``{dotted key: "given" | "inherited" | "derived: <how>"}`` for every leaf.

    Raises
    ------
    ParameterError
        A bad ``extends``, a circle of files extending each other, or a derivation
        without a solution (naming the fields to change).
    FileNotFoundError

    ``files``, if given, gets the path of every file read (this one and those it extends).
    """
    p = Path(path).resolve()
    if len(_seen) >= MAX_EXTENDS:
        raise ParameterError(f"extends: a chain of more than {MAX_EXTENDS} vehicle files extending each other "
                             f"(from {_seen[0]}); flatten it")
    if p in _seen:
        raise ParameterError(f"extends: circle of vehicle files: {' -> '.join(map(str, (*_seen, p)))}")
    child = _read(p)
    if files is not None:
        files.append(p)
    ref = child.pop("extends", None)
    if ref is None:
        return resolve_layers({}, {}, child)
    base, base_prov = resolve_vehicle_file(_parent_path(ref, p, models), models, (*_seen, p), files)
    status = {k: INHERITED + (" (derived there)" if v.startswith(DERIVED) else "") for k, v in base_prov.items()}
    return resolve_layers(base, status, child)


def resolve_layers(base: Mapping[str, Any], base_status: Mapping[str, str],
                   child: Mapping[str, Any]) -> tuple[dict, dict]:
    """Merge ``child`` over ``base`` and derive the parameters that follow from others.

    Parameters
    ----------
    base : mapping
        A resolved vehicle table (empty for a file that extends none).
    base_status : mapping
        Status each of ``base``'s leaves keeps in the result unless ``child`` gives it.
    child : mapping
        The tables given on top (a file's own, or overrides).

    Returns
    -------
    raw, provenance : dict, dict
        As :func:`resolve_vehicle_file`.
    """
    raw = copy.deepcopy(dict(base))
    _merge(raw, child)
    flat_base, flat_child = flatten(base), flatten(child)      # once: each is a walk of every table
    given = set(flat_child)
    prov: dict[str, str] = {k: base_status.get(k, GIVEN) for k in flat_base}
    prov.update({k: GIVEN for k in given})
    changed = {k for k in given if flat_base.get(k, object()) != flat_child[k]}
    ctx = _Ctx(raw, base, changed, given, prov)
    for fn in _DERIVATIONS:
        fn(ctx)
    for table, key in _FRACTION_KEYS:
        raw.get(table, {}).pop(key, None)
    leaves = flatten(raw)
    return raw, {k: v for k, v in prov.items() if k in leaves}


class _Ctx:
    """What a derivation sees: the merged table, the parent's, what the child changed."""

    def __init__(self, raw, base, changed, given, prov):
        self.raw, self.base, self.changed, self.given, self.prov = raw, base, changed, given, prov

    def get(self, dotted: str, default: Any = None, *, base: bool = False) -> Any:
        t: Any = self.base if base else self.raw
        for part in dotted.split("."):
            if not isinstance(t, Mapping) or part not in t:
                return default
            t = t[part]
        return t

    def num(self, dotted: str, *, base: bool = False) -> float:
        v = self.get(dotted, base=base)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(f"{dotted}: expected a number (needed to derive other values), got {v!r}")
        return float(v)

    def vec(self, dotted: str, n: int, *, base: bool = False) -> np.ndarray:
        v = self.get(dotted, base=base)
        if not (isinstance(v, list) and len(v) == n and all(isinstance(x, (int, float)) for x in v)):
            raise ParameterError(f"{dotted}: expected {n} numbers (needed to derive other values), got {v!r}")
        return np.asarray(v, dtype=float)

    def wants(self, dotted: str, inputs: tuple[str, ...]) -> bool:
        """Whether ``dotted`` is to be derived: absent, ``"derived"``, or inherited
        while one of ``inputs`` was changed by the child."""
        v = self.get(dotted, default=None)
        if v is None or v == DERIVED:
            return True
        if dotted in self.given:
            return False
        return any(i in self.changed or self.prov.get(i, "").startswith(DERIVED) for i in inputs)

    def set(self, dotted: str, value: Any, how: str) -> None:
        *tables, key = dotted.split(".")
        t = self.raw
        for part in tables:
            t = t.setdefault(part, {})
        t[key] = value
        self.prov[dotted] = f"{DERIVED}: {how}"


def _r(x: float, nd: int = 4) -> float:
    """Round a derived value for the file's precision (paper units, significant figures)."""
    return float(f"{x:.{nd + 2}g}")


_HULL_GEOMETRY = ("hull.length_ft", "hull.diameter_ft", "hull.volume_ft3")


def _hull_exponent(c: _Ctx) -> None:
    if not c.wants("hull.profile_exponent", _HULL_GEOMETRY):
        return
    L, D, V = (c.num(k) for k in _HULL_GEOMETRY)
    if min(L, D, V) <= 0.0 or D >= L:
        return                      # out of range: the loader's check names the field
    try:
        n = profile_exponent_for_volume(L, D, V)
    except ValueError as e:
        raise ParameterError(f"hull.profile_exponent: cannot be derived from hull.length_ft = {L:g}, "
                             f"hull.diameter_ft = {D:g}, hull.volume_ft3 = {V:g}: {e} ft^3; change "
                             f"hull.volume_ft3 or hull.diameter_ft") from None
    c.set("hull.profile_exponent", round(n, 6),
          f"the profile's volume equals hull.volume_ft3 = {V:g} with L = {L:g} ft, D = {D:g} ft")


def _hull_radii(c: _Ctx) -> None:
    inputs = (*_HULL_GEOMETRY, "hull.profile_exponent")
    keys = [f"hull.radius_of_gyration_{a}_ft" for a in "xyz"]
    todo = [k for k in keys if c.wants(k, inputs)]
    if not todo:
        return
    k = thin_shell_radii_of_gyration(c.num("hull.length_ft"), c.num("hull.diameter_ft"),
                                     c.num("hull.profile_exponent"))
    for key, val in zip(keys, k):
        if key in todo:
            c.set(key, _r(val), "thin shell of uniform areal density on the hull's meridian profile")


def _tail_station(c: _Ctx) -> None:
    frac = c.get("tail.ac_station_fraction")
    L = c.num("hull.length_ft")
    if frac is not None:
        if isinstance(frac, bool) or not isinstance(frac, (int, float)) or not 0.0 < frac < 1.0:
            raise ParameterError(f"tail.ac_station_fraction: expected a number in (0, 1) (fraction of the "
                                 f"hull length aft of the nose), got {frac!r}")
        if "tail.ac_x_ft" in c.given:
            raise ParameterError("tail.ac_station_fraction and tail.ac_x_ft: give one of them")
        c.set("tail.ac_x_ft", _r(L * (0.5 - frac)), f"tail.ac_station_fraction = {frac:g} of the hull length")
        return
    if c.wants("tail.ac_x_ft", ("hull.length_ft",)):
        L0 = c.get("hull.length_ft", base=True)
        x0 = c.get("tail.ac_x_ft", base=True)
        if not isinstance(x0, (int, float)) or not L0:
            raise ParameterError("tail.ac_x_ft: missing (give it, or tail.ac_station_fraction, the tail's "
                                 "station aft of the nose as a fraction of the hull length)")
        f = 0.5 - x0 / L0
        c.set("tail.ac_x_ft", _r(L * (0.5 - f)), f"the parent's station, {f:.4g} of the hull length aft of the nose")


def _hull_r(c: _Ctx, x_ft: float, base: bool = False) -> float:
    L, D, n = (c.num(k, base=base) for k in ("hull.length_ft", "hull.diameter_ft", "hull.profile_exponent"))
    return float(hull_radius(0.5 * L - x_ft, L, D, n))


def _tail_span(c: _Ctx, base: bool = False) -> float:
    return float(np.sqrt(c.num("tail.panel_aspect_ratio", base=base) * 0.5 * c.num("tail.total_area_ft2", base=base)))


def _tail_radius(c: _Ctx) -> None:
    inputs = (*_HULL_GEOMETRY, "hull.profile_exponent", "tail.ac_x_ft", "tail.total_area_ft2",
              "tail.panel_aspect_ratio")
    if not c.wants("tail.ac_radius_ft", inputs):
        return
    eta = _TAIL_AC_SPAN_FRACTION
    try:
        r0 = c.num("tail.ac_radius_ft", base=True)
        eta = (r0 - _hull_r(c, c.num("tail.ac_x_ft", base=True), base=True)) / _tail_span(c, base=True)
    except (ParameterError, ZeroDivisionError, ValueError):
        pass
    if min(c.num("tail.panel_aspect_ratio"), c.num("tail.total_area_ft2")) <= 0.0:
        return                      # out of range: the tail's reader names the field
    r_h, span = _hull_r(c, c.num("tail.ac_x_ft")), _tail_span(c)
    c.set("tail.ac_radius_ft", _r(r_h + eta * span),
          f"hull radius {r_h:.4g} ft at the tail station plus {eta:.3g} of the panel span ({span:.4g} ft)")


def _lpu_x(c: _Ctx) -> None:
    frac = c.get("lpu.station_fraction")
    L = c.num("hull.length_ft")
    if frac is not None:
        f = np.asarray(frac, dtype=float) if isinstance(frac, list) and len(frac) == 4 else None
        if f is None or not np.all((f > 0.0) & (f < 1.0)):
            raise ParameterError(f"lpu.station_fraction: expected 4 numbers in (0, 1) (LPU stations aft of the "
                                 f"nose as fractions of the hull length), got {frac!r}")
        if "lpu.x_ft" in c.given:
            raise ParameterError("lpu.station_fraction and lpu.x_ft: give one of them")
        c.set("lpu.x_ft", [_r(x) for x in L * (0.5 - f)], f"lpu.station_fraction = {list(map(float, f))}")
        return
    if c.wants("lpu.x_ft", ("hull.length_ft",)) and c.get("lpu.x_ft", base=True) is not None:
        f = 0.5 - c.vec("lpu.x_ft", 4, base=True) / c.num("hull.length_ft", base=True)
        c.set("lpu.x_ft", [_r(x) for x in L * (0.5 - f)],
              f"the parent's stations, {', '.join(f'{x:.4g}' for x in f)} of the hull length aft of the nose")


def _scale_with_diameter(key: str, what: str) -> Callable[[_Ctx], None]:
    def fn(c: _Ctx) -> None:
        v0 = c.get(key, base=True)
        if v0 is None or not c.wants(key, ("hull.diameter_ft",)) or c.get(key) not in (v0, DERIVED, None):
            return
        s = c.num("hull.diameter_ft") / c.num("hull.diameter_ft", base=True)
        val = [_r(x * s) for x in v0] if isinstance(v0, list) else _r(float(v0) * s)
        c.set(key, val, f"{what} at the parent's fraction of the hull diameter")
    return fn


def _lpu_y(c: _Ctx) -> None:
    inputs = (*_HULL_GEOMETRY, "hull.profile_exponent", "lpu.x_ft", "lpu.z_ft", "rotor.diameter_ft")
    y0 = c.get("lpu.y_ft", base=True)
    if y0 is None or not c.wants("lpu.y_ft", inputs):
        return

    def half_width(base: bool) -> np.ndarray:
        x = c.vec("lpu.x_ft", 4, base=base)
        z = c.vec("lpu.z_ft", 4, base=base) + c.vec("lpu.rotor_hub_offset_ft", 3, base=base)[2]
        R = 0.5 * c.num("rotor.diameter_ft", base=base)
        out = []
        for xi, zi in zip(x, z):        # widest hull section under the disc, at the hub height
            r = np.array([_hull_r(c, s, base) for s in np.linspace(xi - R, xi + R, 41)])
            out.append(np.sqrt(np.clip(r * r - zi * zi, 0.0, None)).max() + R)
        return np.array(out)

    y0 = c.vec("lpu.y_ft", 4, base=True)
    clear = np.abs(y0) - half_width(True)
    y = np.sign(y0) * (half_width(False) + clear)
    c.set("lpu.y_ft", [_r(v) for v in y],
          f"hull half-width at the hub height plus rotor radius plus the parent's clearance "
          f"({', '.join(f'{v:.3g}' for v in clear)} ft)")


def _payload_hang(c: _Ctx) -> None:
    key, pts = "payload.cg_z_ft", "payload.sling.hull_points_z_ft"
    z0, p0 = c.get(key, base=True), c.get(pts, base=True)
    if z0 is None or p0 is None or not c.wants(key, (pts,)):
        return
    drop = float(z0) - float(np.mean(p0))
    c.set(key, _r(float(np.mean(c.vec(pts, 4))) + drop),
          f"the parent's hang, {drop:.4g} ft below the sling's hull points")


def _structure_weight(c: _Ctx) -> None:
    key = "hull.structure_weight_lb"
    w0 = c.get(key, base=True)
    if key in c.given and c.get(key) != DERIVED:
        return
    dims = [k for k in _HULL_GEOMETRY if k in c.changed]
    if c.get(key) == DERIVED:
        if not isinstance(w0, (int, float)) or isinstance(w0, bool):
            raise ParameterError(f"{key} = \"derived\": needs a parent vehicle (extends) whose structure weight "
                                 f"it scales with the envelope's area; give the number instead")
        a0, a1 = (hull_surface_area(c.num("hull.length_ft", base=b), c.num("hull.diameter_ft", base=b),
                                    c.num("hull.profile_exponent", base=b)) for b in (True, False))
        c.set(key, _r(float(w0) * a1 / a0, 6),
              f"the parent's {float(w0):.6g} lb times the envelope area ratio {a1:.6g}/{a0:.6g} ft^2 "
              f"(same areal density)")
        return
    if dims and w0 is not None and c.prov.get(key, "").startswith(INHERITED):
        was = ", ".join(f"{k.split('.')[1]} {c.get(k, base=True):g} -> {c.get(k):g}" for k in dims)
        c.prov[key] = (f"{KEPT} the hull's size changed ({was}): the structure of the parent's hull; "
                       f"give {key}, or \"derived\" to scale it with the envelope area")


#: In order: each sees the values the ones before it set.
_DERIVATIONS: tuple[Callable[[_Ctx], None], ...] = (
    _hull_exponent, _hull_radii, _tail_station, _tail_radius, _lpu_x,
    _scale_with_diameter("lpu.z_ft", "LPU height"),
    _scale_with_diameter("hull.cg_below_cv_ft", "structure c.g. height"),
    _scale_with_diameter("payload.sling.hull_points_z_ft", "sling hull points' height"),
    _lpu_y, _payload_hang, _structure_weight,
)
