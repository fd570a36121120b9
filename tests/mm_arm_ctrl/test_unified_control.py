"""The arm's unified mode (mm_arm_ctrl.unified_control): the target seen from the moving arm
base, the combination rule (unified torque in Ω0, the hybrid's elsewhere, hold without inputs),
and the unified torque against the 9-DOF model's (5.1) of §5.3.1."""
import math

import numpy as np
import pytest

from mm_arm_ctrl.controller import TaskTarget
from mm_arm_ctrl.params import ArmControllerParams
from mm_arm_ctrl.unified_control import (LAW_HOLD, LAW_HYBRID, LAW_UNIFIED, BaseMotion, BaseTarget,
                                         UnifiedArmController, arm_base_pose, oat_reference,
                                         target_in_arm_base)
from mm_common import puma560 as PM
from mm_common.frames import rot_z
from mm_common.mobile_manipulator import (MobileManipulator, MobileManipulatorParams,
                                          matrix_from_oat, oat_rate_matrix, tracking_law,
                                          unified_forward_kinematics)

Q0 = np.array([0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415])   # mm_multi_task's start (Ω0)
DOWN = np.diag([1.0, -1.0, -1.0])
PARAMS = ArmControllerParams(mode='unified', base_kp_per_s2=8.0, base_kv_per_s=4.0)


def _controller(params=PARAMS):
    return UnifiedArmController(params, 160.0, 7.2)


def _world_target(q, pose, t, offset=(0.01, 0.0, 0.0), v=(0.05, 0.0, 0.0)):
    arm = PM.Puma560.create(PARAMS.tool_offset_m)
    p, _ = unified_forward_kinematics(arm, q, pose)
    return TaskTarget(t, p + np.array(offset), DOWN, np.array([*v, 0.0, 0.0, 0.0]), np.zeros(6))


def test_target_in_arm_base_matches_finite_differences():
    """Position, orientation and twist of a moving world target seen from a moving, turning arm
    base: p_rel = R_abᵀ(p − o_ab), and its twist equals the time derivative of the relative
    pose (central differences, 1e-6)."""
    base0, bt = np.array([0.3, -0.2, 0.4]), np.array([0.2, -0.1, 0.5])
    p0, v = np.array([1.0, 0.4, 0.8]), np.array([0.1, 0.05, -0.02, 0.0, 0.0, 0.3])
    R0 = rot_z(0.2) @ DOWN

    def rel(t):
        pose = base0 + bt * t
        R = rot_z(v[5] * t) @ R0
        return target_in_arm_base(p0 + v[:3] * t, R, v, np.zeros(6), pose, bt, t)

    r = rel(0.0)
    o, R_ab = arm_base_pose(base0)
    np.testing.assert_allclose(r.p, R_ab.T @ (p0 - o), atol=1e-12)
    np.testing.assert_allclose(r.R, R_ab.T @ R0, atol=1e-12)
    h = 1e-5
    a, b = rel(-h), rel(h)
    np.testing.assert_allclose(r.v[:3], (b.p - a.p) / (2 * h), atol=1e-6)
    W = (b.R @ a.R.T - a.R @ b.R.T) / (4 * h)          # skew(ω) of the relative rotation
    np.testing.assert_allclose(r.v[3:], [W[2, 1], W[0, 2], W[1, 0]], atol=1e-6)


def test_oat_reference_rates():
    """The reference's (Ȯ, Ȧ, Ṫ) satisfy ω = E (Ȯ, Ȧ, Ṫ); a fixed orientation gives zeros."""
    R = matrix_from_oat([0.3, -0.4, 2.0])
    w = np.array([0.1, -0.2, 0.3])
    oat, doat, ddoat = oat_reference(R, w, np.zeros(3))
    np.testing.assert_allclose(oat_rate_matrix(oat) @ doat, w, atol=1e-12)
    _, d0, dd0 = oat_reference(R, np.zeros(3), np.zeros(3))
    assert not d0.any() and not dd0.any()


def test_omega0_commands_the_unified_torque_of_the_9dof_model():
    """In Ω0 the law is LAW_UNIFIED and the torque is the arm rows of M J_x⁻¹(u − J̇_x ṗ) + h
    (computed here from the 9-DOF model's state) plus friction compensation, clamped."""
    ctl = _controller()
    q, dq = Q0, np.array([0.05, -0.02, 0.03, 0.0, 0.01, 0.02])
    pose, tw = np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.0, 0.05])
    t = 1.0
    tg = _world_target(q, pose, t)
    bt = BaseTarget(t, pose + np.array([0.05, 0.0, 0.0]), np.array([0.02, 0.0, 0.0]))
    tau = ctl.tick(t, q, dq, BaseMotion(t, pose, tw), tg, bt)
    assert ctl.law == LAW_UNIFIED
    mm = MobileManipulator(MobileManipulatorParams(160.0, 7.2, payload_mass_kg=0.3,
                                                   payload_com_m=0.082))
    st = mm.state(np.concatenate([q, pose]), np.concatenate([dq, tw]))
    from mm_common.mobile_manipulator import oat_from_matrix
    x_d = np.concatenate([tg.p, oat_from_matrix(DOWN), bt.pose])
    dx_d = np.concatenate([tg.v[:3], np.zeros(3), bt.twist])
    kp, kv = ctl.gains()
    u = tracking_law(x_d, dx_d, np.zeros(9), st.x, st.dx, kp, kv)
    tau9 = mm.linearising_torque(st, u)
    dq_des = np.linalg.solve(st.J_x, dx_d)[:6]
    expected = np.clip(ctl.core.friction_compensation(tau9[:6], dq, dq_des), -ctl.core.limits,
                       ctl.core.limits)
    np.testing.assert_allclose(tau, expected, atol=1e-9)
    np.testing.assert_allclose(ctl.state[5:8], u[6:9], atol=1e-12)


def test_outside_omega0_the_hybrid_torque_is_commanded():
    """Near the wrist singularity (|γ_w| < β_w: Ω1 ∪ Ω2) the law is LAW_HYBRID and the torque
    is the Ch. 4 controller's on the target seen from the arm base."""
    q = Q0.copy()
    q[4] = -0.05                                   # |γ_w| = |s5| = 0.05 < β_w = 0.15
    pose, tw, t = np.zeros(3), np.zeros(3), 1.0
    tg = _world_target(q, pose, t, offset=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0))
    ctl = _controller()
    tau = ctl.tick(t, q, np.zeros(6), BaseMotion(t, pose, tw), tg, None)
    assert ctl.law == LAW_HYBRID
    ref = _controller()
    rel = target_in_arm_base(tg.p, tg.R, tg.v, tg.a, pose, tw, t)
    np.testing.assert_allclose(tau, ref.core.tick(t, q, np.zeros(6), rel, True), atol=1e-12)
    assert math.isnan(ctl.state[5])                # no u without the unified law


@pytest.mark.parametrize('case', ['no_base', 'no_target', 'stale', 'nan_base', 'nan_target'])
def test_missing_or_bad_inputs_hold(case):
    """No /odom, no or stale target, non-finite base or target: LAW_HOLD, finite torques
    within the limits."""
    t = 1.0
    base = BaseMotion(t, np.zeros(3), np.zeros(3))
    tg = _world_target(Q0, np.zeros(3), t)
    fresh = True
    if case == 'no_base':
        base = None
    elif case == 'no_target':
        tg = None
    elif case == 'stale':
        fresh = False
    elif case == 'nan_base':
        base = BaseMotion(t, np.array([np.nan, 0.0, 0.0]), np.zeros(3))
    else:
        tg.p = np.full(3, np.nan)
    ctl = _controller()
    tau = ctl.tick(t, Q0, np.zeros(6), base, tg, None, fresh)
    assert ctl.law == LAW_HOLD
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= ctl.core.limits)


def test_no_base_target_holds_the_measured_base():
    """Without /base_target the base rows of u only damp the measured base velocity:
    u_b = −K_v ẋ_b."""
    t, pose, tw = 1.0, np.array([0.5, 0.1, 0.2]), np.array([0.1, -0.05, 0.02])
    ctl = _controller()
    ctl.tick(t, Q0, np.zeros(6), BaseMotion(t, pose, tw), _world_target(Q0, pose, t), None)
    assert ctl.law == LAW_UNIFIED
    kp, kv = ctl.gains()
    np.testing.assert_allclose(ctl.state[5:8], -kv[6:] * tw, atol=1e-12)


@pytest.mark.parametrize('use_measured', [True, False])
def test_measured_base_acceleration_replaces_u_b_in_the_torque(use_measured):
    """With use_measured_base_accel the base rows of p̈ are the measured base acceleration (the
    EE rows still solve ẍ = u for it); without, u_b as (5.1) of §5.3.1 prints it."""
    import dataclasses
    params = dataclasses.replace(PARAMS, use_measured_base_accel=use_measured,
                                 use_friction_compensation=False)
    t, q, dq = 1.0, Q0, np.array([0.05, -0.02, 0.03, 0.0, 0.01, 0.02])
    pose, tw, acc = np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.0, 0.05]), np.array([-0.8, 0.3, 0.5])
    tg = _world_target(q, pose, t)
    bt = BaseTarget(t, pose + np.array([0.05, 0.0, 0.0]), np.zeros(3))
    ctl = _controller(params)
    tau = ctl.tick(t, q, dq, BaseMotion(t, pose, tw, acc), tg, bt)
    assert ctl.law == LAW_UNIFIED
    mm = MobileManipulator(MobileManipulatorParams(160.0, 7.2, payload_mass_kg=0.3,
                                                   payload_com_m=0.082))
    st = mm.state(np.concatenate([q, pose]), np.concatenate([dq, tw]))
    from mm_common.mobile_manipulator import oat_from_matrix
    x_d = np.concatenate([tg.p, oat_from_matrix(DOWN), bt.pose])
    dx_d = np.concatenate([tg.v[:3], np.zeros(3), bt.twist])
    kp, kv = ctl.gains()
    u = tracking_law(x_d, dx_d, np.zeros(9), st.x, st.dx, kp, kv)
    ddp_b = acc if use_measured else u[6:]
    J_A, J_B = st.J_x[:6, :6], st.J_x[:6, 6:]
    ddq = np.linalg.solve(J_A, u[:6] - st.dJx_dp[:6] - J_B @ ddp_b)
    expected = (st.M @ np.concatenate([ddq, ddp_b]) + st.h)[:6]
    np.testing.assert_allclose(tau, np.clip(expected, -ctl.core.limits, ctl.core.limits),
                               atol=1e-9)
