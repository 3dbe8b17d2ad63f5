"""Node parameters generated from the schema: descriptors, start-up validation, runtime changes,
params files (``--ros-args --params-file``), and the interface contract file."""

import math
import pathlib

import pytest
import rclpy
import yaml
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from rover_kinoplan.config import KinoplanConfig, iter_fields
from rover_kinoplan.errors import ConfigError
from rover_kinoplan.ros import interfaces
from rover_kinoplan.ros.node import PlannerNode

pytestmark = pytest.mark.timeout(60)
ROOT = pathlib.Path(__file__).resolve().parents[2]
NO_DEFAULT = {'node.default_scenario': ''}      # no background scenario load in these tests


@pytest.fixture
def ctx(domain_id):
    c = rclpy.Context()
    rclpy.init(context=c, domain_id=domain_id)
    yield c
    rclpy.try_shutdown(context=c)


def make(ctx, overrides=None, cli_args=None):
    ov = dict(NO_DEFAULT, **(overrides or {}))
    return PlannerNode(context=ctx, cli_args=cli_args,
                       parameter_overrides=[Parameter(k, value=v) for k, v in ov.items()])


def test_every_schema_field_declared_with_descriptor(ctx):
    node = make(ctx)
    try:
        fields = list(iter_fields())
        assert len(fields) > 40
        for section, f in fields:
            name = f'{section}.{f.name}'
            assert node.has_parameter(name), name
            d = node.describe_parameter(name)
            m = f.metadata
            assert m['description'] in d.description and f'[{m["unit"]}]' in d.description
            assert d.read_only == m['read_only'], name
            kind = type(f.default)
            want = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                    float: ParameterType.PARAMETER_DOUBLE,
                    str: ParameterType.PARAMETER_STRING,
                    tuple: ParameterType.PARAMETER_STRING_ARRAY}[kind]
            assert d.type == want, name
            if kind is float and m['lo'] is not None:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (m['lo'], m['hi']), name
            if kind is int and m['lo'] is not None:
                r = d.integer_range[0]
                assert (r.from_value, r.to_value) == (m['lo'], m['hi']), name
            value = node.get_parameter(name).value
            if kind is tuple:
                value = tuple(value)
            if name not in NO_DEFAULT:
                assert value == f.default, name
        assert node.config == KinoplanConfig().with_overrides(node={'default_scenario': ''})
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name,value,text', [
    ('rover.u_max', -1.0, 'rover.u_max'),
    ('rover.u_max', 0.0, 'rover.u_max'),                 # open lower end of (0, 1e4]
    ('rover.n_axles', 'three', 'rover.n_axles'),
    ('planner.time_limit', math.inf, 'planner.time_limit'),
    ('node.terrain_durability', 'sometimes', 'node.terrain_durability'),
    ('physics.control_dt', 0.0015, 'physics.control_dt'),   # not a multiple of physics.dt
    ('rover.not_a_key', 1.0, 'rover.not_a_key'),
])
def test_bad_startup_value_stops_node_naming_parameter(ctx, name, value, text):
    with pytest.raises(ConfigError, match=text.replace('.', r'\.')) as info:
        make(ctx, {name: value})
    assert '\n' not in info.value.message


def test_int_given_for_float_parameter_is_accepted(ctx):
    node = make(ctx, {'rover.u_max': 25})
    try:
        assert node.config.rover.u_max == 25.0
        assert node.get_parameter('rover.u_max').type_ == Parameter.Type.DOUBLE
    finally:
        node.destroy_node()


def test_runtime_changes_validated_by_the_schema(ctx):
    node = make(ctx)
    try:
        ok = node.set_parameters([Parameter('planner.time_limit', value=4.5)])[0]
        assert ok.successful and node.config.planner.time_limit == 4.5
        bad = node.set_parameters([Parameter('rover.u_max', value=0.0)])[0]
        assert not bad.successful and 'rover.u_max' in bad.reason
        assert node.config.rover.u_max == 30.0
        cross = node.set_parameters([Parameter('physics.control_dt', value=0.0015)])[0]
        assert not cross.successful and 'physics.control_dt' in cross.reason
        ro = node.set_parameters([Parameter('node.global_frame', value='odom')])[0]
        assert not ro.successful and node.config.node.global_frame == 'map'
        rng = node.set_parameters([Parameter('rover.u_max', value=1e6)])[0]
        assert not rng.successful and node.config.rover.u_max == 30.0
        node.set_parameters([Parameter('node.progress_rate', value=5.0)])
        assert node.config.node.progress_rate == 5.0
    finally:
        node.destroy_node()


def test_default_scenario_parameter_switches_and_reports_251(ctx):
    from rover_kinoplan.errors import KinoplanError
    node = make(ctx)
    try:
        with pytest.raises(KinoplanError, match='default_scenario is empty') as info:
            node.terrain.current()
        assert info.value.code == 251
        node.set_parameters([Parameter('node.default_scenario', value='no_such_scenario')])
        with pytest.raises(KinoplanError, match='no_such_scenario') as info:
            node.terrain.current()
        assert info.value.code == 251
        node.set_parameters([Parameter('node.default_scenario', value='fig5_slippery')])
        snap = node.terrain.current()
        assert snap.source == 'scenario:fig5_slippery' and snap.terrain.grid.shape == (201, 201)
        # the scenario brings its own sections; the node's planner budget still applies
        node.set_parameters([Parameter('planner.time_limit', value=7.0)])
        cfg = snap.planning_config(node.config)
        assert cfg.planner.time_limit == 7.0 and cfg.rover == snap.scenario_config.rover
        assert cfg.node == node.config.node
    finally:
        node.destroy_node()


def test_params_files_work_with_ros_args(ctx, tmp_path):
    shipped = ROOT / 'params' / 'rover_kinoplan.yaml'
    node = make(ctx, cli_args=['--ros-args', '--params-file', str(shipped)])
    try:
        # the shipped file holds the defaults (and its default_scenario is overridden here)
        assert node.config.rover == KinoplanConfig().rover
    finally:
        node.destroy_node()
    data = yaml.safe_load(shipped.read_text())
    data['/**']['ros__parameters']['planner']['time_limit'] = 2.5
    data['/**']['ros__parameters']['node']['default_scenario'] = ''
    custom = tmp_path / 'custom.yaml'
    custom.write_text(yaml.safe_dump(data))
    node = PlannerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(custom)])
    try:
        assert node.config.planner.time_limit == 2.5
    finally:
        node.destroy_node()
    data['/**']['ros__parameters']['rover']['wheel_radius'] = -0.2
    custom.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r'rover\.wheel_radius'):
        PlannerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(custom)])


def test_interface_contract_loaded_and_resolved():
    cfg = KinoplanConfig().with_overrides(node={'terrain_durability': 'volatile',
                                                'service_queue_depth': 77})
    ifc = interfaces.load(cfg)
    assert ifc.node_name == 'rover_kinoplan' and ifc.global_frame == 'map'
    assert ifc.services['get_plan'].name == '~/get_plan'
    assert ifc.services['get_plan'].qos.depth == 77
    from rclpy.qos import DurabilityPolicy
    assert ifc.subscriptions['terrain'].qos.durability == DurabilityPolicy.VOLATILE
    assert ifc.publishers['plan'].qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert ifc.publishers['wheel_trajectory'].qos.durability == DurabilityPolicy.VOLATILE
    from nav_msgs.srv import GetPlan
    assert ifc.services['get_plan'].msg_type is GetPlan


@pytest.mark.parametrize('edit,text', [
    (lambda d: d.pop('publishers'), "section 'publishers' missing"),
    (lambda d: d['publishers'].pop('plan'), "entry 'plan' missing"),
    (lambda d: d['publishers']['plan'].update(type='nav_msgs/msg/Nope'), 'unknown type'),
    (lambda d: d['publishers']['plan'].update(name='~/bad name'), 'invalid ROS name'),
    (lambda d: d['publishers']['plan']['qos'].update(durability='forever'), 'durability'),
    (lambda d: d['publishers']['plan']['qos'].update(depth=0), 'depth'),
    (lambda d: d['services']['cancel'].update(type='std_msgs/msg/String'), 'expected a srv'),
    (lambda d: d.update(version=2), 'version: 1'),
])
def test_broken_interface_contract_rejected(tmp_path, edit, text):
    data = yaml.safe_load((ROOT / 'msg_config' / 'interfaces.yaml').read_text())
    edit(data)
    p = tmp_path / 'interfaces.yaml'
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=text):
        interfaces.load(KinoplanConfig(), p)


def test_planner_cache_keys_on_the_model_not_on_the_budget(ctx):
    from rover_kinoplan.ros.terrain_source import TerrainSnapshot
    built = []

    def factory(terrain, config):
        built.append(config)
        return object()

    node = PlannerNode(context=ctx, planner_factory=factory,
                       parameter_overrides=[Parameter(k, value=v) for k, v in NO_DEFAULT.items()])
    try:
        snap = TerrainSnapshot(object(), 'cloud', '1.000000000', 0.0)

        def planner():
            return node._planner(snap, snap.planning_config(node.config))

        first = planner()
        assert planner() is first and len(built) == 1
        # a new budget comes with the next plan call: the cached planner serves it
        assert all(r.successful for r in node.set_parameters(
            [Parameter('planner.time_limit', value=3.0),
             Parameter('planner.max_iterations', value=50)]))
        assert planner() is first and len(built) == 1
        # a rover parameter changes the model: a new planner
        assert node.set_parameters([Parameter('rover.u_max', value=20.0)])[0].successful
        second = planner()
        assert second is not first and len(built) == 2 and built[-1].rover.u_max == 20.0
        # and so does a new terrain
        other = TerrainSnapshot(object(), 'cloud', '2.000000000', 0.0)
        assert node._planner(other, node.config) is not second and len(built) == 3
    finally:
        node.destroy_node()


# -- issue 15 items 7 and 8 ------------------------------------------------------------------

def test_shipped_file_applies_after_node_remapping(ctx, tmp_path):
    """The shipped file's node key is ``/**``: it still applies when the node is renamed."""
    shipped = ROOT / 'params' / 'rover_kinoplan.yaml'
    args = ['--ros-args', '-r', '__node:=other_name', '--params-file']
    node = make(ctx, cli_args=args + [str(shipped)])
    try:
        assert node.get_name() == 'other_name'
        # every schema parameter came from the file (its values are the defaults)
        assert all(n in node._parameter_overrides for n in ('rover.u_max', 'planner.delta_t',
                                                             'node.global_frame'))
        assert node.config.rover == KinoplanConfig().rover
    finally:
        node.destroy_node()
    # the shipped text with one value changed, so the file's effect is visible
    text = shipped.read_text()
    assert '      time_limit: 10.0  #' in text
    custom = tmp_path / 'custom.yaml'
    custom.write_text(text.replace('      time_limit: 10.0  #', '      time_limit: 2.5  #'))
    node = make(ctx, cli_args=args + [str(custom)])
    try:
        assert node.config.planner.time_limit == 2.5
        assert node.get_parameter('planner.time_limit').value == 2.5
    finally:
        node.destroy_node()


def _dump(node) -> dict:
    """What ``ros2 param dump`` writes for ``node``: every parameter, dotted names nested."""
    params: dict = {}
    for name in node._parameters:
        *path, leaf = name.split('.')
        d = params
        for part in path:
            d = d.setdefault(part, {})
        d[leaf] = node.get_parameter(name).value
    return params


@pytest.mark.parametrize('key', ['/rover_kinoplan', '/**'])
def test_param_dump_file_loads_back(ctx, tmp_path, key):
    node = make(ctx, {'planner.time_limit': 4.0})
    try:
        params = _dump(node)
    finally:
        node.destroy_node()
    assert 'use_sim_time' in params and 'start_type_description_service' in params
    assert params['planner']['time_limit'] == 4.0
    dump = tmp_path / 'dump.yaml'
    dump.write_text(yaml.safe_dump({key: {'ros__parameters': params}}))
    node = PlannerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(dump)])
    try:
        assert node.config.planner.time_limit == 4.0
        assert node.config.node.default_scenario == ''
        assert node.get_parameter('use_sim_time').value is False
    finally:
        node.destroy_node()


def test_int_for_a_float_parameter_is_accepted_at_startup_and_at_runtime(ctx):
    node = make(ctx, {'rover.u_max': 25})
    try:
        assert node.config.rover.u_max == 25.0
        # what `ros2 param set /rover_kinoplan rover.u_max 20` sends: an INTEGER
        res = node.set_parameters([Parameter('rover.u_max', Parameter.Type.INTEGER, 20)])[0]
        assert res.successful, res.reason
        p = node.get_parameter('rover.u_max')
        assert p.type_ == Parameter.Type.DOUBLE and p.value == 20.0
        assert node.config.rover.u_max == 20.0 and isinstance(node.config.rover.u_max, float)
        res = node.set_parameters_atomically([Parameter('planner.time_limit', value=7)])
        assert res.successful and node.config.planner.time_limit == 7.0
        # the range still applies to the converted value, and an int parameter stays strict
        res = node.set_parameters([Parameter('rover.u_max', value=100000)])[0]
        assert not res.successful and node.config.rover.u_max == 20.0
        res = node.set_parameters([Parameter('planner.max_iterations', value=5.0)])[0]
        assert not res.successful
    finally:
        node.destroy_node()


def test_cross_field_constraint_rejected_at_startup_and_at_runtime(ctx):
    with pytest.raises(ConfigError, match=r'planner\.nominal_speed.*rover\.v_max'):
        make(ctx, {'planner.nominal_speed': 2.0})
    node = make(ctx)
    try:
        res = node.set_parameters([Parameter('planner.nominal_speed', value=2.0)])[0]
        assert not res.successful
        assert 'planner.nominal_speed' in res.reason and 'rover.v_max' in res.reason
        assert '\n' not in res.reason
        res = node.set_parameters([Parameter('rover.v_max', value=0.3)])[0]
        assert not res.successful and 'planner.nominal_speed' in res.reason
        assert node.config.planner.nominal_speed == 0.4 and node.config.rover.v_max == 0.5
        # both together, atomically, is a valid combination
        res = node.set_parameters_atomically([Parameter('rover.v_max', value=0.3),
                                              Parameter('planner.nominal_speed', value=0.25)])
        assert res.successful, res.reason
        assert node.config.rover.v_max == 0.3
    finally:
        node.destroy_node()


def test_delta_T_is_renamed_and_the_old_name_still_works(ctx):
    node = make(ctx, {'planner.delta_T': 2.0})
    try:
        assert node.config.planner.delta_t == 2.0
        assert node.get_parameter('planner.delta_t').value == 2.0
        assert not node.has_parameter('planner.delta_T')
        res = node.set_parameters([Parameter('planner.delta_T', value=2.5)])[0]
        assert res.successful, res.reason
        assert node.get_parameter('planner.delta_t').value == 2.5
        assert node.config.planner.delta_t == 2.5
    finally:
        node.destroy_node()


@pytest.fixture
def slow_scenario(tmp_path):
    """A scenario with its own rover and planner settings (v_max 0.3, nominal_speed 0.25)."""
    import numpy as np
    np.save(tmp_path / 'elev.npy', np.zeros((50, 60)))
    spec = {'version': 1, 'name': 'slow_flat',
            'terrain': {'elevation': 'elev.npy', 'resolution': 0.1},
            'rover': {'v_max': 0.3}, 'planner': {'nominal_speed': 0.25, 'h_xy': 0.4},
            'start': {'x': 1.5, 'y': 2.5, 'theta': 0.0},
            'goal': {'x': 4.0, 'y': 2.5, 'theta': 0.0}}
    p = tmp_path / 'slow_flat.yaml'
    p.write_text(yaml.safe_dump(spec))
    return p


class _Recorder:
    """Planner factory that records the configuration each planner was built with."""

    def __init__(self):
        self.configs = []

    def __call__(self, terrain, config):
        from rover_kinoplan.types import PlannerStatus, PlanResult
        self.configs.append(config)

        class Stub:
            def plan(self, start, goal, **kw):
                return PlanResult(PlannerStatus.TIMEOUT, 'stub', goal=goal)
        return Stub()


def _plan_once(node):
    from nav_msgs.srv import GetPlan
    from test.ros.harness import pose, request
    node._on_get_plan(request(pose(1.5, 2.5), pose(4.0, 2.5)), GetPlan.Response())


def test_changes_take_effect_on_the_built_in_scenario(ctx, slow_scenario):
    """Parameters the user sets override the scenario's own settings; the others stay the
    scenario's; a change that breaks a constraint with the scenario's settings is rejected."""
    rec = _Recorder()
    node = PlannerNode(context=ctx, planner_factory=rec, parameter_overrides=[
        Parameter('node.default_scenario', value=str(slow_scenario)),
        Parameter('planner.cell_xy', value=0.3)])              # a start-up choice
    try:
        assert node.terrain.default_snapshot(timeout=30.0) is not None
        _plan_once(node)
        cfg = rec.configs[-1]
        assert cfg.rover.v_max == 0.3 and cfg.planner.nominal_speed == 0.25   # the scenario's
        assert cfg.planner.h_xy == 0.4 and cfg.planner.cell_xy == 0.3         # and the user's
        res = node.set_parameters([Parameter('rover.u_max', value=20.0)])[0]
        assert res.successful, res.reason
        _plan_once(node)
        assert rec.configs[-1].rover.u_max == 20.0 and rec.configs[-1].rover.v_max == 0.3
        # valid for the node's own settings (v_max 0.5), not with the scenario's v_max 0.3
        res = node.set_parameters([Parameter('planner.nominal_speed', value=0.4)])[0]
        assert not res.successful
        assert 'planner.nominal_speed' in res.reason and 'slow_flat' in res.reason
        assert node.config.planner.nominal_speed == 0.4   # unchanged default of the node
        res = node.set_parameters([Parameter('planner.nominal_speed', value=0.28)])[0]
        assert res.successful, res.reason
        _plan_once(node)
        assert rec.configs[-1].planner.nominal_speed == 0.28
    finally:
        node.destroy_node()


def test_shipped_defaults_do_not_override_the_scenario(ctx, slow_scenario):
    rec = _Recorder()
    shipped = ROOT / 'params' / 'rover_kinoplan.yaml'
    node = PlannerNode(context=ctx, planner_factory=rec,
                       cli_args=['--ros-args', '--params-file', str(shipped)],
                       parameter_overrides=[Parameter('node.default_scenario',
                                                      value=str(slow_scenario))])
    try:
        assert node.terrain.default_snapshot(timeout=30.0) is not None
        _plan_once(node)
        assert rec.configs[-1].rover.v_max == 0.3
        assert rec.configs[-1].planner.nominal_speed == 0.25
    finally:
        node.destroy_node()
