"""The controller node of one side (teleop_master, teleop_slave): a thin shell over a core
:class:`~teleop_core.controllers.Controller`.

Inputs: ``<side>/joint_states`` and ``<side>/wrench`` from plant_sim (in lock-step both in one
message, ``<side>/lockstep_input``: :mod:`teleop_ros.lockstep_input`), and
``channel/to_<side>/joint_states`` (the other side's state, or its law's payload, delayed by the
relay). A law that sends more than its state (wave, TDPA, four-channel), and every task-space
law (a payload in task coordinates), publishes its payload on ``channel/from_<side>`` once per
step (:mod:`teleop_ros.channel`): a measured one as soon as
the step's state and wrench are in, a computed one after the law ran. Output:
``<side>/effort_command`` (JointState with name and effort [N m], stamped with the step it
answers), and optionally ``<side>_effort_controller/commands`` (std_msgs/Float64MultiArray, the
ros2_control JointGroupEffortController convention).

Lock-step: step k is computed once the local state and wrench stamped t_k and the relay's k-th
message have arrived (the relay sends exactly one message per step, in order). Real time: each
new local state is answered at once, with the newest remote state and wrench.

Safety (see :mod:`teleop_ros.validation`): every input is validated; a rejected remote state or
wrench leaves the previous one in use, a rejected local state is answered with the safe torque
(-b qdot of the last valid velocity). The watchdog: no valid message from the channel for
``safety.watchdog_timeout_s`` (wall time in real time, sim time in lock-step) switches to safe
mode (``safety.safe_mode``: hold the arm where it is with its own gravity compensated, or
damp only; no coupling, no adaptation) until data returns. It guards silence, not the
channel's delay: it is armed by the first valid channel message, or when that message is
overdue, the start (the first local state answered: its wall time in real time, t = 0 in
lock-step) plus the bound d-bar of the delay towards this side (d_s for the master, d_m for the
slave) plus the timeout, whichever comes first (:func:`teleop_core.safety.watchdog_for`). A
channel that never delivers trips with reason ``never connected``, a silence after messages
flowed with ``silent``. ``<side>/controller/mode`` says which mode, and
``<side>/controller/mode_events`` stamps each change with its reason (both keep the last 100
changes, so a change made while a link is cut still reaches a recorder behind it). Torques
are always within the limits and finite.
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from teleop_core.safety import safe_mode_for, watchdog_for
from teleop_core.safety import clip_torque
from teleop_core.scenario import build

from . import qos, topics
from .channel import decode_payload, payload_bytes, sends_state
from .conversions import from_stamp, side_joint_names, stamp_ns, step_of, wrench_force
from .lockstep_input import split
from .params import declare_scenario
from .validation import MAX_STEPS_AHEAD, InputGuard
from .wire import decode_joint_state, decode_wrench, encode_joint_state

__all__ = ['ControllerNode']


class ControllerNode(Node):
    def __init__(self, side: str, **kwargs: object) -> None:
        super().__init__(f'{side}_controller', **kwargs)
        self.side, self.remote = side, topics.other(side)
        self.scenario = declare_scenario(self)
        setup = build(self.scenario)
        self.controller = setup.master_controller if side == 'master' else setup.slave_controller
        # before any endpoint exists (the plant starts its clock only once every endpoint has
        # matched): a first step that loads compiled code would answer a state long gone
        self.controller.warm_up()
        self.n = self.controller.arm.n
        self.tc = self.scenario.control_period_s
        self.mode = self.scenario.graph.mode
        self.safety = self.scenario.safety
        self.limit = np.array(setup.side(side).torque_limits)
        self.names = side_joint_names(setup, side)
        self.remote_names = side_joint_names(setup, self.remote)
        self.dim = self.controller.arm.task_dim
        remote_cfg = getattr(self.scenario, self.remote)
        own_cfg = getattr(self.scenario, side)
        # what the other side's law sends (the P+d family: its state; teleop_ros.channel)
        self.remote_law = setup.slave_controller if side == 'master' else setup.master_controller
        self.remote_payload = self.remote_law.initial_payload(remote_cfg.q0_rad,
                                                              remote_cfg.qd0_rad_s)
        self.sends_payload = not sends_state(self.controller)
        self.lag = self.controller.lag
        self.last_payload = self.controller.initial_payload(own_cfg.q0_rad, own_cfg.qd0_rad_s)
        self.sent_step = -1
        self.force = np.zeros(self.dim)
        self.last_qd: np.ndarray | None = None
        # the channel towards this side: its delay bound widens the real-time clock check
        towards = setup.forward_delay if side == 'slave' else setup.backward_delay
        self.remote_age_s = float(towards.bound)
        self.remote_monotonic = not (self.scenario.delay.semantics == 'packet'
                                     and self.scenario.delay.packet.ordering == 'reorder')
        self.watchdog = watchdog_for(setup, side)
        self.safe = safe_mode_for(setup, side)
        self.safe.warm_up(own_cfg.q0_rad, own_cfg.qd0_rad_s)  # as the law, before any endpoint
        self.safe_mode: bool | None = None
        self.safe_outputs = 0
        # lock-step: the state and wrench of a step in one message (teleop_ros.lockstep_input)
        self.combined = self.mode == 'lockstep' and self.scenario.graph.lockstep_input
        if self.combined:
            self.topic_state = self.topic_wrench = self.resolve_topic_name(
                topics.lockstep_input(side))
        else:
            self.topic_state = self.resolve_topic_name(topics.joint_states(side))
            self.topic_wrench = self.resolve_topic_name(topics.wrench(side))
        self.topic_remote = self.resolve_topic_name(topics.to_side(side))
        rel = self.scenario.graph.realtime_reliability
        q = qos.for_mode(self.mode, rel)
        self.pub = self.create_publisher(JointState, topics.effort_command(side), q)
        self.topic_cmd = self.resolve_topic_name(topics.effort_command(side))
        self.pub_channel = (self.create_publisher(JointState, topics.from_side(side), q)
                            if self.sends_payload else None)
        self.pub_ros2c = (self.create_publisher(Float64MultiArray,
                                                topics.ros2_control_commands(side), q)
                          if self.scenario.graph.ros2_control_commands else None)
        # lock-step: transient-local like every per-step topic, so an observer that matches a
        # moment late still gets the first ones (a lost one left 10 steps of norms unfilled)
        diag_qos = qos.LOCKSTEP if self.mode == 'lockstep' else qos.OBSERVER
        self.pub_diag = self.create_publisher(Float64MultiArray,
                                              topics.controller_diagnostics(side), diag_qos)
        self.pub_mode = self.create_publisher(String, topics.controller_mode(side), qos.EVENTS)
        self.pub_mode_event = self.create_publisher(
            DiagnosticArray, topics.controller_mode_events(side), qos.EVENTS)
        self.guard = InputGuard(self, setup, self._status)
        self.states: dict[int, JointState] = {}
        # (None: the step's lock-step input was rejected as a whole; its state is the message)
        self.wrenches: dict[int, WrenchStamped | None] = {}
        self.remotes: deque[JointState] = deque()
        self.next_step = 0
        qn = qos.reader_for_mode(self.mode, newest=True, reliability=rel, fresh=True)
        # raw: the bytes are decoded by teleop_ros.wire (a third of rclpy's cost per message)
        if self.combined:
            self.create_subscription(JointState, topics.lockstep_input(side), self.on_input,
                                     qn, raw=True)
        else:
            self.create_subscription(JointState, topics.joint_states(side), self.on_state, qn,
                                     raw=True)
            self.create_subscription(WrenchStamped, topics.wrench(side), self.on_wrench, qn,
                                     raw=True)
        self.create_subscription(JointState, topics.to_side(side), self.on_remote, qn, raw=True)
        self.get_logger().info(f'{side} controller {self.controller.name} ready ({self.mode}); '
                               f'torque limits {list(self.limit)} N m, watchdog '
                               f'{self.safety.watchdog_timeout_s:g} s, armed by the first '
                               'channel message (due within the delay bound '
                               f'{self.watchdog.delay_bound_s:g} s of the start)')

    @property
    def rejected(self) -> int:
        return self.guard.total_rejected

    def _status(self) -> dict[str, object]:
        return {'mode': 'safe' if self.safe_mode else 'normal',
                'watchdog_trips': self.watchdog.trips,
                'safe_outputs': self.safe_outputs,
                'torque_saturations': self.controller.saturations,
                'steps_answered': self.next_step}

    def _now(self) -> float:
        return time.monotonic()

    # ---- inputs
    def _lockstep_key(self, topic: str, msg: JointState | WrenchStamped,
                      pending: dict[int, object]) -> int | None:
        k = self.guard.step(topic, msg.header.stamp)
        if k is None:
            return None
        if k < self.next_step or k in pending:
            self.guard.reject(topic, 'stamp_backwards', f'step {k} already received or answered')
            return None
        if k > self.next_step + MAX_STEPS_AHEAD:
            self.guard.reject(topic, 'wrong_clock', f'step {k} is more than {MAX_STEPS_AHEAD} '
                              f'steps ahead of step {self.next_step}')
            return None
        return k

    def on_state(self, data: bytes) -> None:
        msg = self.guard.decode(self.topic_state, decode_joint_state, data)
        if msg is None:
            return
        if self.mode == 'lockstep':
            k = self._lockstep_key(self.topic_state, msg, self.states)
            if k is not None:
                self.states[k] = msg
                self._lockstep()
            return
        ns = self.guard.stamp_ok(self.topic_state, msg.header.stamp)
        if ns is None:
            self._publish_safe(self.get_clock().now().to_msg())
            return
        self._answer(msg, self._now())

    def on_input(self, data: bytes) -> None:
        """Lock-step: a step's state and wrench in one message (``graph.lockstep_input``)."""
        msg = self.guard.decode(self.topic_state, decode_joint_state, data)
        if msg is None:
            return
        k = self._lockstep_key(self.topic_state, msg, self.states)
        if k is None:
            return
        parts = split(self.guard, self.topic_state, msg)
        # not of the input's layout (rejected): the step is answered with the safe torque
        self.states[k], self.wrenches[k] = (msg, None) if parts is None else parts
        self._lockstep()

    def on_wrench(self, data: bytes) -> None:
        msg = self.guard.decode(self.topic_wrench, decode_wrench, data)
        if msg is None:
            return
        if self.mode == 'lockstep':
            k = self._lockstep_key(self.topic_wrench, msg, self.wrenches)
            if k is not None:
                self.wrenches[k] = msg
                self._lockstep()
            return
        ns = self.guard.stamp_ok(self.topic_wrench, msg.header.stamp)
        if ns is None:
            return
        f = self.guard.force(self.topic_wrench, msg, self.dim)
        if f is not None:
            self.guard.accept(self.topic_wrench, ns)
            self.force = f

    def on_remote(self, data: bytes) -> None:
        msg = self.guard.decode(self.topic_remote, decode_joint_state, data)
        if msg is None:
            return
        if self.mode == 'lockstep':
            self.remotes.append(msg)
            self._lockstep()
            return
        self._take_remote(msg, self._now())

    def _take_remote(self, msg: JointState, now: float) -> None:
        ns = self.guard.stamp_ok(self.topic_remote, msg.header.stamp,
                                 extra_age_s=self.remote_age_s, monotonic=self.remote_monotonic)
        if ns is None:
            return
        if sends_state(self.remote_law):
            arr = self.guard.joint_values(self.topic_remote, msg, self.remote_names, self.remote)
            payload = None if arr is None else self.remote_law.state_payload(*arr)
        else:
            payload = decode_payload(self.guard, self.topic_remote, msg, self.remote_law,
                                     self.remote_names, self.remote)
        if payload is None:
            return
        self.guard.accept(self.topic_remote, ns)
        self.remote_payload = payload
        self.watchdog.feed(now)

    def _lockstep(self) -> None:
        while True:
            k = self.next_step
            if k not in self.states or k not in self.wrenches:
                return
            if self.sends_payload and self.lag == 0 and self.sent_step < k:
                # a measured payload leaves before the remote one is needed (no deadlock at
                # zero delay)
                self._send(self.states[k].header.stamp, self._measured_payload(
                    self.states[k], self.wrenches[k]))
            # a computed payload's step 0 is the initial one: the relay sends none for it
            if not self.remotes and not (self.lag and k == 0
                                         and not sends_state(self.remote_law)):
                return
            state, wrench = self.states.pop(k), self.wrenches.pop(k)
            remote = self.remotes.popleft() if self.remotes and not (
                self.lag and k == 0 and not sends_state(self.remote_law)) else None
            t_k = k * self.tc
            f = None if wrench is None else self.guard.force(self.topic_wrench, wrench, self.dim)
            if f is not None:
                if not self.combined:  # (a lock-step input is counted with its state)
                    self.guard.accept(self.topic_wrench)
                self.force = f
            if remote is not None:
                self._take_remote(remote, t_k)
            else:
                self.watchdog.feed(t_k)
            if wrench is None:  # a rejected lock-step input: no state to use
                self._publish_safe(state.header.stamp)
                self._send_computed(state.header.stamp)
            else:
                self._answer(state, t_k)
            self.next_step = k + 1

    def _measured_payload(self, state: JointState, wrench: WrenchStamped | None
                          ) -> np.ndarray:
        """This side's measured payload (lag 0) from a state and wrench not yet validated:
        the last one sent when they are not usable (the guard judges them when answered)."""
        if wrench is None:
            return self.last_payload
        try:
            q = np.array(state.position, dtype=np.float64)
            qd = np.array(state.velocity, dtype=np.float64)
            f = wrench_force(wrench, self.dim)
        except (TypeError, ValueError):
            return self.last_payload
        if (list(state.name) != self.names or q.shape != (self.n,) or qd.shape != (self.n,)
                or not np.all(np.isfinite(np.concatenate([q, qd, f])))):
            return self.last_payload
        return self.controller.emit(q, qd, f)

    def _send(self, stamp: object, payload: np.ndarray) -> None:
        """Publish this side's channel payload for the step stamped ``stamp``."""
        if self.pub_channel is None:
            return
        self.last_payload = payload
        self.sent_step = step_of(stamp, self.tc)
        self.pub_channel.publish(payload_bytes(self.controller, self.names,
                                               from_stamp(stamp), payload))

    def _send_computed(self, stamp: object) -> None:
        """When the law did not run (safe torque): a computed payload's (lag 1) last value
        again, so that a lock-step channel still gets one per step."""
        if self.sends_payload and self.lag:
            self._send(stamp, self.last_payload)

    # ---- output
    def _set_mode(self, safe: bool, now: float, q: np.ndarray) -> None:
        if safe == self.safe_mode:
            return
        first = self.safe_mode is None
        self.safe_mode = safe
        if safe:
            self.safe.enter(q)
        word = 'safe' if safe else 'normal'
        dog = self.watchdog
        silent = max(dog.silent_for(now), 0.0)
        self.pub_mode.publish(String(data=word))
        event = DiagnosticArray()
        event.header.stamp = self.get_clock().now().to_msg()
        event.status = [DiagnosticStatus(
            level=DiagnosticStatus.WARN if safe else DiagnosticStatus.OK,
            name=f'{self.get_name()} mode', message=word,
            values=[KeyValue(key='silent_for_s', value=f'{silent:.6f}'),
                    KeyValue(key='watchdog_trips', value=str(dog.trips)),
                    KeyValue(key='reason', value=dog.state)])]
        self.pub_mode_event.publish(event)
        # (the log lines keep 'safe mode: no data' and 'normal mode': test/node_logs.py)
        if safe and dog.reason == dog.NEVER_CONNECTED:
            self.get_logger().warn(f'safe mode: no data from the channel since the start, '
                                   f'{silent:.3f} s ago: never connected (first message due '
                                   f'within the delay bound {dog.delay_bound_s:g} s, watchdog '
                                   f'{dog.timeout_s:g} s); safe mode {self.safety.safe_mode}, '
                                   'no coupling')
        elif safe:
            self.get_logger().warn(f'safe mode: no data from the channel for {silent:.3f} s '
                                   f'(silent; watchdog {dog.timeout_s:g} s); safe mode '
                                   f'{self.safety.safe_mode}, no coupling')
        elif first:
            self.get_logger().info('normal mode' + ('' if dog.connected else
                                   '; waiting for the first channel message (the watchdog '
                                   f'trips if none within {dog.overdue_at - now:g} s)'))
        else:
            self.get_logger().info('channel data is back: normal mode')

    def _publish(self, stamp: object, tau: np.ndarray) -> None:
        # stamped with the step it answers
        self.pub.publish(encode_joint_state(self.names, stamp.sec, stamp.nanosec, effort=tau))
        self.guard.sent(self.topic_cmd)
        if self.pub_ros2c is not None:
            self.pub_ros2c.publish(Float64MultiArray(data=[float(v) for v in tau]))

    def _publish_safe(self, stamp: object, q: np.ndarray | None = None) -> None:
        """The safe torque (safety.safe_mode); without a valid local position, damping from
        the last valid velocity."""
        self.safe_outputs += 1
        self._publish(stamp, self.safe.torque(q, self.last_qd))

    def _answer(self, state: JointState, now: float) -> None:
        arr = self.guard.joint_values(self.topic_state, state, self.names, self.side)
        if arr is None:
            self._publish_safe(state.header.stamp)
            self._send_computed(state.header.stamp)
            return
        self.guard.accept(self.topic_state, stamp_ns(state.header.stamp))
        q, qd = arr
        self.last_qd = qd
        safe = self.watchdog.check(now)
        self._set_mode(safe, now, q)
        if safe:
            self._publish_safe(state.header.stamp, q)
            self._send_computed(state.header.stamp)
            return
        if self.sends_payload and self.lag == 0 and self.mode != 'lockstep':
            self._send(state.header.stamp, self.controller.emit(q, qd, self.force))
        # the estimates' norms before this step's update, on the steps that report them
        k = step_of(state.header.stamp, self.tc)
        report = k % self.scenario.graph.diagnostics_every == 0
        norms = self.controller.estimate_norms() if report else None
        tau = self.controller.step(q, qd, self.remote_payload, self.force)
        if not math.isfinite(sum(map(abs, tau))):  # NaN and Inf propagate through the sum
            self.guard.reject(self.topic_state, 'non_finite', 'the control law gave a non-finite '
                              'torque for this input; safe torque instead')
            self._publish_safe(state.header.stamp)
            self._send_computed(state.header.stamp)
            return
        if self.sends_payload and self.lag:  # a computed payload: after the law ran
            self._send(state.header.stamp, self.controller.emit(q, qd, self.force))
        tau, _ = clip_torque(tau, self.limit)  # the core limits it already; never trust one layer
        if norms is not None:
            # [t_s, estimate norm 1, estimate norm 2, torque saturations, rejected messages]
            self.pub_diag.publish(Float64MultiArray(data=[
                stamp_ns(state.header.stamp) * 1e-9, norms[0], norms[1],
                float(self.controller.saturations), float(self.rejected)]))
        self._publish(state.header.stamp, tau)

    def destroy_node(self) -> None:
        self.guard.publish_final()  # the final counts, into a recording too
        super().destroy_node()

