"""The arm evaluation pairs each applied torque with the joint state it was computed from."""
import numpy as np

from mm_bringup.evaluation.arm import _applied_torques


def test_effort_at_k_goes_with_the_state_at_k_minus_1():
    """/joint_states' effort at step k is the torque applied over the step before it: the
    pairs are (t_{k-1}, q_{k-1}, effort_k), whatever the command topic's log times say."""
    t = np.arange(5) * 1e-3
    q = np.arange(30.0).reshape(5, 6)
    effort = 100.0 + q                    # effort_k, distinguishable from q
    tc = t + 1e-3                         # commands logged one step late (the racy log time)
    tau = np.zeros((5, 6))
    ta, qa, taua = _applied_torques(t, q, effort, tc, tau)
    np.testing.assert_array_equal(ta, t[:-1])
    np.testing.assert_array_equal(qa, q[:-1])
    np.testing.assert_array_equal(taua, effort[1:])


def test_without_efforts_commands_go_with_the_nearest_state():
    t = np.arange(5) * 1e-3
    q = np.arange(30.0).reshape(5, 6)
    tc = np.array([0.0011, 0.0029])
    tau = np.ones((2, 6))
    ta, qa, taua = _applied_torques(t, q, np.zeros((5, 0)), tc, tau)
    np.testing.assert_array_equal(ta, tc)
    np.testing.assert_array_equal(qa, q[[1, 3]])
    np.testing.assert_array_equal(taua, tau)


def _dls_baseline(final_err_m, finished=True, err_m=1e-3, tau_nm=30.0):
    from mm_bringup.evaluation.api import Baseline
    return Baseline('dls', {
        'metrics': {'max_pos_err_passage_m': err_m, 'peak_nongravity_torque_passage_nm': tau_nm,
                    'final_pos_err_m': final_err_m},
        'checks': {'path_finished_in_run': {'ok': finished}}})


class _Run:
    def __init__(self, baseline, plots_dir='.'):
        self.baseline = baseline
        self.plots_dir = str(plots_dir)


def _hybrid_eval(err_m, tau_nm):
    from mm_bringup.evaluation.api import Evaluation
    ev = Evaluation()
    ev.metrics.update(max_pos_err_passage_m=err_m, peak_nongravity_torque_passage_nm=tau_nm,
                      final_pos_err_m=1e-5)
    return ev


def test_dls_comparison_is_a_check_only_where_dls_does_not_complete():
    """dls completes (final error within the limit, path finished): the hybrid being higher is
    reported (Evaluation.reported), not a check. dls misses the end, or does not
    finish the path in the run: the two comparisons are checks, and a higher hybrid fails them."""
    from mm_bringup.evaluation.arm import _compare_with_dls
    for case, final, finished, gated in (('completes', 0.001, True, False),
                                         ('misses_end', 0.2, True, True),
                                         ('not_finished', 0.001, False, True)):
        ev = _hybrid_eval(2e-3, 35.0)          # above dls on both
        _compare_with_dls(_Run(_dls_baseline(final, finished)), ev, 0.005)
        side = ev.metrics['comparison_with_dls']
        assert side['dls_completes_path'] is (not gated), case
        names = {'lower_passage_error_than_dls', 'lower_peak_torque_than_dls'}
        judged, other = (ev.checks, ev.reported) if gated else (ev.reported, ev.checks)
        assert set(judged) == names and not names & set(other), case
        assert not any(judged[n].ok for n in names), case      # higher on both, either way
    ev = _hybrid_eval(0.5e-3, 20.0)
    _compare_with_dls(_Run(_dls_baseline(0.2)), ev, 0.005)
    assert ev.checks['lower_passage_error_than_dls'].ok
    assert ev.checks['lower_peak_torque_than_dls'].ok


def test_dls_comparison_reads_only_the_baseline_it_is_given(tmp_path):
    """No baseline handed over (a single-variant run): no comparison, even with a dls run's
    metrics.json next to the run directory (a stale run); a baseline of another variant is not
    taken for dls either."""
    import json
    from mm_bringup.evaluation.api import Baseline
    from mm_bringup.evaluation.arm import _compare_with_dls
    (tmp_path / 'dls').mkdir()
    (tmp_path / 'dls' / 'metrics.json').write_text(json.dumps(_dls_baseline(0.2).metrics))
    plots = tmp_path / 'hybrid' / 'plots'
    plots.mkdir(parents=True)
    for baseline in (None, Baseline('task_inverse', _dls_baseline(0.2).metrics)):
        ev = _hybrid_eval(2e-3, 35.0)
        _compare_with_dls(_Run(baseline, plots), ev, 0.005)
        assert ev.metrics['comparison_with_dls'].startswith('no dls run in this invocation')
        assert not ev.checks and not ev.reported


class _Recorded:
    """RunData's messages() over a list of (stamp, message) per topic."""

    def __init__(self, topics):
        self._topics = topics

    def messages(self, topic):
        return list(self._topics.get(topic, []))


def test_injected_samples_are_skipped_and_the_bridge_samples_kept():
    """A fault scenario's recording: the bridge's joint states and the coordinator's targets
    interleaved with every malformed message the runner injects (mm_bringup.faults). The
    evaluation keeps exactly the valid ones, in order, and counts the others."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState
    from mm_bringup.evaluation.arm import (joint_states_of_bridge, valid_target_twists,
                                           valid_targets)
    from mm_bringup.faults import DEFECTS, TOPIC_TYPES, malformed_message
    from mm_common.topics import ARM_JOINT_NAMES
    js, poses, twists = [], [], []
    for k in range(20):
        t = k * 1e-3
        m = JointState(name=list(ARM_JOINT_NAMES), position=[0.1 * k] * 6, velocity=[0.0] * 6,
                       effort=[float(k)] * 6)
        js.append((t, m))
        p = PoseStamped()
        p.header.frame_id = 'arm_base'
        p.pose.position.x, p.pose.orientation.w = 0.5, 1.0
        poses.append((t, p))
        tw = TwistStamped()
        tw.header.frame_id = 'arm_base'
        tw.twist.linear.z = 0.2
        twists.append((t, tw))
        for topic, out in (('/joint_states', js), ('/ee_target', poses),
                           ('/ee_target/twist', twists)):
            typ = TOPIC_TYPES[topic]
            defect = DEFECTS[typ][k % len(DEFECTS[typ])]
            out.append((t, malformed_message(typ, defect, Time(), 'arm_base')))
    run = _Recorded({'/joint_states': js, '/ee_target': poses, '/ee_target/twist': twists})
    t, q, dq, e, skipped = joint_states_of_bridge(run)
    assert skipped == 20 and t.size == 20
    np.testing.assert_allclose(q[:, 0], 0.1 * np.arange(20))
    np.testing.assert_allclose(e[:, 0], np.arange(20.0))
    tt, pt, qt, skipped = valid_targets(run)
    assert skipped == 20 and tt.size == 20 and np.all(pt[:, 0] == 0.5)
    tw_t, tw, skipped = valid_target_twists(run)
    assert skipped == 20 and tw_t.size == 20 and np.all(tw[:, 2] == 0.2)
