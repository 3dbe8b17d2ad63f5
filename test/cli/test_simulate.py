"""``rover-kinoplan simulate``: files written, CSV torques, violations printed, bad input."""

import csv

import numpy as np

from rover_kinoplan.cli import main
from rover_kinoplan.types import TRAJECTORY_COLUMNS


def _read(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_constant_torques_write_trajectory_and_plot(tmp_path, capsys):
    out = tmp_path / 'sim'
    rc = main(['simulate', 'side_slope', '--torques', '2,2,2,2,2,2', '--duration', '0.5',
               '--out', str(out)])
    assert rc == 0
    head, rows = _read(out / 'trajectory.csv')
    assert tuple(head) == TRAJECTORY_COLUMNS
    assert rows.shape == (51, 15)
    assert np.allclose(np.diff(rows[:, 0]), 0.01)
    assert np.all(rows[:-1, 9:] == 2.0)
    assert rows[-1, 7] > rows[0, 7]            # it accelerated forward
    assert (out / 'simulate.png').stat().st_size > 10_000
    assert '"violations"' in capsys.readouterr().out


def test_torques_csv_and_violation_printed(tmp_path, capsys):
    tor = tmp_path / 'u.csv'
    with open(tor, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['u_fl', 'u_fr', 'u_ml', 'u_mr', 'u_rl', 'u_rr'])
        for k in range(30):
            w.writerow([40.0] * 6 if k < 3 else [0.0] * 6)
    rc = main(['simulate', 'side_slope', '--torques-csv', str(tor), '--out', str(tmp_path)])
    assert rc == 0
    head, rows = _read(tmp_path / 'trajectory.csv')
    assert rows.shape == (31, 15) and rows[0, 9] == 40.0 and rows[5, 9] == 0.0
    text = capsys.readouterr().out
    assert 'violation: torque violated' in text


def test_bad_input_is_one_line_exit_1(tmp_path, capsys):
    rc = main(['simulate', 'side_slope', '--torques', '1,2,3', '--duration', '1',
               '--out', str(tmp_path)])
    assert rc == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'expected 6 values' in err[0]
    rc = main(['simulate', 'side_slope', '--torques', '1,1,1,1,1,1', '--out', str(tmp_path)])
    assert rc == 1 and '--duration' in capsys.readouterr().err
