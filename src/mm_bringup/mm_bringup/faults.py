"""Fault injection of a scenario run: the ``faults:`` block, its player and its observer.

A scenario (or ``mm-scenario run --set``-free: the block lives in the YAML) lists faults in sim
time (docs/fault_handling.md has the user's view)::

    faults:
      - {t: 1.0, kill: sim_bridge, observe_s: 3.0}        # SIGKILL the process at sim 1.0 s
      - {t: 4.0, kill: coordinator, restart_after_s: 1.0}  # ... and start it again 1 s later
      - {t: 0.5, malformed: [/joint_states, /ee_target], rate_hz: 100, until: 5.0}
      - {t: 4.0, rearm: [arm_controller, sim_bridge]}      # call NODE/rearm (std_srvs/Trigger)

* ``kill: NODE`` sends SIGKILL to the node's process when sim time passes ``t``; the runner does
  not count that death as a failure, stops following /clock (a killed bridge stops it) and
  watches ``observe_s`` more seconds of wall time, then tears down as usual (SIGINT first), so
  the exit status of every other node is the one it gives a user's Ctrl-C after the fault.
  With ``restart_after_s`` the runner starts the node again, with the same command and
  environment, that many seconds of wall time after the kill, and the run goes on to its
  duration (the restarted process is then judged like any other: it must exit 0).
* ``malformed: [TOPIC, ...]`` publishes, from ``t`` to ``until`` at ``rate_hz`` (sim time), one
  malformed message per topic per period, cycling through that type's defects
  (:data:`DEFECTS`: NaN, Inf, wrong sizes, wrong joint names, wrong frame, zero quaternion,
  huge values; a joystick's axes beyond +-1, too few axes or buttons; a laser scan's ranges
  that do not match its angles), stamped with the current sim time. ``frame`` (default
  ``arm_base``) is the frame of the defects that are not about the frame (one entry per frame:
  ``ft_sensor`` for /wrist_ft, ``laser`` for /scan, ``odom`` for /wrench_target).
* ``rearm: [NODE, ...]`` calls each node's ``/<NODE>/rearm`` service (std_srvs/Trigger, the
  e-stop release of :mod:`mm_common.ros.estop`) when sim time passes ``t`` and records the sim
  time of the call, the answer (``success``, ``message``) and the sim time of the answer. The
  e-stop itself is a scenario event (``events:`` with ``topic: /estop``, ``latched: true``).
* ``reset: NODE`` (the bridge) calls ``/<NODE>/reset`` (std_srvs/Trigger) once when sim time
  passes ``t``, recorded like a re-arm: the simulation starts over and the sim clock jumps back
  to 0; the run then follows the new clock to the duration.

:class:`FaultObserver` records, with the runner's wall clock, what the run's nodes did: the last
command on each actuator topic, every command that was not finite or beyond the limits, the
first /diagnostics of each node naming a stale input after a kill, and the rejection counters;
:func:`write_record` puts it with the exit codes in ``DIR/faults.json``, which
:mod:`mm_bringup.evaluation.faults` checks.
"""
from __future__ import annotations

import json
import math
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ScenarioError

#: topic -> message type of the topics ``malformed`` knows.
TOPIC_TYPES = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/ee_target': 'geometry_msgs/msg/PoseStamped',
    '/ee_target/twist': 'geometry_msgs/msg/TwistStamped',
    '/ee_target/accel': 'geometry_msgs/msg/AccelStamped',
    '/base_target': 'geometry_msgs/msg/PoseStamped',
    '/base_target/twist': 'geometry_msgs/msg/TwistStamped',
    '/odom': 'nav_msgs/msg/Odometry',
    '/wrist_ft': 'geometry_msgs/msg/WrenchStamped',
    '/wrench_target': 'geometry_msgs/msg/WrenchStamped',
    '/scan': 'sensor_msgs/msg/LaserScan',
    '/joy': 'sensor_msgs/msg/Joy',
}
#: message type -> the defects cycled through.
DEFECTS = {
    'sensor_msgs/msg/JointState': ('nan', 'inf', 'wrong_size', 'wrong_names', 'huge'),
    'geometry_msgs/msg/PoseStamped': ('nan', 'inf', 'wrong_frame', 'zero_quaternion', 'huge'),
    'geometry_msgs/msg/TwistStamped': ('nan', 'inf', 'wrong_frame', 'huge'),
    'geometry_msgs/msg/AccelStamped': ('nan', 'inf', 'wrong_frame', 'huge'),
    'nav_msgs/msg/Odometry': ('nan', 'inf', 'wrong_frame', 'zero_quaternion', 'huge'),
    'geometry_msgs/msg/WrenchStamped': ('nan', 'inf', 'wrong_frame', 'huge'),
    # nan: NaN ranges; nan_angles: angle_min NaN; inf: angle_increment inf; inf_limits:
    # range_max inf; wrong_size: half the beams the angles give; huge: ranges of 1e9 m (the
    # REP 117 +-inf ranges are readings, no return / too close: not a defect)
    'sensor_msgs/msg/LaserScan': ('nan', 'nan_angles', 'inf', 'inf_limits', 'wrong_size',
                                  'huge', 'wrong_frame'),
    # axes of 5 (teleop's axis_linear [1, 0, 4]) with the dead-man (button 0) pressed: nan, inf,
    # beyond_one (1.5), huge (1e9) on axis 1; few_axes: one axis; few_buttons: none
    'sensor_msgs/msg/Joy': ('nan', 'inf', 'beyond_one', 'huge', 'few_axes', 'few_buttons'),
}
#: A malformed /scan's beams (the bridge's laser: 360 beams over [-pi/2, pi/2], 0.05-8 m).
SCAN_BEAMS, SCAN_HALF_ANGLE_RAD = 360, math.pi / 2
HUGE = 1e9
#: actuator command topics the observer checks: topic -> type.
COMMAND_TOPICS = {'/arm_effort_controller/commands': 'std_msgs/msg/Float64MultiArray',
                  '/cmd_vel': 'geometry_msgs/msg/Twist'}


@dataclass(frozen=True)
class Fault:
    """One entry of ``faults:`` (see the module docstring)."""

    t_s: float
    kill: str = ''
    observe_s: float = 3.0
    restart_after_s: float = 0.0
    malformed: tuple[str, ...] = ()
    rate_hz: float = 100.0
    until_s: float = math.inf
    frame: str = 'arm_base'
    rearm: tuple[str, ...] = ()
    reset: str = ''


def parse_faults(entries: Any, where: str = 'faults', nodes: tuple[str, ...] | None = None
                 ) -> tuple[Fault, ...]:
    """Validate the ``faults`` list (ScenarioError naming the entry and the valid keys)."""
    if entries is None:
        return ()
    if not isinstance(entries, list):
        raise ScenarioError(f'{where}: a list of faults')
    out = []
    for i, e in enumerate(entries):
        w = f'{where}[{i}]'
        if not isinstance(e, dict) or 't' not in e:
            raise ScenarioError(f'{w}: a mapping with t and kill, malformed or rearm')
        kinds = [k for k in ('kill', 'malformed', 'rearm', 'reset') if k in e]
        if len(kinds) != 1:
            raise ScenarioError(f'{w}: exactly one of kill, malformed, rearm, reset')
        allowed = {'kill': {'t', 'kill', 'observe_s', 'restart_after_s'}, 'rearm': {'t', 'rearm'},
                   'reset': {'t', 'reset'},
                   'malformed': {'t', 'malformed', 'rate_hz', 'until', 'frame'}}[kinds[0]]
        if set(e) - allowed:
            raise ScenarioError(f'{w}: unknown keys {sorted(set(e) - allowed)}; valid: '
                                f'{sorted(allowed)}')
        try:
            t = float(e['t'])
        except (TypeError, ValueError):
            raise ScenarioError(f'{w}: t must be a number, got {e["t"]!r}') from None
        if not (t >= 0.0 and math.isfinite(t)):
            raise ScenarioError(f'{w}: t must be >= 0, got {t}')
        if kinds == ['reset']:
            name = str(e['reset'])
            if nodes is not None and name not in nodes:
                raise ScenarioError(f'{w}: reset {name!r} is not a node of the run: {list(nodes)}')
            out.append(Fault(t, reset=name))
            continue
        if kinds == ['rearm']:
            names = [e['rearm']] if isinstance(e['rearm'], str) else e['rearm']
            if not isinstance(names, list) or not names:
                raise ScenarioError(f'{w}: rearm must name one node or a list of nodes')
            names = [str(x) for x in names]
            missing = [x for x in names if nodes is not None and x not in nodes]
            if missing:
                raise ScenarioError(f'{w}: rearm {missing} not nodes of the run: {list(nodes)}')
            out.append(Fault(t, rearm=tuple(names)))
            continue
        if kinds == ['kill']:
            name = str(e['kill'])
            if nodes is not None and name not in nodes:
                raise ScenarioError(f'{w}: kill {name!r} is not a node of the run: {list(nodes)}')
            obs = float(e.get('observe_s', 3.0))
            if not 0.0 < obs <= 120.0:
                raise ScenarioError(f'{w}: observe_s must be in (0, 120], got {obs}')
            restart = float(e.get('restart_after_s', 0.0))
            if not 0.0 <= restart <= 60.0:
                raise ScenarioError(f'{w}: restart_after_s must be in [0, 60], got {restart}')
            out.append(Fault(t, kill=name, observe_s=obs, restart_after_s=restart))
            continue
        topics = e['malformed']
        if isinstance(topics, str):
            topics = [topics]
        unknown = [x for x in topics if x not in TOPIC_TYPES]
        if not topics or unknown:
            raise ScenarioError(f'{w}: malformed topics must be among {sorted(TOPIC_TYPES)}, '
                                f'got {unknown or topics}')
        rate = float(e.get('rate_hz', 100.0))
        until = float(e.get('until', math.inf))
        if not 0.0 < rate <= 1000.0 or until < t:
            raise ScenarioError(f'{w}: rate_hz in (0, 1000] and until >= t, got {rate}, {until}')
        out.append(Fault(t, malformed=tuple(topics), rate_hz=rate, until_s=until,
                         frame=str(e.get('frame', 'arm_base'))))
    return tuple(out)


def malformed_message(type_name: str, defect: str, stamp, frame: str = 'arm_base'):
    """One message of ``type_name`` with ``defect`` (the other fields plausible)."""
    from .runner import message_class
    m = message_class(type_name)()
    bad = {'nan': math.nan, 'inf': math.inf, 'huge': HUGE}.get(defect, 0.0)
    if hasattr(m, 'header'):
        m.header.stamp = stamp
        m.header.frame_id = 'map' if defect == 'wrong_frame' else frame
    if type_name == 'sensor_msgs/msg/JointState':
        from mm_common.topics import ARM_JOINT_NAMES
        m.name = list(ARM_JOINT_NAMES) if defect != 'wrong_names' else \
            [f'fake{i}' for i in range(6)]
        n = 5 if defect == 'wrong_size' else 6
        m.position = [bad] * n
        m.velocity = [0.0] * n
        m.effort = [0.0] * n
        return m
    if type_name == 'sensor_msgs/msg/Joy':
        axes = [0.0] * 5
        axes[1] = {'beyond_one': 1.5}.get(defect, bad)
        m.axes = axes[:1] if defect == 'few_axes' else axes
        m.buttons = [] if defect == 'few_buttons' else [1]
        return m
    if type_name == 'sensor_msgs/msg/LaserScan':
        return _malformed_scan(m, defect)
    if type_name == 'geometry_msgs/msg/WrenchStamped':
        m.wrench.force.x = bad
        return m
    if type_name == 'nav_msgs/msg/Odometry':
        pose, twist = m.pose.pose, m.twist.twist
        m.header.frame_id = 'map' if defect == 'wrong_frame' else 'odom'
        m.child_frame_id = 'base_link'
    elif type_name == 'geometry_msgs/msg/PoseStamped':
        pose, twist = m.pose, None
    else:
        pose, twist = None, (m.twist if hasattr(m, 'twist') else m.accel)
    if pose is not None:
        pose.position.x = bad
        pose.orientation.w = 0.0 if defect == 'zero_quaternion' else 1.0
    if twist is not None:
        twist.linear.x = bad
    return m


def _malformed_scan(m, defect: str):
    """A LaserScan of :data:`SCAN_BEAMS` beams over +-:data:`SCAN_HALF_ANGLE_RAD`, every beam
    at 2 m (a wall all round), with ``defect`` (:data:`DEFECTS`)."""
    m.angle_min, m.angle_max = -SCAN_HALF_ANGLE_RAD, SCAN_HALF_ANGLE_RAD
    m.angle_increment = 2.0 * SCAN_HALF_ANGLE_RAD / (SCAN_BEAMS - 1)
    m.range_min, m.range_max = 0.05, 8.0
    m.scan_time = 0.05
    n = SCAN_BEAMS // 2 if defect == 'wrong_size' else SCAN_BEAMS
    m.ranges = [{'nan': math.nan, 'huge': HUGE}.get(defect, 2.0)] * n
    if defect == 'nan_angles':
        m.angle_min = math.nan
    elif defect == 'inf':
        m.angle_increment = math.inf
    elif defect == 'inf_limits':
        m.range_max = math.inf
    return m


class FaultPlayer:
    """Plays the run's faults as sim time passes (:meth:`update` from the runner's loop)."""

    def __init__(self, node, faults: tuple[Fault, ...], group, child_env=None):
        from mm_common.topics import sensor_qos
        from .runner import message_class
        self.node = node
        self.faults = faults
        self.group = group
        self.child_env = child_env or (lambda name: None)   # a node's extra environment
        self.killed: dict[str, float] = {}        # node -> wall time of the SIGKILL
        self.restarted: dict[str, dict] = {}      # node -> {sim_s, wall, pid} of its restart
        self.kill_sim_s: dict[str, float] = {}
        self.published: dict[str, int] = {}
        #: node -> one {call_sim_s, success, message, answer_sim_s} per rearm / reset call
        self.rearms: dict[str, list[dict]] = {}
        self.resets: dict[str, list[dict]] = {}
        self._clients = {}
        self._sim_s = 0.0
        self._done = set()
        self._pubs = {}
        self._next = {}
        for i, f in enumerate(faults):
            for topic in f.malformed:
                if topic not in self._pubs:
                    self._pubs[topic] = node.create_publisher(
                        message_class(TOPIC_TYPES[topic]), topic, sensor_qos())
                self._next[(i, topic)] = (f.t_s, 0)
            from std_srvs.srv import Trigger
            for srv in [f'/{n}/rearm' for n in f.rearm] + ([f'/{f.reset}/reset'] if f.reset
                                                           else []):
                if srv not in self._clients:
                    self._clients[srv] = node.create_client(Trigger, srv)

    @property
    def down(self) -> tuple[str, ...]:
        """Nodes a fault SIGKILLed and did not restart (their death is not a run failure)."""
        return tuple(n for n in self.killed if n not in self.restarted)

    @property
    def observe_until_wall(self) -> float | None:
        """Wall time after which the run stops following (the last kill + its observe_s)."""
        ends = [self.killed[f.kill] + f.observe_s for f in self.faults
                if f.kill and f.kill in self.killed and not f.restart_after_s]
        return max(ends) if ends else None

    def update(self, sim_s: float) -> None:
        from mm_common.ros.conversions import s_to_stamp
        self._sim_s = sim_s
        for i, f in enumerate(self.faults):
            if f.rearm or f.reset:
                if i not in self._done and sim_s + 1e-9 >= f.t_s:
                    self._done.add(i)
                    for name in f.rearm:
                        self._call(self.rearms, name, 'rearm', sim_s)
                    if f.reset:
                        self._call(self.resets, f.reset, 'reset', sim_s)
                continue
            if f.kill:
                if i not in self._done and sim_s + 1e-9 >= f.t_s:
                    self._done.add(i)
                    self._kill(f.kill, sim_s)
                elif f.restart_after_s and f.kill in self.killed and \
                        f.kill not in self.restarted and \
                        time.monotonic() >= self.killed[f.kill] + f.restart_after_s:
                    self._restart(f.kill, sim_s)
                continue
            for topic in f.malformed:
                nt, k = self._next[(i, topic)]
                if nt is None or sim_s + 1e-9 < nt:
                    continue
                typ = TOPIC_TYPES[topic]
                defects = DEFECTS[typ]
                self._pubs[topic].publish(malformed_message(
                    typ, defects[k % len(defects)], s_to_stamp(sim_s), f.frame))
                self.published[topic] = self.published.get(topic, 0) + 1
                nt += 1.0 / f.rate_hz
                while nt <= sim_s:
                    nt += 1.0 / f.rate_hz
                self._next[(i, topic)] = (nt if nt <= f.until_s + 1e-9 else None, k + 1)

    def _call(self, log: dict, name: str, service: str, sim_s: float) -> None:
        """Call /name/service (std_srvs/Trigger), the answer recorded in ``log[name]``."""
        from std_srvs.srv import Trigger
        rec = {'call_sim_s': sim_s, 'success': None, 'message': '', 'answer_sim_s': None}
        log.setdefault(name, []).append(rec)
        client = self._clients[f'/{name}/{service}']
        if not client.service_is_ready():
            rec['message'] = f'/{name}/{service} not available'
            return

        def done(fut) -> None:
            try:
                r = fut.result()
            except Exception as exc:  # noqa: BLE001 - a failed call is recorded, not raised
                rec['message'] = f'{type(exc).__name__}: {exc}'
                return
            rec.update(success=bool(r.success), message=r.message, answer_sim_s=self._sim_s)
        client.call_async(Trigger.Request()).add_done_callback(done)
        print(f'[mm-scenario] fault: /{name}/{service} called at sim {sim_s:.3f} s', flush=True)

    def _restart(self, name: str, sim_s: float) -> None:
        old = self.group.procs[name]
        old.popen.wait(timeout=5.0)          # reaped: SIGKILL is immediate
        mp = self.group.start(name, old.argv, env=self.child_env(name))
        self.restarted[name] = {'sim_s': sim_s, 'wall': time.monotonic(), 'pid': mp.pid}
        print(f'[mm-scenario] fault: restarted {name} (pid {mp.pid}) at sim {sim_s:.3f} s',
              flush=True)

    def _kill(self, name: str, sim_s: float) -> None:
        proc = self.group.procs.get(name)
        if proc is None or proc.poll() is not None:
            return
        os.kill(proc.pid, signal.SIGKILL)
        self.killed[name] = time.monotonic()
        self.kill_sim_s[name] = sim_s
        print(f'[mm-scenario] fault: SIGKILL {name} (pid {proc.pid}) at sim {sim_s:.3f} s',
              flush=True)


@dataclass
class _CommandStats:
    count: int = 0
    last_wall: float | None = None
    bad: int = 0               # not finite or beyond the limits
    max_abs_ratio: float = 0.0  # max |value| / limit


@dataclass
class FaultObserver:
    """What the nodes did during the faults, on the runner's wall clock (see module doc)."""

    node: Any
    player: FaultPlayer | None = None
    arm_limits: tuple[float, ...] = ()
    base_limits: tuple[float, ...] = (math.inf, math.inf, math.inf)
    commands: dict[str, _CommandStats] = field(default_factory=dict)
    #: node -> stale.<input> -> first wall time it was True after the first kill
    stale_first_wall: dict[str, dict[str, float]] = field(default_factory=dict)
    diag_last: dict[str, dict[str, str]] = field(default_factory=dict)

    def __post_init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from std_msgs.msg import Float64MultiArray
        from mm_common import puma560_params as P
        from mm_common.topics import sensor_qos
        if not self.arm_limits:
            self.arm_limits = tuple(float(v) for v in P.TORQUE_LIMITS_NM)
        for t in COMMAND_TOPICS:
            self.commands[t] = _CommandStats()
        n = self.node
        n.create_subscription(Float64MultiArray, '/arm_effort_controller/commands',
                              self._cmd('/arm_effort_controller/commands'), sensor_qos(1000))
        n.create_subscription(Twist, '/cmd_vel', self._cmd('/cmd_vel'), sensor_qos(1000))
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)

    def _cmd(self, topic: str):
        def cb(msg) -> None:
            s = self.commands[topic]
            s.count += 1
            s.last_wall = time.monotonic()
            if topic == '/cmd_vel':
                vals, lim = (msg.linear.x, msg.linear.y, msg.angular.z), self.base_limits
            else:
                vals, lim = tuple(msg.data), self.arm_limits
            if len(vals) != len(lim) or not all(math.isfinite(v) for v in vals):
                s.bad += 1
                return
            r = max(abs(v) / li for v, li in zip(vals, lim))
            s.max_abs_ratio = max(s.max_abs_ratio, r)
            if r > 1.0 + 1e-9:
                s.bad += 1
        return cb

    def _on_diag(self, msg) -> None:
        now = time.monotonic()
        killed = self.player.killed.values() if self.player is not None else ()
        after_kill = bool(killed) and now >= min(killed)
        for st in msg.status:
            vals = {kv.key: kv.value for kv in st.values}
            name = st.name.lstrip('/')
            self.diag_last[name] = vals
            if not after_kill:
                continue
            first = self.stale_first_wall.setdefault(name, {})
            for k, v in vals.items():
                if k.startswith('stale.') and v == 'True' and k not in first:
                    first[k] = now


def write_record(out_dir: Path, player: FaultPlayer | None, observer: FaultObserver | None,
                 exit_codes: dict, t0_wall: float) -> Path | None:
    """``DIR/faults.json``: the faults played, the observations (wall times relative to the
    kill, else to the start of following), the exit codes."""
    if player is None or not player.faults:
        return None
    kill_wall = min(player.killed.values()) if player.killed else None
    ref = kill_wall if kill_wall is not None else t0_wall

    def rel(w):
        return None if w is None else w - ref
    rec = {
        'faults': [f.__dict__ | {'malformed': list(f.malformed), 'rearm': list(f.rearm)}
                   for f in player.faults],
        'rearms': player.rearms,
        'resets': player.resets,
        'killed': {k: {'sim_s': player.kill_sim_s[k]} for k in player.killed},
        'restarted': {k: {'sim_s': r['sim_s'], 'after_ref_s': rel(r['wall'])}
                      for k, r in player.restarted.items()},
        'malformed_published': dict(player.published),
        'commands': {t: {'count': s.count, 'last_after_ref_s': rel(s.last_wall), 'bad': s.bad,
                         'max_abs_over_limit': s.max_abs_ratio}
                     for t, s in (observer.commands.items() if observer else ())},
        'stale_after_ref_s': {n: {k: rel(w) for k, w in d.items()}
                              for n, d in (observer.stale_first_wall.items() if observer else ())},
        'diagnostics_last': observer.diag_last if observer else {},
        'exit_codes': dict(exit_codes),
        'reference': 'kill' if kill_wall is not None else 'start',
    }
    path = Path(out_dir) / 'faults.json'
    path.write_text(json.dumps(rec, indent=1, default=str))
    return path
