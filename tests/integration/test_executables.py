"""The workspace builds, and every installed executable starts and exits 0 on SIGINT."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from bringup_helpers import executable

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
INSTALL = ROOT / 'ros2_ws' / 'install'
NODE_EXES = ['sim_bridge', 'platform_controller', 'arm_controller', 'coordinator', 'cart_pusher']


def installed_executables() -> list[str]:
    """Every console script under install/<pkg>/lib/<pkg>/."""
    return sorted(p.name for p in INSTALL.glob('*/lib/*/*') if p.is_file()
                  and os.access(p, os.X_OK) and p.parent.name == p.parent.parent.parent.name)


def test_every_package_is_installed():
    """The colcon workspace holds all seven packages and the expected executables."""
    assert (INSTALL / 'setup.bash').is_file(), 'run make build first'
    pkgs = {p.name for p in INSTALL.iterdir() if (p / 'share' / p.name / 'package.xml').exists()}
    assert {'mm_common', 'mm_sim_bridge', 'mm_platform_ctrl', 'mm_arm_ctrl', 'mm_coordinator',
            'mm_cart_pushing', 'mm_bringup'} <= pkgs
    assert set(NODE_EXES + ['mm-scenario', 'recorder', 'compose']) <= set(
        installed_executables())


def test_workspace_builds_from_scratch(tmp_path):
    """colcon builds every package into fresh build/install directories (the shared workspace
    is not touched) and installs the executables."""
    colcon = Path(sys.executable).parent / 'colcon'
    if not colcon.exists():
        pytest.skip('colcon is not in the venv')
    out = subprocess.run(
        [str(colcon), '--log-base', str(tmp_path / 'log'), 'build', '--build-base',
         str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install'),
         '--event-handlers', 'console_direct-'],
        cwd=ROOT / 'ros2_ws', capture_output=True, text=True, timeout=500)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert 'packages finished' in out.stdout and 'failed' not in out.stdout.lower()
    for pkg, exe in [('mm_sim_bridge', 'sim_bridge'), ('mm_bringup', 'mm-scenario'),
                     ('mm_cart_pushing', 'cart_pusher')]:
        assert (tmp_path / 'install' / pkg / 'lib' / pkg / exe).is_file()


def _args_for(name: str, tmp_path: Path) -> list[str]:
    if name == 'sim_bridge':
        return ['--ros-args', '-p', 'autostart:=false']       # no physics: just start/stop
    if name == 'recorder':
        return ['--ros-args', '-p', f'output:={tmp_path / "rec.mcap"}']
    if name == 'compose':
        f = tmp_path / 'sb.yaml'
        f.write_text(yaml.safe_dump({'sim_bridge': {'ros__parameters': {'autostart': False}}}))
        return [f'sim_bridge={f}']
    return []


def _wait_until_in_graph(node_name: str, p, timeout_s: float = 60.0) -> None:
    """Wait until ``node_name`` shows in the ROS graph (its imports done, its node created: a
    loaded machine can take several seconds for scipy and Pinocchio), failing if ``p`` exits."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        probe = rclpy.create_node('exe_probe', context=ctx)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            assert p.poll() is None, f'exited early ({p.returncode}):\n{p.log_tail()}'
            if node_name in probe.get_node_names():
                return
            time.sleep(0.1)
        pytest.fail(f'{node_name} not in the graph after {timeout_s} s:\n{p.log_tail()}')
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize('name', NODE_EXES + ['recorder', 'compose'])
def test_starts_and_exits_0_on_sigint(name, tmp_path, ros_processes):
    """Once its node is in the graph, the executable is still running 1 s later and exits 0
    within 15 s of SIGINT."""
    p = ros_processes.start(name, executable(name) + _args_for(name, tmp_path))
    _wait_until_in_graph('sim_bridge' if name == 'compose' else name, p)
    time.sleep(1.0)
    assert p.poll() is None, f'{name} exited early ({p.returncode}):\n{p.log_tail()}'
    os.killpg(p.pid, signal.SIGINT)
    try:
        code = p.popen.wait(timeout=15)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{name} did not exit within 15 s of SIGINT:\n{p.log_tail()}')
    assert code == 0, f'{name} exited {code}:\n{p.log_tail()}'
    if name == 'recorder':
        assert (tmp_path / 'rec.mcap').stat().st_size > 0
        assert (tmp_path / 'metadata.yaml').is_file()


def test_mm_scenario_cli(tmp_path):
    """mm-scenario --help and list exit 0; a bad command exits non-zero."""
    exe = executable('mm-scenario')
    assert subprocess.run(exe + ['--help'], capture_output=True, timeout=60).returncode == 0
    r = subprocess.run(exe + ['list'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and 'smoke' in r.stdout
    assert subprocess.run(exe + ['fly'], capture_output=True, timeout=60).returncode != 0
