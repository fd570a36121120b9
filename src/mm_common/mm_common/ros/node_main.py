"""``main()`` for every node: environment defaults, EventsExecutor, clean shutdown.

A node that cannot start (invalid parameters, a model that fails its checks) logs the reason once
and the process exits with status 2, so the scenario runner and ``ros2 run`` users see why.
``MM_CPU_AFFINITY`` (:mod:`mm_common.cpu_affinity`) pins the process and ``MM_THREAD_PRIORITY``
(:mod:`mm_common.thread_priority`) puts it under SCHED_FIFO before ``rclpy.init``; a bad value, or
a priority this machine does not permit, is such a refusal; so is an invalid parameter
(:mod:`mm_common.ros.params`), one that rclpy rejects itself, and ROS arguments rcl cannot parse.

Shutdown: SIGINT and SIGTERM only ask the spin loop to stop (rclpy's own handlers, which shut
the context down at once while callbacks may still publish, are not installed). The loop then
stops the executor, destroys the nodes (their timers, subscriptions and threads stop; the sim
bridge joins its stepping thread) and only then shuts the context down, so no callback publishes
into an invalid context and the process exits 0. A further signal during that teardown is
ignored. An exception from a callback after the context was shut down by someone else (rclpy's
``ExternalShutdownException`` case) ends the loop as a shutdown; any other one propagates.
See docs/architecture.md "Parameters and shutdown".
"""
from __future__ import annotations

import gc
import os
import signal
import sys
import threading

from ..cpu_affinity import apply_cpu_affinity, format_cpu_list
from ..errors import InvalidParameter, MMError
from ..ros_env import apply_ros_env_defaults
from ..thread_priority import apply_thread_priority


def refuse(exc: MMError) -> int:
    """Print the one ``[refusing to start]`` line for ``exc`` on stderr; return status 2."""
    print(f'[refusing to start] {type(exc).__name__}: {exc}', file=sys.stderr, flush=True)
    return 2


def apply_process_scheduling() -> int | None:
    """At process start, before ``rclpy.init``: :func:`mm_common.cpu_affinity.apply_cpu_affinity`
    then :func:`mm_common.thread_priority.apply_thread_priority`; prints ``cpu affinity: 0,1`` and
    ``thread priority: SCHED_FIFO 20`` when applied. Returns 2 after printing the refusal for a
    bad or not permitted value, else None."""
    try:
        cpus = apply_cpu_affinity()
        priority = apply_thread_priority()
    except MMError as exc:
        return refuse(exc)
    if cpus is not None:
        print(f'cpu affinity: {format_cpu_list(cpus)}', flush=True)
    if priority is not None:
        print(f'thread priority: SCHED_FIFO {priority}', flush=True)
    return None


class StopRequest:
    """SIGINT/SIGTERM handlers that only record the request (:meth:`install`); :meth:`hold`
    ignores both during the teardown and :meth:`restore` puts the previous handlers back."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signal: int | None = None
        self._previous: dict[int, object] = {}

    def install(self) -> 'StopRequest':
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum, _frame) -> None:
        self.signal = signum
        self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()

    def hold(self) -> None:
        for sig in self._previous:
            signal.signal(sig, signal.SIG_IGN)

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()


def _process_name() -> str:
    return os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else 'node'


def _init_rclpy(args):
    """``rclpy.init`` without rclpy's signal handlers. Raises InvalidParameter for ROS arguments
    rcl cannot parse (a parameter file that is missing or not YAML, ``-p name`` without a
    value)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from .params import one_line
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.RCLError as exc:
        text = one_line(exc).removeprefix('failed to initialize rcl: ')
        raise InvalidParameter(f'{_process_name()}: {text}') from exc


def _refusal_from_rclpy(exc: Exception) -> InvalidParameter:
    """A ParameterException rclpy raised while a node was constructed (a node declaring a
    parameter outside :mod:`mm_common.ros.params`), as the one-line refusal naming the node."""
    from rclpy.node import Node
    from .params import one_line
    name, tb = _process_name(), exc.__traceback__
    while tb is not None:
        owner = tb.tb_frame.f_locals.get('self')
        if isinstance(owner, Node):
            try:
                name = owner.get_name()
            except Exception:  # noqa: BLE001 - not constructed far enough for a name
                pass
            break
        tb = tb.tb_next
    return InvalidParameter(f'{name}: {one_line(exc)}')


def run_nodes(node_factories, args=None, started_message: str | None = None) -> int:
    """Create each node with its factory, in order, and spin them all on one EventsExecutor
    until SIGINT/SIGTERM (the composition process runs several; a node's main() runs one).

    Returns:
        The process exit status: 0 after a clean shutdown (also on SIGINT/SIGTERM while
        messages flow), 2 when a node refused to start.
    """
    stop = StopRequest().install()
    try:
        return _run(node_factories, args, started_message, stop)
    finally:
        stop.restore()


def _run(node_factories, args, started_message, stop: StopRequest) -> int:
    apply_ros_env_defaults()
    refused = apply_process_scheduling()
    if refused is not None:
        return refused
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    try:
        _init_rclpy(args)
    except MMError as exc:
        return refuse(exc)
    nodes = []
    executor = None
    status = 0
    try:
        executor = EventsExecutor()
        for factory in node_factories:
            if stop.is_set():
                break
            node = factory()
            nodes.append(node)
            executor.add_node(node)
        if started_message and not stop.is_set():
            print(started_message, flush=True)
        freeze_startup_heap()
        spin_until_shutdown(executor, stop=stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except MMError as exc:
        status = refuse(exc)
    except ParameterException as exc:
        status = refuse(_refusal_from_rclpy(exc))
    finally:
        stop.hold()
        _teardown(executor, nodes)
        rclpy.try_shutdown()
    return status


def freeze_startup_heap() -> None:
    """Collect once, then move every object alive after start-up (modules, messages types,
    the models, the nodes) into the garbage collector's permanent generation (``gc.freeze``).

    A node of the 1 kHz loop allocates a few hundred short-lived objects per tick, so CPython's
    cyclic collector runs its generation-0 pass every few ticks and a full pass every few
    hundred; without the freeze, each full pass walks the whole start-up heap (rclpy, NumPy,
    Pinocchio, MuJoCo bindings: some 10^5 objects), tens of milliseconds in which no message is
    answered. After it, the collector only walks what was allocated since. Nothing is leaked:
    frozen objects are still freed by reference counting; only cycles among them are never
    collected, and start-up makes none that matter.
    """
    gc.collect()
    gc.freeze()


def _teardown(executor, nodes) -> None:
    """Executor first (no callback runs any more), then the nodes in reverse order; the caller
    shuts the context down last."""
    if executor is not None:
        for node in nodes:
            try:
                executor.remove_node(node)
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
    for node in reversed(nodes):
        try:
            node.destroy_node()
        except Exception as exc:  # noqa: BLE001 - shutting down anyway; say what failed
            print(f'[shutdown] destroying a node failed: {type(exc).__name__}: {exc}',
                  file=sys.stderr, flush=True)
    if executor is not None:
        try:
            executor.shutdown(timeout_sec=1.0)
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass


def run_node(node_factory, args=None) -> int:
    """Create the node with ``node_factory()`` and spin it until SIGINT/SIGTERM (exit status as
    :func:`run_nodes`)."""
    return run_nodes([node_factory], args)


def spin_until_shutdown(executor, period_s: float = 0.1, stop: StopRequest | None = None) -> None:
    """Spin ``executor`` until ``stop`` is requested (SIGINT/SIGTERM) or the context shuts down.

    ``EventsExecutor.spin()`` of the rclpy 7.1.6 wheel ignores SIGINT and busy-waits; a loop of
    ``spin_once(timeout)`` returns on the signal and idles at no CPU cost. An exception from a
    callback once the context is no longer valid (shut down elsewhere) ends the loop; before
    that it propagates.
    """
    import rclpy
    while rclpy.ok() and not (stop is not None and stop.is_set()):
        try:
            executor.spin_once(timeout_sec=period_s)
        except Exception:
            if rclpy.ok():
                raise
            break


def main_for(node_factory):
    """Build a console-script ``main(args=None)`` that runs ``node_factory``."""
    def main(args=None):
        sys.exit(run_node(node_factory, args))
    return main
