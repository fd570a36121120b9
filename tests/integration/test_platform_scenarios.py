"""The base scenarios through mm-scenario (shortened ci_duration_s): their checks pass.

base_sine_block runs its three variants (the side-by-side of Fig. 3.3); the others the default
(non_time) variant. One untuned variation per family checks generalisation.
"""
import json

import pytest

from bringup_helpers import run_scenario_metrics


def _run(tmp_path, args, timeout=400):
    return run_scenario_metrics(tmp_path, args, timeout)


@pytest.mark.parametrize('args', [
    ['base_sine'],
    ['base_circle'],
    ['base_ellipse'],
    # one turn with the obstacle from 6 s to 12 s (two turns, 16-26 s in the scenario): 26 of
    # its 45 CI sim seconds, the same checks
    ['base_ellipse_obstacle', '--set', 'turns=1', '--set', 'obstacle_t_s=6', '--set',
     'obstacle_removed_t_s=12', '--duration', '26'],
    ['base_sine', '--set', 'amplitude_m=0.6', '--set', 'wavenumber_per_m=1.6'],
    ['base_ellipse', '--set', 'a_m=0.8', '--set', 'b_m=0.45', '--set', 'initial_x_m=0.9'],
], ids=lambda a: '_'.join(a).replace('--set_', '').replace('=', ''))
def test_base_scenario_checks_pass(tmp_path, args):
    """The scenario's checks pass (exit 0, every check ok)."""
    p, m = _run(tmp_path, args)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)


#: base_sine_block in CI: the block from 4 s to 10 s (10 s to 20 s in the scenario) and 18 s of
#: sim time instead of 32: the same events, the same checks, 54 of 96 sim seconds for the three
#: variants; the scenario's own timing runs in make paper.
SINE_BLOCK_CI = ['--set', 'block_start_s=4', '--set', 'block_end_s=10', '--duration', '18']


def test_sine_block_three_variants_side_by_side(tmp_path):
    """base_sine_block --variant all: every variant's checks pass and metrics.json holds all three."""
    p, m = _run(tmp_path, ['base_sine_block', '--variant', 'all', *SINE_BLOCK_CI], timeout=900)
    assert m is not None, p.stdout + p.stderr
    assert set(m['variants']) == {'non_time', 'time_based', 'pure_pursuit'}
    for v, mv in m['variants'].items():
        assert mv['ok'], (v, json.dumps(mv.get('checks'), indent=1))
    nt = m['variants']['non_time']['checks']
    tb = m['variants']['time_based']['checks']
    assert nt['s_change_while_blocked_m']['value'] < 0.001
    assert tb['post_release_demand_ratio']['value'] >= 2.0
