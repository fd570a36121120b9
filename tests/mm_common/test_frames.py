"""Frame math (mm_common.frames): angle wrapping, rotations, quaternion (x, y, z, w) conversions."""
import math

import numpy as np
import pytest

from mm_common.frames import (matrix_from_quat_xyzw, quat_xyzw_from_matrix, rot_z, wrap_angle,
                              yaw_from_quat_xyzw)


@pytest.mark.parametrize('a, wrapped', [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi),
                                        (3 * math.pi / 2, -math.pi / 2), (7.0, 7.0 - 2 * math.pi),
                                        (-7.0, -7.0 + 2 * math.pi)])
def test_wrap_angle_table(a, wrapped):
    """wrap_angle maps onto [-pi, pi) and keeps the angle modulo 2 pi."""
    assert wrap_angle(a) == pytest.approx(wrapped, abs=1e-12)


def test_quaternion_round_trip_and_yaw():
    """matrix -> quaternion -> matrix is the identity; the yaw of Rz(yaw) is yaw (w >= 0)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = matrix_from_quat_xyzw(q)
        np.testing.assert_allclose(matrix_from_quat_xyzw(quat_xyzw_from_matrix(R)), R, atol=1e-12)
        assert quat_xyzw_from_matrix(R)[3] >= 0.0
    for yaw in (-3.0, -0.4, 0.0, 1.2, 3.1):
        assert yaw_from_quat_xyzw(quat_xyzw_from_matrix(rot_z(yaw))) == pytest.approx(yaw)


def test_yaw_from_quat_is_vectorised():
    """(n, 4) quaternions give (n,) yaws, each as for one quaternion; a roll does not change yaw."""
    yaws = np.array([-2.5, 0.0, 0.7, 3.0])
    q = np.stack([[0.0, 0.0, math.sin(y / 2), math.cos(y / 2)] for y in yaws])
    np.testing.assert_allclose(yaw_from_quat_xyzw(q), yaws, atol=1e-12)
    assert yaw_from_quat_xyzw(q).shape == (4,)
    roll = 0.3
    R = rot_z(0.7) @ np.array([[1.0, 0.0, 0.0], [0.0, math.cos(roll), -math.sin(roll)],
                               [0.0, math.sin(roll), math.cos(roll)]])
    assert yaw_from_quat_xyzw(quat_xyzw_from_matrix(R)) == pytest.approx(0.7)
