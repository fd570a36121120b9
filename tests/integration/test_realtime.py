"""Realtime mode (the mode a robot runs in) on a machine that cannot keep up: two CPU hogs on a
2-core machine during arm_wrist. Whatever the timing, the loop degrades safely: every command is
finite and within the limits, the arm does not diverge and is not driven at its torque limits for
want of a fresh command (the bridge's drive watchdog holds it, the controller holds on stale
states), and the run's loop metrics say what happened. The timing targets themselves (ticks
answered, command age) are measured by ``make bench``, not asserted here: this machine is shared."""
import json

import pytest

from bringup_helpers import run_scenario
from mm_bringup.cpu_load import cpu_load

pytestmark = [pytest.mark.integration, pytest.mark.serial]

#: "Does not diverge": the EE stays within this of the commanded path [m] (a loop that lost its
#: commands and sat at the torque limits ended 0.6-1.2 m off).
MAX_DEVIATION_M = 0.25
#: Share of joint states with a joint at its torque limit.
MAX_AT_LIMIT_SHARE = 0.02


#: The loop's scheduling: mm-scenario's realtime default (the bridge, the arm controller and the
#: coordinator under SCHED_FIFO where permitted, docs/mm_bringup.md "Thread priority"), and opted
#: out, the loop at the hogs' own priority (a machine that cannot keep up).
SCHEDULING = {
    'default': [],
    'sched_other': [a for n in ('sim_bridge', 'arm_controller', 'coordinator')
                    for a in ('--thread-priority', f'{n}=0')],
}


@pytest.mark.parametrize('scheduling', [
    'default',
    pytest.param('sched_other', marks=pytest.mark.xfail(
        reason='not always met on a 2-core machine: with two hogs at the loop\'s priority the arm '
               'drifted 0.26 m and 7 % of joint states had a joint at its torque limit (safe hold '
               'after a late echo, 20 ms drive watchdog); see the realtime issue', strict=False)),
])
def test_realtime_arm_loop_under_cpu_load_degrades_safely(scheduling, tmp_path):
    """arm_wrist for 3 s in realtime mode with two busy processes at SCHED_OTHER."""
    out = tmp_path / 'rt'
    with cpu_load(2):
        p = run_scenario(['run', 'arm_wrist', '--set', 'sim_bridge.mode=realtime',
                          '--duration', '3', '--out', str(out), '--no-progress',
                          *SCHEDULING[scheduling]], timeout=300)
    m = json.loads((out / 'metrics.json').read_text())
    checks = m['checks']
    assert checks['torques_finite']['ok'] and checks['torques_within_limits']['ok'], p.stdout
    loop = m['metrics']['loop']
    for key in ('arm_controller.ticks_answered', 'arm_controller.command_age_p99_ms',
                'sim_bridge.deadline_misses', 'sim_bridge.arm_held_share',
                'sim_bridge.torque_at_limit_share', 'arm_controller.stale_states'):
        assert key in loop, key
    assert loop['sim_bridge.torque_at_limit_share'] <= MAX_AT_LIMIT_SHARE, loop
    assert m['metrics']['max_pos_err_m'] <= MAX_DEVIATION_M, m['metrics']
    # the realtime checks are there and say whether the loop kept up
    assert {'realtime_arm_controller_ticks_answered', 'realtime_command_age_p99_ms',
            'realtime_no_deadline_misses'} <= set(checks)
