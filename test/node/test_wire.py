"""teleop_ros.wire against rclpy: every encoded message deserializes to what was encoded, and
every serialized message decodes to its fields, for random messages of every shape; bytes
that are not a complete message raise WireError."""

from __future__ import annotations

import random

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from teleop_ros import wire

RNG = random.Random(7)


def _name() -> str:
    return ''.join(RNG.choice('abcdeé/_1') for _ in range(RNG.randrange(0, 9)))


def _values(n: int) -> list[float]:
    return [RNG.choice([RNG.uniform(-1e3, 1e3), 0.0, -0.0, 1e-310, float('inf')]) for _ in range(n)]


def _random_joint_state() -> JointState:
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = RNG.randrange(-2**31, 2**31), RNG.randrange(2**32)
    m.header.frame_id = _name()
    m.name = [_name() for _ in range(RNG.randrange(0, 8))]
    m.position, m.velocity, m.effort = (_values(RNG.randrange(0, 8)) for _ in range(3))
    return m


def test_joint_state_both_ways():
    for _ in range(300):
        _joint_state_both_ways(_random_joint_state())


def _joint_state_both_ways(m: JointState) -> None:
    v = wire.decode_joint_state(serialize_message(m))
    assert (v.header.stamp.sec, v.header.stamp.nanosec, v.header.frame_id) == \
        (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id)
    assert list(v.name) == list(m.name)
    for f in ('position', 'velocity', 'effort'):
        assert [x.hex() for x in getattr(v, f)] == [float(x).hex() for x in getattr(m, f)]
    data = wire.encode_joint_state(m.name, m.header.stamp.sec, m.header.stamp.nanosec,
                                   m.position, m.velocity, m.effort, m.header.frame_id)
    back = deserialize_message(data, JointState)
    assert back == m
    assert wire.decode_joint_state(data).name == tuple(m.name)


def test_a_learnt_layout_reads_what_a_full_parse_reads(monkeypatch):
    """After one message of a shape, the next of that shape is read with the learnt layout
    (no parse of its header or names), equal to rclpy's reading; a message of the same length
    with other names, or other counts, is not taken for it."""
    base = _random_joint_state()
    base.name, base.position, base.velocity, base.effort = ['j1', 'j2'], [1.0, 2.0], [3.0, 4.0], []
    wire.decode_joint_state(serialize_message(base))  # learnt, as rclpy writes it
    wire.decode_joint_state(wire.encode_joint_state(base.name, 0, 0, base.position,
                                                    base.velocity, base.effort,
                                                    base.header.frame_id))  # and as we do
    same = [JointState() for _ in range(50)]
    for m in same:
        m.header.stamp.sec, m.header.stamp.nanosec = RNG.randrange(2**31), RNG.randrange(10**9)
        m.header.frame_id = base.header.frame_id
        m.name, m.position, m.velocity = base.name, _values(2), _values(2)
    others = []
    for names, counts in ((['j1', 'j3'], (2, 2, 0)), (['j1', 'j2'], (2, 0, 2)),
                          (['j1', 'j2'], (0, 2, 2))):
        m = JointState()
        m.header.frame_id = base.header.frame_id
        m.name = names
        m.position, m.velocity, m.effort = (_values(n) for n in counts)
        assert len(serialize_message(m)) == len(serialize_message(base))
        others.append(m)
    with monkeypatch.context() as mp:  # the learnt layout alone: no full parse
        mp.setattr(wire, '_header', None)
        for m in same:
            _joint_state_both_ways(m)
    for m in others:  # the same length, another layout: parsed in full, read right
        _joint_state_both_ways(m)
    for m in same + others:  # every layout now learnt: each read as its own
        _joint_state_both_ways(m)


def test_stamped_vectors_and_clock():
    for _ in range(100):
        _stamped_vectors_and_clock()


def _stamped_vectors_and_clock() -> None:
    w = WrenchStamped()
    w.header.stamp.sec, w.header.stamp.nanosec = RNG.randrange(2**31), RNG.randrange(10**9)
    w.header.frame_id = _name()
    f, t = _values(3), _values(3)
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = f
    w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = t
    v = wire.decode_wrench(serialize_message(w))
    assert (v.wrench.force.x, v.wrench.force.y, v.wrench.force.z) == tuple(f)
    assert (v.wrench.torque.x, v.wrench.torque.y, v.wrench.torque.z) == tuple(t)
    assert v.header.frame_id == w.header.frame_id
    assert deserialize_message(wire.encode_wrench(w.header.frame_id, w.header.stamp.sec,
                                                  w.header.stamp.nanosec, f, t), WrenchStamped) == w
    s = Vector3Stamped()
    s.header = w.header
    s.vector.x, s.vector.y, s.vector.z = f
    d = wire.decode_vector3_stamped(serialize_message(s))
    assert (d.vector.x, d.vector.y, d.vector.z) == tuple(f)
    assert deserialize_message(wire.encode_vector3_stamped(s.header.frame_id, s.header.stamp.sec,
                                                           s.header.stamp.nanosec, *f),
                               Vector3Stamped) == s
    c = Clock()
    c.clock = w.header.stamp
    assert deserialize_message(wire.encode_clock(c.clock.sec, c.clock.nanosec), Clock) == c
    assert wire.decode_clock(serialize_message(c)).clock.nanosec == c.clock.nanosec


def test_pose_and_twist_both_ways():
    """PoseStamped and TwistStamped (plant_sim's tips in a task-space run): what we encode
    deserializes with rclpy to the message (rclpy's own bytes differ in their padding, which
    it does not zero), and rclpy's bytes decode to its fields bit for bit; a planar arm's 2
    values get z = 0; the same length and frame id as a wrench's does
    not confuse the learnt layouts (a twist is a header and 6 doubles too)."""
    for _ in range(100):
        m = PoseStamped()
        m.header.stamp.sec, m.header.stamp.nanosec = RNG.randrange(2**31), RNG.randrange(10**9)
        m.header.frame_id = _name()
        p, o = _values(3), _values(4)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = p
        m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, \
            m.pose.orientation.w = o
        data = wire.encode_pose_stamped(m.header.frame_id, m.header.stamp.sec,
                                        m.header.stamp.nanosec, p, o)
        assert deserialize_message(data, PoseStamped) == m
        v = wire.decode_pose_stamped(serialize_message(m))
        assert (v.header.stamp.sec, v.header.stamp.nanosec, v.header.frame_id) == \
            (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id)
        got = (v.pose.position.x, v.pose.position.y, v.pose.position.z, v.pose.orientation.x,
               v.pose.orientation.y, v.pose.orientation.z, v.pose.orientation.w)
        assert [x.hex() for x in got] == [float(x).hex() for x in (*p, *o)]

        t = TwistStamped()
        t.header = m.header
        lin, ang = _values(3), _values(3)
        t.twist.linear.x, t.twist.linear.y, t.twist.linear.z = lin
        t.twist.angular.x, t.twist.angular.y, t.twist.angular.z = ang
        data = wire.encode_twist_stamped(t.header.frame_id, t.header.stamp.sec,
                                         t.header.stamp.nanosec, lin, ang)
        assert deserialize_message(data, TwistStamped) == t
        for decoded in (wire.decode_twist_stamped(serialize_message(t)),
                        wire.decode_twist_stamped(data)):
            got = (decoded.twist.linear.x, decoded.twist.linear.y, decoded.twist.linear.z,
                   decoded.twist.angular.x, decoded.twist.angular.y, decoded.twist.angular.z)
            assert [x.hex() for x in got] == [float(x).hex() for x in (*lin, *ang)]
            assert decoded.header.frame_id == t.header.frame_id
        # a wrench of the same frame id and length reads as a wrench
        w = wire.decode_wrench(wire.encode_wrench(t.header.frame_id, 1, 2, ang, lin))
        assert (w.wrench.force.x, w.wrench.torque.z) == (ang[0], lin[2])
    planar = deserialize_message(wire.encode_pose_stamped('slave/base', 3, 4, (1.5, -2.0),
                                                          (0.0, 0.0, 0.6, 0.8)), PoseStamped)
    assert (planar.pose.position.x, planar.pose.position.y, planar.pose.position.z,
            planar.pose.orientation.w) == (1.5, -2.0, 0.0, 0.8)
    twist = deserialize_message(wire.encode_twist_stamped('slave/base', 3, 4, (0.25, 0.5)),
                                TwistStamped)
    assert (twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z,
            twist.twist.angular.z) == (0.25, 0.5, 0.0, 0.0)


def test_a_learnt_wrench_layout_reads_what_a_full_parse_reads(monkeypatch):
    """After one wrench (or Vector3Stamped) of a length and frame id, the next ones are read
    with the learnt layout (no parse of the header), equal to rclpy's reading; one of the same
    length with another frame id is parsed in full and read right."""
    def wrench(frame: str) -> WrenchStamped:
        w = WrenchStamped()
        w.header.stamp.sec, w.header.stamp.nanosec = RNG.randrange(2**31), RNG.randrange(10**9)
        w.header.frame_id = frame
        (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z, w.wrench.torque.x,
         w.wrench.torque.y, w.wrench.torque.z) = _values(6)
        return w

    def check(w: WrenchStamped, data: bytes) -> None:
        v = wire.decode_wrench(data)
        assert (v.header.stamp.sec, v.header.stamp.nanosec, v.header.frame_id) == \
            (w.header.stamp.sec, w.header.stamp.nanosec, w.header.frame_id)
        got = (v.wrench.force.x, v.wrench.force.y, v.wrench.force.z, v.wrench.torque.x,
               v.wrench.torque.y, v.wrench.torque.z)
        want = (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z, w.wrench.torque.x,
                w.wrench.torque.y, w.wrench.torque.z)
        assert [x.hex() for x in got] == [x.hex() for x in want]

    first = wrench('master/tip')
    check(first, serialize_message(first))  # learnt
    with monkeypatch.context() as mp:  # the learnt layout alone: no full parse
        mp.setattr(wire, '_header', None)
        for _ in range(50):
            w = wrench('master/tip')
            check(w, serialize_message(w))
            check(w, wire.encode_wrench('master/tip', w.header.stamp.sec,
                                        w.header.stamp.nanosec,
                                        (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z),
                                        (w.wrench.torque.x, w.wrench.torque.y,
                                         w.wrench.torque.z)))
    other = wrench('slave_/tip')  # the same length, another frame id
    assert len(serialize_message(other)) == len(serialize_message(first))
    check(other, serialize_message(other))
    s = Vector3Stamped()  # three numbers: a layout of its own at any length
    s.header.frame_id = 'master/tip'
    s.vector.x, s.vector.y, s.vector.z = 1.5, -2.0, 3.25
    d = wire.decode_vector3_stamped(serialize_message(s))
    assert (d.header.frame_id, d.vector.x, d.vector.y, d.vector.z) == ('master/tip', 1.5, -2.0,
                                                                       3.25)


def test_big_endian_and_trailing_bytes():
    """A big-endian message (encapsulation 0x0000) decodes; trailing bytes are ignored."""
    import struct
    data = (b'\x00\x00\x00\x00' + struct.pack('>iI', 3, 5) + struct.pack('>I', 1) + b'\x00'
            + b'\x00' * 3 + struct.pack('>I', 1) + struct.pack('>I', 2) + b'j\x00' + b'\x00' * 2
            + struct.pack('>I', 1) + struct.pack('>d', 1.5)
            + struct.pack('>I', 0) + struct.pack('>I', 0) + b'\xff\xff')
    v = wire.decode_joint_state(data)
    assert (v.header.stamp.sec, v.name, v.position, v.velocity) == (3, ('j',), (1.5,), ())


@pytest.mark.parametrize('data', [b'', b'\x00\x01', b'\x01\x01\x00\x00' + bytes(40),
                                  b'\x00\x01\x00\x00\xff\xff\xff\x7f' * 3,
                                  b'\x00\x01\x00\x00' + bytes(8) + b'\xff\xff\xff\xff'])
def test_junk_raises_wire_error(data):
    for decode in (wire.decode_joint_state, wire.decode_wrench, wire.decode_vector3_stamped,
                   wire.decode_pose_stamped, wire.decode_twist_stamped):
        with pytest.raises(wire.WireError):
            decode(data)


def test_every_cut_of_a_message_raises_wire_error():
    m = _random_joint_state()
    m.name, m.position, m.velocity, m.effort = ['a', 'bc'], [1.0, 2.0], [3.0, 4.0], [5.0, 6.0]
    data = serialize_message(m)
    full = len(wire.encode_joint_state(m.name, 0, 0, m.position, m.velocity, m.effort,
                                       m.header.frame_id))
    for cut in range(full):
        with pytest.raises(wire.WireError):
            wire.decode_joint_state(data[:cut])


def test_a_lockstep_input_carries_the_joint_state_and_the_wrench_of_its_step():
    """teleop_ros.lockstep_input: the state part re-serialized is plant_sim's joint_states
    message byte for byte, the wrench part reads as its wrench message does; a message whose
    last entries are not the wrench's is rejected, by reason."""
    from teleop_ros import lockstep_input as li
    from teleop_ros.conversions import joint_state_bytes, wrench_bytes

    class Guard:
        def __init__(self):
            self.rejected = []

        def reject(self, topic, reason, detail):
            self.rejected.append(reason)

    for n, force in ((2, (1.5, -2.25)), (7, (0.1, 1e-300, -3.0))):
        names = [f'j{i}' for i in range(n)]
        q, qd, tau = _values(n), _values(n), _values(n)
        t = RNG.uniform(0, 100)
        sec, nsec = divmod(int(round(t * 1e9)), 1_000_000_000)
        data = li.input_bytes(names, 'master/tool', sec, nsec, q, qd, tau, force)
        g = Guard()
        state, wrench = li.split(g, 't', wire.decode_joint_state(data))
        assert li.state_bytes(state) == joint_state_bytes(names, t, q, qd, tau)
        ref = wire.decode_wrench(wrench_bytes('master/tool', t, force))
        for part in ('force', 'torque'):
            a, b = getattr(wrench.wrench, part), getattr(ref.wrench, part)
            assert (a.x, a.y, a.z) == (b.x, b.y, b.z)
        assert wrench.header.frame_id == 'master/tool' and not g.rejected
        # the layout
        bad_names = wire.encode_joint_state([*names, 'wrench/x', 'wrench/z', 'wrench/y'], sec,
                                            nsec, [0.0] * (n + 3), [0.0] * (n + 3),
                                            [0.0] * (n + 3))
        short = wire.encode_joint_state([*names, *li.WRENCH_NAMES], sec, nsec,
                                        [0.0] * (n + 3), [0.0] * (n + 3), [0.0] * 2)
        plain = joint_state_bytes(names, t, q, qd, tau)
        for data, reason in ((bad_names, 'joint_names'), (short, 'joint_count'),
                             (plain, 'joint_names')):
            assert li.split(g, 't', wire.decode_joint_state(data)) is None
            assert g.rejected[-1] == reason
