"""Pointer casts for compiled code (numba intrinsics): an integer address as a typed
pointer, a pointer as an integer. Used by :func:`hla_mj.core.compiled.f64_at` and the
kernel's MuJoCo glue (:mod:`hla_mj.simulation.kernel_native`); compiled code only."""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["as_f64p", "as_i64p", "as_i32p", "as_voidptr", "as_record_p", "address_of"]


@intrinsic
def address_of(typingctx, p):
    """A pointer as an int64."""
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], ir.IntType(64))
    return types.int64(p), codegen


@intrinsic
def as_f64p(typingctx, a):
    """An int64 address as a double*."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.DoubleType().as_pointer())
    return types.CPointer(types.float64)(a), codegen


@intrinsic
def as_i64p(typingctx, a):
    """An int64 address as an int64*."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(64).as_pointer())
    return types.CPointer(types.int64)(a), codegen


@intrinsic
def as_i32p(typingctx, a):
    """An int64 address as an int32* (a C ``int*``)."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(32).as_pointer())
    return types.CPointer(types.int32)(a), codegen


@intrinsic
def as_voidptr(typingctx, a):
    """An int64 address as ``void*`` for a C call."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.IntType(8).as_pointer())
    return types.voidptr(a), codegen


@intrinsic
def as_record_p(typingctx, a, rt):
    """An int64 address as a pointer to the record type ``rt`` (a ``numba.from_dtype``)."""
    rec = rt.instance_type

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_data_type(rec).as_pointer())
    return types.CPointer(rec)(a, rt), codegen
