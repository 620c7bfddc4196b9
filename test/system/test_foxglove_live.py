"""Foxglove live (teleop_bringup.live): a WebSocket client with the subprotocol foxglove-sdk
0.30 speaks receives serverInfo and an advertisement for every graph topic, subscribes to the
joint states and decodes them (CDR) to the values the graph computed; /tf and the robot
descriptions come with them."""

from __future__ import annotations

import asyncio
import json
import struct
import threading

import numpy as np
import pytest

websockets = pytest.importorskip('websockets')
pytest.importorskip('foxglove')

from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from teleop_bringup.inprocess import run_graph  # noqa: E402

#: wall-clock timing matters here: run one at a time (conftest, Makefile)
pytestmark = pytest.mark.timing

TOPICS = ('/master/joint_states', '/slave/joint_states', '/master/wrench', '/slave/wrench',
          '/master/effort_command', '/slave/effort_command', '/channel/delays/to_slave',
          '/channel/delays/to_master', '/clock', '/tf', '/master/robot_description')


async def _client(port: int, ready: threading.Event, done: threading.Event, got: dict) -> None:
    async with websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                                  max_size=None) as ws:
        channels, subscribed = {}, {}
        got['js'] = []
        ready.set()
        while not done.is_set() or not got['js']:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                if done.is_set():
                    break
                continue
            except websockets.ConnectionClosed:  # the run ended and its server with it
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                got.setdefault('ops', set()).add(msg['op'])
                if msg['op'] == 'advertise':
                    subs = []
                    for ch in msg['channels']:
                        channels[ch['id']] = ch
                        if ch['topic'] in ('/master/joint_states', '/tf',
                                           '/master/robot_description') and ch['topic'] not in subscribed:
                            sid = len(subscribed) + 1
                            subscribed[ch['topic']] = sid
                            subs.append({'id': sid, 'channelId': ch['id']})
                    got['channels'] = {c['topic']: c for c in channels.values()}
                    if subs:
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
            else:
                assert frame[0] == 0x01  # message data
                sid, _ = struct.unpack_from('<IQ', frame, 1)
                topic = next(t for t, s in subscribed.items() if s == sid)
                got.setdefault(topic, []).append(bytes(frame[13:]))
                if topic == '/master/joint_states':
                    got['js'].append(bytes(frame[13:]))


@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
def test_a_client_gets_every_topic_and_the_graphs_values(domain_id, mode):
    """Lock-step: each served joint state is the graph's at its step. Real time: each is one
    of the states the collector recorded (the same samples, served as they came)."""
    got: dict = {}
    ready, done = threading.Event(), threading.Event()
    errors = []

    def on_live(server):
        def client():
            try:
                asyncio.run(_client(server.port, ready, done, got))
            except Exception as exc:  # noqa: BLE001  reported by the test
                errors.append(exc)
                ready.set()
        threading.Thread(target=client, daemon=True).start()
        assert ready.wait(10)

    over = ['duration_s=1.5', f'graph.mode={mode}']
    res = run_graph('paper', over, domain_id=domain_id, foxglove_port=0, on_live=on_live)
    done.set()
    for _ in range(50):
        if not any(t.name.startswith('Thread') and t.is_alive() for t in threading.enumerate()
                   if t.daemon):
            break
        threading.Event().wait(0.1)
    assert not errors, errors
    assert {'serverInfo', 'advertise'} <= got['ops']
    for topic in TOPICS:
        assert topic in got['channels'], (topic, sorted(got['channels']))
    js = got['channels']['/master/joint_states']
    assert js['encoding'] == 'cdr' and js['schemaName'] == 'sensor_msgs/msg/JointState'
    assert js['schemaEncoding'] == 'ros2msg'
    # the joint states as served are the graph's, step by step
    seen = [deserialize_message(b, JointState) for b in got['/master/joint_states']]
    assert len(seen) > 100
    if mode == 'lockstep':
        for msg in seen:
            k = round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) * 1000)
            np.testing.assert_array_equal(np.array(msg.position), res.q_m[k])
    else:
        recorded = {tuple(row) for row in res.q_m}
        assert sum(tuple(msg.position) in recorded for msg in seen) >= 0.95 * len(seen)
    assert got.get('/tf') and got.get('/master/robot_description')
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    tf = ts.deserialize_cdr(got['/tf'][-1], 'tf2_msgs/msg/TFMessage')
    assert any(t.child_frame_id.endswith('tip') for t in tf.transforms)
    urdf = ts.deserialize_cdr(got['/master/robot_description'][0], 'std_msgs/msg/String')
    assert '<robot' in urdf.data and 'master/link1' in urdf.data


def test_live_beside_the_recorder(tmp_path, domain_id):
    """teleop-launch --record BAG --foxglove 0: the run is served live while the recorder
    records it; every joint state served is one the bag holds, the ghosts' /tf and the four
    descriptions are served, and the bag is complete (2001 joint states per side)."""
    import re
    import subprocess

    from helpers import exe
    from teleop_bag.reader import BagReader
    launch = exe('teleop_bringup', 'teleop-launch')
    bag = tmp_path / 'bag'
    proc = subprocess.Popen([launch, '--duration', '2', '--record', str(bag), '--foxglove', '0',
                             '--out', str(tmp_path / 'out'), '--domain-id', str(domain_id),
                             '--quiet', '--no-figures'], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    port = None
    for line in proc.stderr:
        m = re.search(r'Foxglove: ws://127\.0\.0\.1:(\d+)', line)
        if m:
            port = int(m.group(1))
            break
    assert port, proc.communicate()
    got: dict = {}
    ready, done = threading.Event(), threading.Event()
    errors = []

    def client():
        try:
            asyncio.run(_client(port, ready, done, got))
        except Exception as exc:  # noqa: BLE001  reported by the test
            errors.append(exc)
            ready.set()
    th = threading.Thread(target=client, daemon=True)
    th.start()
    assert ready.wait(10)
    out, err = proc.communicate(timeout=300)
    done.set()
    th.join(20)
    assert proc.returncode == 0, out + err
    assert not errors, errors
    reader = BagReader(bag)
    counts = reader.topic_counts()
    assert counts['/master/joint_states'] == counts['/slave/joint_states'] == 2001
    recorded = {tuple(m.position) for _, m in reader.decoded(topics=['/master/joint_states'])}
    seen = [deserialize_message(b, JointState) for b in got['/master/joint_states']]
    assert len(seen) > 100 and all(tuple(m.position) in recorded for m in seen)
    for topic in ('/tf', '/master/remote/robot_description', '/slave/robot_description',
                  '/channel/to_master/joint_states'):
        assert topic in got['channels'], (topic, sorted(got['channels']))
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    frames = {t.child_frame_id for b in got['/tf']
              for t in ts.deserialize_cdr(b, 'tf2_msgs/msg/TFMessage').transforms}
    assert {'master/tip', 'master/remote/tip', 'slave/remote/tip'} <= frames, frames
