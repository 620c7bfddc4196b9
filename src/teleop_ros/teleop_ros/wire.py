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

A JointState's layout (where its numbers lie) depends only on its length, byte order, frame id,
names and counts, which a topic's messages share: the encoder keeps one Struct per shape, and
the decoder learns the layout from a message it parses in full and reads later messages of
that shape with one unpack, after checking those bytes and counts are the same (so it reads
exactly what a full parse reads; a test holds it to rclpy's reading).

Covered types (ROS 2 CDR, XCDR1 plain): ``sensor_msgs/JointState``,
``geometry_msgs/WrenchStamped``, ``geometry_msgs/Vector3Stamped``,
``geometry_msgs/PoseStamped``, ``geometry_msgs/TwistStamped``, ``rosgraph_msgs/Clock``.
Tested against rclpy's serialize/deserialize for random messages of every shape.
"""

from __future__ import annotations

import struct
from typing import Iterable, Sequence

__all__ = ['WireError', 'Time', 'Header', 'JointStateView', 'Vector3', 'Wrench',
           'WrenchStampedView', 'Vector3StampedView', 'Quaternion', 'Pose', 'PoseStampedView',
           'Twist', 'TwistStampedView', 'ClockView', 'decode_joint_state', 'decode_wrench',
           'decode_vector3_stamped', 'decode_pose_stamped', 'decode_twist_stamped',
           'decode_clock', 'encode_joint_state', 'encode_wrench', 'encode_vector3_stamped',
           'encode_pose_stamped', 'encode_twist_stamped', 'encode_clock']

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


class Quaternion:
    __slots__ = ('x', 'y', 'z', 'w')

    def __init__(self, x: float, y: float, z: float, w: float) -> None:
        self.x, self.y, self.z, self.w = x, y, z, w


class Pose:
    __slots__ = ('position', 'orientation')

    def __init__(self, position: Vector3, orientation: Quaternion) -> None:
        self.position, self.orientation = position, orientation


class PoseStampedView:
    __slots__ = ('header', 'pose')

    def __init__(self, header: Header, pose: Pose) -> None:
        self.header, self.pose = header, pose


class Twist:
    __slots__ = ('linear', 'angular')

    def __init__(self, linear: Vector3, angular: Vector3) -> None:
        self.linear, self.angular = linear, angular


class TwistStampedView:
    __slots__ = ('header', 'twist')

    def __init__(self, header: Header, twist: Twist) -> None:
        self.header, self.twist = header, twist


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


def _sequences(order: str, pos: int, counts: tuple[int, int, int]) -> struct.Struct:
    """One Struct for a JointState's three number sequences from offset ``pos`` on: each a
    count (aligned to 4) and its doubles (aligned to 8), as :func:`_count`, :func:`_fixed`
    and :func:`_put_doubles` lay them out."""
    fmt = [order]
    for n in counts:
        pad = -(pos - 4) % 4
        fmt.append(f'{pad}xI')
        pos += pad + 4
        if n:
            pad = -(pos - 4) % 8
            fmt.append(f'{pad}x{n}d')
            pos += pad + 8 * n
    return struct.Struct(''.join(fmt))


class _Layout:
    """Where a JointState's parts lie, learnt from one full decode: a message of the same
    length whose encapsulation, frame id and names are the same bytes, and whose three counts
    read the same, has its numbers at the same offsets (the parse is a function of those
    bytes), so one precompiled unpack reads them."""

    __slots__ = ('encap', 'names_bytes', 'names_end', 'frame', 'names', 'tail', 'counts',
                 'order')

    def __init__(self, data: bytes, order: str, frame: str, names: tuple, names_end: int,
                 counts: tuple[int, int, int]) -> None:
        self.encap, self.order = bytes(data[:4]), order
        self.names_bytes, self.names_end = bytes(data[12:names_end]), names_end
        self.frame, self.names, self.counts = frame, names, counts
        self.tail = _sequences(order, names_end, counts)

    def read(self, data: bytes) -> JointStateView | None:
        if not (data.startswith(self.encap) and data.startswith(self.names_bytes, 12)):
            return None
        v = self.tail.unpack_from(data, self.names_end)
        n1, n2, n3 = self.counts
        if v[0] != n1 or v[1 + n1] != n2 or v[2 + n1 + n2] != n3:
            return None
        sec, nsec = _STAMP[self.order].unpack_from(data, 4)
        return JointStateView(Header(Time(sec, nsec), self.frame), self.names,
                              v[1:1 + n1], v[2 + n1:2 + n1 + n2], v[3 + n1 + n2:])


#: learnt layouts by message length (bounded: bytes from a fuzzer must not grow it)
_JS_LAYOUTS: dict[int, list[_Layout]] = {}
_MAX_LAYOUTS = 64


def decode_joint_state(data: bytes) -> JointStateView:
    """A JointState, read with a layout learnt from an earlier message of the same shape
    (:class:`_Layout`; a node's messages all have one) or else parsed in full."""
    fast = type(data) is bytes  # what a raw subscription gives (startswith is a bytes method)
    for layout in _JS_LAYOUTS.get(len(data), ()) if fast else ():
        msg = layout.read(data)
        if msg is not None:
            return msg
    end = _order(data)
    header, pos = _header(data, end)
    n, pos = _count(data, pos, end)
    names = []
    for _ in range(n):
        s, pos = _string(data, pos, end)
        names.append(s)
    names_end = pos
    position, pos = _doubles(data, pos, end)
    velocity, pos = _doubles(data, pos, end)
    effort, pos = _doubles(data, pos, end)
    view = JointStateView(header, tuple(names), position, velocity, effort)
    if not fast:
        return view
    if sum(len(v) for v in _JS_LAYOUTS.values()) >= _MAX_LAYOUTS:
        _JS_LAYOUTS.clear()
    _JS_LAYOUTS.setdefault(len(data), []).append(
        _Layout(data, end, header.frame_id, view.name, names_end,
                (len(position), len(velocity), len(effort))))
    return view


#: learnt layouts of a header and n doubles (a wrench: 6, a Vector3Stamped: 3), by (n, length):
#: (the encapsulation's bytes, the frame id's bytes, the frame id, a Struct of stamp and numbers)
_FIXED_LAYOUTS: dict[tuple[int, int], tuple[bytes, bytes, str, struct.Struct]] = {}


def _stamped_values(data: bytes, n: int, what: str) -> tuple[Header, tuple]:
    """A header and ``n`` doubles. A message with the encapsulation and frame id bytes of an
    earlier one of the same length has its numbers at the same offsets: one unpack reads it
    (what the full parse would read). Any other is parsed in full, and its layout learnt."""
    fast = type(data) is bytes
    layout = _FIXED_LAYOUTS.get((n, len(data))) if fast else None
    if layout is not None and data.startswith(layout[0]) and data.startswith(layout[1], 12):
        v = layout[3].unpack_from(data)
        return Header(Time(v[0], v[1]), layout[2]), v[2:]
    end = _order(data)
    header, pos = _header(data, end)
    v, stop = _fixed(data, pos, end, n, what)
    if fast:
        if len(_FIXED_LAYOUTS) >= _MAX_LAYOUTS:
            _FIXED_LAYOUTS.clear()
        skip = stop - 8 * n - 12  # from the stamp's end to the numbers
        _FIXED_LAYOUTS[(n, len(data))] = (bytes(data[:4]), bytes(data[12:pos]), header.frame_id,
                                         struct.Struct(f'{end}4xiI{skip}x{n}d'))
    return header, v


def decode_wrench(data: bytes) -> WrenchStampedView:
    header, v = _stamped_values(data, 6, 'a vector')
    return WrenchStampedView(header, Wrench(Vector3(*v[:3]), Vector3(*v[3:])))


def decode_vector3_stamped(data: bytes) -> Vector3StampedView:
    header, v = _stamped_values(data, 3, 'a vector')
    return Vector3StampedView(header, Vector3(*v))


def decode_pose_stamped(data: bytes) -> PoseStampedView:
    """A PoseStamped: a header, then the position (3 doubles) and orientation (x, y, z, w)."""
    header, v = _stamped_values(data, 7, 'a pose')
    return PoseStampedView(header, Pose(Vector3(*v[:3]), Quaternion(*v[3:])))


def decode_twist_stamped(data: bytes) -> TwistStampedView:
    """A TwistStamped: a header, then the linear and the angular velocity (3 doubles each)."""
    header, v = _stamped_values(data, 6, 'a twist')
    return TwistStampedView(header, Twist(Vector3(*v[:3]), Vector3(*v[3:])))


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


#: (frame id, names, the three counts) -> (the bytes to the names' end, the rest's Struct)
_JS_WRITERS: dict[tuple, tuple[bytes, struct.Struct]] = {}


def _writer(frame_id: str, names: tuple[str, ...], counts: tuple[int, int, int]
            ) -> tuple[bytes, struct.Struct]:
    """The layout of a JointState of this shape: its bytes from the stamp's end to the names'
    end, and one Struct for the three sequences (:func:`_sequences`)."""
    key = (frame_id, names, counts)
    w = _JS_WRITERS.get(key)
    if w is None:
        pre = _prefix(frame_id, names)
        w = (pre, _sequences('<', 12 + len(pre), counts))
        if len(_JS_WRITERS) < 1024:
            _JS_WRITERS[key] = w
    return w


def encode_joint_state(names: Iterable[str], sec: int, nanosec: int,
                       position: Sequence[float] = (), velocity: Sequence[float] = (),
                       effort: Sequence[float] = (), frame_id: str = '') -> bytes:
    n1, n2, n3 = len(position), len(velocity), len(effort)
    pre, tail = _writer(frame_id, tuple(names), (n1, n2, n3))
    return b''.join((_LE, _STAMP['<'].pack(sec, nanosec), pre,
                     tail.pack(n1, *position, n2, *velocity, n3, *effort)))


#: (frame id, count) -> one Struct for a header and that many doubles (the frame id's bytes and
#: padding packed as one string)
_STAMPED_WRITERS: dict[tuple[str, int], tuple[bytes, struct.Struct]] = {}


def _stamped(frame_id: str, sec: int, nanosec: int, values: Sequence[float]) -> bytes:
    key = (frame_id, len(values))
    w = _STAMPED_WRITERS.get(key)
    if w is None:
        buf = bytearray(_LE + bytes(8))
        _put_string(buf, frame_id)
        _pad(buf, 8)
        pre = bytes(buf[12:])
        w = (pre, struct.Struct(f'<4siI{len(pre)}s{len(values)}d'))
        if len(_STAMPED_WRITERS) < 1024:
            _STAMPED_WRITERS[key] = w
    return w[1].pack(_LE, sec, nanosec, w[0], *values)


def encode_wrench(frame_id: str, sec: int, nanosec: int, force: Sequence[float],
                  torque: Sequence[float] = (0.0, 0.0, 0.0)) -> bytes:
    """``force`` [N] of 2 (planar: z = 0) or 3 values, ``torque`` [N m]."""
    f = tuple(force) + (0.0,) * (3 - len(force))
    return _stamped(frame_id, sec, nanosec, (*f, *torque))


def encode_vector3_stamped(frame_id: str, sec: int, nanosec: int, x: float, y: float,
                           z: float) -> bytes:
    return _stamped(frame_id, sec, nanosec, (x, y, z))


def encode_pose_stamped(frame_id: str, sec: int, nanosec: int, position: Sequence[float],
                        orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0)) -> bytes:
    """geometry_msgs/PoseStamped: ``position`` [m] of 2 (planar: z = 0) or 3 values,
    ``orientation`` a quaternion (x, y, z, w)."""
    p = tuple(position) + (0.0,) * (3 - len(position))
    return _stamped(frame_id, sec, nanosec, (*p, *orientation))


def encode_twist_stamped(frame_id: str, sec: int, nanosec: int, linear: Sequence[float],
                         angular: Sequence[float] = (0.0, 0.0, 0.0)) -> bytes:
    """geometry_msgs/TwistStamped: ``linear`` [m/s] of 2 (planar: z = 0) or 3 values,
    ``angular`` [rad/s]."""
    v = tuple(linear) + (0.0,) * (3 - len(linear))
    return _stamped(frame_id, sec, nanosec, (*v, *angular))


def encode_clock(sec: int, nanosec: int) -> bytes:
    return _LE + _STAMP['<'].pack(sec, nanosec)
