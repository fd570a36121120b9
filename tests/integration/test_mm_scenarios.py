"""The Ch. 5 scenarios through mm-scenario (shortened ci_duration_s), each node its own process.

mm_multi_task: the unified variant reaches the goals due within the CI duration, stays in Ω0 and
keeps the manipulability ratio up; an untuned goal set (``--set goals_xyz_m``) passes the same
checks; arm_only (base held) reaches no far goal and its s freezes.

mm_teleop: the scripted joystick drives the EE 2 m or more, the EE follows the commanded
velocity and rests after each release; an untuned joystick script (``--set sim_bridge.events``)
passes the same checks.

mm_teleop_blocked: with blocking times earlier than the text's (so that the CI run holds both
blocks), s freezes while the base is blocked, the ratio recovers after the release, torques stay
within the limits; time_based (s = time) runs on while blocked.

The untuned goal set, the untuned joystick script and the time_based twin are marked ``slow``:
``make test`` (the CI suite) skips them for time, ``make paper`` and ``make test-slow`` run them.
So is the plain mm_teleop ``--ci`` run: the CI suite's fault_teleop_malformed
(tests/integration/test_fault_scenarios.py) is that run with malformed /joy added, and it
requires every mm_teleop check to pass.
"""
import json

import pytest

from bringup_helpers import run_scenario_metrics


#: mm_multi_task in CI: the first goal 1.2 m ahead instead of 2.3 m (still out of the arm's reach
#: from the start: the base must move), due within 12 s of sim instead of the 18 s of --ci; the
#: same checks, the other goals as configured (make paper runs the scenario's four).
MULTI_TASK_CI = ['--set', 'goals_xyz_m=[1.9, -0.15, 0.75, 3.0, 2.2, 0.85, 0.7, 2.2, 0.75, 0.7, '
                 '-0.15, 0.80]', '--duration', '12']


@pytest.mark.parametrize('args', [
    ['mm_multi_task', *MULTI_TASK_CI],
    # a diagonal first goal 1.8 m away at another height (due within the CI duration), then one
    # behind the start
    pytest.param(['mm_multi_task', '--ci', '--set', 'goals_xyz_m=[1.9, 1.2, 0.8, -0.6, 1.0, 0.75]'],
                 marks=pytest.mark.slow),
    ['mm_multi_task', '--ci', '--variant', 'arm_only', '--duration', '10'],
    pytest.param(['mm_teleop', '--ci'], marks=pytest.mark.slow),
    # another operator (a script the scenario was not tuned on): +y, then back along x and +y,
    # then forward and down, released twice (2.3 m)
    pytest.param(['mm_teleop', '--duration', '11.5', '--set',
                  'sim_bridge.events=[{t: 0.3, action: joy, axes: [0.0, 0.0, 0.0, 0.0, 0.0], buttons: [0]},'
                  ' {t: 0.6, action: joy, axes: [1.0, 0.0, 0.0, 0.0, 0.0], buttons: [1]},'
                  ' {t: 4.0, action: joy, axes: [0.5, -0.9, 0.0, 0.0, 0.0], buttons: [1]},'
                  ' {t: 7.5, action: joy, axes: [0.5, -0.9, 0.0, 0.0, 0.0], buttons: [0]},'
                  ' {t: 8.3, action: joy, axes: [0.0, 0.8, 0.0, 0.0, -0.6], buttons: [1]},'
                  ' {t: 10.5, action: joy, axes: [0.0, 0.0, 0.0, 0.0, 0.0], buttons: [0]}]'],
                 marks=pytest.mark.slow),
    ['mm_teleop_blocked', '--duration', '15', '--set', 'block_start_s=3.0', '--set',
     'block_end_s=8.0', '--set', 'reblock_s=11.5'],
    pytest.param(['mm_teleop_blocked', '--duration', '15', '--variant', 'time_based', '--set',
                  'block_start_s=3.0', '--set', 'block_end_s=8.0', '--set', 'reblock_s=11.5'],
                 marks=pytest.mark.slow),
], ids=['unified', 'untuned_goals', 'arm_only', 'teleop', 'teleop_untuned_script',
        'teleop_blocked', 'teleop_blocked_time_based'])
def test_mm_scenario_checks_pass(tmp_path, args):
    """The scenario's checks pass (exit 0, every check ok)."""
    p, m = run_scenario_metrics(tmp_path, args, 900)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)
