"""Replay scenarios' resolution (pure, no ROS): the parameters_from_source nodes run with the
parameters of the recorded run (then the scenario and --set on top), the source is made
absolute, and a missing source, a source without the node or a duration beyond the source's
are refused with one message (mm-scenario exits 2); the bag player's registry entry."""
import pytest

from mm_bringup.errors import ScenarioError
from mm_bringup.graph import NODES, node_specs
from mm_bringup.scenario import load_scenario, parse_set, resolve, validate_scenario
from mm_bringup.source_run import load_source_run
from replay_samples import write_source_run


@pytest.fixture
def base_run():
    """base_circle, 4 s, with a gain that is not the default (to see where it comes from)."""
    return resolve(load_scenario('base_circle'),
                   sets=parse_set(['platform_controller.polar_k1_per_s=2.5']), duration_s=4.0)


@pytest.mark.parametrize('mcap', [True, False], ids=['mm_run record', 'params dir'])
def test_the_replayed_node_runs_with_the_recorded_parameters(tmp_path, base_run, mcap):
    """From the MCAP's mm_run record, or from params/<node>.yaml + run_info.json when the
    recording has none: every recorded parameter of platform_controller, use_sim_time for it,
    an absolute source for the bag player, which gets no autostart or seed."""
    src = write_source_run(tmp_path / 'A', base_run, mcap=mcap)
    r = resolve(load_scenario('replay_platform'), sets=[('source', str(src))], duration_s=3.5)
    pc = r.params['platform_controller']
    recorded = base_run.params['platform_controller']
    assert pc == recorded
    assert pc['polar_k1_per_s'] == 2.5 and pc['path_type'] == 'circle'
    assert pc['use_sim_time'] is True
    bp = r.params['bag_player']
    assert bp['source'] == str(src) == r.settings['source']
    assert bp['topics'] == ['/odom', '/scan'] and bp['use_sim_time'] is False
    assert (bp['reply_topic'], bp['reply_after_topics']) == ('/cmd_vel', ['/odom'])
    assert 'autostart' not in bp and 'seed' not in bp
    assert load_source_run(src).duration_s == 4.0


def test_relative_source_becomes_absolute(tmp_path, base_run, monkeypatch):
    """A source relative to the working directory is written absolute (the nodes may run
    elsewhere, --from repeats it)."""
    write_source_run(tmp_path / 'A', base_run)
    monkeypatch.chdir(tmp_path)
    r = resolve(load_scenario('replay_platform'), sets=[('source', 'A')], duration_s=1.0)
    assert r.settings['source'] == str(tmp_path / 'A')


def test_scenario_and_set_apply_on_top_of_the_recorded_parameters(tmp_path, base_run):
    """--set platform_controller.<p> overrides the recorded value; the rest stays recorded."""
    src = write_source_run(tmp_path / 'A', base_run)
    r = resolve(load_scenario('replay_platform'),
                sets=parse_set([f'source={src}', 'platform_controller.polar_k2_per_s=0.7']),
                duration_s=2.0)
    assert r.params['platform_controller']['polar_k2_per_s'] == 0.7
    assert r.params['platform_controller']['polar_k1_per_s'] == 2.5


def test_refusals(tmp_path, base_run):
    """No source, a missing one, one without run.mcap, a run without platform_controller (the
    smoke scenario's), a duration beyond the source's: each one ScenarioError naming it."""
    sc = load_scenario('replay_platform')
    with pytest.raises(ScenarioError, match='setting source is empty'):
        resolve(sc, sets=[('source', '')], duration_s=1.0)
    with pytest.raises(ScenarioError, match='nope: no such file or directory'):
        resolve(sc, sets=[('source', str(tmp_path / 'nope'))], duration_s=1.0)
    (tmp_path / 'empty').mkdir()
    with pytest.raises(ScenarioError, match='no run.mcap in this directory'):
        resolve(sc, sets=[('source', str(tmp_path / 'empty'))], duration_s=1.0)
    smoke = write_source_run(tmp_path / 'S', resolve(load_scenario('smoke')))
    with pytest.raises(ScenarioError, match="no node 'platform_controller'; its nodes: "
                                            'sim_bridge'):
        resolve(sc, sets=[('source', str(smoke))], duration_s=1.0)
    src = write_source_run(tmp_path / 'A', base_run)
    with pytest.raises(ScenarioError, match=r"duration 4.5 s exceeds the source run's "
                                            r'recorded 4 s .*--duration 4 or less'):
        resolve(sc, sets=[('source', str(src))], duration_s=4.5)
    resolve(sc, sets=[('source', str(src))], duration_s=4.0)     # as long as the source: fine


def test_invalid_parameters_from_source():
    """The key lists nodes of the scenario and needs the setting source."""
    base = {'name': 'r', 'duration_s': 1.0, 'nodes': ['bag_player', 'platform_controller'],
            'settings': {'source': 'x'}}
    with pytest.raises(ScenarioError, match='names .*arm_controller.*not in nodes'):
        validate_scenario({**base, 'parameters_from_source': ['arm_controller']})
    with pytest.raises(ScenarioError, match='needs the setting'):
        validate_scenario({**base, 'settings': {}, 'parameters_from_source':
                           ['platform_controller']})
    with pytest.raises(ScenarioError, match='non-empty list'):
        validate_scenario({**base, 'parameters_from_source': []})


def test_bag_player_is_a_clock_source_started_by_resume():
    """Registry: bag_player from mm_bag, clock source on wall time, started by ~/resume; the
    bridge keeps /sim_bridge/start; a custom node may name its own start service."""
    bp = NODES['bag_player']
    assert (bp.package, bp.executable, bp.clock_source, bp.use_sim_time, bp.start_service) == \
        ('mm_bag', 'bag_player', True, False, '/bag_player/resume')
    assert NODES['sim_bridge'].start_service == '/sim_bridge/start'
    specs = node_specs({'nodes': ['fake'], 'custom_nodes': {'fake': {
        'command': ['true'], 'clock_source': True, 'start_service': '/fake/go'}}})
    assert specs['fake'].start_service == '/fake/go'


def test_cli_exits_2_with_one_line(tmp_path, capsys):
    """mm-scenario run replay_platform with a missing source: exit 2, the reason on stderr,
    nothing started."""
    from mm_bringup.scenario_cli import main
    with pytest.raises(SystemExit) as e:
        main(['run', 'replay_platform', '--set', f'source={tmp_path / "nope"}',
              '--out', str(tmp_path / 'out'), '--duration', '1'])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'no such file or directory' in err[0]
    assert not (tmp_path / 'out').exists()
