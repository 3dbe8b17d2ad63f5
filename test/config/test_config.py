"""The config schema: defaults, validation errors naming the key, params file in sync."""

import math
import pathlib

import pytest
import yaml

from rover_kinoplan.config import SECTIONS, KinoplanConfig, iter_fields, params_yaml
from rover_kinoplan.errors import ConfigError, ErrorCode

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_every_field_has_unit_description_and_valid_default():
    n = 0
    for section, f in iter_fields():
        m = f.metadata
        assert m['unit'], f'{section}.{f.name} has no unit'
        assert len(m['description']) > 5, f'{section}.{f.name} has no description'
        # the default must pass its own validation
        KinoplanConfig.from_dict({section: {f.name: f.default}})
        n += 1
    assert n > 40


def test_params_file_matches_schema_exactly():
    text = (ROOT / 'params' / 'rover_kinoplan.yaml').read_text()
    assert text == params_yaml(), 'params/rover_kinoplan.yaml is stale: run `make params`'
    doc = yaml.safe_load(text)['/**']['ros__parameters']
    assert set(doc) == set(SECTIONS)
    for section, f in iter_fields():
        v = doc[section][f.name]
        assert (tuple(v) if isinstance(v, list) else v) == f.default   # string arrays: lists
    # and the file loads back into an identical config
    assert KinoplanConfig.from_dict(doc) == KinoplanConfig()


def test_every_key_line_has_a_comment_with_unit():
    for line in (ROOT / 'params' / 'rover_kinoplan.yaml').read_text().splitlines():
        if line.startswith('      '):
            assert '  # ' in line and '[' in line, line


@pytest.mark.parametrize('data, needle', [
    ({'rover': {'wheel_radius': -0.1}}, 'rover.wheel_radius'),
    ({'rover': {'n_axles': 5}}, 'rover.n_axles'),
    ({'rover': {'n_axles': 2.5}}, 'rover.n_axles'),
    ({'rover': {'u_max': 'big'}}, 'rover.u_max'),
    ({'rover': {'u_max': math.nan}}, 'rover.u_max'),
    ({'rover': {'wheel_radiuss': 0.2}}, "'wheel_radiuss'"),
    ({'rovers': {}}, "'rovers'"),
    ({'physics': {'dt': 0.001, 'control_dt': 0.0105}}, 'physics.control_dt'),
    ({'node': {'terrain_durability': 'reliable'}}, 'node.terrain_durability'),
    ({'node': {'global_frame': 3}}, 'node.global_frame'),
    ({'rover': {'track': 0.1, 'wheel_width': 0.12}}, 'rover.track'),
])
def test_bad_values_name_the_key(data, needle):
    with pytest.raises(ConfigError) as exc:
        KinoplanConfig.from_dict(data)
    assert needle in str(exc.value)
    assert exc.value.code is ErrorCode.INVALID_REQUEST


def test_overrides_keep_other_values_and_coerce_types():
    base = KinoplanConfig()
    cfg = base.with_overrides(rover={'u_max': 20}, planner={'subgoal_retries': 7.0})
    assert cfg.rover.u_max == 20.0 and isinstance(cfg.rover.u_max, float)
    assert cfg.planner.subgoal_retries == 7 and isinstance(cfg.planner.subgoal_retries, int)
    assert cfg.rover.wheel_radius == base.rover.wheel_radius


def test_derived_kinematics_of_default_rover():
    r = KinoplanConfig().rover
    assert r.length == pytest.approx(1.2)
    # tan(phi') = L_r tan(phi_max) / (2L - L_r) = 0.6 tan(0.35) / 1.8
    assert math.tan(r.phi_prime_max) == pytest.approx(0.6 * math.tan(0.35) / 1.8, rel=1e-12)
    assert r.rho_min == pytest.approx(0.6 / (2 * math.sin(r.phi_prime_max)), rel=1e-12)
    assert r.rho_min == pytest.approx(2.4837, abs=1e-3)
    assert r.yaw_rate_max == pytest.approx(0.5 / r.rho_min, rel=1e-12)
    assert r.total_mass == pytest.approx(96.0)


def test_a_retired_key_of_an_older_file_is_ignored_with_a_warning():
    """``planner.seed`` was removed (planning is deterministic); files that set it still load."""
    with pytest.warns(FutureWarning, match='planner.seed is ignored'):
        cfg = KinoplanConfig.from_dict({'planner': {'seed': 3, 'subgoal_retries': 2}})
    assert cfg.planner.subgoal_retries == 2
    assert not hasattr(cfg.planner, 'seed')
    with pytest.raises(ConfigError, match="unknown key 'sead'"):
        KinoplanConfig.from_dict({'planner': {'sead': 3}})


@pytest.mark.parametrize('section, key, value', [
    ('physics', 'particle_capacity', 256), ('physics', 'particle_wake_force', 1.0),
    ('physics', 'particle_rest_disp', 1e-3), ('physics', 'particle_rest_speed', 0.02),
    ('physics', 'stick_speed', 0.01), ('node', 'particle_mass', 2.0)])
def test_retired_soil_and_friction_keys_still_load(section, key, value):
    """The particle soil and the re-stick speed are gone (issue 12): files that set their keys
    still load, with a FutureWarning that names the key, and the rest of the file applies."""
    other = {'physics': ('settle_time', 1.0), 'node': ('progress_rate', 4.0)}[section]
    with pytest.warns(FutureWarning, match=f'{section}.{key} is ignored'):
        cfg = KinoplanConfig.from_dict({section: {key: value, other[0]: other[1]}})
    assert not hasattr(getattr(cfg, section), key)
    assert getattr(getattr(cfg, section), other[0]) == other[1]


def test_nominal_speed_above_v_max_is_rejected_naming_both_keys():
    """Issue 15 item 7: nominal_speed 2.0 with v_max 0.5 made every plan fail with 208."""
    with pytest.raises(ConfigError) as exc:
        KinoplanConfig.from_dict({'planner': {'nominal_speed': 2.0}})
    msg = exc.value.message
    assert 'planner.nominal_speed' in msg and 'rover.v_max' in msg and '\n' not in msg
    assert exc.value.code is ErrorCode.INVALID_REQUEST
    # the same check on a change of the other side, and on overrides of a base config
    with pytest.raises(ConfigError, match='planner.nominal_speed'):
        KinoplanConfig().with_overrides(rover={'v_max': 0.3})
    cfg = KinoplanConfig.from_dict({'planner': {'nominal_speed': 0.5}})   # equal is fine
    assert cfg.planner.nominal_speed == cfg.rover.v_max


def test_delta_T_is_renamed_delta_t_and_the_old_name_still_loads():
    """Issue 15 item 8: the only parameter name with a capital is now ``planner.delta_t``."""
    assert KinoplanConfig().planner.delta_t == 3.0
    with pytest.warns(FutureWarning, match='planner.delta_T is renamed to planner.delta_t'):
        cfg = KinoplanConfig.from_dict({'planner': {'delta_T': 2.0}})
    assert cfg.planner.delta_t == 2.0 and not hasattr(cfg.planner, 'delta_T')
    with pytest.raises(ConfigError, match='renamed to planner.delta_t'):
        KinoplanConfig.from_dict({'planner': {'delta_T': 2.0, 'delta_t': 2.0}})
    names = [f'{s}.{f.name}' for s, f in iter_fields()]
    assert 'planner.delta_t' in names and all(n == n.lower() for n in names)


def test_a_scenario_file_with_the_old_delta_T_still_loads(tmp_path):
    import numpy as np
    from rover_kinoplan.scenario import load_scenario
    np.save(tmp_path / 'elev.npy', np.zeros((40, 40)))
    spec = {'version': 1, 'terrain': {'elevation': 'elev.npy', 'resolution': 0.1},
            'planner': {'delta_T': 2.5},
            'start': {'x': 1.5, 'y': 2.0, 'theta': 0.0}, 'goal': {'x': 2.5, 'y': 2.0, 'theta': 0.0}}
    (tmp_path / 's.yaml').write_text(yaml.safe_dump(spec))
    with pytest.warns(FutureWarning, match='delta_T'):
        sc = load_scenario(tmp_path / 's.yaml')
    assert sc.config.planner.delta_t == 2.5


def test_params_file_uses_the_wildcard_node_key():
    """Issue 15 item 8: ``rover_kinoplan:`` stopped applying after ``-r __node:=other``."""
    doc = yaml.safe_load((ROOT / 'params' / 'rover_kinoplan.yaml').read_text())
    assert list(doc) == ['/**']


def test_default_joint_names_follow_the_axle_count():
    # changing rover.n_axles alone keeps a valid configuration (the CLI never needs the
    # joint names); explicit names must still match the wheel count
    cfg = KinoplanConfig.from_dict({'rover': {'n_axles': 4}})
    assert cfg.node.joint_names(4) == ['wheel_1l_joint', 'wheel_1r_joint', 'wheel_2l_joint',
                                       'wheel_2r_joint', 'wheel_3l_joint', 'wheel_3r_joint',
                                       'wheel_4l_joint', 'wheel_4r_joint']
    assert KinoplanConfig().node.joint_names(3) == list(KinoplanConfig().node.wheel_joint_names)
    with pytest.raises(ConfigError, match='wheel_joint_names: 6 names for rover.n_axles 2'):
        KinoplanConfig.from_dict({'rover': {'n_axles': 2},
                                  'node': {'wheel_joint_names': ['a', 'b', 'c', 'd', 'e', 'f']}})
