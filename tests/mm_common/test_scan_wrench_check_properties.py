"""Properties (hypothesis) of the laser-scan and wrench input checks (mm_common.ros.validation):
any field values give None or one of the documented reasons and never raise; a scan whose
ranges match its angles, finite or +-inf, in its frame, passes; one NaN range, a beam count
more than one off, or another frame is rejected with its reason; a wrench passes exactly when
it is finite and within the bounds, in its frame."""
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from mm_common.ros import validation as V

FAST = settings(max_examples=60, deadline=None)
REASONS = {None, 'non_finite', 'wrong_size', 'out_of_range', 'wrong_frame'}
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
RANGE = st.one_of(st.floats(0.0, 100.0), st.sampled_from([math.inf, -math.inf]))


@st.composite
def valid_scans(draw):
    n = draw(st.integers(2, 400))
    half = draw(st.floats(0.1, math.pi))
    inc = 2.0 * half / (n - 1)
    ranges = draw(st.lists(RANGE, min_size=n, max_size=n))
    return dict(angle_min=-half, angle_max=half, angle_increment=inc, range_min=0.0,
                range_max=100.0, ranges=ranges, intensities=[], frame_id='laser',
                expected_frame='laser')


@FAST
@given(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT, ANY_FLOAT, ANY_FLOAT,
       st.lists(ANY_FLOAT, max_size=20), st.lists(ANY_FLOAT, max_size=20),
       st.sampled_from(['laser', '', 'map']))
def test_scan_check_never_raises(a0, a1, inc, r0, r1, ranges, intensities, frame):
    assert V.scan_problem(a0, a1, inc, r0, r1, ranges, intensities, frame, 'laser') in REASONS


@FAST
@given(valid_scans(), st.data())
def test_a_consistent_scan_passes_and_each_defect_is_named(scan, data):
    assert V.scan_problem(**scan) is None
    n = len(scan['ranges'])
    k = data.draw(st.integers(0, n - 1))
    nan = dict(scan, ranges=scan['ranges'][:k] + [math.nan] + scan['ranges'][k + 1:])
    assert V.scan_problem(**nan) == 'non_finite'
    cut = data.draw(st.integers(2, n + 5).filter(lambda m: abs(m - n) > 1))
    short = dict(scan, ranges=([1.0] * cut))
    assert V.scan_problem(**short) == 'wrong_size'
    assert V.scan_problem(**dict(scan, frame_id='map')) == 'wrong_frame'
    assert V.scan_problem(**dict(scan, ranges=[1e9] * n)) == 'out_of_range'
    assert V.scan_problem(**dict(scan, angle_increment=math.inf)) == 'non_finite'


@FAST
@given(st.lists(ANY_FLOAT, min_size=3, max_size=3), st.lists(ANY_FLOAT, min_size=3, max_size=3),
       st.sampled_from(['ft_sensor', '', 'map']))
def test_wrench_check_passes_exactly_finite_bounded_wrenches(force, torque, frame):
    why = V.wrench_problem(force, torque, frame, 'ft_sensor')
    ok = (frame != 'map' and all(math.isfinite(v) for v in force + torque)
          and all(abs(v) <= V.MAX_WRENCH_FORCE_N for v in force)
          and all(abs(v) <= V.MAX_WRENCH_TORQUE_NM for v in torque))
    assert (why is None) == ok and why in REASONS
