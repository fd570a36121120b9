"""ROS-free simulation of the mobile manipulator: physics, drives, sensors and scenario events.

:class:`Simulation` is what the sim_bridge node, the tests and the benches drive::

    sim = Simulation(SimBridgeParams(...))
    sim.set_arm_effort(tau)        # validated, clamped to the torque limits
    sim.set_cmd_vel(vx, vy, wz)    # base-frame twist, validated, clamped
    sim.step()                     # one physics step (1 ms), events applied at their sim time
    q, dq, tau = sim.joint_state()

Conventions:

* World frame = ``odom``. Base pose (x, y, yaw) of ``base_link``; body twist in ``base_link``.
* Wrist F/T (:meth:`wrist_ft`): the wrench the *tool side* (gripper and whatever it holds) exerts
  on the *arm side* (the wrist), at the sensor origin, in the sensor frame ``ft_sensor`` (axes
  parallel to the flange: z along joint 6 pointing out of the flange). Holding a mass m still with
  the flange pointing down (z_sensor = -z_world), the sensor reads F_z = +m g (the load pulls the
  sensor outward along its z). This is the usual convention of ATI-style sensors.
* Laser (:meth:`scan`): REP 117 ranges: +inf beyond ``scan_range_max_m`` (no return), -inf
  closer than ``scan_range_min_m``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mm_common import puma560_params as P
from mm_common.errors import MMError

from .model import ARM_JOINTS, BASE_JOINTS, CART_JOINTS, SceneParams, build_mjcf
from .params import SimBridgeParams, parse_events

G = 9.81
PARK_Z = -50.0
#: Wheel-floor contact of the cart's stiction model: stiffness [N/m] and damping [N s/m]
#: (natural frequency sqrt(k / m_c) = 67 rad/s for 45 kg, damping ratio 0.8; stable at 1 ms).
CART_CONTACT_STIFFNESS = 2.0e5
CART_CONTACT_DAMPING = 5.0e3


class SimulationError(MMError):
    """The simulation cannot do what was asked (bad command shape is NOT this: it is counted)."""


@dataclass
class CommandCounters:
    """Counts of refused and clamped commands (reported in /diagnostics and the state vector)."""

    arm_received: int = 0
    arm_refused: int = 0
    arm_clamped: int = 0
    #: steps whose drive output was not finite or beyond the limits at the actuator (replaced)
    drive_guarded: int = 0
    base_received: int = 0
    base_refused: int = 0
    base_clamped: int = 0


def scene_params_from(p: SimBridgeParams) -> SceneParams:
    """The model parameters implied by the node parameters."""
    return SceneParams(timestep_s=p.timestep_s, base_mass_kg=p.base_mass_kg,
                       base_force_limit_n=p.base_force_limit_n,
                       base_torque_limit_nm=p.base_torque_limit_nm,
                       friction_scale=p.friction_scale, tool_offset_m=p.tool_offset_m,
                       ft_mass_kg=p.ft_mass_kg, gripper_mass_kg=p.gripper_mass_kg,
                       cart_enabled=p.cart_enabled, cart_mass_kg=p.cart_mass_kg,
                       cart_handle_length_m=p.cart_handle_length_m,
                       cart_handle_height_m=p.cart_handle_height_m, fixed_base=p.base_fixed,
                       fixed_base_pose=tuple(float(v) for v in p.initial_base_pose))


def stiction_force(v: np.ndarray, drift: np.ndarray, stiffness: float, damping: float,
                   limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Elastoplastic (Dahl-like) friction contact: force and the drift it leaves.

    While sticking, the contact is a stiff spring-damper on the accumulated slip ``drift`` [m]
    (zero steady-state creep under any load below ``limit``); when the force would exceed
    ``limit`` [N] it slides at the limit and the drift is reset to the spring's limit deflection.

    Args:
        v: contact-point velocity [m/s], shape (n,) (1 or 2 components).
        drift: accumulated slip [m], same shape; integrate it with ``drift += v dt`` afterwards.
        stiffness, damping: contact stiffness [N/m] and damping [N s/m].
        limit: friction force bound [N] (>= 0).

    Returns:
        (force [N] opposing the motion, the drift to keep), both shape (n,).
    """
    f = -(stiffness * drift + damping * v)
    mag = float(np.sqrt(np.dot(f, f)))
    if mag > limit:
        f = f * (limit / mag)
        drift = -(f + damping * v) / stiffness
    return f, drift


def stribeck_limit(speed: float, rolling: float, static: float, v_s: float) -> float:
    """Friction bound [N] falling from ``static`` at rest to ``rolling`` above ~``v_s`` [m/s]."""
    return rolling + (static - rolling) * math.exp(-(speed / v_s) ** 2)


class Simulation:
    """The mobile manipulator scene stepped at ``params.timestep_s``.

    Args:
        params: the bridge parameters (initial conditions, noise, friction, events).
    """

    def __init__(self, params: SimBridgeParams):
        self.params = params
        self.scene = scene_params_from(params)
        self.xml = build_mjcf(self.scene)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qadr = np.array([m.joint(n).qposadr[0] for n in ARM_JOINTS])
        self._arm_vadr = np.array([m.joint(n).dofadr[0] for n in ARM_JOINTS])
        self._arm_act = np.array([m.actuator(n).id for n in ARM_JOINTS])
        self.has_base_dofs = not params.base_fixed
        if self.has_base_dofs:
            self._base_qadr = np.array([m.joint(n).qposadr[0] for n in BASE_JOINTS])
            self._base_vadr = np.array([m.joint(n).dofadr[0] for n in BASE_JOINTS])
            self._base_act = [int(m.actuator(n).id) for n in BASE_JOINTS]
            # Diagonal of the CSR mass matrix d.M (lower triangle, diagonal last in each row).
            self._base_madr = [int(m.M_rowadr[v] + m.M_rownnz[v] - 1) for v in self._base_vadr]
            self._base_qadr = [int(v) for v in self._base_qadr]
            self._base_vadr = [int(v) for v in self._base_vadr]
            self._base_block_eq = m.equality('base_block').id
        self.has_cart = params.cart_enabled
        if self.has_cart:
            self._cart_qadr = np.array([m.joint(n).qposadr[0] for n in CART_JOINTS])
            self._cart_vadr = np.array([m.joint(n).dofadr[0] for n in CART_JOINTS])
            self._grasp_eq = m.equality('grasp').id
            self._gripper_body = m.body('gripper').id
            self._cart_body = m.body('cart').id
        self._tool_site = m.site('tool').id
        self._ft_site = m.site('ft_sensor').id
        self._laser_site = m.site('laser').id
        self._base_body = m.body('base_link').id
        self._slip_geom = m.geom('slip_patch').id
        self._ft_adr = (m.sensor('ft_force').adr[0], m.sensor('ft_torque').adr[0])
        self._obstacle_bodies = [m.body(f'obstacle{i}').id for i in range(self.scene.n_obstacles)]
        self._obstacle_geoms = [m.geom(f'obstacle{i}').id for i in range(self.scene.n_obstacles)]
        self._mocap_ids = [m.body_mocapid[b] for b in self._obstacle_bodies]
        self.torque_limits = P.TORQUE_LIMITS_NM.copy()
        # Laser: beam directions in the laser (= base) frame.
        n = params.scan_beams
        self.scan_angles = (np.linspace(params.scan_angle_min_rad, params.scan_angle_max_rad, n)
                            if n > 1 else np.array([params.scan_angle_min_rad]))
        self._beam_local = np.stack([np.cos(self.scan_angles), np.sin(self.scan_angles),
                                     np.zeros(n)], axis=1)
        self._ray_vec = np.zeros(3 * n)
        self._ray_dist = np.zeros(n)
        self._ray_geom = np.zeros(n, dtype=np.int32)
        self._geomgroup = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)
        self.reset()

    # ------------------------------------------------------------------ reset and state
    def reset(self, seed: int | None = None) -> None:
        """Reset physics, commands, counters and events to the parameters' initial conditions."""
        p = self.params
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.rng = np.random.default_rng(p.seed if seed is None else seed)
        d.qpos[self._arm_qadr] = np.array(p.initial_arm_q, dtype=float)
        if self.has_base_dofs:
            d.qpos[self._base_qadr] = np.array(p.initial_base_pose, dtype=float)
        if self.has_cart:
            d.qpos[self._cart_qadr] = np.array(p.initial_cart_pose, dtype=float)
            m.eq_active0[self._grasp_eq] = 0
            d.eq_active[self._grasp_eq] = 0
        self.step_count = 0
        self.counters = CommandCounters()
        self.arm_effort_cmd = np.zeros(6)
        self.arm_cmd_step = -1             # step of the last accepted arm command
        self.arm_applied = np.zeros(6)
        self.arm_holding = p.arm_hold_without_command
        self.arm_hold_q = np.array(p.initial_arm_q, dtype=float)
        self.cmd_vel = np.zeros(3)
        self.cmd_vel_step = -1
        self.arm_command_stale = True      # no arm command within arm_command_timeout_s
        self.cmd_vel_stale = self.has_base_dofs   # no /cmd_vel within cmd_vel_timeout_s
        self.estop = False
        self.base_vel_ref = [0.0, 0.0, 0.0]
        self.base_integ = [0.0, 0.0, 0.0]
        self.base_force_body = np.zeros(3)
        self.base_saturated = np.zeros(3, dtype=bool)
        self.base_saturation_steps = 0
        self.slip_patch = None             # (x0, y0, x1, y1, mu)
        self.grasp_engaged = False
        self.base_blocked = False
        self.laser_dropped = False          # laser_dropout .. laser_restore: no returns
        self.joy: tuple[list, list] | None = None   # scripted joystick (axes, buttons)
        self.has_joy_script = any(e['action'] == 'joy' for e in parse_events(p.events))
        if self.has_base_dofs:
            d.eq_active[self._base_block_eq] = 0
        self.cart_slipping = False
        self._cart_drift = np.zeros(2)      # fixed-axle contact: (along heading, lateral) [m]
        self._caster_drift = np.zeros(2)    # caster contact, world frame [m]
        self.obstacle_slots: dict[str, int] = {}
        for i, mid in enumerate(self._mocap_ids):
            d.mocap_pos[mid] = (100.0 + 3.0 * i, 100.0, PARK_Z)
        self.events = parse_events(p.events)
        self._next_event = 0
        self.event_log: list[tuple[float, str]] = []
        mujoco.mj_forward(m, d)
        self._kinematics_stale = False
        self.arm_hold_q = d.qpos[self._arm_qadr].copy()
        if p.grasp_at_start:
            self.set_grasp(True)
        self._apply_due_events()

    @property
    def time(self) -> float:
        """Sim time [s] (step count times the timestep, exact)."""
        return self.step_count * self.params.timestep_s

    # ------------------------------------------------------------------ commands
    def set_arm_effort(self, tau) -> bool:
        """Accept a 6-vector of joint torques [N m] (the effort command).

        Wrong length or non-finite values are refused (counted; the last command is held).
        Values beyond the torque limits are clamped (counted).

        Returns:
            True when the command was accepted (possibly clamped).
        """
        c = self.counters
        c.arm_received += 1
        try:
            a = np.asarray(tau, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            c.arm_refused += 1
            return False
        if a.shape != (6,) or not np.all(np.isfinite(a)):
            c.arm_refused += 1
            return False
        lim = self.torque_limits
        if np.any(np.abs(a) > lim):
            c.arm_clamped += 1
            a = np.clip(a, -lim, lim)
        self.arm_effort_cmd = a
        self.arm_cmd_step = self.step_count
        self.arm_holding = False
        return True

    def set_cmd_vel(self, vx: float, vy: float, wz: float) -> bool:
        """Accept a base-frame twist [m/s, m/s, rad/s]; non-finite refused, over-limit clamped."""
        c = self.counters
        c.base_received += 1
        v = np.array([vx, vy, wz], dtype=float)
        if not np.all(np.isfinite(v)):
            c.base_refused += 1
            return False
        p = self.params
        lim = np.array([p.base_max_lin_vel_mps, p.base_max_lin_vel_mps, p.base_max_ang_vel_radps])
        if np.any(np.abs(v) > lim):
            c.base_clamped += 1
            v = np.clip(v, -lim, lim)
        self.cmd_vel = v
        self.cmd_vel_step = self.step_count
        return True

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps, applying drive forces and events at each."""
        for _ in range(n):
            self._apply_arm_torques()
            if self.has_base_dofs:
                self._base_velocity_loop()
            if self.has_cart:
                self._cart_wheel_forces()
            mujoco.mj_step(self.model, self.data)
            self.step_count += 1
            self._kinematics_stale = True
            self._apply_due_events()

    def _fresh_kinematics(self) -> None:
        """Bring site/body poses up to the current qpos.

        mj_step computes positions (site_xpos, xpos, ...) before it integrates, so after a step
        they describe the previous step's configuration, one period behind qpos (the published
        joint states). Poses read after a step therefore recompute the kinematics first (only
        when read: ground truth at its rate, the laser site at the scan rate).
        """
        if self._kinematics_stale:
            mujoco.mj_kinematics(self.model, self.data)
            self._kinematics_stale = False

    def set_estop(self, engaged: bool) -> None:
        """Emergency stop, as hardware brakes: from the next step the drives ignore every
        command; the base velocity reference ramps to zero at the acceleration limits
        (base_max_lin_acc_mps2, base_max_ang_acc_radps2) and the arm is held by
        tau = g(q) + arm_hold_kp (q_e - q) - arm_hold_kd dq, clipped to the torque limits, with q_e
        the pose when the stop engaged, until released."""
        engaged = bool(engaged)
        if engaged and not self.estop:
            self.arm_hold_q = self.data.qpos[self._arm_qadr].copy()
        self.estop = engaged

    def _apply_arm_torques(self) -> None:
        p = self.params
        d = self.data
        stale = (self.arm_cmd_step < 0
                 or (self.step_count - self.arm_cmd_step) * p.timestep_s > p.arm_command_timeout_s)
        self.arm_command_stale = stale
        if self.estop:
            q = d.qpos[self._arm_qadr]
            dq = d.qvel[self._arm_vadr]
            tau = np.clip(d.qfrc_bias[self._arm_vadr] + p.arm_hold_kp * (self.arm_hold_q - q)
                          - p.arm_hold_kd * dq, -self.torque_limits, self.torque_limits)
        elif stale and p.arm_hold_without_command:
            if not self.arm_holding:
                self.arm_holding = True
                self.arm_hold_q = d.qpos[self._arm_qadr].copy()
            q = d.qpos[self._arm_qadr]
            dq = d.qvel[self._arm_vadr]
            tau = (d.qfrc_bias[self._arm_vadr] + p.arm_hold_kp * (self.arm_hold_q - q)
                   - p.arm_hold_kd * dq)
            tau = np.clip(tau, -self.torque_limits, self.torque_limits)
        elif stale:
            tau = np.zeros(6) if self.arm_cmd_step < 0 else self.arm_effort_cmd
        else:
            tau = self.arm_effort_cmd
        lim = self.torque_limits
        if not (np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= lim)):
            # the last check at the actuator (by construction never taken): finite, in limits
            self.counters.drive_guarded += 1
            tau = np.clip(np.nan_to_num(tau, nan=0.0, posinf=0.0, neginf=0.0), -lim, lim)
        self.arm_applied = tau
        d.ctrl[self._arm_act] = tau

    def _base_velocity_loop(self) -> None:
        """Low-level base drive: rate-limited twist reference -> PI on body velocity -> clamped force.

        Per base-frame axis (x, y, yaw): v_ref follows the command with the acceleration limits;
        F = m_eff (a_ref + kp e + ki int e), clamped to the force (torque) limit. The integrator
        stops while the axis is saturated (anti-windup). m_eff is the joint-space inertia of the
        base dof (MuJoCo's M diagonal, which includes the arm).
        """
        p = self.params
        d = self.data
        dt = p.timestep_s
        stale = (self.cmd_vel_step < 0
                 or (self.step_count - self.cmd_vel_step) * dt > p.cmd_vel_timeout_s)
        self.cmd_vel_stale = stale
        cmd = (0.0, 0.0, 0.0) if (stale or self.estop) else self.cmd_vel
        amax = (p.base_max_lin_acc_mps2 * dt, p.base_max_lin_acc_mps2 * dt,
                p.base_max_ang_acc_radps2 * dt)
        lim = (p.base_force_limit_n, p.base_force_limit_n, p.base_torque_limit_nm)
        qa, va = self._base_qadr, self._base_vadr
        yaw = d.qpos[qa[2]]
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy, wz = d.qvel[va[0]], d.qvel[va[1]], d.qvel[va[2]]
        v_body = (c * vx + s * vy, -s * vx + c * vy, wz)
        M = d.M
        madr = self._base_madr
        ref, integ = self.base_vel_ref, self.base_integ
        kp, ki = p.base_vel_kp_per_s, p.base_vel_ki_per_s2
        f = [0.0, 0.0, 0.0]
        sat = [False, False, False]
        for i in range(3):
            prev = ref[i]
            r = prev + min(amax[i], max(-amax[i], float(cmd[i]) - prev))
            ref[i] = r
            e = r - v_body[i]
            fi = M[madr[i]] * ((r - prev) / dt + kp * e + ki * integ[i])
            if fi >= lim[i]:
                fi, sat[i] = lim[i], True
            elif fi <= -lim[i]:
                fi, sat[i] = -lim[i], True
            # Anti-windup: integrate only when not saturated or when the error unwinds it.
            if not sat[i] or (e > 0) != (integ[i] > 0):
                integ[i] += e * dt
            f[i] = fi
        self.base_saturated[:] = sat
        if sat[0] or sat[1] or sat[2]:
            self.base_saturation_steps += 1
        self.base_force_body[:] = f
        ctrl = d.ctrl
        act = self._base_act
        ctrl[act[0]] = c * f[0] - s * f[1]
        ctrl[act[1]] = s * f[0] + c * f[1]
        ctrl[act[2]] = f[2]

    def _cart_wheel_forces(self) -> None:
        """Wheel-floor forces on the cart as generalized forces on its planar joints.

        Each wheel contact is an elastoplastic stiction element (:func:`stiction_force`).
        Fixed axle (cart frame origin): lateral grip bounded by mu N_axle. Below the bound this
        enforces the nonholonomic constraint (6.6) of §6.2 with no steady creep (the contact
        deflects by at most mu N / k, under 1 mm); above it the cart slips (mu from the slip patch
        when the axle is on it). Rolling/static resistance along the heading. Casters at the handle: free
        swivel, so only rolling/static resistance along the handle point's velocity. The cart's
        motion under the handle force then follows (6.7) (m_c v1' = f1 - friction, I theta'' =
        L f2 with I about the axle) without being integrated here: MuJoCo integrates it.
        """
        p = self.params
        d = self.data
        sc = self.scene
        dt = p.timestep_s
        x, y, th = d.qpos[self._cart_qadr]
        vx, vy, w = d.qvel[self._cart_vadr]
        c, s = math.cos(th), math.sin(th)
        L = sc.cart_handle_length_m
        mg = p.cart_mass_kg * G
        n_axle = mg * (L + sc.cart_com_x_m) / L
        n_caster = mg - n_axle
        mu = p.cart_mu_lateral
        if self.slip_patch is not None:
            x0, y0, x1, y1, mu_patch = self.slip_patch
            if min(x0, x1) <= x <= max(x0, x1) and min(y0, y1) <= y <= max(y0, y1):
                mu = mu_patch
        k_c, c_c = CART_CONTACT_STIFFNESS, CART_CONTACT_DAMPING
        # Fixed axle: lateral grip (6.6) and rolling/static resistance along the heading.
        v_long = c * vx + s * vy
        v_lat = -s * vx + c * vy
        lim_lat = mu * n_axle
        f_lat, self._cart_drift[1:2] = stiction_force(np.array([v_lat]), self._cart_drift[1:2],
                                                      k_c, c_c, lim_lat)
        self.cart_slipping = abs(abs(f_lat[0]) - lim_lat) < 1e-9 * max(1.0, lim_lat) and abs(v_lat) > 1e-4
        lim_long = stribeck_limit(abs(v_long), p.cart_rolling_coeff * n_axle,
                                  p.cart_static_coeff * n_axle, p.cart_breakaway_speed_mps)
        f_long, self._cart_drift[0:1] = stiction_force(np.array([v_long]), self._cart_drift[0:1],
                                                       k_c, c_c, lim_long)
        self._cart_drift[0] += v_long * dt
        self._cart_drift[1] += v_lat * dt
        fl, ft = f_long[0], f_lat[0]
        fx = c * fl - s * ft
        fy = s * fl + c * ft
        # Casters at the handle point r = -L (c, s): free swivel, resistance along its velocity.
        rx, ry = -L * c, -L * s
        hv = np.array([vx - w * ry, vy + w * rx])
        lim_c = stribeck_limit(float(np.hypot(hv[0], hv[1])), p.cart_rolling_coeff * n_caster,
                               p.cart_static_coeff * n_caster, p.cart_breakaway_speed_mps)
        fc, self._caster_drift = stiction_force(hv, self._caster_drift, k_c, c_c, lim_c)
        self._caster_drift = self._caster_drift + hv * dt
        tz = rx * fc[1] - ry * fc[0]
        d.qfrc_applied[self._cart_vadr[0]] = fx + fc[0]
        d.qfrc_applied[self._cart_vadr[1]] = fy + fc[1]
        d.qfrc_applied[self._cart_vadr[2]] = tz

    # ------------------------------------------------------------------ events
    def _apply_due_events(self) -> None:
        t = self.time + 1e-9
        applied = False
        while self._next_event < len(self.events) and self.events[self._next_event]['t'] <= t:
            ev = self.events[self._next_event]
            self._next_event += 1
            self.apply_event(ev)
            applied = True
        if applied:  # sensors read at this step must see the new scene
            mujoco.mj_forward(self.model, self.data)
            self._kinematics_stale = False

    def apply_event(self, ev: dict) -> None:
        """Apply one validated event now (see :func:`mm_sim_bridge.params.parse_events`)."""
        a = ev['action']
        if a == 'place_obstacle':
            x = ev['x']
            if 'ahead_m' in ev:
                x = self.scene.base_radius_m + ev['ahead_m'] + 0.5 * ev['size'][0]
            self.place_obstacle(ev['name'], x, ev['y'], ev.get('yaw', 0.0), ev['size'],
                                ev.get('frame', 'world'))
        elif a == 'remove_obstacle':
            self.remove_obstacle(ev['name'])
        elif a == 'grasp':
            self.set_grasp(ev['engage'])
        elif a == 'set_slip_patch':
            self.set_slip_patch(ev['x0'], ev['y0'], ev['x1'], ev['y1'], ev['mu'])
        elif a in ('block_base', 'release_base'):
            self.set_base_blocked(a == 'block_base')
        elif a == 'joy':
            self.joy = (list(ev['axes']), list(ev['buttons']))
        elif a in ('laser_dropout', 'laser_restore'):
            self.laser_dropped = a == 'laser_dropout'
        self.event_log.append((self.time, a))

    def place_obstacle(self, name: str, x: float, y: float, yaw: float, size, frame: str = 'world'):
        """Move a pool box to (x, y, yaw) with full dimensions ``size`` [m]; ``frame`` base = relative
        to the base pose now. The box stands on the floor; (x, y) is its centre."""
        if name in self.obstacle_slots:
            slot = self.obstacle_slots[name]
        else:
            free = sorted(set(range(len(self._mocap_ids))) - set(self.obstacle_slots.values()))
            if not free:
                raise SimulationError(f'obstacle pool of {len(self._mocap_ids)} is full')
            slot = free[0]
            self.obstacle_slots[name] = slot
        if frame == 'base':
            bx, by, byaw = self.base_pose()
            c, s = math.cos(byaw), math.sin(byaw)
            x, y, yaw = bx + c * x - s * y, by + s * x + c * y, byaw + yaw
        m, d = self.model, self.data
        gid = self._obstacle_geoms[slot]
        half = 0.5 * np.asarray(size, dtype=float)
        m.geom_size[gid] = half
        m.geom_rbound[gid] = float(np.linalg.norm(half))
        m.geom_aabb[gid] = np.concatenate([np.zeros(3), half])
        # mj_multiRay culls with the body's compile-time bounding-volume hierarchy: resize it too.
        body = self._obstacle_bodies[slot]
        adr, num = m.body_bvhadr[body], m.body_bvhnum[body]
        if adr >= 0:
            m.bvh_aabb[adr:adr + num] = np.concatenate([np.zeros(3), half])
        mid = self._mocap_ids[slot]
        d.mocap_pos[mid] = (x, y, half[2])
        d.mocap_quat[mid] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))

    def remove_obstacle(self, name: str) -> None:
        """Park a named obstacle far away (unknown names are ignored)."""
        slot = self.obstacle_slots.pop(name, None)
        if slot is None:
            return
        self.data.mocap_pos[self._mocap_ids[slot]] = (100.0 + 3.0 * slot, 100.0, PARK_Z)

    def set_grasp(self, engage: bool) -> None:
        """Engage (weld at the current relative pose, slightly compliant) or release the grasp."""
        if not self.has_cart:
            raise SimulationError('grasp needs cart_enabled: true')
        m, d = self.model, self.data
        if engage:
            self._fresh_kinematics()
            b1, b2 = self._gripper_body, self._cart_body
            R1 = d.xmat[b1].reshape(3, 3)
            R2 = d.xmat[b2].reshape(3, 3)
            # MuJoCo weld data: anchor (in body2), relpose = pose of body2 in body1's frame.
            rel_pos = R1.T @ (d.xpos[b2] - d.xpos[b1])
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, (R1.T @ R2).reshape(-1))
            eq = m.eq_data[self._grasp_eq]
            eq[0:3] = 0.0
            eq[3:6] = rel_pos
            eq[6:10] = q
            eq[10] = 1.0
        d.eq_active[self._grasp_eq] = 1 if engage else 0
        self.grasp_engaged = bool(engage)

    def set_base_blocked(self, blocked: bool) -> None:
        """Block the base physically (a weld of ``base_link`` to the world at its pose now, as a
        base wedged against an obstacle: the drive forces and the arm's reaction are resisted) or
        release it. The drive keeps running (its velocity loop saturates and stops integrating)."""
        if not self.has_base_dofs:
            raise SimulationError('block_base needs a moving base (base_fixed: false)')
        m, d = self.model, self.data
        if blocked:
            self._fresh_kinematics()
            b = self._base_body
            q = np.zeros(4)
            R = d.xmat[b].reshape(3, 3)
            # relpose: the world (body2) in base_link's frame.
            mujoco.mju_mat2Quat(q, R.T.reshape(-1))
            eq = m.eq_data[self._base_block_eq]
            eq[0:3] = 0.0
            eq[3:6] = -R.T @ d.xpos[b]
            eq[6:10] = q
            eq[10] = 1.0
        d.eq_active[self._base_block_eq] = 1 if blocked else 0
        self.base_blocked = bool(blocked)

    def set_slip_patch(self, x0, y0, x1, y1, mu) -> None:
        """A floor rectangle [m] where the cart's fixed wheels grip with lateral coefficient ``mu``."""
        self.slip_patch = (x0, y0, x1, y1, mu)
        m = self.model
        g = self._slip_geom
        m.geom_size[g] = (0.5 * abs(x1 - x0), 0.5 * abs(y1 - y0), 0.001)
        m.geom_pos[g] = (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.001)

    # ------------------------------------------------------------------ sensors
    def joint_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arm joint positions [rad], velocities [rad/s], applied torques [N m], each (6,)."""
        d = self.data
        return d.qpos[self._arm_qadr].copy(), d.qvel[self._arm_vadr].copy(), self.arm_applied.copy()

    def base_pose(self) -> np.ndarray:
        """Base (x, y, yaw) in odom [m, m, rad]."""
        if not self.has_base_dofs:
            return np.array(self.params.initial_base_pose, dtype=float)
        return self.data.qpos[self._base_qadr].copy()

    def base_twist(self) -> np.ndarray:
        """Base body twist (vx, vy, wz) in base_link [m/s, m/s, rad/s]."""
        if not self.has_base_dofs:
            return np.zeros(3)
        d = self.data
        yaw = d.qpos[self._base_qadr[2]]
        c, s = math.cos(yaw), math.sin(yaw)
        vw = d.qvel[self._base_vadr]
        return np.array([c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1], vw[2]])

    def cart_pose(self) -> np.ndarray:
        """Cart axle-midpoint (x, y, heading) in odom [m, m, rad]; zeros without a cart."""
        if not self.has_cart:
            return np.zeros(3)
        return self.data.qpos[self._cart_qadr].copy()

    def cart_twist(self) -> np.ndarray:
        """Cart (vx, vy, w) of the axle midpoint in odom [m/s, m/s, rad/s]."""
        if not self.has_cart:
            return np.zeros(3)
        return self.data.qvel[self._cart_vadr].copy()

    def site_pose(self, site: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of a site."""
        sid = self.model.site(site).id
        self._fresh_kinematics()
        return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool point position (3,) and orientation (3, 3) in odom (the ground-truth EE)."""
        self._fresh_kinematics()
        d = self.data
        return (d.site_xpos[self._tool_site].copy(),
                d.site_xmat[self._tool_site].reshape(3, 3).copy())

    def wrist_ft_true(self) -> np.ndarray:
        """Noise-free wrench (fx, fy, fz, tx, ty, tz) [N, N m] in the sensor frame.

        MuJoCo's force/torque sensors give the wrench the arm side exerts on the tool subtree;
        the published convention (tool side on the arm side) is its negative.
        """
        d = self.data
        fa, ta = self._ft_adr
        return -np.concatenate([d.sensordata[fa:fa + 3], d.sensordata[ta:ta + 3]])

    def wrist_ft(self) -> np.ndarray:
        """Measured wrench: true + bias + Gaussian noise (parameters ``ft_*``), shape (6,)."""
        p = self.params
        w = self.wrist_ft_true()
        w[:3] += np.asarray(p.ft_bias_force_n, dtype=float)
        w[3:] += np.asarray(p.ft_bias_torque_nm, dtype=float)
        if p.ft_noise_force_std_n > 0:
            w[:3] += self.rng.normal(0.0, p.ft_noise_force_std_n, 3)
        if p.ft_noise_torque_std_nm > 0:
            w[3:] += self.rng.normal(0.0, p.ft_noise_torque_std_nm, 3)
        return w

    def scan_true(self) -> np.ndarray:
        """Exact ranges [m] of every beam (inf where nothing is hit within the cutoff), shape (n,)."""
        m, d = self.model, self.data
        self._fresh_kinematics()
        pnt = d.site_xpos[self._laser_site]
        R = d.site_xmat[self._laser_site].reshape(3, 3)
        vec = self._beam_local @ R.T
        self._ray_vec[:] = vec.reshape(-1)
        n = len(self.scan_angles)
        mujoco.mj_multiRay(m, d, pnt, self._ray_vec, self._geomgroup, 1, self._base_body,
                           self._ray_geom, self._ray_dist, None, n, self.params.scan_range_max_m + 1.0)
        r = self._ray_dist.copy()
        r[self._ray_geom < 0] = np.inf
        r[r < 0] = np.inf
        return r

    def scan(self) -> np.ndarray:
        """Measured ranges [m]: noise, quantisation to ``scan_resolution_m``, REP 117 limits.
        During a ``laser_dropout`` event every beam reads +inf (no return; the scans keep coming)."""
        p = self.params
        if self.laser_dropped:
            return np.full(len(self.scan_angles), np.inf)
        r = self.scan_true()
        hit = np.isfinite(r)
        if p.scan_noise_std_m > 0:
            r[hit] += self.rng.normal(0.0, p.scan_noise_std_m, int(hit.sum()))
        if p.scan_resolution_m > 0:
            r[hit] = np.round(r[hit] / p.scan_resolution_m) * p.scan_resolution_m
        r[hit & (r > p.scan_range_max_m)] = np.inf
        r[hit & (r < p.scan_range_min_m)] = -np.inf
        return r

    # ------------------------------------------------------------------ helpers
    def base_loop_status(self) -> dict:
        """Velocity-loop state for diagnostics."""
        return {'saturated_x': bool(self.base_saturated[0]), 'saturated_y': bool(self.base_saturated[1]),
                'saturated_yaw': bool(self.base_saturated[2]),
                'force_x_n': float(self.base_force_body[0]), 'force_y_n': float(self.base_force_body[1]),
                'torque_z_nm': float(self.base_force_body[2]),
                'saturation_steps': self.base_saturation_steps}

