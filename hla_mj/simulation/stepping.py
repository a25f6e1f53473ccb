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
from numba import njit, types

import hla_mj.simulation.kernel_native  # noqa: F401  (loads MuJoCo's library for the linker)
from hla_mj.core._native import as_voidptr

__all__ = ["mj_step_c", "mj_forward_c", "mj_kinematics_c", "as_voidptr", "time_view", "compiled_ready",
           "monotonic_s"]

mj_step_c = types.ExternalFunction("mj_step", types.void(types.voidptr, types.voidptr))
mj_forward_c = types.ExternalFunction("mj_forward", types.void(types.voidptr, types.voidptr))
mj_kinematics_c = types.ExternalFunction("mj_kinematics", types.void(types.voidptr, types.voidptr))
#: POSIX clock_gettime (libc), for the loop's own cost accounting
_clock_gettime_c = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.voidptr))
_CLOCK_MONOTONIC = 1                       # Linux's <time.h>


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
