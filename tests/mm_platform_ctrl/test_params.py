import pytest

from mm_common.errors import InvalidParameter
from mm_platform_ctrl.params import PlatformControllerParams


def test_defaults_valid():
    """The defaults load and give the text's gains."""
    p = PlatformControllerParams()
    assert p.curve_gains().a == pytest.approx((-78.0, -56.0, -13.0))
    assert p.nominal_rate() == pytest.approx(0.2)
    assert PlatformControllerParams(path_type='ellipse').nominal_rate() == pytest.approx(0.2 / 0.55)


@pytest.mark.parametrize('kw, match', [
    ({'variant': 'fast'}, 'variant'), ({'path_type': 'spiral'}, 'path_type'),
    ({'curve_poles_real': (-3.0, 1.0, 1.0)}, 'negative real part'),
    ({'curve_poles_imag': (0.0, 1.0, -2.0)}, 'conjugation'),
    ({'curve_x_gain': 1.0}, '2.38'), ({'polar_k3_per_s': 0.0}, 'k3'),
    ({'speed_law_slow_distance_m': 0.1}, 'slow_distance'),
    ({'path_x_end_m': -1.0}, 'x_end_m'), ({'curve_poles_real': (-3.0, -5.0)}, '3 entries')])
def test_bad_parameters_refused_with_reason(kw, match):
    """Invalid parameter sets raise InvalidParameter naming the problem."""
    with pytest.raises(InvalidParameter, match=match):
        PlatformControllerParams(**kw)
