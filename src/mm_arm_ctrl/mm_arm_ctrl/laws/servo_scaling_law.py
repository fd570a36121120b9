"""The ``servo_scaling`` baseline: MoveIt-Servo-style velocity scaling by the condition number.

The commanded task velocity (the path's feed-forward plus position feedback on the integrated
reference) is mapped to joint velocities with the pseudo-inverse of J at the reference and scaled
by :func:`mm_arm_ctrl.baselines.servo_velocity_scale` (linearly from cond(J) = 17 to 0 at 30 when
the motion approaches the singularity, hard stop beyond; moving away is not scaled), then limited
in velocity and acceleration and integrated over the measured period. The integrated joint
reference is tracked by u1 (4.2) of §4.1, the way Servo feeds a joint controller.
"""
from __future__ import annotations

import numpy as np

from ..arm_state import ArmKinematics, rotation_error
from ..baselines import condition_number, servo_velocity_scale
from ..hybrid_control import joint_computed_torque
from ..joint_replanner import limit_velocity
from ..params import ArmControllerParams
from .arm_law import ArmLaw, LawInput, LawOutput, task_error

#: look-ahead along the commanded joint velocity that tells approaching from leaving [s]
TREND_HORIZON_S = 0.01


class ServoScalingLaw(ArmLaw):
    """Servo-style scaling (``variant: servo_scaling``): owns the integrated joint reference
    (q_s, q̇_s), which starts at the measured state."""

    variant = 'servo_scaling'

    def __init__(self, params: ArmControllerParams, kin: ArmKinematics):
        self._q: np.ndarray | None = None
        self._dq = np.zeros(6)
        super().__init__(params, kin)

    @property
    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(q_s [rad], q̇_s [rad/s]) for the next tick, None before the first update."""
        return None if self._q is None else (self._q, self._dq)

    def hold(self) -> None:
        self._q = None

    def update(self, x: LawInput) -> LawOutput:
        e1 = task_error(x.k, x.p_d, x.R_d)
        if self._q is None:
            self._q = x.q.copy()
            self._dq = x.dq.copy()
        v, ddq, cond, scale = self._reference_step(x)
        self._q = self._q + 0.5 * (self._dq + v) * x.dt
        self._dq = v
        g = self.gains
        # x.k belongs to the measured q (the reference's kinematics used the model's data again)
        u = joint_computed_torque(x.k.D, x.k.h, x.q, x.dq, self._q, v, ddq, g.kp_joint,
                                  g.kv_joint)
        return LawOutput(u, v, e1, cond=cond, scale=scale)

    def _reference_step(self, x: LawInput) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(q̇_s(t + dt), q̈_s, cond(J(q_s)), scale) for the path at this tick."""
        p = self.params
        qs = self._q
        ps, Rs, Js = self.kin.tool_pose_and_jacobian(qs)
        v_cmd = x.v_d.copy()
        v_cmd += p.servo_position_gain_per_s * np.concatenate([x.p_d - ps,
                                                               rotation_error(x.R_d, Rs)])
        dq_cmd = np.linalg.pinv(Js, rcond=1e-9) @ v_cmd
        cond = condition_number(Js)
        _, _, Jn = self.kin.tool_pose_and_jacobian(qs + dq_cmd * TREND_HORIZON_S)
        scale = servo_velocity_scale(cond, condition_number(Jn), p.servo_lower_condition,
                                     p.servo_hard_stop_condition)
        v = limit_velocity(self._dq, scale * dq_cmd, np.asarray(p.max_joint_vel_rps),
                           np.asarray(p.max_joint_acc_rps2), x.dt)
        return v, (v - self._dq) / x.dt, cond, scale
