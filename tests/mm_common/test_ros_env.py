"""mm_common.ros_env: the environment defaults and the shipped Fast DDS participant profile."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

from mm_common.ros_env import FASTDDS_PROFILE, PROFILE_ENV, apply_ros_env_defaults

NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'


def test_localhost_and_profile_by_default():
    env = apply_ros_env_defaults({})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert env[PROFILE_ENV] == FASTDDS_PROFILE


def test_the_users_choices_are_kept():
    env = apply_ros_env_defaults({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                                  PROFILE_ENV: '/etc/my_profile.xml'})
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    assert env[PROFILE_ENV] == '/etc/my_profile.xml'
    env = apply_ros_env_defaults({'FASTDDS_DEFAULT_PROFILES_FILE': '/etc/p.xml'})
    assert PROFILE_ENV not in env
    env = apply_ros_env_defaults({'ROS_LOCALHOST_ONLY': '1'})
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE' not in env


def test_no_profile_for_another_middleware():
    env = apply_ros_env_defaults({'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'})
    assert PROFILE_ENV not in env


def test_profile_sets_only_the_announcement_and_heartbeat_periods():
    root = ET.parse(FASTDDS_PROFILE).getroot()
    parts = root.findall(f'{NS}profiles/{NS}participant')
    assert len(parts) == 1 and parts[0].get('is_default_profile') == 'true'
    disc = parts[0].find(f'{NS}rtps/{NS}builtin/{NS}discovery_config')
    assert [c.tag.removeprefix(NS) for c in disc] == ['leaseAnnouncement']
    period = disc.find(f'{NS}leaseAnnouncement')
    assert (int(period.find(f'{NS}sec').text), int(period.find(f'{NS}nanosec').text)) == \
        (0, 250_000_000)
    # nothing about transports, peers or multicast: the discovery range stays rmw_fastrtps's
    assert parts[0].find(f'{NS}rtps/{NS}builtin/{NS}initialPeersList') is None
    assert parts[0].find(f'{NS}rtps/{NS}userTransports') is None
    writers = root.findall(f'{NS}profiles/{NS}data_writer')
    assert len(writers) == 1 and writers[0].get('is_default_profile') == 'true'
    assert [c.tag.removeprefix(NS) for c in writers[0]] == ['times']
    hb = writers[0].find(f'{NS}times/{NS}heartbeatPeriod')
    assert (int(hb.find(f'{NS}sec').text), int(hb.find(f'{NS}nanosec').text)) == (0, 100_000_000)
    assert [r.tag.removeprefix(NS) for r in root.find(f'{NS}profiles')] == ['participant',
                                                                            'data_writer']


def test_fast_dds_loads_the_profile_without_complaint():
    """A participant created with the profile: Fast DDS parses it (a bad profile is reported on
    stderr as an XMLPARSER error and ignored) and the context works."""
    code = ('import rclpy; rclpy.init(); n = rclpy.create_node("profile_probe"); '
            'print(n.get_name()); n.destroy_node(); rclpy.shutdown()')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    env[PROFILE_ENV] = FASTDDS_PROFILE
    r = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ['profile_probe']
    assert 'XMLPARSER' not in r.stderr and 'Error' not in r.stderr, r.stderr
