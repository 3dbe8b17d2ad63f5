"""Built-in scenarios: size, relief, sphere fit, poses, and that each task is meaningful.

"Meaningful" is checked geometrically on a clearance map: the direct route meets the feature
the scenario is about, and a detour (or crossing) with room for the rover exists.
"""

import math

import numpy as np
import pytest
from scipy import ndimage

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.scenario import BUILTIN_DIR, builtin_names, load_scenario
from rover_kinoplan.scenarios import generate
from rover_kinoplan.terrain.obstacles import points_in_polygon

NAMES = builtin_names()
ROVER_HALF_WIDTH = 0.6        # 0.46 m half width over the wheels + margin [m]


@pytest.fixture(scope='module')
def loaded():
    return {n: load_scenario(n) for n in NAMES}


def slope_deg(t):
    gy, gx = np.gradient(t.grid.elevation, t.grid.resolution)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def segment(a, b, step=0.05):
    n = int(math.hypot(b.x - a.x, b.y - a.y) / step) + 1
    s = np.linspace(0.0, 1.0, n)
    return a.x + s * (b.x - a.x), a.y + s * (b.y - a.y)


def cells(t, x, y):
    i = np.rint((np.asarray(y) - t.grid.origin[1]) / t.grid.resolution).astype(int)
    j = np.rint((np.asarray(x) - t.grid.origin[0]) / t.grid.resolution).astype(int)
    return i, j


def reachable(t, forbidden, start, goal, clearance=ROVER_HALF_WIDTH):
    """Start and goal in one connected component of cells with enough clearance."""
    free = ndimage.distance_transform_edt(~forbidden) * t.grid.resolution >= clearance
    comp, _ = ndimage.label(free)
    (si, sj), (gi, gj) = cells(t, start.x, start.y), cells(t, goal.x, goal.y)
    return comp[si, sj] != 0 and comp[si, sj] == comp[gi, gj]


def forbidden_of(t, steep_deg=20.0):
    return t.occupancy | t.regions.slippery_mask | (slope_deg(t) > steep_deg)


def test_six_builtins():
    assert len(NAMES) == 6


@pytest.mark.parametrize('name', NAMES)
def test_grid_files_and_relief(loaded, name):
    s = loaded[name]
    g = s.terrain.grid
    assert g.shape == (201, 201) and g.resolution == 0.1
    assert g.extent == pytest.approx((0.0, 20.0, 0.0, 20.0))
    assert np.load(BUILTIN_DIR / f'{name}_elevation.npy').dtype == np.float32
    assert np.load(BUILTIN_DIR / f'{name}_regions.npy').dtype == np.uint8
    assert s.description and '\n' not in s.description
    # real relief, not a flat map: heights span > 0.4 m and the ground is tilted somewhere
    z = g.elevation
    assert np.ptp(z) > 0.4 and np.percentile(slope_deg(s.terrain), 90) > 2.0
    sl = slope_deg(s.terrain)
    if name == 'side_slope':
        assert 33.0 <= sl.max() <= 37.0
    else:
        assert np.mean(sl > 12.0) < 0.01


@pytest.mark.parametrize('name', NAMES)
def test_sphere_fit_within_2cm(loaded, name):
    gap = loaded[name].terrain.spheres.max_gap_m
    assert 0.0 < gap <= 0.02


@pytest.mark.parametrize('name', NAMES)
def test_start_goal_free_gentle_and_away_from_edges(loaded, name):
    s = loaded[name]
    t = s.terrain
    for which, p in (('start', s.start), ('goal', s.goal)):
        assert 1.5 <= p.x <= 18.5 and 1.5 <= p.y <= 18.5
        away = 0.7 if (name, which) == ('narrow_passage', 'start') else 1.5
        assert t.footprint_free(p.x, p.y, away), (name, which)
        xs, ys = np.meshgrid(p.x + np.linspace(-1, 1, 9), p.y + np.linspace(-1, 1, 9))
        assert np.degrees(t.grid.slope(xs, ys)).max() <= 12.0
        i, j = cells(t, p.x, p.y)
        assert t.regions.labels[i, j] == 0


@pytest.mark.parametrize('name', ['fig5_slippery', 'fig6_large_slippery', 'fig7_obstacles'])
def test_direct_route_blocked_detour_exists(loaded, name):
    s = loaded[name]
    t = s.terrain
    i, j = cells(t, *segment(s.start, s.goal))
    forbidden = forbidden_of(t)
    assert forbidden[i, j].any()
    assert reachable(t, forbidden, s.start, s.goal, clearance=1.0)


def test_fig6_is_larger_and_tighter(loaded):
    f5, f6 = loaded['fig5_slippery'], loaded['fig6_large_slippery']
    assert f6.terrain.regions.slippery_mask.sum() > 2 * f5.terrain.regions.slippery_mask.sum()
    d = KinoplanConfig().physics
    assert f6.config.physics.slip_long_max < d.slip_long_max
    assert f6.config.physics.slip_lat_max < d.slip_lat_max
    c = f5.terrain.regions.classes[1]
    assert (c.mu_static, c.mu_kinetic) == (0.0, 0.0)


def test_fig7_obstacle_kinds(loaded):
    obs = loaded['fig7_obstacles'].terrain.obstacles
    assert 3 <= len(obs) <= 5 and {o.shape for o in obs} == {'cylinder', 'box', 'polygon'}
    assert loaded['fig7_obstacles'].terrain.regions.slippery_mask.any()


def test_sand_on_the_direct_route_and_crossable(loaded):
    s = loaded['sand_crossing']
    t = s.terrain
    sand = t.regions.classes[2]
    assert (sand.deformable.modulus, sand.deformable.damping) == (3.0e6, 8.0e4)
    i, j = cells(t, *segment(s.start, s.goal))
    assert t.regions.deformable_mask[i, j].sum() >= 30           # >= 3 m of sand on the line
    assert (t.regions.soil_modulus[t.regions.deformable_mask] == 3.0e6).all()
    assert reachable(t, forbidden_of(t), s.start, s.goal)        # sand itself is allowed


def test_side_slope_rolls_the_straight_drive_and_has_a_detour(loaded):
    s = loaded['side_slope']
    t = s.terrain
    x, y = segment(s.start, s.goal)
    g = t.grid.gradient(x, y)
    heading = np.array([math.cos(s.start.theta), math.sin(s.start.theta)])
    lateral = np.array([-heading[1], heading[0]])
    roll = np.arctan(np.abs(g @ lateral))
    assert roll.max() > 0.5 + 0.05                                # roll bound 0.5 rad violated
    assert reachable(t, forbidden_of(t, steep_deg=12.0), s.start, s.goal, clearance=1.0)


def test_narrow_passage_needs_backing_out(loaded):
    s = loaded['narrow_passage']
    t = s.terrain
    st, gl = s.start, s.goal
    heading = np.array([math.cos(st.theta), math.sin(st.theta)])
    assert np.dot([gl.x - st.x, gl.y - st.y], heading) < -5.0        # goal is behind
    ahead = np.array([st.x, st.y]) + 1.8 * heading
    assert not t.footprint_free(*ahead, 0.3)                          # closed end ahead
    # corridor ~1.8 m: the free width across the start
    ys = st.y + np.arange(-1.2, 1.2, 0.01)          # walls are 0.4 m thick from 0.9 m
    pts = np.stack([np.full_like(ys, st.x), ys], axis=1)
    free = ~np.any([points_in_polygon(pts, ob.footprint) for ob in t.obstacles], axis=0)
    assert 1.7 <= free.sum() * 0.01 <= 1.9
    # the conservative disc covers still leave room for the 0.92 m wide rover
    assert t.footprint_free(st.x, st.y, 0.5)
    # too narrow to turn (turning circle diameter 2 rho_min ~ 5 m), but reachable backwards
    assert 2 * KinoplanConfig().rover.rho_min > 2.5 * free.sum() * 0.01
    assert reachable(t, forbidden_of(t), st, gl, clearance=0.6)


def test_generator_is_deterministic(tmp_path):
    """Regenerating reproduces the committed files (heights to 1e-5 m: libm/SIMD exp may
    differ in the last bit between CPUs)."""
    for name in generate.SCENARIOS:
        generate.write(name, tmp_path)
        assert (tmp_path / f'{name}.yaml').read_text() == \
            (BUILTIN_DIR / f'{name}.yaml').read_text(), f'{name}.yaml is stale'
        new, old = (np.load(d / f'{name}_elevation.npy') for d in (tmp_path, BUILTIN_DIR))
        assert new.dtype == old.dtype and np.allclose(new, old, rtol=0, atol=1e-5), name
        new, old = (np.load(d / f'{name}_regions.npy') for d in (tmp_path, BUILTIN_DIR))
        assert np.array_equal(new, old), name
