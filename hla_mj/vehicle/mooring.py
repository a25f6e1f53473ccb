"""The mast and its coupling: the mooring data of a vehicle folder.

The mooring is data beside the vehicle file (``models/<vehicle>/mooring.toml``,
one ``[mooring]`` table, paper units with the unit in the key, each value with
its source or reasoning). :func:`load_mooring` reads and checks it and converts
it to SI once.

Fields
------
``mast_height_ft``
    Height of the masthead (the coupling's pivot) above the ground.
``fitting_ft``
    The nose fitting on the hull, body axes (x fwd, y right, z down) from the
    c.v.; default on the hull axis at the nose, ``[length/2, 0, 0]``. It must
    lie on the hull (within :data:`FITTING_TOLERANCE_FT` of its outline).
``fitting_type``
    ``"ball"``: free in yaw, pitch and roll (the only type so far).
``weak_link_break_load_lb``
    The masthead load, lb (magnitude), at which the weak link parts.
``heaviness_lb``
    Static heaviness after weigh-off (weight minus static lift), lb; default 0,
    the usual mast practice.
``lpus``
    ``"off"``: rotors and propellers stopped (no thrust, no rotor damping; their
    parasite drag stays); ``"hold"``: the rotors carry the heaviness.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.geometry import hull_radius
from hla_mj.core.validation import (
    ParameterError,
    check_keys,
    check_structure,
    did_you_mean,
    get_float,
    get_str,
    get_table,
    get_vec,
    read_toml,
)

__all__ = ["MooringDef", "load_mooring", "mooring_path", "mooring_from_dict", "FITTING_TOLERANCE_FT",
           "LPU_STATES"]

#: How far, ft, the nose fitting may lie outside the hull outline (the fitting's own size).
FITTING_TOLERANCE_FT = 1.0
#: The LPU states on the mast.
LPU_STATES = ("off", "hold")


@dataclass(frozen=True)
class MooringDef:
    """The mast and its coupling (SI; positions in the paper's body axes from the c.v.).

    Attributes
    ----------
    mast_height : float
        Masthead height above the ground, m.
    fitting_b : ndarray (3,)
        Nose fitting, hull body axes (x fwd, y right, z down) from the c.v., m.
    fitting_type : str
        ``"ball"``.
    break_load : float
        Weak-link break load (magnitude of the masthead force), N.
    heaviness : float
        Static heaviness after weigh-off (weight minus static lift), N.
    lpus : str
        ``"off"`` or ``"hold"``.
    mast_diameter : float
        Diameter of the mast's visible geometry, m (scenery only).
    path : Path or None
        The file it came from.
    """
    mast_height: float
    fitting_b: np.ndarray
    fitting_type: str
    break_load: float
    heaviness: float
    lpus: str
    mast_diameter: float
    path: Path | None = None

    def with_(self, **kw: Any) -> "MooringDef":
        """A copy with some fields replaced (SI), re-checked for sign and choice."""
        new = replace(self, **kw)
        if new.break_load <= 0.0:
            raise ParameterError(f"mooring.weak_link_break_load_lb: {new.break_load / units.LBF:g} lb "
                                 f"is outside the accepted range (0, 1e+08] lb")
        if new.lpus not in LPU_STATES:
            raise ParameterError(f"mooring.lpus: expected one of {list(LPU_STATES)}, got {new.lpus!r}")
        return new


def mooring_path(vehicle) -> Path:
    """The vehicle folder's mooring file (``mooring.toml`` beside the vehicle file)."""
    return Path(vehicle.path).parent / "mooring.toml"


def load_mooring(vehicle, path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
                 ) -> MooringDef:
    """Read the mooring file of ``vehicle`` (default :func:`mooring_path`), with the keys
    of its ``[mooring]`` table in ``overrides`` replaced (paper units, as in the file).

    Raises
    ------
    ParameterError
        A field missing, out of range, or a fitting off the hull; the message
        names the field (``mooring.<key>``) and the accepted range.
    """
    p = Path(path) if path is not None else mooring_path(vehicle)
    raw = read_toml(p, "mooring file (the moored configuration needs a [mooring] table beside the vehicle file)")
    if overrides:
        raw = {**raw, "mooring": {**(raw.get("mooring") if isinstance(raw.get("mooring"), Mapping) else {}),
                                  **overrides}}
    return mooring_from_dict(raw, vehicle, p)


def mooring_from_dict(raw: Mapping[str, Any], vehicle, path: Path | None = None) -> MooringDef:
    """Validate a parsed mooring file (paper units) against ``vehicle`` and convert to SI."""
    check_structure(raw, "")
    check_keys(raw, ["mooring"], "mooring file")
    t = get_table(raw, "mooring", "")
    known = {"mast_height_ft", "fitting_ft", "fitting_type", "weak_link_break_load_lb", "heaviness_lb",
             "lpus", "mast_diameter_ft"}
    for k in t:
        if k not in known:
            raise ParameterError(f"mooring.{k}: unknown key{did_you_mean(k, sorted(known))} (known: {sorted(known)})")
    L = vehicle.hull_length
    L_ft = L / units.FT
    h = get_float(t, "mast_height_ft", "mooring", 0.0, 2000.0, lo_open=True, unit="ft") * units.FT
    fit = get_vec(t, "fitting_ft", "mooring", 3, -L_ft, L_ft, unit="ft",
                  default=[0.5 * L_ft, 0.0, 0.0]) * units.FT
    _check_fitting_on_hull(fit, vehicle)
    kind = get_str(t, "fitting_type", "mooring", ("ball",), default="ball")
    brk = get_float(t, "weak_link_break_load_lb", "mooring", 0.0, 1e8, lo_open=True, unit="lb") * units.LBF
    heavy = get_float(t, "heaviness_lb", "mooring", -1e6, 1e6, unit="lb", default=0.0) * units.LBF
    lpus = get_str(t, "lpus", "mooring", LPU_STATES, default="off")
    dm = get_float(t, "mast_diameter_ft", "mooring", 0.1, 100.0, unit="ft", default=6.0) * units.FT
    return MooringDef(mast_height=h, fitting_b=fit, fitting_type=kind, break_load=brk, heaviness=heavy,
                      lpus=lpus, mast_diameter=dm, path=path)


def _check_fitting_on_hull(fit_b: np.ndarray, vehicle) -> None:
    """The fitting must lie on the hull: inside its outline grown by the tolerance."""
    L, D, n = vehicle.hull_length, vehicle.hull_diameter, vehicle.hull_profile_exponent
    tol = FITTING_TOLERANCE_FT * units.FT
    x, y, z = (float(c) for c in fit_b)
    s = 0.5 * L - x                                    # station from the nose
    r = float(np.hypot(y, z))
    r_hull = float(hull_radius(np.clip(s, 0.0, L), L, D, n))
    off = float(np.hypot(max(-s, s - L, 0.0), max(r - r_hull, 0.0)))   # distance outside the outline
    if off > tol:
        raise ParameterError(
            f"mooring.fitting_ft: [{x / units.FT:.1f}, {y / units.FT:.1f}, {z / units.FT:.1f}] ft is "
            f"{off / units.FT:.1f} ft off the hull; the fitting must lie on the hull (within "
            f"{FITTING_TOLERANCE_FT:g} ft of its outline: stations x in [{-0.5 * L / units.FT:g}, "
            f"{0.5 * L / units.FT:g}] ft from the c.v., radius up to the profile's)")
