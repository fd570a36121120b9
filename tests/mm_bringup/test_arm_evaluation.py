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
