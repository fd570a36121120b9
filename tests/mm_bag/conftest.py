"""Fixtures of the mm_bag tests: the bags of bag_samples.py (this directory is on sys.path)
and FastDDS shared-memory cleanup for tests that start rclpy."""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bag_samples import write_ours, write_rosbags  # noqa: E402


@pytest.fixture
def our_bag(tmp_path):
    d = tmp_path / 'run'
    write_ours(d)
    return d


@pytest.fixture
def rosbags_bag(tmp_path):
    return write_rosbags(tmp_path)


@pytest.fixture
def shm_janitor():
    """Removes the FastDDS shared-memory files this test's process left (mm_bringup's
    ShmJanitor, as tests/integration/conftest.py uses it)."""
    from mm_bringup.processes import ShmJanitor
    janitor = ShmJanitor(int(os.environ.get('ROS_DOMAIN_ID', '0')))
    janitor.snapshot()
    try:
        yield janitor
    finally:
        janitor.cleanup(ignore_pids=[os.getpid()])
