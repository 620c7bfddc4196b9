"""One hop through a relay: publish -> relay -> receive, ping-pong style (no queueing).

    python bench/relay_hop.py bare        # a bare rclpy relay: republish on arrival
    python bench/relay_hop.py ping N      # prints one JSON line of one-way latencies [s]
Run `ping` against either the bare relay or delay_channel's relay (zero delay, lock-step).
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from teleop_ros.conversions import to_stamp
from teleop_ros.qos import LOCKSTEP
from teleop_ros.runner import make_executor

IN, OUT = 'master/joint_states', 'channel/to_slave/joint_states'


def main() -> int:
    role = sys.argv[1]
    rclpy.init()
    node = Node(f'hop_{role}')
    ex = make_executor()
    ex.add_node(node)
    if role == 'bare':
        pub = node.create_publisher(JointState, OUT, LOCKSTEP)
        node.create_subscription(JointState, IN, pub.publish, LOCKSTEP)
        try:
            while rclpy.ok():
                ex.spin_once(timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
        return 0
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
    pub = node.create_publisher(JointState, IN, LOCKSTEP)
    lat: list[float] = []
    sent = [0.0, 0]

    def send() -> None:
        k = sent[1]
        msg = JointState(name=['master_joint1', 'master_joint2'], position=[0.1, 0.2], velocity=[0.0, 0.0],
                         effort=[0.0, 0.0])
        msg.header.stamp = to_stamp(k * 1e-3)
        sent[0] = time.perf_counter()
        sent[1] = k + 1
        pub.publish(msg)

    def on_out(_m: JointState) -> None:
        lat.append(time.perf_counter() - sent[0])
        if len(lat) < count:
            send()

    node.create_subscription(JointState, OUT, on_out, LOCKSTEP)
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() < 1 or node.count_publishers(OUT) < 1:
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(json.dumps({'error': 'no relay'}))
            return 1
    for _ in range(20):
        ex.spin_once(timeout_sec=0.01)
    send()
    while len(lat) < count:
        ex.spin_once(timeout_sec=1.0)
    lat = lat[100:]  # warm-up
    lat.sort()
    print(json.dumps({'median_s': statistics.median(lat), 'p99_s': lat[int(0.99 * len(lat))]}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
