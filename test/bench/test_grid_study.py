"""The grid study of BENCHMARKS.md ("Accuracy on any grid") at the coarsest grid."""

import pytest

from rover_kinoplan.bench import grid_study


def test_coarsest_grid_row_is_exact_on_planes():
    """At 0.2 m the flat drive, the total load, coasting and the frictionless slide are the
    closed form (planes are planes at any grid); the wavy drive is a finite speed."""
    r = grid_study.row(0.2)
    assert abs(r['flat_speed_error']) < 1e-3 and abs(r['slide_speed_error']) < 1e-3
    assert r['flat_load_min'] == pytest.approx(r['flat_load_max'], rel=1e-3)
    assert abs(r['coast_decel']) < 1e-3
    assert 1.5 < r['wavy_speed'] < 3.0 and r['wavy_load_min'] < r['wavy_load_max']
