"""Scenario file v1 loader (docs/DESIGN.md §6.1): valid files, overrides, every malformed input."""

import copy

import numpy as np
import pytest
import yaml
from PIL import Image

from rover_kinoplan.errors import ErrorCode, ScenarioError
from rover_kinoplan.scenario import BUILTIN_DIR, builtin_names, load_scenario

NY, NX = 30, 40     # 3.9 m x 2.9 m at 0.1 m


def base_doc():
    return {
        'version': 1, 'name': 'tiny', 'description': 'unit-test scenario',
        'terrain': {
            'elevation': 'arrays/elev.npy', 'resolution': 0.1, 'origin': [1.0, 2.0],
            'regions': {'labels': 'arrays/labels.npy',
                        'default': {'mu_static': 0.8, 'mu_kinetic': 0.6},
                        'classes': {1: {'name': 'ice', 'mu_static': 0.0, 'mu_kinetic': 0.0},
                                    2: {'name': 'sand', 'mu_static': 0.6, 'mu_kinetic': 0.5,
                                        'deformable': {'modulus': 3.0e6,
                                                       'damping': 8.0e4}}}}},
        'obstacles': [{'shape': 'cylinder', 'center': [3.5, 3.0], 'radius': 0.3, 'height': 1.0},
                      {'shape': 'box', 'center': [2.0, 4.0], 'size': [0.4, 0.6], 'yaw': 0.3,
                       'height': 0.8},
                      {'shape': 'polygon', 'points': [[4.0, 2.5], [4.5, 2.5], [4.5, 3.0]],
                       'height': 0.5}],
        'rover': {'v_max': 0.4}, 'planner': {'subgoal_retries': 3},
        'start': {'x': 1.5, 'y': 2.5, 'theta': 0.0},
        'goal': {'x': 4.5, 'y': 4.5, 'theta': 1.57},
    }


@pytest.fixture
def scen(tmp_path):
    """Write the arrays; return a function that writes a doc and returns its path."""
    (tmp_path / 'arrays').mkdir()
    i, j = np.mgrid[0:NY, 0:NX]
    np.save(tmp_path / 'arrays' / 'elev.npy', (0.01 * j + 0.02 * i).astype(np.float32))
    labels = np.zeros((NY, NX), np.uint8)
    labels[5:10, 5:10] = 1
    labels[20:25, 25:30] = 2
    np.save(tmp_path / 'arrays' / 'labels.npy', labels)

    def write(doc, name='s.yaml'):
        p = tmp_path / name
        p.write_text(yaml.safe_dump(doc, sort_keys=False))
        return p
    return write


def test_valid_file_loads_with_relative_paths(scen, tmp_path, monkeypatch):
    path = scen(base_doc())
    monkeypatch.chdir('/')                       # paths resolve against the file, not the cwd
    s = load_scenario(path)
    assert s.name == 'tiny' and s.description == 'unit-test scenario' and s.path == path
    g = s.terrain.grid
    assert g.shape == (NY, NX) and g.origin == (1.0, 2.0)
    assert g.height(1.0 + 0.1 * 7, 2.0 + 0.1 * 4) == pytest.approx(0.07 + 0.08, abs=1e-6)
    assert s.terrain.regions.mu_static[7, 7] == 0.0
    assert s.terrain.regions.deformable_mask.sum() == 25
    assert s.terrain.regions.classes[2].deformable.modulus == 3.0e6
    assert [o.shape for o in s.terrain.obstacles] == ['cylinder', 'box', 'polygon']
    assert s.config.rover.v_max == 0.4 and s.config.planner.subgoal_retries == 3
    assert (s.start.x, s.start.y, s.start.theta) == (1.5, 2.5, 0.0)
    assert s.goal.theta == pytest.approx(1.57)


def test_optional_parts_and_extensions(scen):
    doc = base_doc()
    for key in ('obstacles', 'rover', 'planner', 'description', 'name'):
        del doc[key]
    del doc['terrain']['regions'], doc['terrain']['origin']
    doc['start'], doc['goal'] = {'x': 0.5, 'y': 0.5, 'theta': 0}, {'x': 3.0, 'y': 2.0, 'theta': 0}
    doc['physics'] = {'slip_lat_max': 0.05}
    doc['terrain']['sphere_radius'] = 0.3
    s = load_scenario(scen(doc, 'plain.yaml'))
    assert s.name == 'plain' and s.description == ''
    assert s.terrain.grid.origin == (0.0, 0.0) and s.terrain.obstacles == ()
    assert s.config.physics.slip_lat_max == 0.05 and s.terrain.spheres.radius == 0.3
    assert (s.terrain.regions.labels == 0).all()
    s2 = load_scenario(scen(doc, 'plain.yaml'), overrides={'planner': {'subgoal_retries': 9}})
    assert s2.config.planner.subgoal_retries == 9 and s2.config.physics.slip_lat_max == 0.05


def test_traversability_extension(scen, tmp_path):
    mask = np.zeros((NY, NX), np.int8)
    mask[15, 20] = 100
    np.save(tmp_path / 'arrays' / 'trav.npy', mask)
    doc = base_doc()
    doc['terrain']['traversability'] = 'arrays/trav.npy'
    s = load_scenario(scen(doc))
    assert s.terrain.occupancy[15, 20] and not s.terrain.footprint_free(3.0, 3.5, 0.1)


def test_image_elevation(scen, tmp_path):
    i, j = np.mgrid[0:NY, 0:NX]
    gray = (1000 * j + 300 * i).astype(np.uint16)
    Image.fromarray(np.flipud(gray)).save(tmp_path / 'arrays' / 'elev.png')
    doc = base_doc()
    doc['terrain']['elevation'] = 'arrays/elev.png'
    doc['terrain']['elevation_range'] = [0.0, 6.5535]        # 1e-4 m per gray level
    s = load_scenario(scen(doc))
    assert s.terrain.grid.height(1.0 + 0.1 * 30, 2.0 + 0.1 * 20) == pytest.approx(3.6, abs=1e-9)
    del doc['terrain']['elevation_range']
    with pytest.raises(ScenarioError, match='elevation_range'):
        load_scenario(scen(doc))


def _set(doc, path, value):
    *keys, last = path
    d = doc
    for k in keys:
        d = d[k]
    if value is KeyError:
        del d[last]
    else:
        d[last] = value


NAN, INF = float('nan'), float('inf')
CASES = [
    # (id, path in doc, new value, expected message fragment)
    ('missing-elevation-file', ('terrain', 'elevation'), 'arrays/none.npy', 'file not found'),
    ('missing-labels-file', ('terrain', 'regions', 'labels'), 'nope.npy', 'file not found'),
    ('int-elevation', ('terrain', 'elevation'), 'arrays/int.npy', 'floats'),
    ('3d-elevation', ('terrain', 'elevation'), 'arrays/cube.npy', '2-D'),
    ('float-labels', ('terrain', 'regions', 'labels'), 'arrays/flabels.npy', 'integers'),
    ('labels-shape', ('terrain', 'regions', 'labels'), 'arrays/labels_t.npy',
     'differs from elevation'),
    ('undefined-label', ('terrain', 'regions', 'classes'), {1: {'mu_static': 0, 'mu_kinetic': 0}},
     'label 2 is not defined'),
    ('zero-resolution', ('terrain', 'resolution'), 0.0, 'resolution'),
    ('negative-resolution', ('terrain', 'resolution'), -0.1, 'resolution'),
    ('missing-resolution', ('terrain', 'resolution'), KeyError, 'missing resolution'),
    ('nan-start', ('start', 'x'), NAN, 'start.x: must be finite'),
    ('inf-goal', ('goal', 'theta'), INF, 'goal.theta: must be finite'),
    ('nan-origin', ('terrain', 'origin'), [0.0, NAN], 'origin: must be finite'),
    ('start-outside', ('start', 'x'), 0.5, 'start .* outside the map'),
    ('goal-outside', ('goal', 'y'), 9.0, 'goal .* outside the map'),
    ('unknown-top', ('colour',), 'red', "unknown key 'colour'"),
    ('unknown-terrain', ('terrain', 'scale'), 2, "terrain: unknown key 'scale'"),
    ('unknown-regions', ('terrain', 'regions', 'extra'), 1, "regions: unknown key 'extra'"),
    ('unknown-class', ('terrain', 'regions', 'classes', 1, 'colour'), 'b', "unknown key 'colour'"),
    ('unknown-deformable', ('terrain', 'regions', 'classes', 2, 'deformable', 'plastic'), 1,
     "unknown key 'plastic'"),
    ('unknown-obstacle', ('obstacles', 0, 'colour'), 'b', "obstacles\\[0\\]: unknown key 'colour'"),
    ('unknown-start', ('start', 'z'), 0.3, "start: unknown key 'z'"),
    ('unknown-rover', ('rover', 'wings'), 2, "rover: unknown key 'wings'"),
    ('bad-planner-value', ('planner', 'subgoal_retries'), -1, 'planner.subgoal_retries'),
    ('unknown-physics', ('physics',), {'warp': 1}, "physics: unknown key 'warp'"),
    ('version-2', ('version',), 2, 'only version 1'),
    ('missing-version', ('version',), KeyError, 'missing version'),
    ('missing-start', ('start',), KeyError, 'missing start'),
    ('missing-goal', ('goal',), KeyError, 'missing goal'),
    ('missing-theta', ('goal', 'theta'), KeyError, 'goal: missing theta'),
    ('string-coordinate', ('start', 'y'), 'north', 'start.y: expected a number'),
    ('bad-obstacle-shape', ('obstacles', 1, 'shape'), 'sphere', 'obstacles\\[1\\].shape'),
    ('obstacle-list', ('obstacles',), {'shape': 'box'}, 'obstacles: expected a list'),
    ('mu-negative', ('terrain', 'regions', 'default', 'mu_static'), -0.2, 'mu_static'),
]


@pytest.mark.parametrize('path, value, msg', [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed_scenarios(scen, tmp_path, path, value, msg):
    a = tmp_path / 'arrays'
    np.save(a / 'int.npy', np.zeros((NY, NX), np.int32))
    np.save(a / 'cube.npy', np.zeros((NY, NX, 2)))
    np.save(a / 'flabels.npy', np.zeros((NY, NX)))
    np.save(a / 'labels_t.npy', np.zeros((NX, NY), np.uint8))
    doc = copy.deepcopy(base_doc())
    _set(doc, path, value)
    with pytest.raises(ScenarioError, match=msg) as err:
        load_scenario(scen(doc))
    text = str(err.value)
    assert text.startswith('s.yaml: ') and '\n' not in text


def test_outside_map_codes(scen):
    doc = base_doc()
    doc['start']['x'] = 0.5
    with pytest.raises(ScenarioError) as err:
        load_scenario(scen(doc))
    assert err.value.code == ErrorCode.START_OUTSIDE_MAP
    doc = base_doc()
    doc['goal']['x'] = 99.0
    with pytest.raises(ScenarioError) as err:
        load_scenario(scen(doc))
    assert err.value.code == ErrorCode.GOAL_OUTSIDE_MAP


def test_unreadable_files(scen, tmp_path):
    p = tmp_path / 'broken.yaml'
    p.write_text('version: 1\nterrain: [unclosed\n')
    with pytest.raises(ScenarioError, match='invalid YAML'):
        load_scenario(p)
    p.write_text('- 1\n- 2\n')
    with pytest.raises(ScenarioError, match='expected a mapping'):
        load_scenario(p)
    with pytest.raises(ScenarioError, match='no such file or built-in'):
        load_scenario(tmp_path / 'absent.yaml')
    with pytest.raises(ScenarioError, match='built-ins: fig5_slippery'):
        load_scenario('no_such_builtin')


def test_builtin_names_resolve_to_package_files():
    names = builtin_names()
    assert names == sorted(['fig5_slippery', 'fig6_large_slippery', 'fig7_obstacles',
                            'sand_crossing', 'side_slope', 'narrow_passage'])
    for n in names:
        assert (BUILTIN_DIR / f'{n}.yaml').is_file()
