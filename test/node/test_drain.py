"""teleop_ros.drain: subscriptions the executor never takes from, read in batches; every
message arrives, each topic in order, the batch in receive order, with the middleware's
receive time; destroying the drain takes what is waiting."""

from __future__ import annotations

import time

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from teleop_ros.drain import Drain
from teleop_ros.qos import OBSERVER
from teleop_ros.runner import make_executor
from teleop_ros.wire import decode_joint_state, encode_joint_state

N = 200


def _spin_until(executor, cond, timeout=30.0):
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, 'timed out'
        executor.spin_once(timeout_sec=0.01)


def _state(i: int) -> bytes:
    return encode_joint_state(['a'], i, 0, [float(i)], [0.0], [0.0])


def test_every_message_in_order_with_its_receive_time(ctx):
    pub_node, obs = Node('drain_pub', context=ctx), Node('drain_obs', context=ctx)
    got: list[tuple[str, int, int]] = []
    called_at: list[int] = []

    def on_state(data, ns):
        got.append(('state', decode_joint_state(data).header.stamp.sec, ns))
        called_at.append(time.time_ns())

    def on_array(data, ns):
        from rclpy.serialization import deserialize_message
        got.append(('array', int(deserialize_message(data, Float64MultiArray).data[0]), ns))
        called_at.append(time.time_ns())

    drain = Drain(obs)
    sub = drain.subscribe(JointState, 'drained/state', OBSERVER, on_state)
    drain.subscribe(Float64MultiArray, 'drained/array', OBSERVER, on_array)
    assert not list(obs.subscriptions), 'the executor must not see a drained subscription'
    assert sub.topic_name == '/drained/state'
    p1 = pub_node.create_publisher(JointState, 'drained/state', OBSERVER)
    p2 = pub_node.create_publisher(Float64MultiArray, 'drained/array', OBSERVER)
    ex = make_executor(ctx)
    ex.add_node(obs)
    ex.add_node(pub_node)
    _spin_until(ex, lambda: p1.get_subscription_count() == 1 and p2.get_subscription_count()
                == 1 and sub.get_publisher_count() == 1)
    sent_from = time.time_ns()
    for i in range(N):
        p1.publish(_state(i))
        p2.publish(Float64MultiArray(data=[float(i)]))
    _spin_until(ex, lambda: len(got) == 2 * N)
    assert [v for k, v, _ in got if k == 'state'] == list(range(N))
    assert [v for k, v, _ in got if k == 'array'] == list(range(N))
    times = [ns for _, _, ns in got]
    assert times == sorted(times)
    # the middleware's receive time, on the system clock: after the first publish, before the
    # callback ran
    assert all(sent_from <= ns <= at for ns, at in zip(times, called_at))
    assert drain.taken == 2 * N
    ex.shutdown()
    drain.destroy()
    assert sub.get_publisher_count() == 0
    obs.destroy_node()
    pub_node.destroy_node()


def test_destroy_takes_what_is_waiting(ctx):
    pub_node, obs = Node('drain_pub2', context=ctx), Node('drain_obs2', context=ctx)
    got: list[int] = []
    drain = Drain(obs, period_s=3600.0)  # its timer never fires in this test
    drain.subscribe(JointState, 'drained/late', OBSERVER,
                    lambda data, ns: got.append(decode_joint_state(data).header.stamp.sec))
    # a plain subscriber on the same topic says when everything has arrived here
    seen: list[bytes] = []
    pub_node.create_subscription(JointState, 'drained/late', seen.append, OBSERVER, raw=True)
    pub = pub_node.create_publisher(JointState, 'drained/late', OBSERVER)
    ex = make_executor(ctx)
    ex.add_node(obs)
    ex.add_node(pub_node)
    _spin_until(ex, lambda: pub.get_subscription_count() == 2)
    for i in range(N):
        pub.publish(_state(i))
    _spin_until(ex, lambda: len(seen) == N)
    assert got == []  # nothing is taken before a drain
    ex.shutdown()
    drain.destroy()
    assert got == list(range(N))
    obs.destroy_node()
    pub_node.destroy_node()


def test_a_drain_after_an_external_shutdown_takes_nothing_and_raises_nothing(ctx):
    import rclpy
    obs = Node('drain_obs3', context=ctx)
    drain = Drain(obs)
    drain.subscribe(JointState, 'drained/gone', OBSERVER, lambda data, ns: None)
    rclpy.shutdown(context=ctx)
    assert drain.drain() == 0
    drain.destroy()
    obs.destroy_node()
