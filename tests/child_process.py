"""Run a snippet of Python in a child interpreter with this test's import path."""
import os
import subprocess
import sys


def run_python(code: str, **env) -> list[str]:
    """Run ``code`` with ``env`` added to the environment; assert exit 0; return its stdout
    lines."""
    full = dict(os.environ, **env)
    full['PYTHONPATH'] = os.pathsep.join(p for p in sys.path if p)
    r = subprocess.run([sys.executable, '-c', code], env=full, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()
