"""Properties (hypothesis) of the message conversions of mm_common.ros.conversions and
mm_common.ros.cdr against rclpy's own serialization: round trips for any values (NaN and ±inf
included, bit for bit), wrong sizes, truncated and arbitrary bytes raising CdrError, never
another exception."""
import math
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip('rclpy')

from builtin_interfaces.msg import Time  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, MultiArrayDimension  # noqa: E402

from mm_common.ros.cdr import (CdrError, FixedLayout, JointStateParser,  # noqa: E402
                               header_stamp_ns, parse_float64_array)
from mm_common.ros.conversions import (all_finite, ns_to_stamp, quat_to_yaw,  # noqa: E402
                                       s_to_stamp, stamp_to_ns, stamp_to_s, yaw_to_quat)

FAST = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)
STAMP_NS = st.integers(0, (2 ** 31 - 1) * 1_000_000_000 + 999_999_999)
NAME = st.text(st.characters(codec='utf-8', exclude_characters='\x00'), max_size=12)


def _same(a, b) -> bool:
    """Bit-equal float arrays (NaN payloads and -0.0 included)."""
    return np.asarray(a, dtype='<f8').tobytes() == np.asarray(b, dtype='<f8').tobytes()


# ---------------------------------------------------------------- conversions
@FAST
@given(STAMP_NS)
def test_nanoseconds_to_stamp_and_back_is_exact(ns):
    """stamp_to_ns(ns_to_stamp(ns)) == ns, with 0 <= nanosec < 1e9."""
    stamp = ns_to_stamp(ns)
    assert 0 <= stamp.nanosec < 1_000_000_000 and stamp_to_ns(stamp) == ns


@FAST
@given(st.floats(0.0, 2.0e9, allow_nan=False))
def test_seconds_to_stamp_and_back_within_a_nanosecond(t):
    """stamp_to_s(s_to_stamp(t)) is t to 1 ns plus the float's own resolution; nanosec < 1e9."""
    stamp = s_to_stamp(t)
    assert 0 <= stamp.nanosec < 1_000_000_000
    assert abs(stamp_to_s(stamp) - t) <= 1e-9 + 4 * math.ulp(t)


@FAST
@given(st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_seconds_never_become_a_stamp(t):
    """A non-finite time raises (ValueError or OverflowError) instead of giving a stamp."""
    with pytest.raises((ValueError, OverflowError)):
        s_to_stamp(t)


@FAST
@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_yaw_to_quaternion_and_back_is_the_wrapped_yaw(yaw):
    """yaw_to_quat gives a unit quaternion about z; quat_to_yaw returns yaw wrapped to
    (-pi, pi]."""
    q = yaw_to_quat(yaw)
    assert q.x == 0.0 and q.y == 0.0 and math.isclose(q.z ** 2 + q.w ** 2, 1.0, abs_tol=1e-12)
    back = quat_to_yaw(q)
    assert -math.pi <= back <= math.pi
    d = math.remainder(back - yaw, 2.0 * math.pi)
    assert abs(d) <= 1e-9 * max(1.0, abs(yaw))


def test_non_finite_yaw_never_gives_a_finite_quaternion():
    """A NaN yaw gives a NaN quaternion and yaw (all_finite reports it); an infinite one raises
    ValueError (math.sin's domain error): never a finite orientation."""
    q = yaw_to_quat(math.nan)
    assert not all_finite([q.z, q.w]) and math.isnan(quat_to_yaw(q))
    for yaw in (math.inf, -math.inf):
        with pytest.raises(ValueError):
            yaw_to_quat(yaw)


@FAST
@given(st.lists(ANY_FLOAT, max_size=8))
def test_all_finite_is_true_exactly_when_every_value_is(values):
    """all_finite(values) == all(math.isfinite(v))."""
    assert all_finite(values) == all(math.isfinite(v) for v in values)


# ---------------------------------------------------------------- FixedLayout
JS_LAYOUT = FixedLayout(JointState(name=['joint1', 'joint2', 'joint3', 'joint4', 'joint5',
                                         'joint6']),
                        {'position': 6, 'velocity': 6, 'effort': 6})
CMD_LAYOUT = FixedLayout(Float64MultiArray(), {'data': 6}, stamp=None)
SIX = st.lists(ANY_FLOAT, min_size=6, max_size=6)


@FAST
@given(STAMP_NS, SIX, SIX, SIX, st.booleans())
def test_packed_joint_state_deserializes_to_the_values_bit_for_bit(ns, q, dq, tau, as_array):
    """FixedLayout.pack is what rclpy deserializes: the stamp and the three arrays, NaN and inf
    included, from lists or numpy arrays; header_stamp_ns reads the same stamp."""
    arrays = [np.array(a) if as_array else a for a in (q, dq, tau)]
    raw = JS_LAYOUT.pack(ns, *arrays)
    m = deserialize_message(raw, JointState)
    assert stamp_to_ns(m.header.stamp) == ns and header_stamp_ns(raw) == ns
    assert list(m.name) == ['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6']
    assert _same(m.position, q) and _same(m.velocity, dq) and _same(m.effort, tau)


@FAST
@given(st.integers(0, 12).filter(lambda n: n != 6))
def test_a_wrong_array_size_raises_cdr_error(n):
    """pack with an array of another length than the layout's raises CdrError."""
    with pytest.raises(CdrError, match='expected 6 values'):
        CMD_LAYOUT.pack(None, [1.0] * n)
    with pytest.raises(CdrError):
        JS_LAYOUT.pack(0, np.zeros(6), np.zeros(n), np.zeros(6))


@FAST
@given(SIX)
def test_packed_command_reads_back_like_rclpy_serialization(data):
    """The packed Float64MultiArray deserializes (rclpy) and parses (parse_float64_array) to the
    data, bit for bit, as rclpy's own serialization of the message does. (The bytes themselves
    differ: rclpy's buffers leave alignment padding uninitialised.)"""
    ours, theirs = CMD_LAYOUT.pack(None, data), serialize_message(Float64MultiArray(data=data))
    for raw in (ours, theirs):
        assert _same(deserialize_message(raw, Float64MultiArray).data, data)
        assert _same(parse_float64_array(raw), data)


# ---------------------------------------------------------------- JointStateParser
@st.composite
def joint_states(draw):
    m = JointState()
    ns = draw(STAMP_NS)
    m.header.stamp = ns_to_stamp(ns)
    m.header.frame_id = draw(NAME)
    n = draw(st.integers(0, 7))
    m.name = draw(st.lists(NAME, min_size=n, max_size=n))
    for f in ('position', 'velocity', 'effort'):
        setattr(m, f, draw(st.lists(ANY_FLOAT, max_size=7)))
    return m


@FAST
@given(joint_states())
def test_parser_reads_any_joint_state_rclpy_writes(m):
    """Any frame id, names (unicode, empty) and array lengths: the parsed stamp, names and arrays
    are rclpy's, twice (the second time from the cached names)."""
    raw = serialize_message(m)
    p = JointStateParser()
    for _ in range(2):
        v = p.parse(raw)
        assert v.stamp_ns == stamp_to_ns(m.header.stamp) and v.name == tuple(m.name)
        assert _same(v.position, m.position) and _same(v.velocity, m.velocity)
        assert _same(v.effort, m.effort)


@FAST
@given(joint_states(), st.data())
def test_parser_refuses_every_truncation(m, data):
    """A strict prefix of a serialized JointState raises CdrError, or, when the cut removed only
    bytes past the message's end (rclpy's buffers can be longer than the message), parses to
    the same message: a truncation never gives other values."""
    raw = serialize_message(m)
    cut = data.draw(st.integers(0, len(raw) - 1))
    try:
        v = JointStateParser().parse(raw[:cut])
    except CdrError:
        return
    assert v.name == tuple(m.name) and _same(v.effort, m.effort) and _same(v.position, m.position)


@FAST
@given(st.binary(max_size=200), st.booleans())
def test_parser_on_arbitrary_bytes_raises_only_cdr_error(body, with_header):
    """Arbitrary bytes (with or without a valid encapsulation header) parse or raise CdrError,
    nothing else."""
    raw = (b'\x00\x01\x00\x00' + body) if with_header else body
    try:
        v = JointStateParser().parse(raw)
    except CdrError:
        return
    assert len(v.position) * 8 <= len(raw) and len(v.effort) * 8 <= len(raw)


@FAST
@given(st.binary(min_size=2, max_size=2).filter(lambda b: b != b'\x00\x01'), joint_states())
def test_parser_refuses_another_encapsulation(head, m):
    """Big-endian or any other encapsulation than little-endian plain CDR raises CdrError."""
    raw = head + serialize_message(m)[2:]
    with pytest.raises(CdrError, match='little-endian'):
        JointStateParser().parse(raw)


# ---------------------------------------------------------------- parse_float64_array
@st.composite
def float64_arrays(draw):
    m = Float64MultiArray()
    m.layout.dim = [MultiArrayDimension(label=draw(NAME), size=draw(st.integers(0, 2 ** 32 - 1)),
                                        stride=draw(st.integers(0, 2 ** 32 - 1)))
                    for _ in range(draw(st.integers(0, 3)))]
    m.layout.data_offset = draw(st.integers(0, 2 ** 32 - 1))
    m.data = draw(st.lists(ANY_FLOAT, max_size=9))
    return m


@FAST
@given(float64_arrays(), st.data())
def test_float64_array_round_trip_and_truncation(m, data):
    """parse_float64_array reads rclpy's bytes after any layout (bit for bit); a strict prefix
    raises CdrError or (only bytes past the message's end cut) gives the same data."""
    raw = serialize_message(m)
    assert _same(parse_float64_array(raw), m.data)
    cut = data.draw(st.integers(0, len(raw) - 1))
    try:
        got = parse_float64_array(raw[:cut])
    except CdrError:
        return
    assert _same(got, m.data)


@FAST
@given(st.binary(max_size=120))
def test_float64_array_on_arbitrary_bytes_raises_only_cdr_error(body):
    """Arbitrary bytes after a valid encapsulation parse or raise CdrError, nothing else."""
    try:
        parse_float64_array(b'\x00\x01\x00\x00' + body)
    except CdrError:
        pass


@FAST
@given(st.binary(max_size=11))
def test_header_stamp_of_a_short_message_raises(raw):
    """Fewer than 12 bytes cannot hold a header stamp: CdrError."""
    with pytest.raises(CdrError):
        header_stamp_ns(raw)


def test_header_stamp_reads_the_sign_of_sec():
    """header_stamp_ns reads sec as int32 (a negative stamp stays negative)."""
    raw = b'\x00\x01\x00\x00' + struct.pack('<iI', -2, 5) + b'\x00' * 4
    assert header_stamp_ns(raw) == -2 * 1_000_000_000 + 5
    assert stamp_to_ns(Time(sec=-2, nanosec=5)) == header_stamp_ns(raw)
