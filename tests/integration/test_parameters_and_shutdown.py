"""Node executables as a user starts them (``ros2 run``: the installed console script): an invalid
parameter at start-up (command line, parameter file, the runner's ``--set``) is refused with exit
status 2 and one line; an invalid ``ros2 param set`` is rejected and changes nothing; SIGINT or
SIGTERM while the 1 kHz streams flow exits 0 without a traceback (docs/architecture.md
"Parameters and shutdown")."""
import os
import signal
import subprocess
import time

import pytest
import yaml

from bringup_helpers import executable, run_scenario, wait_for
from test_runner import _assert_all_gone, shm_guard  # noqa: F401 - the fixture

pytestmark = pytest.mark.integration

REFUSAL = '[refusing to start] InvalidParameter: '


def _refusal(p) -> str:
    """The process's exit status must be 2 and its log hold exactly one refusal line; that line."""
    try:
        code = p.popen.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{p.name} did not refuse:\n{p.log_tail()}')
    log = p.log_path.read_text()
    lines = [ln for ln in log.splitlines() if ln.startswith('[refusing to start]')]
    assert code == 2 and len(lines) == 1, log
    assert 'Traceback' not in log, log
    return lines[0]


@pytest.mark.parametrize('name, arg, says', [
    ('sim_bridge', 'realtime_factor:=500.0',
     'sim_bridge: parameter realtime_factor = 500.0: out of range, valid [0.01, 100.0]'),
    ('arm_controller', 'alpha_b_m:=abc',
     "arm_controller: parameter alpha_b_m = 'abc': expected a double, got a string"),
    ('platform_controller', 'path_radius_m:=nan',
     'platform_controller: parameter path_radius_m = nan: must be finite, valid [0.01, 100.0]'),
    ('coordinator', 'speed_mps:=2',
     'coordinator: parameter speed_mps = 2: expected a double, got an integer (write 2.0)'),
    ('cart_pusher', 'cart_mass_kg:=heavy',
     "cart_pusher: parameter cart_mass_kg = 'heavy': expected a double, got a string"),
    ('recorder', 'poll_period_s:=5.0',
     'recorder: parameter poll_period_s = 5.0: out of range, valid [0.001, 1.0]'),
])
def test_bad_value_on_the_command_line_refuses_the_start(name, arg, says, ros_processes):
    """``-p name:=value`` with a value rclpy would reject (range, type) or that is not finite."""
    p = ros_processes.start(name, executable(name) + ['--ros-args', '-p', arg])
    assert _refusal(p) == REFUSAL + says


@pytest.mark.parametrize('name, params, says', [
    ('arm_controller', {'alpha_b_m': 0.3},
     'arm_controller: parameter alpha_b_m = 0.3: need 0 < alpha_b_m < beta_b_m, got '
     'alpha_b_m=0.3, beta_b_m=0.25'),
    ('coordinator', {'publish_every_n': 0},
     'coordinator: parameter publish_every_n = 0: out of range, valid [1, 100]'),
])
def test_bad_value_in_a_parameter_file_refuses_the_start(name, params, says, ros_processes,
                                                         tmp_path):
    """A dataclass's cross-parameter check and an integer metadata range, from a file."""
    f = tmp_path / f'{name}.yaml'
    f.write_text(yaml.safe_dump({name: {'ros__parameters': params}}))
    p = ros_processes.start(name, executable(name) + ['--ros-args', '--params-file', str(f)])
    assert _refusal(p) == REFUSAL + says


def test_unreadable_parameter_file_refuses_the_start(ros_processes, tmp_path):
    """A parameter file that is not YAML: rcl's reason on the refusal line, status 2."""
    f = tmp_path / 'broken.yaml'
    f.write_text('arm_controller:\n  ros__parameters:\n    k_b0: [1,\n')
    p = ros_processes.start('arm_controller', executable('arm_controller')
                            + ['--ros-args', '--params-file', str(f)])
    assert _refusal(p).startswith(REFUSAL + "arm_controller: Couldn't parse params file")


def test_bad_value_from_the_runner_set_refuses_the_start(tmp_path, shm_guard):  # noqa: F811
    """``mm-scenario run --set node.param=value``: the node refuses (status 2) and the runner's
    failure quotes the refusal line."""
    out = tmp_path / 'run'
    r = run_scenario(['run', 'smoke', '--set', 'sim_bridge.realtime_factor=500.0', '--out',
                      str(out), '--ci', '--no-progress'], timeout=120)
    line = (REFUSAL + 'sim_bridge: parameter realtime_factor = 500.0: out of range, '
            'valid [0.01, 100.0]')
    assert r.returncode != 0, r.stdout + r.stderr
    assert 'sim_bridge (pid' in r.stdout + r.stderr and 'exited with status 2' in r.stdout + r.stderr
    assert line in r.stdout + r.stderr
    assert (out / 'logs' / 'sim_bridge.log').read_text().strip().splitlines()[-1] == line
    _assert_all_gone(out)


def test_bad_dynamic_update_is_rejected_and_changes_nothing(ros_processes, ctx):
    """Through the parameter services (what ``ros2 param set`` calls) on a running
    arm_controller: out of range, not finite, a failing cross-check and the wrong type are each
    rejected with a reason naming the parameter; the value stays; a valid one is applied."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.experimental import EventsExecutor

    ros_processes.start('arm_controller', executable('arm_controller'))
    node = __import__('rclpy').create_node('param_test', context=ctx)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    client = AsyncParameterClient(node, 'arm_controller')
    try:
        assert client.wait_for_services(timeout_sec=30.0), 'arm_controller has no parameter services'

        def call(future):
            ex.spin_until_future_complete(future, timeout_sec=10.0)
            assert future.done(), 'no answer from arm_controller'
            return future.result()

        for p, says in [(Parameter('alpha_b_m', value=5.0), 'out of range'),
                        (Parameter('kp_task', value=[1.0] * 5 + [float('nan')]),
                         'element 5 (nan): must be finite'),
                        (Parameter('alpha_b_m', value=0.3), 'parameter alpha_b_m = 0.3: need 0 '),
                        (Parameter('variant', value='pid'), "variant = 'pid': variant must be")]:
            [res] = call(client.set_parameters([p])).results
            assert not res.successful and says in res.reason, (p.name, res.reason)
        values = call(client.get_parameters(['alpha_b_m', 'k_b0', 'variant'])).values
        assert [values[0].double_value, values[1].double_value, values[2].string_value] == [
            0.08, 1.0, 'hybrid']
        [res] = call(client.set_parameters([Parameter('k_b0', value=2.0)])).results
        assert res.successful, res.reason
        assert call(client.get_parameters(['k_b0'])).values[0].double_value == 2.0
    finally:
        ex.shutdown()
        node.destroy_node()


#: The graph a user starts by hand; signalled in this order, each while the bridge streams.
GRAPH = ['arm_controller', 'coordinator', 'platform_controller', 'sim_bridge']
FLOW_S = 2.0
#: Traffic the probe in this process must see [1/s]. The bridge streams at 1 kHz and the arm
#: answers each state it takes; the bar is far below that because a loaded 2-core machine running
#: five processes delivers a part of it: the point is that callbacks run when the signal comes.
MIN_STATES_PER_S = 100


class TrafficProbe:
    """Counts /joint_states (1 kHz from the bridge) and the arm's effort commands (its answers)
    in this process; one node for the whole test, so discovery happens once."""

    def __init__(self, ctx):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from mm_common import topics as T
        self.node = rclpy.create_node('traffic_probe', context=ctx)
        self.counts = {'joint_states': 0, 'effort': 0}
        for key, typ, topic in (('joint_states', JointState, T.JOINT_STATES),
                                ('effort', Float64MultiArray, T.ARM_EFFORT_CMD)):
            self.node.create_subscription(typ, topic, self._counter(key), T.sensor_qos(100),
                                          raw=True)
        self.ex = EventsExecutor(context=ctx)
        self.ex.add_node(self.node)

    def _counter(self, key):
        def cb(_raw):
            self.counts[key] += 1
        return cb

    def count(self, duration_s: float) -> dict[str, int]:
        """The messages received during the next ``duration_s``."""
        before = dict(self.counts)
        t0 = time.monotonic()
        while time.monotonic() - t0 < duration_s:
            self.ex.spin_once(timeout_sec=0.05)
        return {k: self.counts[k] - before[k] for k in self.counts}

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


@pytest.mark.serial
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_under_1khz_traffic_exits_0_without_traceback(sig, ros_processes, ctx):
    """sim_bridge in realtime mode (1 kHz /joint_states) with arm_controller answering each state
    at 1 kHz, the coordinator and the platform controller: after the streams flowed, each process
    in turn gets the signal (as Ctrl-C or ``kill`` on its process group) and exits 0 within 10 s,
    with no traceback and no publish into a shut-down context in its log."""
    probe = TrafficProbe(ctx)
    try:
        procs = {'sim_bridge': ros_processes.start(
            'sim_bridge', executable('sim_bridge') + ['--ros-args', '-p', 'mode:=realtime'])}
        for name in GRAPH[:-1]:
            procs[name] = ros_processes.start(name, executable(name))
        wait_for(lambda: probe.count(0.2)['effort'] > 0, 30.0,
                 'the arm controller answering the bridge', period_s=0.0)
        counts = probe.count(FLOW_S)
    finally:
        probe.close()
    # The arm controller answers each state it takes with one command, so its commands prove
    # the 1 kHz states reach it (the probe's own /joint_states reader, a Python reader in the
    # test process, once counted 0 in the window while the arm answered 1664: it is reported,
    # not required).
    assert counts['effort'] >= MIN_STATES_PER_S * FLOW_S, counts
    for name in GRAPH:
        p = procs[name]
        assert p.poll() is None, f'{name} exited before the signal:\n{p.log_tail()}'
        os.killpg(p.pid, sig)
        try:
            code = p.popen.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pytest.fail(f'{name} did not exit within 10 s of {sig.name}:\n{p.log_tail()}')
        log = p.log_path.read_text()
        assert code == 0, f'{name} exited {code} on {sig.name}:\n{log[-3000:]}'
        for bad in ('Traceback', 'context is invalid', 'RCLError'):
            assert bad not in log, f'{name} on {sig.name}: {bad!r} in its log:\n{log[-3000:]}'
