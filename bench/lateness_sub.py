"""A subscriber in its own process that measures replay timing (bench): for every message on
the given JointState topics, its receive time on the monotonic clock minus its header stamp;
lateness is that less its minimum over the run (the offset between the clocks)."""

from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState


def main() -> None:
    seconds, topics = float(sys.argv[1]), sys.argv[2:]
    rclpy.init()
    node = rclpy.create_node('lateness_sub')
    got: list[tuple[float, float]] = []
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)

    def cb(msg: JointState) -> None:
        got.append((time.monotonic(), msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9))

    for t in topics:
        node.create_subscription(JointState, t, cb, qos)
    from rclpy.experimental import EventsExecutor
    ex = EventsExecutor()
    ex.add_node(node)
    print('ready', flush=True)
    end = None
    while True:
        ex.spin_once(timeout_sec=0.05)
        if got and end is None:
            end = time.monotonic() + seconds + 2.0
        if end is not None and time.monotonic() > end:
            break
    import numpy as np
    a = np.array([r - s for r, s in got])
    late = (a - a.min()) * 1e3
    print(json.dumps({'messages': int(a.size), 'p50_ms': float(np.median(late)),
                      'p99_ms': float(np.percentile(late, 99)), 'max_ms': float(late.max()),
                      'over_5ms': float(np.mean(late > 5.0))}), flush=True)


if __name__ == '__main__':
    main()
