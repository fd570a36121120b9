"""MM_CPU_AFFINITY and MM_THREAD_PRIORITY end to end: a node executable refuses a bad value
(exit 2), and ``mm-scenario run --cpu-affinity / --thread-priority`` pins and raises the processes
it starts and records the mappings, or refuses before starting anything."""
import json
import os
import subprocess

import pytest

from bringup_helpers import executable, run_scenario, scenario_env
from mm_bringup.mcap_recorder import read_metadata_record
from mm_common.thread_priority import refusal
from test_runner import _assert_all_gone, shm_guard  # noqa: F401 - the fixture

pytestmark = pytest.mark.integration


@pytest.mark.parametrize('name, var, value, says', [
    ('sim_bridge', 'MM_CPU_AFFINITY', 'x', "'x' is not a CPU index"),
    ('recorder', 'MM_CPU_AFFINITY', '0-', "'0-' is not a CPU index"),
    ('arm_controller', 'MM_CPU_AFFINITY', str(max(os.sched_getaffinity(0)) + 1), 'not available'),
    ('sim_bridge', 'MM_THREAD_PRIORITY', 'high', "'high' is not a priority"),
    ('recorder', 'MM_THREAD_PRIORITY', '100', 'priority 100 out of range'),
])
def test_node_refuses_a_bad_value(name, var, value, says, ros_processes, tmp_path):
    """Exit status 2 and the ``[refusing to start]`` line, before rclpy is initialised."""
    args = ['--ros-args', '-p', 'autostart:=false'] if name == 'sim_bridge' else []
    if name == 'recorder':
        args = ['--ros-args', '-p', f'output:={tmp_path / "rec.mcap"}']
    p = ros_processes.start(name, executable(name) + args, env={var: value})
    try:
        code = p.popen.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{name} did not refuse:\n{p.log_tail()}')
    log = p.log_path.read_text()
    assert code == 2, log
    assert f'[refusing to start] InvalidParameter: {var}' in log and says in log, log


#: SCHED_FIFO is tested where this machine permits it (CAP_SYS_NICE or an rtprio limit)
FIFO = refusal(5) is None


def test_smoke_run_pins_raises_and_records(tmp_path, shm_guard):  # noqa: F811
    """The bridge logs its CPUs (and its priority where SCHED_FIFO is permitted); run_info.json,
    the MCAP's mm_run record and metrics.json hold the applied mappings; a process without an
    entry gets neither variable, also not the runner's own."""
    out = tmp_path / 'pinned'
    env = dict(scenario_env(), MM_CPU_AFFINITY='0', MM_THREAD_PRIORITY='7')   # must not leak
    args = ['--cpu-affinity', 'sim_bridge=0', '--cpu-affinity', 'runner=0']
    if FIFO:
        args += ['--thread-priority', 'sim_bridge=5', '--thread-priority', 'runner=5']
    r = subprocess.run(executable('mm-scenario') + [
        'run', 'smoke', '--out', str(out), '--ci', '--no-progress'] + args,
        env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    bridge_log = (out / 'logs' / 'sim_bridge.log').read_text().splitlines()
    recorder_log = (out / 'logs' / 'recorder.log').read_text()
    info = json.loads((out / 'run_info.json').read_text())
    record = read_metadata_record(out / 'run.mcap')
    metrics = json.loads((out / 'metrics.json').read_text())
    assert 'cpu affinity: sim_bridge=0  runner=0' in r.stdout
    assert 'cpu affinity: 0' in bridge_log
    assert 'cpu affinity' not in recorder_log and 'thread priority' not in recorder_log
    cpus = {'sim_bridge': '0', 'runner': '0'}
    prios = {'sim_bridge': 5, 'runner': 5} if FIFO else {}
    assert json.loads(info['cpu_affinity']) == cpus
    assert json.loads(record['cpu_affinity']) == cpus
    assert metrics['cpu_affinity'] == cpus
    assert json.loads(info['thread_priority']) == prios
    assert json.loads(record['thread_priority']) == prios
    assert metrics['thread_priority'] == prios
    assert ('thread priority: SCHED_FIFO 5' in bridge_log) == FIFO
    assert ('thread priority (SCHED_FIFO): sim_bridge=5  runner=5' in r.stdout) == FIFO
    _assert_all_gone(out)


@pytest.mark.parametrize('args, says', [
    (['--cpu-affinity', 'bridge=0'], "no process 'bridge'; valid names: sim_bridge, compose"),
    (['--cpu-affinity', f'sim_bridge={max(os.sched_getaffinity(0)) + 1}'], 'not available'),
    (['--thread-priority', 'sim_bridge=150'], 'priority 150 out of range'),
    (['--thread-priority', 'runner=x'], "'x' is not a priority"),
])
def test_bad_value_starts_nothing(tmp_path, args, says):
    out = tmp_path / 'x'
    r = run_scenario(['run', 'smoke', '--out', str(out), '--ci', '--no-progress'] + args)
    assert r.returncode == 2 and says in r.stderr, r.stdout + r.stderr
    assert not out.exists()
