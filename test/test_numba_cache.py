"""The numba cache is keyed by the compiled sources, so an edited callee is never served stale."""

import os
import pathlib

import numba

import rover_kinoplan
from rover_kinoplan import numba_cache


def _package(root: pathlib.Path) -> pathlib.Path:
    for sub in numba_cache.COMPILED:
        (root / sub).mkdir(parents=True)
        (root / sub / 'kernels.py').write_text(f'# {sub}\n')
    (root / 'cli.py').write_text('# not compiled\n')
    return root


def test_key_follows_every_compiled_module_and_nothing_else(tmp_path):
    root = _package(tmp_path / 'pkg')
    key = numba_cache.source_key(root)
    assert len(key) == 12 and key == numba_cache.source_key(root)
    (root / 'cli.py').write_text('# edited, but holds no kernel\n')
    assert numba_cache.source_key(root) == key
    # a callee in another module than its caller: the case numba's own check misses
    (root / 'physics' / 'contact.py').write_text('x = 1\n')
    key2 = numba_cache.source_key(root)
    assert key2 != key
    (root / 'physics' / 'contact.py').write_text('x = 2\n')
    assert numba_cache.source_key(root) not in (key, key2)


def test_configure_points_numba_at_the_keyed_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(numba.config, 'CACHE_DIR', numba.config.CACHE_DIR)
    monkeypatch.setenv('NUMBA_CACHE_DIR', str(tmp_path))
    folder = numba_cache.configure()
    key = numba_cache.source_key(pathlib.Path(rover_kinoplan.__file__).parent)
    assert folder == os.path.join(str(tmp_path), f'rk-{key}') == numba.config.CACHE_DIR
    monkeypatch.delenv('NUMBA_CACHE_DIR')
    before = numba.config.CACHE_DIR
    assert numba_cache.configure() is None and numba.config.CACHE_DIR == before


def test_the_package_import_configured_it():
    """Importing rover_kinoplan (which every kernel module does first) set the folder."""
    base = os.environ.get('NUMBA_CACHE_DIR')
    key = numba_cache.source_key(pathlib.Path(rover_kinoplan.__file__).parent)
    if base:      # make sets it: every kernel of this test run compiles into the keyed folder
        assert numba.config.CACHE_DIR == os.path.join(base, f'rk-{key}')
    else:
        assert f'rk-{key}' not in str(numba.config.CACHE_DIR)
