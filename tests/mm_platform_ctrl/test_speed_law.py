import math

import numpy as np
import pytest

from mm_platform_ctrl.errors import InvalidLawSetting
from mm_platform_ctrl.speed_law import (LinearSpeedLaw, SpeedScaleFilter, nearest_obstacle_ahead,
                                        obstacle_speed_scale)


@pytest.mark.parametrize('d, sigma', [(math.inf, 1.0), (2.0, 1.0), (0.6, 1.0), (0.36, 0.5),
                                      (0.12, 0.0), (0.05, 0.0), (float('nan'), 0.0)])
def test_three_regimes(d, sigma):
    """sigma(d): 1 far, linear between, 0 (s frozen) near, 0 for unknown d."""
    assert obstacle_speed_scale(d, 0.12, 0.6) == pytest.approx(sigma)


def test_nearest_obstacle_in_corridor():
    """d is the x distance of the nearest return inside the corridor ahead; others are ignored."""
    n = 181
    ang = np.linspace(-math.pi / 2, math.pi / 2, n)
    r = np.full(n, np.inf)
    r[90] = 1.0                          # straight ahead at 1 m
    i = int(np.argmin(abs(ang - 1.2)))   # close but far to the side
    r[i] = 0.5                           # y = 0.47 m: outside the corridor
    d = nearest_obstacle_ahead(r, -math.pi / 2, math.pi / (n - 1), 0.05, 8.0, 0.35)
    assert d == pytest.approx(1.0, abs=1e-6)
    assert nearest_obstacle_ahead(np.full(n, np.inf), -1.5, 0.01, 0.05, 8.0, 0.35) == math.inf


def test_filter_freezes_and_resumes():
    """The scale filter reaches exactly 0 when asked to stop and leaves 0 when freed."""
    f = SpeedScaleFilter(0.3)
    for _ in range(300):
        v, _ = f.update(0.0, 0.01)
    assert v == 0.0
    for _ in range(300):
        v, _ = f.update(1.0, 0.01)
    assert v == pytest.approx(1.0, abs=1e-3)


def test_linear_law_inverse():
    """v^-1(v(t)) = t."""
    law = LinearSpeedLaw(0.3, -1.0)
    assert law.inverse(law(4.2)) == pytest.approx(4.2)


@pytest.mark.parametrize('make', [lambda: LinearSpeedLaw(0.0), lambda: SpeedScaleFilter(-0.1)])
def test_non_positive_settings_refused(make):
    """A rate or time constant <= 0 raises InvalidLawSetting, which is also a ValueError."""
    with pytest.raises(InvalidLawSetting, match='must be > 0') as exc:
        make()
    assert isinstance(exc.value, ValueError)
