"""MM_THREAD_PRIORITY end to end: a node executable refuses a bad value (exit 2), and
``mm-scenario run --thread-priority`` raises the processes it starts and records the mapping, or
refuses before starting anything."""
import json
import subprocess

import pytest

from bringup_helpers import executable, run_scenario, scenario_env
from mm_bringup.mcap_recorder import read_metadata_record
from mm_common.errors import InvalidParameter
from mm_common.thread_priority import check_permitted
from test_runner import _assert_all_gone, shm_guard  # noqa: F401 - the fixture

pytestmark = pytest.mark.integration


def _permitted() -> bool:
    try:
        check_permitted(5)
        return True
    except InvalidParameter:
        return False


@pytest.mark.parametrize('name, value, says', [
    ('sim_bridge', 'high', "'high' is not a priority"),
    ('recorder', '100', 'priority 100 out of range'),
])
def test_node_refuses_a_bad_priority(name, value, says, ros_processes, tmp_path):
    """Exit status 2 and the ``[refusing to start]`` line, before rclpy is initialised."""
    args = ['--ros-args', '-p', 'autostart:=false'] if name == 'sim_bridge' else \
        ['--ros-args', '-p', f'output:={tmp_path / "rec.mcap"}']
    p = ros_processes.start(name, executable(name) + args, env={'MM_THREAD_PRIORITY': value})
    try:
        code = p.popen.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{name} did not refuse:\n{p.log_tail()}')
    log = p.log_path.read_text()
    assert code == 2, log
    assert '[refusing to start] InvalidParameter: MM_THREAD_PRIORITY' in log and says in log, log


@pytest.mark.skipif(not _permitted(), reason='SCHED_FIFO is not permitted on this machine')
def test_smoke_run_raises_and_records(tmp_path, shm_guard):  # noqa: F811
    """The bridge logs its priority; run_info.json, the MCAP's mm_run record and metrics.json
    hold the mapping; a process without an entry gets no MM_THREAD_PRIORITY."""
    out = tmp_path / 'raised'
    env = dict(scenario_env(), MM_THREAD_PRIORITY='7')      # the runner's own: must not leak
    r = subprocess.run(executable('mm-scenario') + [
        'run', 'smoke', '--out', str(out), '--ci', '--no-progress',
        '--thread-priority', 'sim_bridge=5', '--thread-priority', 'runner=5'],
        env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    assert 'thread priority (SCHED_FIFO): sim_bridge=5  runner=5' in r.stdout
    assert 'thread priority: SCHED_FIFO 5' in (out / 'logs' / 'sim_bridge.log').read_text()
    assert 'thread priority' not in (out / 'logs' / 'recorder.log').read_text()
    expect = {'sim_bridge': 5, 'runner': 5}
    assert json.loads(json.loads((out / 'run_info.json').read_text())['thread_priority']) == expect
    assert json.loads(read_metadata_record(out / 'run.mcap')['thread_priority']) == expect
    assert json.loads((out / 'metrics.json').read_text())['thread_priority'] == expect
    _assert_all_gone(out)


def test_bad_priority_starts_nothing(tmp_path):
    out = tmp_path / 'x'
    r = run_scenario(['run', 'smoke', '--out', str(out), '--ci', '--no-progress',
                      '--thread-priority', 'sim_bridge=150'])
    assert r.returncode == 2 and 'priority 150 out of range' in r.stderr, r.stdout + r.stderr
    assert not out.exists()
