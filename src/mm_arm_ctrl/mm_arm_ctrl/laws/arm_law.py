"""The interface of the arm's control laws: what a tick gives a law and what it gives back.

:class:`mm_arm_ctrl.controller.ArmController` does what every variant shares (the kinematics
pass, the target at the tick's time, the singular conditions (4.6) of §4.2.4, m_s1 and the
damping (4.9) of §4.3.3, friction compensation, the torque clamp, the state channels) and
composes one :class:`ArmLaw` that turns it into a torque. Each variant is one subclass that owns
the state it keeps between ticks and nothing else: the hybrid its switching values, joint-space
replanner and switch-out blend; the servo baseline its integrated joint reference. A new mode
(Ch. 5's unified-model torques, Ch. 6's force mode) is one more subclass.
"""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..arm_state import ArmKinematics, ArmTick, rotation_error
from ..hybrid_control import task_acceleration
from ..params import ArmControllerParams


@dataclass(slots=True)
class LawInput:
    """One tick's inputs to a law (read-only for the law).

    t: sim time of the joint state [s]; dt: the measured control period [s]; q, dq (6,)
    [rad, rad/s]; k: the kinematics pass at q; gammas: (γ_b, γ_i, γ_w); p_d (3,) [m], R_d (3, 3),
    v_d, a_d (6,): the path at t; m_s1 ∈ {0, 1} of (4.3) of §4.3.2; lambdas (3,): (λ_b, λ_i, λ_w)
    of (4.9) of §4.3.3.
    """

    t: float
    dt: float
    q: np.ndarray
    dq: np.ndarray
    k: ArmTick
    gammas: list
    p_d: np.ndarray
    R_d: np.ndarray
    v_d: np.ndarray
    a_d: np.ndarray
    m_s1: float
    lambdas: np.ndarray


@dataclass(slots=True)
class LawOutput:
    """A law's answer: the torque before friction compensation and clamp, and what it reports.

    u (6,) [N m]; dq_des (6,): the joint velocity [rad/s] the Coulomb compensation follows;
    e1 (6,): the task error (p^d − p, log(R^d Rᵀ)) [m, rad]; joint_level: m_s2 ≠ 0 this tick;
    switched: m7 or m8 changed this tick; cond: cond(J) where the law uses it; scale: the
    servo baseline's velocity scale; replanning: the joint-space replanner runs; ms2_max:
    max(m7, m8) while joint level is on.
    """

    u: np.ndarray
    dq_des: np.ndarray
    e1: np.ndarray
    joint_level: bool = False
    switched: bool = False
    cond: float = math.nan
    scale: float = 1.0
    replanning: bool = False
    ms2_max: float = 0.0


@dataclass(frozen=True, slots=True)
class LawGains:
    """K_Px, K_Vx (task) and K_Pq, K_Vq (joint) diagonals as arrays (6,) each."""

    kp_task: np.ndarray
    kv_task: np.ndarray
    kp_joint: np.ndarray
    kv_joint: np.ndarray

    @classmethod
    def from_params(cls, p: ArmControllerParams) -> 'LawGains':
        return cls(np.asarray(p.kp_task), np.asarray(p.kv_task), np.asarray(p.kp_joint),
                   np.asarray(p.kv_joint))


class ArmLaw(abc.ABC):
    """One control variant of the arm. Subclasses name their ``variant`` (the parameter value).

    Args:
        params: validated :class:`ArmControllerParams`.
        kin: the controller's :class:`ArmKinematics` (for laws that evaluate other joint
            configurations than the measured one).
    """

    variant: ClassVar[str]
    #: switching values m7, m8 of (4.17)–(4.18) of §4.3.3 (0 for laws that never switch)
    m7: float = 0.0
    m8: float = 0.0

    def __init__(self, params: ArmControllerParams, kin: ArmKinematics):
        self.kin = kin
        self.set_params(params)

    def set_params(self, params: ArmControllerParams) -> None:
        """Take a new parameter snapshot (same variant); the law's state is kept."""
        self.params = params
        self.gains = LawGains.from_params(params)

    @abc.abstractmethod
    def update(self, x: LawInput) -> LawOutput:
        """The torque for this tick; advances the law's own state by the period x.dt."""

    def hold(self) -> None:
        """The controller holds position (no usable target): drop the tracking state."""


def task_error(k: ArmTick, p_ref: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """e_x1 = (p^r − p, log(R^r Rᵀ)) [m, rad], shape (6,)."""
    return np.concatenate([p_ref - k.p, rotation_error(R_ref, k.R)])


def task_feedback(k: ArmTick, p_ref: np.ndarray, R_ref: np.ndarray, v_ref: np.ndarray,
                  a_ref: np.ndarray, kp: np.ndarray, kv: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(e_x1, ẍ^r − J̇q̇ + K_Vx e_x2 + K_Px e_x1): the task error and the bracket of (4.12) of
    §4.3.3 for the reference (p^r, R^r, ẋ^r, ẍ^r), each (6,)."""
    e1 = task_error(k, p_ref, R_ref)
    return e1, task_acceleration(a_ref, e1, v_ref - k.twist, k.dJdq, kp, kv)
