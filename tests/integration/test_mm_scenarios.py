"""The Ch. 5 scenarios through mm-scenario (shortened ci_duration_s), each node its own process.

mm_multi_task: the unified variant reaches the goals due within the CI duration, stays in Ω0 and
keeps the manipulability ratio up; an untuned goal set (``--set goals_xyz_m``) passes the same
checks; arm_only (base held) reaches no far goal and its s freezes.
"""
import json

import pytest

from bringup_helpers import run_scenario_metrics


@pytest.mark.parametrize('args', [
    ['mm_multi_task', '--ci'],
    # a diagonal first goal 1.8 m away at another height (due within the CI duration), then one
    # behind the start
    ['mm_multi_task', '--ci', '--set', 'goals_xyz_m=[1.9, 1.2, 0.8, -0.6, 1.0, 0.75]'],
    ['mm_multi_task', '--ci', '--variant', 'arm_only'],
], ids=['unified', 'untuned_goals', 'arm_only'])
def test_mm_multi_task_checks_pass(tmp_path, args):
    """The scenario's checks pass (exit 0, every check ok)."""
    p, m = run_scenario_metrics(tmp_path, args, 900)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)
