"""Joint-space replanning in Ω2 (§4.3.3): least-squares step, limits, velocity continuity."""
import numpy as np
import pytest

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.joint_replanner import JointReplanner, limit_velocity, weighted_least_squares_step
from mm_arm_ctrl.singularity import singular_conditions


def test_lsq_step_is_the_minimiser():
    """dq = w1(w1 JᵀJ + w2 I)⁻¹Jᵀdx makes the gradient of w1|dx − J dq|² + w2|dq|² vanish."""
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 6))
    dx = rng.normal(size=6)
    for w1, w2 in ((1, 1), (2, 0.5)):
        dq = weighted_least_squares_step(J, dx, w1, w2)
        grad = -2 * w1 * J.T @ (dx - J @ dq) + 2 * w2 * dq
        np.testing.assert_allclose(grad, 0.0, atol=1e-10)


def test_lsq_step_is_bounded_at_a_singular_jacobian():
    """A rank-deficient J gives a finite step with no motion along the lost direction."""
    J = np.diag([1.0, 1, 1, 1, 1, 0.0])
    dq = weighted_least_squares_step(J, np.ones(6), 1.0, 1.0)
    assert dq[5] == 0.0 and np.allclose(dq[:5], 0.5)


def test_limits_keep_direction():
    """One common factor enforces |q̇| <= v_max and |Δq̇| <= a_max dt."""
    v = limit_velocity(np.zeros(6), np.array([10.0, 5, 0, 0, 0, 0]), np.full(6, 2.0),
                       np.full(6, 100.0), 0.001)
    assert np.all(np.abs(v) <= 0.1 + 1e-12)              # acceleration bound 100 * 1 ms
    assert v[0] / v[1] == pytest.approx(2.0)
    v = limit_velocity(np.zeros(6), np.array([10.0, 5, 0, 0, 0, 0]), np.full(6, 2.0),
                       np.full(6, 1e9), 0.001)
    assert v[0] == pytest.approx(2.0) and v[1] == pytest.approx(1.0)


def test_replanner_starts_from_measured_velocity_and_tracks():
    """Velocity continuity on entry, then the reference converges to the task target while the
    limits hold every tick; it also passes the wrist singularity with bounded joint rates."""
    kin = ArmKinematics()
    q0 = np.array([0.0, 0.6, -2.9, 0.3, 0.05, 0.1])
    dq0 = np.array([0.0, 0.1, -0.1, 0.2, -0.3, 0.1])
    vmax, amax = np.full(6, 2.0), np.full(6, 6.0)
    rp = JointReplanner(kin, 1.0, 1.0, vmax, amax)
    rp.start(q0, dq0)
    np.testing.assert_allclose(rp.dq, dq0)
    p0, R0 = kin.tool_pose(q0)
    dt = 1e-3
    p_goal = p0 + np.array([0.0, 0.0, 0.05])
    prev = rp.dq.copy()
    for i in range(3000):
        q, dq, ddq = rp.step(p_goal, R0, np.zeros(6), dt)
        assert np.all(np.abs(dq) <= vmax + 1e-9)
        assert np.all(np.abs(dq - prev) <= amax * dt + 1e-9)
        prev = dq.copy()
        if i == 0:
            assert np.linalg.norm(dq - dq0) <= np.linalg.norm(amax) * dt + 1e-9
    p, R = kin.tool_pose(rp.q)
    assert np.linalg.norm(p - p_goal) < 1e-4
    assert np.all(np.isfinite(rp.q))
    assert abs(singular_conditions(rp.q)[2]) < 0.2


def test_lsq_step_about_a_prior_step_is_the_minimiser():
    """dq = (w1 JᵀJ + w2 I)⁻¹(w1 Jᵀdx + w2 dq₀) minimises w1|dx − J dq|² + w2|dq − dq₀|²."""
    rng = np.random.default_rng(1)
    J = rng.normal(size=(6, 6))
    dx, dq0 = rng.normal(size=6), rng.normal(size=6)
    dq = weighted_least_squares_step(J, dx, 2.0, 0.5, dq0)
    grad = -2 * 2.0 * J.T @ (dx - J @ dq) + 2 * 0.5 * (dq - dq0)
    np.testing.assert_allclose(grad, 0.0, atol=1e-10)


def test_step_about_velocity_keeps_a_degenerate_joints_velocity():
    """Along a lost direction the 'rest' step stops the joint, the 'velocity' step keeps it
    (minimum-acceleration regularisation); in the well-conditioned ones both follow dx."""
    J = np.diag([1.0, 1, 1, 1, 1, 0.0])
    dq0 = np.full(6, 0.01)
    rest = weighted_least_squares_step(J, np.zeros(6), 1.0, 1.0)
    vel = weighted_least_squares_step(J, np.zeros(6), 1.0, 1.0, dq0)
    assert rest[5] == 0.0 and vel[5] == pytest.approx(0.01)


def test_step_about_is_checked():
    from mm_arm_ctrl.params import ArmControllerParams, InvalidArmParameter
    with pytest.raises(ValueError):
        JointReplanner(ArmKinematics(), 1, 1, np.ones(6), np.ones(6), step_about='bogus')
    with pytest.raises(InvalidArmParameter):
        ArmControllerParams(replan_step_about='bogus')
    assert ArmControllerParams().replan_step_about == 'rest'


def test_step_returns_the_reference_at_this_tick():
    """u1 compares the reference with the state measured at the same tick: step returns
    q_r(t), q̇_r(t) (on the first step the measured state it started from) and the acceleration
    over the period, and holds q_r(t + dt) = q_r(t) + ½(q̇_r(t) + q̇_r(t + dt)) dt."""
    kin = ArmKinematics()
    q0 = np.array([0.0, 0.6, -2.9, 0.3, 0.05, 0.1])
    dq0 = np.array([0.0, 0.1, -0.1, 0.2, -0.3, 0.1])
    rp = JointReplanner(kin, 1.0, 1.0, np.full(6, 2.0), np.full(6, 6.0))
    rp.start(q0, dq0)
    p0, R0 = kin.tool_pose(q0)
    dt = 1e-3
    for i in range(3):
        q_before, dq_before = rp.q.copy(), rp.dq.copy()
        q, dq, ddq = rp.step(p0 + np.array([0.0, 0.0, 0.01]), R0, np.zeros(6), dt)
        np.testing.assert_array_equal(q, q_before)
        np.testing.assert_array_equal(dq, dq_before)
        if i == 0:
            np.testing.assert_array_equal(q, q0)
            np.testing.assert_array_equal(dq, dq0)
        np.testing.assert_allclose(rp.dq, dq + ddq * dt, atol=1e-15)
        np.testing.assert_allclose(rp.q, q + 0.5 * (dq + rp.dq) * dt, atol=1e-15)


def test_reference_on_a_moving_path_stays_on_it():
    """On a path moving at constant twist the reference started on it with the path's velocity
    stays on it (step about the velocity: no damping lag): the residual is taken at this tick (a
    residual to the next tick's target would count the path increment twice and drive the
    reference one period ahead of the path, here towards 0.1 mm)."""
    kin = ArmKinematics()
    q0 = np.array([0.0, 0.6, -2.9, 0.3, 0.6, 0.1])
    p0, R0 = kin.tool_pose(q0)
    v = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])        # 0.1 m/s up, fixed orientation
    _, _, J = kin.tool_pose_and_jacobian(q0)
    rp = JointReplanner(kin, 1.0, 1.0, np.full(6, 2.0), np.full(6, 6.0), step_about='velocity')
    rp.start(q0, np.linalg.solve(J, v))
    dt = 1e-3
    for i in range(200):
        q, dq, _ = rp.step(p0 + v[:3] * i * dt, R0, v, dt)           # the path at this tick
        p, _ = kin.tool_pose(q)
        assert np.linalg.norm(p - (p0 + v[:3] * i * dt)) < 2e-6, i   # q_r(t) is on x^d(t)
