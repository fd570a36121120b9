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


def test_variation_sweep_lists_valid_variations():
    """scripts/arm_variation_sweep.py: every variation names an arm scenario and only settings
    that scenario has; the interior heights keep the path's x range and y."""
    import yaml
    spec = importlib.util.spec_from_file_location('arm_variation_sweep',
                                                  ROOT / 'scripts' / 'arm_variation_sweep.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert len(mod.VARIATIONS) == 20
    for name, settings, duration in mod.VARIATIONS:
        assert duration is None or duration > 0
        sc = yaml.safe_load((ROOT / 'config' / 'scenarios' / f'{name}.yaml').read_text())
        assert set(settings) <= set(sc['settings']), (name, settings)
        assert mod._label(settings)
        if name == 'arm_interior' and 'start_xyz_m' in settings:
            assert settings['start_xyz_m'][:2] == sc['settings']['start_xyz_m'][:2]
            assert settings['end_xyz_m'][:2] == sc['settings']['end_xyz_m'][:2]
