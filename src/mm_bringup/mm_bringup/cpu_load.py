"""A CPU hog for overload runs: N busy processes for the length of a ``with`` block.

``with cpu_load(2): ...`` keeps both cores of a 2-core machine busy (one pure-Python busy loop per
process, at normal priority, unpinned), the way another workload on a robot PC would, so that a
realtime run shows how the loop degrades (README "Real time and timing", ``make bench``,
tests/integration/test_realtime.py). The processes are this process's children, each in its own
session, ended by PID when the block exits, also on an exception.
"""
from __future__ import annotations

import contextlib
import signal
import subprocess
import sys

_BUSY = 'while True:\n    pass\n'


@contextlib.contextmanager
def cpu_load(n: int):
    """Run ``n`` busy processes while the block runs; yields their PIDs."""
    procs = [subprocess.Popen([sys.executable, '-c', _BUSY], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True) for _ in range(max(0, int(n)))]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
        for p in procs:
            p.wait(timeout=5)
