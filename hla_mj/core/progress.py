"""Progress bars for long loops, on standard error, only when it is a terminal.

A thin layer over `tqdm <https://tqdm.github.io>`_ (elapsed time, rate and ETA,
terminal-width aware, silent when disabled) so that every long command draws the
same kind of bar.
"""
from __future__ import annotations

import sys
from typing import Iterable

__all__ = ["progress", "progress_bar"]


def _shown(enabled: bool | None) -> bool:
    return sys.stderr.isatty() if enabled is None else bool(enabled)


def progress(iterable: Iterable, label: str, enabled: bool | None = None, *, unit: str = "it"):
    """Yield from ``iterable`` drawing a progress bar with an ETA (stderr).

    Parameters
    ----------
    iterable : iterable
        Items (a sized one gives the percentage and the ETA).
    label : str
        Text before the bar.
    enabled : bool, optional
        Default: only when standard error is a terminal.
    unit : str
        Name of one item in the rate.
    """
    from tqdm import tqdm
    return tqdm(iterable, desc=label, disable=not _shown(enabled), file=sys.stderr, unit=unit,
                dynamic_ncols=True)


def progress_bar(total: float, label: str, enabled: bool | None = None, *, unit: str = "it",
                 bar_format: str | None = None):
    """A bar to advance by hand (``update(n)``, ``set_postfix_str``, ``close``).

    Parameters
    ----------
    total : float
        Amount at completion (may be a float, e.g. simulated seconds).
    label, enabled, unit
        As :func:`progress`.
    bar_format : str, optional
        tqdm's format string.
    """
    from tqdm import tqdm
    return tqdm(total=total, desc=label, disable=not _shown(enabled), file=sys.stderr, unit=unit,
                dynamic_ncols=True, bar_format=bar_format)
