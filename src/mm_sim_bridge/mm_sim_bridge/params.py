"""``SimBridgeParams``: every parameter of the sim_bridge node, one frozen dataclass (ROS-free).

Fields carry the metadata :mod:`mm_common.ros.params` reads (``description`` with the unit,
``range``, ``read_only``), so the node declares them with ``ParameterSnapshot``; the simulation,
tests and benches build the dataclass directly without importing rclpy.
"""
from __future__ import annotations

import dataclasses
import math

import yaml

from mm_common import puma560 as PM
from mm_common import puma560_params as P
from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field

from .link_faults import DROPPABLE_TOPICS

LOCKSTEP_INPUTS = ('arm_effort', 'cmd_vel', 'ee_target')
MODES = ('lockstep', 'realtime')
EVENT_ACTIONS = ('place_obstacle', 'remove_obstacle', 'grasp', 'set_slip_patch', 'block_base',
                 'release_base', 'joy', 'laser_dropout', 'laser_restore')
OBSTACLE_POOL = 8   # mocap boxes in the scene (model.SceneParams.n_obstacles)


_f = float_field   # short names for the long field table below
_v = field


class InvalidEvent(InvalidParameter):
    """A scenario event is malformed; the message names the event and what is valid."""


def parse_events(text: str) -> list[dict]:
    """Parse and validate the ``events`` parameter (a YAML list of ``{t, action, ...}``).

    Returns:
        The events sorted by time (stable), each a dict with float ``t`` [sim s].

    Raises:
        InvalidEvent: not a list, a missing/negative ``t``, an unknown action or bad fields.
    """
    try:
        data = yaml.safe_load(text) if text and text.strip() else []
    except yaml.YAMLError as exc:
        raise InvalidEvent(f'events is not valid YAML: {exc}') from exc
    if data is None:
        data = []
    if not isinstance(data, list):
        raise InvalidEvent(f'events must be a YAML list of {{t, action, ...}}, got {type(data).__name__}')
    out = []
    for i, ev in enumerate(data):
        if not isinstance(ev, dict) or 't' not in ev or 'action' not in ev:
            raise InvalidEvent(f'event {i} must be a mapping with t and action, got {ev!r}')
        try:
            t = float(ev['t'])
        except (TypeError, ValueError) as exc:
            raise InvalidEvent(f'event {i}: t must be a number [sim s], got {ev["t"]!r}') from exc
        if not math.isfinite(t) or t < 0:
            raise InvalidEvent(f'event {i}: t must be finite and >= 0, got {t}')
        action = ev['action']
        if action not in EVENT_ACTIONS:
            raise InvalidEvent(f'event {i}: unknown action {action!r}; valid: {EVENT_ACTIONS}')
        ev = dict(ev, t=t)
        if action == 'place_obstacle':
            if 'ahead_m' in ev:
                # Near face ahead_m in front of the base's front (frame base, centred on y).
                if ev.get('frame', 'base') != 'base' or 'x' in ev:
                    raise InvalidEvent(f'event {i}: ahead_m is relative to the base front: use it '
                                       'with frame: base and without x')
                ev['frame'] = 'base'
                ev['ahead_m'] = float(ev['ahead_m'])
                ev.setdefault('y', 0.0)
                ev['x'] = 0.0
            for k in ('name', 'x', 'y'):
                if k not in ev:
                    raise InvalidEvent(f'event {i} (place_obstacle) needs {k} (or ahead_m)')
            size = ev.get('size', [0.3, 0.3, 0.5])
            if (not isinstance(size, (list, tuple)) or len(size) != 3
                    or not all(isinstance(s, (int, float)) and s > 0 for s in size)):
                raise InvalidEvent(f'event {i}: size must be [sx, sy, sz] > 0 [m], got {size!r}')
            ev['size'] = [float(s) for s in size]
            if ev.get('frame', 'world') not in ('world', 'base'):
                raise InvalidEvent(f'event {i}: frame must be world or base, got {ev["frame"]!r}')
            ev.setdefault('frame', 'world')
            for k in ('x', 'y', 'yaw'):
                ev[k] = float(ev.get(k, 0.0))
        elif action == 'remove_obstacle':
            if 'name' not in ev:
                raise InvalidEvent(f'event {i} (remove_obstacle) needs name')
        elif action == 'grasp':
            if not isinstance(ev.get('engage'), bool):
                raise InvalidEvent(f'event {i} (grasp) needs engage: true|false')
        elif action == 'set_slip_patch':
            for k in ('x0', 'y0', 'x1', 'y1', 'mu'):
                if k not in ev:
                    raise InvalidEvent(f'event {i} (set_slip_patch) needs {k}')
                ev[k] = float(ev[k])
            if ev['mu'] < 0:
                raise InvalidEvent(f'event {i}: mu must be >= 0')
        elif action == 'joy':
            ev['axes'], ev['buttons'] = _joy_fields(ev, i)
        out.append(ev)
    out.sort(key=lambda e: e['t'])
    return out


def _joy_fields(ev: dict, i: int) -> tuple[list, list]:
    """The ``axes`` (floats in [-1, 1]) and ``buttons`` (0/1) of a ``joy`` event."""
    axes, buttons = ev.get('axes', []), ev.get('buttons', [])
    if not isinstance(axes, (list, tuple)) or not all(
            isinstance(a, (int, float)) and not isinstance(a, bool) and -1.0 <= a <= 1.0
            for a in axes):
        raise InvalidEvent(f'event {i} (joy): axes must be a list of numbers in [-1, 1], got '
                           f'{axes!r}')
    if not isinstance(buttons, (list, tuple)) or not all(b in (0, 1) for b in buttons):
        raise InvalidEvent(f'event {i} (joy): buttons must be a list of 0/1, got {buttons!r}')
    return [float(a) for a in axes], [int(b) for b in buttons]


@dataclasses.dataclass(frozen=True)
class SimBridgeParams:
    """Parameters of the sim_bridge node (see docs/mm_sim_bridge.md for the full table)."""

    # --- mode and lockstep -------------------------------------------------------------------
    mode: str = _v('lockstep', 'lockstep | realtime', read_only=True)
    lockstep_inputs: tuple = _v(('none',), "synchronous inputs waited for in lockstep: subset of "
                                "['arm_effort', 'cmd_vel', 'ee_target'], or ['none']", read_only=True)
    arm_command_period_steps: int = _v(1, 'arm effort command due every N steps (reply to /joint_states)',
                                       read_only=True)
    base_command_period_steps: int = _v(10, '/cmd_vel due every N steps (reply to /odom)', read_only=True)
    ee_target_period_steps: int = _v(5, '/ee_target (the coordinator) due every N steps (reply to the '
                                     '/joint_states of those steps; a multiple of their period)',
                                     read_only=True)
    lockstep_timeout_s: float = _f(2.0, 'wall time an input may be late before a deadline miss [s]',
                                   1e-4, 60.0)
    autostart: bool = _v(True, 'start stepping at once (false: wait for /sim_bridge/start)',
                         read_only=True)
    realtime_factor: float = _f(1.0, 'realtime mode: sim seconds per wall second', 0.01, 100.0)
    max_sim_time_s: float = _f(0.0, 'stop stepping at this sim time (0 = never) [s]', 0.0, 1e6)
    seed: int = _v(0, 'seed of the sensor noise generators', read_only=True)
    timestep_s: float = _f(0.001, 'physics step [s]', 1e-4, 0.01, read_only=True)
    # --- publication rates (sim time) -------------------------------------------------------
    clock_rate_hz: float = _f(100.0, '/clock rate [Hz]; nodes with use_sim_time see sim time '
                              'advance in steps of its period (controllers run on their stamped '
                              'inputs, not on /clock); 1000 = every step', 1.0, 1000.0,
                              read_only=True)
    joint_states_rate_hz: float = _f(1000.0, '/joint_states rate [Hz]', 1.0, 1000.0, read_only=True)
    wrist_ft_rate_hz: float = _f(1000.0, '/wrist_ft rate [Hz]', 1.0, 1000.0, read_only=True)
    odom_rate_hz: float = _f(100.0, '/odom rate [Hz]', 1.0, 1000.0, read_only=True)
    scan_rate_hz: float = _f(20.0, '/scan rate [Hz]', 1.0, 100.0, read_only=True)
    ground_truth_rate_hz: float = _f(100.0, '/sim/ground_truth/* rate [Hz]', 1.0, 1000.0, read_only=True)
    state_rate_hz: float = _f(100.0, '/sim_bridge/state rate [Hz]', 1.0, 1000.0, read_only=True)
    diagnostics_rate_hz: float = _f(2.0, '/diagnostics rate [Hz, wall]', 0.1, 10.0)
    # --- initial conditions ----------------------------------------------------------------
    initial_base_pose: tuple = _v((0.0, 0.0, 0.0), 'base x [m], y [m], yaw [rad] in odom', read_only=True)
    initial_arm_q: tuple = _v((0.0, math.pi / 4, -math.pi, 0.0, math.pi / 4, 0.0), 'arm joint angles [rad] (standard DH)',
                              read_only=True)
    cart_enabled: bool = _v(False, 'include the cart in the scene', read_only=True)
    initial_cart_pose: tuple = _v((1.756, -0.150, 0.0), 'cart axle midpoint x [m], y [m], heading [rad] '
                                  '(default: handle at the default tool point)', read_only=True)
    grasp_at_start: bool = _v(False, 'engage the gripper-handle weld at t = 0', read_only=True)
    events: str = _v('[]', 'YAML list of {t: sim s, action: place_obstacle|remove_obstacle|grasp|'
                     'set_slip_patch|block_base|release_base|joy|laser_dropout|laser_restore, ...}',
                     read_only=True)
    joy_rate_hz: float = _f(50.0, '/joy rate [Hz] of the scripted joystick (published only when '
                            'events has joy entries: the newest axes and buttons, stamped with '
                            'the step)', 1.0, 1000.0, read_only=True)
    # --- arm ---------------------------------------------------------------------------------
    friction_scale: float = _f(1.0, 'scale of the PUMA viscous and Coulomb friction (1 = Corke)',
                               0.0, 10.0, read_only=True)
    tool_offset_m: float = _f(PM.DEFAULT_TOOL_OFFSET_M, 'tool point along the flange z axis [m]',
                              0.06, 0.5, read_only=True)
    ft_mass_kg: float = _f(0.10, 'F/T sensor mass [kg]', 0.0, 5.0, read_only=True)
    gripper_mass_kg: float = _f(0.20, 'gripper mass [kg]', 0.0, 5.0, read_only=True)
    arm_hold_without_command: bool = _v(True, 'hold the arm with gravity-compensated PD until an '
                                        'effort command arrives and after it goes stale')
    arm_hold_kp: float = _f(400.0, 'hold PD stiffness [N m/rad]', 0.0, 1e5)
    arm_hold_kd: float = _f(40.0, 'hold PD damping [N m s/rad]', 0.0, 1e4)
    arm_command_timeout_s: float = _f(0.02, 'sim time without an arm command before the drive '
                                      'watchdog holds the arm [s]',
                                      0.002, 1e3)
    # --- base ---------------------------------------------------------------------------------
    base_fixed: bool = _v(False, 'weld the base to the world (arm experiments)', read_only=True)
    base_mass_kg: float = _f(160.0, 'base mass incl. pedestal [kg]', 1.0, 2000.0, read_only=True)
    base_max_lin_vel_mps: float = _f(1.0, 'commanded linear speed limit per axis [m/s]', 0.0, 10.0)
    base_max_ang_vel_radps: float = _f(1.5, 'commanded yaw rate limit [rad/s]', 0.0, 10.0)
    base_max_lin_acc_mps2: float = _f(2.0, 'velocity-loop reference acceleration limit [m/s^2]', 0.01, 50.0)
    base_max_ang_acc_radps2: float = _f(4.0, 'velocity-loop reference yaw acceleration limit [rad/s^2]',
                                        0.01, 100.0)
    base_vel_kp_per_s: float = _f(40.0, 'velocity loop proportional gain [1/s]', 0.0, 1000.0)
    base_vel_ki_per_s2: float = _f(200.0, 'velocity loop integral gain [1/s^2]', 0.0, 1e5)
    base_force_limit_n: float = _f(400.0, 'drive force limit per base-frame axis [N]', 1.0, 1e5,
                                   read_only=True)
    base_torque_limit_nm: float = _f(120.0, 'drive yaw torque limit [N m]', 1.0, 1e5, read_only=True)
    cmd_vel_timeout_s: float = _f(0.5, 'sim time without /cmd_vel before the base stops [s]', 0.01, 1e3)
    # --- laser ----------------------------------------------------------------------------------
    scan_beams: int = _v(360, 'beams per scan', read_only=True)
    scan_angle_min_rad: float = _f(-math.pi / 2, 'first beam angle [rad]', -math.pi, math.pi, read_only=True)
    scan_angle_max_rad: float = _f(math.pi / 2, 'last beam angle [rad]', -math.pi, math.pi, read_only=True)
    scan_range_min_m: float = _f(0.05, 'minimum range [m]', 0.0, 10.0)
    scan_range_max_m: float = _f(8.0, 'maximum range [m]', 0.1, 100.0)
    scan_resolution_m: float = _f(0.05, 'range quantisation step [m] (0 = none)', 0.0, 1.0)
    scan_noise_std_m: float = _f(0.01, 'range noise standard deviation before quantisation [m]', 0.0, 1.0)
    # --- F/T ---------------------------------------------------------------------------------
    ft_noise_force_std_n: float = _f(0.2, 'F/T force noise standard deviation [N]', 0.0, 100.0)
    ft_noise_torque_std_nm: float = _f(0.01, 'F/T torque noise standard deviation [N m]', 0.0, 10.0)
    ft_bias_force_n: tuple = _v((0.0, 0.0, 0.0), 'F/T force bias in the sensor frame [N]')
    ft_bias_torque_nm: tuple = _v((0.0, 0.0, 0.0), 'F/T torque bias in the sensor frame [N m]')
    # --- cart ------------------------------------------------------------------------------------
    cart_mass_kg: float = _f(45.0, 'cart mass [kg] (dissertation §6.4)', 1.0, 1000.0, read_only=True)
    cart_handle_length_m: float = _f(0.89, 'axle midpoint to handle [m] (dissertation §6.4)', 0.2, 3.0,
                                     read_only=True)
    cart_handle_height_m: float = _f(1.035, 'handle bar height above the floor [m] (default: the '
                                     'default tool height)', 0.3, 1.6, read_only=True)
    cart_mu_lateral: float = _f(0.8, 'fixed-wheel lateral friction coefficient', 0.0, 5.0)
    cart_rolling_coeff: float = _f(0.02, 'rolling resistance coefficient (force / normal load)', 0.0, 1.0)
    cart_static_coeff: float = _f(0.06, 'breakaway (static) resistance coefficient', 0.0, 2.0)
    cart_breakaway_speed_mps: float = _f(0.02, 'speed scale of the static-to-rolling transition [m/s]',
                                         1e-4, 1.0)
    # --- link faults (mm_sim_bridge.link_faults; docs/fault_handling.md) ---------------------
    drop_topics: tuple = _v(('none',), "topics some of whose publications are dropped: subset of "
                            "['joint_states', 'wrist_ft', 'odom', 'scan'], or ['none']", read_only=True)
    drop_fraction: float = _f(0.0, 'share of the drop_topics publications dropped (each one '
                              'independently, seeded by drop_seed and the step)', 0.0, 0.9,
                              read_only=True)
    drop_seed: int = _v(0, 'seed of the publication drops', read_only=True)
    delay_topics: tuple = _v(('none',), "realtime mode: topics published publish_delay_s late: "
                             "subset of ['joint_states', 'wrist_ft', 'odom', 'scan'], or ['none']",
                             read_only=True)
    publish_delay_s: float = _f(0.0, 'realtime mode: delay of the delay_topics publications, in '
                                'sim time (publish_delay_s / realtime_factor of wall time) [s]',
                                0.0, 0.1, read_only=True)
    # --- rendering ------------------------------------------------------------------------------
    render_dir: str = _v('', 'save PNG frames of the scene here (empty = off)', read_only=True)
    render_rate_hz: float = _f(0.0, 'frame rate of saved frames [Hz, sim] (0 = off)', 0.0, 60.0,
                               read_only=True)

    def __post_init__(self):
        if self.mode not in MODES:
            raise InvalidParameter(f'mode must be one of {MODES}, got {self.mode!r}')
        inputs = tuple(self.lockstep_inputs)
        if inputs != ('none',) and any(i not in LOCKSTEP_INPUTS for i in inputs):
            raise InvalidParameter(f'lockstep_inputs must be a subset of {list(LOCKSTEP_INPUTS)} '
                                   f"or ['none'], got {list(inputs)}")
        for name in ('arm_command_period_steps', 'base_command_period_steps',
                     'ee_target_period_steps', 'scan_beams'):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise InvalidParameter(f'{name} must be an integer >= 1, got {v!r}')
        step_hz = 1.0 / self.timestep_s
        for name in ('clock_rate_hz', 'joint_states_rate_hz', 'wrist_ft_rate_hz', 'odom_rate_hz',
                     'scan_rate_hz', 'ground_truth_rate_hz', 'state_rate_hz', 'joy_rate_hz'):
            n = step_hz / getattr(self, name)
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise InvalidParameter(f'{name} must divide the step rate {step_hz:g} Hz, got '
                                       f'{getattr(self, name)}')
        if 'arm_effort' in inputs and self.period_steps('joint_states_rate_hz') != self.arm_command_period_steps:
            raise InvalidParameter('arm_command_period_steps must equal the /joint_states period in '
                                   'steps (the arm command is the reply to /joint_states)')
        if 'cmd_vel' in inputs and self.period_steps('odom_rate_hz') != self.base_command_period_steps:
            raise InvalidParameter('base_command_period_steps must equal the /odom period in steps '
                                   '(odom_rate_hz must be step rate / base_command_period_steps)')
        if 'ee_target' in inputs and self.ee_target_period_steps % self.period_steps('joint_states_rate_hz'):
            raise InvalidParameter('ee_target_period_steps must be a multiple of the /joint_states '
                                   'period in steps (the target is the reply to a /joint_states)')
        for name, n in (('initial_base_pose', 3), ('initial_arm_q', 6), ('initial_cart_pose', 3),
                        ('ft_bias_force_n', 3), ('ft_bias_torque_nm', 3)):
            v = tuple(getattr(self, name))
            if len(v) != n or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v):
                raise InvalidParameter(f'{name} must be {n} finite numbers, got {list(v)}')
        lo, hi = P.joint_limits()
        for i, q in enumerate(self.initial_arm_q):
            if not lo[i] <= q <= hi[i]:
                raise InvalidParameter(f'initial_arm_q[{i}] = {q} outside the joint limits '
                                       f'[{lo[i]:.4f}, {hi[i]:.4f}] rad')
        if self.scan_angle_max_rad <= self.scan_angle_min_rad:
            raise InvalidParameter('scan_angle_max_rad must exceed scan_angle_min_rad')
        if self.scan_range_max_m <= self.scan_range_min_m:
            raise InvalidParameter('scan_range_max_m must exceed scan_range_min_m')
        if self.tool_offset_m <= 0.05:
            raise InvalidParameter('tool_offset_m must exceed the F/T sensor offset 0.05 m')
        for name in ('drop_topics', 'delay_topics'):
            v = tuple(getattr(self, name))
            if v != ('none',) and any(t not in DROPPABLE_TOPICS for t in v):
                raise InvalidParameter(f'{name} must be a subset of {list(DROPPABLE_TOPICS)} or '
                                       f"['none'], got {list(v)}")
        drops = set(self.dropped_topics)
        if drops and self.drop_fraction > 0.0:
            # a dropped sample that a lockstep reply answers would be a deadline miss every time
            for topic, needs in (('joint_states', ('arm_effort', 'ee_target')), ('odom', ('cmd_vel',))):
                if topic in drops and any(n in inputs for n in needs):
                    raise InvalidParameter(f'drop_topics: {topic} cannot be dropped with the '
                                           f'lockstep inputs {list(inputs)} (its reply would '
                                           'never come)')
        if self.delayed_topics and self.publish_delay_s > 0.0 and self.mode != 'realtime':
            raise InvalidParameter('publish_delay_s > 0 needs mode realtime (in lockstep a delay '
                                   'changes only the wall time)')
        events = parse_events(self.events)  # raises InvalidEvent
        if not self.cart_enabled and (self.grasp_at_start or any(e['action'] == 'grasp' for e in events)):
            raise InvalidEvent('grasp events and grasp_at_start need cart_enabled: true')
        if self.base_fixed and any(e['action'] in ('block_base', 'release_base') for e in events):
            raise InvalidEvent('block_base and release_base need a moving base (base_fixed: false)')
        names = {e['name'] for e in events if e['action'] == 'place_obstacle'}
        if len(names) > OBSTACLE_POOL:
            raise InvalidEvent(f'{len(names)} distinct obstacle names; the pool holds {OBSTACLE_POOL} '
                               '(reuse names, or remove and place again)')

    @property
    def sync_inputs(self) -> tuple:
        return () if tuple(self.lockstep_inputs) == ('none',) else tuple(self.lockstep_inputs)

    @property
    def dropped_topics(self) -> tuple:
        return () if tuple(self.drop_topics) == ('none',) else tuple(self.drop_topics)

    @property
    def delayed_topics(self) -> tuple:
        return () if tuple(self.delay_topics) == ('none',) else tuple(self.delay_topics)

    def period_steps(self, rate_field: str) -> int:
        """Publication period of ``rate_field`` in physics steps."""
        return int(round(1.0 / (self.timestep_s * getattr(self, rate_field))))
