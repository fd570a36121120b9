"""Runs one resolved scenario: processes up, lockstep start, timed events, teardown, evaluation.

:func:`run` takes a run through the steps of :class:`_Session` (docs/mm_bringup.md has the
user's view):

1. **prepare**: choose ROS_DOMAIN_ID (the user's if set, else a random one in [1, 101]) and
   keep DDS on localhost unless a discovery range is set; write ``DIR/params/<node>.yaml`` and
   ``DIR/run_info.json`` (the ``mm_run`` record);
2. **start**: the recorder, then every node (its installed executable with
   ``--params-file``), or with ``compose`` all of them in one process; logs go to
   ``DIR/logs/<name>.log``; a process with a ``cpu_affinity`` entry gets ``MM_CPU_AFFINITY``,
   one with a ``thread_priority`` entry ``MM_THREAD_PRIORITY`` (the others neither), then the
   runner applies its own (``runner``) until the run is over;
3. **connect**: wait until every node is in the graph and the recorder subscribes to every
   topic they publish; call ``/sim_bridge/start`` (std_srvs/Trigger);
4. **follow**: /clock: progress (sim time, real-time factor), runner-level ``events``, the
   ``faults`` (:mod:`.faults`: a SIGKILLed node is not a failure; the run then stops following
   ``observe_s`` of wall time after the kill), stop at the duration, on a node's death (failure
   with its log tail) or on Ctrl-C/SIGTERM;
5. **teardown**: first each live process's CPU time and peak resident memory from /proc
   (``RunResult.processes``), then by PID (SIGINT -> SIGTERM -> SIGKILL; the recorder last so
   it closes its file), remove the run's leftover FastDDS shared-memory files.

Evaluation follows (:mod:`.metrics`): ``DIR/metrics.json`` and ``DIR/plots/``.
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
from mm_common.ros_env import PROFILE_ENV, apply_ros_env_defaults

from mm_common.ros.conversions import s_to_stamp

from .errors import RunFailed
from .graph import RECORDER, executable_path, node_specs
from .processes import ProcessGroup, ShmJanitor, Usage, read_usage, usage_summary
from .scenario import ResolvedRun, TimedEvent, params_file_text, run_record

STARTUP_TIMEOUT_S = 60.0
FIRST_CLOCK_TIMEOUT_S = 30.0
SETTLE_S = 0.3
START_SETTLE_S = 0.5
#: A start request without an answer after this long is sent again (:meth:`_Watcher.start_sim`) [s, wall].
START_RETRY_S = 2.0
#: While the run follows /clock: how often the shared-memory janitor reads the processes'
#: /proc maps and fds (FastDDS creates its files at start-up, which is observed at every
#: readiness poll) and the domain is checked for a second graph [s, wall].
OBSERVE_PERIOD_S = 2.0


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
    #: process -> {cpu_s, cpu_share, cpu_total_s, max_rss_mb} (:func:`.processes.usage_summary`)
    processes: dict[str, dict] = field(default_factory=dict)
    graph_peak_rss_mb: float | None = None   # sum of max_rss_mb over the started processes
    killed: tuple[str, ...] = ()             # nodes a fault SIGKILLed (mm_bringup.faults)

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
                msg.header.stamp = s_to_stamp(sim_s)     # carries a rounded-up second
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

    The steps of :class:`_Session`: prepare, start, connect, follow, teardown.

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
    session = _Session(run, Path(out_dir), compose, startup_timeout_s,
                       {n: format_cpu_list(c) for n, c in (cpu_affinity or {}).items()},
                       {n: int(p) for n, p in (thread_priority or {}).items() if int(p)})
    session.prepare(argv)
    result = session.result
    try:
        session.start()
        session.connect()
        session.follow(progress)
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
        session.teardown()
    for name, code in result.exit_codes.items():
        if name in result.killed:
            continue
        if code not in (0, None) and not any(name in f for f in result.failures):
            result.failures.append(f'{name} exited with status {code} at teardown; see '
                                   f'{session.out_dir / "logs" / (name + ".log")}')
    return result


class _Session:
    """One run's state through its steps (each a method, called in this order by :func:`run`):

    1. :meth:`prepare`: environment (ROS_DOMAIN_ID, discovery range), ``DIR/params/``,
       ``DIR/run_info.json``, the previous results in ``DIR`` removed; then the process group,
       the shared-memory janitor and the runner's signal handlers;
    2. :meth:`start`: the recorder and the nodes (or ``compose``); ``processes.json``; the
       runner's own CPU affinity and thread priority;
    3. :meth:`connect`: the runner's rclpy context, the graph ready, ``/sim_bridge/start``;
    4. :meth:`follow`: /clock to the duration, the events, the progress, the failure exits
       (:class:`_LoopGuard`);
    5. :meth:`teardown`: the processes' resource usage, processes by PID, the rclpy context,
       shared-memory leftovers, the runner's own settings and signal handlers back.
    """

    def __init__(self, run: ResolvedRun, out_dir: Path, compose: bool, startup_timeout_s: float,
                 affinity: dict[str, str], priority: dict[str, int]):
        self.run = run
        self.out_dir = out_dir
        self.compose = compose
        self.startup_timeout_s = startup_timeout_s
        self.affinity = affinity
        self.priority = priority
        self.specs = node_specs(run.definition)
        self.clock_source = next((n for n in run.nodes if self.specs[n].clock_source), None)
        self.result: RunResult | None = None
        self.janitor: ShmJanitor | None = None
        self.group: ProcessGroup | None = None
        self.ctx = self.node = self.executor = self.watcher = self.player = None
        self.fault_player = self.fault_observer = None
        self._old_handlers: dict = {}
        self._runner_cpus0: frozenset[int] | None = None   # before the runner pinned itself
        self._runner_raised = False                         # the runner is under SCHED_FIFO
        self._t_wall0 = 0.0
        self._usage0: dict[str, Usage] | None = None      # at the start of follow
        self._t_usage0 = 0.0

    # --- 1. prepare ----------------------------------------------------------------------------
    def prepare(self, argv: list[str] | None) -> None:
        """Step 1 (nothing is started yet; its errors propagate)."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        (self.out_dir / 'params').mkdir(exist_ok=True)
        env = self._environment()
        self._announce(env)
        self._write_run_files(argv)
        self.janitor = ShmJanitor(self.result.domain_id)
        self.janitor.snapshot()
        self.group = ProcessGroup(self.out_dir / 'logs', env)
        self._old_handlers = _install_signal_handlers()

    def _environment(self) -> dict:
        """The children's environment; the runner's own ROS variables set alike."""
        env = apply_ros_env_defaults(dict(os.environ))
        env.pop(AFFINITY_ENV, None)     # only processes with an entry are pinned
        env.pop(PRIORITY_ENV, None)     # or raised
        domain_id = choose_domain_id(env)
        env['ROS_DOMAIN_ID'] = str(domain_id)
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)        # the runner's own participant
        for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION', 'AMENT_PREFIX_PATH',
                  PROFILE_ENV):
            if k in env:
                os.environ[k] = env[k]
        self.result = RunResult(self.out_dir, domain_id, self.compose,
                                cpu_affinity=self.affinity, thread_priority=self.priority)
        return env

    def _announce(self, env: dict) -> None:
        run = self.run
        print(f'[mm-scenario] {run.scenario} variant={run.variant} seed={run.seed} '
              f'duration={run.duration_s:g} s  ROS_DOMAIN_ID={self.result.domain_id} '
              f'discovery={env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")}  -> {self.out_dir}',
              flush=True)
        if self.affinity:
            print('[mm-scenario] cpu affinity: ' +
                  '  '.join(f'{n}={c}' for n, c in self.affinity.items()), flush=True)
        if self.priority:
            print('[mm-scenario] thread priority (SCHED_FIFO): ' +
                  '  '.join(f'{n}={p}' for n, p in self.priority.items()), flush=True)

    def _write_run_files(self, argv: list[str] | None) -> None:
        """``params/<node>.yaml``, ``run_info.json``; a re-used run directory then holds only
        this run's results."""
        out = self.out_dir
        for name in self.run.nodes:
            (out / 'params' / f'{name}.yaml').write_text(
                params_file_text(name, self.run.params[name]))
        (out / 'run_info.json').write_text(json.dumps(run_record(self.run, {
            'compose': self.compose, 'argv': argv or sys.argv,
            'domain_id': self.result.domain_id, 'cpu_affinity': self.affinity,
            'thread_priority': self.priority}), indent=1))
        stale = [out / 'run.mcap', out / 'metadata.yaml', out / 'metrics.json',
                 out / 'processes.json'] + list((out / 'logs').glob('*.log'))
        for f in stale:
            if f.exists():
                f.unlink()

    # --- 2. start ------------------------------------------------------------------------------
    def start(self) -> None:
        """Step 2: the recorder first, so that it records everything the nodes publish."""
        self._t_wall0 = time.monotonic()
        out = self.out_dir
        # In lockstep nothing has a deadline: a recorder that yields (its default niceness)
        # only lets the loop outrun it on a loaded machine, and the recording then misses
        # samples; it yields only when the loop runs against the wall clock.
        realtime = (self.run.params.get('sim_bridge') or {}).get('mode') == 'realtime'
        self.group.start('recorder', executable_path(RECORDER) + [
            '--ros-args', '-p', f'output:={out / "run.mcap"}',
            '-p', f'run_info:={out / "run_info.json"}'] + ([] if realtime else [
                '-p', 'niceness:=0']), env=self._child_env('recorder'))
        for name, argv in self._node_commands():
            self.group.start(name, argv, env=self._child_env(name))
        with open(out / 'processes.json', 'w') as f:
            json.dump({p.name: p.pid for p in self.group.procs.values()}, f)
        if 'runner' in self.affinity:
            # after the children started (they would inherit the mask), before rclpy.init
            self._runner_cpus0 = frozenset(os.sched_getaffinity(0))
            apply_cpu_affinity({AFFINITY_ENV: self.affinity['runner']})
        if 'runner' in self.priority:
            apply_thread_priority({PRIORITY_ENV: str(self.priority['runner'])})
            self._runner_raised = True

    def _node_commands(self) -> list[tuple[str, list[str]]]:
        """(process name, argv) of every node, or of the one compose process."""
        run, specs = self.run, self.specs
        params = {n: self.out_dir / 'params' / f'{n}.yaml' for n in run.nodes}
        if not self.compose:
            return [(n, executable_path(specs[n]) + ['--ros-args', '--params-file',
                                                     str(params[n])]) for n in run.nodes]
        items = []
        for n in run.nodes:
            ref = n if not specs[n].command else specs[n].node_class
            if not ref:
                raise RunFailed(f'node {n} has no class for --compose')
            items.append(f'{ref}={params[n]}')
        return [('compose', executable_path(_compose_spec()) + items)]

    def _child_env(self, name: str) -> dict | None:
        e = {}
        if name in self.affinity:
            e[AFFINITY_ENV] = self.affinity[name]
        if name in self.priority:
            e[PRIORITY_ENV] = str(self.priority[name])
        return e or None

    # --- 3. connect ----------------------------------------------------------------------------
    def connect(self) -> None:
        """Step 3: every node in the graph and the recorder subscribed to all they publish;
        the event player; then the simulation started."""
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions
        self.ctx = Context()
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('mm_scenario', context=self.ctx)
        self.executor = EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.watcher = _Watcher(self.node, self.group, self.janitor, self.out_dir)
        self.watcher.wait_ready(list(self.run.nodes), self.executor, self.startup_timeout_s)
        self.result.startup_s = time.monotonic() - self._t_wall0
        self.player = _EventPlayer(self.node, self.run.events)
        if self.run.faults:
            from .faults import FaultObserver, FaultPlayer
            self.fault_player = FaultPlayer(self.node, self.run.faults, self.group,
                                            self._child_env)
            self.fault_observer = FaultObserver(self.node, self.fault_player,
                                                **_command_limits(self.run))
        if self.clock_source is not None:
            # The graph shows every endpoint, but the bridge's writers may not have matched
            # every reader yet; a lockstep input whose trigger message went to an unmatched
            # reader costs a deadline miss at step 0 (seen under load). Give matching time:
            # two of the participants' announcement periods (0.25 s, mm_common/fastdds_profile.xml).
            self._spin_for(START_SETTLE_S)
            self.watcher.start_sim(self.executor, self.startup_timeout_s,
                                   self.specs[self.clock_source].start_service)

    def _spin_for(self, seconds: float) -> None:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            self.executor.spin_once(timeout_sec=0.05)

    def _observe(self) -> None:
        """Let the janitor note the shared memory the run's processes hold."""
        self.janitor.observe(self.group.pids() + [os.getpid()])

    # --- 4. follow -----------------------------------------------------------------------------
    def follow(self, progress: bool) -> None:
        """Step 4: until /clock reaches the duration (a failure exit raises RunFailed)."""
        run, watcher, result = self.run, self.watcher, self.result
        guard = _LoopGuard(run, watcher, self.group, self.clock_source, self.out_dir)
        bar = _Progress(run.duration_s) if progress else None
        t0 = time.monotonic()
        self._usage0, self._t_usage0 = self._sample_usage(), t0
        self._observe()
        last_observe = 0.0
        fp = self.fault_player
        self._t_follow0 = t0
        while True:
            self.executor.spin_once(timeout_sec=0.02)
            wall, sim = time.monotonic() - t0, watcher.sim_s
            self.player.update(sim)
            if fp is not None:
                fp.update(sim)
                end = fp.observe_until_wall
                if end is not None and time.monotonic() >= end:
                    break
            if bar:
                bar.update(sim, wall)
            if sim >= run.duration_s - 1e-6:       # float rounding of the last /clock
                break
            guard.check(sim, wall, killed=fp.down if fp is not None else ())
            if wall - last_observe > OBSERVE_PERIOD_S:
                self._observe()
                # a SIGKILLed node stays in the graph until its DDS lease expires: after a
                # restart it is there twice, and that is not another graph
                watcher.check_domain([n for n in run.nodes
                                      if fp is None or n not in fp.killed])
                last_observe = wall
        result.wall_time_s = time.monotonic() - t0
        result.sim_time_s = watcher.sim_s
        result.events_published = self.player.published
        # the bridge stops by itself at max_sim_time_s; give the last step's sensor messages
        # (published after its /clock) time to go out before the bridge is stopped
        self._spin_for(SETTLE_S)
        if bar:
            bar.update(result.sim_time_s, result.wall_time_s, final=True)

    # --- 5. teardown ---------------------------------------------------------------------------
    def teardown(self) -> None:
        """Step 5, whatever happened before: no process and no shared-memory file of the run
        stays behind, and the runner is as it was."""
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        result = self.result
        try:
            if self.watcher is not None:
                if not result.wall_time_s:
                    result.wall_time_s = time.monotonic() - self._t_wall0
                    result.sim_time_s = self.watcher.sim_s
                self._observe()
            self._record_usage()
            result.exit_codes = _teardown(self.group, self.run, self.clock_source,
                                          self.compose)
            if self.fault_player is not None:
                from .faults import write_record
                result.killed = self.fault_player.down
                write_record(self.out_dir, self.fault_player, self.fault_observer,
                             result.exit_codes, getattr(self, '_t_follow0', self._t_wall0))
        finally:
            self._close_rclpy()
            result.shm_removed = self.janitor.cleanup(ignore_pids=[os.getpid()])
            if self._runner_cpus0 is not None:
                set_all_threads(self._runner_cpus0)
            if self._runner_raised:
                set_all_thread_priorities(0)
            for s, h in self._old_handlers.items():
                signal.signal(s, h)

    def _sample_usage(self) -> dict[str, Usage]:
        """CPU time and peak memory of every live started process, and of the runner."""
        out = {}
        for p in self.group.procs.values():
            if p.poll() is None:
                u = read_usage(p.pid)
                if u is not None:
                    out[p.name] = u
        me = read_usage(os.getpid(), group=False)
        if me is not None:
            out['runner'] = me
        return out

    def _record_usage(self) -> None:
        """``result.processes``: usage from the start of follow (else from each process's
        start) to now; a process that already exited is left out. Never raises."""
        try:
            now = time.monotonic()
            end = self._sample_usage()
            if self._usage0 is not None:
                window = now - self._t_usage0
            else:
                window = now - min((p.started_at for p in self.group.procs.values()),
                                   default=now)
            procs, peak = usage_summary(end, self._usage0, window,
                                        in_graph=list(self.group.procs))
            self.result.processes, self.result.graph_peak_rss_mb = procs, peak
        except Exception as exc:  # noqa: BLE001 - a measurement must not stop the teardown
            print(f'[mm-scenario] resource usage not recorded: {type(exc).__name__}: {exc}',
                  file=sys.stderr, flush=True)

    def _close_rclpy(self) -> None:
        if self.node is not None:
            try:
                self.executor.shutdown()
                self.node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        if self.ctx is None:
            return
        import rclpy
        rclpy.try_shutdown(context=self.ctx)
        # free the runner's own DDS participant now (its shared memory with it), not at
        # interpreter exit, which does not run FastDDS's cleanup
        self.watcher = self.player = self.node = self.executor = None
        try:
            self.ctx.destroy()
        except Exception:  # noqa: BLE001
            pass
        self.ctx = None
        gc.collect()


class _LoopGuard:
    """The run loop's failure exits, checked every pass: a clock that stopped advancing, a
    node process that died, no first /clock, the wall-clock timeout."""

    def __init__(self, run: ResolvedRun, watcher: _Watcher, group: ProcessGroup,
                 clock_source: str | None, out_dir: Path):
        self.run = run
        self.watcher = watcher
        self.group = group
        self.clock_source = clock_source
        self.logs = out_dir / 'logs'
        self._count = 0            # /clock messages at the last change
        self._progress_wall = 0.0  # wall time of that change [s]

    def check(self, sim: float, wall: float, killed: tuple[str, ...] = ()) -> None:
        """``killed``: nodes a fault SIGKILLed (their death, and a clock that stops with the
        clock source, are not failures).

        Raises:
            RunFailed: naming what went wrong, where to look.
        """
        run, clock_msgs = self.run, self.watcher.clock_msgs
        if clock_msgs != self._count:
            self._count, self._progress_wall = clock_msgs, wall
        elif self.clock_source in killed:
            pass
        elif clock_msgs and wall - self._progress_wall > run.stall_timeout_s:
            raise RunFailed(f'the simulation stalled: no /clock for {run.stall_timeout_s:g} s '
                            f'(wall) at sim {sim:.3f} s of {run.duration_s:g}; see {self.logs}')
        dead = [p for p in self.group.dead() if p.name not in killed]
        if dead:
            p = dead[0]
            raise RunFailed(f'node process {p.name} (pid {p.pid}) exited with status '
                            f'{p.returncode} at sim {sim:.3f} s; last log lines:\n'
                            f'{p.log_tail()}')
        if self.clock_source is not None and clock_msgs == 0 and wall > FIRST_CLOCK_TIMEOUT_S:
            raise RunFailed(f'no /clock within {FIRST_CLOCK_TIMEOUT_S:.0f} s of starting '
                            f'the simulation; see {self.logs}')
        if wall > run.wall_timeout_s:
            raise RunFailed(f'wall-clock timeout: {wall:.0f} s for {sim:.2f} of '
                            f'{run.duration_s:g} sim s (wall_timeout_s={run.wall_timeout_s:g})')


def _command_limits(run: ResolvedRun) -> dict:
    """The actuator limits the fault observer checks commands against: the arm's torque
    limits (times ``torque_limit_scale``) and the platform's ``max_linear_vel_mps`` /
    ``max_angular_vel_radps`` (their declared defaults unless the run sets them)."""
    from mm_common import puma560_params as P
    arm = run.params.get('arm_controller', {})
    scale = float(arm.get('torque_limit_scale', 1.0))
    out = {'arm_limits': tuple(float(v) * scale for v in P.TORQUE_LIMITS_NM)}
    if 'platform_controller' in run.nodes:
        from mm_platform_ctrl.params import PlatformControllerParams as PP
        base = run.params.get('platform_controller', {})
        v = float(base.get('max_linear_vel_mps', PP().max_linear_vel_mps))
        w = float(base.get('max_angular_vel_radps', PP().max_angular_vel_radps))
        out['base_limits'] = (v, v, w)
    return out


def _compose_spec():
    from .graph import NodeSpec
    return NodeSpec('compose', 'mm_bringup', 'compose')


def _teardown(group: ProcessGroup, run: ResolvedRun, clock_source, compose: bool) -> dict:
    """Stop the simulation first, then the controllers (together), then the recorder (which
    takes what its readers still hold until none arrived for 0.3 s before it writes the file);
    every process is gone afterwards."""
    first = ['compose'] if compose else [clock_source] if clock_source else []
    codes = group.stop([n for n in first if n in group.procs], int_timeout_s=5.0,
                       term_timeout_s=3.0)
    rest = [n for n in run.nodes if n != clock_source and n in group.procs and not compose]
    codes.update(group.stop_together(rest, int_timeout_s=5.0, term_timeout_s=3.0))
    if 'recorder' in group.procs:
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
        # Reliable, the newest only: a realtime loop under SCHED_FIFO starves the runner
        # (SCHED_OTHER) on a small machine, and a best-effort reader loses the last /clock
        # samples of a run for good (the bridge sends none after its end); the runner would
        # then wait out the stall timeout and fail a run whose recording is complete.
        node.create_subscription(Clock, '/clock', on_clock,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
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

    def start_sim(self, executor, timeout_s: float,
                  service: str = '/sim_bridge/start') -> None:
        """Call the clock source's start service (std_srvs/Trigger): the bridge's
        ``/sim_bridge/start``, the bag player's ``/bag_player/resume``
        (:attr:`mm_bringup.graph.NodeSpec.start_service`). Both are idempotent, so a call
        without an answer after :data:`START_RETRY_S` is sent again: under load FastDDS can
        drop a response when the server has not matched the client's response reader yet
        (``service_is_ready()`` only says the request side is matched)."""
        from std_srvs.srv import Trigger
        cli = self.node.create_client(Trigger, service)
        t0 = time.monotonic()
        while not cli.service_is_ready():
            self._check_alive()
            executor.spin_once(timeout_sec=0.1)
            if time.monotonic() - t0 > timeout_s:
                raise RunFailed(f'service {service} did not appear within {timeout_s:.0f} s '
                                '(is the clock source started with autostart false, or '
                                'paused?)')
        fut, sent = cli.call_async(Trigger.Request()), time.monotonic()
        while not fut.done():
            self._check_alive()
            executor.spin_once(timeout_sec=0.1)
            if time.monotonic() - t0 > timeout_s:
                raise RunFailed(f'{service} did not answer')
            if not fut.done() and time.monotonic() - sent > START_RETRY_S:
                cli.remove_pending_request(fut)
                fut, sent = cli.call_async(Trigger.Request()), time.monotonic()
        res = fut.result()
        if not res.success:
            raise RunFailed(f'{service} refused: {res.message}')
