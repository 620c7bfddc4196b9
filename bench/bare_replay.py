"""The peer of teleop-bag play in the replay benchmark: a bare rclpy publisher that sends a
bag's recorded bytes at their recorded times (sleep until due, publish), nothing else.

    python bench/bare_replay.py BAG TOPIC ... [--start-offset S]

``--start-offset S``: the messages from S seconds after the first on, on a schedule that starts
there, as ``teleop-bag play --start-offset S`` sends them.
"""

from __future__ import annotations

import argparse
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from teleop_bag.reader import BagReader


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('bag')
    ap.add_argument('topics', nargs='+')
    ap.add_argument('--start-offset', type=float, default=0.0)
    args = ap.parse_args()
    msgs = [(m.log_time_ns, m.topic, m.data) for m in BagReader(args.bag).raw(topics=args.topics)]
    first = msgs[0][0] + int(args.start_offset * 1e9)
    msgs = [m for m in msgs if m[0] >= first]
    rclpy.init()
    node = rclpy.create_node('bare_replay')
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: node.create_publisher(JointState, t, qos) for t in args.topics}
    while min(p.get_subscription_count() for p in pubs.values()) < 1:
        time.sleep(0.01)
    t0 = time.monotonic()
    for log_ns, topic, data in msgs:
        target = t0 + (log_ns - first) * 1e-9
        wait = target - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        pubs[topic].publish(data)
    for p in pubs.values():  # the last samples delivered before the node goes
        p.wait_for_all_acked(Duration(seconds=2))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
