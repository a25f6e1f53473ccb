"""pyarrow's ``ARROW:schema`` of float64 columns, written without pyarrow (issue 25: memory).

A Parquet file written by pyarrow carries the Arrow schema it was written from (each
field's metadata, here a channel's unit, and the schema's metadata) in its key-value
metadata ``ARROW:schema``: base64 of the schema as an Arrow IPC message. The streamed
recorder (:mod:`hla_mj.core.parquet_stream`) writes the same entry so that pyarrow reads a
streamed file with the schema :meth:`hla_mj.experiments.recorder.Recording.save` gives,
without importing pyarrow into the run (about 36 MB of resident memory, measured with
``benchmarks/experiment_cost.py --one-hour``).

The message: Arrow's ``Message.fbs`` / ``Schema.fbs`` (Message{version V5, header Schema,
bodyLength 0}; Schema{endianness Little, fields, custom_metadata}; Field{name, nullable,
type FloatingPoint{precision DOUBLE}, children [], custom_metadata}; KeyValue{key, value})
as a flatbuffer, framed as an encapsulated IPC message (continuation marker, length,
padding to 8 bytes). Only what a float64 schema needs; checked against pyarrow's reader and
its own ``Schema.serialize`` output in tests/test_runner_memory.py.
"""
from __future__ import annotations

import base64
import struct
from typing import Sequence

__all__ = ["float64_schema_message", "arrow_schema_entry"]

# flatbuffer field kinds
_U8, _BOOL, _I16, _I64, _OFS = "B", "?", "h", "q", "o"
_V5, _HEADER_SCHEMA, _TYPE_FLOATING, _DOUBLE = 4, 1, 3, 2


class _Table:
    """A flatbuffer table: ``fields`` = [(slot, kind, value)], value of an offset field a
    _Table, _Vector, or bytes (a string)."""

    def __init__(self, *fields):
        self.fields = [f for f in fields if f is not None]


class _Vector:
    def __init__(self, items):
        self.items = list(items)


class _Builder:
    """Lays a flatbuffer out forwards: every object before the objects it points to, so
    each offset (unsigned, relative to where it is stored) points forwards."""

    def __init__(self):
        self.buf = bytearray(4)          # the root offset
        self.todo = []                   # (position of an offset, target) to lay out next

    def _align(self, n: int) -> None:
        self.buf += b"\x00" * (-len(self.buf) % n)

    def _patch(self, at: int, target_pos: int) -> None:
        struct.pack_into("<I", self.buf, at, target_pos - at)

    def _put(self, obj) -> int:
        if isinstance(obj, bytes):                       # a string: length, bytes, NUL
            self._align(4)
            pos = len(self.buf)
            self.buf += struct.pack("<I", len(obj)) + obj + b"\x00"
            return pos
        if isinstance(obj, _Vector):                     # a vector of offsets
            self._align(4)
            pos = len(self.buf)
            self.buf += struct.pack("<I", len(obj.items))
            for it in obj.items:
                self.todo.append((len(self.buf), it))
                self.buf += b"\x00\x00\x00\x00"
            return pos
        return self._table(obj)

    def _table(self, t: _Table) -> int:
        # inline layout: soffset, then the fields by decreasing size (8-byte ones aligned)
        order = sorted(t.fields, key=lambda f: -struct.calcsize("<" + ("I" if f[1] == _OFS else f[1])))
        layout, size = [], 4
        for slot, kind, val in order:
            n = 4 if kind == _OFS else struct.calcsize("<" + kind)
            size += -size % n
            layout.append((slot, kind, val, size))
            size += n
        nslots = max([f[0] for f in t.fields], default=-1) + 1
        vt = [0] * nslots
        for slot, _, _, off in layout:
            vt[slot] = off
        vtable = struct.pack(f"<HH{nslots}H", 4 + 2 * nslots, size, *vt)
        self._align(2)
        vpos = len(self.buf)
        self.buf += vtable
        # the table: 8-aligned when it holds an 8-byte field at an 8-aligned inner offset
        need8 = any(k == _I64 for _, k, _, _ in layout)
        self._align(8 if need8 else 4)
        tpos = len(self.buf)
        body = bytearray(size)
        struct.pack_into("<i", body, 0, tpos - vpos)
        offs = []
        for slot, kind, val, off in layout:
            if kind == _OFS:
                offs.append((tpos + off, val))
            else:
                struct.pack_into("<" + kind, body, off, val)
        self.buf += body
        self.todo.extend(offs)
        return tpos

    def finish(self, root: _Table) -> bytes:
        rpos = self._table(root)
        self._patch(0, rpos)
        while self.todo:
            todo, self.todo = self.todo, []
            for at, obj in todo:
                self._patch(at, self._put(obj))
        return bytes(self.buf)


def _kv(pairs) -> _Vector:
    return _Vector(_Table((0, _OFS, k.encode()), (1, _OFS, v.encode())) for k, v in pairs)


def float64_schema_message(names: Sequence[str], field_metadata: Sequence[dict] | None = None,
                           metadata: dict | None = None) -> bytes:
    """The Arrow IPC message of a schema of nullable float64 fields ``names`` (each with
    its ``field_metadata`` dict, str to str) and the schema's ``metadata``: what
    ``pyarrow.schema(...).serialize()`` gives."""
    fm = field_metadata if field_metadata is not None else [{}] * len(names)
    fields = []
    for n, md in zip(names, fm):
        fields.append(_Table((0, _OFS, n.encode()), (1, _BOOL, True), (2, _U8, _TYPE_FLOATING),
                             (3, _OFS, _Table((0, _I16, _DOUBLE))), (5, _OFS, _Vector([])),
                             (6, _OFS, _kv(md.items())) if md else None))
    schema = _Table((1, _OFS, _Vector(fields)), (2, _OFS, _kv(metadata.items())) if metadata else None)
    msg = _Table((0, _I16, _V5), (1, _U8, _HEADER_SCHEMA), (2, _OFS, schema), (3, _I64, 0))
    fb = _Builder().finish(msg)
    fb += b"\x00" * (-(len(fb) + 8) % 8)
    return b"\xff\xff\xff\xff" + struct.pack("<i", len(fb)) + fb


def arrow_schema_entry(names: Sequence[str], units: Sequence[str], metadata: dict) -> dict:
    """``{"ARROW:schema": ...}`` for float64 channels with their ``unit`` and the file's
    ``metadata`` (as pyarrow's Parquet writer stores it: base64 of the IPC message)."""
    msg = float64_schema_message(names, [{"unit": u} for u in units], metadata)
    return {"ARROW:schema": base64.b64encode(msg).decode()}
