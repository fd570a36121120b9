"""Messages <-> numpy arrays for the types shared by several nodes."""
from __future__ import annotations

import math

import numpy as np


def stamp_to_s(stamp) -> float:
    """builtin_interfaces/Time -> seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact, for keys and comparisons)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def ns_to_stamp(ns: int):
    """Integer nanoseconds -> builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def s_to_stamp(t: float):
    """Seconds -> builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time
    sec = int(math.floor(t))
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=sec, nanosec=nsec)


def quat_to_yaw(q) -> float:
    """geometry_msgs/Quaternion (or x, y, z, w sequence) -> yaw [rad] (one quaternion; arrays of
    them: :func:`mm_common.frames.yaw_from_quat_xyzw`)."""
    if hasattr(q, 'w'):
        x, y, z, w = q.x, q.y, q.z, q.w
    else:
        x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_to_quat(yaw: float):
    """yaw [rad] -> geometry_msgs/Quaternion."""
    from geometry_msgs.msg import Quaternion
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def all_finite(values) -> bool:
    """True when every value is a finite number."""
    a = np.asarray(values, dtype=float)
    return bool(np.all(np.isfinite(a)))
