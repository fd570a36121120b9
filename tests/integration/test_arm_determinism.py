"""Two lockstep runs of one arm scenario with one seed give identical joint trajectories, torque
commands and metrics: the coordinator's target is a lockstep input of the bridge
(``lockstep_inputs: [arm_effort, ee_target]``) and the arm controller uses the newest target
stamped strictly before each joint state, whatever the arrival order (docs/mm_arm_ctrl.md)."""
import json

import numpy as np
import pytest

from bringup_helpers import run_scenario

pytestmark = pytest.mark.integration

TOPICS = ('/joint_states', '/arm_effort_controller/commands', '/ee_target')


def _series(mcap_path):
    """{topic: (stamps or indices, values)} of the compared topics, in recording order."""
    from mcap_ros2.reader import read_ros2_messages
    out = {t: [] for t in TOPICS}
    for m in read_ros2_messages(str(mcap_path), topics=list(TOPICS)):
        msg = m.ros_msg
        if m.channel.topic == '/joint_states':
            out['/joint_states'].append((msg.header.stamp.sec, msg.header.stamp.nanosec,
                                         *msg.position, *msg.velocity))
        elif m.channel.topic == '/ee_target':
            p, o = msg.pose.position, msg.pose.orientation
            out['/ee_target'].append((msg.header.stamp.sec, msg.header.stamp.nanosec,
                                      p.x, p.y, p.z, o.x, o.y, o.z, o.w))
        else:
            out[m.channel.topic].append(tuple(msg.data))
    return {k: np.array(v) for k, v in out.items()}


def _run(tmp_path, name, args):
    out = tmp_path / name
    p = run_scenario(['run', *args, '--out', str(out), '--no-progress'], timeout=400)
    assert (out / 'metrics.json').exists(), p.stdout + p.stderr
    return out


@pytest.mark.parametrize('variant', ['dls'])
def test_two_lockstep_arm_runs_are_identical(tmp_path, variant):
    """arm_wrist through the wrist singularity (2.5 s of sim time, the crossing at ~1.9 s), dls
    (the variant whose results used to vary with the coordinator's timing), run twice."""
    args = ['arm_wrist', '--variant', variant, '--duration', '2.5']
    a, b = _run(tmp_path, 'a', args), _run(tmp_path, 'b', args)
    sa, sb = _series(a / 'run.mcap'), _series(b / 'run.mcap')
    for topic in TOPICS:
        assert sa[topic].shape == sb[topic].shape, topic
        assert sa[topic].shape[0] > 100, topic
        assert np.array_equal(sa[topic], sb[topic]), \
            f'{topic}: first difference at row {np.argmax((sa[topic] != sb[topic]).any(axis=1))}'
    ma = json.loads((a / 'metrics.json').read_text())
    mb = json.loads((b / 'metrics.json').read_text())
    assert ma['deadline_misses'] == mb['deadline_misses'] == 0
    assert ma['checks'] and {k: v.get('value') for k, v in ma['checks'].items()} == \
        {k: v.get('value') for k, v in mb['checks'].items()}
    # the numbers the comparison with the hybrid reads repeat to the bit as well (the passage
    # torques are paired with their joint states by stamp, not by the recorder's log time)
    for key in ('max_pos_err_passage_m', 'peak_nongravity_torque_passage_nm',
                'peak_torque_passage_nm', 'rms_nongravity_torque_passage_nm'):
        assert ma['metrics'][key] == mb['metrics'][key], key
    # 2.5 s is shorter than the path (3.3 s): the run says so instead of "completing" it
    assert ma['checks']['path_finished_in_run']['ok'] is False
    assert 'path_finished_in_run' in ma['failed_checks']
