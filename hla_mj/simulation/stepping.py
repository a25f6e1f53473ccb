"""MuJoCo's step called from compiled code: the pieces of a run loop in numba.

:mod:`hla_mj.experiments.run_loop` steps a vehicle many physics steps in one
compiled call (no Python between the steps). It calls MuJoCo's C functions
``mj_step``, ``mj_forward`` and ``mj_kinematics`` by symbol in MuJoCo's shared
library (loaded for numba's linker by :mod:`hla_mj.simulation.kernel_native`, as the
force kernel calls ``mj_factorM``), on the ``mjModel*`` / ``mjData*`` addresses of
the Python objects (``MjModel._address``, ``MjData._address``). The forces are the
compiled kernel's, installed as MuJoCo's control callback (no Python inside
``mj_step``): this route is for kernel-mode vehicles only (:func:`compiled_ready`).

:func:`time_view` gives ``mjData.time`` as a one-element array (the bindings give a
float), found in the struct by a probe value as the kernel's packing finds it.
"""
from __future__ import annotations

import ctypes

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

import hla_mj.simulation.kernel_native  # noqa: F401  (loads MuJoCo's library for the linker)
from hla_mj.core._native import as_f64p

__all__ = ["mj_step_c", "mj_forward_c", "mj_kinematics_c", "as_voidptr", "time_view", "compiled_ready",
           "monotonic_s", "constraint_offsets", "i32_at", "f64_word_at"]

mj_step_c = types.ExternalFunction("mj_step", types.void(types.voidptr, types.voidptr))
mj_forward_c = types.ExternalFunction("mj_forward", types.void(types.voidptr, types.voidptr))
mj_kinematics_c = types.ExternalFunction("mj_kinematics", types.void(types.voidptr, types.voidptr))
#: POSIX clock_gettime (libc), for the loop's own cost accounting
_clock_gettime_c = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.voidptr))
_CLOCK_MONOTONIC = 1                       # Linux's <time.h>


@intrinsic
def as_voidptr(typingctx, a):
    """An address (int64) as ``void*`` for a C call."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(8).as_pointer())
    return types.voidptr(a), codegen


@intrinsic
def _as_i32p(typingctx, a):
    """An int64 address as an int32*."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(32).as_pointer())
    return types.CPointer(types.int32)(a), codegen


@njit(cache=True)
def i32_at(address):
    """The C ``int`` at ``address`` (compiled code)."""
    return carray(_as_i32p(address), 1)[0]


@njit(cache=True)
def f64_word_at(address):
    """The double at ``address`` (compiled code)."""
    return carray(as_f64p(address), 1)[0]


@njit(cache=True)
def monotonic_s(ts):
    """The monotonic clock (``time.monotonic``'s, s) from compiled code; ``ts`` an int64
    array of two (a ``struct timespec``)."""
    _clock_gettime_c(_CLOCK_MONOTONIC, as_voidptr(ts.ctypes.data))
    return ts[0] + 1e-9 * ts[1]


#: The word of mjData that holds ``time`` (found by :func:`time_view`'s first probe).
_TIME_AT: list = [None]


def time_view(data) -> np.ndarray:
    """``mjData.time`` as a float64 array of one element sharing the struct's memory.

    The field precedes the struct's pointer fields (``mjdata.h``): the struct is read up
    to the word holding ``qvel``'s address (never past it) and ``time`` found there by a
    probe value written and restored."""
    base = data._address
    at = _TIME_AT[0]
    if at is not None:        # where an earlier probe found it (the struct's layout is MuJoCo's)
        v = np.frombuffer((ctypes.c_double * 1).from_address(base + 8 * at), dtype=np.float64)
        saved = data.time
        data.time = 1234.5678901
        ok = v[0] == 1234.5678901
        data.time = saved
        if ok:
            return v
    target = data.qvel.ctypes.data
    n = 0
    while True:
        n += 256
        if n > (1 << 17):
            raise RuntimeError("mjData: qvel's pointer not found in the struct")
        words = np.frombuffer((ctypes.c_int64 * n).from_address(base), dtype=np.int64)
        hit = np.flatnonzero(words == target)
        if hit.size:
            n = int(hit[0])
            break
    saved = data.time
    probe = 9876.54321012345
    data.time = probe
    try:
        pw = np.frombuffer(np.float64(probe).tobytes(), dtype=np.int64)[0]
        hits = np.flatnonzero(np.frombuffer((ctypes.c_int64 * n).from_address(base), dtype=np.int64) == pw)
    finally:
        data.time = saved
    if hits.size != 1:
        raise RuntimeError(f"mjData.time: found {hits.size} times in the struct")
    _TIME_AT[0] = int(hits[0])
    return np.frombuffer((ctypes.c_double * 1).from_address(base + 8 * int(hits[0])), dtype=np.float64)


def _int_field_offset(data, name: str, end: int) -> int:
    """Byte offset of the C ``int`` field ``name`` of ``mjData`` (below byte ``end``), found by
    a probe value written through the bindings and restored."""
    base = data._address
    saved = int(getattr(data, name))
    probe = 0x5A17C0DE
    setattr(data, name, probe)
    try:
        ints = np.frombuffer((ctypes.c_int32 * (end // 4)).from_address(base), dtype=np.int32)
        hits = np.flatnonzero(ints == probe)
    finally:
        setattr(data, name, saved)
    if hits.size != 1:
        raise RuntimeError(f"mjData.{name}: found {hits.size} times in the struct")
    return 4 * int(hits[0])


def pointer_run(data) -> int:
    """Byte offset in ``mjData`` of its run of pointer fields (``mjdata.h``'s order, as
    :func:`hla_mj.simulation.kernel_packing.data_offsets` finds it): the struct word holding
    ``qvel``'s address for which ``qpos``, ``qacc``, ``xpos`` and ``xmat`` sit where the header
    puts them too."""
    from hla_mj.simulation.kernel_packing import _header_order, _struct_words
    order = _header_order()
    base = data._address
    checks = {f: getattr(data, f).ctypes.data for f in ("qpos", "qvel", "qacc", "xpos", "xmat")}
    qi = order.index("qvel")
    pos, chunk = 0, 256
    while pos < (1 << 20):
        words = _struct_words(base + pos, chunk)
        for h in np.flatnonzero(words == checks["qvel"]):
            run0 = pos + int(h) * 8 - 8 * qi
            if run0 >= 0 and all(_struct_words(base + run0 + 8 * order.index(f), 8)[0] == a
                                 for f, a in checks.items()):
                return run0
        pos += chunk
    raise RuntimeError("mjData: no pointer run consistent with mjdata.h found")


def constraint_offsets(model, data) -> np.ndarray:
    """Where compiled code reads MuJoCo's constraint rows of the last evaluation: the byte
    offsets in ``mjData`` of ``nefc`` (an int) and of the pointers ``efc_type``, ``efc_id``
    and ``efc_force`` (arena arrays, moved by every evaluation: read through the struct
    each time).

    The pointer fields sit where :func:`hla_mj.simulation.kernel_packing.data_offsets` finds
    the struct's pointer run (MuJoCo's shipped ``mjdata.h`` order); each is checked against
    the bindings' array address, so ``data`` must hold at least one constraint row.

    Returns
    -------
    ndarray (4,) int64
        ``[nefc, efc_type, efc_id, efc_force]`` byte offsets.

    Raises
    ------
    RuntimeError
        The layout could not be confirmed (no rows to check against, or a mismatch).
    """
    from hla_mj.simulation.kernel_packing import _header_order, _struct_words
    if data.nefc <= 0:
        raise RuntimeError("mjData: no constraint rows to locate efc_force by")
    order = _header_order()
    run0 = pointer_run(data)
    out = [_int_field_offset(data, "nefc", run0)]
    base = data._address
    for f in ("efc_type", "efc_id", "efc_force"):
        o = run0 + 8 * order.index(f)
        if _struct_words(base + o, 8)[0] != getattr(data, f).ctypes.data:
            raise RuntimeError(f"mjData.{f}: not at the offset mjdata.h gives")
        out.append(o)
    return np.array(out, dtype=np.int64)


def compiled_ready(ship) -> bool:
    """Whether ``ship`` can be stepped from compiled code: its forces are the kernel's.

    MuJoCo's callback is then the kernel itself, or, while a reference-mode vehicle lives
    in the process, the Python dispatcher, which calls the kernel for this vehicle (MuJoCo
    takes the GIL for it, which the compiled caller holds: slower by the trampoline, the
    same forces)."""
    from hla_mj.simulation import airship
    if ship._native is None:
        return False
    if airship._INSTALLED[0] != "native":
        airship._install()              # reference vehicles may have gone since
    return True
