"""validation.odometry_problem and laser_scan_problem: the field checks applied to a message."""
import math

import pytest

pytest.importorskip('rclpy')

from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import LaserScan  # noqa: E402

from mm_common.ros import validation as V  # noqa: E402


def _odom(frame='odom', x=1.0, qw=1.0, vx=0.1):
    m = Odometry()
    m.header.frame_id = frame
    m.pose.pose.position.x = x
    m.pose.pose.orientation.w = qw
    m.twist.twist.linear.x = vx
    return m


def test_odometry_problem_is_the_pose_then_the_twist_check():
    assert V.odometry_problem(_odom(), 'odom') is None
    assert V.odometry_problem(_odom(frame='map'), 'odom') == 'wrong_frame'
    assert V.odometry_problem(_odom(x=math.nan), 'odom') == 'non_finite'
    assert V.odometry_problem(_odom(qw=0.0), 'odom') == 'zero_quaternion'
    assert V.odometry_problem(_odom(vx=math.inf), 'odom') == 'non_finite'
    assert V.odometry_problem(_odom(vx=1e3), 'odom') == 'out_of_range'


def test_laser_scan_problem_reads_the_message_fields():
    m = LaserScan()
    m.header.frame_id = 'laser'
    m.angle_min, m.angle_max, m.angle_increment = -math.pi / 2, math.pi / 2, math.pi / 180
    m.range_min, m.range_max = 0.05, 8.0
    m.ranges = [math.inf] * 181
    assert V.laser_scan_problem(m, 'laser') is None
    assert V.laser_scan_problem(m, 'base_link') == 'wrong_frame'
    m.ranges = [2.0] * 90
    assert V.laser_scan_problem(m, 'laser') == 'wrong_size'
    m.ranges = [math.nan] * 181
    assert V.laser_scan_problem(m, 'laser') == 'non_finite'


def test_laser_scan_detail_names_the_range_count_and_frame():
    m = LaserScan()
    m.header.frame_id = 'base_link'
    m.ranges = [1.0] * 90
    assert V.laser_scan_detail(m) == "90 ranges, frame 'base_link'"
