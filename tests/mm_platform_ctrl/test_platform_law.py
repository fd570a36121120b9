"""The base laws' interface: the registry of variants and the virtual steering of (3.1)."""
import math
from types import SimpleNamespace

import pytest

from mm_platform_ctrl.errors import InvalidLawSetting
from mm_platform_ctrl.laws import (PLATFORM_LAWS, PlatformLaw, VirtualSteering, make_platform_law,
                                   projection_virtual_time)
from mm_platform_ctrl.params import VARIANTS, PlatformControllerParams
from mm_platform_ctrl.platform_controller import make_path_tracker

L = 0.3053


class _Tracker:
    """A path tracker stand-in: a fixed steering demand; records the states it is asked at."""

    path = None

    def __init__(self, demand):
        self.demand, self.states = demand, []

    def steering_demand(self, pose, s, ds):
        return self.demand

    def command(self, state, s, ds):
        self.states.append(state)
        return 0.2, 0.5, {}


def test_one_law_per_variant():
    """Every variant parameter value has exactly one law class, on both path families."""
    assert set(PLATFORM_LAWS) == set(VARIANTS)
    for path_type in ('sine', 'circle'):
        for v in VARIANTS:
            p = PlatformControllerParams(variant=v, path_type=path_type)
            law = make_platform_law(p, make_path_tracker(p))
            assert isinstance(law, PlatformLaw) and type(law) is PLATFORM_LAWS[v]


def test_unknown_variant_is_a_typed_error():
    """A variant no law implements raises InvalidLawSetting naming the known ones."""
    with pytest.raises(InvalidLawSetting, match='non_time'):
        make_platform_law(SimpleNamespace(variant='force'), None)


def test_virtual_steering_starts_at_the_demand_and_integrates_u2():
    """phi starts at the tracker's demand clipped to the limit; phi' = u2 over dt, clipped;
    the yaw rate is v_turn tan(phi) / l."""
    tr = _Tracker(demand=2.0)
    vs = VirtualSteering(tr, L, 1.2, initialise=True)
    vs.command((0.0, 0.0, 0.0), 0.0, 0.2)
    assert vs.phi == 1.2 and tr.states[0] == (0.0, 0.0, 0.0, 1.2)
    vs.phi = 0.1
    om = vs.turn_rate(0.5, 0.2, 0.02)
    assert vs.phi == pytest.approx(0.11) and om == pytest.approx(0.2 * math.tan(0.11) / L)
    vs.turn_rate(100.0, 0.2, 1.0)
    assert vs.phi == 1.2


@pytest.mark.parametrize('initialise,ds,expected', [(False, 0.2, 0.0), (True, 0.0, 0.0),
                                                    (True, 0.2, 0.3)])
def test_initial_steering_only_when_asked_and_moving(initialise, ds, expected):
    """No initial demand when switched off or while s is frozen (ds = 0); only the first call."""
    tr = _Tracker(demand=0.3)
    vs = VirtualSteering(tr, L, 1.2, initialise)
    vs.command((0.0, 0.0, 0.0), 0.0, ds)
    assert vs.phi == expected
    tr.demand = 0.9
    vs.command((0.0, 0.0, 0.0), 0.0, ds)
    assert vs.phi == expected


def test_projection_virtual_time():
    """T(x) = (gamma - s_0) / v0 for v(t) = s_0 + v0 t (2.4)."""
    assert projection_virtual_time(1.4, 0.2, 0.4) == pytest.approx(3.0)
