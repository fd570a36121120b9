"""Replay into a node as a scenario: a recorded cart_straight run's sensor topics played by
bag_player (lockstep on cart_pusher's /ee_target) into cart_pusher alone reproduce its
/cart/estimate at equal stamps.

The source is cart_straight cut to 3 s: the cart is pushed from rest, the EKF fuses the laser
(every 50 ms), the F/T sensor and the arm's kinematics.
"""
import json

from bringup_helpers import run_scenario


def test_replay_cart_estimator_reproduces_the_recorded_estimate(tmp_path):
    """cart_straight --duration 3 completes; replay_cart_estimator --ci --set source=A (3 s)
    exits 0 with every check passing: every /cart/estimate stamp up to 3 s reproduced, pose,
    twist and pose variances within the scenario's tolerance; the laser updated the EKF in the
    source and in the replay alike, and the cart moved."""
    a, b = tmp_path / 'A', tmp_path / 'B'
    p = run_scenario(['run', 'cart_straight', '--duration', '3', '--out', str(a),
                      '--no-progress', '--no-plots'], timeout=300)
    ma = json.loads((a / 'metrics.json').read_text())
    assert ma['sim_time_s'] >= 3 - 0.02, p.stdout + p.stderr   # its checks need the full run
    p = run_scenario(['run', 'replay_cart_estimator', '--set', f'source={a}', '--out', str(b),
                      '--ci', '--no-progress'], timeout=300)
    mb = json.loads((b / 'metrics.json').read_text())
    assert p.returncode == 0 and mb['ok'], p.stdout + p.stderr
    m = mb['metrics']
    assert m['n_source'] >= 290 and m['n_matched'] == m['n_source'] and m['n_extra'] == 0
    assert m['source_scan_updates'] > 10 and m['replay_scan_updates'] == m['source_scan_updates']
    assert m['source_travel_m'] > 0.02
    assert m['topics_played']['/wrist_ft'] >= 3000 and m['topics_played']['/scan'] > 0
    assert (b / 'plots' / 'replay_cart_estimate.png').is_file()
