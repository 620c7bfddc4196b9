"""A node that collects a run's time series from the graph's topics (what a test or the
launcher turns into metrics and figures). It only listens: raw subscriptions keep the bytes
during the run, decoded afterwards by the same assembler the bag analysis uses."""

from __future__ import annotations

from typing import Any, Callable

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from teleop_bag.assemble import RunAssembler
from teleop_core.scenario import Scenario
from teleop_core.simulation import SimResult
from teleop_ros import qos, topics

SIDES = ('master', 'slave')

__all__ = ['Collector']


class Collector(Node):
    def __init__(self, scenario: Scenario, **kwargs: Any) -> None:
        super().__init__('teleop_collector', **kwargs)
        self.run = RunAssembler(scenario)
        self.steps = self.run.steps
        self.raw: list[tuple[Callable[[Any], None], type, bytes]] = []
        for s in SIDES:
            for mtype, topic in ((JointState, topics.joint_states(s)),
                                 (JointState, topics.effort_command(s)),
                                 (WrenchStamped, topics.wrench(s)),
                                 (Vector3Stamped, topics.delays_to(s)),
                                 (Float64MultiArray, topics.controller_diagnostics(s))):
                handler = self.run.handler(topic)
                self.create_subscription(
                    mtype, topic, lambda b, h=handler, t=mtype: self._keep(h, t, b),
                    qos.OBSERVER, raw=True)

    def _keep(self, handler: Callable[[Any], None], mtype: type, data: bytes) -> None:
        self.raw.append((handler, mtype, data))
        if len(self.raw) >= 200:
            self.decode()  # keeps progress and completion current at a low cost

    def decode(self) -> None:
        pending, self.raw = self.raw, []
        for handler, mtype, data in pending:
            handler(deserialize_message(data, mtype))

    @property
    def latest_step(self) -> int:
        return self.run.latest_step

    @property
    def complete(self) -> bool:
        self.decode()
        return self.run.complete

    def result(self) -> SimResult:
        self.decode()
        return self.run.result()
