"""The ``sim_bridge`` node: the MuJoCo hardware substitute (docs/mm_sim_bridge.md; topics in the README).

Thin: the physics, drives and sensors are :class:`mm_sim_bridge.simulation.Simulation`. This node
declares :class:`SimBridgeParams`, owns the stepping thread (lockstep or realtime), converts
commands and sensor readings to and from messages and publishes diagnostics.

Threads: the executor thread runs the subscription and service callbacks, which only store the
latest command and count arrivals; the stepping thread owns the simulation (every mutation of the
simulation happens there, so lockstep runs are deterministic). EventsExecutor has no guard
conditions in this rclpy wheel, hence the thread and a ``threading.Condition`` for the replies.

Fail safe (docs/fault_handling.md): /estop is an :class:`mm_common.ros.estop.Estop` latch: true
engages the simulation's e-stop at the next step (the drives ignore every command: the arm is
held by the gravity-compensated joint PD at the pose of engagement, the base velocity reference
ramps to zero at the drive's acceleration limits); only /estop false and then
``/sim_bridge/rearm`` release it. Commands are checked on arrival (unreadable, wrong size,
non-finite: refused, counted as ``rejected.<input>.<reason>``; over-limit: clamped) and the
inputs' staleness (``arm_command_timeout_s``, ``cmd_vel_timeout_s`` of sim time: arm held, base
braked) is ``stale.arm_effort`` / ``stale.cmd_vel`` in /diagnostics.

``/sim_bridge/reset`` (std_srvs/Trigger) resets the simulation to its initial conditions before
the next step (:meth:`Simulation.reset`: physics, drives, counters, the events from the start):
the sim clock jumps back to 0 and the bridge goes on stepping; commands that arrived for the old
timeline are dropped. Counted as ``resets`` in /diagnostics. The other nodes see the jump in
their input stamps and reset their own state (:mod:`mm_common.ros.stamp_epochs`).
"""
from __future__ import annotations

import array
import math
import threading
import time

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from mm_common import topics as T
from mm_common.frames import quat_xyzw_from_matrix
from mm_common.ros.cdr import CdrError, FixedLayout, parse_float64_array
from mm_common.ros.conversions import s_to_stamp
from mm_common.ros.diagnostics import DiagnosticsPublisher, NamedStatePublisher, Status
from mm_common.ros.estop import Estop
from mm_common.ros.input_health import InputHealth
from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

from .link_faults import DelayLine, dropped
from .params import LOCKSTEP_INPUTS, SimBridgeParams
from .simulation import Simulation

_UNREADABLE = np.full(1, np.nan)      # an effort command that could not be parsed: refused
STATE_CHANNELS = ('step', 'sim_time_s', 'rtf', 'step_time_us', 'deadline_misses',
                  'deadline_misses_arm', 'deadline_misses_cmd_vel', 'base_saturated',
                  'base_force_x_n', 'base_force_y_n', 'base_torque_z_nm', 'arm_holding',
                  'grasp_engaged', 'cart_slipping', 'arm_refused', 'arm_clamped', 'base_refused',
                  'base_clamped', 'events_applied')


class BridgeStatus(Status):
    """Status of the bridge on /diagnostics."""

    WAITING_FOR_START = ('OK', 'waiting for /sim_bridge/start')
    RUNNING = ('OK', 'stepping')
    DEADLINE_MISSES = ('WARN', 'stepping; some lockstep inputs were late (last command held)')
    BAD_COMMANDS = ('WARN', 'stepping; some commands were refused or clamped')
    FINISHED = ('OK', 'max_sim_time_s reached; not stepping')
    ESTOP = ('WARN', 'emergency stop: drives ignore commands, base braked, arm held (until '
             '/estop false and /sim_bridge/rearm)')
    FAULT = ('ERROR', 'the stepping thread stopped on an error')


def _set_stamp(stamp, step: int, dt_ns: int) -> None:
    ns = step * dt_ns
    stamp.sec = ns // 1_000_000_000
    stamp.nanosec = ns % 1_000_000_000


class SimBridgeNode(Node):
    """MuJoCo hardware substitute: physics, sensors, /clock, lockstep and scenario events."""

    def __init__(self, **kwargs):
        super().__init__('sim_bridge', **kwargs)
        if self.get_parameter('use_sim_time').value:
            # The bridge IS the clock: its own timers and diagnostics run on wall time.
            self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, False)])
            self.get_logger().warn('use_sim_time ignored: the sim bridge publishes /clock')
        self._params = ParameterSnapshot(self, SimBridgeParams, on_change=self._on_params)
        p = self._params.value
        self.sim = Simulation(p)
        self._dt_ns = int(round(p.timestep_s * 1e9))
        self._sync = p.sync_inputs
        self._periods = {name: p.period_steps(name) for name in (
            'clock_rate_hz', 'joint_states_rate_hz', 'wrist_ft_rate_hz', 'odom_rate_hz', 'scan_rate_hz',
            'ground_truth_rate_hz', 'state_rate_hz', 'joy_rate_hz')}
        self._make_publishers(p)
        # Link faults (mm_sim_bridge.link_faults): seeded drops, a realtime publication delay.
        self._drop_topics = p.dropped_topics if p.drop_fraction > 0.0 else ()
        self._drop_seed, self._drop_fraction = p.drop_seed, p.drop_fraction
        self.link_dropped = {t: 0 for t in self._drop_topics}
        self._delay_topics = p.delayed_topics
        self._delay_line = (DelayLine(p.publish_delay_s / p.realtime_factor)
                            if self._delay_topics and p.publish_delay_s > 0.0 else None)
        self._step_wall = 0.0      # perf_counter time the current step is scheduled at
        # Inputs: stored by callbacks, applied by the stepping thread.
        self._cv = threading.Condition()
        self._arm_count = 0
        self._cmd_count = 0
        self._ee_count = 0
        self._pending_arm = None
        self._pending_cmd = None
        self.misses = {'arm_effort': 0, 'cmd_vel': 0, 'ee_target': 0}
        self.create_subscription(Float64MultiArray, T.ARM_EFFORT_CMD, self._on_arm, T.control_qos(),
                                 raw=True)
        self.create_subscription(Twist, T.CMD_VEL, self._on_cmd_vel, T.control_qos())
        if 'ee_target' in self._sync:
            # Only counted (the bridge does not use the target): the coordinator's reply to the
            # /joint_states of every ee_target_period_steps-th step, so it is part of the lockstep.
            self.create_subscription(PoseStamped, T.EE_TARGET, self._on_ee_target,
                                     T.control_qos())
        self._health = InputHealth(self.get_logger())
        self._health.add('arm_effort', T.ARM_EFFORT_CMD, 'arm held by the drive')
        self._health.add('cmd_vel', T.CMD_VEL, 'base braked to rest')
        # Read by the stepping thread at every step (a plain attribute).
        self._estop = Estop(self)
        self._started = threading.Event()
        self.create_service(Trigger, '/sim_bridge/start', self._on_start)
        self._reset_requested = threading.Event()
        self._resets = 0
        self.create_service(Trigger, '/sim_bridge/reset', self._on_reset)
        self._stop = threading.Event()
        self._fault = None
        self._finished = False
        self._step_time_s = 0.0
        self._step_times: list[float] = []
        self._step_parts: list[tuple] = []
        self._rtf = 0.0
        self._rtf_mark = (time.perf_counter(), 0)
        self._diag = DiagnosticsPublisher(self, hardware_id='mm_sim_bridge', rate_hz=p.diagnostics_rate_hz)
        self.create_timer(1.0 / p.diagnostics_rate_hz, self._on_diagnostics)
        self._renderer = None
        if p.render_dir and p.render_rate_hz > 0:
            from .render import FrameWriter
            self._renderer = FrameWriter(self.sim, p.render_dir, p.render_rate_hz)
        if p.autostart:
            self._started.set()
        self._thread = threading.Thread(target=self._run, name='sim_bridge_step', daemon=True)
        self._thread.start()
        self.get_logger().info(
            f'sim_bridge: mode={p.mode} lockstep_inputs={list(self._sync)} '
            f'dt={p.timestep_s}s cart={p.cart_enabled} base_fixed={p.base_fixed} '
            f'events={len(self.sim.events)} autostart={p.autostart}')

    # ------------------------------------------------------------------ publishers
    def _make_publishers(self, p: SimBridgeParams) -> None:
        # Deep writer history for the observers (topics.writer_qos: reliable, keep-last 1000)
        qos = T.writer_qos()
        self._pub_clock = self.create_publisher(Clock, T.CLOCK, qos)
        self._pub_js = self.create_publisher(JointState, T.JOINT_STATES, qos)
        self._pub_ft = self.create_publisher(WrenchStamped, T.WRIST_FT, qos)
        self._pub_odom = self.create_publisher(Odometry, T.ODOM, qos)
        self._pub_scan = self.create_publisher(LaserScan, T.SCAN, qos)
        self._pub_gt_base = self.create_publisher(PoseStamped, T.GT_BASE_POSE, qos)
        self._pub_gt_ee = self.create_publisher(PoseStamped, T.GT_EE_POSE, qos)
        self._pub_gt_cart = self.create_publisher(PoseStamped, T.GT_CART_POSE, qos)
        # The scripted joystick of the events (joy entries), stamped with the step like a
        # sensor, so that a coordinator matching /joy by stamp gives the same run every time.
        self._pub_joy = None
        if self.sim.has_joy_script:
            from sensor_msgs.msg import Joy
            self._pub_joy = self.create_publisher(Joy, T.JOY, qos)
            self._m_joy = Joy()
        self._state = NamedStatePublisher(self, '/sim_bridge/state', STATE_CHANNELS)
        # The 1 kHz streams are packed into their serialized form (mm_common.ros.cdr).
        self._clock_layout = FixedLayout(Clock(), {}, stamp='clock')
        self._js_layout = FixedLayout(JointState(name=list(T.ARM_JOINT_NAMES)),
                                      {'position': 6, 'velocity': 6, 'effort': 6})
        self._m_ft = WrenchStamped()
        self._m_ft.header.frame_id = T.FT_FRAME
        self._m_odom = Odometry()
        self._m_odom.header.frame_id = T.WORLD_FRAME
        self._m_odom.child_frame_id = T.BASE_FRAME
        # Ideal odometry (exact pose and twist); small diagonal covariances so fusers accept it.
        cov = np.zeros(36)
        cov[[0, 7, 14, 21, 28, 35]] = [1e-6, 1e-6, 1e-9, 1e-9, 1e-9, 1e-6]
        self._m_odom.pose.covariance = cov
        self._m_odom.twist.covariance = cov.copy()
        self._m_scan = LaserScan()
        self._m_scan.header.frame_id = T.LASER_FRAME
        ang = self.sim.scan_angles
        self._m_scan.angle_min = float(ang[0])
        self._m_scan.angle_max = float(ang[-1])
        self._m_scan.angle_increment = float(ang[1] - ang[0]) if len(ang) > 1 else 0.0
        self._m_scan.time_increment = 0.0
        self._m_scan.scan_time = 1.0 / p.scan_rate_hz
        self._m_scan.range_min = float(p.scan_range_min_m)
        self._m_scan.range_max = float(p.scan_range_max_m)
        self._m_gt = {k: PoseStamped() for k in ('base', 'ee', 'cart')}
        for m in self._m_gt.values():
            m.header.frame_id = T.WORLD_FRAME

    def _on_params(self, value: SimBridgeParams) -> None:
        """Dynamic update (validated by ParameterSnapshot): the simulation reads it next step."""
        if hasattr(self, 'sim'):
            self.sim.params = value

    # ------------------------------------------------------------------ callbacks (executor)
    def _on_arm(self, raw: bytes) -> None:
        """The effort command, parsed from its serialized bytes (unreadable bytes become a
        command the simulation refuses and counts)."""
        try:
            tau = parse_float64_array(raw)
        except CdrError:
            tau = _UNREADABLE
            self._health.rejected('arm_effort', 'unreadable')
        else:
            if tau.shape != (6,):
                self._health.rejected('arm_effort', 'wrong_size', f'{tau.size} values')
            elif not np.all(np.isfinite(tau)):
                self._health.rejected('arm_effort', 'non_finite')
        with self._cv:
            self._pending_arm = tau  # validated by the simulation
            self._arm_count += 1
            self._cv.notify_all()

    def _on_cmd_vel(self, msg: Twist) -> None:
        if not all(math.isfinite(v) for v in (msg.linear.x, msg.linear.y, msg.angular.z)):
            self._health.rejected('cmd_vel', 'non_finite')
        with self._cv:
            self._pending_cmd = (msg.linear.x, msg.linear.y, msg.angular.z)
            self._cmd_count += 1
            self._cv.notify_all()

    def _on_ee_target(self, msg: PoseStamped) -> None:
        with self._cv:
            self._ee_count += 1
            self._cv.notify_all()

    def _on_start(self, request, response):
        already = self._started.is_set()
        self._started.set()
        response.success = True
        response.message = 'already running' if already else 'started'
        return response

    def _on_reset(self, request, response):
        """Ask the stepping thread to reset the simulation before its next step."""
        self._reset_requested.set()
        response.success = True
        response.message = (f'reset to sim time 0 before the next step (was '
                            f'{self.sim.time:.3f} s)')
        return response

    def _reset_if_requested(self) -> None:
        """Stepping thread: the requested reset (the clock jumps back to 0)."""
        if not self._reset_requested.is_set():
            return
        self._reset_requested.clear()
        was = self.sim.time
        self.sim.reset()
        with self._cv:
            self._pending_arm = self._pending_cmd = None   # computed for the old timeline
        self._resets += 1
        self.get_logger().warning(f'simulation reset at sim {was:.3f} s: the clock jumps back '
                                  f'to 0 (reset {self._resets})')

    # ------------------------------------------------------------------ stepping thread
    def _run(self) -> None:
        try:
            while not self._stop.is_set() and not self._started.wait(0.1):
                pass
            if self.params.mode == 'realtime':
                self._run_realtime()
            else:
                self._run_lockstep()
        except Exception as exc:  # noqa: BLE001 - reported on /diagnostics, node keeps serving
            self._fault = f'{type(exc).__name__}: {exc}'
            self.get_logger().error(f'stepping stopped: {self._fault}')
        finally:
            if self._renderer is not None:  # its GL context belongs to this thread
                self._renderer.close()

    @property
    def params(self) -> SimBridgeParams:
        return self._params.value

    def _apply_pending(self) -> None:
        with self._cv:
            arm, cmd = self._pending_arm, self._pending_cmd
            self._pending_arm = self._pending_cmd = None
        if self._estop.engaged != self.sim.estop:
            self.sim.set_estop(self._estop.engaged)
        if arm is not None:
            self.sim.set_arm_effort(arm)
        if cmd is not None:
            self.sim.set_cmd_vel(*cmd)

    def _due_inputs(self, k: int) -> list[str]:
        p = self.params
        due = []
        if 'arm_effort' in self._sync and k % p.arm_command_period_steps == 0:
            due.append('arm_effort')
        if 'cmd_vel' in self._sync and k % p.base_command_period_steps == 0:
            due.append('cmd_vel')
        if 'ee_target' in self._sync and k % p.ee_target_period_steps == 0:
            due.append('ee_target')
        return due

    def _wait_for_peers(self) -> None:
        """Before the first lockstep step: wait until every synchronous input has a publisher and
        every topic it replies to has a subscriber, so step 0's sensors reach a connected
        controller (otherwise the first reply is lost to discovery and counted as a miss).
        Gives up after ``lockstep_timeout_s`` (then the first step may miss, and is counted)."""
        need = []
        if 'arm_effort' in self._sync:
            need += [lambda: self.count_publishers(T.ARM_EFFORT_CMD),
                     lambda: self._pub_js.get_subscription_count()]
        if 'cmd_vel' in self._sync:
            need += [lambda: self.count_publishers(T.CMD_VEL),
                     lambda: self._pub_odom.get_subscription_count()]
        if 'ee_target' in self._sync:
            need += [lambda: self.count_publishers(T.EE_TARGET)]
        deadline = time.monotonic() + self.params.lockstep_timeout_s
        while need and not self._stop.is_set() and time.monotonic() < deadline:
            if all(n() > 0 for n in need):
                time.sleep(0.05)  # graph first, then let the matching complete
                return
            time.sleep(0.01)
        if need and not all(n() > 0 for n in need):
            self.get_logger().warning('lockstep start: a synchronous input has no peer yet; '
                                      'the first step may count a deadline miss')

    def _run_lockstep(self) -> None:
        sim = self.sim
        self._wait_for_peers()
        while not self._stop.is_set():
            self._reset_if_requested()
            k = sim.step_count
            t0 = time.perf_counter()
            due = self._due_inputs(k)
            with self._cv:
                marks = self._input_marks()
            self._publish_due(k)
            t1 = time.perf_counter()
            if due:
                self._wait_for(due, marks)
            t2 = time.perf_counter()
            self._apply_pending()
            if self._at_end():
                return
            sim.step()
            t3 = time.perf_counter()
            self._record_step_time(t3 - t0, (t1 - t0, t2 - t1, t3 - t2))

    def _input_marks(self) -> tuple[int, int, int]:
        """The synchronous inputs' message counts (in :data:`LOCKSTEP_INPUTS` order); call with
        ``self._cv`` held."""
        return self._arm_count, self._cmd_count, self._ee_count

    def _unanswered(self, due: list[str], marks: tuple[int, int, int]) -> list[str]:
        """The inputs of ``due`` with no message since ``marks``; call with ``self._cv`` held."""
        return [name for name, c, m in zip(LOCKSTEP_INPUTS, self._input_marks(), marks)
                if name in due and c <= m]

    def _wait_for(self, due: list[str], marks: tuple[int, int, int]) -> None:
        timeout = self.params.lockstep_timeout_s
        with self._cv:
            ok = self._cv.wait_for(lambda: not self._unanswered(due, marks), timeout)
            if not ok:
                for name in self._unanswered(due, marks):
                    self.misses[name] += 1

    def _close_the_loop(self) -> None:
        """Realtime start: publish the sensors of the first step and wait until every
        synchronous input has answered them (re-publishing them every 0.1 s, for a controller
        whose reader matched late), at most ``lockstep_timeout_s``; only then does the wall
        clock start. A drive is enabled once its controller is up: the first seconds of a run
        are not spent with the arm held by the drive watchdog because a controller had not been
        matched yet (seen under load: the arm controller's first tick 1.1 s after the start)."""
        self._wait_for_peers()
        due = self._due_inputs(self.sim.step_count)
        if not due:
            return
        with self._cv:
            marks = self._input_marks()
        deadline = time.monotonic() + self.params.lockstep_timeout_s
        while not self._stop.is_set() and time.monotonic() < deadline:
            self._step_wall = time.perf_counter()
            self._publish_due(self.sim.step_count)
            if self._wait_answered(due, marks, 0.1):
                return
        if not self._stop.is_set():
            self.get_logger().warning(f'realtime start: no answer to the first step from '
                                      f'{", ".join(due)} within lockstep_timeout_s; stepping '
                                      'anyway (the drive watchdog holds the arm meanwhile)')

    def _pump_delayed(self, now: float, until: float) -> float:
        """Publish the delayed samples due by ``now``; the time to wait from ``now`` until
        ``until`` or the next one's due time, whichever comes first [s] (perf_counter)."""
        line = self._delay_line
        if line is None:
            return until - now
        line.pump(now)
        nxt = line.next_due()
        return (until if nxt is None else min(until, nxt)) - now

    def _wait_answered(self, due: list[str], marks, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] until ``due`` have answered; delayed samples go out on time
        meanwhile (the realtime start, whose first /joint_states may be one of them)."""
        end = time.perf_counter() + timeout
        while True:
            now = time.perf_counter()
            wait = self._pump_delayed(now, end)
            with self._cv:
                if self._cv.wait_for(lambda: not self._unanswered(due, marks), max(wait, 0.0)):
                    return True
            if time.perf_counter() >= end:
                return False

    def _sleep_until(self, target: float) -> None:
        """Sleep until ``target`` (perf_counter s), publishing the delayed samples as they fall
        due."""
        while True:
            now = time.perf_counter()
            wait = self._pump_delayed(now, target)
            if now >= target:
                return
            time.sleep(max(wait, 0.0))

    def _run_realtime(self) -> None:
        sim = self.sim
        self._close_the_loop()
        wall0 = time.perf_counter()
        k0 = sim.step_count
        while not self._stop.is_set():
            if self._reset_requested.is_set():
                self._reset_if_requested()
                wall0, k0 = time.perf_counter(), sim.step_count
            k = sim.step_count
            t0 = time.perf_counter()
            self._step_wall = wall0 + (k - k0) * self.params.timestep_s / self.params.realtime_factor
            self._publish_due(k)
            t1 = time.perf_counter()
            self._apply_pending()
            if self._at_end():
                return
            sim.step()
            t3 = time.perf_counter()
            self._record_step_time(t3 - t0, (t1 - t0, 0.0, t3 - t1))
            target = wall0 + (sim.step_count - k0) * self.params.timestep_s / self.params.realtime_factor
            delay = target - time.perf_counter()
            if delay > 0:
                self._sleep_until(target)
            elif delay < -0.1:  # fell behind by > 100 ms: count it and re-anchor
                self.misses['realtime'] = self.misses.get('realtime', 0) + 1
                wall0, k0 = time.perf_counter(), sim.step_count

    def _at_end(self) -> bool:
        p = self.params
        if p.max_sim_time_s > 0 and self.sim.time >= p.max_sim_time_s - 1e-12:
            self._finished = True
            return True
        return False

    def _record_step_time(self, dt: float, parts=(0.0, 0.0, 0.0)) -> None:
        """One step's wall time [s] and its parts (publish, wait for inputs, apply + physics)."""
        self._step_time_s = dt
        st = self._step_times
        st.append(dt)
        self._step_parts.append(parts)
        if len(st) > 2000:
            del st[:1000]
            del self._step_parts[:1000]

    # ------------------------------------------------------------------ publishing
    def _publish_due(self, k: int) -> None:
        per = self._periods
        sim = self.sim
        dt_ns = self._dt_ns
        if k % per['clock_rate_hz'] == 0:
            self._pub_clock.publish(self._clock_layout.pack(k * dt_ns))
        if self._pub_joy is not None and k % per['joy_rate_hz'] == 0:
            m = self._m_joy
            _set_stamp(m.header.stamp, k, dt_ns)
            axes, buttons = sim.joy if sim.joy is not None else ([], [])
            m.axes, m.buttons = [float(a) for a in axes], [int(b) for b in buttons]
            self._pub_joy.publish(m)
        if k % per['joint_states_rate_hz'] == 0:
            q, dq, tau = sim.joint_state()
            self._send('joint_states', k, self._pub_js, self._js_layout.pack(k * dt_ns, q, dq, tau))
        if k % per['wrist_ft_rate_hz'] == 0:
            w = sim.wrist_ft()
            m = self._m_ft
            _set_stamp(m.header.stamp, k, dt_ns)
            f, tq = m.wrench.force, m.wrench.torque
            f.x, f.y, f.z = float(w[0]), float(w[1]), float(w[2])
            tq.x, tq.y, tq.z = float(w[3]), float(w[4]), float(w[5])
            self._send('wrist_ft', k, self._pub_ft, m)
        if k % per['odom_rate_hz'] == 0:
            x, y, yaw = sim.base_pose()
            vx, vy, wz = sim.base_twist()
            m = self._m_odom
            _set_stamp(m.header.stamp, k, dt_ns)
            pp = m.pose.pose
            pp.position.x, pp.position.y = float(x), float(y)
            pp.orientation.z, pp.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            tw = m.twist.twist
            tw.linear.x, tw.linear.y, tw.angular.z = float(vx), float(vy), float(wz)
            self._send('odom', k, self._pub_odom, m)
        if k % per['scan_rate_hz'] == 0:
            r = sim.scan()
            m = self._m_scan
            _set_stamp(m.header.stamp, k, dt_ns)
            m.ranges = array.array('f', r.astype(np.float32).tobytes())
            self._send('scan', k, self._pub_scan, m)
        if k % per['ground_truth_rate_hz'] == 0:
            self._publish_ground_truth(k)
        if k % per['state_rate_hz'] == 0:
            self._publish_state(k)
        if self._renderer is not None:
            self._renderer.maybe_write()

    def _send(self, topic: str, k: int, pub, msg) -> None:
        """Publish the step-k sample of ``topic`` now, drop it (link fault, counted), or send it
        through the delay line (serialized: the message objects are reused). The sensor was read
        either way, so the noise streams are those of a run without the fault."""
        if topic in self._drop_topics and dropped(self._drop_seed, topic, k, self._drop_fraction):
            self.link_dropped[topic] += 1
            return
        if self._delay_line is None or topic not in self._delay_topics:
            pub.publish(msg)
            return
        if not isinstance(msg, bytes):
            msg = serialize_message(msg)
        self._delay_line.push(pub.publish, msg, self._step_wall)

    def _publish_ground_truth(self, k: int) -> None:
        sim = self.sim
        for key, pub, pose in (('base', self._pub_gt_base, sim.base_pose()),
                               ('cart', self._pub_gt_cart, sim.cart_pose() if sim.has_cart else None)):
            if pose is None:
                continue
            m = self._m_gt[key]
            _set_stamp(m.header.stamp, k, self._dt_ns)
            m.pose.position.x, m.pose.position.y, m.pose.position.z = float(pose[0]), float(pose[1]), 0.0
            m.pose.orientation.z, m.pose.orientation.w = math.sin(pose[2] / 2), math.cos(pose[2] / 2)
            pub.publish(m)
        pos, R = sim.ee_pose()
        qx, qy, qz, qw = quat_xyzw_from_matrix(R)
        m = self._m_gt['ee']
        _set_stamp(m.header.stamp, k, self._dt_ns)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(pos[0]), float(pos[1]),
                                                                   float(pos[2]))
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = float(qx), float(qy), float(qz), float(qw)
        self._pub_gt_ee.publish(m)

    def _state_values(self) -> list[float]:
        sim = self.sim
        c = sim.counters
        return [sim.step_count, sim.time, self._rtf, 1e6 * self._step_time_s,
                sum(self.misses.values()), self.misses['arm_effort'], self.misses['cmd_vel'],
                float(sim.base_saturated.any()), sim.base_force_body[0], sim.base_force_body[1],
                sim.base_force_body[2], float(sim.arm_holding), float(sim.grasp_engaged),
                float(sim.cart_slipping), c.arm_refused, c.arm_clamped, c.base_refused,
                c.base_clamped, len(sim.event_log)]

    def _publish_state(self, k: int) -> None:
        stamp = Time()
        _set_stamp(stamp, k, self._dt_ns)
        self._state.publish(self._state_values(), stamp=stamp)

    # ------------------------------------------------------------------ diagnostics (executor)
    def _on_diagnostics(self) -> None:
        now = time.perf_counter()
        t_mark, k_mark = self._rtf_mark
        k = self.sim.step_count
        if now > t_mark:
            self._rtf = (k - k_mark) * self.params.timestep_s / (now - t_mark)
        self._rtf_mark = (now, k)
        sim = self.sim
        c = sim.counters
        # Worst first: warnings stay visible after the run finished.
        if self._fault:
            status = BridgeStatus.FAULT
        elif sum(self.misses.values()) > 0:
            status = BridgeStatus.DEADLINE_MISSES
        elif sim.estop:
            status = BridgeStatus.ESTOP
        elif c.arm_refused or c.arm_clamped or c.base_refused or c.base_clamped:
            status = BridgeStatus.BAD_COMMANDS
        elif not self._started.is_set():
            status = BridgeStatus.WAITING_FOR_START
        elif self._finished:
            status = BridgeStatus.FINISHED
        else:
            status = BridgeStatus.RUNNING
        st = sorted(self._step_times[-1000:])
        p50 = 1e6 * st[len(st) // 2] if st else 0.0
        p99 = 1e6 * st[min(len(st) - 1, int(0.99 * len(st)))] if st else 0.0
        values = {'mode': self.params.mode, 'sim_time_s': sim.time, 'step': k, 'rtf': self._rtf,
                  'tick_p50_us': p50, 'tick_p99_us': p99, 'tick_max_us': 1e6 * max(st) if st else 0.0,
                  'deadline_misses_arm': self.misses['arm_effort'],
                  'deadline_misses_cmd_vel': self.misses['cmd_vel'],
                  'deadline_misses_ee_target': self.misses['ee_target'],
                  'deadline_misses_realtime': self.misses.get('realtime', 0),
                  'arm_commands': c.arm_received, 'arm_refused': c.arm_refused,
                  'arm_clamped': c.arm_clamped, 'base_commands': c.base_received,
                  'base_refused': c.base_refused, 'base_clamped': c.base_clamped,
                  'arm_holding': sim.arm_holding, 'grasp_engaged': sim.grasp_engaged,
                  'estop': sim.estop, 'resets': self._resets,
                  'events_applied': len(sim.event_log)}
        if self._started.is_set():     # after the end: the state of the last step
            self._health.set_stale('arm_effort', sim.arm_command_stale)
            self._health.set_stale('cmd_vel', sim.cmd_vel_stale)
        values.update(self._health.diagnostics())
        values.update({k2: v for k2, v in self._estop.diagnostics().items() if k2 != 'estop'})
        values['drive_guarded'] = c.drive_guarded
        values.update({f'dropped.{t}': n for t, n in self.link_dropped.items()})
        if self._delay_line is not None:
            late = sorted(self._delay_line.lateness_s)
            values['delayed_published'] = self._delay_line.published
            values['delay_s'] = self.params.publish_delay_s       # sim time
            if late:
                values['delay_lateness_p50_us'] = 1e6 * late[len(late) // 2]
                values['delay_lateness_p99_us'] = 1e6 * late[min(len(late) - 1, int(0.99 * len(late)))]
        parts = np.array(self._step_parts[-1000:]) if self._step_parts else np.zeros((1, 3))
        for i, name in enumerate(('publish', 'wait', 'physics')):
            values[f'{name}_p50_us'] = float(1e6 * np.median(parts[:, i]))
        values.update({f'base_{k2}': v for k2, v in sim.base_loop_status().items()})
        if self._fault:
            values['fault'] = self._fault
        # Stamped with sim time like every other bridge message (its own clock is wall time).
        self._diag.publish(status, values, force=True, stamp=s_to_stamp(sim.time))

    def destroy_node(self):
        if self._delay_line is not None:
            self._delay_line.close()
        self._stop.set()
        self._started.set()
        with self._cv:
            self._cv.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        return super().destroy_node()


main = main_for(SimBridgeNode)
