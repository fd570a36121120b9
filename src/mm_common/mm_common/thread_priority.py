"""Real-time thread priority of a whole process from ``MM_THREAD_PRIORITY`` (like ros2_control's
``thread_priority``: ``SCHED_FIFO`` at that priority). ROS-free, Linux only.

``MM_THREAD_PRIORITY=20``: :func:`apply_thread_priority` (called by every node executable and
the recorder before ``rclpy.init``, after the CPU affinity) puts every thread the process has at
that moment (``/proc/self/task/*``) under ``SCHED_FIFO`` with priority 20 (1 … 99); threads
created later (DDS, executor) inherit it. Unset, empty or ``0``: nothing changes
(``SCHED_OTHER``, the default).

Permission: ``SCHED_FIFO`` needs ``CAP_SYS_NICE`` (root) or an ``RLIMIT_RTPRIO`` of at least the
priority (``ulimit -r``; on a robot PC e.g. ``@realtime - rtprio 99`` in
``/etc/security/limits.conf`` and the user in group ``realtime``, as ros2_control's docs
describe). A priority that is not permitted is refused with that explanation, never silently
dropped: a benchmark or a controller believed to run real-time must not quietly run without.

Why: in lockstep the bridge and the arm controller wake each other 1000 times per sim second,
and under ``SCHED_OTHER`` each woken reader (recorder, runner) can preempt the loop's writer on
its CPU. Measured on a 2-vCPU VM: arm loop RTF 0.67–0.69 → 1.02–1.04 with the bridge, the arm
controller and the coordinator at priority 20 (docs/mm_bringup.md "Thread priority").
"""
from __future__ import annotations

import os
import resource
import threading
from collections.abc import Mapping

from .cpu_affinity import thread_ids
from .errors import InvalidParameter

#: The environment variable :func:`apply_thread_priority` reads.
ENV_VAR = 'MM_THREAD_PRIORITY'
#: The SCHED_FIFO priority range on Linux.
MIN_PRIORITY, MAX_PRIORITY = 1, 99


def _require_support() -> None:
    if not all(hasattr(os, n) for n in ('sched_setscheduler', 'SCHED_FIFO', 'sched_param')):
        raise InvalidParameter(f'{ENV_VAR}: a real-time thread priority needs Linux '
                               '(os.sched_setscheduler with SCHED_FIFO); this platform has none, '
                               'unset it')


def parse_priority(value, where: str = 'thread priority') -> int:
    """A SCHED_FIFO priority from an int or a string of digits: 1 … 99, or 0 for "none".

    Raises:
        InvalidParameter: anything else (the message quotes ``value`` and names ``where``).
    """
    if isinstance(value, bool):
        raise InvalidParameter(f'{where}: {value!r} is not a priority (an integer 1-99, 0: none)')
    if isinstance(value, str):
        s = value.strip()
        if not s.isdigit():
            raise InvalidParameter(f'{where}: {value!r} is not a priority (an integer 1-99, 0: '
                                   'none)')
        value = int(s)
    if not isinstance(value, int):
        raise InvalidParameter(f'{where}: {value!r} is not a priority (an integer 1-99, 0: none)')
    if value != 0 and not MIN_PRIORITY <= value <= MAX_PRIORITY:
        raise InvalidParameter(f'{where}: priority {value} out of range: SCHED_FIFO takes '
                               f'{MIN_PRIORITY}-{MAX_PRIORITY} (0: none)')
    return value


def _not_permitted(priority: int, what: str, exc: OSError) -> InvalidParameter:
    soft, _hard = resource.getrlimit(resource.RLIMIT_RTPRIO)
    limit = 'unlimited' if soft == resource.RLIM_INFINITY else str(soft)
    return InvalidParameter(
        f'{what}: SCHED_FIFO priority {priority} is not permitted here ({exc.strerror}); it needs '
        f'CAP_SYS_NICE or an RLIMIT_RTPRIO of at least {priority} (ulimit -r is {limit}; e.g. '
        '"@realtime - rtprio 99" in /etc/security/limits.conf), or leave the priority unset')


def check_permitted(priority: int, what: str = 'thread priority') -> None:
    """Raise :class:`InvalidParameter` (with what to change) when this process could not give
    a thread ``priority``; tried on a short-lived thread of its own, nothing else changes."""
    _require_support()
    if priority == 0:
        return
    ready, done = threading.Event(), threading.Event()
    t = threading.Thread(target=lambda: (ready.set(), done.wait()), daemon=True)
    t.start()
    ready.wait()
    try:
        os.sched_setscheduler(t.native_id, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError as exc:
        raise _not_permitted(priority, what, exc) from exc
    finally:
        done.set()
        t.join()


def refusal(priority: int) -> str | None:
    """Why this process could not give a thread ``priority`` (the message of
    :func:`check_permitted`), or None when it could (tests and benchmarks skip on it)."""
    try:
        check_permitted(priority)
    except InvalidParameter as exc:
        return str(exc)
    return None


def set_all_threads(priority: int) -> None:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (0: SCHED_OTHER);
    threads that end meanwhile are skipped.

    Raises:
        PermissionError: the process may not (nothing was changed if the first thread failed).
    """
    _require_support()
    policy = os.SCHED_FIFO if priority else os.SCHED_OTHER
    for tid in thread_ids():
        try:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
        except ProcessLookupError:
            continue


def apply_thread_priority(environ: Mapping[str, str] | None = None) -> int | None:
    """Put the whole process under SCHED_FIFO at ``MM_THREAD_PRIORITY`` (of ``environ``,
    default ``os.environ``).

    Returns:
        The priority applied, or None when the variable is unset, empty or 0 (nothing changed).

    Raises:
        InvalidParameter: not a priority 0-99, not permitted here (says what would permit it),
            or a platform without SCHED_FIFO.
    """
    env = os.environ if environ is None else environ
    text = env.get(ENV_VAR, '')
    if not text or not text.strip():
        return None
    priority = parse_priority(text, f'{ENV_VAR}={text}')
    if priority == 0:
        return None
    try:
        set_all_threads(priority)                # checks the platform first
    except PermissionError as exc:
        raise _not_permitted(priority, f'{ENV_VAR}={text}', exc) from exc
    return priority
