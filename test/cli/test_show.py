"""``rover-kinoplan scenarios`` and ``show`` (docs/DESIGN.md §6.2), through the real CLI."""

import numpy as np
import pytest
from PIL import Image

from rover_kinoplan.cli import main
from rover_kinoplan.scenario import builtin_names


def test_scenarios_lists_one_line_each(capsys):
    assert main(['scenarios']) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == builtin_names()
    for ln in lines:
        assert '20 x 20 m (201 x 201 @ 0.1 m)' in ln and len(ln.split('m)  ', 1)[1]) > 20


def test_show_writes_picture_and_summary(tmp_path, capsys):
    out = tmp_path / 'pics' / 'f7.png'
    assert main(['show', 'fig7_obstacles', '--out', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'sphere fit    max gap' in text and 'overhead' in text and 'region 1' in text
    gap_cm = float(text.split('max gap ')[1].split(' cm')[0])
    assert 0.0 < gap_cm <= 2.0
    assert text.count('cover 1/') == 4
    img = np.asarray(Image.open(out).convert('RGB')).astype(float)
    assert img.shape[0] > 500 and img.shape[1] > 500
    # slippery regions are drawn dark: a good share of very dark pixels, and a varied picture
    assert np.mean(img.sum(axis=2) < 120) > 0.03 and img.std() > 20


def test_show_bad_scenario_is_one_line_exit_1(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('version: 3\n')
    assert main(['show', str(bad)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count('\n') == 0 and 'only version 1' in err


@pytest.mark.parametrize('name', ['sand_crossing'])
def test_show_summary_lists_the_soil(capsys, name):
    assert main(['show', name]) == 0
    text = capsys.readouterr().out
    assert 'deformable' in text and 'k_s=3e+06 N/m^3 c_s=80000 N*s/m^3' in text
