"""Scenario loading, merging, --set parsing and templating (pure, no ROS)."""
import pytest
import yaml

from mm_bringup.errors import ScenarioError
from mm_bringup.scenario import (load_scenario, params_file_text, parse_event, parse_set,
                                 resolve, ros_param_value, run_record, scenario_names,
                                 substitute)

SCENARIO = {
    'name': 'demo',
    'duration_s': 10.0,
    'ci_duration_s': 2.0,
    'nodes': ['sim_bridge', 'platform_controller'],
    'default_variant': 'non_time',
    'compare_variants': ['non_time', 'time_based'],
    'settings': {'amplitude_m': 1.0, 'label': 'sine', 'speed_mps': 0.2},
    'variants': {'non_time': {'platform_controller': {'variant': 'non_time'}},
                 'time_based': {'platform_controller': {'variant': 'time_based'}}},
    'parameters': {
        'sim_bridge': {'lockstep_inputs': ['cmd_vel'], 'initial_base_pose': [0, -0.3, 0.0]},
        'platform_controller': {'path_amplitude_m': '${amplitude_m}',
                                'path_type': 'path_${label}_${amplitude_m}'}},
    'evaluate': 'mm_bringup.evaluation.smoke:evaluate_smoke',
    'events': [{'t': 5, 'topic': '/joy', 'type': 'sensor_msgs/msg/Joy',
                'data': {'axes': ['${speed_mps}', 0.0]}, 'rate_hz': 20, 'until': 6}],
}


@pytest.fixture
def cfg(tmp_path):
    """A config directory with node defaults and one scenario file."""
    (tmp_path / 'scenarios').mkdir()
    (tmp_path / 'scenarios' / 'demo.yaml').write_text(yaml.safe_dump(SCENARIO))
    (tmp_path / 'platform_controller.yaml').write_text(yaml.safe_dump(
        {'platform_controller': {'ros__parameters': {
            'variant': 'non_time', 'path_amplitude_m': 0.5, 'path_type': 'x',
            'curve_x_gain': 3.0}}}))
    return tmp_path


def test_load_and_list(cfg):
    """A scenario file loads and is listed by name."""
    assert scenario_names(cfg) == ['demo']
    assert load_scenario('demo', cfg)['duration_s'] == 10.0


def test_unknown_scenario_lists_available(cfg):
    """An unknown name fails with the list of existing scenarios."""
    with pytest.raises(ScenarioError, match='available: demo'):
        load_scenario('nope', cfg)


def test_merge_order(cfg):
    """defaults < scenario parameters < variant < --set; templating after the merge."""
    sc = load_scenario('demo', cfg)
    r = resolve(sc, 'time_based', parse_set(['platform_controller.curve_x_gain=7',
                                             'amplitude_m=2.5']), cfg=cfg)
    pc = r.params['platform_controller']
    assert pc['curve_x_gain'] == 7              # --set beats the default 3.0
    assert pc['variant'] == 'time_based'        # variant beats the default
    assert pc['path_amplitude_m'] == 2.5        # whole-value ref keeps the setting's type
    assert pc['path_type'] == 'path_sine_2.5'   # refs inside strings are formatted in
    assert pc['use_sim_time'] is True
    sb = r.params['sim_bridge']
    assert sb['use_sim_time'] is False and sb['autostart'] is False
    assert sb['initial_base_pose'] == [0.0, -0.3, 0.0]   # mixed ints/floats become floats
    assert r.variant == 'time_based' and r.duration_s == 10.0


def test_default_variant_duration_seed(cfg):
    """Without --variant the default variant runs; --duration and --seed reach the run."""
    r = resolve(load_scenario('demo', cfg), duration_s=1.5, seed=7, cfg=cfg)
    assert r.variant == 'non_time'
    assert r.duration_s == 1.5
    assert r.seed == 7 and r.params['sim_bridge']['seed'] == 7
    assert r.params['sim_bridge']['max_sim_time_s'] == 1.5      # the bridge stops there


def test_set_run_keys_and_events(cfg):
    """--set duration_s=... changes the duration; events are templated and parsed."""
    r = resolve(load_scenario('demo', cfg), sets=parse_set(['duration_s=3', 'speed_mps=0.4']),
                cfg=cfg)
    assert r.duration_s == 3.0
    (ev,) = r.events
    assert ev.t_s == 5.0 and ev.rate_hz == 20.0 and ev.until_s == 6.0
    assert ev.data == {'axes': [0.4, 0.0]}


@pytest.mark.parametrize('item, message', [
    ('nosuchnode.x=1', "no node 'nosuchnode'"),
    ('platform_controller.curve_x_gian=1', "no parameter 'curve_x_gian'.*curve_x_gain"),
    ('amplitude=1', "not a setting.*amplitude_m"),
])
def test_set_errors_list_valid_names(cfg, item, message):
    """Bad --set keys fail with the valid names."""
    with pytest.raises(ScenarioError, match=message):
        resolve(load_scenario('demo', cfg), sets=parse_set([item]), cfg=cfg)


def test_scenario_parameter_typo_is_refused(cfg):
    """A scenario parameter the node's dataclass does not declare is an error, not ignored."""
    sc = load_scenario('demo', cfg)
    sc['parameters']['sim_bridge']['lockstep_input'] = ['cmd_vel']
    with pytest.raises(ScenarioError, match="sim_bridge declares no parameter lockstep_input"):
        resolve(sc, cfg=cfg)


def test_ints_become_floats_where_the_node_expects_floats(cfg):
    """--set sim_bridge.lockstep_timeout_s=20 gives 20.0 (ROS refuses INTEGER for DOUBLE);
    integer parameters stay integers."""
    r = resolve(load_scenario('demo', cfg), sets=parse_set([
        'sim_bridge.lockstep_timeout_s=20', 'sim_bridge.arm_command_period_steps=2',
        'sim_bridge.initial_arm_q=[0, 1, 0, 0, 1, 0]']), cfg=cfg)
    sb = r.params['sim_bridge']
    assert sb['lockstep_timeout_s'] == 20.0 and isinstance(sb['lockstep_timeout_s'], float)
    assert sb['arm_command_period_steps'] == 2 and isinstance(sb['arm_command_period_steps'], int)
    assert all(isinstance(x, float) for x in sb['initial_arm_q'])


def test_unknown_variant(cfg):
    """An unknown variant fails with the list of variants."""
    with pytest.raises(ScenarioError, match='non_time, time_based'):
        resolve(load_scenario('demo', cfg), 'fast', cfg=cfg)


@pytest.mark.parametrize('items, expected', [
    (['a.b=1'], [('a.b', 1)]),
    (['x=[1, 2.5]'], [('x', [1, 2.5])]),
    (['flag=true', 's=hello world'], [('flag', True), ('s', 'hello world')]),
    (['k='], [('k', '')]),
    (['a=b=c'], [('a', 'b=c')]),
])
def test_parse_set(items, expected):
    """--set values are parsed as YAML."""
    assert parse_set(items) == expected


@pytest.mark.parametrize('bad', ['novalue', '=3'])
def test_parse_set_rejects(bad):
    """An item without key=value is rejected."""
    with pytest.raises(ScenarioError):
        parse_set([bad])


def test_substitute_unknown_reference():
    """A ${ref} naming no setting fails with the settings' names."""
    with pytest.raises(ScenarioError, match='settings: a, b'):
        substitute({'p': '${c}'}, {'a': 1, 'b': 2})
    assert substitute(['${a}', {'q': 'x${b}'}], {'a': [1, 2], 'b': 2}) == [[1, 2], {'q': 'x2'}]


@pytest.mark.parametrize('bad, message', [
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'colour': 1}, 'unknown keys'),
    ({'nodes': ['sim_bridge']}, "missing required key 'duration_s'"),
    ({'duration_s': -1, 'nodes': ['sim_bridge']}, 'positive'),
    ({'duration_s': 1, 'nodes': ['warp_drive']}, 'known nodes'),
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'evaluate': 'nofunction'}, 'module:function'),
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'default_variant': 'a'}, 'not among'),
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'parameters': {'coordinator': {}}},
     'not in nodes'),
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'variants': {'a': {}, 'b': {}},
      'compare_variants': ['a'], 'baseline_variant': 'b'}, "baseline_variant 'b' is not among"),
    ({'duration_s': 1, 'nodes': ['sim_bridge'], 'target_period_steps': 0}, 'positive integer'),
])
def test_invalid_scenarios(tmp_path, bad, message):
    """Structural errors in a scenario file are reported with what is valid."""
    (tmp_path / 'scenarios').mkdir()
    (tmp_path / 'scenarios' / 'bad.yaml').write_text(yaml.safe_dump(bad))
    with pytest.raises(ScenarioError, match=message):
        load_scenario('bad', tmp_path)


@pytest.mark.parametrize('event, message', [
    ({'t': 1, 'topic': '/a', 'type': 'Bool'}, 'std_msgs/msg/Bool'),
    ({'t': -1, 'topic': '/a', 'type': 'std_msgs/msg/Bool'}, 't must be'),
    ({'t': 1, 'topic': 'a', 'type': 'std_msgs/msg/Bool'}, 'absolute'),
    ({'topic': '/a', 'type': 'std_msgs/msg/Bool'}, "missing 't'"),
])
def test_bad_events(event, message):
    """Malformed runner events are rejected."""
    with pytest.raises(ScenarioError, match=message):
        parse_event(event)


def test_ros_param_values():
    """Values a parameter file cannot carry become YAML strings or clear errors."""
    assert ros_param_value([{'t': 1, 'action': 'block'}], 'e') == '[{action: block, t: 1}]'
    assert ros_param_value([1, 2.0], 'x') == [1.0, 2.0]
    with pytest.raises(ScenarioError, match='homogeneous'):
        ros_param_value([1, 'a'], 'x')
    with pytest.raises(ScenarioError, match='empty list'):
        ros_param_value([], 'x')


def test_params_file_and_record(cfg):
    """The params file is a ROS 2 parameter file; the run record round-trips through JSON."""
    import json
    r = resolve(load_scenario('demo', cfg), cfg=cfg)
    doc = yaml.safe_load(params_file_text('sim_bridge', r.params['sim_bridge']))
    assert doc['sim_bridge']['ros__parameters']['autostart'] is False
    rec = run_record(r)
    assert all(isinstance(v, str) for v in rec.values())
    assert json.loads(rec['params']) == r.params
    assert json.loads(rec['resolved'])['definition']['name'] == 'demo'


def test_repo_scenarios_are_valid(tmp_path):
    """Every scenario in the repository's config/ loads and resolves (a replay scenario with
    a source run written for it)."""
    from mm_bringup.scenario import config_dir
    from replay_samples import replay_sets
    for name in scenario_names(config_dir()):
        sc = load_scenario(name)
        for variant in list(sc.get('variants') or {}) or [None]:
            # strict: every parameter is one the node declares
            resolve(sc, variant, replay_sets(sc, tmp_path))


def test_differences_between_variants_of_one_invocation():
    """Two variants resolved with the same --set differ only in what their variants set; another
    setting, duration or node parameter is named."""
    from mm_bringup.scenario import differences
    sc = load_scenario('arm_wrist')
    dls, hybrid = resolve(sc, 'dls'), resolve(sc, 'hybrid')
    assert differences(dls, hybrid) == []
    assert differences(dls, resolve(sc, 'hybrid', parse_set(['speed_mps=0.1']))) == [
        'settings.speed_mps: 0.2 vs 0.1', 'coordinator.speed_mps: 0.2 vs 0.1']
    assert differences(dls, resolve(sc, 'hybrid', duration_s=2.0))[0] == 'duration_s: 5.5 vs 2.0'
    other = resolve(sc, 'hybrid', parse_set(['arm_controller.delta=0.05']))
    assert differences(dls, other) == ['arm_controller.delta: 0.04 vs 0.05']
