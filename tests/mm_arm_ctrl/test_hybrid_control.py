"""Continuous laws u1 (4.2), u3 (4.12), composite (4.19): hand-computed cases and invariants."""
import numpy as np
import pinocchio as pin

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.hybrid_control import (clamp_torque, composite_torque, friction_torque,
                                        joint_computed_torque, task_acceleration,
                                        task_computed_torque)

KP = np.full(6, 100.0)
KV = np.full(6, 20.0)


def test_u1_hand_case():
    """u1 = D(q̈d + Kv(q̇d − q̇) + Kp(qd − q)) + h on a diagonal D."""
    D = np.diag([2.0, 1, 1, 1, 1, 1])
    h = np.arange(6.0)
    u = joint_computed_torque(D, h, np.zeros(6), np.zeros(6), np.full(6, 0.01), np.full(6, 0.1),
                              np.ones(6), KP, KV)
    expected = np.diag(D) * (1.0 + 20 * 0.1 + 100 * 0.01) + h
    np.testing.assert_allclose(u, expected)


def test_u1_linearises_the_joint_dynamics():
    """With the true D and h, the closed loop gives q̈ = q̈d + Kv ė + Kp e ((4.3) of §4.1)."""
    kin = ArmKinematics(with_armature=True)
    q = np.array([0.1, 0.5, -2.5, 0.2, 0.7, -0.3])
    dq = np.array([0.1, -0.2, 0.3, 0.0, 0.1, 0.2])
    k = kin.compute(q, dq)
    qd = q + 0.01
    u = joint_computed_torque(k.D, k.h, q, dq, qd, dq, np.zeros(6), KP, KV)
    ddq = pin.aba(kin.model, kin.data, q, dq, u)
    np.testing.assert_allclose(ddq, KP * 0.01, atol=1e-8)


def test_u3_gives_the_commanded_task_acceleration():
    """u3 with J^# = J⁻¹ realises ẍ = ẍd + Kv e2 + Kp e1 (J̇q̇ cancelled), checked through ABA."""
    kin = ArmKinematics(with_armature=True)
    q = np.array([0.2, 0.6, -2.6, 0.4, 0.9, 0.3])
    dq = np.array([0.2, -0.1, 0.1, 0.3, -0.2, 0.1])
    k = kin.compute(q, dq)
    e1 = np.array([0.001, -0.002, 0.0, 0.01, 0.0, -0.01])
    e2 = np.zeros(6)
    a_d = np.array([0.1, 0.0, -0.1, 0.0, 0.2, 0.0])
    a = task_acceleration(a_d, e1, e2, k.dJdq, KP, KV)
    u = task_computed_torque(k.D, k.h, np.linalg.inv(k.J), a)
    ddq = pin.aba(kin.model, kin.data, q, dq, u)
    xdd = k.J @ ddq + k.dJdq
    np.testing.assert_allclose(xdd, a_d + KP * e1, atol=1e-8)


def test_composite_selects_per_block():
    """(4.19): joints with m_s2 = 1 take u1, the others u3."""
    u1, u3 = np.ones(6), np.full(6, 2.0)
    np.testing.assert_allclose(composite_torque(u1, u3, np.zeros(6)), u3)
    np.testing.assert_allclose(composite_torque(u1, u3, np.ones(6)), u1)
    np.testing.assert_allclose(composite_torque(u1, u3, np.array([0, 0, 0, 1, 1, 1.0])),
                               [2, 2, 2, 1, 1, 1])


def test_clamp_makes_torques_finite_and_bounded():
    """NaN/inf become 0, values are clipped to ±limits and the flag says so."""
    lim = np.full(6, 10.0)
    out, sat = clamp_torque(np.array([np.nan, np.inf, -50, 5, 0, -np.inf]), lim)
    assert sat and np.all(np.isfinite(out)) and np.all(np.abs(out) <= lim)
    out, sat = clamp_torque(np.full(6, 3.0), lim)
    assert not sat and np.all(out == 3.0)


def test_friction_compensation_signs():
    """Viscous on the measured velocity, Coulomb on the desired one."""
    f = friction_torque(np.array([1.0, 0, 0, 0, 0, 0]), np.array([0, -1.0, 0, 0, 0, 0]),
                        np.ones(6), np.full(6, 2.0), 0.01)
    assert f[0] == 1.0 and f[1] < -1.99 and f[2] == 0.0
