"""Checked reading of parameter tables (vehicle, controller, experiment files).

Every reader names the offending field by its dotted path and states the
accepted range, so that a user editing a TOML file sees at once what to fix.
"""
from __future__ import annotations

import difflib
import math
from collections.abc import Mapping as _MappingABC
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
import tomllib

__all__ = ["ParameterError", "ResourceError", "get_float", "get_vec", "get_int", "get_str",
           "get_bool", "get_table", "check_range", "check_keys", "did_you_mean", "read_toml",
           "check_structure", "check_file_name", "CheckedTable", "MAX_MAGNITUDE", "MAX_DEPTH", "MAX_STRING", "MAX_ITEMS",
           "MAX_FILE_BYTES"]

#: Bounds on what any input file (vehicle, controller, experiment, campaign) may hold,
#: checked before any value is used. No physical quantity of a heavy-lift airship in
#: the files' units comes near 1e12 (the largest, the hull volume, is ~1e7 ft^3), so a
#: range open at either end is closed there: a number beyond it is a typo, and would
#: overflow MuJoCo or the force models instead of giving an error.
MAX_MAGNITUDE = 1e12
#: Tables and arrays nested deeper than this (the deepest file we read nests 4).
MAX_DEPTH = 32
#: Characters of one string or key (a description, a path, a name).
MAX_STRING = 4096
#: Elements of one array, or keys of one table (the longest, a gain schedule, has ~10).
MAX_ITEMS = 100_000
#: Bytes of one file (the vehicle file is ~10 KiB).
MAX_FILE_BYTES = 4 << 20
#: TOML's integers are 64-bit (the TOML spec); Python reads any size.
_INT64 = 2 ** 63


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type, non-finite or out of range."""


class ResourceError(RuntimeError):
    """The machine refused what a valid input asked for: a disk that filled up or an output
    that could not be written during the work, a scheduler that could not be reached.
    The command line shows it in one line, exit code 4."""


_MISSING = object()


def _missing(d: Mapping[str, Any], key: str, full: str, expected: str) -> "ParameterError":
    """The error for a missing key, pointing at a present key that looks like a misspelling of it."""
    close = difflib.get_close_matches(key, [k for k in d if isinstance(k, str)], n=1, cutoff=0.6)
    hint = f"; the table has {close[0]!r}: a misspelling?" if close else ""
    return ParameterError(f"{full}: missing (expected {expected}){hint}")


def _fmt_range(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


def check_range(value: float, path: str, lo: float = -math.inf, hi: float = math.inf,
                lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Return ``value`` as float if finite and inside the range, else raise."""
    if lo < -MAX_MAGNITUDE:
        lo, lo_open = -MAX_MAGNITUDE, False
    if hi > MAX_MAGNITUDE:
        hi, hi_open = MAX_MAGNITUDE, False
    rng = _fmt_range(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{path}: expected a number in {rng}, got {_short(value)}")
    try:
        v = float(value)
    except OverflowError:           # an integer beyond any float
        raise ParameterError(f"{path}: {_short(value)} is outside the accepted range {rng}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{path}: expected a finite number in {rng}, got {v!r}")
    if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ParameterError(f"{path}: {v:g} is outside the accepted range {rng}")
    return v


def _short(value: Any, n: int = 60) -> str:
    """``repr`` of a value cut to ``n`` characters (a huge number or string in a message)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10 ** 40:
        return f"an integer of {len(str(abs(value)))} digits"
    r = repr(value)
    return r if len(r) <= n else f"{r[:n]}... ({len(r)} characters)"


#: Bytes of one file or folder name (NAME_MAX of Linux and macOS).
_NAME_MAX = 255


def check_file_name(name: str, path: str) -> str:
    """``name`` (a file path a file names) if the system can look it up: no part longer
    than 255 bytes, at most :data:`MAX_STRING` characters, no NUL; else ParameterError
    naming ``path`` (the OSError of a lookup before)."""
    if not isinstance(name, str):
        raise ParameterError(f"{path}: expected a file name, got {_short(name)}")
    long = [q for q in Path(name).parts if len(q.encode("utf-8", "surrogatepass")) > _NAME_MAX]
    if "\0" in name or len(name) > MAX_STRING or long:
        raise ParameterError(f"{path}: {_short(name)} is not a usable file name"
                             + (f" (a part of {len(long[0])} characters; at most {_NAME_MAX})" if long else ""))
    return name


def check_structure(data: Any, where: str = "file") -> None:
    """Raise :class:`ParameterError` if a parsed file holds more than any reader takes:
    tables or arrays nested deeper than :data:`MAX_DEPTH`, an array or table of more
    than :data:`MAX_ITEMS`, a string or key longer than :data:`MAX_STRING`, an integer
    beyond TOML's 64 bits. Walks with its own stack (no recursion limit to meet)."""
    stack = [(data, where, 0)]
    while stack:
        v, path, depth = stack.pop()
        if isinstance(v, (Mapping, list, tuple)):
            if depth >= MAX_DEPTH:
                raise ParameterError(f"{path}: tables and arrays nested deeper than {MAX_DEPTH} levels")
            if len(v) > MAX_ITEMS:
                raise ParameterError(f"{path}: {len(v)} elements, more than the {MAX_ITEMS} accepted")
            if isinstance(v, Mapping):
                for k, x in v.items():
                    if isinstance(k, str) and len(k) > MAX_STRING:
                        raise ParameterError(f"{path}: a key of {len(k)} characters, more than the "
                                             f"{MAX_STRING} accepted")
                    stack.append((x, f"{path}.{k}" if path else str(k), depth + 1))
            else:
                stack.extend((x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v))
        elif isinstance(v, str) and len(v) > MAX_STRING:
            raise ParameterError(f"{path}: a string of {len(v)} characters, more than the {MAX_STRING} accepted")
        elif isinstance(v, int) and not isinstance(v, bool) and not -_INT64 <= v < _INT64:
            raise ParameterError(f"{path}: {_short(v)} is beyond a 64-bit integer (TOML's range)")


def get_table(d: Mapping[str, Any], key: str, path: str) -> Mapping[str, Any]:
    """Return the sub-table ``d[key]``; raise naming ``path.key`` if absent."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        raise _missing(d, key, full, "a table")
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
            raise _missing(d, key, full, f"a number in {rng}")
        return default
    return check_range(d[key], full, lo, hi, lo_open, hi_open, unit)


def get_vec(d: Mapping[str, Any], key: str, path: str, n: int, lo: float = -math.inf,
            hi: float = math.inf, *, unit: str = "", default: Any = _MISSING) -> np.ndarray:
    """Read a list of ``n`` finite floats, each in ``[lo, hi]``."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise _missing(d, key, full, f"a list of {n} numbers in {_fmt_range(lo, hi, False, False)} {unit}".rstrip())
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
            raise _missing(d, key, full, f"an integer in [{lo}, {hi}]")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
        raise ParameterError(f"{full}: expected an integer in [{lo}, {hi}], got {_short(v)}")
    return int(v)


def get_str(d: Mapping[str, Any], key: str, path: str, choices: Sequence[str] | None = None,
            default: Any = _MISSING) -> str:
    """Read a string, optionally one of ``choices``."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise _missing(d, key, full, f"one of {list(choices)}" if choices else "a string")
        return default
    v = d[key]
    if not isinstance(v, str) or (choices is not None and v not in choices):
        raise ParameterError(f"{full}: expected " + (f"one of {list(choices)}" if choices else "a string")
                             + f", got {_short(v)}")
    if len(v) > MAX_STRING:
        raise ParameterError(f"{full}: a string of {len(v)} characters, more than the {MAX_STRING} accepted")
    return v


def get_bool(d: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> bool:
    """Read a boolean."""
    full = f"{path}.{key}" if path else key
    if key not in d:
        if default is _MISSING:
            raise _missing(d, key, full, "true or false")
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
    """Parse a TOML file; a missing file, a folder, unreadable bytes or bad TOML raise
    ParameterError naming the file (``what``: the kind of file, for the message)."""
    p = Path(path)
    if len(str(p)) > MAX_STRING:
        raise ParameterError(f"{str(p)[:60]}...: a path of {len(str(p))} characters")
    try:
        if not p.is_file():
            raise ParameterError(f"{p}: " + (f"is a folder, expected a {what}" if p.is_dir() else f"{what} not found"))
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ParameterError(f"{p}: {size / 2**20:.1f} MiB, larger than the {MAX_FILE_BYTES >> 20} MiB "
                                 f"a {what} may be")
        with open(p, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{p}: not valid TOML: {e}") from None
    except RecursionError:
        raise ParameterError(f"{p}: tables and arrays nested deeper than {MAX_DEPTH} levels") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError(f"{p}: {what} cannot be read ({e})") from None
    check_structure(data, "")
    return data


class CheckedTable(_MappingABC):
    """A read-only view of a parsed TOML table that records which keys its readers asked for.

    The typed readers (:func:`get_float`, :func:`get_table` ...) ask through ``in``,
    ``[]`` and ``get``; each key asked for counts as known, present or not. Sub-tables
    come back as :class:`CheckedTable` views of their own, so a file read by several
    readers (the vehicle loader and each force model's ``from_toml``) is checked once,
    after all of them, by :meth:`reject_unread`: a key or table no reader asked for is
    a misspelling or a field this version does not have, and is an error (in the form
    of :func:`check_keys`) instead of being silently ignored. Iterating the keys does
    not mark them read; ``dict(view)`` does (it asks for every key), for tables whose
    keys a reader checks itself.

    Parameters
    ----------
    data : mapping
        The parsed table.
    path : str
        Its dotted path in the file (``""`` for the file itself).
    label : str
        What to call the file itself in messages (``"vehicle file"``).
    """

    def __init__(self, data: Mapping[str, Any], path: str = "", label: str = "file"):
        self._data = data
        self._path = path
        self._label = label
        self._asked: set[str] = set()
        self._children: dict[str, Any] = {}
        self._free = False

    @property
    def data(self) -> Mapping[str, Any]:
        """The plain table under the view."""
        return self._data

    def _wrap(self, key: str, v: Any) -> Any:
        if key in self._children:
            return self._children[key]
        sub = f"{self._path}.{key}" if self._path else key
        if isinstance(v, Mapping) and not isinstance(v, CheckedTable):
            w = CheckedTable(v, sub)
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            w = [CheckedTable(x, f"{sub}[{i}]") for i, x in enumerate(v)]
        else:
            return v
        self._children[key] = w
        return w

    def __getitem__(self, key: str) -> Any:
        self._asked.add(key)
        return self._wrap(key, self._data[key])

    def __contains__(self, key: object) -> bool:
        if isinstance(key, str):
            self._asked.add(key)
        return key in self._data

    def get(self, key: str, default: Any = None) -> Any:
        self._asked.add(key)
        return self[key] if key in self._data else default

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:          # messages show the table, not the view
        return repr(self._data)

    def accept(self, *keys: str) -> "CheckedTable":
        """Mark ``keys`` as known without reading them (keys read elsewhere)."""
        self._asked.update(keys)
        return self

    def accept_all(self) -> "CheckedTable":
        """Take the whole table as read (a free-form table, such as a design record)."""
        self._asked.update(self._data)
        self._children.clear()
        self._free = True
        return self

    def reject_unread(self) -> None:
        """Raise :class:`ParameterError` for the keys and tables no reader asked for, each
        with the closest known name (did you mean) and the accepted ones; recurse into
        the sub-tables that were read."""
        if self._free:
            return
        if any(k not in self._asked for k in self._data):
            check_keys(self._data, sorted(self._asked), self._path or self._label)
        for w in self._children.values():
            for c in (w if isinstance(w, list) else [w]):
                c.reject_unread()
