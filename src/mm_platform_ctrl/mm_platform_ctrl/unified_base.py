"""The platform's ``unified`` mode (Ch. 5): the base rows of u on a velocity-commanded base.

ROS-free. The unified law (5.4) of §5.3.1 asks the base for ẍ_b = u_b,

    u_b = ẍ_b^d + K_v (ẋ_b^d − ẋ_b) + K_p (x_b^d − x_b),   x_b = (x_b, y_b, θ_b) in ``odom``,

the base rows of :func:`mm_common.mobile_manipulator.tracking_law` (θ error wrapped), with the
base target (5.6) of §5.3.2 from the coordinator (ẍ_b^d = 0) and the same gains as the arm's
unified mode, which assumes this acceleration in its torques (5.1) of §5.3.1. A real base takes
velocity commands, so u_b is realised by integration:

    v_ref ← v_ref + u_b Δt,   then   |v_ref − ẋ_b| ≤ ``max_velocity_lead_mps`` (per axis,
    ``max_yaw_rate_lead_radps`` for θ),

Δt the measured /odom period; /cmd_vel = R(θ_b)ᵀ v_ref in ``base_link`` (linear.x, linear.y,
angular.z), limited to the speed limits. The base's own velocity loop then tracks v_ref. The
clamp to the measured velocity is the anti-windup: a blocked base (ẋ_b = 0) keeps v_ref within
the lead of rest instead of integrating u_b, and starts from there when released. The feedback
on the base target is inside u_b (K_p, K_v). No target (or a stale one): u_b = −K_v ẋ_b, the
base brakes to rest.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from mm_common.errors import InvalidParameter
from mm_common.frames import rot_z
from mm_common.measured_period import MeasuredPeriod
from mm_common.mobile_manipulator import BASE, tracking_law

#: Channels of /platform_controller/state in unified mode.
UNIFIED_CHANNELS = ('xb_d', 'yb_d', 'thb_d', 'e_x_m', 'e_y_m', 'e_th_rad', 'u_x', 'u_y', 'u_th',
                    'vref_x', 'vref_y', 'vref_th', 'v_cmd_x', 'v_cmd_y', 'w_cmd', 'has_target',
                    'saturated')


@dataclasses.dataclass(frozen=True)
class UnifiedBaseGains:
    """Gains and limits of :class:`UnifiedBaseController` (units in the names)."""

    kp_per_s2: float = 4.0
    kv_per_s: float = 4.0
    yaw_kp_per_s2: float = 4.0
    yaw_kv_per_s: float = 4.0
    max_velocity_lead_mps: float = 0.2
    max_yaw_rate_lead_radps: float = 0.5
    max_linear_vel_mps: float = 1.0
    max_angular_vel_radps: float = 1.5

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidParameter(f'{f.name} must be finite and >= 0, got {v}')


class UnifiedBaseController:
    """Integrates u_b into the velocity command (module docstring).

    Args:
        gains: the law's gains and limits; period_s: the nominal /odom period [s].
    """

    def __init__(self, gains: UnifiedBaseGains, period_s: float = 0.01):
        self.gains = gains
        self.period = MeasuredPeriod(period_s)
        self.v_ref = np.zeros(3)
        self._started = False

    def tick(self, t: float, pose, body_twist, target_pose=None, target_twist=None
             ) -> tuple[np.ndarray, dict]:
        """One /odom tick.

        Args:
            t: sim time of the pose [s]; pose: (x_b, y_b, θ_b) [m, rad] in ``odom``;
            body_twist: measured (v_x, v_y, ω) in ``base_link`` [m/s, rad/s];
            target_pose, target_twist: the base target (3,) and its world twist (3,), or None.

        Returns:
            (the body twist command (v_x, v_y, ω) (3,), the state channels).
        """
        g = self.gains
        dt = self.period.update(t)
        if not self._started:
            dt, self._started = 0.0, True
        pose = np.asarray(pose, float)
        R = rot_z(float(pose[2]))
        bt = np.asarray(body_twist, float)
        v_meas = np.array([*(R[:2, :2] @ bt[:2]), bt[2]])
        has = target_pose is not None
        if has:
            xd = np.asarray(target_pose, float)
            dxd = np.asarray(target_twist, float) if target_twist is not None else np.zeros(3)
        else:
            xd, dxd = pose, np.zeros(3)
        kp = np.zeros(9)
        kv = np.zeros(9)
        kp[BASE] = (g.kp_per_s2, g.kp_per_s2, g.yaw_kp_per_s2)
        kv[BASE] = (g.kv_per_s, g.kv_per_s, g.yaw_kv_per_s)
        z = np.zeros(6)
        x9 = np.concatenate([z, pose])
        u = tracking_law(np.concatenate([z, xd]), np.concatenate([z, dxd]), np.zeros(9), x9,
                         np.concatenate([z, v_meas]), kp, kv)[BASE]
        lead = np.array([g.max_velocity_lead_mps] * 2 + [g.max_yaw_rate_lead_radps])
        self.v_ref = np.clip(self.v_ref + u * dt, v_meas - lead, v_meas + lead)
        v_body = np.array([*(R[:2, :2].T @ self.v_ref[:2]), self.v_ref[2]])
        lim = np.array([g.max_linear_vel_mps] * 2 + [g.max_angular_vel_radps])
        cmd = np.clip(v_body, -lim, lim)
        sat = bool(np.any(cmd != v_body))
        e = (xd - pose)
        e[2] = math.remainder(e[2], 2.0 * math.pi)
        ch = dict(zip(UNIFIED_CHANNELS, [*xd, *e, *u, *self.v_ref, *cmd, float(has),
                                          float(sat)]))
        return cmd, ch
