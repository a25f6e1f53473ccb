"""The compiled kernel's first use says what it does (issue 29).

Numba compiles the force kernel (:mod:`hla_mj.simulation.kernel`) when that module is
first imported in a copy of the package, about 20-30 s on a quiet core, and caches it on disk
(``__pycache__`` beside the module, or ``NUMBA_CACHE_DIR``); every later import loads the
cache in about 0.5 s. :func:`compile_notice` is called just before the compile: it looks
at numba's own cache index for the module (the same locator numba uses, and numba's check
of the source's time stamp and size) and, when nothing valid is there, prints on stderr
that the compile starts, how long it takes and where it is cached, a line every 10 s while
it runs on a terminal, and the time it took. A cache hit prints nothing.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path

__all__ = ["COMPILE_S_QUIET_CORE", "cache_state", "compile_notice"]

#: The kernel's compile on one quiet core, s (README "Set-up"; measured 31 s of CPU on a loaded
#: two-core machine, 2026-12-23; a loaded machine takes longer in wall time).
COMPILE_S_QUIET_CORE = "20-30"


def cache_state(py_file: str | Path) -> tuple[bool | None, str | None]:
    """(cached, folder): whether numba's cache for ``py_file`` holds a compiled function whose
    source stamp matches the file's, and the folder numba caches it in. (None, None) when
    numba's cache layout cannot be read (another numba version): the caller does not know."""
    try:
        from numba.core import caching

        def probe():   # the locators read only the file (and a line number for the name)
            pass
        loc = None
        for cls in caching.CacheImpl._locator_classes:
            loc = cls.from_function(probe, str(py_file))
            if loc is not None:
                break
        if loc is None:
            return None, None
        path = loc.get_cache_path()
        stamp = loc.get_source_stamp()
        stem = Path(py_file).stem
        for idx in sorted(Path(path).glob(f"{stem}.*.nbi")):
            base = idx.name[:-len(".nbi")]
            if caching.IndexDataCacheFile(path, base, stamp)._load_index():
                return True, path
        return False, path
    except Exception:   # noqa: BLE001  (numba internals moved: say nothing rather than fail)
        return None, None


class _Notice:
    """The messages around one compile (see :func:`compile_notice`)."""

    def __init__(self, what: str, folder: str | None, stream):
        self.what, self.folder, self.stream = what, folder, stream
        self.t0 = time.perf_counter()
        self._stop = threading.Event()
        where = f"; cached in {self.folder}" if self.folder else ""
        self._say(f"hla-mj: compiling {what} (once per installation, about {COMPILE_S_QUIET_CORE} s on a "
                  f"quiet core, longer on a loaded one{where})")
        if getattr(stream, "isatty", lambda: False)():
            threading.Thread(target=self._beat, daemon=True).start()

    def _say(self, text: str) -> None:
        try:
            print(text, file=self.stream, flush=True)
        except (OSError, ValueError):   # a closed stderr: the compile goes on silently
            pass

    def _beat(self) -> None:
        while not self._stop.wait(10.0):
            self._say(f"hla-mj: ... still compiling {self.what} ({time.perf_counter() - self.t0:.0f} s)")

    def done(self) -> None:
        self._stop.set()
        self._say(f"hla-mj: compiled {self.what} in {time.perf_counter() - self.t0:.0f} s; "
                  f"later commands load it from the cache")


class _Silent:
    def done(self) -> None:
        pass


def compile_notice(py_file: str | Path, what: str = "the force kernel", stream=None):
    """Before a cached numba compile of ``py_file``'s function: a notice object whose
    ``done()`` is called after it. Prints only when numba's cache holds nothing valid
    (``HLA_MJ_QUIET_COMPILE=1`` silences it)."""
    cached, folder = cache_state(py_file)
    if cached is not False or os.environ.get("HLA_MJ_QUIET_COMPILE") == "1":
        return _Silent()
    return _Notice(what, folder, sys.stderr if stream is None else stream)
