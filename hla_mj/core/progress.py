"""A progress indicator for long loops, on standard error, only when it is a terminal.
"""
from __future__ import annotations

import sys
from typing import Sequence

__all__ = ["progress"]


def progress(iterable: Sequence, label: str, enabled: bool | None = None):
    """Yield from ``iterable`` drawing a progress bar on a terminal (stderr)."""
    items = list(iterable)
    show = sys.stderr.isatty() if enabled is None else enabled
    n = len(items)
    for i, it in enumerate(items):
        if show:
            done = int(30 * i / max(n, 1))
            sys.stderr.write(f"\r{label} [{'#' * done}{'.' * (30 - done)}] {i}/{n}")
            sys.stderr.flush()
        yield it
    if show:
        sys.stderr.write(f"\r{label} [{'#' * 30}] {n}/{n}\n")
        sys.stderr.flush()
