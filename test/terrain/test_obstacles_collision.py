"""Obstacles, hierarchical disc covers, footprint test and the fcl collision world."""

import math

import numpy as np
import pytest

from rover_kinoplan.config import TerrainConfig
from rover_kinoplan.errors import TerrainError
from rover_kinoplan.terrain import build_terrain, disc_cover, footprint_of
from rover_kinoplan.terrain.obstacles import points_in_polygon, polygon_area

L_SHAPE = [[1.0, 3.0], [3.0, 3.0], [3.0, 4.0], [2.0, 4.0], [2.0, 6.0], [1.0, 6.0]]
OBSTACLES = [{'shape': 'cylinder', 'center': [5.0, 5.0], 'radius': 0.5, 'height': 1.0},
             {'shape': 'box', 'center': [12.0, 9.0], 'size': [1.0, 2.0], 'yaw': 0.3,
              'height': 0.8},
             {'shape': 'polygon', 'points': L_SHAPE, 'height': 0.5}]


@pytest.fixture(scope='module')
def flat():
    """Flat ground z = 0.1 on 15 m x 12 m at 0.1 m with the three obstacle kinds."""
    return build_terrain(np.full((121, 151), 0.1), 0.1, obstacles=OBSTACLES)


def dense_points(poly, step=0.01):
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + step, step), np.arange(lo[1], hi[1] + step, step))
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    return np.concatenate([pts[points_in_polygon(pts, poly)], poly])   # interior + vertices


def test_footprints(flat):
    cyl, box, poly = flat.obstacles
    assert polygon_area(cyl.footprint) == pytest.approx(math.pi * 0.25, rel=0.01)
    assert np.linalg.norm(cyl.footprint - [5, 5], axis=1).min() >= 0.5   # contains the circle
    assert polygon_area(box.footprint) == pytest.approx(2.0)
    c, s = math.cos(0.3), math.sin(0.3)
    assert box.footprint == pytest.approx(np.array([12, 9]) + np.array(
        [[-0.5, -1], [0.5, -1], [0.5, 1], [-0.5, 1]]) @ np.array([[c, s], [-s, c]]))
    assert polygon_area(poly.footprint) == pytest.approx(4.0)
    assert [o.base_z for o in flat.obstacles] == pytest.approx([0.1, 0.1, 0.1])
    assert cyl.top_z == pytest.approx(1.1)
    # occupancy marks the samples inside the footprints
    assert flat.occupancy[50, 50] and flat.occupancy[90, 120] and flat.occupancy[35, 15]
    assert not flat.occupancy[45, 45] and not flat.occupancy[50, 25]   # inside the L's notch


@pytest.mark.parametrize('k', [0, 1, 2])
def test_every_level_covers_the_footprint(flat, k):
    ob = flat.obstacles[k]
    pts = dense_points(ob.footprint)
    assert len(ob.cover.levels) == TerrainConfig().disc_levels
    counts = []
    for centers, radii in ob.cover.levels:
        d = np.linalg.norm(pts[:, None, :] - centers[None], axis=2)
        assert (d <= radii[None] + 1e-12).any(axis=1).all()
        counts.append(len(radii))
    assert counts[0] == 1 and counts == sorted(counts)
    # quadtree levels hug the footprint: their total disc area shrinks level by level
    areas = [np.sum(np.pi * r ** 2) for _, r in ob.cover.levels[1:]]
    assert all(a1 <= a0 + 1e-9 for a0, a1 in zip(areas, areas[1:])) and areas[-1] < areas[0]
    assert 0.0 < ob.cover.area_overhead < 2.5


def test_cover_of_a_unit_square_by_hand():
    cover = disc_cover(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), 3)
    (c0, r0), (c1, r1), (c2, r2) = cover.levels
    assert c0 == pytest.approx(np.array([[0.5, 0.5]])) and r0 == pytest.approx([math.sqrt(0.5)])
    assert len(r1) == 4 and r1 == pytest.approx(np.full(4, 0.5 * math.sqrt(0.5)))
    assert len(r2) == 16
    assert cover.area_overhead == pytest.approx(16 * math.pi * (0.25 ** 2 / 2) - 1.0)


def test_footprint_free(flat):
    # cylinder radius 0.5 at (5, 5): the covers are conservative by at most the finest disc size
    assert not flat.footprint_free(5.0, 5.0, 0.1)
    assert not flat.footprint_free(5.8, 5.0, 0.35)
    assert flat.footprint_free(6.5, 5.0, 0.5)
    assert flat.footprint_free(2.6, 4.6, 0.1)            # in the L's notch, clear of its cover
    assert not flat.footprint_free(1.5, 5.5, 0.05)       # inside the L
    assert not flat.footprint_free(-1.0, 5.0, 0.1)       # off the map


def test_traversability_mask_blocks():
    mask = np.zeros((40, 40), dtype=np.int8)
    mask[20, 20] = 100
    t = build_terrain(np.zeros((40, 40)), 0.1, traversability=mask)
    assert t.occupancy.sum() == 1
    assert not t.footprint_free(2.0, 2.2, 0.2)   # 0.2 m from the sample, within r/2 + 0.2
    assert t.footprint_free(2.0, 2.4, 0.3)       # square edge at 2.05: 0.35 away
    with pytest.raises(TerrainError, match='traversability'):
        build_terrain(np.zeros((40, 40)), 0.1, traversability=mask[:, :30])


@pytest.mark.parametrize('spec, msg', [
    ({'shape': 'cone', 'center': [1, 1], 'height': 1}, 'shape'),
    ({'shape': 'cylinder', 'center': [1, 1], 'height': 1}, 'missing radius'),
    ({'shape': 'cylinder', 'center': [1, 1], 'radius': -1, 'height': 1}, 'radius'),
    ({'shape': 'cylinder', 'center': [1, 1], 'radius': 1, 'height': 1, 'size': 2}, 'unknown key'),
    ({'shape': 'box', 'center': [1, 1, 2], 'size': [1, 1], 'height': 1}, 'center'),
    ({'shape': 'box', 'center': [1, 1], 'size': [0, 1], 'height': 1}, 'size'),
    ({'shape': 'polygon', 'points': [[0, 0], [1, 0]], 'height': 1}, 'points'),
    ({'shape': 'polygon', 'points': [[0, 0], [2, 2], [2, 0], [0, 1]], 'height': 1}, 'cross'),
    ({'shape': 'polygon', 'points': [[0, 0], [1, 0], [2, 0]], 'height': 1}, 'zero area'),
    ({'shape': 'box', 'center': [1, 1], 'size': [1, 1], 'height': float('nan')}, 'height')])
def test_bad_obstacles(spec, msg):
    with pytest.raises(TerrainError, match=msg):
        footprint_of(spec)


def test_obstacle_off_the_map():
    with pytest.raises(TerrainError, match=r'obstacles\[0\].*outside'):
        build_terrain(np.zeros((20, 20)), 0.1, obstacles=[
            {'shape': 'cylinder', 'center': [1.9, 1.0], 'radius': 0.3, 'height': 1}])


EYE = np.eye(3)


def yaw(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_box_over_flat_terrain_spheres(flat):
    world = flat.collision
    half = [0.5, 0.25, 0.1]
    # sphere tops touch the surface z = 0.1 at every sample; box bottom at 0.3
    ground = lambda c: world.box_distance(c, EYE, half, obstacles=False)  # noqa: E731
    assert ground([8.0, 2.0, 0.4]) == pytest.approx(0.2, abs=1e-6)
    # bottom 5 cm below the surface: penetration 5 cm
    assert ground([8.0, 2.0, 0.15]) == pytest.approx(-0.05, abs=1e-6)
    assert world.box_collides([8.0, 2.0, 0.15], EYE, half)
    assert not world.box_collides([8.0, 2.0, 0.4], EYE, half)


def test_box_vs_obstacles_hand_computed(flat):
    world = flat.collision
    half = [0.2, 0.2, 0.2]
    d = lambda c, R=EYE: world.box_distance(c, R, half, terrain=False)  # noqa: E731
    assert d([6.0, 5.0, 0.5]) == pytest.approx(0.3, abs=1e-6)                   # face to cylinder
    assert d([6.0, 5.0, 0.5], yaw(math.pi / 4)) == pytest.approx(0.5 - 0.2 * math.sqrt(2), abs=1e-6)
    assert d([5.0, 5.0, 1.4]) == pytest.approx(0.1, abs=1e-6)                   # above the top 1.1
    assert d([5.6, 5.0, 0.5]) == pytest.approx(-0.1, abs=1e-6)                  # 10 cm into it
    # rotated box obstacle (yaw 0.3): query along its local +x axis, 0.5 + 0.4 + 0.2 from centre
    ux = np.array([math.cos(0.3), math.sin(0.3)])
    c = np.array([12.0, 9.0]) + 1.1 * ux
    assert d([c[0], c[1], 0.5], yaw(0.3)) == pytest.approx(0.4, abs=1e-6)
    # non-convex L prism: box in the notch corner (2.5, 4.5): 0.3 from both inner walls
    assert d([2.5, 4.5, 0.3]) == pytest.approx(0.3, abs=1e-6)
    assert d([2.5, 4.5, 0.3 + 0.5]) == pytest.approx(0.3, abs=1e-6)
    assert d([1.5, 5.0, 0.9]) == pytest.approx(0.1, abs=1e-6)                   # above L top 0.6
    assert world.n_obstacle_shapes >= 4                                         # L split in parts


def test_obstacle_world_is_the_obstacles_alone():
    ter = build_terrain(np.full((121, 151), 0.1), 0.1, obstacles=OBSTACLES)
    world = ter.obstacle_world
    assert 'collision' not in ter.__dict__                  # no terrain-sphere world built
    assert world.n_shapes >= 4 and list(world.owner[:2]) == [0, 1]
    assert set(world.owner[2:]) == {2}                      # the L's convex prisms
    for n, ob in enumerate(ter.obstacles):                  # AABBs: the solids' extents
        sel = world.owner == n
        lo, hi = world.aabb_lo[sel].min(axis=0), world.aabb_hi[sel].max(axis=0)
        if ob.shape == 'cylinder':
            xy_lo, xy_hi = ob.params['center'] - 0.5, ob.params['center'] + 0.5
        else:
            xy_lo, xy_hi = ob.footprint.min(axis=0), ob.footprint.max(axis=0)
        assert lo == pytest.approx([*xy_lo, ob.base_z]) and hi == pytest.approx([*xy_hi, ob.top_z])
    assert ter.collision.n_obstacle_shapes == world.n_shapes
    assert ter.collision._obstacle_world is world           # shared, not built twice
    half = [0.2, 0.2, 0.2]
    assert world.box_distance([6.0, 5.0, 0.5], EYE, half) == pytest.approx(0.3, abs=1e-6)
    # a sequence of boxes driven into the cylinder's side: the first beyond 1 mm is found
    xs = np.linspace(6.0, 5.6, 41)                          # 1 cm per box, 0.3 m clear -> 0.1 in
    centers = np.column_stack([xs, np.full(41, 5.0), np.full(41, 0.5)])
    hit = world.first_penetration(centers, np.repeat(EYE[None], 41, axis=0), half, 1e-3)
    assert hit is not None and hit[:2] == (31, 0) and hit[2] == pytest.approx(0.01, abs=1e-4)
    assert world.first_penetration(centers[:31], np.repeat(EYE[None], 31, axis=0), half,
                                   1e-3) is None
