"""Input checks at a node's subscription: the reason a message is rejected, or None.

Each function is pure (message fields in, reason out) so that the nodes call it on arrival, count
the reason (:class:`mm_common.ros.input_health.InputHealth`) and never store a rejected sample:
the tick goes on with the last valid one until that one is stale (docs/fault_handling.md).

Reasons: ``wrong_names`` (a joint missing), ``wrong_size`` (arrays of different lengths; a
laser scan's ranges not the count its angles give), ``non_finite`` (NaN or Inf),
``zero_quaternion``, ``wrong_frame``, ``out_of_range`` (a value beyond the physical bound below;
a laser scan's range_min above its range_max), ``out_of_reach`` (a position target farther from
the arm base than the arm reaches).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

#: |joint angle| above this is not a PUMA 560 joint state [rad] (its joints turn < 2 turns).
MAX_JOINT_ANGLE_RAD = 4.0 * math.pi
#: |joint velocity| above this is not a measurement [rad/s] (the PUMA's peak is ~ 4 rad/s).
MAX_JOINT_VELOCITY_RPS = 100.0
#: |position| of a pose in the world frame above this is not a target or an odometry [m].
MAX_WORLD_POSITION_M = 1e4
#: |linear velocity| / |angular velocity| bounds of a twist (target or odometry) [m/s, rad/s].
MAX_LINEAR_VELOCITY_MPS = 20.0
MAX_ANGULAR_VELOCITY_RADPS = 50.0
#: |linear| / |angular| acceleration bounds of a feed-forward acceleration [m/s^2, rad/s^2].
MAX_LINEAR_ACCEL_MPS2 = 200.0
MAX_ANGULAR_ACCEL_RADPS2 = 500.0
#: An arm_base target farther than this from the arm_base origin is ``out_of_reach`` [m] (the
#: PUMA 560 with its tool reaches < 1.6 m from the arm_base origin).
ARM_TARGET_REACH_M = 2.0
#: |force| / |torque| of a wrench (a F/T reading, a force target) above this is not a measurement
#: or a plan of this stack [N, N m] (the cart pusher plans |F^d| <= max_force_n <= 1000 N).
MAX_WRENCH_FORCE_N = 1e4
MAX_WRENCH_TORQUE_NM = 1e3
#: A finite laser range or range limit above this is not a reading [m] (the bridge's laser
#: reaches scan_range_max_m <= 100 m); |angle| of a scan's angles above this [rad].
MAX_SCAN_RANGE_M = 1e3
MAX_SCAN_ANGLE_RAD = 2.0 * math.pi


def _finite(values) -> bool:
    try:
        return all(math.isfinite(v) for v in values)
    except TypeError:
        return False


def joint_state_problem(names: Sequence[str], position, velocity, expected: Sequence[str]
                        ) -> str | None:
    """Reason to reject a sensor_msgs/JointState of the joints ``expected``, or None."""
    names = tuple(names)
    if not set(expected) <= set(names):
        return 'wrong_names'
    if len(position) != len(names) or len(velocity) != len(names):
        return 'wrong_size'
    if not (_finite(position) and _finite(velocity)):
        return 'non_finite'
    if any(abs(v) > MAX_JOINT_ANGLE_RAD for v in position) or \
            any(abs(v) > MAX_JOINT_VELOCITY_RPS for v in velocity):
        return 'out_of_range'
    return None


def frame_problem(frame_id: str, expected: str) -> str | None:
    """``wrong_frame`` unless ``frame_id`` is ``expected`` or empty (the documented default)."""
    return None if frame_id in ('', expected) else 'wrong_frame'


def pose_problem(position, orientation, frame_id: str, expected_frame: str,
                 reach_m: float | None = None) -> str | None:
    """Reason to reject a pose (position xyz, orientation xyzw) in ``expected_frame``;
    ``reach_m``: positions farther than this from the frame's origin are ``out_of_reach``."""
    bad = frame_problem(frame_id, expected_frame)
    if bad:
        return bad
    if not (_finite(position) and _finite(orientation)):
        return 'non_finite'
    if sum(v * v for v in orientation) < 1e-12:
        return 'zero_quaternion'
    if any(abs(v) > MAX_WORLD_POSITION_M for v in position):
        return 'out_of_range'
    if reach_m is not None and math.sqrt(sum(v * v for v in position)) > reach_m:
        return 'out_of_reach'
    return None


def _vector_pair_problem(a, b, max_a: float, max_b: float, frame_id: str | None,
                         expected_frame: str) -> str | None:
    """The frame (``frame_id`` None: not checked), then both 3-vectors finite, then each
    component within its bound: the checks of a twist, an acceleration and a wrench."""
    if frame_id is not None:
        bad = frame_problem(frame_id, expected_frame)
        if bad:
            return bad
    if not (_finite(a) and _finite(b)):
        return 'non_finite'
    if any(abs(v) > max_a for v in a) or any(abs(v) > max_b for v in b):
        return 'out_of_range'
    return None


def twist_problem(linear, angular, frame_id: str | None = None, expected_frame: str = ''
                  ) -> str | None:
    """Reason to reject a twist (``frame_id`` None: not checked, e.g. an unstamped Twist)."""
    return _vector_pair_problem(linear, angular, MAX_LINEAR_VELOCITY_MPS,
                                MAX_ANGULAR_VELOCITY_RADPS, frame_id, expected_frame)


def accel_problem(linear, angular, frame_id: str, expected_frame: str) -> str | None:
    """Reason to reject a feed-forward acceleration."""
    return _vector_pair_problem(linear, angular, MAX_LINEAR_ACCEL_MPS2, MAX_ANGULAR_ACCEL_RADPS2,
                                frame_id, expected_frame)


def wrench_problem(force, torque, frame_id: str, expected_frame: str) -> str | None:
    """Reason to reject a wrench (geometry_msgs/WrenchStamped: a F/T reading or a force
    target) in ``expected_frame``."""
    return _vector_pair_problem(force, torque, MAX_WRENCH_FORCE_N, MAX_WRENCH_TORQUE_NM,
                                frame_id, expected_frame)


def scan_problem(angle_min: float, angle_max: float, angle_increment: float, range_min: float,
                 range_max: float, ranges, intensities, frame_id: str, expected_frame: str
                 ) -> str | None:
    """Reason to reject a sensor_msgs/LaserScan in ``expected_frame``, or None.

    ``non_finite``: an angle or a range limit that is not finite, or a NaN range (REP 117's
    ``+inf`` no return and ``-inf`` too close are readings; NaN is none); ``wrong_size``: the
    ranges are more than one beam off the count the angles give,
    (angle_max - angle_min) / angle_increment + 1, or the intensities (when there are any) are
    not one per range, or there are no ranges; ``out_of_range``: an angle beyond
    ±:data:`MAX_SCAN_ANGLE_RAD`, range limits outside [0, :data:`MAX_SCAN_RANGE_M`] or
    range_min > range_max, a finite range beyond :data:`MAX_SCAN_RANGE_M`.
    """
    bad = frame_problem(frame_id, expected_frame)
    if bad:
        return bad
    head = (angle_min, angle_max, angle_increment, range_min, range_max)
    if not _finite(head):
        return 'non_finite'
    try:
        r = [float(v) for v in ranges]
        n_int = len(intensities)
    except (TypeError, ValueError):
        return 'non_finite'
    if any(math.isnan(v) for v in r):
        return 'non_finite'
    if any(abs(a) > MAX_SCAN_ANGLE_RAD for a in (angle_min, angle_max, angle_increment)) or \
            not 0.0 <= range_min <= range_max <= MAX_SCAN_RANGE_M or \
            any(math.isfinite(v) and abs(v) > MAX_SCAN_RANGE_M for v in r):
        return 'out_of_range'
    span = angle_max - angle_min
    if angle_increment == 0.0:
        beams = 1.0 if span == 0.0 else math.inf
    else:
        beams = span / angle_increment + 1.0
    if not r or abs(beams - len(r)) > 1.0 or (n_int and n_int != len(r)):
        return 'wrong_size'
    return None


def odometry_problem(msg, expected_frame: str) -> str | None:
    """Reason to reject a nav_msgs/Odometry in ``expected_frame``: :func:`pose_problem` of its
    pose, then :func:`twist_problem` of its twist."""
    pp, tw = msg.pose.pose, msg.twist.twist
    return (pose_problem(xyz(pp.position), xyzw(pp.orientation), msg.header.frame_id,
                         expected_frame)
            or twist_problem(xyz(tw.linear), xyz(tw.angular)))


def laser_scan_problem(msg, expected_frame: str) -> str | None:
    """:func:`scan_problem` of a sensor_msgs/LaserScan's fields."""
    return scan_problem(msg.angle_min, msg.angle_max, msg.angle_increment, msg.range_min,
                        msg.range_max, msg.ranges, msg.intensities, msg.header.frame_id,
                        expected_frame)


def laser_scan_detail(msg) -> str:
    """What a rejection of a sensor_msgs/LaserScan says of it: its range count and frame."""
    return f'{len(msg.ranges)} ranges, frame {msg.header.frame_id!r}'


def xyz(v) -> tuple[float, float, float]:
    """(x, y, z) of a geometry_msgs Vector3 / Point."""
    return (v.x, v.y, v.z)


def xyzw(q) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a geometry_msgs Quaternion."""
    return (q.x, q.y, q.z, q.w)
