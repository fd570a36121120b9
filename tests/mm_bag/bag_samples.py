"""Small bags for the mm_bag tests: one written by the project's recorder core
(mm_bringup.mcap_recorder), one by rosbags' rosbag2 MCAP writer, with the same messages.

Times are sim times from 1 s on: /clock and /joint_states at 100 Hz for 0.5 s (stamped),
/sim/ground_truth/base_pose at 20 Hz, /estop latched once at 1 s.
"""
import json

T0 = 1_000_000_000          # [ns] first message
N = 50                      # /clock and /joint_states messages, 10 ms apart
CHUNK = 2048                # small chunks: several per file
END = T0 + (N - 1) * 10_000_000   # [ns] last message


def messages():
    """``[(topic, type, message, log_time_ns)]`` in time order."""
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    out = [('/estop', 'std_msgs/msg/Bool', Bool(data=True), T0)]
    for k in range(N):
        t = T0 + k * 10_000_000
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(t, 1_000_000_000)
        out.append(('/clock', 'rosgraph_msgs/msg/Clock', c, t))
        js = JointState(name=['joint1', 'joint2'], position=[0.01 * k, -0.02 * k],
                        velocity=[1.0, float(k)], effort=[])
        js.header.stamp = c.clock
        js.header.frame_id = 'base'
        out.append(('/joint_states', 'sensor_msgs/msg/JointState', js, t))
        if k % 5 == 0:
            p = PoseStamped()
            p.header.stamp = c.clock
            p.header.frame_id = 'odom'
            p.pose.position.x = 0.1 * k
            p.pose.orientation.w = 1.0
            out.append(('/sim/ground_truth/base_pose', 'geometry_msgs/msg/PoseStamped', p, t))
    return out


RUN_RECORD = {'scenario': 'unit_bag', 'variant': 'null', 'seed': '7',
              'params': json.dumps({'sim_bridge': {'clock_rate_hz': 100.0, 'base_fixed': True},
                                    'arm_controller': {'kp': [1.0, 2.0]}})}


def write_ours(directory, msgs=None, chunk_size=CHUNK, raw=()):
    """A run directory (run.mcap + metadata.yaml) written by McapRecorder; returns run.mcap.
    ``raw``: more ``(topic, type, cdr_bytes, log_time_ns)`` (e.g. a type nobody has)."""
    from rclpy.serialization import serialize_message

    from mm_bringup.mcap_recorder import McapRecorder, qos_profile_dict
    msgs = messages() if msgs is None else msgs
    rec = McapRecorder(directory / 'run.mcap', chunk_size=chunk_size)
    latched = [qos_profile_dict(durability='transient_local', depth=1)]
    for topic, typ, _, _ in msgs:
        rec.add_topic(topic, typ, latched if topic == '/estop' else None)
    for topic, typ, _, _ in raw:
        rec.add_topic(topic, typ)
    for topic, _, m, t in msgs:
        assert rec.write(topic, serialize_message(m), t)
    for topic, _, data, t in raw:
        assert rec.write(topic, data, t)
    rec.close({'mm_run': RUN_RECORD})
    return directory / 'run.mcap'


def write_rosbags(directory, msgs=None):
    """A rosbag2 directory written by rosbags (version 9, MCAP storage); returns the directory."""
    from rclpy.serialization import serialize_message
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    msgs = messages() if msgs is None else msgs
    ts = get_typestore(Stores.ROS2_JAZZY)
    zero = QosTime(sec=0, nsec=0)

    def qos(durability):
        return Qos(history=QosHistory.KEEP_LAST, depth=10, reliability=QosReliability.RELIABLE,
                   durability=durability, deadline=zero, lifespan=zero,
                   liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=zero,
                   avoid_ros_namespace_conventions=False)
    path = directory / 'rosbags_bag'
    conns = {}
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for topic, typ, _, _ in msgs:
            if topic not in conns:
                dur = QosDurability.TRANSIENT_LOCAL if topic == '/estop' else \
                    QosDurability.VOLATILE
                conns[topic] = w.add_connection(topic, typ, typestore=ts,
                                                offered_qos_profiles=[qos(dur)])
        for topic, _, m, t in msgs:
            w.write(conns[topic], t, serialize_message(m))
    return path
