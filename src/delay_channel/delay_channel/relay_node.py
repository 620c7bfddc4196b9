"""``ros2 run delay_channel relay``: the communication channel between the two sides.

Forwards ``master/joint_states`` to ``channel/to_slave/joint_states`` delayed by d_m(t), and
``slave/joint_states`` to ``channel/to_master/joint_states`` delayed by d_s(t) (in lock-step,
the state part of ``<side>/lockstep_input``, the same message:
:mod:`teleop_ros.lockstep_input`), through the
core's :class:`~teleop_core.delay.DelayLine` (the monolithic simulation's rule). A delayed
message keeps the sender's stamp, so receive time minus stamp is the delay applied. For every
message it forwards, it publishes ``channel/delays/to_<side>`` (geometry_msgs/Vector3Stamped,
stamped with the receive time, in lock-step the step the sample answers): x = requested delay
[s], y = applied delay [s], z = stamp of the forwarded sample's state [s] (the initial sample:
0, or -T for a computed payload, which stands for the step before the first).

Lock-step: the relay forwards exactly one message per step, in step order: the one visible at
t_k (the initial state, stamped 0, until the first sample is old enough). With lookahead
(``graph.lookahead``, on by default) it may answer step k + L as soon as the incoming state of
step k is in, L = :func:`~teleop_core.delay.lookahead_steps` of the direction's delay (its
lower bound in control periods): no later sample can be visible by then, so the answer is
the monolithic run's and the relay is off the critical path (each side's plant-controller
loop runs without waiting for it). It answers in batches of up to ``ANSWER_BATCH`` steps
(at most L / 2), which its receiver takes in one wake-up. With L at least
``DRAIN_LOOKAHEAD_S`` in both directions (0.05 s; the paper's is 0.1 s) it also reads its
inputs in batches, every 5 ms (:mod:`teleop_ros.drain`): it is off the critical path, so one
wake-up per incoming state would buy nothing. L = 0 (zero delay): one step at a time.
Real time: a wall-clock timer at twice the control rate forwards each sample when it becomes
visible.

A law that sends more than its arm's state (wave variables, TDPA, four-channel), and every
task-space law (its payload is in task coordinates), has its controller publish
``channel/from_<side>``; the relay then delays that instead, through the
same DelayLine (:mod:`teleop_ros.channel` documents the fields). A computed payload (``lag``
1) counts as sent one control period after its stamp: in lock-step the message of step k
yields the one visible at t_k+1 (step 0's is the initial payload, which the receiver has).

Every incoming state is validated (:mod:`teleop_ros.validation`); a rejected one is not
forwarded (in lock-step the step is still answered, with the sample visible before it), so
the channel never carries a message its receiver would have to reject.
"""

from __future__ import annotations

import math
import sys

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from teleop_core.delay import DelayLine, lookahead_steps
from teleop_core.scenario import build
from teleop_ros import qos, topics
from teleop_ros.channel import decode_payload, input_topic, payload_bytes, sends_state
from teleop_ros.conversions import joint_state_bytes, side_joint_names, stamp_parts
from teleop_ros.drain import DRAIN_PERIOD_S, Drain
from teleop_ros.lockstep_input import split, state_bytes
from teleop_ros.params import declare_scenario
from teleop_ros.runner import give_way_to_the_clock, realtime_priority, run_node
from teleop_ros.validation import InputGuard
from teleop_ros.wire import decode_joint_state, encode_vector3_stamped

#: Lock-step with lookahead: the relay answers steps in batches of up to this many (at most
#: half the lookahead, so at least half of it stays ahead of the receiver). A batch reaches the
#: receiving controller in one wake-up instead of one per step: the same messages, fewer
#: thread switches. The run's last step is answered at once.
ANSWER_BATCH = 10
#: Lock-step: with a lookahead of at least this long in both directions [s], the relay reads
#: its inputs in batches (teleop_ros.drain, every DRAIN_PERIOD_S) instead of one wake-up per
#: message: it then answers at most a drain period late, while the receivers are L steps
#: from needing an answer (a graph would have to step faster than this / DRAIN_PERIOD_S
#: times real time, 10x, to wait for it)
DRAIN_LOOKAHEAD_S = 10 * DRAIN_PERIOD_S

# direction: (sender side, receiver side)
DIRECTIONS = {'forward': ('master', 'slave'), 'backward': ('slave', 'master')}


class Relay(Node):
    def __init__(self, **kwargs: object) -> None:
        super().__init__('delay_channel', **kwargs)
        self.scenario = scn = declare_scenario(self)
        setup = build(scn)
        self.tc = scn.control_period_s
        self.mode = scn.graph.mode
        self.names = {side: side_joint_names(setup, side) for side in ('master', 'slave')}
        self.guard = InputGuard(self, setup)
        self.laws = {'master': setup.master_controller, 'slave': setup.slave_controller}
        # lock-step: a state comes with its wrench (teleop_ros.lockstep_input)
        self.combined = self.mode == 'lockstep' and scn.graph.lockstep_input
        self.inputs = {d: input_topic(self.laws[src], src, self.combined)
                       for d, (src, _) in DIRECTIONS.items()}
        self.topic_in = {d: self.resolve_topic_name(t) for d, t in self.inputs.items()}
        self.last_step = {d: -1 for d in DIRECTIONS}
        # lock-step: the last step answered per direction (a computed payload's step 0 is the
        # receiver's initial one) and how far ahead of the incoming step it may answer
        self.answered = {d: (0 if self.laws[src].lag else -1)
                         for d, (src, _) in DIRECTIONS.items()}
        self.lookahead = {d: lookahead_steps(setup.forward_delay if d == 'forward'
                                             else setup.backward_delay, self.tc)
                          if scn.graph.lookahead else 0 for d in DIRECTIONS}
        self.batch = {d: max(1, min(ANSWER_BATCH, la // 2)) for d, la in self.lookahead.items()}
        self.batches = {d: 0 for d in DIRECTIONS}  # lock-step: answer batches sent
        self.observed = scn.graph.expected_observers > 0  # the delay records are for them
        drained = (self.mode == 'lockstep' and
                   min(self.lookahead.values()) * self.tc >= DRAIN_LOOKAHEAD_S - 1e-12)
        self.drain = Drain(self) if drained else None
        # the run's last step (none for an endless run): a computed payload's answer to the
        # last state would be for a step that never comes
        self.final_step = (round(scn.duration_s / self.tc) if math.isfinite(scn.duration_s)
                           else None)
        rel = scn.graph.realtime_reliability
        q = qos.for_mode(self.mode, rel)
        pk = scn.delay.packet
        self.lines: dict[str, DelayLine] = {}
        self.pub: dict[str, object] = {}
        self.topic_out: dict[str, str] = {}
        self.pub_delay: dict[str, object] = {}
        self.last_sent: dict[str, float] = {}
        self.t0: float | None = None
        for i, (direction, (src, dst)) in enumerate(DIRECTIONS.items()):
            profile = setup.forward_delay if direction == 'forward' else setup.backward_delay
            arm = getattr(scn, src)
            law = self.laws[src]
            # the line holds the bytes as they came (and the initial sample serialized): the
            # relay forwards what it was sent
            if sends_state(law):  # (the sender's own joint count: a pair's two may differ)
                initial = joint_state_bytes(self.names[src], 0.0, arm.q0_rad, arm.qd0_rad_s,
                                            [0.0] * len(self.names[src]))
            else:
                initial = payload_bytes(law, self.names[src], 0.0,
                                        law.initial_payload(arm.q0_rad, arm.qd0_rad_s))
            self.lines[direction] = DelayLine(
                profile, initial, semantics=scn.delay.semantics, period_s=self.tc,
                loss_probability=pk.loss_probability, ordering=pk.ordering, seed=pk.seed + i)
            self.pub[direction] = self.create_publisher(JointState, topics.to_side(dst), q)
            self.topic_out[direction] = self.resolve_topic_name(topics.to_side(dst))
            self.pub_delay[direction] = self.create_publisher(Vector3Stamped,
                                                              topics.delays_to(dst), q)
            self.last_sent[direction] = -math.inf
            reader = qos.reader_for_mode(self.mode, reliability=rel, fresh=True)
            if self.drain is not None:
                self.drain.subscribe(JointState, self.inputs[direction], reader,
                                     lambda m, _ns, d=direction: self.on_state(d, m))
            else:
                self.create_subscription(JointState, self.inputs[direction],
                                         lambda m, d=direction: self.on_state(d, m), reader,
                                         raw=True)
        if self.scenario.graph.mode == 'realtime':
            realtime_priority(self, self.scenario.graph.realtime_priority)
        if self.mode == 'realtime':
            # release due samples at twice the control rate: at most half a period late
            self.create_timer(self.tc / 2.0, self.realtime_tick)
        ahead = (f', lookahead {self.lookahead["forward"]}/{self.lookahead["backward"]} steps'
                 + (', inputs read in batches' if self.drain is not None else '')
                 if self.mode == 'lockstep' else '')
        self.get_logger().info(f'relay: d_m {setup.forward_delay.describe()}, d_s '
                               f'{setup.backward_delay.describe()}, {scn.delay.semantics} '
                               f'semantics, {self.mode}{ahead}')

    def destroy_node(self) -> None:
        if self.drain is not None:  # (what is still waiting would answer no one now)
            self.drain.destroy(take=False)
        self.guard.publish_final()
        super().destroy_node()

    @property
    def rejected(self) -> int:
        return self.guard.total_rejected

    def on_state(self, direction: str, data: bytes) -> None:
        line, topic = self.lines[direction], self.topic_in[direction]
        src = DIRECTIONS[direction][0]
        msg = self.guard.decode(topic, decode_joint_state, data)
        if msg is None:
            return
        if self.mode == 'lockstep':
            k = self.guard.step(topic, msg.header.stamp)
            if k is None:
                return
            if k <= self.last_step[direction]:
                self.guard.reject(topic, 'stamp_backwards', f'step {k} already forwarded')
                return
            self.last_step[direction] = k
            t = k * self.tc  # the grid time, as the core has it
            lag = self.laws[src].lag * self.tc  # a computed payload leaves a period later
            data = self._checked(topic, msg, src, data)
            if data is not None:
                self.guard.accept(topic)
                if lag:
                    line.push(t + lag, data)
                else:  # on the grid: the profile's cached value at step k
                    line.push(t, data, line.profile.on_grid(k, self.tc))
            # lag: this message answers step k + 1 at the receiver; the record of step 0
            # (the receiver's initial payload) comes with the first message
            lag_steps = self.laws[src].lag
            if lag_steps and k == 0:
                self._record(direction, 0.0, 0.0, -math.inf, 0)
            # lookahead: nothing sent after this message can be visible before step
            # k + lag + L, so every step up to it is answered now
            last = k + lag_steps + self.lookahead[direction]
            if self.final_step is not None:
                last = min(last, self.final_step)
            if last - self.answered[direction] < self.batch[direction] and last != self.final_step:
                return  # answered in batches (see ANSWER_BATCH)
            self.batches[direction] += last > self.answered[direction]
            for m in range(self.answered[direction] + 1, last + 1):
                t_out = m * self.tc
                stamp, out = line.visible(t_out, line.profile.on_grid(m, self.tc))
                self.pub[direction].publish(out)
                self.guard.sent(self.topic_out[direction])
                self._record(direction, t_out, t_out, stamp, m)
            self.answered[direction] = max(self.answered[direction], last)
            return
        ns = self.guard.stamp_ok(topic, msg.header.stamp)
        if ns is None or self._checked(topic, msg, src, data) is None:
            return
        self.guard.accept(topic, ns)
        stamp = ns * 1e-9
        if self.t0 is None:
            self.t0 = stamp
        sent = stamp - self.t0 + self.laws[src].lag * self.tc
        line.push(sent, data, line.profile.at(sent) if line.semantics == 'packet' else None)

    def _checked(self, topic: str, msg: JointState, src: str, data: bytes) -> bytes | None:
        """What to delay of a valid incoming message (the bytes as they came; of a lock-step
        input, its state as plant_sim's joint states), or None (rejected and counted)."""
        law = self.laws[src]
        if not sends_state(law):
            ok = decode_payload(self.guard, topic, msg, law, self.names[src], src) is not None
            return data if ok else None
        if not self.combined:
            ok = self.guard.joint_values(topic, msg, self.names[src], src) is not None
            return data if ok else None
        parts = split(self.guard, topic, msg)
        if parts is None or self.guard.joint_values(topic, parts[0], self.names[src],
                                                     src) is None:
            return None
        return state_bytes(parts[0])

    def _forward(self, direction: str, t: float, recv_t: float, stamp: float,
                 msg: bytes) -> None:
        self.pub[direction].publish(msg)
        self.guard.sent(self.topic_out[direction])
        self._record(direction, t, recv_t, stamp)

    def _record(self, direction: str, t: float, recv_t: float, stamp: float,
                step: int | None = None) -> None:
        """The delay record of the sample in effect at t (``step``: t's step in lock-step),
        stamped ``recv_t`` [s]: ``stamp`` is its DelayLine time
        (when it counts as sent: a computed payload a period after its state), -inf for the
        initial one. z is the stamp of its state (the initial one's is 0 for a measured payload,
        -T for a computed one: it stands for the step before the first). Not built when no
        one listens and no observer is expected (``graph.expected_observers``; a graph
        without observers: two messages a step saved). An expected observer counts even
        before this writer has matched it: plant_sim waits until its own writers have, and a
        reader that has matched this writer may not yet be matched from this side (with
        lookahead the first L records are sent at step 0); the writer's transient-local
        history keeps them for it."""
        if not self.observed and self.pub_delay[direction].get_subscription_count() == 0:
            return
        lag = self.laws[DIRECTIONS[direction][0]].lag * self.tc
        sent = 0.0 if stamp == -math.inf else stamp
        profile = self.lines[direction].profile
        requested = profile.at(t) if step is None else profile.on_grid(step, self.tc)
        self.pub_delay[direction].publish(encode_vector3_stamped(
            '', *stamp_parts(recv_t), float(requested), t - sent, sent - lag))

    def realtime_tick(self) -> None:
        if self.t0 is None:
            return
        now = self.get_clock().now().nanoseconds * 1e-9 - self.t0
        for direction, line in self.lines.items():
            # sample semantics: the profile now (packets were given theirs when sent)
            stamp, msg = line.visible(now, line.profile.at(now) if line.semantics == 'sample'
                                      else None)
            if stamp > self.last_sent[direction]:
                self.last_sent[direction] = stamp
                self._forward(direction, now, now + self.t0, stamp, msg)


def main(args: list[str] | None = None) -> int:
    return run_node(lambda: give_way_to_the_clock(Relay()), 'delay_channel', args)


if __name__ == '__main__':
    sys.exit(main())
