"""Runs one resolved scenario: processes up, lockstep start, timed events, teardown, evaluation.

Sequence (docs/mm_bringup.md has the user's view):

1. choose ROS_DOMAIN_ID (the user's if set, else a random one in [1, 101]) and keep DDS on
   localhost unless a discovery range is set; write ``DIR/params/<node>.yaml`` and
   ``DIR/run_info.json`` (the ``mm_run`` record);
2. start the recorder, then every node (its installed executable with ``--params-file``), or
   with ``compose`` all of them in one process; logs go to ``DIR/logs/<name>.log``; a process
   with a ``cpu_affinity`` entry gets ``MM_CPU_AFFINITY``, one with a ``thread_priority``
   entry ``MM_THREAD_PRIORITY`` (the others neither), then the runner applies its own
   (``runner``) until the run is over;
3. wait until every node is in the graph and the recorder subscribes to every topic they
   publish; call ``/sim_bridge/start`` (std_srvs/Trigger);
4. follow /clock: progress (sim time, real-time factor), runner-level ``events``, stop at the
   duration, on a node's death (failure with its log tail) or on Ctrl-C/SIGTERM;
5. tear down by PID (SIGINT -> SIGTERM -> SIGKILL; the recorder last so it closes its file),
   remove the run's leftover FastDDS shared-memory files;
6. evaluate (:mod:`.metrics`): ``DIR/metrics.json`` and ``DIR/plots/``.
"""
from __future__ import annotations

import gc
import json
import os
import random
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from mm_common.cpu_affinity import ENV_VAR as AFFINITY_ENV
from mm_common.cpu_affinity import apply_cpu_affinity, format_cpu_list, set_all_threads
from mm_common.thread_priority import ENV_VAR as PRIORITY_ENV
from mm_common.thread_priority import apply_thread_priority
from mm_common.thread_priority import set_all_threads as set_all_thread_priorities
from mm_common.ros_env import apply_ros_env_defaults

from .errors import RunFailed
from .graph import RECORDER, executable_path, node_specs
from .processes import ProcessGroup, ShmJanitor
from .scenario import ResolvedRun, TimedEvent, params_file_text, run_record

STARTUP_TIMEOUT_S = 60.0
FIRST_CLOCK_TIMEOUT_S = 30.0
SETTLE_S = 0.3
START_SETTLE_S = 1.0


@dataclass
class RunResult:
    """What happened during a run (input of :func:`mm_bringup.metrics.write_metrics`)."""

    out_dir: Path
    domain_id: int
    compose: bool
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    startup_s: float = 0.0
    failures: list[str] = field(default_factory=list)
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    interrupted: bool = False
    shm_removed: list[str] = field(default_factory=list)
    events_published: int = 0
    cpu_affinity: dict[str, str] = field(default_factory=dict)   # process -> CPUs it was given
    thread_priority: dict[str, int] = field(default_factory=dict)  # process -> SCHED_FIFO prio

    @property
    def ok(self) -> bool:
        return not self.failures


class Interrupted(Exception):
    """The runner got SIGINT or SIGTERM."""


def choose_domain_id(env: dict) -> int:
    """The user's ROS_DOMAIN_ID if set, else a random one in [1, 101]."""
    v = env.get('ROS_DOMAIN_ID', '').strip()
    if v:
        try:
            return int(v)
        except ValueError as exc:
            raise RunFailed(f'ROS_DOMAIN_ID={v!r} is not an integer') from exc
    return random.SystemRandom().randint(1, 101)


def message_class(type_name: str):
    from .recorder_node import message_class as mc
    return mc(type_name)


def fill_message(msg, data: dict, where: str = ''):
    """Set ``msg``'s fields from a (nested) mapping, converting numbers to the field types.

    Raises:
        RunFailed: a field does not exist (lists the fields).
    """
    types = msg.get_fields_and_field_types()
    for k, v in data.items():
        if k not in types:
            raise RunFailed(f'event {where}: {type(msg).__name__} has no field {k!r}; fields: '
                            f'{", ".join(types)}')
        t = types[k]
        if isinstance(v, dict):
            fill_message(getattr(msg, k), v, f'{where}.{k}')
            continue
        if t in ('double', 'float'):
            v = float(v)
        elif 'sequence<double' in t or 'sequence<float' in t or t.startswith(('double[',
                                                                             'float[')):
            v = [float(x) for x in v]
        elif t in _INT_TYPES:
            v = int(v)
        elif t.startswith('sequence<int') or t.startswith('sequence<uint'):
            v = [int(x) for x in v]
        setattr(msg, k, v)
    return msg


_INT_TYPES = {'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64', 'octet'}


class _EventPlayer:
    """Publishes runner-level timed events when sim time passes their time."""

    def __init__(self, node, events: tuple[TimedEvent, ...]):
        from mm_common.topics import latched_qos, sensor_qos
        self._node = node
        self._items = []
        pubs = {}
        for i, e in enumerate(events):
            cls = message_class(e.msg_type)
            key = (e.topic, e.msg_type, e.latched)
            if key not in pubs:
                pubs[key] = node.create_publisher(cls, e.topic,
                                                  latched_qos() if e.latched else sensor_qos())
            msg = fill_message(cls(), e.data, f'[{i}] {e.topic}')
            self._items.append([e, pubs[key], msg, e.t_s])
        self.published = 0

    def update(self, sim_s: float) -> None:
        for item in self._items:
            e, pub, msg, next_t = item
            if next_t is None or sim_s + 1e-9 < next_t:
                continue
            if hasattr(msg, 'header'):
                sec = int(sim_s)
                msg.header.stamp.sec = sec
                msg.header.stamp.nanosec = int(round((sim_s - sec) * 1e9)) % 1_000_000_000
            pub.publish(msg)
            self.published += 1
            if e.rate_hz > 0:
                nt = next_t + 1.0 / e.rate_hz
                while nt <= sim_s:
                    nt += 1.0 / e.rate_hz
                item[3] = nt if nt <= e.until_s + 1e-9 else None
            else:
                item[3] = None


class _Progress:
    def __init__(self, duration_s: float, stream=None):
        self.stream = stream or sys.stdout
        self.tty = self.stream.isatty()
        self.duration = duration_s
        self._last_print = -1.0
        self._next_frac = 0.1

    def update(self, sim_s: float, wall_s: float, final: bool = False) -> None:
        rtf = sim_s / wall_s if wall_s > 0 else 0.0
        frac = min(1.0, sim_s / self.duration) if self.duration > 0 else 1.0
        if self.tty:
            now = time.monotonic()
            if not final and now - self._last_print < 0.2:
                return
            self._last_print = now
            bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
            self.stream.write(f'\r[{bar}] sim {sim_s:7.2f}/{self.duration:.2f} s  '
                              f'RTF {rtf:5.2f}  wall {wall_s:6.1f} s')
            if final:
                self.stream.write('\n')
            self.stream.flush()
        elif final or frac >= self._next_frac:
            while self._next_frac <= frac:
                self._next_frac += 0.1
            print(f'sim {sim_s:.2f}/{self.duration:.2f} s  RTF {rtf:.2f}  wall {wall_s:.1f} s',
                  file=self.stream, flush=True)


def _install_signal_handlers():
    def handler(signum, _frame):
        raise Interrupted(signal.Signals(signum).name)
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    return old


def run(run: ResolvedRun, out_dir: Path, compose: bool = False, progress: bool = True,
        startup_timeout_s: float = STARTUP_TIMEOUT_S, argv: list[str] | None = None,
        cpu_affinity: dict | None = None, thread_priority: dict | None = None) -> RunResult:
    """Run ``run`` into ``out_dir`` and tear everything down; never leaves a process behind.

    Args:
        cpu_affinity: ``{process: CPUs}`` checked by
            :func:`mm_bringup.scenario.resolve_cpu_affinity` (node names, ``compose``,
            ``recorder``, ``runner``); each child gets ``MM_CPU_AFFINITY``, the runner applies
            its own entry after starting them and restores its affinity at the end.
        thread_priority: ``{process: SCHED_FIFO priority}`` checked likewise
            (``PROCESS_SETTINGS['thread_priority'].resolve``); each child gets
            ``MM_THREAD_PRIORITY``; the runner's own entry likewise, back to SCHED_OTHER at
            the end.

    Returns the :class:`RunResult` (failures listed there; evaluation is separate).
    """
    affinity = {n: format_cpu_list(c) for n, c in (cpu_affinity or {}).items()}
    priority = {n: int(p) for n, p in (thread_priority or {}).items() if int(p)}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'params').mkdir(exist_ok=True)
    env = apply_ros_env_defaults(dict(os.environ))
    env.pop(AFFINITY_ENV, None)     # only processes with an entry are pinned
    env.pop(PRIORITY_ENV, None)     # or raised
    domain_id = choose_domain_id(env)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)        # the runner's own participant
    for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION', 'AMENT_PREFIX_PATH'):
        if k in env:
            os.environ[k] = env[k]
    result = RunResult(out_dir, domain_id, compose, cpu_affinity=affinity,
                       thread_priority=priority)
    print(f'[mm-scenario] {run.scenario} variant={run.variant} seed={run.seed} '
          f'duration={run.duration_s:g} s  ROS_DOMAIN_ID={domain_id} '
          f'discovery={env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")}  -> {out_dir}', flush=True)
    if affinity:
        print('[mm-scenario] cpu affinity: ' + '  '.join(f'{n}={c}' for n, c in affinity.items()),
              flush=True)
    if priority:
        print('[mm-scenario] thread priority (SCHED_FIFO): ' +
              '  '.join(f'{n}={p}' for n, p in priority.items()), flush=True)

    specs = node_specs(run.definition)
    param_files = {}
    for name in run.nodes:
        p = out_dir / 'params' / f'{name}.yaml'
        p.write_text(params_file_text(name, run.params[name]))
        param_files[name] = p
    info_path = out_dir / 'run_info.json'
    info_path.write_text(json.dumps(run_record(run, {'compose': compose,
                                                     'argv': argv or sys.argv,
                                                     'domain_id': domain_id,
                                                     'cpu_affinity': affinity,
                                                     'thread_priority': priority}), indent=1))
    mcap_path = out_dir / 'run.mcap'
    stale = [mcap_path, out_dir / 'metadata.yaml', out_dir / 'metrics.json',
             out_dir / 'processes.json'] + list((out_dir / 'logs').glob('*.log'))
    for f in stale:            # a re-used run directory holds only this run's results
        if f.exists():
            f.unlink()

    janitor = ShmJanitor(domain_id)
    janitor.snapshot()
    group = ProcessGroup(out_dir / 'logs', env)
    old_handlers = _install_signal_handlers()
    ctx = node = executor = watcher = None
    clock_source = next((n for n in run.nodes if specs[n].clock_source), None)
    runner_cpus0 = None          # the runner's own affinity before it pinned itself
    runner_raised = False        # the runner put itself under SCHED_FIFO

    def child_env(name: str) -> dict | None:
        e = {}
        if name in affinity:
            e[AFFINITY_ENV] = affinity[name]
        if name in priority:
            e[PRIORITY_ENV] = str(priority[name])
        return e or None
    t_wall0 = time.monotonic()
    try:
        group.start('recorder', executable_path(RECORDER) + [
            '--ros-args', '-p', f'output:={mcap_path}', '-p', f'run_info:={info_path}'],
            env=child_env('recorder'))
        if compose:
            items = []
            for n in run.nodes:
                ref = n if not specs[n].command else specs[n].node_class
                if not ref:
                    raise RunFailed(f'node {n} has no class for --compose')
                items.append(f'{ref}={param_files[n]}')
            group.start('compose', executable_path(_compose_spec()) + items,
                        env=child_env('compose'))
        else:
            for n in run.nodes:
                group.start(n, executable_path(specs[n]) +
                            ['--ros-args', '--params-file', str(param_files[n])],
                            env=child_env(n))
        with open(out_dir / 'processes.json', 'w') as f:
            json.dump({p.name: p.pid for p in group.procs.values()}, f)
        if 'runner' in affinity:
            # after the children started (they would inherit the mask), before rclpy.init
            runner_cpus0 = frozenset(os.sched_getaffinity(0))
            apply_cpu_affinity({AFFINITY_ENV: affinity['runner']})
        if 'runner' in priority:
            apply_thread_priority({PRIORITY_ENV: str(priority['runner'])})
            runner_raised = True

        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor
        ctx = Context()
        rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node('mm_scenario', context=ctx)
        executor = EventsExecutor(context=ctx)
        executor.add_node(node)
        watcher = _Watcher(node, group, janitor, out_dir)
        watcher.wait_ready(list(run.nodes), executor, startup_timeout_s)
        result.startup_s = time.monotonic() - t_wall0
        player = _EventPlayer(node, run.events)  # noqa: F841 - released in finally
        if clock_source is not None:
            # The graph shows every endpoint, but the bridge's writers may not have matched
            # every reader yet; a lockstep input whose trigger message went to an unmatched
            # reader costs a deadline miss at step 0 (seen under load). Give matching time.
            t_settle = time.monotonic() + START_SETTLE_S
            while time.monotonic() < t_settle:
                executor.spin_once(timeout_sec=0.05)
            watcher.start_sim(executor, startup_timeout_s)
        t0 = time.monotonic()
        bar = _Progress(run.duration_s) if progress else None
        janitor.observe(group.pids() + [os.getpid()])
        last_observe = 0.0
        last_count, last_progress = 0, 0.0
        while True:
            executor.spin_once(timeout_sec=0.02)
            wall = time.monotonic() - t0
            sim = watcher.sim_s
            player.update(sim)
            if bar:
                bar.update(sim, wall)
            if sim >= run.duration_s - 1e-6:       # float rounding of the last /clock
                break
            if watcher.clock_msgs != last_count:
                last_count, last_progress = watcher.clock_msgs, wall
            elif watcher.clock_msgs and wall - last_progress > run.stall_timeout_s:
                raise RunFailed(f'the simulation stalled: no /clock for {run.stall_timeout_s:g} s '
                                f'(wall) at sim {sim:.3f} s of {run.duration_s:g}; see '
                                f'{out_dir / "logs"}')
            dead = group.dead()
            if dead:
                p = dead[0]
                raise RunFailed(f'node process {p.name} (pid {p.pid}) exited with status '
                                f'{p.returncode} at sim {sim:.3f} s; last log lines:\n'
                                f'{p.log_tail()}')
            if clock_source is not None and watcher.clock_msgs == 0 and \
                    wall > FIRST_CLOCK_TIMEOUT_S:
                raise RunFailed(f'no /clock within {FIRST_CLOCK_TIMEOUT_S:.0f} s of starting '
                                f'the simulation; see {out_dir / "logs"}')
            if wall > run.wall_timeout_s:
                raise RunFailed(f'wall-clock timeout: {wall:.0f} s for {sim:.2f} of '
                                f'{run.duration_s:g} sim s (wall_timeout_s={run.wall_timeout_s:g})')
            if wall - last_observe > 0.5:
                janitor.observe(group.pids() + [os.getpid()])
                watcher.check_domain(list(run.nodes))
                last_observe = wall
        result.wall_time_s = time.monotonic() - t0
        result.sim_time_s = watcher.sim_s
        result.events_published = player.published
        # the bridge stops by itself at max_sim_time_s; give the last step's sensor messages
        # (published after its /clock) time to go out before the bridge is stopped
        t_settle = time.monotonic() + SETTLE_S
        while time.monotonic() < t_settle:
            executor.spin_once(timeout_sec=0.05)
        if bar:
            bar.update(result.sim_time_s, result.wall_time_s, final=True)
    except Interrupted as exc:
        result.interrupted = True
        result.failures.append(f'interrupted by {exc}')
        print(f'\n[mm-scenario] interrupted ({exc}); tearing down', file=sys.stderr, flush=True)
    except RunFailed as exc:
        result.failures.append(str(exc))
        print(f'\n[mm-scenario] run failed: {exc}', file=sys.stderr, flush=True)
    except Exception as exc:  # noqa: BLE001 - tear down whatever happened, then report
        result.failures.append(f'{type(exc).__name__}: {exc}')
        print(f'\n[mm-scenario] error: {type(exc).__name__}: {exc}', file=sys.stderr, flush=True)
    finally:
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        try:
            if watcher is not None:
                if not result.wall_time_s:
                    result.wall_time_s = time.monotonic() - t_wall0
                    result.sim_time_s = watcher.sim_s
                janitor.observe(group.pids() + [os.getpid()])
            result.exit_codes = _teardown(group, run, clock_source, compose, executor)
        finally:
            if node is not None:
                try:
                    executor.shutdown()
                    node.destroy_node()
                except Exception:  # noqa: BLE001
                    pass
            if ctx is not None:
                import rclpy
                rclpy.try_shutdown(context=ctx)
                # free the runner's own DDS participant now (its shared memory with it), not at
                # interpreter exit, which does not run FastDDS's cleanup
                watcher = player = node = executor = None
                try:
                    ctx.destroy()
                except Exception:  # noqa: BLE001
                    pass
                ctx = None
                gc.collect()
            result.shm_removed = janitor.cleanup(ignore_pids=[os.getpid()])
            if runner_cpus0 is not None:
                set_all_threads(runner_cpus0)
            if runner_raised:
                set_all_thread_priorities(0)
            for s, h in old_handlers.items():
                signal.signal(s, h)
    for name, code in result.exit_codes.items():
        if code not in (0, None) and not any(name in f for f in result.failures):
            result.failures.append(f'{name} exited with status {code} at teardown; see '
                                   f'{out_dir / "logs" / (name + ".log")}')
    return result


def _compose_spec():
    from .graph import NodeSpec
    return NodeSpec('compose', 'mm_bringup', 'compose')


def _teardown(group: ProcessGroup, run: ResolvedRun, clock_source, compose: bool,
              executor) -> dict:
    """Stop the simulation first, then the controllers, then (after a moment to let the last
    messages reach it) the recorder; every process is gone afterwards."""
    order = []
    if compose:
        order.append('compose')
    else:
        if clock_source:
            order.append(clock_source)
        order += [n for n in run.nodes if n != clock_source]
    codes = group.stop([n for n in order if n in group.procs], int_timeout_s=5.0,
                       term_timeout_s=3.0)
    if 'recorder' in group.procs:
        t_end = time.monotonic() + 0.3
        while executor is not None and time.monotonic() < t_end:
            try:
                executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001
                break
        codes.update(group.stop(['recorder'], int_timeout_s=20.0, term_timeout_s=5.0))
    codes.update(group.teardown())   # anything else still alive
    return codes


class _Watcher:
    """The runner's view of the graph: readiness, /clock, the start service."""

    def __init__(self, node, group: ProcessGroup, janitor: ShmJanitor, out_dir: Path):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        from .recorder_node import clock_ns_from_cdr
        self.node = node
        self.group = group
        self.janitor = janitor
        self.out_dir = out_dir
        self.sim_s = 0.0
        self.clock_msgs = 0

        def on_clock(data):
            t = clock_ns_from_cdr(data)
            if t is not None:
                self.sim_s = t * 1e-9
                self.clock_msgs += 1
        node.create_subscription(Clock, '/clock', on_clock,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
                                 raw=True)

    def _check_alive(self) -> None:
        dead = self.group.dead()
        if dead:
            p = dead[0]
            raise RunFailed(f'node process {p.name} (pid {p.pid}) exited with status '
                            f'{p.returncode} during startup; last log lines:\n{p.log_tail()}')

    def check_domain(self, names: list[str]) -> list[str]:
        """The node names in the graph; RunFailed when one of ours is there twice (another
        graph on the same ROS_DOMAIN_ID would mix its messages into this run)."""
        listed = [n for n, ns in self.node.get_node_names_and_namespaces()]
        twice = sorted({n for n in names + ['recorder', 'mm_scenario'] if listed.count(n) > 1})
        if twice:
            raise RunFailed(f'ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID")} is in use by '
                            f'another graph (a second {", ".join(twice)} is running there); '
                            'set another ROS_DOMAIN_ID')
        return listed

    def _missing(self, names: list[str]) -> list[str]:
        node = self.node
        present = set(self.check_domain(names))
        missing = [n for n in names + ['recorder'] if n not in present]
        if missing:
            return [f'node {n}' for n in missing]
        out = []
        for n in names:
            for ns in ('/',):
                try:
                    pubs = node.get_publisher_names_and_types_by_node(n, ns)
                except Exception:  # noqa: BLE001 - node vanished between the two calls
                    return [f'node {n}']
                for topic, _types in pubs:
                    if topic.startswith('/_') or topic in ('/rosout', '/parameter_events'):
                        continue
                    subs = node.get_subscriptions_info_by_topic(topic)
                    if not any(s.node_name == 'recorder' for s in subs):
                        out.append(f'recorder subscription to {topic}')
        return out

    def wait_ready(self, names: list[str], executor, timeout_s: float) -> None:
        """Until every node is up and the recorder subscribes to all topics they publish
        (the condition must hold on two polls 0.2 s apart)."""
        t0 = time.monotonic()
        stable = 0
        missing: list[str] = []
        while True:
            self._check_alive()
            executor.spin_once(timeout_sec=0.1)
            missing = self._missing(names)
            stable = stable + 1 if not missing else 0
            self.janitor.observe(self.group.pids() + [os.getpid()])
            if stable >= 2:
                return
            if time.monotonic() - t0 > timeout_s:
                raise RunFailed(f'startup timeout ({timeout_s:.0f} s): still waiting for '
                                f'{", ".join(missing)}; logs in {self.out_dir / "logs"}')
            time.sleep(0.1)

    def start_sim(self, executor, timeout_s: float) -> None:
        """Call /sim_bridge/start (std_srvs/Trigger) once."""
        from std_srvs.srv import Trigger
        cli = self.node.create_client(Trigger, '/sim_bridge/start')
        t0 = time.monotonic()
        while not cli.service_is_ready():
            self._check_alive()
            executor.spin_once(timeout_sec=0.1)
            if time.monotonic() - t0 > timeout_s:
                raise RunFailed('service /sim_bridge/start did not appear within '
                                f'{timeout_s:.0f} s (is the bridge started with autostart false?)')
        fut = cli.call_async(Trigger.Request())
        while not fut.done():
            self._check_alive()
            executor.spin_once(timeout_sec=0.1)
            if time.monotonic() - t0 > timeout_s:
                raise RunFailed('/sim_bridge/start did not answer')
        res = fut.result()
        if not res.success:
            raise RunFailed(f'/sim_bridge/start refused: {res.message}')
