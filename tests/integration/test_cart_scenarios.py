"""The cart scenarios through mm-scenario (shortened ci_duration_s, lockstep, each node its own
process): their checks pass, also for a cart the scenario was not tuned on."""
import json

import pytest

from bringup_helpers import run_scenario_metrics


@pytest.mark.parametrize('args', [
    ['cart_straight'],
    ['cart_straight', '--set', 'sim_bridge.cart_mass_kg=60.0'],
], ids=['cart_straight', 'cart_straight_mass60'])
def test_cart_scenario_checks_pass(tmp_path, args):
    """Exit 0 and every check ok: lateral error, breakaway, force RMS, EKF RMS and pose NEES."""
    p, m = run_scenario_metrics(tmp_path, args, 300)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)
