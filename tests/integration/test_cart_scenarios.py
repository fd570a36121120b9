"""The cart scenarios through mm-scenario (--ci: cart_straight's 6 s, lockstep, each node its own
process): their checks pass, also for a cart the scenario was not tuned on.

The untuned carts: 30, 60 and 70 kg in the simulator while cart_pusher keeps its 45 kg: the
planner and the EKF are not told (the unknown mass enters as a force-tracking and process-model
error, which the force loop, the EKF's external force and its noise must absorb); twice the
modelled rolling and static friction (the breakaway ramp, the resistance feed-forward) and a
0.8 m handle (the deck's rear face is an EKF state): docs/mm_cart_pushing.md, Results. The longer
scenarios (cart_straight_blocked, cart_corner, cart_sine; 19-26 s of simulation) are run full length by ``mm-scenario run`` and
``make paper``; their measured checks are in docs/mm_cart_pushing.md. The untuned carts are marked
``slow``: ``make test`` (the CI suite) skips them for time, ``make paper`` and ``make test-slow``
run them. So is the plain cart_straight ``--ci`` run: the CI suite's fault_cart_malformed
(tests/integration/test_fault_scenarios.py) is that run with malformed inputs added, and it
requires every cart_straight check to pass.
"""
import json

import pytest

from bringup_helpers import run_scenario_metrics


@pytest.mark.parametrize('args', [
    pytest.param(['cart_straight'], marks=pytest.mark.slow),
    pytest.param(['cart_straight', '--set', 'sim_bridge.cart_mass_kg=60.0'],
                 marks=pytest.mark.slow),
    pytest.param(['cart_straight', '--set', 'sim_bridge.cart_mass_kg=30.0'],
                 marks=pytest.mark.slow),
    pytest.param(['cart_straight', '--set', 'sim_bridge.cart_mass_kg=70.0'],
                 marks=pytest.mark.slow),
    # twice the modelled rolling and static friction: the breakaway ramp (docs/mm_cart_pushing.md)
    pytest.param(['cart_straight', '--set', 'sim_bridge.cart_rolling_coeff=0.04', '--set',
                  'sim_bridge.cart_static_coeff=0.12'], marks=pytest.mark.slow),
    # a 0.8 m handle: the deck's rear face behind the grasp is an EKF state
    pytest.param(['cart_straight', '--set', 'sim_bridge.cart_handle_length_m=0.8'],
                 marks=pytest.mark.slow),
], ids=['cart_straight', 'cart_straight_mass60_untold', 'cart_straight_mass30_untold',
        'cart_straight_mass70_untold', 'cart_straight_friction_doubled_untold',
        'cart_straight_handle_0.8_untold'])
def test_cart_scenario_checks_pass(tmp_path, args):
    """Exit 0 and every check ok: lateral error, breakaway, force RMS, EKF RMS and pose NEES,
    the laser dropout (no scan update, estimates keep coming, position error bounded)."""
    p, m = run_scenario_metrics(tmp_path, args, 400)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)
