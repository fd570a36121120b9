"""The arm scenarios through mm-scenario against the MuJoCo bridge in lockstep: the hybrid's own
checks pass (region entered from /joint_states, switching with the dwell band, path completed,
torques finite and within limits), also for untuned variations (another speed, another place);
and --variant all puts the side-by-side numbers against dls into metrics.json, with the
comparisons as checks where dls does not complete the path (docs/mm_arm_ctrl.md, "The comparison
with dls"; the family checks are in tests/test_arm_offline_loop.py)."""
import json
import math

import pytest

from bringup_helpers import run_scenario_metrics

pytestmark = pytest.mark.integration


def _run(tmp_path, args, timeout=500):
    return run_scenario_metrics(tmp_path, args, timeout)


@pytest.mark.parametrize('args', [
    ['arm_boundary'],
    ['arm_interior'],
    # arm_interior_wrist's hybrid run is the one of test_interior_wrist_side_by_side_with_dls,
    # which requires every hybrid check too
    ['arm_wrist'],
    ['arm_boundary', '--set', 'speed_mps=0.1'],
    ['arm_wrist', '--set', 'start_xyz_m=[0.58,-0.15005,-0.3]', '--set',
     'end_xyz_m=[0.58,-0.15005,0.3]'],
], ids=lambda a: '_'.join(a).replace('--set_', '').replace('=', '').replace(',', '_'))
def test_hybrid_arm_scenario_checks_pass(tmp_path, args):
    """Every check of the hybrid run passes (a single-variant run has no dls comparison), with at
    least one switch into joint level."""
    p, m = _run(tmp_path, args)
    assert m is not None, p.stdout + p.stderr
    assert m['variant'] == 'hybrid'
    assert p.returncode == 0 and m['ok'], json.dumps(m.get('checks'), indent=1)
    assert m['checks']['switches_to_joint_level']['value'] >= 1


def test_interior_wrist_side_by_side_with_dls(tmp_path):
    """--variant all on the double singularity: both variants enter both regions, the hybrid's own
    checks pass, and metrics.json carries both sides. dls completes this path, so the two
    comparisons are under 'reported' and are not checks."""
    p, m = _run(tmp_path, ['arm_interior_wrist', '--variant', 'all'], timeout=900)
    assert m is not None, p.stdout + p.stderr
    assert set(m['variants']) == {'dls', 'hybrid'}
    h = m['variants']['hybrid']
    assert h['ok'], json.dumps(h['checks'], indent=1)
    side = h['metrics']['comparison_with_dls']
    assert side['dls_completes_path'] is True
    names = {'lower_passage_error_than_dls', 'lower_peak_torque_than_dls'}
    assert set(h['reported']) == names and not names & set(h['checks'])
    for k in ('max_pos_err_passage_m', 'peak_nongravity_torque_passage_nm'):
        assert all(math.isfinite(side[k][v]) and side[k][v] > 0 for v in ('hybrid', 'dls'))
    d = m['variants']['dls']['checks']
    assert d['enters_region_gamma_i']['ok'] and d['enters_region_gamma_w']['ok']


def test_interior_crossing_lower_down_dls_turns_back(tmp_path):
    """arm_interior 5 cm lower (z = 0.40 m, same orientation: γ_i still crosses zero exactly):
    dls does not pass through the singular point (the seed's Fig. 4.8: γ_i turns back before
    zero, q1 swings round and the end of the path is missed by more than 0.1 m at the torque
    limits), while the hybrid passes it with every check. dls does not complete, so the two
    comparisons with dls are checks here, and they pass."""
    p, m = _run(tmp_path, ['arm_interior', '--variant', 'all', '--set', 'start_xyz_m=[-0.3,0,0.40]',
                           '--set', 'end_xyz_m=[0.25,0,0.40]'], timeout=900)
    assert m is not None, p.stdout + p.stderr
    h, d = m['variants']['hybrid'], m['variants']['dls']
    assert h['ok'], json.dumps(h['checks'], indent=1)
    assert h['metrics']['comparison_with_dls']['dls_completes_path'] is False
    assert h['checks']['lower_passage_error_than_dls']['ok']
    assert h['checks']['lower_peak_torque_than_dls']['ok']
    assert h['metrics']['final_pos_err_m'] < 0.005
    assert d['metrics']['final_pos_err_m'] > 0.1
    assert d['metrics']['max_pos_err_passage_m'] > 100 * h['metrics']['max_pos_err_passage_m']
