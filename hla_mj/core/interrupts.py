"""Signals as a long job sees them: SIGTERM (a scheduler's or ``kill``'s stop) handled as
Ctrl-C, and both held back while results are being written."""
from __future__ import annotations

import signal
import threading

__all__ = ["sigterm_as_interrupt", "signals_deferred"]


def sigterm_as_interrupt():
    """Make SIGTERM raise KeyboardInterrupt (as Ctrl-C) in the main thread; returns the
    function that restores the previous handler (a no-op off the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def on_term(signum, frame):
        raise KeyboardInterrupt("SIGTERM")
    prev = signal.signal(signal.SIGTERM, on_term)
    return lambda: signal.signal(signal.SIGTERM, prev)


class signals_deferred:
    """While results are written, Ctrl-C and SIGTERM wait; raised (KeyboardInterrupt) after."""

    def __enter__(self):
        self.got, self.prev = [], {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.prev[sig] = signal.signal(sig, lambda s, f: self.got.append(s))
        return self

    def __exit__(self, *exc):
        for sig, h in self.prev.items():
            signal.signal(sig, h)
        if self.got and exc[0] is None:
            raise KeyboardInterrupt("signal while writing results (they were written)")
        return False
