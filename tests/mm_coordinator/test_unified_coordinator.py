"""One coordinator tick (mm_coordinator.unified_coordinator): the measured EE through the unified
FK, the chase reference of (5.6) of §5.3.2 at the start reach, r and the base target with its
feed-forward, and use_base false (r = 0, the base holds)."""
import math

import numpy as np
import pytest

from mm_common import puma560 as PM
from mm_common.mobile_manipulator import unified_forward_kinematics
from mm_coordinator.coordination import CoordinationParams, RCase
from mm_coordinator.motion_reference import MotionReferenceParams
from mm_coordinator.unified_coordinator import UnifiedCoordinator, measured_tool_pose
from mm_coordinator.world_tasks import GoalSequenceTask

Q0 = np.array([0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415])      # Ω0, reach 0.7 m
DOWN = np.diag([1.0, -1.0, -1.0])
ARM = PM.Puma560.create()


def _coordinator(q, base_pose, goal, use_base=True, params=CoordinationParams()):
    ee, _ = measured_tool_pose(ARM, q, base_pose)
    task = GoalSequenceTask(np.vstack([ee, goal]), DOWN,
                            MotionReferenceParams(0.2, 0.2, 0.005), 1.0, 0.2)
    return UnifiedCoordinator(task, params, ARM, use_base), ee


def test_measured_ee_is_the_unified_fk():
    """The tick's EE is y = y_b' + y_m'(q') of the measured q and base pose."""
    base = np.array([1.0, -0.5, 0.7])
    c, _ = _coordinator(Q0, base, [3.0, 0.0, 0.8])
    out = c.tick(0.0, Q0, np.zeros(6), base)
    np.testing.assert_allclose(out.ee, unified_forward_kinematics(ARM, Q0, base)[0], atol=1e-12)
    assert out.ratio == pytest.approx(PM.manipulability_ratio(PM.singular_conditions(Q0)))


def test_chase_reference_keeps_the_start_reach():
    """p^d = p + (c − ρ û) − x_b: r (p^d − p) moves the base to the point at the start reach ρ
    from the chase point c, along the EE's bearing; with the base there, p^d = p."""
    c, _ = _coordinator(Q0, np.zeros(3), [3.0, 0.0, 0.8])
    ee_xy, base_xy = np.array([0.7, 0.0]), np.zeros(2)
    np.testing.assert_allclose(c.chase_reference(ee_xy, base_xy, ee_xy), ee_xy, atol=1e-12)
    assert c.reach_m == pytest.approx(0.7)
    ref = c.chase_reference(ee_xy, base_xy, np.array([1.7, 0.0]))
    np.testing.assert_allclose(ref - ee_xy, [1.0, 0.0], atol=1e-12)
    ref = c.chase_reference(np.array([0.0, 0.7]), base_xy, np.array([0.0, 1.2]))
    np.testing.assert_allclose(ref, [0.0, 1.2], atol=1e-12)


def test_rescue_moves_the_base_reference_with_the_ee_feed_forward():
    """Near the boundary singularity (|γ_b| ≤ γ_min, not rising) r = α2; the base target is
    x_b + r (p^d − p) and its feed-forward r ṗ_d, θ̇_b^d = 0."""
    q = Q0.copy()
    q[2] = -math.pi / 2 - 0.5                 # γ_b = d4 c3 + a3 s3 small: stretched arm
    gam = PM.singular_conditions(q)
    prm = CoordinationParams(gamma_min_b=max(0.25, abs(gam[0]) + 0.01))
    c, _ = _coordinator(q, np.zeros(3), [3.0, 0.0, 0.8], params=prm)
    for k in range(200):                      # run s up to cruise
        out = c.tick(0.01 * k, q, np.zeros(6), np.zeros(3))
    assert out.case is RCase.RESCUE and out.r == prm.alpha2
    np.testing.assert_allclose(out.base_twist, [prm.alpha2 * out.task.twist[0],
                                                prm.alpha2 * out.task.twist[1], 0.0])
    ref_xy = c.chase_reference(out.ee[:2], np.zeros(2), out.task.chase_xy)
    np.testing.assert_allclose(out.base_pose[:2], prm.alpha2 * (ref_xy - out.ee[:2]), atol=1e-12)


def test_use_base_false_holds_the_base():
    """With use_base false r = 0 (HOLD) and the base target is the measured pose, still."""
    base = np.array([0.2, 0.1, -0.3])
    c, _ = _coordinator(Q0, base, [3.0, 0.0, 0.8], use_base=False)
    for k in range(100):
        out = c.tick(0.01 * k, Q0, np.zeros(6), base)
    assert out.r == 0.0 and out.case is RCase.HOLD
    np.testing.assert_allclose(out.base_pose, base)
    np.testing.assert_allclose(out.base_twist, 0.0)
