"""Per-process resource figures: parsing /proc text, reading a live process, the summary."""
import os
import subprocess
import sys

import pytest

from mm_bringup.processes import (Usage, parse_proc_stat, parse_vm_hwm_kb, read_usage,
                                  usage_summary)

# /proc/<pid>/stat of a node process; the command name holds a space and a parenthesis
STAT = ('4242 (arm (ctrl) x) S 4200 4242 4242 0 -1 4194560 51234 0 12 0 '
        '1234 567 89 10 20 0 9 0 123456 1650000000 52000 18446744073709551615 '
        '1 1 0 0 0 0 0 16781312 2 0 0 0 17 1 0 0 0 0 0\n')

STATUS = """Name:\tarm_controller
Umask:\t0022
State:\tS (sleeping)
Tgid:\t4242
Pid:\t4242
VmPeak:\t 1700000 kB
VmSize:\t 1650000 kB
VmHWM:\t  212480 kB
VmRSS:\t  208000 kB
Threads:\t9
"""

ZOMBIE_STATUS = """Name:\tpython3
State:\tZ (zombie)
Tgid:\t4243
Threads:\t1
"""


def test_parse_proc_stat_fields():
    st = parse_proc_stat(STAT)
    assert (st.pid, st.state, st.pgrp) == (4242, 'S', 4242)
    assert (st.utime, st.stime, st.cutime, st.cstime) == (1234, 567, 89, 10)


def test_parse_proc_stat_refuses_other_text():
    with pytest.raises(ValueError):
        parse_proc_stat('not a stat line')
    with pytest.raises(ValueError):
        parse_proc_stat('12 (short) S 1 2')


def test_parse_vm_hwm():
    assert parse_vm_hwm_kb(STATUS) == 212480
    assert parse_vm_hwm_kb(ZOMBIE_STATUS) is None


def test_read_usage_from_a_proc_tree(tmp_path):
    """The leader with its reaped children plus a live member of its group; a zombie member
    and a process of another group are not counted."""
    def put(pid, stat, status):
        d = tmp_path / str(pid)
        d.mkdir()
        (d / 'stat').write_text(stat)
        (d / 'status').write_text(status)
    put(4242, STAT, STATUS)
    put(4250, '4250 (worker) R 4242 4242 4242 0 -1 0 0 0 0 0 100 50 0 0 20 0 1 0 1 1 1',
        'Name:\tworker\nVmHWM:\t   10240 kB\n')
    put(4251, '4251 (gone) Z 4242 4242 4242 0 -1 0 0 0 0 0 900 900 0 0 20 0 1 0 1 1 1',
        ZOMBIE_STATUS)
    put(4300, '4300 (other) S 1 4300 4300 0 -1 0 0 0 0 0 700 700 0 0 20 0 1 0 1 1 1',
        'VmHWM:\t 99999 kB\n')
    u = read_usage(4242, proc=tmp_path)
    tck = os.sysconf('SC_CLK_TCK')
    assert u.cpu_s == pytest.approx((1234 + 567 + 89 + 10 + 100 + 50) / tck)
    assert u.max_rss_kb == 212480 + 10240
    assert sorted(u.pids) == [4242, 4250]
    alone = read_usage(4242, group=False, proc=tmp_path)
    assert alone.pids == (4242,) and alone.max_rss_kb == 212480


def test_read_usage_of_an_exited_process_is_none(tmp_path):
    assert read_usage(999999, proc=tmp_path) is None
    d = tmp_path / '4243'
    d.mkdir()
    (d / 'stat').write_text('4243 (python3) Z 1 4243 4243 0 -1 0 0 0 0 0 5 5 0 0 20 0 1 0 1 0 0')
    (d / 'status').write_text(ZOMBIE_STATUS)
    assert read_usage(4243, proc=tmp_path) is None


def test_read_usage_of_a_live_process():
    # the child burns 0.3 s of CPU (not of wall time: on a loaded machine that was less than
    # 0.1 s of CPU), says so, then idles
    p = subprocess.Popen([sys.executable, '-c', 'import time\n'
                          'while time.process_time() < 0.3: pass\nprint("done", flush=True)\n'
                          'time.sleep(30)'], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == 'done'
        u = read_usage(p.pid)
        assert u is not None and u.pids == (p.pid,)
        assert 0.1 < u.cpu_s < 5.0 and u.max_rss_kb > 1000
    finally:
        p.kill()
        p.wait()
    assert read_usage(p.pid) is None


def test_usage_summary():
    start = {'sim_bridge': Usage(2.0, 1, (10,)), 'recorder': Usage(1.0, 1, (11,))}
    end = {'sim_bridge': Usage(6.0, 300 * 1024, (10,)), 'recorder': Usage(2.0, 100 * 1024, (11,)),
           'arm_controller': Usage(3.0, 200 * 1024, (12,)), 'runner': Usage(1.5, 50 * 1024, (1,))}
    procs, peak = usage_summary(end, start, 8.0, in_graph=['sim_bridge', 'recorder',
                                                           'arm_controller'])
    assert procs['sim_bridge'] == {'cpu_s': 4.0, 'cpu_share': 0.5, 'cpu_total_s': 6.0,
                                   'max_rss_mb': 300.0}
    assert procs['recorder']['cpu_share'] == 0.125
    assert procs['arm_controller']['cpu_s'] == 3.0          # no start sample: since its start
    assert procs['runner']['max_rss_mb'] == 50.0
    assert peak == 600.0                                     # the runner is not in the graph
    assert usage_summary({}, None, 1.0) == ({}, None)
    assert usage_summary(end, None, 0.0)[0]['runner']['cpu_share'] is None
