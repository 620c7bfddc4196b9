"""The per-step messages as bytes: CDR encode and decode without rclpy's message objects.

A lock-step run sends about ten messages a step, and building a ``JointState`` object, having
rclpy convert it and serialize it costs about 25 us a message (decoding one about 20 us more),
as much as the middleware's own delivery. The graph's nodes therefore publish the bytes this
module encodes (``Publisher.publish`` takes serialized bytes) and read raw subscriptions with
its decoders: the same CDR on the wire, at a fraction of the cost (``make bench``).

Decoders return light objects shaped like the messages (``msg.header.stamp.sec``,
``msg.name``, ``msg.position``, ``msg.wrench.force.x`` ...), so every check of
:mod:`teleop_ros.validation` applies unchanged; sequences come as tuples. Bytes that are not a
complete message of the type raise :class:`WireError` (a node rejects them as
``undecodable``). Both byte orders are read; writing is little-endian (what Fast DDS writes on
x86 and ARM), with zero padding, and a decoder accepts the trailing bytes some serializers
add.

Covered types (ROS 2 CDR, XCDR1 plain): ``sensor_msgs/JointState``,
``geometry_msgs/WrenchStamped``, ``geometry_msgs/Vector3Stamped``, ``rosgraph_msgs/Clock``.
Tested against rclpy's serialize/deserialize for random messages of every shape.
"""

from __future__ import annotations

import struct
from typing import Iterable, Sequence

__all__ = ['WireError', 'Time', 'Header', 'JointStateView', 'Vector3', 'Wrench',
           'WrenchStampedView', 'Vector3StampedView', 'ClockView', 'decode_joint_state',
           'decode_wrench', 'decode_vector3_stamped', 'decode_clock', 'encode_joint_state',
           'encode_wrench', 'encode_vector3_stamped', 'encode_clock']

_LE = b'\x00\x01\x00\x00'
_U32 = {'<': struct.Struct('<I'), '>': struct.Struct('>I')}
_STAMP = {'<': struct.Struct('<iI'), '>': struct.Struct('>iI')}
_MAX_ITEMS = 1 << 20  # more names or values than any arm has: not a message of ours


class WireError(ValueError):
    """Bytes that are not a complete CDR message of the expected type."""


class Time:
    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec: int = 0, nanosec: int = 0) -> None:
        self.sec, self.nanosec = sec, nanosec


class Header:
    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp: Time, frame_id: str = '') -> None:
        self.stamp, self.frame_id = stamp, frame_id


class JointStateView:
    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')

    def __init__(self, header: Header, name: tuple, position: tuple, velocity: tuple,
                 effort: tuple) -> None:
        self.header, self.name = header, name
        self.position, self.velocity, self.effort = position, velocity, effort


class Vector3:
    __slots__ = ('x', 'y', 'z')

    def __init__(self, x: float, y: float, z: float) -> None:
        self.x, self.y, self.z = x, y, z


class Wrench:
    __slots__ = ('force', 'torque')

    def __init__(self, force: Vector3, torque: Vector3) -> None:
        self.force, self.torque = force, torque


class WrenchStampedView:
    __slots__ = ('header', 'wrench')

    def __init__(self, header: Header, wrench: Wrench) -> None:
        self.header, self.wrench = header, wrench


class Vector3StampedView:
    __slots__ = ('header', 'vector')

    def __init__(self, header: Header, vector: Vector3) -> None:
        self.header, self.vector = header, vector


class ClockView:
    __slots__ = ('clock',)

    def __init__(self, clock: Time) -> None:
        self.clock = clock


# ---- reading
def _order(data: bytes) -> str:
    if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
        raise WireError('not CDR (bad encapsulation header)')
    return '<' if data[1] == 1 else '>'


def _string(data: bytes, pos: int, end: str) -> tuple[str, int]:
    pos += -(pos - 4) % 4
    if pos + 4 > len(data):
        raise WireError('cut short in a string')
    (n,) = _U32[end].unpack_from(data, pos)
    pos += 4
    if pos + n > len(data):
        raise WireError('cut short in a string')
    raw = data[pos:pos + n]
    if n and raw[-1] == 0:
        raw = raw[:-1]
    try:
        return raw.decode(), pos + n
    except UnicodeDecodeError:
        raise WireError('a string that is not UTF-8') from None


def _header(data: bytes, end: str) -> tuple[Header, int]:
    if len(data) < 12:
        raise WireError('cut short in the header')
    sec, nsec = _STAMP[end].unpack_from(data, 4)
    frame, pos = _string(data, 12, end)
    return Header(Time(sec, nsec), frame), pos


def _count(data: bytes, pos: int, end: str) -> tuple[int, int]:
    pos += -(pos - 4) % 4
    if pos + 4 > len(data):
        raise WireError('cut short before a sequence')
    (n,) = _U32[end].unpack_from(data, pos)
    if n > _MAX_ITEMS:
        raise WireError(f'a sequence of {n} items')
    return n, pos + 4


def _fixed(data: bytes, pos: int, end: str, n: int, what: str) -> tuple[tuple, int]:
    """``n`` doubles from ``pos`` (aligned to 8)."""
    pos += -(pos - 4) % 8
    if pos + 8 * n > len(data):
        raise WireError(f'cut short in {what}')
    return struct.unpack_from(f'{end}{n}d', data, pos), pos + 8 * n


def _doubles(data: bytes, pos: int, end: str) -> tuple[tuple, int]:
    n, pos = _count(data, pos, end)
    return _fixed(data, pos, end, n, 'a sequence of numbers') if n else ((), pos)


def decode_joint_state(data: bytes) -> JointStateView:
    end = _order(data)
    header, pos = _header(data, end)
    n, pos = _count(data, pos, end)
    names = []
    for _ in range(n):
        s, pos = _string(data, pos, end)
        names.append(s)
    position, pos = _doubles(data, pos, end)
    velocity, pos = _doubles(data, pos, end)
    effort, pos = _doubles(data, pos, end)
    return JointStateView(header, tuple(names), position, velocity, effort)


def decode_wrench(data: bytes) -> WrenchStampedView:
    end = _order(data)
    header, pos = _header(data, end)
    v, _ = _fixed(data, pos, end, 6, 'a vector')
    return WrenchStampedView(header, Wrench(Vector3(*v[:3]), Vector3(*v[3:])))


def decode_vector3_stamped(data: bytes) -> Vector3StampedView:
    end = _order(data)
    header, pos = _header(data, end)
    v, _ = _fixed(data, pos, end, 3, 'a vector')
    return Vector3StampedView(header, Vector3(*v))


def decode_clock(data: bytes) -> ClockView:
    end = _order(data)
    if len(data) < 12:
        raise WireError('cut short in the clock')
    return ClockView(Time(*_STAMP[end].unpack_from(data, 4)))


# ---- writing (little-endian)
def _pad(buf: bytearray, align: int) -> None:
    buf.extend(b'\x00' * (-(len(buf) - 4) % align))


def _put_string(buf: bytearray, s: str) -> None:
    raw = s.encode() + b'\x00'
    _pad(buf, 4)
    buf.extend(struct.pack('<I', len(raw)))
    buf.extend(raw)


_PREFIX: dict[tuple[str, tuple[str, ...]], bytes] = {}


def _prefix(frame_id: str, names: tuple[str, ...]) -> bytes:
    """Everything after the stamp up to the name sequence's end (cached: the same per topic)."""
    key = (frame_id, names)
    pre = _PREFIX.get(key)
    if pre is None:
        buf = bytearray(_LE + bytes(8))
        _put_string(buf, frame_id)
        _pad(buf, 4)
        buf.extend(struct.pack('<I', len(names)))
        for s in names:
            _put_string(buf, s)
        pre = bytes(buf[12:])
        if len(_PREFIX) < 1024:
            _PREFIX[key] = pre
    return pre


def _put_doubles(buf: bytearray, values: Sequence[float]) -> None:
    _pad(buf, 4)
    n = len(values)
    buf.extend(struct.pack('<I', n))
    if n:
        _pad(buf, 8)
        buf.extend(struct.pack(f'<{n}d', *values))


def encode_joint_state(names: Iterable[str], sec: int, nanosec: int,
                       position: Sequence[float] = (), velocity: Sequence[float] = (),
                       effort: Sequence[float] = (), frame_id: str = '') -> bytes:
    buf = bytearray(_LE)
    buf.extend(_STAMP['<'].pack(sec, nanosec))
    buf.extend(_prefix(frame_id, tuple(names)))
    _put_doubles(buf, position)
    _put_doubles(buf, velocity)
    _put_doubles(buf, effort)
    return bytes(buf)


def _stamped(frame_id: str, sec: int, nanosec: int, values: Sequence[float]) -> bytes:
    buf = bytearray(_LE)
    buf.extend(_STAMP['<'].pack(sec, nanosec))
    _put_string(buf, frame_id)
    _pad(buf, 8)
    buf.extend(struct.pack(f'<{len(values)}d', *values))
    return bytes(buf)


def encode_wrench(frame_id: str, sec: int, nanosec: int, force: Sequence[float],
                  torque: Sequence[float] = (0.0, 0.0, 0.0)) -> bytes:
    """``force`` [N] of 2 (planar: z = 0) or 3 values, ``torque`` [N m]."""
    f = tuple(force) + (0.0,) * (3 - len(force))
    return _stamped(frame_id, sec, nanosec, (*f, *torque))


def encode_vector3_stamped(frame_id: str, sec: int, nanosec: int, x: float, y: float,
                           z: float) -> bytes:
    return _stamped(frame_id, sec, nanosec, (x, y, z))


def encode_clock(sec: int, nanosec: int) -> bytes:
    return _LE + _STAMP['<'].pack(sec, nanosec)
