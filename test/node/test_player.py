"""teleop_bag.player, timed replay: the schedule is fixed at the first message, a player that
falls behind catches up to it and its report shows the stall; the start-up garbage is out of the
collector's way before the first message; ``--start-offset`` with ``--wait`` plays the messages
from the offset on, to a subscriber it waited for."""

from __future__ import annotations

import gc
import re
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from teleop_bag.player import Player, PlayOptions
from teleop_bag.writer import BagWriter
from helpers import exe, wait_until, spinning

BAGCLI = exe('teleop_bag', 'teleop-bag')
TOPICS = ['/master/joint_states', '/slave/joint_states']
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
#: every message, late ones included (the player offers transient-local, depth 1000)
READER = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _bag(path: Path, seconds: float) -> Path:
    """Two JointState topics at 1 kHz, each message stamped with its log time (k ms), in
    rosbags' own CDR bytes."""
    T = TYPESTORE.types
    w = BagWriter(path)
    for t in TOPICS:
        w.add_topic(t, 'sensor_msgs/msg/JointState')
    for k in range(int(seconds * 1000)):
        sec, nsec = divmod(k * 1_000_000, 1_000_000_000)
        header = T['std_msgs/msg/Header'](
            stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec), frame_id='')
        js = T['sensor_msgs/msg/JointState'](header=header, name=['j1', 'j2'],
                                             position=np.array([1e-3 * k, 0.0]),
                                             velocity=np.zeros(2), effort=np.zeros(2))
        data = bytes(TYPESTORE.serialize_cdr(js, 'sensor_msgs/msg/JointState'))
        for t in TOPICS:
            w.write(t, data, k * 1_000_000, k * 1_000_000)
    w.close()
    return path


def _stamp_ns(m: JointState) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def _consumer(ctx: Context, got: dict[str, list[tuple[float, int]]]) -> Node:
    """A node taking every message of TOPICS: (receive time on the monotonic clock, stamp)."""
    node = Node('consumer', context=ctx)
    for t in TOPICS:
        node.create_subscription(JointState, t, lambda m, t=t: got[t].append(
            (time.monotonic(), _stamp_ns(m))), READER)
    return node


class _StallOnce:
    """A player's publisher that stalls once, before the ``at``-th message of the run (counted
    over every topic), for ``stall_s``: a player made to fall behind, in-process."""

    def __init__(self, pub: object, count: list[int], at: int, stall_s: float) -> None:
        self.pub, self.count, self.at, self.stall_s = pub, count, at, stall_s

    def __getattr__(self, name: str) -> object:
        return getattr(self.pub, name)

    def publish(self, data: bytes) -> None:
        self.count[0] += 1
        if self.count[0] == self.at:
            time.sleep(self.stall_s)
        self.pub.publish(data)


@pytest.mark.timing
def test_a_player_that_falls_behind_catches_up_and_its_report_shows_the_stall(
        tmp_path, ctx):
    """One 80 ms stall in the publish path, at 0.1 s: the messages due meanwhile go out late,
    and from 0.3 s after the stall on, every message goes out (and arrives) on its original
    schedule, the one fixed at the first message, not one moved by 80 ms. The player's own
    lateness is taken against that schedule: its max is the stall, it counts the messages more
    than 5 ms late, and its report line says both."""
    stall_s, at = 0.08, 200  # the 200th message: 2 topics at 1 kHz, so 0.1 s into the bag
    bag = _bag(tmp_path / 'bag', 1.5)
    got: dict[str, list[tuple[float, int]]] = {t: [] for t in TOPICS}
    consumer = _consumer(ctx, got)
    player = Player(bag, PlayOptions(topics=TOPICS), context=ctx)
    count = [0]
    player.pubs = {t: _StallOnce(p, count, at, stall_s) for t, p in player.pubs.items()}
    n = len(player.messages)
    with spinning(ctx, consumer, player):
        player.wait_for_subscribers()
        wait_until(lambda: all(s.get_publisher_count() == 1 for s in consumer.subscriptions),
                   20.0)
        player.play()
        wait_until(lambda: sum(map(len, got.values())) >= n, 20.0)
    late = np.array(player.lateness)
    assert late.size == n and sum(map(len, got.values())) == n
    assert late[at - 1] >= stall_s  # the stalled message itself, against the fixed schedule
    due = np.array([(log_ns - player.t_first) * 1e-9 for log_ns, _, _ in player.messages])
    after = due >= due[at - 1] + stall_s + 0.3
    # a schedule moved by the stall would put every one of these >= 80 ms behind
    assert np.median(late[after]) < stall_s / 4, np.median(late[after])
    # at the subscriber too: receive time less stamp, from its smallest, over the same stretch
    for t in TOPICS:
        recv = np.array(got[t], dtype=float)
        offset = recv[:, 0] - recv[:, 1] * 1e-9
        rel = offset - offset.min()
        later = recv[:, 1] * 1e-9 >= due[at - 1] + stall_s + 0.3
        assert np.median(rel[later]) < stall_s / 4, (t, np.median(rel[later]))
    stats = player.lateness_stats()
    assert stats['max_ms'] >= stall_s * 1e3
    # due during the stall: 160 messages; the catch-up publishes them in a few ms
    assert stats['late'] >= int(stall_s * 2000 / 2)
    assert stats['late'] == int(np.sum(late > 0.005))
    line = player.report()
    shown = dict(re.findall(r'(p50|p99|max) ([0-9.]+) ms', line))
    assert float(shown['max']) >= stall_s * 1e3, line
    assert f"{stats['late']} messages more than 5 ms late" in line, line


def test_play_freezes_the_start_up_objects_before_the_first_message(tmp_path, ctx):
    """The warm-up runs before the first message: at its publish the bag's messages and the
    rest of start-up are frozen (gc.freeze), so no full collection can traverse them inside the
    timed loop; after play they are handed back to the collector."""
    bag = _bag(tmp_path / 'bag', 0.2)
    player = Player(bag, PlayOptions(topics=TOPICS, rate=4.0, min_subscribers=0,
                                     wait_for_subscribers_s=0.0), context=ctx)
    frozen_at_publish: list[int] = []

    class Recording:
        def __init__(self, pub: object) -> None:
            self.pub = pub

        def publish(self, data: bytes) -> None:
            frozen_at_publish.append(gc.get_freeze_count())
            self.pub.publish(data)

    player.pubs = {t: Recording(p) for t, p in player.pubs.items()}
    assert gc.get_freeze_count() == 0
    try:
        player.play()
        assert len(frozen_at_publish) == len(player.messages) == 400
        assert min(frozen_at_publish) > 10_000  # start-up's objects: modules, the nodes, ...
        assert gc.get_freeze_count() == 0
    finally:
        gc.unfreeze()
        player.destroy_node()


def test_start_offset_with_wait_plays_the_messages_from_the_offset(tmp_path, ctx):
    """``teleop-bag play BAG --topics A B --start-offset 1 --wait 5``, with its subscriber in
    another process (this one): the player waits for it, then plays each topic's messages from
    1 s after the first on, every one, in the recorded order; its report line gives the
    lateness against the schedule with the max and the count of late messages."""
    bag = _bag(tmp_path / 'bag', 1.6)
    got: dict[str, list[tuple[float, int]]] = {t: [] for t in TOPICS}
    consumer = _consumer(ctx, got)
    expected = [k * 1_000_000 for k in range(1000, 1600)]  # log time >= first + 1 s
    with spinning(ctx, consumer):
        p = subprocess.run([BAGCLI, 'play', str(bag), '--topics', *TOPICS,
                            '--start-offset', '1', '--wait', '5'],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        wait_until(lambda: sum(map(len, got.values())) >= 2 * len(expected), 20.0)
    for t in TOPICS:
        assert [stamp for _, stamp in got[t]] == expected, t
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith('played 1200 messages; lateness against the schedule: p50 '), line
    assert re.search(r', max [0-9.]+ ms, [0-9]+ messages more than 5 ms late$', line), line
