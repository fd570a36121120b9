"""MM_CPU_AFFINITY end to end: a node executable refuses a bad value (exit 2), and
``mm-scenario run --cpu-affinity`` pins the processes it starts and records the mapping, or
refuses before starting anything."""
import json
import os
import subprocess

import pytest

from bringup_helpers import executable, run_scenario, scenario_env
from mm_bringup.mcap_recorder import read_metadata_record
from test_runner import _assert_all_gone, shm_guard  # noqa: F401 - the fixture

pytestmark = pytest.mark.integration


@pytest.mark.parametrize('name, value, says', [
    ('sim_bridge', 'x', "'x' is not a CPU index"),
    ('recorder', '0-', "'0-' is not a CPU index"),
    ('arm_controller', str(max(os.sched_getaffinity(0)) + 1), 'not available'),
])
def test_node_refuses_a_bad_affinity(name, value, says, ros_processes, tmp_path):
    """Exit status 2 and the ``[refusing to start]`` line, before rclpy is initialised."""
    args = ['--ros-args', '-p', 'autostart:=false'] if name == 'sim_bridge' else []
    if name == 'recorder':
        args = ['--ros-args', '-p', f'output:={tmp_path / "rec.mcap"}']
    p = ros_processes.start(name, executable(name) + args, env={'MM_CPU_AFFINITY': value})
    try:
        code = p.popen.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{name} did not refuse:\n{p.log_tail()}')
    log = p.log_path.read_text()
    assert code == 2, log
    assert '[refusing to start] InvalidParameter: MM_CPU_AFFINITY' in log and says in log, log


def test_smoke_run_pins_and_records(tmp_path, shm_guard):  # noqa: F811
    """The bridge and the recorder log their CPUs; run_info.json and the MCAP's mm_run record
    hold the applied mapping; a process without an entry gets no MM_CPU_AFFINITY."""
    out = tmp_path / 'pinned'
    env = dict(scenario_env(), MM_CPU_AFFINITY='0')      # the runner's own: must not leak
    r = subprocess.run(executable('mm-scenario') + [
        'run', 'smoke', '--out', str(out), '--ci', '--no-progress',
        '--cpu-affinity', 'sim_bridge=0', '--cpu-affinity', 'runner=0'],
        env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    assert 'cpu affinity: sim_bridge=0  runner=0' in r.stdout
    assert 'cpu affinity: 0' in (out / 'logs' / 'sim_bridge.log').read_text().splitlines()
    assert 'cpu affinity' not in (out / 'logs' / 'recorder.log').read_text()
    expect = {'sim_bridge': '0', 'runner': '0'}
    assert json.loads(json.loads((out / 'run_info.json').read_text())['cpu_affinity']) == expect
    assert json.loads(read_metadata_record(out / 'run.mcap')['cpu_affinity']) == expect
    assert json.loads((out / 'metrics.json').read_text())['cpu_affinity'] == expect
    _assert_all_gone(out)


@pytest.mark.parametrize('args, says', [
    (['--cpu-affinity', 'bridge=0'], "no process 'bridge'; valid names: sim_bridge, compose"),
    (['--cpu-affinity', f'sim_bridge={max(os.sched_getaffinity(0)) + 1}'], 'not available'),
])
def test_bad_affinity_starts_nothing(tmp_path, args, says):
    out = tmp_path / 'x'
    r = run_scenario(['run', 'smoke', '--out', str(out), '--ci', '--no-progress'] + args)
    assert r.returncode == 2 and says in r.stderr, r.stdout + r.stderr
    assert not out.exists()
