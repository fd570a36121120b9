"""``python -m mm_bringup.bench``: runs the repository's ``bench/run.py`` (``make bench``)."""
import runpy
import sys
from pathlib import Path


def _bench_runner() -> Path:
    for parent in Path(__file__).resolve().parents:
        if (parent / 'bench' / 'run.py').is_file():
            return parent / 'bench' / 'run.py'
    raise SystemExit('bench/run.py not found above ' + str(Path(__file__).resolve()))


if __name__ == '__main__':
    path = _bench_runner()
    sys.argv = [str(path)] + sys.argv[1:]
    runpy.run_path(str(path), run_name='__main__')
