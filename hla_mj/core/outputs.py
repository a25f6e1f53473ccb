"""Safe output paths: folders checked writable before work starts, names kept inside
their output folder, files replaced atomically.

A run that computes for minutes must not fail at the end because its output
cannot be written: each command checks its ``--out`` folder or ``--plot`` file
first (:func:`check_writable_dir`, :func:`check_writable_file`), every name that
becomes a path (a plot, a batch case) is checked to stay inside the folder
(:func:`safe_child`), and summaries are written whole or not at all
(:func:`atomic_write_text`).
"""
from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from hla_mj.core.validation import ParameterError

__all__ = ["check_writable_dir", "check_writable_file", "safe_child", "atomic_write_text", "RUN_KINDS",
           "folder_kind", "check_folder_kind", "remove_partial", "DISK_ERRNOS"]


def check_writable_dir(path: str | Path, what: str = "--out") -> Path:
    """Create ``path`` (and parents) if needed and prove it writable with a probe file.

    Raises
    ------
    ParameterError
        Naming ``what`` if the path is a file, cannot be created or is not writable.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{what}: {p} is a file, expected a folder (existing or to be created)")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".hla_mj_probe_", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise ParameterError(f"{what}: folder {p} is not writable ({e.strerror or e})") from None
    return p


def check_writable_file(path: str | Path, what: str) -> Path:
    """Check that a file can be written at ``path`` (its folder exists or can be made and is
    writable; the path is not a folder), before the work that produces it."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"{what}: {p} is a folder, expected a file name")
    if not p.name:
        raise ParameterError(f"{what}: expected a file name, got {str(path)!r}")
    check_writable_dir(p.parent if str(p.parent) else Path("."), what)
    return p


def safe_child(base: str | Path, name: str, what: str, suffix: str = "") -> Path:
    """``base / (name + suffix)``, refused unless it is a plain name that stays inside ``base``.

    Rejects absolute paths, ``..``, path separators, empty names, names starting with a dot
    and control characters: a plot or case name is a file name, not a path.
    """
    if not isinstance(name, str) or not name or name in (".", "..") or name.startswith(".") \
            or any(c in name for c in "/\\\0") or any(ord(c) < 32 for c in name) or os.path.isabs(name):
        raise ParameterError(f"{what}: {name!r} must be a plain file name (no folders, no leading "
                             f"dot), as it names a file inside the output folder")
    b = Path(base)
    p = b / f"{name}{suffix}"
    if os.path.commonpath([os.path.abspath(b), os.path.abspath(p)]) != os.path.abspath(b):
        raise ParameterError(f"{what}: {name!r} leaves the output folder {b}")
    return p


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to a temporary file beside ``path``, fsync it, then ``os.replace``:
    readers see the old file or the new one, never a part."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return p


#: What each command leaves at the top of its output folder (the files that say which made it).
RUN_KINDS = {
    "reproduce": ("a reproduce report", ("report.json", "report.md")),
    "campaign": ("a campaign", ("campaign.json", "runs.parquet")),
    "batch": ("a simulate batch", ("batch.json",)),
    "simulate": ("a simulate run", ("summary.json", "experiment.json", "data.parquet", "data.parts")),
}


def folder_kind(path: str | Path) -> tuple[str, list[str]] | None:
    """Which command's output ``path`` holds (a key of :data:`RUN_KINDS`) and the files that
    say so; None for a missing, empty or unrelated folder."""
    p = Path(path)
    if not p.is_dir():
        return None
    for kind, (_, marks) in RUN_KINDS.items():
        found = [m for m in marks if (p / m).exists()]
        if found:
            return kind, found
    return None


def check_folder_kind(path: str | Path, kind: str, what: str = "--out") -> None:
    """Refuse an output folder that holds another command's output (a campaign's into a
    simulate run's, a report into a campaign's, ...), naming what it holds.

    Raises
    ------
    ParameterError
        When ``path`` holds the output of a kind other than ``kind``.
    """
    held = folder_kind(path)
    if held is not None and held[0] != kind:
        label = RUN_KINDS[held[0]][0]
        raise ParameterError(f"{what}: {path} holds {label} ({', '.join(held[1])}), not {RUN_KINDS[kind][0]}; "
                             f"give another folder (or remove that one)")


#: OSErrors of a disk or folder that refuses a write (full, quota, I/O, read-only, access).
DISK_ERRNOS = frozenset(getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EIO", "EROFS", "EACCES", "EPERM")
                        if hasattr(errno, n))


def remove_partial(folder: str | Path, *subfolders: str) -> list[Path]:
    """Remove the temporary files (``.*.tmp``, as :func:`atomic_write_text` and the Parquet
    writers name them) left in ``folder`` and its ``subfolders`` by a write that failed
    (a full disk); returns what was removed. Never raises."""
    gone = []
    for d in (Path(folder), *(Path(folder) / s for s in subfolders)):
        try:
            cands = list(d.glob(".*.tmp")) + list(d.glob("*.tmp"))
        except OSError:
            continue
        for p in cands:
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
    return gone
