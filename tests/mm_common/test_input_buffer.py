"""mm_common.input_buffer: the realtime newest-sample buffer and the lockstep by-stamp inputs."""
import pytest

from mm_common.errors import InvalidParameter
from mm_common.input_buffer import LatestInput, StampedInputs


def test_latest_input_keeps_the_newest_and_its_age():
    """The newest sample wins; age and staleness are measured from its stamp."""
    b = LatestInput()
    assert b.get() is None and b.age_s(5) == float('inf') and b.is_stale(0, 1.0)
    b.set(1_000_000, 'a', wall_s=10.0)
    b.set(2_000_000, 'b', wall_s=10.5)
    assert b.get().value == 'b' and b.count == 2
    assert b.age_s(5_000_000) == pytest.approx(0.003)
    assert not b.is_stale(5_000_000, 0.003) and b.is_stale(5_000_001, 0.003)
    assert b.wall_age_s(11.0) == pytest.approx(0.5)


def test_newest_complete_before_ignores_arrival_order_and_incomplete_stamps():
    """The newest stamp < t that every input has, within [not_before, t)."""
    s = StampedInputs(('pose', 'twist'))
    s.add('twist', 10, 'tw10')
    s.add('pose', 20, 'p20')            # twist of 20 missing: incomplete
    s.add('pose', 10, 'p10')            # arrives after a newer one
    assert s.newest_complete_before(30) == 10
    s.add('twist', 20, 'tw20')
    assert s.newest_complete_before(30) == 20
    assert s.newest_complete_before(20) == 10          # strictly before
    assert s.newest_complete_before(20, not_before_ns=15) is None
    assert s.newest_before('pose', 15) == 10 and s.newest_before('pose', 5) is None
    assert s.get('pose', 20) == 'p20' and s.get('twist', 99, 'none') == 'none'


def test_stamped_inputs_keep_only_the_last_stamps():
    """Beyond ``keep`` stamps per input the oldest inserted are dropped."""
    s = StampedInputs(('pose',), keep=3)
    for k in range(5):
        s.add('pose', k, k)
    assert s.newest_before('pose', 100) == 4 and s.get('pose', 1) is None and s.get('pose', 2) == 2


def test_stamped_inputs_refuse_an_empty_configuration():
    """No inputs or keep < 1 is a typed error."""
    with pytest.raises(InvalidParameter):
        StampedInputs(())
    with pytest.raises(InvalidParameter):
        StampedInputs(('a',), keep=0)


def test_newest_complete_is_tracked_as_samples_arrive():
    """newest_complete: the newest stamp that has every input, updated by add()."""
    s = StampedInputs(('pose', 'twist'))
    s.add('pose', 20, 1)
    assert s.newest_complete is None
    s.add('twist', 20, 1)
    s.add('pose', 30, 1)
    s.add('twist', 10, 1)
    s.add('pose', 10, 1)                 # an older stamp completing late does not move it back
    assert s.newest_complete == 20
