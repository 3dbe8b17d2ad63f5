"""Shared pytest set-up: numba cache inside the workspace, headless matplotlib."""

import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
os.environ.setdefault('NUMBA_CACHE_DIR', str(ROOT / '.numba_cache'))
os.environ.setdefault('MPLBACKEND', 'Agg')
