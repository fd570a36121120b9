"""scripts/arm_offline_loop.py: the arm scenario loop without ROS runs and reports sane numbers."""
import importlib.util
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load():
    spec = importlib.util.spec_from_file_location('arm_offline_loop',
                                                  ROOT / 'scripts' / 'arm_offline_loop.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_wrist_dls_runs_through_the_singularity():
    out = _load().run('arm_wrist', 'dls')
    assert out['switches'] == 0                           # dls never switches
    assert out['min_abs_gamma'][0] < 0.03                 # it does enter Omega2 (alpha_w)
    assert 0.0 < out['max_pos_err_passage_mm'] < 1.0      # sub-millimetre on this path
    assert out['final_pos_err_mm'] < 0.05
    assert math.isfinite(out['peak_nongravity_torque_passage_nm'])


def test_hybrid_switches_in_and_out_at_the_wrist():
    out = _load().run('arm_wrist', 'hybrid')
    assert out['switches'] == 2                           # m8 in and out once
    assert out['passage_window_s'][0] < out['passage_window_s'][1]


def _sweep():
    import sys
    if 'arm_variation_sweep' in sys.modules:      # one module object: its pool pickles _one
        return sys.modules['arm_variation_sweep']
    spec = importlib.util.spec_from_file_location('arm_variation_sweep',
                                                  ROOT / 'scripts' / 'arm_variation_sweep.py')
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_variation_sweep_lists_valid_variations():
    """scripts/arm_variation_sweep.py: every variation names an arm scenario and only settings
    that scenario has; the interior heights keep the path's x range and y."""
    import yaml
    mod = _sweep()
    assert len(mod.VARIATIONS) == 20
    for name, settings, duration in mod.VARIATIONS:
        assert duration is None or duration > 0
        sc = yaml.safe_load((ROOT / 'config' / 'scenarios' / f'{name}.yaml').read_text())
        assert set(settings) <= set(sc['settings']), (name, settings)
        assert mod._label(settings)
        if name == 'arm_interior' and 'start_xyz_m' in settings:
            assert settings['start_xyz_m'][:2] == sc['settings']['start_xyz_m'][:2]
            assert settings['end_xyz_m'][:2] == sc['settings']['end_xyz_m'][:2]


def _res(err, tau, completes=True):
    return {'max_pos_err_passage_mm': err, 'peak_nongravity_torque_passage_nm': tau,
            'completes': completes}


def test_family_checks():
    """Each family check fails on the case it is for, and all pass on a family where the hybrid
    completes everything, is lower where dls fails, and has the smaller worst case (while losing
    a benign variation to dls)."""
    fc = _sweep().family_checks
    good_h = [_res(1.0, 35.0), _res(2.0, 38.0)]
    good_d = [_res(0.9, 27.0), _res(300.0, 220.0, completes=False)]
    assert all(c.ok for c in fc(good_h, good_d).values())
    bad = {name for name, c in fc([_res(1.0, 35.0), _res(2.0, 38.0, completes=False)],
                                  good_d).items() if not c.ok}
    assert bad == {'hybrid_completes_every_variation'}
    bad = {name for name, c in fc(good_h, [_res(0.9, 27.0), _res(3.0, 37.0)]).items() if not c.ok}
    assert bad == {'family_has_variations_dls_does_not_complete', 'worst_peak_torque_below_dls_worst'}
    bad = {name for name, c in fc(good_h, [_res(0.9, 27.0), _res(300.0, 30.0, completes=False)]
                                  ).items() if not c.ok}
    assert bad == {'hybrid_lower_where_dls_does_not_complete', 'worst_peak_torque_below_dls_worst'}


def test_hybrid_family_checks_pass(tmp_path):
    """The family's CI subset (``--ci``: 8 of the 20 variations, the ones the graph tests do not
    run, with both where dls does not complete; dls and the hybrid, MuJoCo in the ROS-free
    loop): every family check passes, and the JSON carries both sides of every variation. The
    full family runs in ``make paper``."""
    import json
    mod = _sweep()
    out = tmp_path / 'sweep.json'
    assert mod.main(['--ci', '--jobs', '2', '--out', str(out)]) == 0
    d = json.loads(out.read_text())
    assert d['ok'] and all(c['ok'] for c in d['checks'].values())
    assert len(d['variations']) == len(mod.CI_VARIATIONS)
    assert d['checks']['family_has_variations_dls_does_not_complete']['value'] >= 1
