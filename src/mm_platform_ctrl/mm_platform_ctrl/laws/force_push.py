"""The platform's ``force`` mode (Ch. 6): the force subsystem of (6.1)-(6.2) on the base.

ROS-free. The decoupled force/position control of §6.2 splits the outputs into a position
subsystem x_p = (p_x, p_y, O, A, T, theta_b) and a force subsystem x_f = (x_b, y_b, p_z), each
linearised to x'' = u (6.1). On this robot (docs/mm_cart_pushing.md#force-control):

* the arm holds the handle pose in ``arm_base`` (a constant /ee_target, Ch. 4's controller): the
  end effector's position and orientation relative to the base, the p_x, p_y, O, A, T part of x_p.
  p_z is held at the grasp height, which makes f_z^d = 0 (hold, don't lift);
* the base's planar position (x_b, y_b) in ``odom`` is the force subsystem. With the handle held
  rigidly relative to the base, the force on the cart is produced by accelerating the base
  against the cart's inertia and friction, and the force law (6.2) with the erratum is

      u_f = x_f^d'' + k_fp (f^d - f) + k_fi integral(f^d - f) + k_v (x_f^d' - v_ref),
                                                                   f, f^d in odom (x, y),

  f the measured end-effector force on the cart (from /wrist_ft by arm kinematics), f^d the
  planned force (/wrench_target), x_f^d'' the planned acceleration of the handle (feed-forward),
  x_f^d' the handle velocity target (/base_target/twist; zero while the cart is held back or the
  push is complete) and v_ref the commanded base velocity. The last term is a velocity damping
  the text's (6.2) does not have: without it the base velocity is the integral of the force
  error alone, and a base moving back after an impact (the cart rebounding from an obstacle)
  keeps going until the force error has integrated its velocity away, dragging the gripped cart
  back with it;
* theta_b (the rest of x_p) is position-controlled to the cart-referenced base target: its yaw
  follows the estimated cart heading, so the arm's orientation follows theta_c (the grasp then
  transmits almost no yaw torque, and the cart is steered by the planned lateral force f2).

A velocity-commanded base realises u_f by integration, v_ref <- v_ref + u_f dt, kept within
``max_velocity_lead_mps`` of the measured velocity (anti-windup: a blocked base does not wind up
v_ref); the force integral is bounded by ``max_force_integral_ns`` and integrates the error
clipped to ``max_integrated_error_n`` (an impact's spike does not wind it up). The yaw rate command is
theta_d' + k_theta wrap(theta_d - theta_b). The body twist is R(theta_b)^T v_ref (linear.x,
linear.y) and the yaw rate (angular.z), limited to the speed limits. No (or a stale) target: v_ref = 0, the base brakes to rest and
holds the heading (cart_pusher itself publishes f^d = 0 when its own inputs are stale, and the
base then gives way until the measured force is zero).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from mm_common.errors import InvalidParameter
from mm_common.frames import rot_z
from mm_common.measured_period import MeasuredPeriod

#: Channels of /platform_controller/state in force mode.
FORCE_CHANNELS = ('fd_x_n', 'fd_y_n', 'f_x_n', 'f_y_n', 'ef_x_n', 'ef_y_n', 'ief_x_ns',
                  'ief_y_ns', 'u_x', 'u_y', 'vref_x', 'vref_y', 'thb_d', 'e_th_rad',
                  'v_cmd_x', 'v_cmd_y', 'w_cmd', 'has_target', 'saturated')


@dataclasses.dataclass(frozen=True)
class ForcePushGains:
    """Gains and limits of :class:`ForcePushController` (units in the names).

    Attributes:
        force_kp_mps2_per_n: k_fp of (6.2) [(m/s^2)/N].
        force_ki_mps2_per_ns: k_fi of (6.2) [(m/s^2)/(N s)].
        yaw_kp_per_s: proportional gain of the base yaw on theta_b^d [1/s].
        max_velocity_lead_mps: |v_ref - v_measured| bound per axis (anti-windup) [m/s].
        max_force_integral_ns: bound on each component of the force error integral [N s].
        max_integrated_error_n: each component of f^d - f is clipped to this before it is
            integrated, so the spike of an impact (a cart hitting an obstacle: 150-250 N for
            tens of ms) does not wind the integral up and pull the cart back afterwards [N].
        max_linear_vel_mps, max_angular_vel_radps: command limits.
        velocity_damping_per_s: k_v, the damping of v_ref towards the handle velocity target
            [1/s] (0: none; only with a ``velocity_target`` in the tick's target).
    """

    force_kp_mps2_per_n: float = 0.01
    force_ki_mps2_per_ns: float = 0.05
    yaw_kp_per_s: float = 4.0
    max_velocity_lead_mps: float = 0.1
    max_force_integral_ns: float = 50.0
    max_linear_vel_mps: float = 0.5
    max_angular_vel_radps: float = 1.0
    max_integrated_error_n: float = 5.0
    velocity_damping_per_s: float = 10.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidParameter(f'{f.name} must be finite and >= 0, got {v}')


def force_law(accel_ff, force_desired, force_measured, force_integral, kp: float, ki: float,
              velocity_error=(0.0, 0.0), kv: float = 0.0) -> np.ndarray:
    """u_f = x_f^d'' + k_fp (f^d - f) + k_fi integral(f^d - f) + k_v (x_f^d' - v_ref): (6.2) with
    the erratum, plus the velocity damping of the module docstring (``velocity_error`` =
    x_f^d' - v_ref) [m/s^2], (2,)."""
    e = np.asarray(force_desired, float) - np.asarray(force_measured, float)
    return (np.asarray(accel_ff, float) + kp * e + ki * np.asarray(force_integral, float)
            + kv * np.asarray(velocity_error, float))


class ForcePushController:
    """One /odom tick of the force mode (module docstring).

    Args:
        gains: gains and limits; period_s: the nominal /odom period [s].
    """

    def __init__(self, gains: ForcePushGains = ForcePushGains(), period_s: float = 0.01):
        self.gains = gains
        self.period = MeasuredPeriod(period_s)
        self.v_ref = np.zeros(2)
        self.force_integral = np.zeros(2)
        self._started = False

    def tick(self, t: float, pose, body_twist, target=None) -> tuple[np.ndarray, dict]:
        """One tick.

        Args:
            t: sim time of the pose [s]; pose: (x_b, y_b, theta_b) in ``odom`` [m, rad];
            body_twist: measured (v_x, v_y, omega) in ``base_link``;
            target: None (no fresh target: f^d = 0) or a mapping with ``force_desired`` (2,),
                ``force_measured`` (2,) [N, odom], ``accel_ff`` (2,) [m/s^2, odom],
                ``yaw`` [rad] and ``yaw_rate`` [rad/s] of the base target, optionally
                ``velocity_target`` (2,) [m/s, odom] (the handle velocity target; without it no
                velocity damping).

        Returns:
            (body twist command (v_x, v_y, omega) (3,), the state channels).
        """
        g = self.gains
        dt = self.period.update(t)
        pose = np.asarray(pose, float)
        R = rot_z(float(pose[2]))[:2, :2]
        bt = np.asarray(body_twist, float)
        v_meas = R @ bt[:2]
        if not self._started:
            dt, self._started = 0.0, True
            self.v_ref = v_meas.copy()
        has = target is not None
        if has:
            fd = np.asarray(target['force_desired'], float)[:2]
            f = np.asarray(target['force_measured'], float)[:2]
            a_ff = np.asarray(target.get('accel_ff', (0.0, 0.0)), float)[:2]
            th_d = float(target['yaw'])
            w_d = float(target.get('yaw_rate', 0.0))
        else:
            fd, f, a_ff = np.zeros(2), np.zeros(2), np.zeros(2)
            th_d, w_d = float(pose[2]), 0.0
        e = fd - f
        lim_i = g.max_force_integral_ns
        if has:
            e_i = np.clip(e, -g.max_integrated_error_n, g.max_integrated_error_n)
            self.force_integral = np.clip(self.force_integral + e_i * dt, -lim_i, lim_i)
        else:
            self.force_integral = np.zeros(2)
        ev = np.zeros(2)
        if has and target.get('velocity_target') is not None:
            ev = np.asarray(target['velocity_target'], float)[:2] - self.v_ref
        u = force_law(a_ff, fd, f, self.force_integral, g.force_kp_mps2_per_n,
                      g.force_ki_mps2_per_ns, ev, g.velocity_damping_per_s) if has else np.zeros(2)
        lead = g.max_velocity_lead_mps
        if has:
            self.v_ref = np.clip(self.v_ref + u * dt, v_meas - lead, v_meas + lead)
        else:
            self.v_ref = np.zeros(2)      # no force target: bring the base to rest
        e_th = math.remainder(th_d - float(pose[2]), 2.0 * math.pi)
        w = w_d + g.yaw_kp_per_s * e_th
        v_body = R.T @ self.v_ref
        cmd = np.array([*v_body, w])
        lim = np.array([g.max_linear_vel_mps] * 2 + [g.max_angular_vel_radps])
        cmd_l = np.clip(cmd, -lim, lim)
        sat = bool(np.any(cmd_l != cmd))
        ch = dict(zip(FORCE_CHANNELS, [*fd, *f, *e, *self.force_integral, *u, *self.v_ref, th_d,
                                        e_th, *cmd_l, float(has), float(sat)]))
        return cmd_l, ch
