"""Foxglove live (``teleop-launch --foxglove [PORT]``, ``run_graph(..., foxglove_port=...)``):
a WebSocket server (foxglove-sdk) in the observer's process that serves what the observer
receives, live, in lock-step and in real time.

Every topic the collector subscribes to is a Foxglove channel with the ROS 2 schema
(``ros2msg``, the full definition) and ``cdr`` encoding, and each message is logged with the
bytes that came off the wire, at its receive time (wall clock, ns). So the server adds no DDS
reader to the graph. Besides: ``/tf`` (tf2_msgs/TFMessage, the same transforms as
``teleop-bag annotate``: world -> ``<side>/<link>``) from the joint states, at most
``tf_hz`` times a second per side, and the robot descriptions (``/<side>/robot_description``,
std_msgs/String) once a client subscribes. Clients must ask for the WebSocket subprotocol
``foxglove.sdk.v1`` (foxglove-sdk 0.30 refuses the older ``foxglove.websocket.v1``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ['LiveServer', 'ros_type_name']


def ros_type_name(mtype: type) -> str:
    """``sensor_msgs/msg/JointState`` of the rclpy message class."""
    return f"{mtype.__module__.split('.')[0]}/msg/{mtype.__name__}"


class LiveServer:
    """The server and its channels; ``log(topic, mtype, data)`` from the observer."""

    def __init__(self, scenario: Any, port: int = 8765, host: str = '127.0.0.1',
                 tf_hz: float = 50.0) -> None:
        import foxglove
        from rosbags.typesys import Stores, get_typestore

        from teleop_bag.annotate import _description, prefixed_urdf, side_bases
        from teleop_core.scenario import build
        self.foxglove = foxglove
        self.server = foxglove.start_server(host=host, port=port, name='teleop testbed')
        self.port = self.server.port
        self.channels: dict[str, Any] = {}
        self.ts = get_typestore(Stores.ROS2_JAZZY)
        setup = build(scenario)
        self.arms = {'master': setup.master_arm, 'slave': setup.slave_arm}
        self.n = setup.master_arm.n
        self.bases = side_bases()
        self.tf_period_ns = int(1e9 / tf_hz) if tf_hz > 0 else 0
        self.last_tf = {s: -1 << 62 for s in self.arms}
        self.tf = foxglove.Channel('/tf', message_encoding='cdr', schema=foxglove.Schema(
            name='tf2_msgs/msg/TFMessage', encoding='ros2msg',
            data=self.ts.generate_msgdef('tf2_msgs/msg/TFMessage', ros_version=2)[0].encode()))
        self.descriptions = {}
        string_def = self._definition('std_msgs/msg/String')
        for side in self.arms:
            ch = foxglove.Channel(f'/{side}/robot_description', message_encoding='cdr',
                                  schema=foxglove.Schema(name='std_msgs/msg/String',
                                                         encoding='ros2msg', data=string_def))
            text = prefixed_urdf(_description(setup, side), f'{side}/')
            self.descriptions[side] = (ch, bytes(self.ts.serialize_cdr(
                self.ts.types['std_msgs/msg/String'](data=text), 'std_msgs/msg/String')))
        self.logged = 0

    @staticmethod
    def _definition(msgtype: str) -> bytes:
        from teleop_bag.msgdefs import full_definition
        return full_definition(msgtype).encode()

    def channel(self, topic: str, mtype: type) -> Any:
        ch = self.channels.get(topic)
        if ch is None:
            name = ros_type_name(mtype)
            ch = self.channels[topic] = self.foxglove.Channel(
                topic, message_encoding='cdr', schema=self.foxglove.Schema(
                    name=name, encoding='ros2msg', data=self._definition(name)))
        return ch

    def log(self, topic: str, mtype: type, data: bytes) -> None:
        now = time.time_ns()
        self.channel(topic, mtype).log(bytes(data), log_time=now)
        self.logged += 1
        side = topic.strip('/').split('/')[0]
        if topic.endswith('/joint_states') and side in self.arms and not topic.startswith('/channel'):
            if now - self.last_tf[side] >= self.tf_period_ns:
                self.last_tf[side] = now
                self._tf(side, mtype, data, now)

    def _tf(self, side: str, mtype: type, data: bytes, now: int) -> None:
        from rclpy.serialization import deserialize_message

        from teleop_bag.annotate import tf_message
        try:
            msg = deserialize_message(bytes(data), mtype)
            q = np.asarray(msg.position[:self.n], dtype=np.float64)
        except Exception:  # noqa: BLE001  bytes that are not a joint state: no transform
            return
        if q.size != self.n or not np.all(np.isfinite(q)):
            return
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self.tf.log(tf_message(self.ts, stamp, f'{side}/', self.arms[side], q, self.bases[side]),
                    log_time=now)
        ch, payload = self.descriptions[side]
        ch.log(payload, log_time=now)  # latched in spirit: a late client gets it soon

    def stop(self) -> None:
        try:
            self.server.stop()
        except Exception:  # noqa: BLE001  already stopped
            pass
