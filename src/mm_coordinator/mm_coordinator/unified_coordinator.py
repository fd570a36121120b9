"""One tick of the Ch. 5 coordinator (Fig. 5.2), ROS-free: measured state in, references out.

From the measured arm joints (q, q̇) and base (pose, world twist):

1. the tool point y = y_b' + y_m'(q') ((5.1)–(5.2) of §5.2.1,
   :func:`mm_common.mobile_manipulator.unified_forward_kinematics`) in ``odom``;
2. the task (:mod:`mm_coordinator.world_tasks`) gives the EE reference, (s, ṡ, s̈) and the point
   p^d the base helps towards;
3. the r rule (completed, :func:`mm_coordinator.coordination.r_rule`) from Γ(q) and its measured
   trend; the base reference (5.6) of §5.3.2, x_b^d = x_b + r (p^d − p) (heading towards the EE),
   with the feed-forward ẋ_b^d = r ṗ_d (the EE reference's velocity, shared by r) and θ̇_b^d = 0.
   With ``use_base`` false r stays 0: the base reference is the measured pose (the base holds).

The EE reference p^d the base helps towards (the caller's choice in (5.6)) is the task's chase
point c (a point ahead along the goal segment, or the teleop target) carried to where it puts
the base at the reach ρ the EE had from the base centre at the start:

    p^d = p + (c − ρ û) − (x_b, y_b),   û = (p − x_b) / |p − x_b| (horizontal),

so r (p^d − p) = r (c − ρ û − x_b): with r > 0 the base moves to keep the chase point at reach ρ
along its bearing, which pulls a stretched arm back and never drives the base past the EE (with
p^d = c alone the base keeps following the path even after it has overtaken the EE).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from mm_common import puma560 as PM
from mm_common.mobile_manipulator import unified_forward_kinematics

from .coordination import Coordination, CoordinationParams, RCase
from .teleop import JoyInput
from .world_tasks import TaskSample, WorldTask


@dataclasses.dataclass(frozen=True)
class CoordinatorOutput:
    """One tick's references and the state to report.

    Attributes:
        task: the EE reference and motion reference (:class:`TaskSample`).
        base_pose (3,): (x_b^d [m], y_b^d [m], θ_b^d [rad]); base_twist (3,): its feed-forward
            in ``odom`` [m/s, m/s, rad/s].
        r, case: the r rule's value and case; gammas (3,), ratio: Γ(q) and |det J_w| / max.
        ee (3,): the measured tool point in ``odom`` [m].
    """

    task: TaskSample
    base_pose: np.ndarray
    base_twist: np.ndarray
    r: float
    case: RCase
    gammas: np.ndarray
    ratio: float
    ee: np.ndarray


def measured_tool_pose(arm: PM.Puma560, q, base_pose) -> tuple[np.ndarray, np.ndarray]:
    """(p (3,) [m], R (3, 3)) of the tool in ``odom`` from q and the base pose (x_b, y_b, θ_b)."""
    return unified_forward_kinematics(arm, np.asarray(q, float), base_pose)


class UnifiedCoordinator:
    """Composes a world task with the coordination (module docstring).

    Args:
        task: the EE task; params: the r rule; arm: the PUMA (its tool offset); use_base: r rule
            on (else r = 0).
    """

    def __init__(self, task: WorldTask, params: CoordinationParams, arm: PM.Puma560,
                 use_base: bool = True):
        self.task = task
        self.coordination = Coordination(params)
        self.arm = arm
        self.use_base = bool(use_base)
        self.reach_m: float | None = None

    def chase_reference(self, ee_xy, base_xy, chase_xy) -> np.ndarray:
        """p^d of (5.6) of §5.3.2 for the chase point (module docstring), (2,) [m]."""
        d = np.asarray(ee_xy, float) - np.asarray(base_xy, float)
        n = float(np.linalg.norm(d))
        if self.reach_m is None:
            self.reach_m = n
        u = d / n if n > 1e-9 else np.zeros(2)
        return np.asarray(ee_xy, float) + np.asarray(chase_xy, float) - self.reach_m * u \
            - np.asarray(base_xy, float)

    def tick(self, t: float, q, dq, base_pose, joy: JoyInput | None = None) -> CoordinatorOutput:
        """References at sim time t [s] for the measured q, q̇ (6,) and base pose (3,)."""
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        base_pose = np.asarray(base_pose, float)
        ee, _ = measured_tool_pose(self.arm, q, base_pose)
        gammas = PM.singular_conditions(q)
        ratio = PM.manipulability_ratio(gammas)
        smp = self.task.update(t, ee, ratio, joy, float(base_pose[2]))
        if self.use_base:
            ref_xy = self.chase_reference(ee[:2], base_pose[:2], smp.chase_xy)
            base_d = self.coordination.update(q, dq, base_pose, ee[:2], ref_xy)
        else:
            self.coordination.r, self.coordination.case = 0.0, RCase.HOLD
            base_d = base_pose.copy()
        r = self.coordination.r
        base_twist = np.array([r * smp.twist[0], r * smp.twist[1], 0.0])
        return CoordinatorOutput(smp, base_d, base_twist, r, self.coordination.case, gammas,
                                 ratio, ee)
