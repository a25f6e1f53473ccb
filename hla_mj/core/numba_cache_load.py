"""Loading numba's cached machine code without numba's compiler (issue 25: memory).

Numba's cache loader (``numba.core.caching.Cache.load_overload``) first "refreshes" the
CPU target: it imports every lowering implementation numba has (numpy, linalg with
scipy's BLAS, random, typed containers, unicode, jitclass, ...: about 200 modules), although
a cache hit only needs the code generator (to link the stored object code) and numba's
runtime (NRT: the allocator the compiled code calls). Those registries are needed to
*compile*, never to run stored code. Measured (2026-12-23, ``python
benchmarks/experiment_cost.py --one-hour``): peak resident memory 269 MB with this loader,
281 MB with numba's own (the default); the first call of a trivial cached
function (numba 0.68.1): +60 MB with numba's loader, +32 MB with this one (the runtime's own
compile, which both need).

:func:`install` replaces the loader by one that initialises the runtime only and then
loads the stored code exactly as numba does. A cache miss is unchanged: numba's compiler
refreshes the target itself before it compiles (``numba.core.compiler``), so a function
compiled in the same process still gets every registry. The compiled code, and so every
result, is the same either way (it is the stored code; tests/test_runner_memory.py runs the same experiment both ways).

Opt-in: ``HLA_MJ_NUMBA_LIGHT_LOAD=1`` in the environment before ``import hla_mj`` installs it
(``hla_mj/__init__`` calls :func:`install`); by default numba's own loader is used, because
the replacement is process-wide (it also loads a user's own cached numba functions) and
relies on numba's internals.
"""
from __future__ import annotations

import os

__all__ = ["install"]

_installed = False


def install(force: bool = False) -> None:
    """Replace numba's cache loader by the light one if ``HLA_MJ_NUMBA_LIGHT_LOAD=1`` (or
    ``force``); idempotent; a no-op when numba's internals are not the expected ones."""
    global _installed
    if _installed or not (force or os.environ.get("HLA_MJ_NUMBA_LIGHT_LOAD") == "1"):
        return
    try:
        from numba.core import caching
        from numba.core.runtime import rtsys
        cache_cls = caching.Cache
        cache_cls._load_overload        # noqa: B018  (the internals this relies on)
        cache_cls._guard_against_spurious_io_errors  # noqa: B018
    except (ImportError, AttributeError):   # another numba: keep its loader
        return

    def load_overload(self, sig, target_context):
        """numba's ``Cache.load_overload`` without the target's refresh (see the module);
        numba's own way if the light one fails for any reason."""
        try:
            rtsys.initialize(target_context)          # what running stored code needs
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)
        except Exception:  # noqa: BLE001  (then exactly numba's loader)
            target_context.refresh()
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)

    cache_cls.load_overload = load_overload
    _installed = True
