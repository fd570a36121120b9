"""CPU affinity of a whole process from ``MM_CPU_AFFINITY`` (like ros2_control's ``cpu_affinity``
or a launch prefix ``taskset -c``). ROS-free, Linux only.

``MM_CPU_AFFINITY=0`` or ``0,1`` or ``0-3,6``: :func:`apply_cpu_affinity` (called by every node
executable and the recorder before ``rclpy.init``) pins every thread the process has at that
moment (``/proc/self/task/*``: the interpreter's and e.g. OpenBLAS's threads started by imports)
to those CPUs; threads created later (DDS, executor) inherit the mask. ``os.sched_setaffinity(0)``
alone would pin only the calling thread.

Why: in lockstep the bridge and the arm controller wake each other 1000 times per sim second; on
one CPU the wake-up needs no cross-CPU interrupt, which is expensive in a VM (measured on a 2-vCPU
VM, docs/mm_bringup.md "CPU affinity").
"""
from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping

from .errors import InvalidParameter

#: The environment variable :func:`apply_cpu_affinity` reads.
ENV_VAR = 'MM_CPU_AFFINITY'

_ITEM = re.compile(r'(\d+)(?:-(\d+))?')


def parse_cpu_list(text: str) -> frozenset[int]:
    """``"0"``, ``"0,1"``, ``"0-3,6"`` (whitespace tolerated) -> the set of CPU indices.

    Raises:
        InvalidParameter: empty text, an empty item, a negative index, a reversed range or
            anything else that is not a CPU list (the message quotes ``text``).
    """
    if not isinstance(text, str):
        raise InvalidParameter(f'CPU list {text!r}: expected a string like "0", "0,1" or "0-3,6"')
    cpus: set[int] = set()
    items = text.split(',')
    if not text.strip():
        raise InvalidParameter(f'CPU list {text!r} is empty; expected e.g. "0", "0,1" or "0-3,6"')
    for item in items:
        s = re.sub(r'\s+', '', item)
        m = _ITEM.fullmatch(s)
        if not m:
            raise InvalidParameter(f'CPU list {text!r}: {item.strip()!r} is not a CPU index or a '
                                   'range a-b of non-negative integers (e.g. "0", "0,1", "0-3,6")')
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise InvalidParameter(f'CPU list {text!r}: range {s!r} is reversed (write {hi}-{lo})')
        cpus.update(range(lo, hi + 1))
    return frozenset(cpus)


def cpu_set(value, where: str = 'CPU list') -> frozenset[int]:
    """A CPU set from a string (:func:`parse_cpu_list`), an int or a list of ints (scenario
    files).

    Raises:
        InvalidParameter: anything else, a negative index or an empty list (names ``where``).
    """
    if isinstance(value, bool):
        raise InvalidParameter(f'{where}: {value!r} is not a CPU list')
    if isinstance(value, int):
        if value < 0:
            raise InvalidParameter(f'{where}: CPU index {value} is negative')
        return frozenset([value])
    if isinstance(value, str):
        try:
            return parse_cpu_list(value)
        except InvalidParameter as exc:
            raise InvalidParameter(f'{where}: {exc}') from exc
    if isinstance(value, (list, tuple, set, frozenset)):
        if not value:
            raise InvalidParameter(f'{where}: an empty list of CPUs')
        out: set[int] = set()
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InvalidParameter(f'{where}: {v!r} in {list(value)!r} is not a CPU index '
                                       '(a non-negative integer)')
            out.add(v)
        return frozenset(out)
    raise InvalidParameter(f'{where}: {value!r} is not a CPU list ("0-1,3", 2 or [0, 1])')


def format_cpu_list(cpus: Iterable[int]) -> str:
    """``{1, 0}`` -> ``"0,1"`` (sorted, comma-separated; what the nodes print and the run
    record stores)."""
    return ','.join(str(c) for c in sorted(cpus))


def _require_support() -> None:
    if not (hasattr(os, 'sched_setaffinity') and hasattr(os, 'sched_getaffinity')):
        raise InvalidParameter(f'{ENV_VAR}: CPU affinity needs Linux (os.sched_setaffinity); '
                               'this platform has none, unset the variable')


def allowed_cpus() -> frozenset[int]:
    """The CPUs this process may run on (``os.sched_getaffinity(0)``)."""
    _require_support()
    return frozenset(os.sched_getaffinity(0))


def check_allowed(cpus: Iterable[int], what: str = ENV_VAR,
                  allowed: Iterable[int] | None = None) -> None:
    """Raise :class:`InvalidParameter` naming the CPUs of ``cpus`` this process may not use and
    the ones it may."""
    allowed = frozenset(allowed) if allowed is not None else allowed_cpus()
    bad = sorted(set(cpus) - allowed)
    if bad:
        raise InvalidParameter(f'{what}: CPU {format_cpu_list(bad)} not available; this process '
                               f'may run on CPUs {format_cpu_list(allowed)}')


def thread_ids() -> list[int]:
    """The ids of this process's threads now (``/proc/self/task/*``; without /proc ``[0]``,
    the calling thread)."""
    try:
        return [int(t) for t in os.listdir('/proc/self/task')]
    except OSError:
        return [0]


def set_all_threads(cpus: Iterable[int]) -> None:
    """Set the affinity of every thread of this process (``/proc/self/task/*``); threads that
    end meanwhile are skipped."""
    _require_support()
    cpus = frozenset(cpus)
    for tid in thread_ids():
        try:
            os.sched_setaffinity(tid, cpus)
        except ProcessLookupError:
            continue


def apply_cpu_affinity(environ: Mapping[str, str] | None = None) -> frozenset[int] | None:
    """Pin the whole process to the CPUs in ``MM_CPU_AFFINITY`` (of ``environ``, default
    ``os.environ``).

    Returns:
        The CPU set applied, or None when the variable is unset or empty (nothing changed).

    Raises:
        InvalidParameter: not a CPU list, CPUs this process may not use (names them and the
            allowed ones), or a platform without ``sched_setaffinity``.
    """
    env = os.environ if environ is None else environ
    text = env.get(ENV_VAR, '')
    if not text or not text.strip():
        return None
    _require_support()
    try:
        cpus = parse_cpu_list(text)
    except InvalidParameter as exc:
        raise InvalidParameter(f'{ENV_VAR}: {exc}') from exc
    check_allowed(cpus, f'{ENV_VAR}={text}')
    set_all_threads(cpus)
    return cpus
