"""mm-scenario end to end: recording, metrics, events, compose, variants, repeat-from-file, and
teardown without orphans or shared-memory leftovers when a node crashes, is killed, or the
runner is interrupted. Most tests use the fake bridge (fast, no MuJoCo); the smoke tests use
the real bridge."""
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from mm_bringup.mcap_recorder import read_metadata_record, rosbags_deserialize
from mm_bringup.processes import domain_port_range, mapped_shm, pid_alive, shm_family, shm_files

from bringup_helpers import executable, fake_scenario, run_scenario, scenario_env, wait_for
from message_values import message_values

pytestmark = pytest.mark.integration


@pytest.fixture
def shm_guard():
    """Fails the test when it leaves FastDDS shared memory of this run's domain, or new
    segments nobody maps any more."""
    before = shm_files()
    t0 = time.time()
    yield
    ports = domain_port_range(int(os.environ['ROS_DOMAIN_ID']))

    def leftovers():
        in_use = {shm_family(n) for n in mapped_shm()}
        left = []
        for n in shm_files() - before:
            fam = shm_family(n)
            if fam in in_use:
                continue
            port = fam.removeprefix('fastrtps_port')
            ours = port.isdigit() and int(port) in ports
            try:
                new = os.stat(f'/dev/shm/{n}').st_mtime >= t0 - 0.5
            except FileNotFoundError:
                continue
            if ours or (new and not port.isdigit()):
                left.append(n)
        return set(left)
    left = leftovers()
    if left:            # another user's process may be between unmapping and unlinking
        time.sleep(1.0)
        left &= leftovers()
    assert not left, f'shared-memory files left behind: {left}'


def _pids(out: Path) -> dict:
    return json.loads((out / 'processes.json').read_text())


def _assert_all_gone(out: Path):
    alive = {n: p for n, p in _pids(out).items() if pid_alive(p)}
    assert not alive, f'processes left running: {alive}'


def _both_readers(out: Path) -> tuple[dict, dict]:
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader
    a, b = {}, {}
    for m in read_ros2_messages(str(out / 'run.mcap')):
        a.setdefault(m.channel.topic, []).append((m.log_time_ns, message_values(m.ros_msg)))
    with AnyReader([out]) as r:
        for conn, t, raw in r.messages():
            b.setdefault(conn.topic, []).append(
                (t, message_values(rosbags_deserialize(r.typestore, raw, conn.msgtype))))
    return a, b


def test_fake_run_records_evaluates_and_cleans_up(tmp_path, fake_config, shm_guard):
    """A run leaves run.mcap (read identically by mcap_ros2 and rosbags), metadata.yaml,
    metrics.json with the generic fields, plots; events reach the node; nothing is left."""
    out = tmp_path / 'run'
    r = run_scenario(['run', 'fake', '--out', str(out), '--seed', '3'], fake_config)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    for key in ('scenario', 'variant', 'seed', 'sim_time_s', 'wall_time_s', 'real_time_factor',
                'deadline_misses', 'checks'):
        assert key in m
    assert m['scenario'] == 'fake' and m['variant'] == 'slow' and m['seed'] == 3
    assert m['sim_time_s'] >= 1.5 and m['real_time_factor'] > 0
    assert m['checks']['rate_hz_clock']['ok'] and m['ok']
    # once at 0.5 s, then at 10 Hz over 0.6..0.9 s: times the runner's loop skipped over under
    # load are not caught up (a stream keeps its rate, it does not burst)
    assert 2 <= m['events_published'] <= 1 + 4
    assert m['exit_codes'] == {'fake_bridge': 0, 'recorder': 0}
    assert (out / 'plots' / 'clock.png').stat().st_size > 0
    a, b = _both_readers(out)
    assert set(a) == set(b) and {'/clock', '/joint_states', '/diagnostics', '/estop',
                                 '/fake/event'} <= set(a)
    def order(msgs):   # readers may order messages with equal log times differently
        return sorted(msgs, key=lambda x: (x[0], json.dumps(x[1], sort_keys=True, default=str)))
    for topic in a:
        assert order(a[topic]) == order(b[topic]), topic
    assert len(a['/clock']) >= 1500
    # the fake node counted the events it received and reported them on /diagnostics
    received = [int(kv['value']) for _, d in a['/diagnostics'] for s in d['status']
                for kv in s['values'] if kv['key'] == 'events_received']
    assert max(received) == m['events_published']
    misses = [int(kv['value']) for _, d in a['/diagnostics'] for s in d['status']
              for kv in s['values'] if kv['key'] == 'deadline_misses']
    assert m['deadline_misses'] == misses[-1]      # read from the recording, not made up
    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == sum(len(v) for v in a.values())
    rec = read_metadata_record(out / 'run.mcap', 'mm_run')
    params = json.loads(rec['params'])
    assert params['fake_bridge']['autostart'] is False and params['fake_bridge']['seed'] == 3
    assert yaml.safe_load((out / 'params' / 'fake_bridge.yaml').read_text())[
        'fake_bridge']['ros__parameters'] == params['fake_bridge']
    _assert_all_gone(out)


def test_node_crash_mid_run_fails_and_leaves_nothing(tmp_path, fake_config, shm_guard):
    """--set makes the node crash at 0.6 s sim: the runner fails naming it, tears down, and no
    process or shared-memory file of the run survives."""
    out = tmp_path / 'crash'
    r = run_scenario(['run', 'fake', '--out', str(out), '--no-progress',
                      '--set', 'fake_bridge.crash_at_s=0.6'], fake_config)
    assert r.returncode == 1
    assert 'fake_bridge' in r.stderr and 'exited with status 3' in r.stderr
    assert 'crashing on purpose' in r.stderr            # the log tail is shown
    m = json.loads((out / 'metrics.json').read_text())
    assert not m['ok'] and m['exit_codes']['fake_bridge'] == 3
    assert m['exit_codes']['recorder'] == 0             # the recording was still closed
    _assert_all_gone(out)


def test_stalled_simulation_fails(tmp_path, fake_config, shm_guard):
    """A clock that stops advancing (node alive) fails the run after stall_timeout_s."""
    out = tmp_path / 'stall'
    r = run_scenario(['run', 'fake', '--out', str(out), '--no-progress',
                      '--set', 'fake_bridge.stall_at_s=0.5', '--set', 'stall_timeout_s=2'],
                     fake_config)
    assert r.returncode == 1 and 'the simulation stalled' in r.stderr
    assert json.loads((out / 'metrics.json').read_text())['exit_codes']['fake_bridge'] == 0
    _assert_all_gone(out)


def test_node_killed_by_pid_and_runner_sigint(tmp_path, fake_config, shm_guard):
    """SIGKILL to a node during a run: the runner fails; SIGINT to another runner: it stops,
    the recording is finished; in both cases nothing is left behind."""
    env = scenario_env(fake_config)
    runs = {}
    for name in ('killed', 'interrupted'):
        out = tmp_path / name
        p = subprocess.Popen(executable('mm-scenario') + [
            'run', 'fake', '--out', str(out), '--no-progress', '--duration', '120'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        runs[name] = (p, out)
        try:
            log = out / 'logs' / 'fake_bridge.log'
            wait_for(lambda: log.exists() and 'started' in log.read_text(), 60,
                     '/sim_bridge/start')
            time.sleep(1.0)                            # some sim time
            assert p.poll() is None, p.communicate()
            if name == 'killed':
                os.kill(_pids(out)['fake_bridge'], signal.SIGKILL)
            else:
                p.send_signal(signal.SIGINT)
            stdout, stderr = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert p.returncode == 1, stdout + stderr
        _assert_all_gone(out)
        m = json.loads((out / 'metrics.json').read_text())
        assert not m['ok']
        if name == 'killed':
            assert 'exited with status -9' in stderr
        else:
            assert any('interrupted' in f for f in m['failures'])
            a, _ = _both_readers(out)                  # the recording was closed properly
            assert len(a['/clock']) > 100


def test_compose_variants_and_repeat(tmp_path, fake_config, shm_guard):
    """--variant all runs each compare_variant into DIR/<variant>, the baseline_variant first;
    --compose runs the nodes in one process; --from repeats a run from its recording with the
    same parameters."""
    (fake_config / 'scenarios' / 'fake.yaml').write_text(yaml.safe_dump(
        fake_scenario(baseline_variant='fast')))
    out = tmp_path / 'all'
    r = run_scenario(['run', 'fake', '--out', str(out), '--variant', 'all', '--compose',
                      '--no-progress', '--duration', '1.0'], fake_config)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    assert set(m['variants']) == {'slow', 'fast'} and m['variant'] == 'slow'
    assert list(m['variants']) == ['slow', 'fast']          # in compare_variants order
    assert (out / 'fast' / 'metrics.json').stat().st_mtime < \
        (out / 'slow' / 'run_info.json').stat().st_mtime   # but the baseline ran first
    for v in ('slow', 'fast'):
        assert (out / v / 'run.mcap').is_file()
        assert set(_pids(out / v)) == {'recorder', 'compose'}
        _assert_all_gone(out / v)
    steps = {v: json.loads(read_metadata_record(out / v / 'run.mcap')['params'])[
        'fake_bridge']['steps_per_tick'] for v in ('slow', 'fast')}
    assert steps == {'slow': 5, 'fast': 10}
    again = tmp_path / 'again'
    r = run_scenario(['run', '--from', str(out / 'fast'), '--out', str(again),
                      '--no-progress'], fake_config)
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads(read_metadata_record(again / 'run.mcap')['params']) == \
        json.loads(read_metadata_record(out / 'fast' / 'run.mcap')['params'])
    _assert_all_gone(again)


def test_paper_runs_every_non_smoke_scenario(tmp_path, fake_config):
    """`paper --only` runs the scenario's compare_variants into OUT/<name>/<variant>/."""
    (fake_config / 'scenarios' / 'fake.yaml').write_text(yaml.safe_dump(
        fake_scenario(smoke=False, duration_s=0.5)))
    out = tmp_path / 'paper'
    r = run_scenario(['paper', '--only', 'fake', 'smoke', '--out', str(out), '--no-progress'],
                     fake_config)
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((out / 'fake' / 'metrics.json').read_text())
    assert set(m['variants']) == {'slow', 'fast'} and m['ok']
    assert not (out / 'smoke').exists()               # smoke scenarios are not paper figures


def test_failed_check_exits_nonzero_naming_it(tmp_path, fake_config):
    """A failing check makes mm-scenario exit 1 and name the check."""
    sc = fake_scenario(settings={'expected_rates_hz': {'/joint_states': 5000}})
    (fake_config / 'scenarios' / 'fake.yaml').write_text(yaml.safe_dump(sc))
    out = tmp_path / 'failcheck'
    r = run_scenario(['run', 'fake', '--out', str(out), '--no-progress', '--duration', '0.5'],
                     fake_config)
    assert r.returncode == 1
    assert 'failed checks: rate_hz_joint_states' in r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    assert m['failed_checks'] == ['rate_hz_joint_states']


def test_usage_errors(tmp_path, fake_config):
    """Unknown scenario, variant or parameter: exit 2 with the valid names, nothing started."""
    r = run_scenario(['run', 'nope', '--out', str(tmp_path / 'x')], fake_config)
    assert r.returncode == 2 and 'available:' in r.stderr and 'fake' in r.stderr
    r = run_scenario(['run', 'fake', '--out', str(tmp_path / 'x'), '--variant', 'turbo'],
                     fake_config)
    assert r.returncode == 2 and 'fast, slow' in r.stderr
    r = run_scenario(['run', 'smoke', '--out', str(tmp_path / 'x'),
                      '--set', 'sim_bridge.no_such_param=1'], fake_config)
    assert r.returncode == 2 and 'has no parameter' in r.stderr
    assert not (tmp_path / 'x').exists()
    r = run_scenario(['list'], fake_config)
    assert r.returncode == 0 and 'fake' in r.stdout and 'smoke' in r.stdout


def test_disagreeing_lockstep_target_period_is_refused(tmp_path):
    """A --set that makes the bridge, coordinator and arm controller disagree on the lockstep
    target period: exit 2 naming the three values, nothing started."""
    out = tmp_path / 'x'
    r = run_scenario(['run', 'arm_wrist', '--out', str(out), '--variant', 'all',
                      '--set', 'coordinator.publish_every_n=10'])
    assert r.returncode == 2, r.stdout + r.stderr
    for part in ('sim_bridge.ee_target_period_steps=5', 'coordinator.publish_every_n=10',
                 'arm_controller.lockstep_target_period_s=0.005', 'target_period_steps=N'):
        assert part in r.stderr, r.stderr
    assert not out.exists()


@pytest.mark.parametrize('compose', [False, True])
def test_smoke_with_the_bridge(tmp_path, compose, shm_guard):
    """The smoke scenario against the real bridge: sim time advances, sensors at their rates."""
    out = tmp_path / ('composed' if compose else 'processes')
    r = run_scenario(['run', 'smoke', '--out', str(out), '--ci', '--no-progress']
                     + (['--compose'] if compose else []))
    assert r.returncode == 0, r.stdout + r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    assert m['ok'] and m['sim_time_s'] >= 2.0
    assert isinstance(m['deadline_misses'], int)     # the bridge's counter, from the recording
    assert m['recording']['dropped'] == 0 and isinstance(m['recording']['lost'], dict)
    assert (out / 'plots' / 'topic_rates.png').is_file()
    # every message is logged in sim time (the bridge's own /diagnostics included), so the bag's
    # duration is the run's sim duration, not decades of wall-clock epoch
    import yaml
    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['duration']['nanoseconds'] <= 1e9 * (m['sim_time_s'] + 0.1)
    if not compose:      # the bridge's real message types read back identically by both readers
        a, b = _both_readers(out)
        assert {'/scan', '/odom', '/wrist_ft', '/sim_bridge/state'} <= set(a) == set(b)
        for topic in ('/scan', '/odom', '/wrist_ft', '/sim_bridge/state', '/diagnostics'):
            assert a[topic] == b[topic], topic
    _assert_all_gone(out)


def test_repeat_from_file_reproduces_the_run(tmp_path, shm_guard):
    """A lockstep run (bridge + platform controller) repeated with --from its recording gives
    the same base trajectory, sample for sample (the recorded parameters, seed included, are
    all it takes)."""
    import numpy as np
    from mcap_ros2.reader import read_ros2_messages

    from mm_common.ros.conversions import stamp_to_s
    first, again = tmp_path / 'first', tmp_path / 'again'
    # a generous lockstep timeout: on a loaded machine a late reply is a deadline miss, the
    # bridge holds the last command, and the run depends on wall-clock timing
    r = run_scenario(['run', 'base_sine', '--out', str(first), '--duration', '2',
                      '--no-progress', '--set', 'sim_bridge.lockstep_timeout_s=20'])
    assert (first / 'run.mcap').is_file(), r.stdout + r.stderr
    r = run_scenario(['run', '--from', str(first), '--out', str(again), '--no-progress'])
    assert (again / 'run.mcap').is_file(), r.stdout + r.stderr

    def odom(d):
        return np.array([[stamp_to_s(m.ros_msg.header.stamp),
                          m.ros_msg.pose.pose.position.x, m.ros_msg.pose.pose.position.y]
                         for m in read_ros2_messages(str(d / 'run.mcap'), topics=['/odom'])])
    a, b = odom(first), odom(again)
    assert len(a) == len(b) == 201
    for d in (first, again):
        assert json.loads((d / 'metrics.json').read_text())['deadline_misses'] == 0
    assert np.array_equal(a, b)
    _assert_all_gone(again)


def test_node_refusing_to_start_is_reported(tmp_path, shm_guard):
    """An invalid parameter value: the bridge refuses to start (exit 2), mm-scenario exits 1
    with the node's reason and does not evaluate."""
    out = tmp_path / 'refuse'
    r = run_scenario(['run', 'smoke', '--out', str(out), '--no-progress',
                      '--set', 'sim_bridge.mode=warp'])
    assert r.returncode == 1
    assert 'exited with status 2 during startup' in r.stderr and "got 'warp'" in r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    assert m['checks'] == {} and not m['ok']
    _assert_all_gone(out)


def test_domain_in_use_is_refused(tmp_path, fake_config, ros_processes):
    """A second fake_bridge already on the run's domain: the run stops, naming the problem,
    instead of recording another graph's messages."""
    from bringup_helpers import FAKE_NODE
    import sys
    other = ros_processes.start('other_fake', [sys.executable, str(FAKE_NODE), '--ros-args',
                                               '-p', 'autostart:=false'])
    time.sleep(2.0)
    assert other.poll() is None, other.log_tail()
    out = tmp_path / 'busy'
    r = run_scenario(['run', 'fake', '--out', str(out), '--no-progress', '--duration', '20'],
                     fake_config)
    assert r.returncode == 1 and 'is in use by another graph' in r.stderr, r.stderr
    _assert_all_gone(out)
