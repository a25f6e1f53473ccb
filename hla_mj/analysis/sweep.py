"""Mode migration with speed: trims and linearizes at each speed and names the modes (the
data behind Fig. 6).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hla_mj.analysis.modes import modes
from hla_mj.core import units

__all__ = ["SpeedSweep", "speed_sweep", "trims_along"]


# --------------------------------------------------------------------------- Fig. 6
@dataclass
class SpeedSweep:
    """Roots against trimmed axial speed (the paper's Fig. 6)."""
    config: str
    speeds_ft_s: np.ndarray
    modes: list               #: per speed: list of mode dicts (``Mode.as_dict``), or None
    failures: dict            #: speed -> message
    beyond_limits: dict       #: speed -> True where a control exceeds its limit at trim

    def series(self, name: str, quantity: str) -> np.ndarray:
        """One mode's quantity (``inv_T_1_s``, ``zeta``, ``omega_rad_s``, ``re``, ``im``) per speed."""
        out = np.full(len(self.speeds_ft_s), np.nan)
        for i, ms in enumerate(self.modes):
            for m in ms or ():
                if m["name"] == name:
                    if quantity == "re":
                        out[i] = m["eigenvalue"][0]
                    elif quantity == "im":
                        out[i] = m["eigenvalue"][1]
                    else:
                        out[i] = m.get(quantity, np.nan)
        return out

    def as_dict(self) -> dict:
        return {"config": self.config, "speeds_ft_s": self.speeds_ft_s.tolist(),
                "modes": [[{k: m[k] for k in ("name", "eigenvalue", "notation", "inv_T_1_s", "zeta",
                                              "omega_rad_s") if k in m} for m in ms or []]
                          for ms in self.modes],
                "failures": {str(k): v for k, v in self.failures.items()},
                "beyond_control_limits": {str(k): v for k, v in self.beyond_limits.items()}}


def trims_along(speeds_ft_s: Sequence[float], config: str, *, vehicle=None, progress: bool | None = None,
                label: str = "modes"):
    """``(speed_ft_s, ship, operating point or None, error or None)`` at each axial speed.

    One ship of ``config`` is trimmed at each speed in turn (alpha = 0, without the
    control-limit check: a linearization needs only the equilibrium) and closed at the
    end; a failed trim yields its message instead of a point.
    """
    from hla_mj.analysis.trim import TrimError, trim
    from hla_mj.core.progress import progress as _progress
    from hla_mj.simulation.airship import Airship
    ship = Airship(vehicle, config=config)
    try:
        for V in _progress(np.asarray(list(speeds_ft_s), dtype=float), f"{label} {config}", progress):
            try:
                op = trim(ship, speed=float(V) * units.FT, check_limits=False)
            except TrimError as e:
                yield float(V), ship, None, str(e)
                continue
            yield float(V), ship, op, None
    finally:
        ship.close()


def speed_sweep(speeds_ft_s: Sequence[float] = tuple(range(0, 141, 10)), config: str = "unloaded", *,
                vehicle=None, progress: bool | None = None) -> SpeedSweep:
    """Trim, linearize and name the modes at each axial speed (alpha = 0 trims).

    Trims are computed without the control-limit check (a point beyond a
    limit is flagged in ``beyond_limits``, not dropped), as a linearization
    needs only the equilibrium.
    """
    from hla_mj.analysis.linearize import linearize
    speeds = np.asarray(list(speeds_ft_s), dtype=float)
    out, fails, beyond = [], {}, {}
    for V, ship, op, err in trims_along(speeds, config, vehicle=vehicle, progress=progress):
        if op is None:
            fails[V] = err
            out.append(None)
            continue
        beyond[V] = bool(np.min(op.limit_margin) < 0.0)
        ms = modes(linearize(op, ship))
        out.append([m.as_dict() for m in ms])
    return SpeedSweep(config, speeds, out, fails, beyond)
