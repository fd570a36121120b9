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
    ['base_ellipse_obstacle'],
    ['base_sine', '--set', 'amplitude_m=0.6', '--set', 'wavenumber_per_m=1.6'],
    ['base_ellipse', '--set', 'a_m=0.8', '--set', 'b_m=0.45', '--set', 'initial_x_m=0.9'],
], ids=lambda a: '_'.join(a).replace('--set_', '').replace('=', ''))
def test_base_scenario_checks_pass(tmp_path, args):
    """The scenario's checks pass (exit 0, every check ok)."""
    p, m = _run(tmp_path, args)
    assert m is not None, p.stdout + p.stderr
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)


def test_sine_block_three_variants_side_by_side(tmp_path):
    """base_sine_block --variant all: every variant's checks pass and metrics.json holds all three."""
    p, m = _run(tmp_path, ['base_sine_block', '--variant', 'all'], timeout=900)
    assert m is not None, p.stdout + p.stderr
    assert set(m['variants']) == {'non_time', 'time_based', 'pure_pursuit'}
    for v, mv in m['variants'].items():
        assert mv['ok'], (v, json.dumps(mv.get('checks'), indent=1))
    nt = m['variants']['non_time']['checks']
    tb = m['variants']['time_based']['checks']
    assert nt['s_change_while_blocked_m']['value'] < 0.001
    assert tb['post_release_demand_ratio']['value'] >= 2.0
