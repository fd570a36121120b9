"""MM_THREAD_PRIORITY (mm_common.thread_priority): parsing, the refusal when SCHED_FIFO is not
permitted (what to change is in the message), every thread of a process raised."""
import os

import pytest

from child_process import run_python

from mm_common import thread_priority as tp
from mm_common.errors import InvalidParameter
from mm_common.thread_priority import (ENV_VAR, apply_thread_priority, check_permitted,
                                       parse_priority, refusal)


@pytest.mark.parametrize('value, prio', [(1, 1), ('20', 20), (' 99 ', 99), (0, 0), ('0', 0)])
def test_parse_priority(value, prio):
    assert parse_priority(value) == prio


@pytest.mark.parametrize('value, says', [
    ('x', "'x' is not a priority"), ('-3', "'-3' is not a priority"), (2.5, 'is not a priority'),
    (True, 'is not a priority'), (100, 'out of range: SCHED_FIFO takes 1-99'),
    ('', "'' is not a priority"),
])
def test_parse_priority_errors(value, says):
    with pytest.raises(InvalidParameter) as e:
        parse_priority(value, 'here')
    assert str(e.value).startswith('here: ') and says in str(e.value)


def test_unset_empty_or_zero_changes_nothing():
    before = os.sched_getscheduler(0)
    assert apply_thread_priority({}) is None
    assert apply_thread_priority({ENV_VAR: ' '}) is None
    assert apply_thread_priority({ENV_VAR: '0'}) is None
    assert os.sched_getscheduler(0) == before


def _deny(*_a, **_k):
    raise PermissionError(1, 'Operation not permitted')


def test_not_permitted_is_refused_with_what_to_change(monkeypatch):
    monkeypatch.setattr(tp.os, 'sched_setscheduler', _deny)
    with pytest.raises(InvalidParameter) as e:
        apply_thread_priority({ENV_VAR: '20'})
    msg = str(e.value)
    assert msg.startswith('MM_THREAD_PRIORITY=20: SCHED_FIFO priority 20 is not permitted here')
    assert 'CAP_SYS_NICE' in msg and 'RLIMIT_RTPRIO of at least 20' in msg and 'ulimit -r' in msg
    with pytest.raises(InvalidParameter) as e:
        check_permitted(20, 'thread priority of sim_bridge')
    assert str(e.value).startswith('thread priority of sim_bridge: SCHED_FIFO priority 20')


def test_check_permitted_leaves_the_caller_alone():
    before = os.sched_getscheduler(0)
    refusal(5)                     # permitted or not (the message is tested above), no change
    check_permitted(0)
    assert refusal(0) is None
    assert os.sched_getscheduler(0) == before


# The listing skips a thread that ended between listdir and the query (t2's OS thread can
# outlive its join() by a moment: ProcessLookupError), and the waiting thread is released
# whatever happens, so the child always exits instead of hanging on it.
_CHILD = r'''
import os, threading
stop = threading.Event()
t = threading.Thread(target=stop.wait, daemon=True)
t.start()                                   # a thread that exists before the call
try:
    from mm_common.thread_priority import apply_thread_priority
    print('applied', apply_thread_priority())
    later = []
    t2 = threading.Thread(target=lambda: later.append((os.sched_getscheduler(0),
                                                       os.sched_getparam(0).sched_priority)))
    t2.start(); t2.join()
    for tid in sorted(os.listdir('/proc/self/task')):
        tid = int(tid)
        try:
            line = ('thread', tid, os.sched_getscheduler(tid) == os.SCHED_FIFO,
                    os.sched_getparam(tid).sched_priority)
        except ProcessLookupError:
            continue
        print(*line)
    print('later', later[0][0] == os.SCHED_FIFO, later[0][1])
finally:
    stop.set(); t.join()
'''


@pytest.mark.skipif(refusal(5) is not None, reason=f'SCHED_FIFO not permitted: {refusal(5)}')
def test_every_thread_is_raised_in_a_subprocess():
    lines = run_python(_CHILD, **{ENV_VAR: '5'})
    assert lines[0] == 'applied 5'
    threads = [ln for ln in lines if ln.startswith('thread ')]
    assert len(threads) >= 2
    assert all(ln.endswith(' True 5') for ln in threads), lines
    assert lines[-1] == 'later True 5'
