"""Serialized (CDR) messages on the 1 kHz paths, without rclpy's per-message conversion.

rclpy converts a Python message to its C struct on every ``publish`` and back on every receive
(about 15-20 µs each for a JointState on the machines of docs/mm_sim_bridge.md "Real time and
timing"); at 1 kHz in three processes that is a visible share of the loop. ``Publisher.publish``
also takes the serialized bytes, and a raw subscription hands them over, so the hot paths here:

* :class:`FixedLayout` serializes a prototype message once with rclpy, finds where the stamp and
  the numbers sit (sentinel values), and afterwards only packs new values into a copy of those
  bytes. The layout is rclpy's own: the result deserializes to the message with the new values
  (tests/mm_common/test_cdr.py checks it against ``rclpy.serialization``).
* :func:`parse_joint_state` reads a serialized sensor_msgs/JointState (any names, any lengths) with
  ``struct``; the names are decoded only when their bytes change.

Only the little-endian plain CDR encapsulation that rmw_fastrtps writes is read; anything else
raises :class:`CdrError` (the caller treats the sample as malformed).
"""
from __future__ import annotations

import struct

import numpy as np

from ..errors import MMError


class CdrError(MMError, ValueError):
    """A serialized message that this module cannot read (truncated, other encoding)."""


_SENTINEL_BASE = 1.2345678901234567e-300


def _sentinels(n: int, offset: int) -> list[float]:
    return [_SENTINEL_BASE * (offset + i + 1) for i in range(n)]


class FixedLayout:
    """A message whose strings and array lengths never change, packed from numbers.

    Args:
        prototype: a message of the type with the fixed fields (names, frame ids) set.
        arrays: ``{field: length}`` of float64 sequence fields of the top-level message to fill,
            e.g. ``{'position': 6, 'velocity': 6, 'effort': 6}`` for a JointState, ``{'data': 6}``
            for a Float64MultiArray.
        stamp: the dotted path of the builtin_interfaces/Time to fill (``header.stamp``,
            ``clock`` for rosgraph_msgs/Clock), or None.
    """

    def __init__(self, prototype, arrays: dict[str, int], stamp: str | None = 'header.stamp'):
        from rclpy.serialization import serialize_message
        self._n = sum(arrays.values())
        k = 0
        for name, n in arrays.items():
            setattr(prototype, name, _sentinels(n, k))
            k += n
        t = None
        if stamp:
            t = prototype
            for part in stamp.split('.'):
                t = getattr(t, part)
            t.sec, t.nanosec = 0x5A5A5A5A, 0x3C3C3C3C
        raw = serialize_message(prototype)
        if raw[:2] != b'\x00\x01':
            raise CdrError(f'unexpected CDR encapsulation {raw[:4].hex()} (little-endian CDR only)')
        self._template = bytearray(raw)
        self._stamp_at = self._find(raw, struct.pack('<iI', 0x5A5A5A5A, 0x3C3C3C3C)) if t else None
        starts = []
        k = 0
        for name, n in arrays.items():
            at = self._find(raw, struct.pack(f'<{n}d', *_sentinels(n, k))) if n else None
            starts.append((at, n))
            k += n
        self._arrays = starts

    @staticmethod
    def _find(raw: bytes, needle: bytes) -> int:
        at = raw.find(needle)
        if at < 0 or raw.find(needle, at + 1) >= 0:
            raise CdrError('could not locate a field in the serialized prototype')
        return at

    def pack(self, stamp_ns: int | None, *arrays) -> bytes:
        """The serialized message with ``stamp_ns`` [ns] and the arrays (in the order given to the
        constructor, each of its length)."""
        buf = self._template
        if self._stamp_at is not None:
            sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
            struct.pack_into('<iI', buf, self._stamp_at, sec, nsec)
        for (at, n), values in zip(self._arrays, arrays):
            if n:
                if len(values) != n:
                    raise CdrError(f'expected {n} values, got {len(values)}')
                if isinstance(values, np.ndarray):
                    buf[at:at + 8 * n] = values.astype('<f8', copy=False).tobytes()
                else:
                    struct.pack_into(f'<{n}d', buf, at, *values)
        return bytes(buf)


def header_stamp_ns(data) -> int:
    """The header stamp [ns] of a serialized message whose first field is a std_msgs/Header
    (what this project's nodes publish: little-endian CDR).

    Raises:
        CdrError: too short or not little-endian CDR.
    """
    if len(data) < 12 or data[0] != 0 or data[1] != 1:
        raise CdrError('not a little-endian CDR message')
    sec, nsec = struct.unpack_from('<iI', data, 4)
    return sec * 1_000_000_000 + nsec


def leading_stamp_ns(data) -> int | None:
    """The builtin_interfaces/Time a serialized message starts with [ns]: a std_msgs/Header's
    stamp, a rosgraph_msgs/Clock's clock. Any peer's encoding (the byte order from the
    encapsulation's low bit); None for data too short to hold one. For observers (the recorder,
    the runner) that must take whatever a graph sends; a controller uses :func:`header_stamp_ns`.
    """
    if len(data) < 12:
        return None
    endian = '<' if data[1] & 1 else '>'
    sec, nsec = struct.unpack_from(endian + 'iI', data, 4)
    return sec * 1_000_000_000 + nsec


def _align(off: int, n: int) -> int:
    return off + (-off) % n


class JointStateView:
    """A parsed sensor_msgs/JointState: stamp [ns], names, position, velocity, effort."""

    __slots__ = ('stamp_ns', 'name', 'position', 'velocity', 'effort')

    def __init__(self, stamp_ns, name, position, velocity, effort):
        self.stamp_ns = stamp_ns
        self.name = name
        self.position = position
        self.velocity = velocity
        self.effort = effort


class JointStateParser:
    """Reads serialized sensor_msgs/JointState; names are decoded only when their bytes change."""

    def __init__(self) -> None:
        self._names_raw = b''
        self._names: tuple[str, ...] = ()

    def parse(self, data) -> JointStateView:
        """Parse one message (bytes as a raw subscription gives them).

        Raises:
            CdrError: truncated, inconsistent or not little-endian CDR.
        """
        b = memoryview(data)
        if len(b) < 16 or b[0] != 0 or b[1] != 1:
            raise CdrError('not a little-endian CDR message')
        try:
            body = b[4:]
            sec, nsec, flen = struct.unpack_from('<iII', body, 0)
            off = _align(12 + flen, 4)
            start = off
            cached = self._names_raw
            if cached and body[start:start + len(cached)] == cached:
                off = start + len(cached)       # the same names as the last message
            else:
                count, = struct.unpack_from('<I', body, off)
                off += 4
                for _ in range(count):
                    off = _align(off, 4)
                    slen, = struct.unpack_from('<I', body, off)
                    off += 4 + slen
                if off > len(body):
                    raise CdrError('names run past the end of the message')
                self._names = _decode_names(body, start, count)
                self._names_raw = bytes(body[start:off])
            arrays = []
            for _ in range(3):
                off = _align(off, 4)
                n, = struct.unpack_from('<I', body, off)
                off += 4
                if n:
                    off = _align(off, 8)
                if off + 8 * n > len(body):
                    raise CdrError('array runs past the end of the message')
                arrays.append(np.frombuffer(body, dtype='<f8', count=n, offset=off))
                off += 8 * n
        except struct.error as exc:
            raise CdrError(f'truncated JointState: {exc}') from exc
        return JointStateView(sec * 1_000_000_000 + nsec, self._names, *arrays)


def _decode_names(body, off: int, count: int) -> tuple[str, ...]:
    off += 4
    out = []
    for _ in range(count):
        off = _align(off, 4)
        slen, = struct.unpack_from('<I', body, off)
        out.append(bytes(body[off + 4:off + 4 + max(0, slen - 1)]).decode('utf-8', 'replace'))
        off += 4 + slen
    return tuple(out)


def parse_float64_array(data) -> np.ndarray:
    """The ``data`` of a serialized std_msgs/Float64MultiArray (the layout is skipped).

    Raises:
        CdrError: truncated, inconsistent or not little-endian CDR.
    """
    b = memoryview(data)
    if len(b) < 12 or b[0] != 0 or b[1] != 1:
        raise CdrError('not a little-endian CDR message')
    body = b[4:]
    try:
        ndim, = struct.unpack_from('<I', body, 0)
        off = 4
        for _ in range(ndim):                  # MultiArrayDimension: label, size, stride
            slen, = struct.unpack_from('<I', body, off)
            off = _align(off + 4 + slen, 4) + 8
        off += 4                               # data_offset
        n, = struct.unpack_from('<I', body, off)
        off = _align(off + 4, 8) if n else off + 4
    except struct.error as exc:
        raise CdrError(f'truncated Float64MultiArray: {exc}') from exc
    if off + 8 * n > len(body):
        raise CdrError('data runs past the end of the message')
    return np.frombuffer(body, dtype='<f8', count=n, offset=off)
