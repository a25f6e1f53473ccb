"""The one way hla_mj's physics is compiled: numba functions on named parameter records.

Every force, wind and gust model (:mod:`hla_mj.forces`, :mod:`hla_mj.atmosphere`) is
written once, as a scalar numba function decorated with :data:`jit`. The compiled step
(:mod:`hla_mj.simulation.kernel`) inlines exactly those functions, and every Python
caller (plots, analysis, tests) calls the same functions through numba's dispatchers,
usually through a model's batch wrapper (``hull_forces``, ``rotor_forces``, ...).
``NUMBA_DISABLE_JIT=1`` runs the same source as plain Python, for debugging.

Parameters are *records*: a numpy structured dtype per model, derived from the model's
parameter dataclass by :func:`params_dtype` (one declaration, by name: the compiled code
reads ``p.axial_drag_coefficient``), filled at set-up by :func:`to_record`. Outputs are
records too (:func:`loads_dtype`, from a model's loads ``NamedTuple``). A record is a
``numpy.record`` (an element of a ``numpy.recarray``): numba reads and writes its fields
by name, and so does plain Python.

Caching: numba keys a cached function on its own source file only, so an edit of a
model inlined into the kernel would leave a stale compiled kernel. The cache locators
here key every hla_mj function on its own file and on a digest of all of hla_mj's
compiled physics sources (:data:`COMPILED_SOURCES`): any edit there recompiles each
function once (about 20 s for the kernel on one core), and nothing stale is ever loaded.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from pathlib import Path

import numpy as np
from numba import njit
from numba.core import caching
from numba.extending import overload

__all__ = ["jit", "jit_batch", "params_dtype", "loads_dtype", "to_record", "new_record",
           "hyp", "ramp", "smoothstep_down", "f64_at", "COMPILED_SOURCES"]

_PKG = Path(__file__).resolve().parents[1]
#: The sources whose digest keys every cached hla_mj function (relative to the package).
COMPILED_SOURCES = ("core/compiled.py", "forces", "atmosphere", "simulation/kernel.py",
                    "simulation/kernel_layout.py", "simulation/kernel_native.py", "simulation/work.py")


@functools.lru_cache(maxsize=1)
def _digest() -> str:
    h = hashlib.sha256()
    for rel in COMPILED_SOURCES:
        p = _PKG / rel
        files = sorted(p.glob("*.py")) if p.is_dir() else [p]
        for f in files:
            if f.exists():
                h.update(f.name.encode())
                h.update(f.read_bytes())
    return h.hexdigest()


class _Ours:
    """Mixin: an hla_mj function's cache is keyed on all compiled sources, not its file."""

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(_PKG)
        except (ValueError, OSError):
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        return (super().get_source_stamp(), _digest())


class _InTree(_Ours, caching.InTreeCacheLocator):
    pass


class _UserWide(_Ours, caching.UserWideCacheLocator):
    pass


if _InTree not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes[0:0] = [_InTree, _UserWide]

#: The decorator of a model function: compiled, cached, inlined where it is called from
#: compiled code (so the kernel is one native function), numpy's error model (a 0/0 is
#: a nan, as in numpy, not an exception).
jit = njit(cache=True, inline="always", error_model="numpy")
#: The decorator of a batch wrapper's loop (not inlined: called from Python).
jit_batch = njit(cache=True, error_model="numpy")


# ---------------------------------------------------------------------------- declarations
def params_dtype(cls, arrays: dict | None = None) -> np.dtype:
    """The record dtype of a parameter dataclass: each float, int or bool field by its own
    name (float64), and each array field named in ``arrays`` with the shape given there
    (its values padded with zeros). Other fields (strings, objects) stay Python-only."""
    arrays = arrays or {}
    fields = []
    for f in dataclasses.fields(cls):
        t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "")
        if f.name in arrays:
            fields.append((f.name, np.float64, arrays[f.name]))
        elif t in ("float", "int", "bool"):
            fields.append((f.name, np.float64))
    return np.dtype(fields, align=True)


def loads_dtype(names, vectors=(), extra=()) -> np.dtype:
    """The record dtype of a model's outputs: ``names`` (a loads ``NamedTuple``'s fields)
    as float64, those in ``vectors`` as 3-vectors; ``extra`` (name, shape) pairs added."""
    fields = [(n, np.float64, 3) if n in vectors else (n, np.float64) for n in names]
    return np.dtype(fields + [(n, np.float64, s) for n, s in extra], align=True)


def new_record(dtype: np.dtype, n: int | None = None):
    """A zeroed record of ``dtype`` (or a record array of ``n`` of them)."""
    a = np.zeros(1 if n is None else n, dtype).view(np.recarray)
    return a[0] if n is None else a


def to_record(obj, dtype: np.dtype, out=None):
    """``obj``'s attributes of the same names as ``dtype``'s fields, in a record."""
    rec = new_record(dtype) if out is None else out
    for name in dtype.names:
        val = getattr(obj, name)
        if dtype[name].shape:
            dst = rec[name]
            src = np.asarray(val, dtype=float)
            if src.size > dst.size:
                raise ValueError(f"{type(obj).__name__}.{name}: {src.size} values, the compiled "
                                 f"model holds at most {dst.size}")
            dst[...] = 0.0
            dst.reshape(-1)[:src.size] = src.reshape(-1)
        else:
            rec[name] = float(val)
    return rec


# ---------------------------------------------------------------------------- small functions
@jit
def hyp(a, b):
    """``sqrt(a^2 + b^2)`` (numpy's hypot to an ulp, several times faster compiled)."""
    return math.sqrt(a * a + b * b)


@jit
def ramp(x, a1, a2):
    """The clamped ramp from 0 at ``a1`` to 1 at ``a2``, formed as ``numpy.interp`` forms
    it (slope times offset)."""
    if x < a1:
        return 0.0
    if x >= a2:
        return 1.0
    return (1.0 / (a2 - a1)) * (x - a1)


@jit
def smoothstep_down(x, a1, a2):
    """1 below ``a1``, 0 above ``a2``, the C1 cubic ``1 - t^2 (3 - 2 t)`` between."""
    t = ramp(x, a1, a2)
    return 1.0 - t * t * (3.0 - 2.0 * t)


# ---------------------------------------------------------------------------- native memory
def f64_at(address, n):
    """The ``n`` doubles at ``address`` as an array (a turbulence field's grid, which the
    compiled step reaches through the address its record holds)."""
    import ctypes
    return np.ctypeslib.as_array((ctypes.c_double * int(n)).from_address(int(address)))


@overload(f64_at, jit_options={"cache": True})
def _f64_at(address, n):
    from numba import carray

    from hla_mj.core._native import as_f64p

    def impl(address, n):
        return carray(as_f64p(address), n)
    return impl


# ---------------------------------------------------------------------------- batches
def batch(*args):
    """Broadcast a model's Python inputs to one flat batch.

    Each argument is ``(value, is_vector)``: a vector has a last axis of 3. Returns the
    batch shape and each input as a contiguous float64 array of ``(n, 3)`` or ``(n,)``.
    """
    vals = [np.asarray(a, dtype=float) for a, _ in args]
    shapes = [v.shape[:-1] if vec else v.shape for v, (_, vec) in zip(vals, args)]
    shape = np.broadcast_shapes(*shapes)
    n = int(np.prod(shape, dtype=np.int64))
    out = []
    for v, (_, vec) in zip(vals, args):
        full = shape + (3,) if vec else shape
        out.append(np.ascontiguousarray(np.broadcast_to(v, full)).reshape((n, 3) if vec else (n,)))
    return shape, out


def cached_record(obj, dtype: np.dtype, build=None):
    """``obj``'s record of ``dtype`` (:func:`to_record`, or ``build(obj)``), built once and
    kept on ``obj`` (a frozen parameter object never changes)."""
    key = "_record_" + str(id(dtype))
    rec = obj.__dict__.get(key)
    if rec is None:
        rec = to_record(obj, dtype) if build is None else build(obj)
        object.__setattr__(obj, key, rec)
    return rec


def loads_from(cls, out, shape):
    """A loads ``NamedTuple`` ``cls`` of a batch's output records ``out``, each field
    reshaped to the batch ``shape`` (vectors to ``shape + (3,)``)."""
    vals = {}
    for name in cls._fields:
        a = np.ascontiguousarray(out[name])
        vals[name] = a.reshape(shape + a.shape[1:])
    return cls(**vals)
