"""Compiling the kernels is not planning (issue 15, item 18).

On a fresh install the first ``plan`` compiles the numba kernels (20–60 s). That happens before
the planning clock starts, is reported as ``compile_time_s`` in result.json, and is announced
on stderr; ``simulate`` and ``replay`` announce a first-run compile too.
"""

import json
import os
import pathlib
import subprocess
import sys

import pytest

from rover_kinoplan.cli import kernels, main
from rover_kinoplan.results import RESULT_KEYS

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.timeout(600)
def test_first_plan_with_an_empty_cache_compiles_before_the_clock(tmp_path):
    """A cold compile (an empty NUMBA_CACHE_DIR, ~30–60 s; paid once in the suite): the
    10 s default budget of fig5_slippery is not spent on it."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba_cache'), MPLBACKEND='Agg')
    out = tmp_path / 'fig5'
    p = subprocess.run([sys.executable, '-m', 'rover_kinoplan', 'plan', 'fig5_slippery',
                        '--out', str(out), '--time-limit', '10', '--no-png'],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=580)
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads((out / 'result.json').read_text())
    assert tuple(res) == RESULT_KEYS + ('compile_time_s',)
    assert res['status'] == 'SUCCESS' and res['goal_reached']
    assert 0 < res['planning_time_s'] <= 10.0
    assert res['compile_time_s'] >= 0
    # the cache was empty: the notice came, once, before any progress line
    lines = p.stderr.splitlines()
    notice = [i for i, ln in enumerate(lines) if kernels.NOTICE in ln]
    assert len(notice) == 1 and lines[notice[0]] == f'rover-kinoplan plan: {kernels.NOTICE}', \
        p.stderr[-3000:]
    assert not any(ln.startswith('plan fig5_slippery:') for ln in lines[:notice[0]])
    assert 'kernels compiled in' in lines[-1]


def test_cache_is_cold_reads_the_configured_folder(tmp_path, monkeypatch):
    import numba
    monkeypatch.setenv('NUMBA_CACHE_DIR', str(tmp_path))
    monkeypatch.setattr(numba.config, 'CACHE_DIR', str(tmp_path / 'rk-0'))
    assert kernels.cache_is_cold()
    (tmp_path / 'rk-0' / 'physics_1').mkdir(parents=True)
    assert kernels.cache_is_cold()
    (tmp_path / 'rk-0' / 'physics_1' / 'step.step-1.py311.nbi').write_bytes(b'')
    assert not kernels.cache_is_cold()


@pytest.mark.parametrize('cold', [True, False])
def test_simulate_and_replay_announce_a_first_run_compile(cold, tiny_scenario, tmp_path,
                                                          monkeypatch, capsys):
    """The kernels are already compiled here (conftest), so a cold cache is simulated by the
    check itself; the real check is in the subprocess test above."""
    monkeypatch.setattr(kernels, 'cache_is_cold', lambda: cold)
    out = tmp_path / 'sim'
    assert main(['simulate', str(tiny_scenario), '--torques', '3,3,3,3,3,3', '--duration',
                 '0.2', '--out', str(out)]) == 0
    err = capsys.readouterr().err
    assert (f'rover-kinoplan simulate: {kernels.NOTICE}' in err) == cold, err
    main(['replay', str(tiny_scenario), str(out / 'trajectory.csv')])
    err = capsys.readouterr().err
    assert (f'rover-kinoplan replay: {kernels.NOTICE}' in err) == cold, err
