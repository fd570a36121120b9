"""The recorder core writes rosbag2-style MCAP that mcap_ros2 and rosbags read back identically."""
import json
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message

from mm_bringup.mcap_recorder import (McapRecorder, message_definition, qos_profile_dict,
                                      read_metadata_record, rosbag2_metadata,
                                      rosbags_deserialize)
from mm_bringup.recorder_node import clock_ns_from_cdr
from message_values import message_values


def _messages():
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    out = []
    for k in range(1, 201):
        c = Clock()
        c.clock.sec, c.clock.nanosec = k // 1000, (k % 1000) * 1_000_000
        out.append(('/clock', 'rosgraph_msgs/msg/Clock', c, k * 1_000_000))
        if k % 10 == 0:
            js = JointState(name=['joint1', 'joint2'], position=[0.1 * k, -0.2 * k],
                            velocity=[1.0, 2.0], effort=[])
            js.header.stamp = c.clock
            out.append(('/joint_states', 'sensor_msgs/msg/JointState', js, k * 1_000_000))
        if k % 50 == 0:
            p = PoseStamped()
            p.header.frame_id = 'odom'
            p.pose.position.x = k * 0.01
            p.pose.orientation.w = 1.0
            out.append(('/sim/ground_truth/base_pose', 'geometry_msgs/msg/PoseStamped', p,
                        k * 1_000_000))
    out.append(('/estop', 'std_msgs/msg/Bool', Bool(data=True), 0))
    return out


@pytest.fixture
def bag(tmp_path):
    """A recording of a few hundred messages on four topics, and what was written."""
    msgs = _messages()
    rec = McapRecorder(tmp_path / 'run.mcap', chunk_size=4096)
    latched = [qos_profile_dict(durability='transient_local', depth=1)]
    for topic, typ, _, _ in msgs:
        rec.add_topic(topic, typ, latched if topic == '/estop' else None)
    for topic, _, m, t in msgs:
        assert rec.write(topic, serialize_message(m), t)
    stats = rec.close({'mm_run': {'scenario': 'unit', 'params': json.dumps({'a': 1})}})
    return tmp_path, msgs, stats


def test_file_format(bag):
    """Profile ros2, ros2msg schemas with full definitions, cdr channels, zstd chunks."""
    d, _, _ = bag
    with open(d / 'run.mcap', 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert reader.get_header().profile == 'ros2'
        schemas = {s.name: s for s in summary.schemas.values()}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        js = schemas['sensor_msgs/msg/JointState'].data.decode()
        assert 'MSG: std_msgs/Header' in js and 'MSG: builtin_interfaces/Time' in js
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        assert {ci.compression for ci in summary.chunk_indexes} == {'zstd'}
        estop = next(c for c in summary.channels.values() if c.topic == '/estop')
        assert yaml.safe_load(estop.metadata['offered_qos_profiles'])[0]['durability'] == \
            'transient_local'


def test_mcap_ros2_and_rosbags_read_the_same_messages(bag):
    """Both readers decode every written message to the same field values."""
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader
    d, msgs, stats = bag
    written = {}
    for topic, _, m, t in msgs:
        written.setdefault(topic, []).append((t, message_values(m)))
    by_mcap = {}
    for m in read_ros2_messages(str(d / 'run.mcap')):
        by_mcap.setdefault(m.channel.topic, []).append((m.log_time_ns, message_values(m.ros_msg)))
    by_rosbags = {}
    with AnyReader([d]) as r:          # the directory, via metadata.yaml (rosbag2 layout)
        for conn, t, raw in r.messages():
            by_rosbags.setdefault(conn.topic, []).append(
                (t, message_values(rosbags_deserialize(r.typestore, raw, conn.msgtype))))
    assert set(written) == set(by_mcap) == set(by_rosbags)
    for topic in written:
        w = sorted(written[topic], key=lambda x: x[0])
        assert sorted(by_mcap[topic], key=lambda x: x[0]) == w, topic
        assert sorted(by_rosbags[topic], key=lambda x: x[0]) == w, topic
    assert stats.message_count == len(msgs) and stats.dropped == 0


def test_metadata_yaml_and_run_record(bag):
    """metadata.yaml is rosbag2 v9 with per-topic counts; the mm_run record is stored."""
    d, msgs, _ = bag
    info = yaml.safe_load((d / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run.mcap']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts['/clock'] == 200 and counts['/joint_states'] == 20
    assert info['message_count'] == len(msgs)
    assert info['duration']['nanoseconds'] == 200_000_000
    assert all(t['topic_metadata']['type_description_hash'].startswith('RIHS01_')
               for t in info['topics_with_message_count'])
    rec = read_metadata_record(d / 'run.mcap', 'mm_run')
    assert rec['scenario'] == 'unit' and json.loads(rec['params']) == {'a': 1}
    from rosbags.rosbag2 import Reader
    with Reader(d) as r:
        assert r.message_count == len(msgs)


def test_write_never_blocks_and_counts_drops(tmp_path):
    """While the writer thread is stuck, a full queue drops (and counts) instead of blocking."""
    import threading
    rec = McapRecorder(tmp_path / 'x.mcap', queue_size=4)
    gate = threading.Event()
    register = rec._register

    def slow_register(ts):
        gate.wait(10.0)
        register(ts)
    rec._register = slow_register
    rec.add_topic('/a', 'std_msgs/msg/Bool')
    ok = [rec.write('/a', b'\x00\x01\x00\x00\x01', k) for k in range(2000)]
    gate.set()
    stats = rec.close()
    assert ok.count(False) >= 1990
    assert stats.dropped == ok.count(False)
    assert stats.message_count == ok.count(True)


def test_rosbags_deserialize_accepts_fastcdr_final_padding():
    """A named-vector JointState (empty velocity and effort: 8 trailing bytes) decodes; plain
    rosbags rejects it (the reason the helper exists); a long remainder is still an error."""
    from rosbags.serde import SerdeError
    from rosbags.typesys import Stores, get_typestore
    from sensor_msgs.msg import JointState
    ts = get_typestore(Stores.ROS2_JAZZY)
    raw = serialize_message(JointState(name=['a'], position=[1.5], velocity=[], effort=[]))
    with pytest.raises(SerdeError):
        ts.deserialize_cdr(raw, 'sensor_msgs/msg/JointState')
    msg = rosbags_deserialize(ts, raw, 'sensor_msgs/msg/JointState')
    assert list(msg.name) == ['a'] and msg.position.tolist() == [1.5]
    with pytest.raises(SerdeError):
        rosbags_deserialize(ts, raw + bytes(32), 'sensor_msgs/msg/JointState')


def test_message_definition_and_clock_parse():
    """Definitions come from the Jazzy typestore; /clock CDR parses to nanoseconds."""
    from rosgraph_msgs.msg import Clock
    text, digest = message_definition('rosgraph_msgs/msg/Clock')
    assert text.startswith('builtin_interfaces/Time clock') and digest.startswith('RIHS01_')
    assert message_definition('no_such_pkg/msg/Nope') == ('', '')
    c = Clock()
    c.clock.sec, c.clock.nanosec = 12, 345
    assert clock_ns_from_cdr(serialize_message(c)) == 12_000_000_345
    assert clock_ns_from_cdr(b'\x00') is None


def test_empty_metadata():
    """An empty recording still gives valid bag information."""
    from mm_bringup.mcap_recorder import RecorderStats
    info = rosbag2_metadata(RecorderStats())['rosbag2_bagfile_information']
    assert info['message_count'] == 0 and info['duration']['nanoseconds'] == 0
    assert Path(info['relative_file_paths'][0]).name == 'run.mcap'


def test_rundata_lazy_equals_eager(bag, tmp_path):
    """RunData(lazy=True) lists the same topics and returns the same series as the eager one."""
    from mm_bringup.evaluation.api import RunData
    d, _, _ = bag
    eager = RunData(d / 'run.mcap', {}, {}, 'v', tmp_path / 'p1')
    lazy = RunData(d / 'run.mcap', {}, {}, 'v', tmp_path / 'p2', lazy=True)
    assert lazy.topics == eager.topics
    for topic in eager.topics:
        assert [(t, message_values(m)) for t, m in lazy.messages(topic)] == \
            [(t, message_values(m)) for t, m in eager.messages(topic)]
    t1, q1, _ = eager.poses('/sim/ground_truth/base_pose')
    t2, q2, _ = lazy.poses('/sim/ground_truth/base_pose')
    assert (t1 == t2).all() and (q1 == q2).all()
    assert lazy.messages('/not/recorded') == []


def test_header_stamp_for_log_time():
    """Stamped types give their header stamp (the recorder's log time); others have none."""
    from geometry_msgs.msg import Twist
    from mm_bringup.recorder_node import has_header, stamp_ns_from_cdr
    from sensor_msgs.msg import JointState
    js = JointState()
    js.header.stamp.sec, js.header.stamp.nanosec = 3, 250_000_000
    assert has_header(JointState) and not has_header(Twist)
    assert stamp_ns_from_cdr(serialize_message(js)) == 3_250_000_000
    assert stamp_ns_from_cdr(serialize_message(JointState())) == 0
