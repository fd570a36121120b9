"""ProcessGroup teardown escalation and the shared-memory janitor (plain processes, no ROS)."""
import os
import sys
import time

from mm_bringup.processes import (ProcessGroup, ShmJanitor, domain_port_range, group_members,
                                  pid_alive, shm_family)

IGNORES_SIGINT = ('import signal, time\n'
                  'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
                  'print("ready", flush=True)\n'
                  'time.sleep(60)\n')
IGNORES_ALL = ('import signal, time\n'
               'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
               'signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
               'time.sleep(60)\n')
# SIGINT as a terminal gives it, whatever the test run inherited (a shell's background job
# starts with SIGINT ignored, and Python then installs no KeyboardInterrupt handler).
POLITE = ('import signal, time\n'
          'signal.signal(signal.SIGINT, signal.default_int_handler)\n'
          'time.sleep(60)\n')
SPAWNS_CHILD = ('import subprocess, sys, time\n'
                'subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])\n'
                'time.sleep(60)\n')


def _wait_log(group, name, text, timeout=10.0):
    t0 = time.monotonic()
    while text not in group.procs[name].log_path.read_text():
        assert time.monotonic() - t0 < timeout, group.procs[name].log_tail()
        time.sleep(0.05)


def test_sigint_then_sigterm_then_sigkill(tmp_path):
    """A process ignoring SIGINT gets SIGTERM; one ignoring both gets SIGKILL; none survives."""
    g = ProcessGroup(tmp_path)
    a = g.start('polite', [sys.executable, '-c', POLITE])
    b = g.start('no_int', [sys.executable, '-c', IGNORES_SIGINT])
    c = g.start('stubborn', [sys.executable, '-c', IGNORES_ALL])
    _wait_log(g, 'no_int', 'ready')
    time.sleep(0.3)
    codes = g.teardown(int_timeout_s=1.0, term_timeout_s=1.0)
    assert codes['polite'] != 0 and a.signals_sent == ['SIGINT']
    assert b.signals_sent == ['SIGINT', 'SIGTERM'] and codes['no_int'] == -15
    assert c.signals_sent == ['SIGINT', 'SIGTERM', 'SIGKILL'] and codes['stubborn'] == -9
    assert not any(pid_alive(p) for p in (a.pid, b.pid, c.pid))


def test_children_in_the_group_are_killed(tmp_path):
    """Grandchildren in a node's process group do not outlive the teardown."""
    g = ProcessGroup(tmp_path)
    p = g.start('parent', [sys.executable, '-c', SPAWNS_CHILD])
    t0 = time.monotonic()
    while len(group_members(p.pid)) < 2:
        assert time.monotonic() - t0 < 10
        time.sleep(0.05)
    members = group_members(p.pid)
    g.teardown(int_timeout_s=2.0)
    time.sleep(0.2)
    assert not any(pid_alive(m) for m in members)


def test_own_session_and_log_and_early_death(tmp_path):
    """Each process leads its own session, logs to <name>.log, and its death is detected."""
    with ProcessGroup(tmp_path, env={**os.environ, 'MM_X': 'hello'}) as g:
        p = g.start('echo', [sys.executable, '-c',
                             'import os, sys; print(os.environ["MM_X"], os.getsid(0) == '
                             'os.getpid()); sys.exit(4)'])
        t0 = time.monotonic()
        while not g.dead():
            assert time.monotonic() - t0 < 10
            time.sleep(0.05)
        assert g.dead()[0].returncode == 4
        assert p.log_tail().strip() == 'hello True'


def test_shm_janitor(tmp_path):
    """Only new files the run's processes held, or port files of its domain, are removed, and
    only when nobody maps or holds them."""
    shm = tmp_path
    (shm / 'fastrtps_old').write_bytes(b'x')                 # existed before: kept
    jan = ShmJanitor(domain_id=44, shm_dir=shm)
    jan.snapshot()
    port = domain_port_range(44).start + 11
    for name in ['fastrtps_abc', 'fastrtps_abc_el', f'fastrtps_port{port}',
                 f'sem.fastrtps_port{port}_mutex', 'fastrtps_port7000', 'fastrtps_other',
                 'fastrtps_held', 'unrelated_file']:
        (shm / name).write_bytes(b'x')
    holder = open(shm / 'fastrtps_held', 'rb')               # held open by a live process
    try:
        jan.owned |= {'fastrtps_abc', 'fastrtps_held'}      # as observe() would record
        removed = jan.cleanup()
    finally:
        holder.close()
    assert sorted(removed) == sorted(['fastrtps_abc', 'fastrtps_abc_el', f'fastrtps_port{port}',
                                      f'sem.fastrtps_port{port}_mutex'])
    left = sorted(os.listdir(shm))
    assert left == ['fastrtps_held', 'fastrtps_old', 'fastrtps_other', 'fastrtps_port7000',
                    'unrelated_file']


def test_shm_family():
    """Segment, lock file and semaphore of one FastDDS object share a family name."""
    assert shm_family('fastrtps_port7001_el') == 'fastrtps_port7001'
    assert shm_family('sem.fastrtps_port7001_mutex') == 'fastrtps_port7001'
    assert shm_family('fastrtps_1a2b') == 'fastrtps_1a2b'
