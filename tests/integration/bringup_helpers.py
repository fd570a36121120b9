"""Helpers for the integration tests (importable: tests/integration/conftest.py puts this
directory on sys.path)."""
import os
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

from mm_bringup.graph import NODES, RECORDER, executable_path
from mm_bringup.processes import ProcessGroup

HERE = Path(__file__).resolve().parent
FAKE_NODE = HERE / 'fake_bridge_node.py'


def executable(name: str) -> list[str]:
    """argv prefix of an installed executable: a registry node, 'recorder', 'compose' or
    'mm-scenario'."""
    from mm_bringup.graph import NodeSpec
    if name in NODES:
        return executable_path(NODES[name])
    if name == 'recorder':
        return executable_path(RECORDER)
    return executable_path(NodeSpec(name, 'mm_bringup', name))


class _Observed(ProcessGroup):
    """A ProcessGroup whose janitor records the shared memory its processes hold."""

    def __init__(self, log_dir, env, janitor):
        super().__init__(log_dir, env)
        self._janitor = janitor
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._observe, daemon=True)
        self._thread.start()

    def _observe(self):
        while not self._stop.wait(0.25):
            self._janitor.observe(self.pids())

    def teardown(self, *a, **kw):
        self._janitor.observe(self.pids())
        self._stop.set()
        return super().teardown(*a, **kw)


def fake_scenario(**overrides) -> dict:
    sc = {
        'name': 'fake',
        'description': 'the fake bridge of tests/integration only',
        'duration_s': 1.5,
        'smoke': True,
        'nodes': ['fake_bridge'],
        'custom_nodes': {'fake_bridge': {
            'command': [sys.executable, str(FAKE_NODE)],
            'class': 'fake_bridge_node:FakeBridgeNode', 'clock_source': True}},
        'settings': {'expected_rates_hz': {'/clock': 1000, '/joint_states': 100}},
        'parameters': {'fake_bridge': {'steps_per_tick': 5}},
        'default_variant': 'slow',
        'compare_variants': ['slow', 'fast'],
        'variants': {'slow': {'fake_bridge': {'steps_per_tick': 5}},
                     'fast': {'fake_bridge': {'steps_per_tick': 10}}},
        'events': [{'t': 0.5, 'topic': '/fake/event', 'type': 'std_msgs/msg/Bool',
                    'data': {'data': True}},
                   {'t': 0.6, 'topic': '/fake/event', 'type': 'std_msgs/msg/Bool',
                    'data': {'data': True}, 'rate_hz': 10, 'until': 0.9}],
        'evaluate': 'mm_bringup.evaluation.smoke:evaluate_smoke',
    }
    sc.update(overrides)
    return sc


def scenario_env(cfg: Path | None = None) -> dict:
    env = dict(os.environ)
    if cfg is not None:
        env['MM_CONFIG_DIR'] = str(cfg)
    env['PYTHONPATH'] = os.pathsep.join([str(HERE)] + [p for p in env.get('PYTHONPATH', '')
                                                        .split(os.pathsep) if p])
    return env


def run_scenario(args, cfg=None, timeout=180, **kw) -> subprocess.CompletedProcess:
    """``mm-scenario ARGS`` as a subprocess (this run's domain, the given config dir)."""
    return subprocess.run(executable('mm-scenario') + list(args), env=scenario_env(cfg),
                          capture_output=True, text=True, timeout=timeout, **kw)


def run_scenario_metrics(tmp_path, args, timeout=400):
    """``mm-scenario run ARGS --out tmp/run --ci --no-progress --no-plots``: the process and its
    metrics.json (None when the run wrote none). No plots: the tests read the checks; the
    runner and smoke tests check that plots are drawn."""
    out = tmp_path / 'run'
    p = run_scenario(['run', *args, '--out', str(out), '--ci', '--no-progress', '--no-plots'],
                     timeout=timeout)
    mpath = out / 'metrics.json'
    return p, (json.loads(mpath.read_text()) if mpath.exists() else None)


def wait_for(predicate, timeout_s: float, what: str, period_s: float = 0.1):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout_s:
            raise AssertionError(f'timed out after {timeout_s} s waiting for {what}')
        time.sleep(period_s)
