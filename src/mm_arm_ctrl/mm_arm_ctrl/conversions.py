"""Messages <-> arrays for the arm controller: the only module that knows both."""
from __future__ import annotations

import numpy as np

from mm_common.frames import matrix_from_quat_xyzw
from mm_common.ros.conversions import stamp_to_s

from .controller import TaskTarget


def joint_index_map(names) -> list[int] | None:
    """Indices of joint1..joint6 in a JointState's ``name`` list (None when one is missing)."""
    from mm_common.topics import ARM_JOINT_NAMES
    idx = {n: i for i, n in enumerate(names)}
    try:
        return [idx[n] for n in ARM_JOINT_NAMES]
    except KeyError:
        return None


def pose_to_arrays(pose) -> tuple[np.ndarray, np.ndarray]:
    """geometry_msgs/Pose -> (p (3,) [m], R (3, 3)); a zero quaternion gives NaNs."""
    p = np.array([pose.position.x, pose.position.y, pose.position.z])
    o = pose.orientation
    n = (o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w) ** 0.5
    if not n > 1e-9:
        return p, np.full((3, 3), np.nan)
    return p, matrix_from_quat_xyzw((o.x, o.y, o.z, o.w))


def twist_to_array(tw) -> np.ndarray:
    """geometry_msgs/Twist or Accel -> (6,) linear; angular."""
    return np.array([tw.linear.x, tw.linear.y, tw.linear.z,
                     tw.angular.x, tw.angular.y, tw.angular.z])


def _closest(msgs, t: float, max_skew_s: float):
    """The message of ``msgs`` (newest last) whose stamp is closest to t, within max_skew_s."""
    best, best_d = None, max_skew_s
    for m in reversed(msgs):
        d = abs(stamp_to_s(m.header.stamp) - t)
        if d <= best_d:
            best, best_d = m, d
            if d == 0.0:
                break
    return best


def target_from_messages(pose_msg, twist_msgs, accel_msgs, max_skew_s: float = 0.05
                         ) -> TaskTarget:
    """TaskTarget from the latest PoseStamped and the feed-forward messages (recent ones, newest
    last) whose stamp matches the pose's (the closest within ``max_skew_s``; none: zero)."""
    t = stamp_to_s(pose_msg.header.stamp)
    p, R = pose_to_arrays(pose_msg.pose)
    tw = _closest(twist_msgs, t, max_skew_s)
    ac = _closest(accel_msgs, t, max_skew_s)
    v = twist_to_array(tw.twist) if tw is not None else np.zeros(6)
    a = twist_to_array(ac.accel) if ac is not None else np.zeros(6)
    return TaskTarget(t, p, R, v, a)
