"""``main()`` for every node: environment defaults, EventsExecutor, clean shutdown.

A node that cannot start (invalid parameters, a model that fails its checks) logs the reason once
and the process exits with status 2, so the scenario runner and ``ros2 run`` users see why.
``MM_CPU_AFFINITY`` (:mod:`mm_common.cpu_affinity`) pins the process and ``MM_THREAD_PRIORITY``
(:mod:`mm_common.thread_priority`) puts it under SCHED_FIFO before ``rclpy.init``; a bad value, or
a priority this machine does not permit, is such a refusal.
"""
from __future__ import annotations

import sys

from ..cpu_affinity import apply_cpu_affinity, format_cpu_list
from ..errors import MMError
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


def run_nodes(node_factories, args=None, started_message: str | None = None) -> int:
    """Create each node with its factory, in order, and spin them all on one EventsExecutor
    until SIGINT/SIGTERM (the composition process runs several; a node's main() runs one).

    Returns:
        The process exit status: 0 after a clean shutdown, 2 when a node refused to start.
    """
    apply_ros_env_defaults()
    refused = apply_process_scheduling()
    if refused is not None:
        return refused
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    rclpy.init(args=args)
    nodes = []
    status = 0
    try:
        executor = EventsExecutor()
        for factory in node_factories:
            node = factory()
            nodes.append(node)
            executor.add_node(node)
        if started_message:
            print(started_message, flush=True)
        spin_until_shutdown(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except MMError as exc:
        status = refuse(exc)
    finally:
        for node in reversed(nodes):
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
        rclpy.try_shutdown()
    return status


def run_node(node_factory, args=None) -> int:
    """Create the node with ``node_factory()`` and spin it until SIGINT/SIGTERM (exit status as
    :func:`run_nodes`)."""
    return run_nodes([node_factory], args)


def spin_until_shutdown(executor, period_s: float = 0.1) -> None:
    """Spin ``executor`` until the context shuts down (SIGINT/SIGTERM).

    ``EventsExecutor.spin()`` of the rclpy 7.1.6 wheel ignores SIGINT and busy-waits; a loop of
    ``spin_once(timeout)`` returns on the signal (KeyboardInterrupt) and idles at no CPU cost.
    """
    import rclpy
    while rclpy.ok():
        executor.spin_once(timeout_sec=period_s)


def main_for(node_factory):
    """Build a console-script ``main(args=None)`` that runs ``node_factory``."""
    def main(args=None):
        sys.exit(run_node(node_factory, args))
    return main
