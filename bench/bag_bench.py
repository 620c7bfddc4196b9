"""Bag benchmarks (imported by bench.py): our writer vs the rosbags writer on the same wire
bytes, reading back with both independent readers, replay timing fidelity."""

from __future__ import annotations

import statistics
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from teleop_bag.writer import BagWriter


def _messages(seconds: float = 10.0) -> tuple[list[tuple[str, str, int, bytes]], dict[str, str]]:
    """A 1 kHz graph-like stream (6 stamped topics), serialised by rosbags' own CDR serializer."""
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    types = {'/master/joint_states': 'sensor_msgs/msg/JointState',
             '/slave/joint_states': 'sensor_msgs/msg/JointState',
             '/channel/to_slave/joint_states': 'sensor_msgs/msg/JointState',
             '/channel/to_master/joint_states': 'sensor_msgs/msg/JointState',
             '/master/wrench': 'geometry_msgs/msg/WrenchStamped',
             '/slave/wrench': 'geometry_msgs/msg/WrenchStamped'}
    vec = T['geometry_msgs/msg/Vector3']
    out = []
    for k in range(int(seconds * 1000)):
        sec, nsec = divmod(k * 1_000_000, 1_000_000_000)
        header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec), frame_id='')
        js = T['sensor_msgs/msg/JointState'](header=header, name=['j1', 'j2'],
                                             position=np.array([0.1 * k, 0.2]),
                                             velocity=np.array([0.3, 0.4]), effort=np.array([1.0, 2.0]))
        w = T['geometry_msgs/msg/WrenchStamped'](header=header, wrench=T['geometry_msgs/msg/Wrench'](
            force=vec(x=1.0, y=2.0, z=0.0), torque=vec(x=0.0, y=0.0, z=0.0)))
        bjs = bytes(ts.serialize_cdr(js, 'sensor_msgs/msg/JointState'))
        bw = bytes(ts.serialize_cdr(w, 'geometry_msgs/msg/WrenchStamped'))
        for topic, typ in types.items():
            out.append((topic, typ, k * 1_000_000, bw if 'wrench' in topic else bjs))
    return out, types


def _ours(msgs, types, path: Path, compression: str = 'zstd') -> float:
    t0 = time.perf_counter()
    w = BagWriter(path, compression=compression)
    for topic, typ in types.items():
        w.add_topic(topic, typ)
    for topic, _, t, data in msgs:
        w.write(topic, data, t, t)
    w.close()
    return time.perf_counter() - t0


def _rosbags(msgs, types, path: Path) -> float:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    t0 = time.perf_counter()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {topic: w.add_connection(topic, typ, typestore=ts) for topic, typ in types.items()}
        for topic, _, t, data in msgs:
            w.write(conns[topic], t, data)
    return time.perf_counter() - t0


def _read_rosbags(path: Path) -> float:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    t0 = time.perf_counter()
    with AnyReader([path], default_typestore=ts) as r:
        for conn, _, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
    return time.perf_counter() - t0


def _read_mcap(path: Path) -> float:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    f = next(path.glob('*.mcap'))
    t0 = time.perf_counter()
    with f.open('rb') as fh:
        for _ in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            pass
    return time.perf_counter() - t0


def replay_lateness(bag: Path, seconds_topics: list[str]) -> dict[str, float]:
    import random

    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from teleop_bag.player import Player, PlayOptions
    from teleop_ros.runner import make_executor
    ctx = Context()
    rclpy.init(context=ctx, domain_id=random.randint(150, 230))
    got = [0]
    sub = Node('bench_consumer', context=ctx)
    for t in seconds_topics:
        sub.create_subscription(JointState, t, lambda m: got.__setitem__(0, got[0] + 1), 10000)
    player = Player(bag, PlayOptions(topics=seconds_topics), context=ctx)
    ex = make_executor(ctx)
    ex.add_node(sub)
    ex.add_node(player)
    stop = threading.Event()
    th = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)])
    th.start()
    try:
        player.wait_for_subscribers()
        player.play()
        time.sleep(0.5)
    finally:
        stop.set()
        th.join()
        stats = player.lateness_stats()
        stats['received'] = got[0]
        player.destroy_node()
        sub.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return stats


#: the second replay case: from 1 s into the bag, with the subscriber waited for up to 5 s
#: (``teleop-bag play BAG --start-offset 1 --wait 5``)
OFFSET_S, WAIT_S = 1.0, 5.0


def _own_report(stderr: str) -> dict[str, float]:
    """The player's own lateness figures, from its last line ('... p50 X ms, p99 Y ms ...')."""
    import re
    found = {k: float(v) for k, v in re.findall(r'(p50|p99|max) ([0-9.]+) ms', stderr)}
    return {f'{k}_ms': found.get(k, float('nan')) for k in ('p50', 'p99', 'max')}


def replay_at_subscriber(bag: Path, topics: list[str], seconds: float, player: str = 'ours',
                         start_offset_s: float = 0.0, wait_s: float = 10.0) -> dict[str, object]:
    """Replay lateness measured where it matters: at a subscriber in another process
    (bench/lateness_sub.py), for ``teleop-bag play`` at rate 1 or, as the peer, a bare rclpy
    publisher sending the same bytes at the same times (bench/bare_replay.py), both from
    ``start_offset_s`` into the bag. For ours, ``own`` is the player's own report of the run."""
    import json
    import random
    import subprocess
    import sys

    from teleop_bringup.launch import ros_env
    here = Path(__file__).resolve().parent
    env = ros_env(random.randint(150, 230))
    sub = subprocess.Popen([sys.executable, str(here / 'lateness_sub.py'), repr(seconds), *topics],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert sub.stdout.readline().strip() == 'ready'
        if player == 'ours':
            cmd = ['teleop-bag', 'play', str(bag), '--topics', *topics, '--wait', repr(wait_s)]
        else:
            cmd = [sys.executable, str(here / 'bare_replay.py'), str(bag), *topics]
        if start_offset_s:
            cmd += ['--start-offset', repr(start_offset_s)]
        played = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=seconds + 60)
        out = sub.communicate(timeout=seconds + 30)[0]
    finally:
        if sub.poll() is None:
            sub.kill()
    res: dict[str, object] = json.loads(out.strip().splitlines()[-1])
    if player == 'ours':
        res['own'] = _own_report(played.stderr)
    return res


def _replay_row(label: str, seconds: float, runs: list[tuple[dict, dict]]) -> dict[str, str]:
    """One replay row: the subscriber's figures for ours and the peer (medians over alternated
    runs), the p99 ratio, and the player's own p99 beside the subscriber's."""
    from rows import row

    def med(side: int, key: str, scale: float = 1.0) -> float:
        return statistics.median(scale * float(r[side][key]) for r in runs)

    def cell(side: int) -> str:
        return (f"p50 {med(side, 'p50_ms'):.3f} ms, p99 {med(side, 'p99_ms'):.3f} ms, "
                f"{med(side, 'over_5ms', 100):.2f} % over 5 ms")

    own = statistics.median(r[0]['own']['p99_ms'] for r in runs)
    gap = statistics.median(abs(r[0]['own']['p99_ms'] - r[0]['p99_ms']) for r in runs)
    return row(f'{label} (2 topics at 1 kHz, {seconds:g} s; alternated with the peer, medians of '
               f'{len(runs)} runs each)',
               f'teleop-bag play {cell(0)}; its own report p99 {own:.3f} ms '
               f'({gap:.3f} ms from the subscriber\'s)',
               f'bare rclpy publisher {cell(1)}',
               f"p99 {med(0, 'p99_ms') / med(1, 'p99_ms'):.2f}x the bare one",
               'p99 within 2x of the bare publisher; own report within 1 ms of the '
               'subscriber\'s p99')


def replay_rows(bag: Path, topics: list[str], reps: int) -> list[dict[str, str]]:
    """The replay rows of a 10 s bag: rate 1 from the start, and from OFFSET_S with WAIT_S, each
    run alternated with the bare peer's (their p99 follows the machine's hiccups: one 10 s
    run's p99 swings by 2x here from run to run for either player, so the medians are of at
    least 5 runs)."""
    n = max(5, reps)
    start = [(replay_at_subscriber(bag, topics, 10.0, 'ours'),
              replay_at_subscriber(bag, topics, 10.0, 'bare')) for _ in range(n)]
    rest = 10.0 - OFFSET_S
    offset = [(replay_at_subscriber(bag, topics, rest, 'ours', OFFSET_S, WAIT_S),
               replay_at_subscriber(bag, topics, rest, 'bare', OFFSET_S)) for _ in range(n)]
    return [
        _replay_row('replay at rate 1, lateness at a subscriber in another process', 10.0, start),
        _replay_row(f'replay at rate 1 with --start-offset {OFFSET_S:g} --wait {WAIT_S:g}, '
                    'lateness at a subscriber in another process', rest, offset),
    ]


def rows(reps: int) -> list[dict[str, str]]:
    msgs, types = _messages(10.0)
    n = len(msgs)
    ours, plain, theirs, r_rb, r_mc = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(max(1, reps // 2)):
            a, b = Path(tmp) / f'ours{i}', Path(tmp) / f'rosbags{i}'
            ours.append(_ours(msgs, types, a))
            plain.append(_ours(msgs, types, Path(tmp) / f'plain{i}', 'none'))
            theirs.append(_rosbags(msgs, types, b))
        sizes = (sum(f.stat().st_size for f in (Path(tmp) / 'ours0').glob('*.mcap')),
                 sum(f.stat().st_size for f in (Path(tmp) / 'rosbags0').glob('*.mcap')))
        r_rb = [_read_rosbags(Path(tmp) / 'ours0') for _ in range(max(1, reps // 2))]
        r_mc = [_read_mcap(Path(tmp) / 'ours0') for _ in range(max(1, reps // 2))]
        two = ['/master/joint_states', '/slave/joint_states']
        lat = replay_lateness(Path(tmp) / 'ours0', two)
        replayed = replay_rows(Path(tmp) / 'ours0', two, reps)
    o, t, p = statistics.median(ours), statistics.median(theirs), statistics.median(plain)
    rb, mc = statistics.median(r_rb), statistics.median(r_mc)
    from rows import row
    nan = float('nan')
    return [
        row(f'bag writing offline: {n:,} messages (10 s of 6 topics at 1 kHz)',
            f'{n / o:,.0f} msg/s zstd ({sizes[0] / 1e6:.1f} MB); {n / p:,.0f} msg/s uncompressed',
            f'rosbags writer {n / t:,.0f} msg/s (uncompressed, {sizes[1] / 1e6:.1f} MB)',
            f'ours takes {o / t:.2f}x as long (zstd), {p / t:.2f}x (uncompressed)',
            'keeps up with the graph: >= 16,000 msg/s'),
        row('our bag read back, every message decoded', f'mcap + mcap-ros2 {n / mc:,.0f} msg/s',
            f'rosbags AnyReader {n / rb:,.0f} msg/s', f'mcap-ros2 takes {mc / rb:.2f}x as long',
            'both read every message (tests)'),
        *replayed,
        row('teleop-bag play at rate 1: lateness per message at the publisher (2 topics at 1 kHz, 10 s)',
            f"p50 {lat.get('p50_ms', nan):.3f} ms, p99 {lat.get('p99_ms', nan):.3f} ms, max "
            f"{lat.get('max_ms', nan):.1f} ms; {lat.get('received', 0)} of {lat.get('messages', 0)} received"),
    ]
