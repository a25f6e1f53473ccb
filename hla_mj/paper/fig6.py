"""Fig. 6's trends, as the paper states them, checked on a speed sweep
(:func:`hla_mj.analysis.sweep.speed_sweep`).
"""
from __future__ import annotations

import numpy as np

from hla_mj.analysis.sweep import SpeedSweep

__all__ = ["fig6_trends"]


def _mostly_increasing(y: np.ndarray) -> bool:
    y = y[np.isfinite(y)]
    if len(y) < 3:
        return False
    d = np.diff(y)
    return bool(y[-1] > y[0] and np.mean(d > 0) >= 0.75)


def fig6_trends(sw: SpeedSweep) -> dict:
    """The paper's Fig. 6 statements checked on a sweep (booleans and key numbers)."""
    V = sw.speeds_ft_s
    surge = sw.series("surge", "inv_T_1_s")
    sy2 = sw.series("sway-yaw 2", "inv_T_1_s")
    sy1 = sw.series("sway-yaw 1", "inv_T_1_s")
    heave = sw.series("heave", "inv_T_1_s")
    roll_z = sw.series("roll", "zeta")
    pitch_z = sw.series("pitch", "zeta")
    pitch_w = sw.series("pitch", "omega_rad_s")
    out = {
        "surge_inv_T_grows": _mostly_increasing(surge),
        "sway_yaw_2_inv_T_grows": _mostly_increasing(sy2),
        "sway_yaw_1_more_unstable": _mostly_increasing(-sy1),
        "sway_yaw_1_divergent_at_44": None,
        "heave_damping_improves": _mostly_increasing(heave),
        "roll_damping_rises": _mostly_increasing(roll_z),
        "roll_zeta_at_max_speed": float(roll_z[-1]) if np.isfinite(roll_z[-1]) else None,
        "pitch_frequency_falls": bool(np.isfinite(pitch_w).sum() >= 2
                                      and pitch_w[np.isfinite(pitch_w)][-1] < pitch_w[np.isfinite(pitch_w)][0]),
    }
    i44 = int(np.argmin(np.abs(V - 44.0)))
    out["sway_yaw_1_divergent_at_44"] = bool(np.isfinite(sy1[i44]) and sy1[i44] < 0)
    # pitch stability boundary: first speed where the pair is unstable or split
    boundary = None
    for i in range(len(V)):
        split = any(m["name"].startswith("pitch ") for m in (sw.modes[i] or []))
        if split or (np.isfinite(pitch_z[i]) and pitch_z[i] < 0):
            if i > 0 and np.isfinite(pitch_z[i]) and np.isfinite(pitch_z[i - 1]) and pitch_z[i - 1] > 0:
                boundary = float(V[i - 1] + (V[i] - V[i - 1]) * pitch_z[i - 1] / (pitch_z[i - 1] - pitch_z[i]))
            else:
                boundary = float(V[i])
            break
    out["pitch_unstable_from_ft_s"] = boundary
    last = sw.modes[-1] or []
    p12 = [m for m in last if m["name"] in ("pitch 1", "pitch 2")]
    out["pitch_two_divergences_at_max_speed"] = bool(len(p12) == 2 and all(m["inv_T_1_s"] < 0 for m in p12))
    out["pitch_split_from_ft_s"] = next((float(V[i]) for i in range(len(V))
                                         if any(m["name"] == "pitch 1" for m in (sw.modes[i] or []))), None)
    return out
