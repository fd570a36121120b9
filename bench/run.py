#!/usr/bin/env python3
"""Run every ``bench/bench_*.py`` in turn and print its output under a header (``make bench``).

Usage: ``python bench/run.py [-k SUBSTRING] [--timeout S]``. Each benchmark runs as its own
process (so one crash or hang does not stop the others) with the project's environment; the
exit status is the number of benchmarks that failed. Benchmarks print their own numbers and
ratios; nothing here judges timing.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('-k', default='', help='run only benchmarks whose file name contains this')
    ap.add_argument('--timeout', type=float, default=600.0, help='per benchmark [s]')
    a = ap.parse_args(argv)
    benches = sorted(p for p in HERE.glob('bench_*.py') if a.k in p.name)
    if not benches:
        print(f'no benchmarks matching {a.k!r} in {HERE}')
        return 0
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    failed = []
    for p in benches:
        print(f'\n===== {p.name} ' + '=' * max(0, 60 - len(p.name)), flush=True)
        t0 = time.monotonic()
        try:
            r = subprocess.run([sys.executable, str(p)], env=env, timeout=a.timeout,
                               cwd=HERE.parent)
            code = r.returncode
        except subprocess.TimeoutExpired:
            code = 'timeout'
        dt = time.monotonic() - t0
        print(f'----- {p.name}: {"ok" if code == 0 else f"FAILED ({code})"} in {dt:.1f} s',
              flush=True)
        if code != 0:
            failed.append(p.name)
    print(f'\n{len(benches) - len(failed)}/{len(benches)} benchmarks ran'
          + (f'; failed: {", ".join(failed)}' if failed else ''))
    return len(failed)


if __name__ == '__main__':
    sys.exit(main())
