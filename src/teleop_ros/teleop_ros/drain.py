"""Subscriptions read in batches on a timer: for observers (the recorder, the collector).

An executor takes a message in one wake-up of its own thread: Fast DDS's receive thread hands
the sample to the executor's queue, which wakes the node's thread to take it and run its
callback. That costs the subscribing process about 100 us of CPU and three thread switches per
message here (``make bench``, "taking that message"). An observer does not need each message
at once, so a :class:`Drain` leaves its subscriptions out of the executor: they are rcl
subscriptions of the node (they count as readers, are matched and acknowledged like any other),
and a steady-clock timer takes every message waiting in each of them every
:data:`DRAIN_PERIOD_S` (about 40 us per message here). Each message reaches its callback with
the time the middleware received it (``received_timestamp``, system clock [ns]), in the order
of those times across all the drained topics. :meth:`Drain.drain` takes what is waiting at
once (before a check that needs everything, and before the node is destroyed: nothing that
arrived is lost).

The readers' history must hold what arrives in one period (the observers' QoS keep 1,000 and
10,000 samples per topic).
"""

from __future__ import annotations

from typing import Callable

from rclpy.clock import Clock, ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.type_support import check_is_valid_msg_type

__all__ = ['Drain', 'DrainedSubscription', 'DRAIN_PERIOD_S']

#: how often a drain takes what is waiting [s]
DRAIN_PERIOD_S = 0.005

#: a drained message's callback: the message's bytes and its receive time [ns, system clock]
Callback = Callable[[bytes, int], None]


class DrainedSubscription:
    """One drained topic: a raw rcl subscription of the node and its callback."""

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile,
                 callback: Callback) -> None:
        self.msg_type, self.callback = msg_type, callback
        check_is_valid_msg_type(msg_type)  # loads its type support
        with node.handle:
            self.handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                              qos.get_c_qos_profile())
        self.topic_name = self.handle.get_topic_name()
        self.destroyed = False

    def get_publisher_count(self) -> int:
        return 0 if self.destroyed else self.handle.get_publisher_count()

    def take(self, into: list[tuple[int, int, Callback, bytes]]) -> None:
        """Append every waiting message as (received ns, its order here, callback, bytes)."""
        handle, mtype, cb = self.handle, self.msg_type, self.callback
        with handle:
            while True:
                got = handle.take_message(mtype, True)
                if got is None:
                    return
                data, info = got
                into.append((info['received_timestamp'], len(into), cb, data))

    def destroy(self) -> None:
        if not self.destroyed:
            self.destroyed = True
            self.handle.destroy_when_not_in_use()


class Drain:
    """The drained subscriptions of one node, taken every ``period_s`` on the steady clock."""

    def __init__(self, node: Node, period_s: float = DRAIN_PERIOD_S) -> None:
        self.node = node
        self.subscriptions: list[DrainedSubscription] = []
        self.taken = 0
        self.timer = node.create_timer(period_s, self.drain,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def subscribe(self, msg_type: type, topic: str, qos: QoSProfile,
                  callback: Callback) -> DrainedSubscription:
        sub = DrainedSubscription(self.node, msg_type, topic, qos, callback)
        self.subscriptions.append(sub)
        return sub

    def drain(self) -> int:
        """Take every waiting message and hand each to its callback, in receive order."""
        batch: list[tuple[int, int, Callback, bytes]] = []
        for sub in self.subscriptions:
            if not sub.destroyed:
                sub.take(batch)
        batch.sort()  # by receive time, then arrival here (unique: nothing further compared)
        for received, _, cb, data in batch:
            cb(data, received)
        self.taken += len(batch)
        return len(batch)

    def destroy(self, take: bool = True) -> None:
        """Take what is waiting (unless not ``take``), then destroy the subscriptions and
        the timer."""
        try:
            if take:
                self.drain()
        finally:
            for sub in self.subscriptions:
                sub.destroy()
            self.node.destroy_timer(self.timer)
