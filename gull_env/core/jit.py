"""numba's ``njit`` with a compile cache that any edit of the package's source invalidates.

numba's own cache (``cache=True``) checks only the file of the cached function, so an
edit to a function it inlines from another file (``accel``, ``rk4_step``, the
coefficients) left the old machine code in use, with no error. Here every cached
function of the package is stamped with one hash of all the package's ``.py`` files:
change any of them and every kernel recompiles on its next call.

The cache lives where numba would put it (``__pycache__`` beside the source, else the
user-wide cache directory, or ``NUMBA_CACHE_DIR``); ``GULL_DISABLE_CACHE=1`` turns it
off. Where none is writable (a read-only install without a home directory), the
kernels compile in memory, with one warning.
This relies on numba's cache-locator classes (``numba.core.caching``); if they ever go
away, :func:`njit` falls back to numba's own ``cache=True``.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from functools import lru_cache
from pathlib import Path

import numba

__all__ = ["njit", "source_hash", "PACKAGE_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parent.parent


@lru_cache(maxsize=1)
def source_hash() -> str:
    """SHA-256 of every ``.py`` file of the package (path and content), in a fixed order."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE_DIR)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_class():
    """A numba FunctionCache whose locators stamp entries with :func:`source_hash` (None if unavailable)."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba moved its internals
        return None
    bases = [
        getattr(caching, name, None)
        for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    ]
    if (
        not all(bases)
        or not hasattr(caching, "CompileResultCacheImpl")
        or not hasattr(caching, "FunctionCache")
    ):
        return None  # pragma: no cover

    def stamped(base):
        return type(f"SourceHash{base.__name__}", (base,), {"get_source_stamp": lambda self: source_hash()})

    class _Impl(caching.CompileResultCacheImpl):
        _locator_classes = [stamped(b) for b in bases]

    class _Cache(caching.FunctionCache):
        _impl_class = _Impl

    return _Cache


_CACHE = _cache_class()
_warned = False


def njit(fn=None, **options):
    """``numba.njit(**options)`` with the package's source-hash-stamped cache (see the module docstring)."""
    if fn is None:
        return lambda f: njit(f, **options)
    options.pop("cache", None)
    if numba.config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1: numba hands back the plain function
        return numba.njit(**options)(fn)
    if os.environ.get("GULL_DISABLE_CACHE", "") not in ("", "0"):  # compile in memory, cache nothing
        return numba.njit(**options)(fn)
    if _CACHE is None:  # pragma: no cover
        return numba.njit(cache=True, **options)(fn)
    dispatcher = numba.njit(**options)(fn)
    try:
        dispatcher._cache = _CACHE(dispatcher.py_func)
    except RuntimeError as exc:  # no writable cache directory
        global _warned
        if not _warned:
            _warned = True
            # explicit location: one line on stderr (no source line), still filterable by module
            warnings.warn_explicit(
                "no writable numba cache directory (NUMBA_CACHE_DIR, __pycache__ beside the source or the "
                f"user cache): the kernels compile in memory on every run ({exc})",
                RuntimeWarning,
                filename="gull_env",
                lineno=0,
                module="gull_env.core.jit",
            )
    return dispatcher
