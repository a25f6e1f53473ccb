"""MuJoCo's functions and the routing table for the compiled kernel
(:mod:`hla_mj.simulation.kernel`): MuJoCo's shared library loaded for numba's
linker, its C functions the kernel calls by symbol, and the native table that maps
each ``mjModel`` to its vehicle's parameter block."""
from __future__ import annotations

import glob
import os

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from hla_mj.core._native import as_i64p

__all__ = ["MAX_VEHICLES", "register", "unregister", "lookup", "pointer_at", "userdata_offset",
           "set_userdata_offset"]


# ---------------------------------------------------------------------------- MuJoCo symbols
def _mujoco_library() -> str:
    here = os.path.dirname(mujoco.__file__)
    for pat in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        hits = sorted(glob.glob(os.path.join(here, pat)))
        if hits:
            return hits[0]
    raise ImportError(f"MuJoCo's shared library not found in {here}")


llvm.load_library_permanently(_mujoco_library())

_f64p = types.CPointer(types.float64)
mj_factorM = types.ExternalFunction("mj_factorM", types.void(types.voidptr, types.voidptr))
mj_projectConstraint = types.ExternalFunction("mj_projectConstraint",
                                              types.void(types.voidptr, types.voidptr))
mj_markStack = types.ExternalFunction("mj_markStack", types.void(types.voidptr))
mj_freeStack = types.ExternalFunction("mj_freeStack", types.void(types.voidptr))
mj_stackAllocNum = types.ExternalFunction("mj_stackAllocNum", _f64p(types.voidptr, types.uint64))

# ---------------------------------------------------------------------------- the routing table
#: Vehicles the table holds at most.
MAX_VEHICLES = 512
_TABLE_SYMBOL = "hla_mj_kernel_routing_table"
#: [0] number of entries n; then n pairs (mjModel address, block address).
_TABLE = np.zeros(1 + 2 * MAX_VEHICLES, dtype=np.int64)
llvm.add_symbol(_TABLE_SYMBOL, _TABLE.ctypes.data)


def _symbol_address(symbol: str):
    """An intrinsic returning the address of the process-wide array registered as ``symbol``
    (``llvm.add_symbol``): compiled code reaches it by name, so cached code stays valid."""
    @intrinsic
    def address(typingctx):
        def codegen(context, builder, signature, args):
            mod = builder.module
            gv = mod.globals.get(symbol)
            if gv is None:
                gv = ir.GlobalVariable(mod, ir.IntType(64), symbol)
                gv.linkage = "external"
            return builder.ptrtoint(gv, ir.IntType(64))
        return types.int64(), codegen
    return address


_table_address = _symbol_address(_TABLE_SYMBOL)


@njit(cache=True)
def lookup(model_address):
    """The block address of the vehicle of ``mjModel`` at ``model_address`` (0: none)."""
    tab = carray(as_i64p(_table_address()), 1 + 2 * MAX_VEHICLES)
    for e in range(tab[0]):
        if tab[1 + 2 * e] == model_address:
            return tab[2 + 2 * e]
    return 0


@njit(cache=True)
def pointer_at(struct_address, offset):
    """The pointer stored at byte ``offset`` of the struct at ``struct_address``."""
    return carray(as_i64p(struct_address + offset), 1)[0]


# ---------------------------------------------------------------------------- mjData.userdata
_UD_SYMBOL = "hla_mj_kernel_userdata_offset"
#: [0] the byte offset of the ``userdata`` pointer in ``mjData`` (one MuJoCo build, one
#: struct layout: the same for every model), for the activation-dynamics callback, which
#: serves every vehicle (native and Python route alike) without a routing look-up.
_UD = np.full(1, -1, dtype=np.int64)
llvm.add_symbol(_UD_SYMBOL, _UD.ctypes.data)


_ud_address = _symbol_address(_UD_SYMBOL)


@njit(cache=True)
def userdata_offset():
    """The byte offset of ``mjData``'s ``userdata`` pointer (:func:`set_userdata_offset`)."""
    return carray(as_i64p(_ud_address()), 1)[0]


def set_userdata_offset(offset: int) -> None:
    """Record the ``userdata`` pointer's offset in ``mjData`` (found by
    :func:`hla_mj.simulation.kernel_packing.data_offsets`); it never changes in a process."""
    if _UD[0] >= 0 and _UD[0] != offset:
        raise RuntimeError(f"mjData.userdata at byte {offset}, earlier at {_UD[0]}")
    _UD[0] = offset


def register(model_address: int, block) -> None:
    """Route ``mjModel`` at ``model_address`` to ``block`` (kept alive by the caller)."""
    unregister(model_address)
    n = int(_TABLE[0])
    if n >= MAX_VEHICLES:
        raise RuntimeError(f"more than {MAX_VEHICLES} kernel-mode vehicles alive in one process")
    _TABLE[1 + 2 * n] = model_address
    _TABLE[2 + 2 * n] = block.base.ctypes.data      # the record array holding the block
    _TABLE[0] = n + 1


def unregister(model_address: int) -> None:
    """Remove a model from the routing table (no-op if absent)."""
    n = int(_TABLE[0])
    for i in range(n):
        if _TABLE[1 + 2 * i] == model_address:
            last = n - 1
            _TABLE[1 + 2 * i] = _TABLE[1 + 2 * last]
            _TABLE[2 + 2 * i] = _TABLE[2 + 2 * last]
            _TABLE[1 + 2 * last] = 0
            _TABLE[2 + 2 * last] = 0
            _TABLE[0] = last
            return


