"""Key numba's on-disk cache by the package's compiled sources.

numba's ``cache=True`` checks only the source file of the function it loads. A kernel that
calls a function from another module keeps its cached machine code, with the old callee
compiled into it, after that other module changed: an edited contact law would silently not
run. So the cache goes into a subfolder named by a hash of every module that holds compiled
code, and any change to one of them starts a fresh cache (compiled once, ~20–30 s).

:func:`configure` runs when :mod:`rover_kinoplan` is imported, before any kernel is defined.
"""

from __future__ import annotations

import hashlib
import os
import pathlib

#: subpackages whose modules hold ``@njit`` kernels
COMPILED = ('physics', 'planning', 'replay', 'terrain')


def source_key(root: pathlib.Path | None = None) -> str:
    """Short hash of the compiled subpackages' sources (names and contents).

    :param root: the package folder (default: this package)
    :return: 12 hex digits
    """
    root = root or pathlib.Path(__file__).resolve().parent
    h = hashlib.sha1()
    for sub in COMPILED:
        for path in sorted((root / sub).rglob('*.py')):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:12]


def configure() -> str | None:
    """Point numba's cache at ``<NUMBA_CACHE_DIR>/rk-<source key>``.

    Without ``NUMBA_CACHE_DIR`` numba keeps its default (``__pycache__`` beside the sources,
    where the stale-callee problem remains; ``make`` always sets it).  Old ``rk-*`` folders
    are left in place: another version of the package may be using one.

    :return: the cache folder used, or None when numba's default is kept
    """
    base = os.environ.get('NUMBA_CACHE_DIR')
    if not base:
        return None
    import numba
    folder = os.path.join(base, f'rk-{source_key()}')
    numba.config.CACHE_DIR = folder
    return folder
