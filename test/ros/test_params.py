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
                    str: ParameterType.PARAMETER_STRING}[kind]
            assert d.type == want, name
            if kind is float and m['lo'] is not None:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (m['lo'], m['hi']), name
            if kind is int and m['lo'] is not None:
                r = d.integer_range[0]
                assert (r.from_value, r.to_value) == (m['lo'], m['hi']), name
            value = node.get_parameter(name).value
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
    ('node.terrain_qos', 'sometimes', 'node.terrain_qos'),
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
    data['rover_kinoplan']['ros__parameters']['planner']['time_limit'] = 2.5
    data['rover_kinoplan']['ros__parameters']['node']['default_scenario'] = ''
    custom = tmp_path / 'custom.yaml'
    custom.write_text(yaml.safe_dump(data))
    node = PlannerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(custom)])
    try:
        assert node.config.planner.time_limit == 2.5
    finally:
        node.destroy_node()
    data['rover_kinoplan']['ros__parameters']['rover']['wheel_radius'] = -0.2
    custom.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r'rover\.wheel_radius'):
        PlannerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(custom)])


def test_interface_contract_loaded_and_resolved():
    cfg = KinoplanConfig().with_overrides(node={'terrain_qos': 'volatile',
                                                'service_queue_depth': 77})
    ifc = interfaces.load(cfg)
    assert ifc.node_name == 'rover_kinoplan' and ifc.global_frame == 'map'
    assert ifc.services['get_plan'].name == '~/get_plan'
    assert ifc.services['get_plan'].qos.depth == 77
    from rclpy.qos import DurabilityPolicy
    assert ifc.subscriptions['terrain'].qos.durability == DurabilityPolicy.VOLATILE
    assert ifc.publishers['plan'].qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert ifc.publishers['wheel_trajectory'].qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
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
