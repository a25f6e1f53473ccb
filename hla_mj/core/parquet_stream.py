"""A Parquet file of float64 channels written in place as a run records it (issue 25: memory).

:class:`hla_mj.experiments.recorder.PartWriter` streams a run's rows to disk through
this writer. pyarrow's own writer holds the metadata of every column chunk in memory
until it closes (measured, pyarrow 26: about 1.3 MB per row group of 1,433 columns, and as
much again while the footer is serialised), and a row group must be whole in memory as
Arrow arrays before it is written; a one-hour all-channel run then needs 100-300 MB
for its file alone. This writer needs one page of rows (:data:`PAGE_ROWS` rows) and a few
numbers per row group, whatever the run's length:

* every column is a nullable float64 (``OPTIONAL DOUBLE``, what pyarrow writes for a
  numpy float64 column), PLAIN encoded, uncompressed, in data pages of
  :data:`PAGE_ROWS` rows (the last page of a run may be shorter);
* a row group's column chunks have fixed places in the file, reserved when the group
  starts (its rows are known: at most :data:`GROUP_BYTES` of data, and no more than the
  run can record), so each page of each column is written where it belongs as soon as it
  is full (``os.pwritev``);
* the file is valid Parquet after every :meth:`StreamWriter.commit`: the footer
  (``FileMetaData``, thrift compact protocol, written here) describing every page on disk
  sits at the end of the file. A run killed outright keeps a readable file of everything
  committed. :meth:`StreamWriter.close` writes the last page, moves the last group's
  chunks together if the run stopped before filling it, and writes the final footer with
  the file's key-value metadata (and pyarrow's ``ARROW:schema``, when pyarrow is there,
  so that pyarrow reads the same schema, units as field metadata, as
  :meth:`hla_mj.experiments.recorder.Recording.save` writes).

The format: Apache Parquet's ``parquet.thrift`` (FileMetaData, RowGroup, ColumnChunk,
ColumnMetaData, PageHeader, DataPageHeader, SchemaElement) and its encodings (PLAIN; the
definition levels in the RLE/bit-packing hybrid, one RLE run of ones: no value is null, a
NaN is a value). Read back by pyarrow in tests/test_runner_memory.py, bit for bit.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["PAGE_ROWS", "GROUP_BYTES", "StreamWriter"]

#: Rows of a data page (the buffer the writer holds: PAGE_ROWS x columns doubles).
PAGE_ROWS = 256
#: Data bytes of a row group, at most (and at least 16 pages of rows).
GROUP_BYTES = 32 << 20

_MAGIC = b"PAR1"
# thrift compact protocol types
_I16, _I32, _I64, _BINARY, _LIST, _STRUCT = 4, 5, 6, 8, 9, 12
# Parquet enums
_DOUBLE, _OPTIONAL, _PLAIN, _RLE, _UNCOMPRESSED, _DATA_PAGE = 5, 1, 0, 3, 0, 0


def _pwrite(fd: int, bufs, at: int) -> None:
    """Write the buffers ``bufs`` at byte ``at`` (``os.pwritev`` where the system has it)."""
    if hasattr(os, "pwritev"):
        os.pwritev(fd, bufs, at)
    else:  # pragma: no cover  (Windows)
        os.lseek(fd, at, os.SEEK_SET)
        for b in bufs:
            os.write(fd, bytes(memoryview(b).cast("B")))


def _pread(fd: int, n: int, at: int) -> bytes:
    if hasattr(os, "pread"):
        return os.pread(fd, n, at)
    os.lseek(fd, at, os.SEEK_SET)  # pragma: no cover  (Windows)
    return os.read(fd, n)  # pragma: no cover


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _zz(n: int) -> bytes:
    """A zigzag varint (thrift compact i16/i32/i64)."""
    return _varint((n << 1) ^ (n >> 63))


class _Struct:
    """A thrift compact struct being written: fields in increasing id order."""

    __slots__ = ("buf", "last")

    def __init__(self):
        self.buf = bytearray()
        self.last = 0

    def _head(self, fid: int, typ: int) -> None:
        d = fid - self.last
        if 0 < d <= 15:
            self.buf.append((d << 4) | typ)
        else:
            self.buf.append(typ)
            self.buf += _zz(fid)
        self.last = fid

    def i32(self, fid: int, v: int) -> "_Struct":
        self._head(fid, _I32)
        self.buf += _zz(v)
        return self

    def i64(self, fid: int, v: int) -> "_Struct":
        self._head(fid, _I64)
        self.buf += _zz(v)
        return self

    def string(self, fid: int, s: str | bytes) -> "_Struct":
        b = s.encode() if isinstance(s, str) else s
        self._head(fid, _BINARY)
        self.buf += _varint(len(b)) + b
        return self

    def struct(self, fid: int, inner: bytes) -> "_Struct":
        """``inner``: a struct's fields and stop byte (:meth:`end`)."""
        self._head(fid, _STRUCT)
        self.buf += inner
        return self

    def list(self, fid: int, etype: int, items: Sequence[bytes]) -> "_Struct":
        """``items``: each element already encoded."""
        self._head(fid, _LIST)
        self.buf += _list_head(len(items), etype)
        for it in items:
            self.buf += it
        return self

    def raw_list(self, fid: int, etype: int, n: int, body: bytes) -> "_Struct":
        self._head(fid, _LIST)
        self.buf += _list_head(n, etype) + body
        return self

    def end(self) -> bytes:
        return bytes(self.buf) + b"\x00"


def _list_head(n: int, etype: int) -> bytes:
    return bytes([(n << 4) | etype]) if n < 15 else bytes([0xF0 | etype]) + _varint(n)


def _page_prefix(n: int) -> bytes:
    """A data page's header and definition levels for ``n`` values (all present); the
    ``8 n`` bytes of the values follow."""
    rle = _varint(n << 1) + b"\x01"                      # one RLE run of n ones, bit width 1
    size = 4 + len(rle) + 8 * n
    dph = _Struct().i32(1, n).i32(2, _PLAIN).i32(3, _RLE).i32(4, _RLE).end()
    head = _Struct().i32(1, _DATA_PAGE).i32(2, size).i32(3, size).struct(5, dph).end()
    return head + struct.pack("<i", len(rle)) + rle


class _Group:
    """A row group's place in the file: its first byte, the room of each column chunk,
    the rows it can take, and what is written in each chunk (the same for every column)."""

    __slots__ = ("start", "room", "cap", "rows", "filled")

    def __init__(self, start: int, room: int, cap: int):
        self.start, self.room, self.cap = start, room, cap
        self.rows = 0
        self.filled = 0


class StreamWriter:
    """A Parquet file of float64 columns written page by page, valid after each commit.

    Parameters
    ----------
    path : path
        The file (created; an existing file is replaced).
    names : list of str
        The columns.
    rows_hint : int, optional
        Rows the file will hold at most (sizes the last row group; more are still taken).
    key_value : dict of str to str, optional
        File metadata written with every footer (the final one adds :meth:`close`'s).
    """

    def __init__(self, path: str | Path, names: Sequence[str], rows_hint: int | None = None,
                 key_value: dict | None = None):
        self.path = Path(path)
        self.names = list(names)
        self.n = len(self.names)
        self.key_value = dict(key_value or {})
        self.rows_hint = rows_hint
        self.group_rows = max(16 * PAGE_ROWS, (GROUP_BYTES // max(8 * self.n, 1)) // PAGE_ROWS * PAGE_ROWS)
        self._full_page = len(_page_prefix(PAGE_ROWS)) + 8 * PAGE_ROWS
        self._buf = np.empty((PAGE_ROWS, self.n))
        self._nbuf = 0
        self.rows = 0
        self.groups: list[_Group] = []
        self._done_meta: list[bytes] = []       # the footer's RowGroup entries of full groups
        self._names_b = [_varint(len(b)) + b for b in (s.encode() for s in self.names)]
        self._schema = self._schema_items()
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_TRUNC | getattr(os, "O_BINARY", 0), 0o644)
        _pwrite(self._fd, [_MAGIC], 0)
        self._end = len(_MAGIC)                 # where the data end (the footer follows)
        self._written_footer = 0
        self.commit()

    # ------------------------------------------------------------------ rows
    def write(self, block: np.ndarray) -> None:
        """Take rows ``block`` (k, columns); full pages go to disk at once."""
        block = np.asarray(block, dtype=float)
        if block.ndim != 2 or block.shape[1] != self.n:
            raise ValueError(f"expected rows of {self.n} columns, got shape {block.shape}")
        i = 0
        while i < block.shape[0]:
            k = min(PAGE_ROWS - self._nbuf, block.shape[0] - i)
            self._buf[self._nbuf:self._nbuf + k] = block[i:i + k]
            self._nbuf += k
            i += k
            if self._nbuf == PAGE_ROWS:
                self._page()

    def _group(self) -> _Group:
        g = self.groups[-1] if self.groups else None
        if g is not None and g.rows < g.cap:
            return g
        if g is not None:
            self._done_meta.append(self._group_meta(g))
        left = (self.rows_hint - self.rows) if self.rows_hint is not None else self.group_rows
        cap = min(self.group_rows, max(-(-left // PAGE_ROWS) * PAGE_ROWS, PAGE_ROWS))
        room = (cap // PAGE_ROWS) * self._full_page
        start = self._end if g is None else g.start + self.n * g.room
        g = _Group(start, room, cap)
        self.groups.append(g)
        self._end = start + self.n * room
        self.commit()       # the footer beyond the new group's room first: the file stays valid
        return g

    def _page(self) -> None:
        """The buffered rows as one page of every column."""
        k = self._nbuf
        if k == 0:
            return
        g = self._group()
        pre = _page_prefix(k)
        cols = np.ascontiguousarray(self._buf[:k].T)        # (columns, k)
        at = g.start + g.filled
        fd = self._fd
        for j in range(self.n):
            _pwrite(fd, [pre, cols[j]], at + j * g.room)
        g.filled += len(pre) + 8 * k
        g.rows += k
        self.rows += k
        self._nbuf = 0

    # ------------------------------------------------------------------ footer
    def _schema_items(self) -> bytes:
        root = _Struct().string(4, "schema").i32(5, self.n).end()
        body = bytearray(root)
        for nb in self._names_b:
            # SchemaElement {1: type DOUBLE, 3: OPTIONAL, 4: name}
            body += bytes([0x15]) + _zz(_DOUBLE) + bytes([0x25]) + _zz(_OPTIONAL) + b"\x18" + nb + b"\x00"
        return bytes(body)

    def _group_meta(self, g: _Group) -> bytes:
        """The RowGroup entry of ``g`` as written so far."""
        num = _zz(g.rows)
        size = _zz(g.filled)
        enc = _list_head(2, _I32) + _zz(_PLAIN) + _zz(_RLE)
        parts = []
        for j, nb in enumerate(self._names_b):
            off = _zz(g.start + j * g.room)
            # ColumnMetaData {1 type, 2 encodings, 3 path_in_schema, 4 codec, 5 num_values,
            # 6 total_uncompressed_size, 7 total_compressed_size, 9 data_page_offset}
            cmd = (bytes([0x15]) + _zz(_DOUBLE) + bytes([0x19]) + enc + bytes([0x19, 0x18]) + nb
                   + bytes([0x15]) + _zz(_UNCOMPRESSED) + bytes([0x16]) + num + bytes([0x16]) + size
                   + bytes([0x16]) + size + bytes([0x26]) + off + b"\x00")
            # ColumnChunk {2 file_offset, 3 meta_data}
            parts.append(bytes([0x26]) + off + bytes([0x1C]) + cmd + b"\x00")
        return (_Struct().raw_list(1, _STRUCT, self.n, b"".join(parts)).i64(2, g.filled * self.n)
                .i64(3, g.rows).end())

    def _footer(self, extra: dict | None = None) -> bytes:
        groups = list(self._done_meta)
        if self.groups and self.groups[-1].rows:
            groups.append(self._group_meta(self.groups[-1]))
        kv = {**self.key_value, **(extra or {})}
        kvs = [_Struct().string(1, k).string(2, v).end() for k, v in kv.items()]
        fmd = (_Struct().i32(1, 1).raw_list(2, _STRUCT, self.n + 1, self._schema).i64(3, self.rows)
               .list(4, _STRUCT, groups))
        if kvs:
            fmd.list(5, _STRUCT, kvs)
        fmd.string(6, "hla_mj parquet_stream")
        body = fmd.end()
        return body + struct.pack("<i", len(body)) + _MAGIC

    def commit(self) -> None:
        """Write the footer for every full page on disk: from now on the file reads as
        Parquet with those rows (rows still in the page buffer are not in it)."""
        f = self._footer()
        _pwrite(self._fd, [f], self._end)
        if len(f) < self._written_footer:          # never expected (the footer only grows)
            os.ftruncate(self._fd, self._end + len(f))
        self._written_footer = len(f)

    def close(self, key_value: dict | None = None) -> Path:
        """The last rows, the last group's chunks side by side, the final footer (with
        ``key_value`` added to the file metadata); the file is complete."""
        self._page()
        g = self.groups[-1] if self.groups else None
        if g is not None and g.filled < g.room:        # a group the run did not fill: close it up
            for j in range(1, self.n):
                src, dst = g.start + j * g.room, g.start + j * g.filled
                _pwrite(self._fd, [_pread(self._fd, g.filled, src)], dst)
            g.room = g.filled
            self._end = g.start + self.n * g.room
        os.ftruncate(self._fd, self._end)
        self._written_footer = 0
        f = self._footer(key_value)
        _pwrite(self._fd, [f], self._end)
        os.close(self._fd)
        self._fd = -1
        return self.path

    def abort(self) -> None:
        """Close the file as it is (what was committed stays readable)."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __del__(self):
        try:
            self.abort()
        except Exception:  # noqa: BLE001
            pass
