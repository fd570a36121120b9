"""Fixtures for integration tests that start ROS 2 processes.

``ros_processes``: a :class:`mm_bringup.processes.ProcessGroup` logging to ``tmp_path/logs``
with this test run's ROS_DOMAIN_ID (set by tests/conftest.py); at the end every process is torn
down by PID (SIGINT, SIGTERM, SIGKILL) and the FastDDS shared-memory files its processes left
are removed, so a failing test leaves nothing behind::

    from bringup_helpers import executable      # this directory is on sys.path

    def test_bridge_publishes(ros_processes):
        p = ros_processes.start('sim_bridge', executable('sim_bridge') + ['--ros-args', ...])

Every test collected from this directory carries the ``integration`` marker (so
``make test-unit``, ``-m "not integration"``, never starts a graph), whether or not its module
sets it.

``fake_config``: a config directory (copy of config/ plus the ``fake`` scenario of
bringup_helpers.fake_scenario, a fake bridge without MuJoCo) for runner tests.

In ``bringup_helpers``: ``executable(name)`` (argv of an installed executable, see
mm_bringup.graph), ``run_scenario(args, cfg)`` (``mm-scenario`` as a subprocess),
``wait_for(predicate, timeout_s, what)``.
"""
import os
import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bringup_helpers import _Observed, fake_scenario  # noqa: E402
from mm_bringup.processes import ShmJanitor  # noqa: E402


_HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items):
    for item in items:
        if _HERE in Path(str(item.fspath)).resolve().parents:
            item.add_marker(pytest.mark.integration)


@pytest.fixture
def ros_processes(tmp_path):
    """A ProcessGroup torn down (and its shared memory cleaned) after the test."""
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    janitor = ShmJanitor(domain)
    janitor.snapshot()
    group = _Observed(tmp_path / 'logs', dict(os.environ), janitor)
    try:
        yield group
    finally:
        group.teardown()
        janitor.cleanup()


@pytest.fixture
def fake_config(tmp_path):
    """A config directory with the ``fake`` scenario (tests/integration/fake_bridge_node.py)
    next to the repository's scenarios; returns the directory."""
    from mm_bringup.scenario import config_dir
    cfg = tmp_path / 'config'
    (cfg / 'scenarios').mkdir(parents=True)
    repo = config_dir()
    for f in repo.glob('*.yaml'):
        (cfg / f.name).write_text(f.read_text())
    for f in (repo / 'scenarios').glob('*.yaml'):
        (cfg / 'scenarios' / f.name).write_text(f.read_text())
    (cfg / 'scenarios' / 'fake.yaml').write_text(yaml.safe_dump(fake_scenario()))
    return cfg


