"""mm_common.cpu_affinity: CPU list parsing and pinning every thread of a process."""
import os

import pytest

from child_process import run_python

from mm_common.cpu_affinity import (ENV_VAR, apply_cpu_affinity, cpu_set, format_cpu_list,
                                    parse_cpu_list)
from mm_common.errors import InvalidParameter


@pytest.mark.parametrize('text, cpus', [
    ('0', {0}), ('0,1', {0, 1}), ('0-3,6', {0, 1, 2, 3, 6}), (' 1 , 3 - 4 ', {1, 3, 4}),
    ('2-2', {2}), ('1,1', {1}), ('10', {10}),
])
def test_parse_cpu_list(text, cpus):
    assert parse_cpu_list(text) == frozenset(cpus)


@pytest.mark.parametrize('text', ['', '  ', '-1', '3-1', 'a', '0,', ',0', '0-', '1.5', '0;1',
                                  '0--2'])
def test_parse_cpu_list_errors_quote_the_text(text):
    with pytest.raises(InvalidParameter) as e:
        parse_cpu_list(text)
    assert repr(text) in str(e.value)


def test_cpu_set_and_format():
    assert cpu_set(2) == {2} and cpu_set([1, 0]) == {0, 1} and cpu_set('0-1') == {0, 1}
    for bad in (True, -1, [], [0, -1], ['0'], 1.0, None):
        with pytest.raises(InvalidParameter):
            cpu_set(bad, 'x')
    assert format_cpu_list({3, 0, 1}) == '0,1,3'


def test_unset_or_empty_changes_nothing():
    before = os.sched_getaffinity(0)
    assert apply_cpu_affinity({}) is None
    assert apply_cpu_affinity({ENV_VAR: '  '}) is None
    assert os.sched_getaffinity(0) == before


def test_cpu_not_allowed_is_refused():
    allowed = os.sched_getaffinity(0)
    bad = max(allowed) + 1
    with pytest.raises(InvalidParameter) as e:
        apply_cpu_affinity({ENV_VAR: f'0,{bad}'})
    assert f'CPU {bad} not available' in str(e.value)
    assert format_cpu_list(allowed) in str(e.value)
    assert os.sched_getaffinity(0) == allowed


_CHILD = r'''
import os, threading
stop = threading.Event()
t = threading.Thread(target=stop.wait)
t.start()                                   # a thread that exists before the call
from mm_common.cpu_affinity import apply_cpu_affinity
print('applied', sorted(apply_cpu_affinity()))
later = []
t2 = threading.Thread(target=lambda: later.append(sorted(os.sched_getaffinity(0))))
t2.start(); t2.join()
for tid in sorted(os.listdir('/proc/self/task')):
    try:                                    # t2 may still be listed for a moment after join()
        print('thread', tid, sorted(os.sched_getaffinity(int(tid))))
    except ProcessLookupError:
        pass
print('later', later[0])
stop.set(); t.join()
'''


def test_every_thread_is_pinned_in_a_subprocess():
    lines = run_python(_CHILD, **{ENV_VAR: '0'})
    assert lines[0] == 'applied [0]'
    threads = [ln for ln in lines if ln.startswith('thread ')]
    assert len(threads) >= 2
    assert all(ln.endswith(' [0]') for ln in threads), lines
    assert lines[-1] == 'later [0]'
