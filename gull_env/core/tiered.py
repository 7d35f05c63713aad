"""Kernels that answer at once: plain Python while their machine code is being made.

A numba kernel's first call in a new process compiles it (the frame kernel: 1.5-3 s, see
docs/benchmarks.md) or loads it from the cache, and the caller waits. A :class:`Tiered` kernel
starts that work in a background thread on its first call instead and, until the thread is
done, runs the *same source* as plain Python, its jitted callees too, for calls of at most
``max_rows`` rows (about 0.2-0.3 ms a row) and for at most PLAIN_BUDGET_S of plain-Python time in
all; a larger call, or any call after that, waits for the thread. The very first call may have up
to ``first_rows`` rows (FIRST_CALL_ROWS: the vector env's first step at N = 1024 answers in about
0.2 s instead of waiting seconds for the frame kernel's compile); it spends the budget, so the
next call waits. From then on every call is the
compiled one. So the first steps of an env in a new process answer at once (an interactive
session, a test), and a long loop loses little: the plain-Python calls hold the GIL that the
compile needs too, which is why they are limited.

The two tiers give the same bits: the kernels use only operations that CPython and numba round
alike (IEEE-754 double arithmetic, ``math``'s libm functions, comparisons), with squares written
as products, since numpy's ``**`` on a float64 scalar calls pow where numba multiplies.
``tests/test_tiered.py`` checks it on episodes of every kind, so an episode that switches tier
part way is the episode it would have been.

``GULL_TIERED=0`` turns it off (the first call compiles, numba's own behaviour). Before a fork
the background compiles are waited for, so that a child process (multiprocessing, Dask's
workers) never inherits numba's compiler lock half-taken; at exit Python waits for them too, so
the compile cache is still written.
"""

from __future__ import annotations

import os
import threading
import time
import types
import weakref

import numba
import numpy as np

__all__ = ["Tiered", "tiered", "interpreted", "enabled", "wait_all"]

_live: weakref.WeakSet = weakref.WeakSet()
#: plain-Python time [s] a kernel may spend while it compiles; then its callers wait for the compile
#: (plain-Python calls hold the GIL, which the compile needs too: a loop of them without this limit
#: delayed the frame kernel's compile from 5 s to 30-40 s)
PLAIN_BUDGET_S = 0.1
#: rows the first call of a kernel may have and still answer as plain Python (it delays the compile
#: by its own time, about 0.2 s at 1024 rows of the frame kernel on the 2-core machine)
FIRST_CALL_ROWS = 1024


def enabled() -> bool:
    """False when ``GULL_TIERED`` is 0 / false / no / off (read at each first call)."""
    return os.environ.get("GULL_TIERED", "1").strip().lower() not in ("0", "false", "no", "off")


def _is_dispatcher(obj) -> bool:
    return isinstance(obj, numba.core.dispatcher.Dispatcher)


def interpreted(fn, _memo: dict | None = None):
    """``fn`` (a numba dispatcher, or a function) as plain Python, every jitted callee as plain Python too."""
    memo = {} if _memo is None else _memo
    py = getattr(fn, "py_func", fn)
    if py in memo:
        return memo[py]
    scope = dict(py.__globals__)  # a copy: the module's own names stay the dispatchers
    out = types.FunctionType(py.__code__, scope, py.__name__, py.__defaults__, py.__closure__)
    memo[py] = out
    for name in py.__code__.co_names:
        if _is_dispatcher(scope.get(name)):
            scope[name] = interpreted(scope[name], memo)
    return out


class Tiered:
    """A numba dispatcher called through two tiers (see the module docstring).

    ``record_args``: positions of 1-element record arrays that the kernel reads as
    ``params[0].field`` (numba's record access; plain Python needs a recarray view).
    ``rows_of(args)``: the work of a call in rows (default: the length of the first argument).
    ``first_rows``: the rows the first call may have (default FIRST_CALL_ROWS; at least ``max_rows``).
    """

    def __init__(self, dispatcher, record_args=(), max_rows: int = 64, rows_of=None, first_rows=None):
        self.dispatcher = dispatcher
        self.py_func = dispatcher.py_func
        self.__doc__ = dispatcher.__doc__
        self.__name__ = getattr(dispatcher, "__name__", "kernel")
        self.record_args = tuple(record_args)
        self.max_rows = int(max_rows)
        self.first_rows = max(self.max_rows, FIRST_CALL_ROWS if first_rows is None else int(first_rows))
        self.rows_of = rows_of or (lambda args: len(args[0]))
        self.interpreted_calls = 0  # calls answered by the plain-Python tier (for tests and benchmarks)
        self.plain_s = 0.0  # and their time [s]
        self._plain = None
        self._thread: threading.Thread | None = None
        self._ready = False
        self._lock = threading.Lock()

    def __call__(self, *args):
        if self._ready:
            return self.dispatcher(*args)
        return self._early_call(args)

    @property
    def compiled(self) -> bool:
        """True once every call goes to the compiled kernel."""
        return self._ready

    def _early_call(self, args):
        if not enabled():
            self._ready = True
            return self.dispatcher(*args)
        with self._lock:
            if self._thread is None:
                signature = tuple(numba.typeof(a) for a in args)
                self._thread = threading.Thread(
                    target=self._compile, args=(signature,), name=f"gull-compile-{self.__name__}"
                )
                _live.add(self)
                self._thread.start()
        limit = self.first_rows if self.interpreted_calls == 0 else self.max_rows
        if self._ready or self.rows_of(args) > limit or self.plain_s >= PLAIN_BUDGET_S:
            self.wait()
            return self.dispatcher(*args)
        self.interpreted_calls += 1
        t = time.perf_counter()
        try:
            return self.call_plain(*args)
        finally:
            self.plain_s += time.perf_counter() - t

    def call_plain(self, *args):
        """The plain-Python tier, whatever the compile's state (the early calls; tests compare it)."""
        if self._plain is None:
            self._plain = interpreted(self.dispatcher)
        return self._plain(*_record_views(args, self.record_args))

    def _compile(self, signature) -> None:
        try:
            self.dispatcher.compile(signature)
        except Exception:  # noqa: BLE001 - the compiled call raises it again, in the caller's thread
            pass
        finally:
            self._ready = True

    def wait(self) -> None:
        """Wait for the background compile, if one is running."""
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join()


def _record_views(args, record_args) -> list:
    """``args`` with the 1-element record arrays at ``record_args`` as recarray views (``p[0].field``)."""
    args = list(args)
    for i in record_args:
        args[i] = args[i].view(np.recarray)
    return args


def tiered(kernel, **options):
    """``Tiered(kernel, **options)``; under NUMBA_DISABLE_JIT=1 (a plain function) the plain tier only."""
    if _is_dispatcher(kernel):
        return Tiered(kernel, **options)
    record_args = tuple(options.get("record_args", ()))

    def plain(*args):
        return kernel(*_record_views(args, record_args))

    plain.py_func = kernel
    plain.__doc__, plain.__name__ = kernel.__doc__, kernel.__name__
    return plain


def wait_all() -> None:
    """Wait for every background compile of this process."""
    for kernel in list(_live):
        kernel.wait()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=wait_all)
