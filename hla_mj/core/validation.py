"""Checked reading of parameter tables (vehicle, controller, experiment files).

Every reader names the offending field by its dotted path and states the
accepted range, so that a user editing a TOML file sees at once what to fix.
"""
from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import tomllib

__all__ = ["ParameterError", "get_float", "get_vec", "get_int", "get_str",
           "get_bool", "get_table", "check_range", "check_keys", "did_you_mean", "read_toml"]


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type, non-finite or out of range."""


_MISSING = object()


def _fmt_range(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


def check_range(value: float, path: str, lo: float = -math.inf, hi: float = math.inf,
                lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Return ``value`` as float if finite and inside the range, else raise."""
    rng = _fmt_range(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{path}: expected a number in {rng}, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{path}: expected a finite number in {rng}, got {v!r}")
    if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ParameterError(f"{path}: {v:g} is outside the accepted range {rng}")
    return v


def get_table(d: Mapping[str, Any], key: str, path: str) -> Mapping[str, Any]:
    """Return the sub-table ``d[key]``; raise naming ``path.key`` if absent."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        raise ParameterError(f"{full}: missing table")
    v = d[key]
    if not isinstance(v, Mapping):
        raise ParameterError(f"{full}: expected a table, got {type(v).__name__}")
    return v


def get_float(d: Mapping[str, Any], key: str, path: str, lo: float = -math.inf,
              hi: float = math.inf, *, lo_open: bool = False, hi_open: bool = False,
              unit: str = "", default: Any = _MISSING) -> float:
    """Read a finite float ``d[key]`` in the given range.

    Parameters
    ----------
    d : mapping
        The TOML table.
    key : str
        Field name, normally ending in its unit (``length_ft``).
    path : str
        Dotted path of ``d`` in the file, used in error messages.
    lo, hi : float
        Accepted range (closed unless ``lo_open``/``hi_open``).
    unit : str
        Unit shown in error messages.
    default : optional
        Value when the key is absent; without it a missing key is an error.
    """
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            rng = _fmt_range(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")
            raise ParameterError(f"{full}: missing (expected a number in {rng})")
        return default
    return check_range(d[key], full, lo, hi, lo_open, hi_open, unit)


def get_vec(d: Mapping[str, Any], key: str, path: str, n: int, lo: float = -math.inf,
            hi: float = math.inf, *, unit: str = "", default: Any = _MISSING) -> np.ndarray:
    """Read a list of ``n`` finite floats, each in ``[lo, hi]``."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise ParameterError(f"{full}: missing (expected a list of {n} numbers in "
                                 f"{_fmt_range(lo, hi, False, False)} {unit})".rstrip())
        return np.asarray(default, dtype=float)
    v = d[key]
    if not isinstance(v, Sequence) or isinstance(v, str) or len(v) != n:
        raise ParameterError(f"{full}: expected a list of {n} numbers, got {v!r}")
    return np.array([check_range(x, f"{full}[{i}]", lo, hi, unit=unit)
                     for i, x in enumerate(v)], dtype=float)


def get_int(d: Mapping[str, Any], key: str, path: str, lo: int, hi: int,
            default: Any = _MISSING) -> int:
    """Read an integer in ``[lo, hi]``."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise ParameterError(f"{full}: missing (expected an integer in [{lo}, {hi}])")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
        raise ParameterError(f"{full}: expected an integer in [{lo}, {hi}], got {v!r}")
    return int(v)


def get_str(d: Mapping[str, Any], key: str, path: str, choices: Sequence[str] | None = None,
            default: Any = _MISSING) -> str:
    """Read a string, optionally one of ``choices``."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise ParameterError(f"{full}: missing" + (f" (one of {list(choices)})" if choices else ""))
        return default
    v = d[key]
    if not isinstance(v, str) or (choices is not None and v not in choices):
        raise ParameterError(f"{full}: expected " + (f"one of {list(choices)}" if choices else "a string")
                             + f", got {v!r}")
    return v


def get_bool(d: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> bool:
    """Read a boolean."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise ParameterError(f"{full}: missing (expected true or false)")
        return default
    v = d[key]
    if not isinstance(v, bool):
        raise ParameterError(f"{full}: expected true or false, got {v!r}")
    return v


def did_you_mean(name: str, candidates: Sequence[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``candidates``, or ``""``."""
    close = difflib.get_close_matches(str(name), [str(c) for c in candidates], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(table: Mapping[str, Any], allowed: Sequence[str], path: str) -> None:
    """Raise naming ``path`` if ``table`` has keys outside ``allowed``.

    Each unknown key is followed by the closest accepted one, if any is
    close: ``trim: unknown key(s) 'speed_fts' (did you mean 'speed_ft_s'?);
    accepted: [...]``.
    """
    bad = sorted(set(map(str, table)) - set(map(str, allowed)))
    if bad:
        named = ", ".join(f"{b!r}{did_you_mean(b, list(allowed))}" for b in bad)
        raise ParameterError(f"{path}: unknown key(s) {named}; accepted: {sorted(map(str, allowed))}")


def read_toml(path: str | Path, what: str = "file") -> dict:
    """Parse a TOML file; a missing file or bad TOML raises ParameterError naming the file
    (``what``: the kind of file, for the message)."""
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{p}: {what} not found")
    with open(p, "rb") as f:
        try:
            return tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise ParameterError(f"{p}: not valid TOML: {e}") from None
