"""Replay into a node as a scenario: a recorded base run's /odom and /scan played by bag_player
into platform_controller alone reproduce its /platform_controller/state at equal stamps.

The source is base_ellipse_obstacle with the obstacle placed at 1 s (removed at 3 s), so within
its 4 s the laser speed law slows the base and /scan takes part in the replay.
"""
import json

from bringup_helpers import run_scenario


def test_replay_platform_reproduces_the_recorded_state(tmp_path):
    """Source run completes; replay_platform --set source=A exits 0 with every check passing:
    every source stamp up to 3.5 s reproduced, v, ω, s and cross-track identical within the
    scenario's tolerance; the source's speed law acted (scale < 1)."""
    a, b = tmp_path / 'A', tmp_path / 'B'
    p = run_scenario(['run', 'base_ellipse_obstacle', '--duration', '4', '--set',
                      'obstacle_t_s=1.0', '--set', 'obstacle_removed_t_s=3.0', '--out', str(a),
                      '--no-progress'], timeout=300)
    ma = json.loads((a / 'metrics.json').read_text())
    assert ma['failures'] == [], p.stdout + p.stderr       # its own checks need the full run
    p = run_scenario(['run', 'replay_platform', '--set', f'source={a}', '--out', str(b),
                      '--duration', '3.5', '--no-progress'], timeout=300)
    mb = json.loads((b / 'metrics.json').read_text())
    assert p.returncode == 0 and mb['ok'], p.stdout + p.stderr
    m = mb['metrics']
    assert mb['checks']['reproduced_share']['value'] >= 0.95
    assert m['n_source'] == 351 and m['n_extra'] == 0
    assert m['source_speed_scale_min'] < 0.9
    assert m['topics_played']['/scan'] > 0 and m['topics_played']['/odom'] >= 351
    assert (b / 'plots' / 'replay_v_omega.png').is_file()
