"""The bare rclpy limit: a two-process publish/answer round trip with nothing else.

    python bench/pingpong.py echo &      python bench/pingpong.py ping N
Prints one JSON line: median and p99 round trip [s] and round trips per second.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from teleop_ros.qos import LOCKSTEP
from teleop_ros.runner import make_executor


def main() -> int:
    role = sys.argv[1]
    rclpy.init()
    node = Node(f'pingpong_{role}')
    ex = make_executor()
    ex.add_node(node)
    if role == 'echo':
        pub = node.create_publisher(JointState, 'pong', LOCKSTEP)
        node.create_subscription(JointState, 'ping', pub.publish, LOCKSTEP)
        try:
            while rclpy.ok():
                ex.spin_once(timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
        return 0
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 3000
    pub = node.create_publisher(JointState, 'ping', LOCKSTEP)
    times: list[float] = []
    t_sent = [0.0]

    def send() -> None:
        msg = JointState(position=[0.1, 0.2], velocity=[0.0, 0.0])
        t_sent[0] = time.perf_counter()
        pub.publish(msg)

    def on_pong(_msg: JointState) -> None:
        times.append(time.perf_counter() - t_sent[0])
        if len(times) < count:
            send()

    node.create_subscription(JointState, 'pong', on_pong, LOCKSTEP)
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() < 1 or node.count_publishers('pong') < 1:
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            print(json.dumps({'error': 'no echo'}))
            return 1
    for _ in range(20):
        ex.spin_once(timeout_sec=0.01)
    start = time.perf_counter()
    send()
    while len(times) < count:
        ex.spin_once(timeout_sec=1.0)
    total = time.perf_counter() - start
    times.sort()
    print(json.dumps({'median_s': statistics.median(times), 'p99_s': times[int(0.99 * count)],
                      'per_s': count / total}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
