"""Spinning an executor in the in-process node tests until something holds."""
import time


def spin_until(ex, cond, timeout=10.0):
    """Spin ``ex`` (10 ms at a time) until ``cond()`` is true or ``timeout`` [s, wall] passed;
    returns ``cond()``."""
    t0 = time.monotonic()
    while not cond() and time.monotonic() - t0 < timeout:
        ex.spin_once(timeout_sec=0.01)
    return cond()
