"""The README stays true: its parameter tables match the nodes' parameter dataclasses, and
every scenario and node executable is named in it."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_parameter_tables_are_current():
    """scripts/gen_readme_params.py --check finds nothing to change."""
    p = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'gen_readme_params.py'), '--check'],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_every_scenario_and_executable_is_documented():
    """Each config/scenarios/*.yaml and each console script appears in the README."""
    readme = (ROOT / 'README.md').read_text()
    for f in sorted((ROOT / 'config' / 'scenarios').glob('*.yaml')):
        assert f'`{f.stem}`' in readme, f.stem
    for setup in sorted((ROOT / 'src').glob('*/setup.py')):
        for line in setup.read_text().splitlines():
            if ' = ' in line and ':main' in line:
                exe = line.strip().strip("',").split(' = ')[0]
                assert exe in readme, exe
