"""Process orchestration without ``launch``: start, watch and tear down node processes by PID.

ROS-free. Each process gets its own session (``start_new_session``, so its process group id is
its pid and a Ctrl-C in the terminal reaches only the runner), its own environment and a log file
``<log_dir>/<name>.log`` (stdout and stderr). Teardown sends SIGINT, waits, then SIGTERM, waits,
then SIGKILL, to each process group the group started, and reaps everything.

:func:`read_usage` reads a process's CPU time and peak resident memory from /proc (with its
live process-group members and the children it reaped), for the run's resource figures;
:func:`parse_proc_stat`, :func:`parse_vm_hwm_kb` and :func:`usage_summary` are the pure parts.

FastDDS leaves shared-memory files in /dev/shm when a participant dies without cleaning up
(``fastrtps_*``, ``fast_datasharing_*``, ``sem.fastrtps_*``). :class:`ShmJanitor` snapshots
/dev/shm before a run, records the files the run's own processes map while they live, and after
teardown removes new files that the run's processes mapped (or the port files of the run's
ROS_DOMAIN_ID) and no live process maps any more. It never touches files that existed before,
files it cannot attribute to the run, or files still mapped by anyone.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .errors import InvalidProcStat, RunFailed

SHM_DIR = Path('/dev/shm')
SHM_PREFIXES = ('fastrtps_', 'fast_datasharing_', 'sem.fastrtps_', 'sem.fast_datasharing_')
_PORT = re.compile(r'fastrtps_port(\d+)')


@dataclass
class ManagedProcess:
    """One started process."""

    name: str
    argv: list[str]
    popen: subprocess.Popen
    log_path: Path
    started_at: float
    returncode: int | None = None
    signals_sent: list[str] = field(default_factory=list)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def poll(self) -> int | None:
        if self.returncode is None:
            self.returncode = self.popen.poll()
        return self.returncode

    def log_tail(self, lines: int = 20) -> str:
        """The last ``lines`` lines of the process's log."""
        try:
            text = self.log_path.read_text(errors='replace')
        except OSError:
            return ''
        return '\n'.join(text.splitlines()[-lines:])


class ProcessGroup:
    """Starts named processes and guarantees they are gone after :meth:`teardown`.

    Usable as a context manager (teardown on exit, also on exceptions).

    Args:
        log_dir: directory for ``<name>.log`` files (created).
        env: environment for every process (default: a copy of ``os.environ``).
    """

    def __init__(self, log_dir: Path, env: Mapping[str, str] | None = None):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        self.procs: dict[str, ManagedProcess] = {}

    def __enter__(self) -> 'ProcessGroup':
        return self

    def __exit__(self, *exc) -> None:
        self.teardown()

    def start(self, name: str, argv: Sequence[str], env: Mapping[str, str] | None = None,
              cwd: str | None = None) -> ManagedProcess:
        """Start ``argv`` as process ``name`` in its own session, logging to ``<name>.log``.

        ``env`` entries are added to the group's environment; a value ``None`` removes the
        variable for this process."""
        if name in self.procs and self.procs[name].poll() is None:
            raise RunFailed(f'process {name!r} is already running (pid {self.procs[name].pid})')
        log_path = self.log_dir / f'{name}.log'
        log = open(log_path, 'ab', buffering=0)
        full_env = dict(self.env)
        for k, v in (env or {}).items():
            if v is None:
                full_env.pop(k, None)
            else:
                full_env[k] = v
        full_env.setdefault('PYTHONUNBUFFERED', '1')
        try:
            popen = subprocess.Popen(list(argv), stdin=subprocess.DEVNULL, stdout=log,
                                     stderr=subprocess.STDOUT, env=full_env, cwd=cwd,
                                     start_new_session=True)
        finally:
            log.close()
        mp = ManagedProcess(name, list(argv), popen, log_path, time.monotonic())
        self.procs[name] = mp
        return mp

    def pids(self) -> list[int]:
        return [p.pid for p in self.procs.values()]

    def dead(self) -> list[ManagedProcess]:
        """Processes that have exited (early death detection)."""
        return [p for p in self.procs.values() if p.poll() is not None]

    def alive(self) -> list[ManagedProcess]:
        return [p for p in self.procs.values() if p.poll() is None]

    def stop(self, names: Sequence[str] | None = None, int_timeout_s: float = 5.0,
             term_timeout_s: float = 3.0) -> dict[str, int]:
        """SIGINT -> wait -> SIGTERM -> wait -> SIGKILL the named processes (all by default),
        in the given order, waiting for each group before the next. Returns exit codes."""
        todo = [self.procs[n] for n in (names if names is not None else list(self.procs))
                if n in self.procs]
        for p in todo:
            _stop_one(p, int_timeout_s, term_timeout_s)
        return {p.name: p.returncode for p in todo}

    def stop_together(self, names: Sequence[str] | None = None, int_timeout_s: float = 5.0,
                      term_timeout_s: float = 3.0) -> dict[str, int]:
        """SIGINT to the named processes (all by default) at once, one shared wait, then
        SIGTERM -> wait -> SIGKILL per process still alive. Returns exit codes."""
        todo = [self.procs[n] for n in (names if names is not None else list(self.procs))
                if n in self.procs]
        for p in todo:
            if p.poll() is None:
                _signal_group(p, signal.SIGINT)
        deadline = time.monotonic() + int_timeout_s
        for p in todo:
            _wait(p, max(0.0, deadline - time.monotonic()))
        for p in todo:
            _stop_one(p, 0.0, term_timeout_s)
        return {p.name: p.returncode for p in todo}

    def teardown(self, int_timeout_s: float = 5.0, term_timeout_s: float = 3.0) -> dict[str, int]:
        """Stop every process (SIGINT to all at once, then escalate per process) and reap."""
        return self.stop_together(None, int_timeout_s, term_timeout_s)


def _signal_group(p: ManagedProcess, sig: int) -> None:
    """Signal the process group the process leads (its own session), else the process itself."""
    p.signals_sent.append(signal.Signals(sig).name)
    try:
        os.killpg(p.pid, sig)
    except ProcessLookupError:
        try:
            os.kill(p.pid, sig)
        except ProcessLookupError:
            pass


def _wait(p: ManagedProcess, timeout_s: float) -> bool:
    try:
        p.returncode = p.popen.wait(timeout=timeout_s)
        return True
    except subprocess.TimeoutExpired:
        return False


def _stop_one(p: ManagedProcess, int_timeout_s: float, term_timeout_s: float) -> None:
    if p.poll() is None and int_timeout_s > 0:
        _signal_group(p, signal.SIGINT)
        if _wait(p, int_timeout_s):
            _kill_leftovers(p)
            return
    if p.poll() is None:
        _signal_group(p, signal.SIGTERM)
        if _wait(p, term_timeout_s):
            _kill_leftovers(p)
            return
    if p.poll() is None:
        _signal_group(p, signal.SIGKILL)
        _wait(p, 5.0)
    _kill_leftovers(p)


def _kill_leftovers(p: ManagedProcess) -> None:
    """Children the process left in its group (same pgid) get SIGKILL."""
    for pid in group_members(p.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def group_members(pgid: int, proc: Path = Path('/proc')) -> list[int]:
    """Live pids whose process group is ``pgid`` (from /proc; zombies excluded)."""
    out = []
    for d in Path(proc).iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / 'stat').read_text()
        except OSError:
            continue
        # pid (comm) state ppid pgrp ...
        rest = stat[stat.rfind(')') + 2:].split()
        if len(rest) > 2 and int(rest[2]) == pgid and rest[0] != 'Z':
            out.append(int(d.name))
    return out


@dataclass(frozen=True)
class ProcStat:
    """The fields of ``/proc/<pid>/stat`` used here; times in clock ticks."""

    pid: int
    state: str
    pgrp: int
    utime: int
    stime: int
    cutime: int   # waited-for children
    cstime: int


def parse_proc_stat(text: str) -> ProcStat:
    """Parse ``/proc/<pid>/stat`` (the command name may hold spaces and parentheses).

    Raises:
        InvalidProcStat: the text is not a stat line.
    """
    close = text.rfind(')')
    if close < 0 or '(' not in text[:close]:
        raise InvalidProcStat(f'not a /proc/<pid>/stat line: {text[:80]!r}')
    pid = int(text[:text.index('(')].strip())
    rest = text[close + 2:].split()
    # rest[0] is field 3 (state); utime is field 14, stime 15, cutime 16, cstime 17
    if len(rest) < 15:
        raise InvalidProcStat(f'/proc/<pid>/stat line too short: {text[:80]!r}')
    return ProcStat(pid, rest[0], int(rest[2]), int(rest[11]), int(rest[12]), int(rest[13]),
                    int(rest[14]))


def parse_vm_hwm_kb(status_text: str) -> int | None:
    """``VmHWM`` (peak resident set size) of ``/proc/<pid>/status`` [kB]; None when absent
    (a zombie or a kernel thread)."""
    for line in status_text.splitlines():
        if line.startswith('VmHWM:'):
            parts = line.split()
            if len(parts) >= 2 and parts[1].isdigit():
                return int(parts[1])
    return None


@dataclass(frozen=True)
class Usage:
    """CPU time [s] and peak resident memory [kB] of one started process: the process (with
    the children it reaped) plus the live members of its process group."""

    cpu_s: float
    max_rss_kb: int
    pids: tuple[int, ...]


_CLK_TCK = os.sysconf('SC_CLK_TCK') if hasattr(os, 'sysconf') else 100


def read_usage(pid: int, group: bool = True, proc: Path = Path('/proc')) -> Usage | None:
    """Usage of ``pid`` (and, with ``group``, of the other live processes of its process group,
    which the runner's children lead); None when ``pid`` has exited (gone or a zombie).

    VmHWM is summed over the group's processes (each one's own peak)."""
    try:
        st = parse_proc_stat((proc / str(pid) / 'stat').read_text())
        hwm = parse_vm_hwm_kb((proc / str(pid) / 'status').read_text())
    except (OSError, ValueError):
        return None
    if st.state in ('Z', 'X') or hwm is None:
        return None
    ticks = st.utime + st.stime + st.cutime + st.cstime
    rss, pids = hwm, [pid]
    for member in (group_members(pid, proc) if group else []):
        if member == pid:
            continue
        try:
            ms = parse_proc_stat((proc / str(member) / 'stat').read_text())
            mh = parse_vm_hwm_kb((proc / str(member) / 'status').read_text())
        except (OSError, ValueError):
            continue
        ticks += ms.utime + ms.stime + ms.cutime + ms.cstime
        rss += mh or 0
        pids.append(member)
    return Usage(ticks / _CLK_TCK, rss, tuple(pids))


def usage_summary(end: Mapping[str, Usage], start: Mapping[str, Usage] | None,
                  window_s: float, in_graph: Sequence[str] | None = None
                  ) -> tuple[dict[str, dict], float | None]:
    """``({name: {cpu_s, cpu_share, cpu_total_s, max_rss_mb}}, graph_peak_rss_mb)``.

    ``cpu_s`` is the CPU time over the window (``end`` - ``start``; since the process started
    when it has no ``start`` sample), ``cpu_share`` = ``cpu_s`` / ``window_s`` (1.0 = one CPU),
    ``cpu_total_s`` since the process started. ``graph_peak_rss_mb`` sums ``max_rss_mb`` over
    the names in ``in_graph`` (all when None); None when none of them was sampled."""
    out: dict[str, dict] = {}
    total, counted = 0.0, False
    for name, u in end.items():
        s0 = (start or {}).get(name)
        cpu = u.cpu_s - s0.cpu_s if s0 is not None else u.cpu_s
        cpu = max(0.0, cpu)
        rss_mb = u.max_rss_kb / 1024.0
        out[name] = {'cpu_s': round(cpu, 3),
                     'cpu_share': round(cpu / window_s, 4) if window_s > 0 else None,
                     'cpu_total_s': round(u.cpu_s, 3), 'max_rss_mb': round(rss_mb, 1)}
        if in_graph is None or name in in_graph:
            total += rss_mb
            counted = True
    return out, (round(total, 1) if counted else None)


def pid_alive(pid: int) -> bool:
    """True when ``pid`` exists and is not a zombie."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat[stat.rfind(')') + 2:].split()[0] != 'Z'


def shm_files(shm_dir: Path = SHM_DIR) -> set[str]:
    """Names of FastDDS shared-memory files in ``shm_dir``."""
    try:
        return {n for n in os.listdir(shm_dir) if n.startswith(SHM_PREFIXES)}
    except OSError:
        return set()


def mapped_shm(pids: Sequence[int] | None = None, shm_dir: Path = SHM_DIR) -> set[str]:
    """Names of files under ``shm_dir`` the given processes (all when None) map or hold open.

    FastDDS maps its segments and port queues and keeps their ``*_el`` lock files open, so both
    /proc/<pid>/maps and /proc/<pid>/fd are read.
    """
    prefix = str(shm_dir) + '/'
    in_maps = re.compile(re.escape(prefix.encode()) + rb'([^\n]+)')
    out: set[str] = set()
    if pids is None:
        pids = [int(d) for d in os.listdir('/proc') if d.isdigit()]
    for pid in pids:
        try:
            with open(f'/proc/{pid}/maps', 'rb') as f:
                maps = f.read()
        except OSError:
            continue
        for m in in_maps.finditer(maps):
            out.add(m.group(1).decode(errors='replace').strip().removesuffix(' (deleted)'))
        try:
            fds = os.listdir(f'/proc/{pid}/fd')
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(f'/proc/{pid}/fd/{fd}')
            except OSError:
                continue
            if target.startswith(prefix):
                out.add(target[len(prefix):].removesuffix(' (deleted)'))
    return out


def shm_family(name: str) -> str:
    """The FastDDS object a file belongs to: ``fastrtps_X`` for ``fastrtps_X``,
    ``fastrtps_X_el`` and ``sem.fastrtps_X_mutex``."""
    base = name.removeprefix('sem.')
    for suffix in ('_mutex', '_el'):
        base = base.removesuffix(suffix)
    return base


def domain_port_range(domain_id: int) -> range:
    """RTPS ports of a ROS domain: 7400 + 250 * domain_id ... + 249."""
    base = 7400 + 250 * int(domain_id)
    return range(base, base + 250)


class ShmJanitor:
    """Removes the FastDDS shared-memory files a run leaves behind (see the module docstring).

    Args:
        domain_id: the run's ROS_DOMAIN_ID (port files of its ports count as the run's).
        shm_dir: /dev/shm (a temporary directory in tests).
    """

    def __init__(self, domain_id: int | None = None, shm_dir: Path = SHM_DIR):
        self.shm_dir = Path(shm_dir)
        self.domain_id = domain_id
        self.before: set[str] = set()
        self.owned: set[str] = set()
        self.removed: list[str] = []

    def snapshot(self) -> None:
        """Remember what exists before the run."""
        self.before = shm_files(self.shm_dir)

    def observe(self, pids: Sequence[int]) -> None:
        """Record the files the run's live processes map or hold open (call periodically)."""
        self.owned |= {shm_family(n) for n in mapped_shm(pids, self.shm_dir)
                       if n.startswith(SHM_PREFIXES)}

    def _ours(self, name: str) -> bool:
        if shm_family(name) in self.owned:
            return True
        m = _PORT.search(name)
        return bool(m and self.domain_id is not None
                    and int(m.group(1)) in domain_port_range(self.domain_id))

    def cleanup(self, ignore_pids: Sequence[int] = ()) -> list[str]:
        """Delete new, attributable files no live process maps; return their names.

        Args:
            ignore_pids: processes whose mappings do not count, e.g. the runner itself after
                its own DDS context is shut down (rclpy keeps peers' segments mapped until the
                interpreter exits; unlinking a mapped file is safe, the mapping stays valid).
        """
        new = shm_files(self.shm_dir) - self.before
        candidates = {n for n in new if self._ours(n)}
        if not candidates:
            return []
        skip = {int(p) for p in ignore_pids}
        pids = [int(d) for d in os.listdir('/proc') if d.isdigit() and int(d) not in skip]
        in_use = {shm_family(n) for n in mapped_shm(pids, self.shm_dir)}
        for name in sorted(n for n in candidates if shm_family(n) not in in_use):
            try:
                (self.shm_dir / name).unlink()
                self.removed.append(name)
            except FileNotFoundError:
                pass
            except OSError:
                continue
        return list(self.removed)

    def leftovers(self) -> list[str]:
        """New attributable files still present and not mapped by any live process."""
        new = {n for n in shm_files(self.shm_dir) - self.before if self._ours(n)}
        in_use = {shm_family(n) for n in mapped_shm(None, self.shm_dir)}
        return sorted(n for n in new if shm_family(n) not in in_use)
