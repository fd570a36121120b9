"""MeasuredPeriod: t − t_prev of stamps, exact on multiples of the step, with its fallbacks."""
import math

import pytest

from mm_common.errors import InvalidParameter
from mm_common.measured_period import MeasuredPeriod


def _as_ros_stamp(ns: int) -> float:
    """sec + 1e-9 nanosec, as a node computes it from a header stamp."""
    return ns // 10**9 + 1e-9 * (ns % 10**9)


@pytest.mark.parametrize('step', [1e-3, 1e-2])
@pytest.mark.parametrize('first', [0, 10**5])
def test_lockstep_stamps_give_the_nominal_period_exactly(step, first):
    """k·step stamps, as floats and as header stamps, give exactly the nominal period (also
    10⁵ steps into a run)."""
    step_ns = round(step * 1e9)
    for stamp in (lambda k: k * step, lambda k: _as_ros_stamp(k * step_ns)):
        mp = MeasuredPeriod(step)
        assert {mp.update(stamp(k)) for k in range(first, first + 2000)} == {step}


@pytest.mark.parametrize('stamps,expected', [
    ([0.0], [1e-3]),                                 # the first stamp: nominal
    ([0.0, 0.0013], [1e-3, 0.0013]),                 # jitter inside the bounds: measured
    ([0.0, 0.0007, 0.0007], [1e-3, 0.0007, 1e-3]),   # a repeated stamp: nominal
    ([0.0, 0.002, 0.001], [1e-3, 0.002, 1e-3]),      # a backward stamp: nominal
    ([0.0, 1e-6], [1e-3, 1e-4]),                     # a burst: bounded to 0.1 x nominal
    ([0.0, 2.0], [1e-3, 1e-2]),                      # a pause: bounded to 10 x nominal
    ([0.0, math.nan, 0.001], [1e-3, 1e-3, 1e-3]),    # a non-finite stamp: nominal, not kept
])
def test_fallbacks_table(stamps, expected):
    """The first stamp, non-positive gaps and non-finite stamps give the nominal period; other
    gaps are bounded to [0.1, 10] x nominal."""
    mp = MeasuredPeriod(1e-3)
    assert [mp.update(t) for t in stamps] == expected


def test_started_and_invalid_settings():
    """started after the first finite stamp; bad nominal periods and bounds raise
    InvalidParameter."""
    mp = MeasuredPeriod(0.01)
    assert not mp.started
    mp.update(math.inf)
    assert not mp.started
    mp.update(3.0)
    assert mp.started
    for args in ((0.0,), (-1e-3,), (math.nan,), (1e-3, 0.0), (1e-3, 2.0, 3.0), (1e-3, 0.1, 0.5)):
        with pytest.raises(InvalidParameter):
            MeasuredPeriod(*args)
