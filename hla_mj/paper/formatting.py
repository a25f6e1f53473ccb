"""Number formatting shared by the report's stages and its Markdown: JSON-ready
values, within/outside marks, and numbers with a chosen precision."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["_clean", "_mark", "_num"]


def _clean(o):
    """JSON-ready: numpy to Python, NaN and inf to None, tuples to lists, keys to str."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (np.bool_,)):
        return bool(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        x = float(o)
        return x if math.isfinite(x) else None
    if isinstance(o, Path):
        return str(o)
    return o


def _mark(ok) -> str:
    return {True: "within", False: "**OUTSIDE**", None: "-"}[ok]


def _num(x, fmt: str = ".4g", missing: str = "n/a") -> str:
    """``x`` with format ``fmt`` (lists element by element); ``missing`` for None, NaN, inf."""
    if x is None:
        return missing
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_num(v, fmt, missing) for v in x) + "]"
    if isinstance(x, (int, float, np.floating)):
        return format(float(x), fmt) if math.isfinite(float(x)) else missing
    return str(x)
