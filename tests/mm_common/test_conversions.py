"""Message conversions (mm_common.ros.conversions): stamps <-> seconds and nanoseconds,
yaw <-> quaternion."""
import math

import numpy as np
import pytest

from mm_common.frames import yaw_from_quat_xyzw
from mm_common.ros.conversions import (all_finite, quat_to_yaw, s_to_stamp, stamp_to_ns, stamp_to_s,
                                       yaw_to_quat)

Time = pytest.importorskip('builtin_interfaces.msg').Time


@pytest.mark.parametrize('t, sec, nanosec', [(0.0, 0, 0), (1.5, 1, 500_000_000),
                                             (12.000345, 12, 345_000), (2.9999999999, 3, 0)])
def test_seconds_to_stamp_table(t, sec, nanosec):
    """s_to_stamp splits seconds into (sec, nanosec), carrying a rounded-up nanosecond part."""
    stamp = s_to_stamp(t)
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)


def test_stamp_to_seconds_and_nanoseconds():
    """stamp_to_s is sec + 1e-9 nanosec; stamp_to_ns is exact; both invert s_to_stamp."""
    stamp = Time(sec=3, nanosec=250_000_000)
    assert stamp_to_s(stamp) == 3.25
    assert stamp_to_ns(stamp) == 3_250_000_000
    assert stamp_to_ns(Time(sec=2_000_000_000, nanosec=999_999_999)) == 2_000_000_000_999_999_999
    for t in (0.001, 7.125, 1234.567891):
        assert stamp_to_s(s_to_stamp(t)) == pytest.approx(t, abs=1e-9)


def test_yaw_quaternion_round_trip():
    """quat_to_yaw(yaw_to_quat(yaw)) = yaw on (-pi, pi), for a message and an (x, y, z, w) tuple,
    and agrees with the vectorised frames.yaw_from_quat_xyzw."""
    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        q = yaw_to_quat(yaw)
        assert quat_to_yaw(q) == pytest.approx(yaw)
        xyzw = (q.x, q.y, q.z, q.w)
        assert quat_to_yaw(xyzw) == pytest.approx(yaw)
        assert yaw_from_quat_xyzw(xyzw) == pytest.approx(quat_to_yaw(q), abs=1e-15)
    assert quat_to_yaw((0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))) == pytest.approx(
        math.pi / 2)


def test_all_finite():
    """all_finite is False as soon as one value is NaN or infinite."""
    assert all_finite([0.0, -1.0, 1e300])
    assert not all_finite([0.0, float('nan')])
    assert not all_finite(np.array([[1.0, np.inf]]))
