"""Table 2 of the paper against the model: the tolerances (omega and 1/T within 20 %, zeta
within 0.05 or 25 %, same stability), the cell-by-cell comparison and modal-ratio rows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hla_mj.analysis.modes import TABLE2_LINES, ModeSet, analyze, wrap_phase_deg

__all__ = ["TOL_OMEGA", "TOL_ZETA_ABS", "TOL_ZETA_REL", "TOL_FREQUENCY_GOAL", "Table2Comparison",
           "compare_table2", "before_issue26"]


_KEY_TO_MODE = {"surge_inv_T": "surge", "heave_inv_T": "heave", "pitch": "pitch",
                "sway_yaw_1_inv_T": "sway-yaw 1", "sway_yaw_2_inv_T": "sway-yaw 2", "roll": "roll",
                "lateral_pendulum": "lateral pendulum", "longitudinal_pendulum": "longitudinal pendulum",
                "yaw_vibration": "yaw vibration", "heave_vibration": "heave vibration",
                "roll_vibration": "roll vibration", "pitch_vibration": "pitch vibration"}


TOL_OMEGA = 0.20      #: omega and 1/T within 20 %


TOL_ZETA_ABS = 0.05   #: zeta within 0.05 ...


TOL_ZETA_REL = 0.25   #: ... or 25 %


#: Issue 26's goal for the frequency and 1/T cells: within 10 % (same stability sign).
TOL_FREQUENCY_GOAL = 0.10


def before_issue26() -> dict:
    """Table 2 as the model gave it before issue 26 (a recorded regression, not a target:
    ``hla_mj/paper/table2_before_issue26.toml``), keyed by (line, mode, quantity)."""
    from importlib import resources

    import tomllib
    with resources.files("hla_mj").joinpath("paper/table2_before_issue26.toml").open("rb") as f:
        cells = tomllib.load(f)["cell"]
    return {(c["line"], c["mode"], c["quantity"]): c["model"] for c in cells}


def within_goal(quantity: str, paper: float, model: float | None) -> bool | None:
    """Issue 26's 10 % goal for a frequency or 1/T cell (None for a damping ratio)."""
    if quantity == "zeta":
        return None
    if model is None or not np.isfinite(model):
        return False
    same = quantity == "omega_rad_s" or np.sign(model) == np.sign(paper)
    return bool(abs(model - paper) <= TOL_FREQUENCY_GOAL * abs(paper) and same)


def _within(quantity: str, paper: float, model: float | None) -> tuple[bool, bool, bool]:
    """(within tolerance, same stability sign, cell ok)."""
    if model is None or not np.isfinite(model):
        return False, False, False
    d = abs(model - paper)
    if quantity == "zeta":
        tol = d <= TOL_ZETA_ABS or d <= TOL_ZETA_REL * abs(paper)
        sign = np.sign(model) == np.sign(paper)
    elif quantity == "omega":
        tol = d <= TOL_OMEGA * abs(paper)
        sign = True
    else:
        tol = d <= TOL_OMEGA * abs(paper)
        sign = np.sign(model) == np.sign(paper)
    return bool(tol), bool(sign), bool(tol and sign)


@dataclass
class Table2Comparison:
    """Side-by-side rows of Table 2 (and the modal ratios the text quotes)."""
    rows: list
    analyses: dict

    @property
    def roots_ok(self) -> bool:
        return all(r["ok"] for r in self.rows if r["ok"] is not None)

    def summary(self) -> dict:
        cells = [r for r in self.rows if r["ok"] is not None]
        by_line = {}
        for r in cells:
            b = by_line.setdefault(r["line"], [0, 0])
            b[0] += r["ok"]
            b[1] += 1
        return {"cells_within": sum(r["ok"] for r in cells), "cells": len(cells),
                "by_line": {k: f"{a}/{b}" for k, (a, b) in by_line.items()}}

    def as_dict(self) -> dict:
        return {"rule": "omega and 1/T within 20 %, zeta within 0.05 or 25 %, same stability sign",
                "rows": self.rows, "summary": self.summary()}

    def table(self) -> str:
        """Plain-text side-by-side table."""
        lines = [f"{'line':4} {'mode':24} {'quantity':26} {'paper':>16} {'model':>16}  mark"]
        for r in self.rows:
            mark = {True: "ok", False: "OUT", None: "-"}[r["ok"]]
            if r["ok"] is False and r.get("within_tolerance") and not r.get("same_stability"):
                mark = "OUT (sign)"
            lines.append(f"{r['line']:4} {r['mode']:24} {r['quantity']:26} {_fmt(r['paper']):>16} "
                         f"{_fmt(r['model']):>16}  {mark}")
        s = self.summary()
        lines.append(f"within tolerance: {s['cells_within']}/{s['cells']} cells "
                     + ", ".join(f"{k}: {v}" for k, v in s["by_line"].items()))
        return "\n".join(lines)


def _fmt(x) -> str:
    if x is None:
        return "n/a"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(y) for y in x) + "]"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def compare_table2(lines: str = "abcde", *, vehicle=None, speed_ft_s: float | None = None,
                   analyses: dict | None = None) -> Table2Comparison:
    """Model against the paper's Table 2, line by line, each cell marked.

    Parameters
    ----------
    lines : str
        Any of ``"abcde"``: a unloaded, b loaded (rigid payload), c slung
        (vehicle modes), d payload only (hull held in steady flight), e slung
        (payload modes).
    vehicle : Vehicle, optional
    speed_ft_s : float, optional
        Default the paper's 44 ft/s.
    analyses : dict, optional
        config -> :class:`ModalAnalysis` already computed (reused).

    Returns
    -------
    Table2Comparison
        ``rows``: dicts with ``line``, ``mode``, ``quantity`` (``1/T_1_s``,
        ``zeta``, ``omega_rad_s`` or a modal ratio), ``paper``, ``model``,
        ``within_tolerance``, ``same_stability`` and ``ok`` (None for the
        modal ratios, which are reported beside the paper's, unmarked).
    """
    from hla_mj.paper.published import published
    pub = published()
    V = float(speed_ft_s if speed_ft_s is not None else pub["flight_condition"]["reference_speed_ft_s"])
    an = dict(analyses or {})
    rows = []
    for L in lines:
        if L not in TABLE2_LINES:
            raise ValueError(f"lines: {L!r} is not one of {list(TABLE2_LINES)}")
        table, config, _ = TABLE2_LINES[L]
        if config not in an:
            an[config] = analyze(config, V, vehicle=vehicle, check_limits=False)
        ms = an[config].modes
        for key, val in pub["table2"][table].items():
            mname = _KEY_TO_MODE[key]
            m = ms.get(mname)
            if isinstance(val, list):
                for q, pv, mv in (("zeta", val[0], m.zeta if m is not None and m.oscillatory else None),
                                  ("omega_rad_s", val[1], m.omega if m is not None and m.oscillatory else None)):
                    tol, sign, ok = _within("zeta" if q == "zeta" else "omega", pv, mv)
                    rows.append({"line": L, "mode": mname, "quantity": q, "paper": pv, "model": mv,
                                 "within_tolerance": tol, "same_stability": sign, "ok": ok})
            else:
                mv = m.inv_T if (m is not None and not m.oscillatory) else None
                tol, sign, ok = _within("inv_T", val, mv)
                rows.append({"line": L, "mode": mname, "quantity": "1/T_1_s", "paper": val, "model": mv,
                             "within_tolerance": tol, "same_stability": sign, "ok": ok})
        rows += _ratio_rows(L, ms, pub["modal_ratios"])
    return Table2Comparison(rows, an)


def _ratio_rows(L: str, ms: ModeSet, pub: dict) -> list:
    def mr(name, key):
        m = ms.get(name)
        return None if m is None else m.modal_ratios.get(key)

    def share(name, comp):
        m = ms.get(name)
        if m is None or m.damping_share is None:
            return None
        return round(sum(m.damping_share.get(c, 0.0) for c in comp), 4)

    def dshare(name, comp):
        m = ms.get(name)
        if m is None or m.derivative_share is None:
            return None
        return round(sum(m.derivative_share.get(c, 0.0) for c in comp), 4)

    items = []
    if L == "a":
        items = [("heave", "|u:v:w|", pub["heave_u_v_w_unloaded"], mr("heave", "u_v_w")),
                 ("heave", "|theta:alpha|", pub["heave_theta_to_alpha_unloaded"], mr("heave", "theta_to_alpha")),
                 ("pitch", "|alpha:theta|", pub["pitch_alpha_to_theta_unloaded"], mr("pitch", "alpha_to_theta")),
                 # phases in (-180, 180] deg, the paper's too (it prints 273.3 for -86.7)
                 ("pitch", "theta leads w, deg", wrap_phase_deg(pub["pitch_theta_leads_w_deg"]),
                  mr("pitch", "theta_leads_w_deg")),
                 ("pitch", "theta leads u, deg", wrap_phase_deg(pub["pitch_theta_leads_u_deg"]),
                  mr("pitch", "theta_leads_u_deg")),
                 ("pitch", "rotors' damping share", pub["pitch_damping_share_of_rotors"],
                  share("pitch", ("rotors",))),
                 ("pitch", "rotors' share of M_q", pub["pitch_damping_share_of_rotors"],
                  dshare("pitch", ("rotors",))),
                 ("surge", "drag's damping share", pub["surge_damping_share_of_drag"],
                  share("surge", ("hull", "tail", "parasite drag"))),
                 ("surge", "drag's share of X_u", pub["surge_damping_share_of_drag"],
                  dshare("surge", ("hull", "tail", "parasite drag"))),
                 ("roll", "centre below c.v., ft", pub["roll_center_below_cv_ft"],
                  mr("roll", "roll_center_below_cv_ft"))]
    elif L == "c":
        items = [("pitch", "|alpha_h:theta_h:theta_p|", pub["coupled_pitch_alpha_h_theta_h_theta_p"],
                  mr("pitch", "alpha_h_theta_h_theta_p"))]
    elif L == "e":
        items = [("heave vibration", "|w_h:w_p|", pub["coupled_heave_vibration_w_h_to_w_p"],
                  mr("heave vibration", "w_h_to_w_p"))]
    return [{"line": L, "mode": m, "quantity": q, "paper": p, "model": v, "within_tolerance": None,
             "same_stability": None, "ok": None} for m, q, p, v in items]
