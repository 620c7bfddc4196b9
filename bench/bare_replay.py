"""The peer of teleop-bag play in the replay benchmark: a bare rclpy publisher that sends a
bag's recorded bytes at their recorded times (sleep until due, publish), nothing else."""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from teleop_bag.reader import BagReader


def main() -> None:
    bag, topics = sys.argv[1], sys.argv[2:]
    msgs = [(m.log_time_ns, m.topic, m.data) for m in BagReader(bag).raw(topics=topics)]
    rclpy.init()
    node = rclpy.create_node('bare_replay')
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: node.create_publisher(JointState, t, qos) for t in topics}
    while min(p.get_subscription_count() for p in pubs.values()) < 1:
        time.sleep(0.01)
    t0, first = time.monotonic(), msgs[0][0]
    for log_ns, topic, data in msgs:
        target = t0 + (log_ns - first) * 1e-9
        wait = target - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        pubs[topic].publish(data)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
