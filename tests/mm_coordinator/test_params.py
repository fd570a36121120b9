"""CoordinatorParams takes the r rule's, the joystick mapping's and the teleop speed law's fields
from their core classes (one definition each) and hands them back unchanged."""
import dataclasses

import pytest

from mm_common.errors import InvalidParameter
from mm_coordinator.coordination import CoordinationParams
from mm_coordinator.params import CoordinatorParams
from mm_coordinator.teleop import TeleopParams
from mm_coordinator.world_tasks import TeleopSpeedLaw

RENAME = {'frame': 'teleop_frame'}


@pytest.mark.parametrize('core', [CoordinationParams, TeleopParams, TeleopSpeedLaw])
def test_shared_fields_have_the_core_default_range_and_description(core):
    """Each core field appears once in CoordinatorParams with the core's default, range and
    read_only, and its description (after the prefix)."""
    mine = {f.name: f for f in dataclasses.fields(CoordinatorParams)}
    for f in dataclasses.fields(core):
        g = mine[RENAME.get(f.name, f.name)]
        assert g.default == f.default
        assert g.metadata.get('range') == f.metadata.get('range')
        assert g.metadata.get('read_only') == f.metadata.get('read_only')
        assert g.metadata['description'].endswith(f.metadata['description'])
    names = [f.name for f in dataclasses.fields(CoordinatorParams)]
    assert len(names) == len(set(names))


def test_core_objects_carry_the_values():
    """coordination(), teleop() and teleop_speed_law() return the values set on the node's
    parameters (teleop_frame as frame)."""
    p = CoordinatorParams(task='teleop', alpha1=0.3, alpha2=0.7, band_w=0.08, teleop_frame='base',
                          scale_linear=(0.2, 0.1, 0.05), ratio_stop=0.2, ratio_slow=0.3,
                          max_lead_m=0.02)
    c = p.coordination()
    assert (c.alpha1, c.alpha2, c.band_w) == (0.3, 0.7, 0.08)
    t = p.teleop()
    assert t.frame == 'base' and t.scale_linear == (0.2, 0.1, 0.05)
    assert p.teleop_speed_law() == TeleopSpeedLaw(0.2, 0.3, 0.02)


@pytest.mark.parametrize('kw, match', [
    ({'alpha1': 0.8, 'alpha2': 0.6}, 'alpha1 < alpha2'),
    ({'gamma_min_b': 0.6}, 'gamma_min_b'),
    ({'teleop_frame': 'map'}, 'frame'),
    ({'ratio_stop': 0.5, 'ratio_slow': 0.4}, 'ratio_stop'),
])
def test_invalid_shared_values_are_refused_with_the_core_reason(kw, match):
    """A world task checks the shared fields with the core classes' own rules."""
    with pytest.raises(InvalidParameter, match=match):
        CoordinatorParams(task='teleop', **kw)
