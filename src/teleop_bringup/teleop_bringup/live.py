"""Foxglove live (``teleop-launch --foxglove [PORT]``, ``run_graph(..., foxglove_port=...)``):
a WebSocket server (foxglove-sdk) in the observer's process that serves what the observer
receives, live, in lock-step and in real time.

Every topic the collector subscribes to is a Foxglove channel with the ROS 2 schema
(``ros2msg``, the full definition) and ``cdr`` encoding, and each message is logged with the
bytes that came off the wire, at its receive time (wall clock, ns). So the server adds no DDS
reader to the graph. Besides: ``/tf`` (tf2_msgs/TFMessage, the same transforms as
``teleop-bag annotate``: world -> ``<side>/<link>``) from the joint states, at most
``tf_hz`` times a second (of stamps) per arm, with the delayed ghosts
(``<side>/remote/<link>``, from the samples the channel delivered), and the four robot
descriptions (``/<side>/robot_description``, ``/<side>/remote/robot_description``,
std_msgs/String), again every second so that a client that connects late gets them. With
``teleop-launch --record`` the same server runs beside the recorder, fed by an observer that
takes nothing from the graph's pace (best effort, keep last). Clients must ask for the WebSocket subprotocol
``foxglove.sdk.v1`` (foxglove-sdk 0.30 refuses the older ``foxglove.websocket.v1``).
"""

from __future__ import annotations

import time
from typing import Any

__all__ = ['LiveServer', 'ros_type_name', 'served_topics']


def served_topics() -> list[tuple[str, type]]:
    """The graph's topics the collector and the live observer serve (resolved names: both
    nodes run without a namespace) with their message types."""
    from geometry_msgs.msg import Vector3Stamped, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from teleop_ros import topics
    out: list[tuple[str, type]] = [(topics.CLOCK, Clock)]
    for s in ('master', 'slave'):
        out += [('/' + topics.joint_states(s), JointState),
                ('/' + topics.wrench(s), WrenchStamped),
                ('/' + topics.effort_command(s), JointState),
                ('/' + topics.to_side(s), JointState),
                ('/' + topics.delays_to(s), Vector3Stamped),
                ('/' + topics.controller_diagnostics(s), Float64MultiArray)]
    return out


def ros_type_name(mtype: type) -> str:
    """``sensor_msgs/msg/JointState`` of the rclpy message class."""
    return f"{mtype.__module__.split('.')[0]}/msg/{mtype.__name__}"


class LiveServer:
    """The server and its channels; ``log(topic, mtype, data)`` from the observer."""

    def __init__(self, scenario: Any, port: int = 8765, host: str = '127.0.0.1',
                 tf_hz: float = 50.0) -> None:
        import foxglove

        from teleop_bag.annotate import Annotator
        self.foxglove = foxglove
        self.server = foxglove.start_server(host=host, port=port, name='teleop testbed')
        self.port = self.server.port
        self.channels: dict[str, Any] = {}
        # the transforms and descriptions of teleop-bag annotate and of the recorder: the same
        # code, at most tf_hz per second of stamps for each arm and each ghost
        self.annotator = Annotator(scenario, tf_hz=tf_hz)
        self.tf = foxglove.Channel('/tf', message_encoding='cdr', schema=foxglove.Schema(
            name='tf2_msgs/msg/TFMessage', encoding='ros2msg',
            data=self.annotator.tf_definition.encode()))
        string_def = self._definition('std_msgs/msg/String')
        self.descriptions = [
            (foxglove.Channel(topic, message_encoding='cdr', schema=foxglove.Schema(
                name='std_msgs/msg/String', encoding='ros2msg', data=string_def)), payload)
            for topic, payload in self.annotator.descriptions]
        # every graph topic the observers serve, declared before a client can connect: the
        # client then gets them all in the server's first advertisement. A channel created
        # while a client is connected is advertised to it at once, and a subscription that
        # comes back before the server has the channel ready is refused ("attempted to
        # subscribe to unknown channel"; seen with foxglove-sdk 0.30 one run in four), so
        # that topic would stay dark for the client.
        for topic, mtype in served_topics():
            self.channel(topic, mtype)
        self.logged = 0
        self.last_description = -1 << 62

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

    def log(self, topic: str, mtype: type, data: bytes, received_ns: int | None = None) -> None:
        """Serve one message, logged at ``received_ns`` (system clock [ns]; default: now)."""
        now = time.time_ns() if received_ns is None else received_ns
        data = bytes(data)
        self.channel(topic, mtype).log(data, log_time=now)
        self.logged += 1
        if topic.endswith('/joint_states'):
            tf = self.annotator.on_message(topic, data, now)
            if tf is not None:
                self.tf.log(tf[1], log_time=now)
                if now - self.last_description > 1_000_000_000:  # a late client gets them soon
                    self.last_description = now
                    for ch, payload in self.descriptions:
                        ch.log(payload, log_time=now)

    def stop(self) -> None:
        try:
            self.server.stop()
        except Exception:  # noqa: BLE001  already stopped
            pass


def live_observer(live: LiveServer, context: Any) -> Any:
    """A node that feeds ``live`` from the graph when the recorder, not the collector, is its
    observer (``teleop-launch --record BAG --foxglove``). Best effort, keep last 100: it never
    holds the graph back, and a sample it misses is only missing from the view (the bag has
    it). plant_sim counts it as one of ``graph.expected_observers``."""
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                     reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)
    node = Node('teleop_live_observer', context=context)
    # the served topics but the controllers' diagnostics (only the collector keeps those)
    entries = [(t, m) for t, m in served_topics() if m is not Float64MultiArray]
    for topic, mtype in entries:
        name = node.resolve_topic_name(topic)
        node.create_subscription(mtype, topic, lambda b, n=name, t=mtype: live.log(n, t, b), qos,
                                 raw=True)
    return node
