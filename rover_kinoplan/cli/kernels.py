"""Compile or load the numba kernels before a command's own clock starts, and say so.

numba compiles the ``cache=True`` kernels on their first call and keeps them under
``NUMBA_CACHE_DIR`` (``rk-<source key>``, see :mod:`rover_kinoplan.numba_cache`). On a fresh
install that first call takes 20–30 s, so ``plan`` compiles before its planning clock starts
(:func:`rover_kinoplan.planning.warmup.warm_up`, as the node does) and reports the time as
``compile_time_s``; ``plan``, ``simulate`` and ``replay`` print :data:`NOTICE` on stderr
when a first-run compile is happening.
"""

from __future__ import annotations

import os
import pathlib
import sys
import threading
import time

#: the line printed (after ``rover-kinoplan COMMAND: ``) when the kernels are being compiled
NOTICE = 'compiling the physics kernels (first run, ~30 s)…'
#: a warm-up still running after this many seconds is compiling (loading takes < 1 s)
SLOW_S = 5.0


def cache_folder() -> pathlib.Path:
    """The folder numba keeps this package's physics kernels in.

    ``<NUMBA_CACHE_DIR>/rk-<source key>`` when ``NUMBA_CACHE_DIR`` is set, else numba's
    default beside the sources (``physics/__pycache__``).
    """
    if os.environ.get('NUMBA_CACHE_DIR'):
        import numba
        return pathlib.Path(numba.config.CACHE_DIR)
    return pathlib.Path(__file__).resolve().parents[1] / 'physics' / '__pycache__'


def cache_is_cold() -> bool:
    """Whether no compiled kernel is cached yet (no numba index file in :func:`cache_folder`)."""
    folder = cache_folder()
    return not (folder.is_dir() and next(folder.rglob('*.nbi'), None) is not None)


class KernelClock:
    """Context manager around code that compiles or loads kernels.

    On entry it prints ``rover-kinoplan COMMAND: NOTICE`` on stderr at once when the cache is
    cold; with ``watch`` it also prints it (once) when the block is still running after
    :data:`SLOW_S` (a partly filled cache: some kernels are new). ``elapsed`` is the block's
    wall time [s], ``noticed`` whether the line was printed.
    """

    def __init__(self, command: str, *, watch: bool = False):
        self.command, self.watch = command, watch
        self.elapsed, self.noticed = 0.0, False
        self._lock, self._timer, self._t0 = threading.Lock(), None, 0.0

    def _notice(self) -> None:
        with self._lock:
            if not self.noticed:
                self.noticed = True
                print(f'rover-kinoplan {self.command}: {NOTICE}', file=sys.stderr, flush=True)

    def __enter__(self) -> 'KernelClock':
        self._t0 = time.perf_counter()
        if cache_is_cold():
            self._notice()
        elif self.watch:
            self._timer = threading.Timer(SLOW_S, self._notice)
            self._timer.daemon = True
            self._timer.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._timer is not None:
            self._timer.cancel()
        self.elapsed = time.perf_counter() - self._t0
