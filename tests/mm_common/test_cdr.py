"""mm_common.ros.cdr: fixed-layout packing and the JointState parser against rclpy's own CDR."""
import numpy as np
import pytest

pytest.importorskip('rclpy')

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from mm_common.ros.cdr import CdrError, FixedLayout, JointStateParser  # noqa: E402

NAMES = ['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6']


def _js_proto():
    m = JointState()
    m.name = list(NAMES)
    return m


def test_joint_state_layout_deserializes_to_the_values_packed():
    """Packed JointState bytes are what rclpy deserializes: stamp, names and the three arrays."""
    lay = FixedLayout(_js_proto(), {'position': 6, 'velocity': 6, 'effort': 6})
    q, dq, tau = np.arange(6) * 0.1, -np.arange(6) * 1e-3, np.array([1e300, -0.0, 5, 6, 7, np.nan])
    raw = lay.pack(3_000_123_456, q, dq, tau)
    m = deserialize_message(raw, JointState)
    assert (m.header.stamp.sec, m.header.stamp.nanosec) == (3, 123_456)
    assert list(m.name) == NAMES
    assert np.array_equal(m.position, q) and np.array_equal(m.velocity, dq)
    assert np.array_equal(m.effort, tau, equal_nan=True)


def test_float64_array_and_clock_layouts():
    """Float64MultiArray data and rosgraph_msgs/Clock pack like rclpy."""
    cmd = FixedLayout(Float64MultiArray(), {'data': 6}, stamp=None)
    m = deserialize_message(cmd.pack(None, [1.5, 2, 3, 4, 5, 6]), Float64MultiArray)
    assert list(m.data) == [1.5, 2, 3, 4, 5, 6]
    clk = FixedLayout(Clock(), {}, stamp='clock')
    c = deserialize_message(clk.pack(7_000_000_001), Clock)
    assert (c.clock.sec, c.clock.nanosec) == (7, 1)
    with pytest.raises(CdrError):
        cmd.pack(None, [1.0] * 5)


@pytest.mark.parametrize('names,n', [(NAMES, 6), (['a', 'bb', 'ccc'], 3), ([], 0),
                                     (['x'], 1)])
def test_parser_reads_what_rclpy_writes(names, n):
    """Any names and lengths, including an empty message and unaligned string lengths."""
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 345
    m.header.frame_id = 'frame_odd'
    m.name = list(names)
    m.position = [float(i) + 0.5 for i in range(n)]
    m.velocity = [float(-i) for i in range(n)]
    m.effort = [2.0 * i for i in range(max(0, n - 1))]      # a shorter effort array
    p = JointStateParser()
    for _ in range(2):                                       # second time: cached names
        v = p.parse(serialize_message(m))
        assert v.stamp_ns == 12_000_000_345 and v.name == tuple(names)
        assert list(v.position) == list(m.position) and list(v.velocity) == list(m.velocity)
        assert list(v.effort) == list(m.effort)


def test_parser_refuses_truncated_and_foreign_bytes():
    """Truncated bytes and another encapsulation raise CdrError, never something else."""
    full = bytearray(serialize_message(_js_full()))
    p = JointStateParser()
    for cut in (0, 3, 10, 30, len(full) - 60):
        with pytest.raises(CdrError):
            p.parse(bytes(full[:cut]))
    big_endian = bytes([0, 0]) + bytes(full[2:])
    with pytest.raises(CdrError):
        p.parse(big_endian)


def _js_full():
    m = _js_proto()
    m.position = m.velocity = m.effort = [0.25] * 6
    return m


def test_float64_array_parser_reads_rclpy_bytes_with_a_layout():
    """Data after a non-empty layout (labels of odd lengths), an empty array, truncation."""
    from std_msgs.msg import MultiArrayDimension
    from mm_common.ros.cdr import parse_float64_array
    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label='joints', size=6, stride=6),
                    MultiArrayDimension(label='x', size=1, stride=1)]
    m.layout.data_offset = 0
    m.data = [0.5, -1.0, 2.0, 3.0, 4.0, 1e-300]
    raw = serialize_message(m)
    assert list(parse_float64_array(raw)) == list(m.data)
    assert parse_float64_array(serialize_message(Float64MultiArray())).size == 0
    with pytest.raises(CdrError):
        parse_float64_array(raw[:40])


def test_leading_stamp_reads_either_byte_order_and_none_when_short():
    """leading_stamp_ns: the opening builtin_interfaces/Time of any CDR encapsulation (the
    recorder's and the runner's reading), None for data too short; header_stamp_ns stays strict."""
    import struct

    import pytest
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from mm_common.ros.cdr import CdrError, header_stamp_ns, leading_stamp_ns
    c = Clock()
    c.clock.sec, c.clock.nanosec = 12, 345
    le = serialize_message(c)
    assert leading_stamp_ns(le) == header_stamp_ns(le) == 12_000_000_345
    be = b'\x00\x00\x00\x00' + struct.pack('>iI', 12, 345)
    assert leading_stamp_ns(be) == 12_000_000_345
    with pytest.raises(CdrError):
        header_stamp_ns(be)
    assert leading_stamp_ns(b'\x00\x01\x00') is None
