"""Recorded-joystick replay as a scenario: the teleop graph and the bridge driven by an mm_teleop
run's recorded /joy (bag_player following the bridge's /clock) reproduce its EE path at equal
stamps.

The source is mm_teleop cut to 4 s: the dead-man pressed at 1 s with axis 1 (world x) full, so
the EE travels about 0.7 m under the joystick before the replay's end.
"""
import json

from bringup_helpers import run_scenario


def test_replay_teleop_reproduces_the_recorded_ee_path(tmp_path):
    """mm_teleop --duration 4 completes; replay_teleop --ci --set source=A (4 s) exits 0 with
    every check passing: every EE stamp up to 4 s reproduced, x, y, z within the scenario's
    1 mm (0 when both runs of the graph are bit-identical), every recorded /joy played; the EE
    moved 0.7 m under the joystick (so /joy drove the replay)."""
    a, b = tmp_path / 'A', tmp_path / 'B'
    p = run_scenario(['run', 'mm_teleop', '--duration', '4', '--out', str(a), '--no-progress',
                      '--no-plots'], timeout=300)
    ma = json.loads((a / 'metrics.json').read_text())
    assert ma['sim_time_s'] >= 4 - 0.02, p.stdout + p.stderr   # its checks need the full run
    p = run_scenario(['run', 'replay_teleop', '--set', f'source={a}', '--out', str(b), '--ci',
                      '--no-progress'], timeout=300)
    mb = json.loads((b / 'metrics.json').read_text())
    assert p.returncode == 0 and mb['ok'], p.stdout + p.stderr
    m = mb['metrics']
    assert m['n_source'] == 401 and m['n_matched'] == 401 and m['n_extra'] == 0
    # every /joy after the player's first 0.2 s lead was played and recorded (joy_share 1.0);
    # the lead's 11 go out at once before the first step and a recorder matching the player
    # later may miss them (joy_burst_recorded)
    assert m['n_joy']['source'] == 201 and m['joy_burst_recorded']['source'] == 11
    assert m['n_joy']['replay'] == 190 + m['joy_burst_recorded']['replay']
    assert m['source_ee_path_m'] > 0.5
    assert abs(m['replay_ee_path_m'] - m['source_ee_path_m']) < 1e-3
    assert (b / 'plots' / 'replay_ee_path.png').is_file()
