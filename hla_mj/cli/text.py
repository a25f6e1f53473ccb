"""Text output of the command line: numbers to sensible significant figures, matrices and
parallel arrays as aligned tables, long outputs summarized with a pointer to ``--json``
(whose output is the full result, unchanged).

The keys of a result name their units (``power_hp``, ``speeds_ft_s``); a table's column
headers are those keys, so every column says its unit.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

__all__ = ["fmt_num", "render", "table", "sweep_table", "moored_sweep_table", "closed_loop_text"]

#: Lists longer than this are summarized in text (all of it in --json).
LONG = 8
#: Significant figures of a number in text.
SIG = 4


def fmt_num(x: Any, sig: int = SIG, zero: float = 0.0) -> str:
    """A number for reading: ``sig`` significant figures, whole numbers from 10^4 up
    without a decimal point (114712, not 1.147e+05), ``|x| <= zero`` as 0, None as -."""
    if x is None:
        return "-"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        try:
            x = float(x)            # numpy scalars
        except (TypeError, ValueError):
            return str(x)
    if isinstance(x, int):
        return str(x)
    if not math.isfinite(x):
        return str(x)
    if abs(x) <= zero or x == 0.0:
        return "0"
    if 1e4 <= abs(x) < 1e15:
        return f"{x:.0f}"
    return f"{x:.{sig}g}"


def _is_num(x: Any) -> bool:
    if isinstance(x, bool):
        return False
    if x is None or isinstance(x, (int, float)):
        return True
    return type(x).__module__ == "numpy" and getattr(x, "ndim", 1) == 0


def _is_matrix(x: Any) -> bool:
    return (isinstance(x, (list, tuple)) and len(x) > 0 and all(isinstance(r, (list, tuple)) for r in x)
            and all(_is_num(v) for r in x for v in r))


def table(rows: Sequence[Sequence[Any]], header: Sequence[str] | None = None, indent: str = "",
          zero: float = 0.0) -> str:
    """Aligned columns: text left, numbers right (``fmt_num``)."""
    cells = [[fmt_num(v, zero=zero) if _is_num(v) else str(v) for v in r] for r in rows]
    allr = ([list(header)] if header else []) + cells
    w = [max(len(r[j]) for r in allr if j < len(r)) for j in range(max(len(r) for r in allr))]
    num = [all(_is_num(r[j]) for r in rows if j < len(r)) for j in range(len(w))]

    def line(r):
        return indent + "  ".join(c.rjust(w[j]) if num[j] else c.ljust(w[j]) for j, c in enumerate(r)).rstrip()
    out = [line(r) for r in allr]
    if header:
        out.insert(1, indent + "  ".join("-" * x for x in w))
    return "\n".join(out)


def _matrix_zero(m) -> float:
    mx = max((abs(float(v)) for r in m for v in r if v is not None), default=0.0)
    return 1e-9 * mx


def _summary_of_list(v: Sequence) -> str:
    nums = [float(x) for x in v if _is_num(x) and x is not None]
    if nums and len(nums) == len([x for x in v if x is not None]):
        return (f"{len(v)} values, {fmt_num(v[0])} ... {fmt_num(v[-1])} (min {fmt_num(min(nums))}, "
                f"max {fmt_num(max(nums))}); --json for all")
    return f"{len(v)} items; --json for all"


def _labelled_matrices(d: Mapping) -> bool:
    return ("rows" in d and "columns" in d
            and any(isinstance(x, Mapping) and _is_matrix(x.get("matrix")) for x in d.values()))


def _render_labelled(d: Mapping, ind: str) -> list[str]:
    out = []
    for k, x in d.items():
        if k in ("rows", "columns"):
            continue
        if isinstance(x, Mapping) and _is_matrix(x.get("matrix")):
            for mk, mv in x.items():
                if _is_matrix(mv) and len(mv) == len(d["rows"]):
                    out.append(f"{ind}{k} {mk}:")
                    out.append(table([[r, *row] for r, row in zip(d["rows"], mv)], ["", *d["columns"]],
                                     ind + "  ", zero=_matrix_zero(mv)))
                else:
                    out.append(f"{ind}{k} {mk}: {_inline(mv)}")
        else:
            out.extend(_render(k, x, ind))
    return out


def _inline(v: Any) -> str:
    if _is_num(v):
        return fmt_num(v)
    if isinstance(v, (list, tuple)):
        if len(v) > LONG:
            return _summary_of_list(v)
        return "[" + ", ".join(_inline(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k}: {_inline(x)}" for k, x in v.items()) + "}"
    return str(v)


def _columns(d: Mapping) -> tuple[list[str], int]:
    """Keys of ``d`` holding equally long (> LONG) lists of numbers: one table."""
    lens: dict[int, list[str]] = {}
    for k, v in d.items():
        if isinstance(v, (list, tuple)) and len(v) > LONG and all(_is_num(x) for x in v):
            lens.setdefault(len(v), []).append(k)
    if not lens:
        return [], 0
    n, keys = max(lens.items(), key=lambda kv: len(kv[1]))
    return (keys, n) if len(keys) >= 2 else ([], 0)


def _render(k: str, v: Any, ind: str) -> list[str]:
    if isinstance(v, Mapping):
        if not v:
            return [f"{ind}{k}: none"]
        body = _render_labelled(v, ind + "  ") if _labelled_matrices(v) else _render_dict(v, ind + "  ")
        return [f"{ind}{k}:", *body]
    if _is_matrix(v):
        return [f"{ind}{k}:", table(v, None, ind + "  ", zero=_matrix_zero(v))]
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, Mapping) for x in v):
        if len(v) > LONG:
            return [f"{ind}{k}: {_summary_of_list(v)}"]
        out = [f"{ind}{k}:"]
        for x in v:
            out.extend(_render("-", x, ind + "  "))
        return out
    return [f"{ind}{k}: {_inline(v)}"]


def _render_dict(d: Mapping, ind: str = "") -> list[str]:
    keys, _ = _columns(d)
    out = []
    done = False
    for k, v in d.items():
        if k in keys:
            if not done:
                out.append(table(list(zip(*(d[c] for c in keys))), keys, ind))
                done = True
            continue
        out.extend(_render(str(k), v, ind))
    return out


def render(obj: Any) -> str:
    """A result (dict of scalars, lists, tables) as text."""
    if isinstance(obj, Mapping):
        return "\n".join(_render_dict(obj))
    return _inline(obj)


def sweep_table(res: Mapping) -> str:
    """``modes --sweep``: one row a mode, one column a speed, each cell the root in the
    paper's notation ((1/T) real, [zeta, omega] pair); the rest summarized."""
    speeds = res["speeds_ft_s"]
    rows = _modes_by_column(res["modes"])
    out = [f"config: {res.get('config')}   modes against speed ((1/T) 1/s, [zeta, omega rad/s])",
           table(rows, ["mode \\ speed_ft_s", *(fmt_num(s) for s in speeds)])]
    for k, v in res.items():
        if k not in ("config", "speeds_ft_s", "modes"):
            out.extend(_render(k, v, ""))
    out.append("(--json for eigenvalues, modal ratios and damping shares)")
    return "\n".join(out)


def _mode_notation(m: Mapping) -> str:
    """A root in the paper's notation from its fields: [zeta, omega] a pair, (1/T) a real root."""
    if m.get("notation"):
        return m["notation"]
    if m.get("omega_rad_s") is not None and m.get("zeta") is not None and m.get("imag_rad_s", 1.0) != 0.0:
        return f"[{fmt_num(m['zeta'], 3)}, {fmt_num(m['omega_rad_s'], 3)}]"
    if m.get("inv_T_1_s") is not None:
        return f"({fmt_num(m['inv_T_1_s'], 3)})"
    if m.get("real_1_s") is not None:
        return f"({fmt_num(-m['real_1_s'], 3)})"
    return ""


def _modes_by_column(columns: Sequence[Sequence[Mapping]]) -> list[list[str]]:
    """Rows ``[name, cell per column]`` of modes listed column by column (a sweep point each)."""
    names: list[str] = []
    cells: dict[str, dict[int, str]] = {}
    for j, modes in enumerate(columns):
        for m in modes or []:
            n = m.get("name", "?")
            if n not in cells:
                names.append(n)
                cells[n] = {}
            cells[n][j] = _mode_notation(m)
    return [[n, *(cells[n].get(j, "") for j in range(len(columns)))] for n in names]


def moored_sweep_table(res: Mapping) -> str:
    """``moor --sweep`` (and ``modes --config moored --sweep``): one row a wind speed with the
    riding equilibrium and its mast load, then the riding and head-to-wind modes against wind
    speed in the paper's notation."""
    rows = res["sweep"]
    head = ["wind_ft_s", "converged", "heading_deg", "sideslip_deg", "theta_deg", "phi_deg",
            "mast_load_total_lb", "mast_load_downwind_lb", "mast_load_crosswind_lb", "head_to_wind_stable",
            "n_equilibria"]
    body = []
    for r in rows:
        ml = r.get("mast_load_lb") or {}
        body.append([r["wind_ft_s"], "yes" if r.get("converged") else "no", r.get("heading_deg"),
                     r.get("sideslip_deg"), r.get("theta_deg"), r.get("phi_deg"), ml.get("total"),
                     ml.get("downwind"), ml.get("crosswind"),
                     {True: "yes", False: "no", None: "-"}[r.get("head_to_wind_stable")], r.get("n_equilibria")])
    winds = [fmt_num(r["wind_ft_s"]) for r in rows]
    out = ["riding equilibrium against wind speed:", table(body, head, "  ")]
    for key, what in (("riding_modes", "riding"), ("head_to_wind_modes", "head-to-wind")):
        mrows = _modes_by_column([r.get(key) or [] for r in rows])
        if mrows:
            out += [f"{what} modes against wind speed ((1/T) 1/s, [zeta, omega rad/s]):",
                    table(mrows, ["mode \\ wind_ft_s", *winds], "  ")]
    for k, v in res.items():
        if k != "sweep":
            out.extend(_render(k, v, ""))
    out.append("(--json for every root and the full mast load)")
    return "\n".join(out)


def closed_loop_text(res: Mapping) -> str:
    """``modes --closed-loop``: the closed-loop roots as a table, open-loop roots beside."""
    head = {k: v for k, v in res.items() if not isinstance(v, (list, dict))}
    out = _render_dict(head)
    cols = ("group", "notation", "zeta", "omega_rad_s", "period_s", "time_to_half_amplitude_s")

    def rows(ms):
        return [[m.get("name", ""), *(m.get(c) if c in m else "" for c in cols)] for m in ms]
    for key in ("modes", "payload_modes"):
        if res.get(key):
            out += [f"{key} (closed loop):", table(rows(res[key]), ["name", *cols], "  ")]
    if res.get("open_loop_roots"):
        ol = res["open_loop_roots"]
        if all(isinstance(m, Mapping) for m in ol):
            out += ["open_loop_roots:", table(rows(ol), ["name", *cols], "  ")]
        elif _is_matrix(ol) and all(len(r) == 2 for r in ol):
            out += ["open_loop_roots (controls fixed), 1/s:", table(ol, ["real", "imaginary"], "  ")]
        else:
            out.append(f"open_loop_roots: {_inline(ol)}")
    rest = {k: v for k, v in res.items() if isinstance(v, (list, dict)) and k not in
            ("modes", "payload_modes", "open_loop_roots")}
    out += _render_dict(rest)
    out.append("(--json for eigenvalues, participation and modal ratios)")
    return "\n".join(out)
