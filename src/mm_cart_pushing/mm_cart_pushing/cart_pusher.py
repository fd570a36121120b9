"""The cart pusher's tick (Ch. 6), ROS-free: kinematics, F/T, EKF, s, speed law, force plan, targets.

One :meth:`CartPusher.tick` per control period (the node calls it at the /joint_states stamps of
its period, docs/mm_cart_pushing.md#node):

1. arm kinematics (:mod:`mm_common.puma560`) with the base pose: the handle position (the tool
   point, where the gripper holds the handle) and the F/T sensor's pose in ``odom``;
2. the measured handle force, the mean of the /wrist_ft samples of the period mapped by
   :func:`~.cart_ekf.handle_wrench_from_wrist_ft` (F on the cart, ``odom``);
3. the EKF (§6.3.3): predict with that force, update with the kinematic handle position and,
   when a new scan came, with the laser beams on the cart;
4. s = the estimated cart projected onto the path (:class:`~.motion_planning.CartPathProjector`,
   never decreasing), its rate from :class:`~.motion_reference.CartSpeedLaw`;
5. the force plan (§6.3.2, :class:`~.force_planning.CartForcePlanner`) at the reference of s;
6. the targets: the planned handle force F^d (``odom``, f_z^d = 0), the base target (its yaw
   follows the estimated cart heading with the grasp's initial offset, its position keeps the
   handle where it is estimated, its feed-forward is the planned handle acceleration) and the
   arm's constant handle pose in ``arm_base`` (the pose at the first tick).

At the path's end (``COMPLETE``) and while the cart is held back (``HELD``: the speed law's
hold-back test on the EKF's external force, :mod:`.motion_reference`) F^d = 0 and the base yaw is
held where it was when the state began, with zero yaw rate. Following the estimated heading there would close a neutral loop
through the rigid grasp: the base turns the handle, the cart turns, the estimate and the base's
yaw-rate feed-forward follow, and nothing (no steering law any more) stops a rotation once it
has started.

A resting cart that resists more than modelled (static friction above the model's) gets the speed
law's breakaway boost along the heading (:func:`~.motion_reference.breakaway_boost`): F^d =
F_plan + b e1, b ramping up to ``breakaway_margin_n``, the whole bounded by ``max_force_n``; held
at that ceiling without progress, the cart is blocked (``HELD``). A moving cart that resists more
than modelled gets the speed law's resistance feed-forward c along the heading
(:func:`~.motion_reference.resistance_feedforward`, the EKF's -d through a lag), with b + c within
the same margin: F^d = F_plan + (b + c) e1.

An input older than its timeout (or a non-finite one) sets F^d = 0 and the status says which.
/estop (``estop=True``, ``ESTOP``): from that tick on F^d = 0, s_dot = s_ddot = 0, the base target
at rest at the base pose of the engagement (zero twist and acceleration) and the arm's handle pose
held; the EKF keeps estimating. After the re-arm s_dot ramps up from rest.
"""
from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from mm_common import puma560

from .cart_ekf import CartEkf, CartEkfParams, handle_wrench_from_wrist_ft
from .cart_model import cart_pose_from_handle
from .force_planning import CartForcePlanner, ForcePlannerParams, held_force, limit_force
from .motion_planning import CartPathProjector, reference_at, wrap_angle
from .motion_reference import CartSpeedLaw, SpeedLawParams

#: Channels of /cart_pusher/state (a named vector).
STATE_CHANNELS = ('s', 's_dot', 's_ddot', 'held', 'x_c', 'y_c', 'theta_c', 'v1', 'omega',
                  'xd_c', 'yd_c', 'thetad_c', 'f1_d', 'f2_d', 'fd_x', 'fd_y', 'f_x', 'f_y',
                  'tau_z', 'f1', 'f2', 'handle_x', 'handle_y', 'beams', 'window_lo',
                  'window_hi', 'scan_used', 'pivot', 'saturated', 'status', 'f_ext', 'boost',
                  'rear_overhang', 'resistance_ff')


class PusherStatus(enum.IntEnum):
    OK = 0
    COMPLETE = 1
    HELD = 2
    STALE_INPUT = 3
    BAD_INPUT = 4
    ESTOP = 5


@dataclasses.dataclass
class PusherOutput:
    """One tick's outputs (module docstring)."""

    stamp_s: float
    x: np.ndarray                 # (5,) the estimate
    P: np.ndarray                 # (5, 5)
    s: float
    s_dot: float
    s_ddot: float
    force_desired: np.ndarray     # (2,) odom [N]
    force_measured: np.ndarray    # (2,) odom [N]
    base_target: np.ndarray       # (3,) x, y, yaw odom
    base_twist: np.ndarray        # (3,)
    base_accel: np.ndarray        # (3,)
    ee_target: tuple              # (p (3,), R (3, 3)) in arm_base
    status: PusherStatus
    detail: str
    channels: dict


def rest_push_n(cart, planner: ForcePlannerParams, speed: SpeedLawParams) -> float:
    """The reference push of a resting cart at the nominal rate [N]: the PD's m_c k_d s_dot_nom
    (w = k_d (s_dot - v1) at v1 = 0) plus the full modelled breakaway c_s m_c g (44.5 N for the
    default cart; an upper bound of the plan there, whose friction feed-forward takes the
    Stribeck limit at the lookahead speed: 33.2 N). A measured push above the larger of this
    and the current plan by the breakaway margin was not commanded by the plan's start-up (the
    platform's force loop overshoots a resting cart by up to ~30 N): the cart resisted a push
    beyond the ceiling (an impact), which starts the hold test (:mod:`.motion_reference`)."""
    from .cart_model import GRAVITY_MPS2
    return (cart.mass_kg * planner.kd_per_s * speed.nominal_rate_mps
            + cart.static_coeff * cart.mass_kg * GRAVITY_MPS2)


def _se2(x, y, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])


class CartPusher:
    """The cart pusher's core (module docstring).

    Args:
        path: the cart path (:mod:`.motion_planning`).
        cart: the cart numbers (:class:`~.cart_model.CartModelParams`).
        planner, ekf, speed: the parameter sets.
        tool_offset_m, sensor_offset_m: tool point and F/T measuring plane along the flange z [m].
        mount_xyz, mount_yaw: the arm's mount in ``base_link``.
        initial_pose_std: P0's standard deviations of (x_c, y_c, theta_c, v1, omega).
        timeouts_s: {'ft': .., 'scan': .., 'odom': .., 'joint_states': ..} [s].
    """

    def __init__(self, path, cart, planner: ForcePlannerParams, ekf: CartEkfParams,
                 speed: SpeedLawParams, tool_offset_m: float = puma560.DEFAULT_TOOL_OFFSET_M,
                 sensor_offset_m: float = 0.05, mount_xyz=puma560.MOUNT_XYZ_IN_BASE,
                 mount_yaw: float = puma560.MOUNT_YAW_IN_BASE,
                 initial_pose_std=(0.05, 0.05, 0.01, 0.02, 0.02), timeouts_s=None):
        self.path = path
        self.cart = cart
        self.planner = CartForcePlanner(cart, planner)
        self.ekf_params = ekf
        self.speed = CartSpeedLaw(speed, path.s_end)
        self.projector = CartPathProjector(path)
        self.arm = puma560.Puma560.create(0.0, with_armature=False)
        self.tool_offset_m = tool_offset_m
        self.sensor_offset_m = sensor_offset_m
        self.T_base_arm = _se2(mount_xyz[0], mount_xyz[1], mount_yaw)
        self.T_base_arm[2, 3] = mount_xyz[2]
        self.initial_pose_std = np.asarray(initial_pose_std, float)
        self.timeouts_s = dict(timeouts_s or {})
        self.ekf: CartEkf | None = None
        self.ee_target = None
        self.yaw_offset = 0.0
        self.handle_in_base = None
        self._t = None
        self._yaw_hold: float | None = None
        self._estop_base: np.ndarray | None = None
        self._f1_plan = 0.0          # the previous tick's planned push along the heading [N]
        self._f1_rest = rest_push_n(cart, planner, speed)
        self._ft_sum = np.zeros(6)
        self._ft_n = 0
        self._ft_last = np.zeros(6)

    # ------------------------------------------------------------------ inputs
    def add_wrist_ft(self, wrench) -> None:
        """One /wrist_ft sample (fx, fy, fz, tx, ty, tz) in the sensor frame (averaged per tick)."""
        w = np.asarray(wrench, float)
        if w.shape == (6,) and np.all(np.isfinite(w)):
            self._ft_sum += w
            self._ft_n += 1

    def _mean_ft(self) -> np.ndarray:
        if self._ft_n:
            self._ft_last = self._ft_sum / self._ft_n
        self._ft_sum[:] = 0.0
        self._ft_n = 0
        return self._ft_last

    def kinematics(self, q, base_pose):
        """(handle xyz, sensor xyz, R_world_sensor, tool pose in arm_base) from q and the base."""
        T_fl = self.arm.frame_pose(np.asarray(q, float), 'flange').homogeneous
        T_w_arm = _se2(*base_pose) @ self.T_base_arm
        T_tool = T_fl.copy()
        T_tool[:3, 3] = T_fl[:3, 3] + T_fl[:3, 2] * self.tool_offset_m
        T_w_tool = T_w_arm @ T_tool
        T_w_fl = T_w_arm @ T_fl
        p_sensor = T_w_fl[:3, 3] + T_w_fl[:3, 2] * self.sensor_offset_m
        return T_w_tool[:3, 3], p_sensor, T_w_fl[:3, :3], T_tool

    # ------------------------------------------------------------------ the tick
    def tick(self, t: float, q, base_pose, ages_s: dict, scan=None,
             estop: bool = False) -> PusherOutput:
        """One tick at sim time t [s].

        Args:
            q: arm joint angles (6,) [rad]; base_pose: (x_b, y_b, theta_b) in ``odom``.
            ages_s: sim-time age of each input {'ft', 'scan', 'odom', 'joint_states'} [s].
            scan: (ranges (n,), angles (n,)) of a scan not used before, or None.
            estop: the e-stop is engaged (module docstring: ``ESTOP``).
        """
        q = np.asarray(q, float)
        base_pose = np.asarray(base_pose, float)
        ft = self._mean_ft()
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(base_pose))):
            if estop:
                self.speed.stop(t)
            return self._safe(t, PusherStatus.BAD_INPUT, 'non-finite joint state or odometry')
        p_h, p_s, R_ws, T_tool = self.kinematics(q, base_pose)
        F, tau = handle_wrench_from_wrist_ft(ft[:3], ft[3:], R_ws, p_s[:2], p_h[:2])
        if self.ekf is None:
            self._start(p_h, R_ws, base_pose, T_tool)
        ekf = self.ekf
        ekf.predict(dt, F, tau)
        ekf.update_handle(p_h[:2])
        sel = None
        if scan is not None:
            sel = ekf.update_scan(scan[0], scan[1], base_pose, handle_xy=p_h[:2])
        x = ekf.x
        s = self.projector.update(x[:3])
        e1 = np.array([math.cos(x[2]), math.sin(x[2])])
        d_ext, _ = ekf.external_force
        if estop:
            s_dot, s_ddot = self.speed.stop(t)
        else:
            s_dot, s_ddot = self.speed.update(t, s, float(x[3]), -d_ext,
                                              float(F @ e1) - max(self._f1_plan, self._f1_rest))
        ref = reference_at(self.path, s, s_dot, s_ddot)
        plan = self.planner.plan(x, ref, tau)
        self._f1_plan = float(plan.force_world @ e1)
        status, detail = PusherStatus.OK, ''
        stale = [k for k, v in ages_s.items() if v > self.timeouts_s.get(k, math.inf)]
        boost = self.speed.boost_n
        extra = boost + self.speed.resistance_ff_n     # both along the heading, <= the margin
        fd, _ = limit_force(plan.force_world + extra * e1, self.planner.params.max_force_n)
        if estop:
            status, detail, fd = PusherStatus.ESTOP, '/estop', np.zeros(2)
            if self._estop_base is None:
                self._estop_base = base_pose.copy()
        elif stale:
            status, detail, fd = PusherStatus.STALE_INPUT, ', '.join(sorted(stale)), np.zeros(2)
        elif self.projector.done(1e-3) and s_dot == 0.0:
            status, fd = PusherStatus.COMPLETE, np.zeros(2)   # at the end: hold, don't push
        elif self.speed.held:
            status = PusherStatus.HELD          # held back: the reference at rest at the cart
            fd, _ = limit_force(held_force(float(x[2]), float(x[3]), self.cart.mass_kg,
                                           self.planner.params.hold_damping_per_s),
                                self.planner.params.max_force_n)
        if not estop:
            self._estop_base = None
        out = self._targets(t, x, ekf.P, s, s_dot, s_ddot, fd, F, plan, status, detail, p_h)
        ch = out.channels
        ch.update({'tau_z': tau, 'f1': float(F @ e1),
                   'f2': float(-F @ np.array([-e1[1], e1[0]])),
                   'xd_c': float(ref.p[0]), 'yd_c': float(ref.p[1]), 'thetad_c': ref.theta,
                   # the components of the force published (zero when stale, held, complete)
                   'f1_d': float(fd @ e1), 'f2_d': float(-fd @ np.array([-e1[1], e1[0]])),
                   'pivot': float(plan.mode == 'pivot'), 'saturated': float(plan.saturated),
                   'f_ext': d_ext, 'boost': boost if status is PusherStatus.OK else 0.0,
                   'rear_overhang': ekf.rear_overhang[0],
                   'resistance_ff': (self.speed.resistance_ff_n
                                     if status is PusherStatus.OK else 0.0)})
        if sel is not None:
            ch.update({'beams': float(len(sel.indices)), 'window_lo': sel.window_rad[0],
                       'window_hi': sel.window_rad[1],
                       # an EKF update happened (CartEkf.update_scan skips below min_beams)
                       'scan_used': float(len(sel.indices) >= ekf.params.min_beams)})
        return out

    def _start(self, p_h, R_ws, base_pose, T_tool) -> None:
        """First tick: the EKF from the handle and the tool's heading, the held arm pose."""
        z = R_ws[:, 2]                       # the tool axis points along the cart's heading
        th = math.atan2(z[1], z[0])
        pose = cart_pose_from_handle(p_h[:2], th, self.cart.handle_to_axle_m)
        x0 = np.array([pose[0], pose[1], th, 0.0, 0.0])
        self.ekf = CartEkf(x0, np.diag(self.initial_pose_std ** 2), self.cart, self.ekf_params)
        self.ee_target = (T_tool[:3, 3].copy(), T_tool[:3, :3].copy())
        self.yaw_offset = wrap_angle(float(base_pose[2]) - th)
        c, s = math.cos(base_pose[2]), math.sin(base_pose[2])
        d = p_h[:2] - base_pose[:2]
        self.handle_in_base = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])

    def _targets(self, t, x, P, s, s_dot, s_ddot, fd, F, plan, status, detail, p_h
                 ) -> PusherOutput:
        th, v1, om = float(x[2]), float(x[3]), float(x[4])
        e1 = np.array([math.cos(th), math.sin(th)])
        e2 = np.array([-e1[1], e1[0]])
        L = self.cart.handle_to_axle_m
        v1_dot = float(e1 @ plan.w) if status is PusherStatus.OK else 0.0
        om_dot = plan.omega_dot if status is PusherStatus.OK else 0.0
        # Handle velocity and acceleration: p_h = p_c - L e1, e1' = omega e2, e2' = -omega e1.
        v_h = v1 * e1 - L * om * e2
        a_h = v1_dot * e1 + v1 * om * e2 - L * om_dot * e2 + L * om * om * e1
        yaw_b = wrap_angle(th + self.yaw_offset)
        yaw_rate_b = om
        if status in (PusherStatus.COMPLETE, PusherStatus.HELD):
            if self._yaw_hold is None:
                self._yaw_hold = yaw_b
            yaw_b, yaw_rate_b, om_dot = self._yaw_hold, 0.0, 0.0
            v_h = np.zeros(2)           # the cart is to be at rest: the base's velocity target
        else:
            self._yaw_hold = None
        hb = self.handle_in_base
        c, sn = math.cos(yaw_b), math.sin(yaw_b)
        h_est = np.array([x[0], x[1]]) - L * e1
        base_xy = h_est - np.array([c * hb[0] - sn * hb[1], sn * hb[0] + c * hb[1]])
        if status is PusherStatus.ESTOP:       # at rest where the base was at the engagement
            base_xy, yaw_b = self._estop_base[:2], float(self._estop_base[2])
            v_h, a_h, yaw_rate_b, om_dot = np.zeros(2), np.zeros(2), 0.0, 0.0
        ch = {n: 0.0 for n in STATE_CHANNELS}
        ch.update({'s': s, 's_dot': s_dot, 's_ddot': s_ddot, 'held': float(self.speed.held),
                   'x_c': x[0], 'y_c': x[1], 'theta_c': th, 'v1': v1, 'omega': om,
                   'fd_x': fd[0], 'fd_y': fd[1], 'f_x': F[0], 'f_y': F[1],
                   'handle_x': p_h[0], 'handle_y': p_h[1], 'status': float(int(status))})
        return PusherOutput(t, x, P, s, s_dot, s_ddot, np.asarray(fd, float), F,
                            np.array([base_xy[0], base_xy[1], yaw_b]),
                            np.array([v_h[0], v_h[1], yaw_rate_b]),
                            np.array([a_h[0], a_h[1], om_dot]),
                            self.ee_target, status, detail, ch)

    def _safe(self, t, status, detail) -> PusherOutput:
        ch = {n: 0.0 for n in STATE_CHANNELS}
        ch['status'] = float(int(status))
        x = self.ekf.x if self.ekf is not None else np.full(5, np.nan)
        P = self.ekf.P if self.ekf is not None else np.eye(5)
        z3 = np.zeros(3)
        return PusherOutput(t, x, P, self.projector.s, 0.0, 0.0, np.zeros(2), np.zeros(2),
                            np.full(3, np.nan), z3, z3, self.ee_target, status, detail, ch)
