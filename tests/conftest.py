"""Test-wide environment: DDS on localhost only, a ROS_DOMAIN_ID of this test run's own.

Set before anything imports rclpy. ``MM_TEST_DOMAIN_ID`` pins the domain (e.g. for debugging with
another terminal); otherwise a random domain in [1, 101] (the range whose ports stay below Linux's ephemeral
range), so parallel test runs on one machine do not talk to each other. Under pytest-xdist
(``make test`` runs its lockstep part on two workers) worker ``gwK`` uses that domain + K, wrapped
into [1, 101], so the workers' graphs never discover each other.
"""
import os
import random
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
for _pkg in sorted((ROOT / 'src').iterdir()):
    if (_pkg / 'package.xml').exists() and str(_pkg) not in sys.path:
        sys.path.insert(0, str(_pkg))
sys.path.insert(0, str(ROOT / 'src' / 'mm_common'))
sys.path.insert(0, str(ROOT / 'tests'))     # shared test helpers (message_values)

from mm_common.ros_env import apply_ros_env_defaults  # noqa: E402

apply_ros_env_defaults()


def _test_domain() -> int:
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')      # 'gw0', 'gw1', ... or unset
    if not worker:     # the xdist controller (or a plain run): its workers inherit the base
        os.environ.setdefault('MM_TEST_DOMAIN_ID', str(random.SystemRandom().randint(1, 101)))
    base = int(os.environ.get('MM_TEST_DOMAIN_ID') or random.SystemRandom().randint(1, 101))
    k = int(worker[2:]) if worker.startswith('gw') and worker[2:].isdigit() else 0
    return base if k == 0 else (base - 1 + k) % 101 + 1


os.environ['ROS_DOMAIN_ID'] = str(_test_domain())
os.environ.setdefault('MM_CONFIG_DIR', str(ROOT / 'config'))
os.environ.setdefault('MUJOCO_GL', 'egl')


@pytest.fixture
def ctx():
    """A fresh rclpy context of the test's own, shut down afterwards."""
    import rclpy
    c = rclpy.Context()
    rclpy.init(context=c)
    yield c
    rclpy.shutdown(context=c)
