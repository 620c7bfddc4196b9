"""The CPU one reliable publish costs the publishing process (all its threads: the caller and
Fast DDS's), and its voluntary thread switches, at 2 kHz to one subscriber in another process;
and what taking one costs the subscribing process (EventsExecutor, raw bytes, a callback that
only counts).

    python bench/publish_cost.py sub N &      python bench/publish_cost.py pub N
    python bench/publish_cost.py both N       (publisher and subscriber in one process)
The Fast DDS profile is the environment's (FASTRTPS_DEFAULT_PROFILES_FILE). Each prints one
JSON line: cpu_us and switches per message (``both``: the publish and the take together).
"""

from __future__ import annotations

import json
import os
import resource
import sys
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from teleop_ros.qos import LOCKSTEP, LOCKSTEP_READER
from teleop_ros.runner import make_executor
from teleop_ros.wire import encode_joint_state


def _switches() -> int:
    total = 0
    for tid in os.listdir('/proc/self/task'):
        with open(f'/proc/self/task/{tid}/status') as f:
            for line in f:
                if line.startswith('voluntary_ctxt_switches'):
                    total += int(line.split()[1])
    return total


def _subscribe(node: Node) -> tuple[list[int], object]:
    """A raw subscription that counts, in an executor of its own."""
    got = [0]
    node.create_subscription(JointState, 'cost', lambda _b: got.__setitem__(0, got[0] + 1),
                             LOCKSTEP_READER, raw=True)
    ex = make_executor()
    ex.add_node(node)
    return got, ex


def _usage() -> tuple[float, int]:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime, _switches()


def _report(before: tuple[float, int], n: int) -> None:
    cpu, switches = _usage()
    print(json.dumps({'cpu_us': (cpu - before[0]) / n * 1e6,
                      'switches': (switches - before[1]) / n}))


def main() -> int:
    role, count = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = Node(f'publish_cost_{role}')
    deadline = time.monotonic() + 120
    if role == 'sub':
        got, ex = _subscribe(node)
        while got[0] < 1 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        before, first = _usage(), got[0]
        while got[0] < count and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        _report(before, max(got[0] - first, 1))
        ex.shutdown()
        return 0
    pub = node.create_publisher(JointState, 'cost', LOCKSTEP)
    # both: the two ends in one process, as within a site; each message taken before the next
    got, ex = _subscribe(node) if role == 'both' else (None, None)
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
        if time.monotonic() > deadline:
            print(json.dumps({'error': 'no subscriber'}))
            return 1
    time.sleep(0.3)
    data = encode_joint_state(['j1', 'j2'], 0, 0, [0.1, 0.2], [0.0, 0.0], [0.0, 0.0])
    before = _usage()
    for i in range(count):
        pub.publish(data)
        while got is not None and got[0] <= i and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        time.sleep(0.0005)
    # the sleeps' own wake-ups are in every figure, whatever the profile
    _report(before, count)
    if ex is not None:
        ex.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
