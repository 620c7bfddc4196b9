"""``ros2 run plant_sim plant_sim``: both arms, the operator and the environment.

A thin shell over the plant core (:class:`plant_sim.core.PlantCore`, around
:class:`teleop_core.simulation.Plant`) and one of two clocks (:mod:`plant_sim.clocks`:
lock-step or real time, ``graph.mode``). Publishes ``<side>/joint_states`` (position [rad],
velocity [rad/s], effort = the torque being applied [N m]), ``<side>/wrench`` (F_h on the master,
F_e on the slave [N]) and, in lock-step, ``/clock``. It applies ``<side>/effort_command`` with
a zero-order hold. In lock-step (``graph.lockstep_input``, the default) the controllers and the
relay read ``<side>/lockstep_input``, the state and wrench of a step in one message
(:mod:`teleop_ros.lockstep_input`), and the joint states and wrenches go to their subscribers
only (observers: recorders, Foxglove, a collector).

In a task-space run (``setup.task_space``) it also publishes each side's tip, per step and
stamped as the step's joint state: ``<side>/ee_pose`` (geometry_msgs/PoseStamped) and
``<side>/ee_twist`` (geometry_msgs/TwistStamped), in the side's base frame
``<side>/<base link>`` (:mod:`plant_sim.tip`), to their subscribers only (an observer's reader
matches before the step that needs it: the recorder subscribes to them before the joint states
plant_sim waits for). A joint-space run has neither topic.

It takes its first step once every reader and writer the graph's node list
(:mod:`teleop_ros.graph`) gives for its topics has matched, and the ``graph.expected_observers``
on the topics observers read; until ``graph.startup_timeout_s``, then it stops with status 1
naming what is missing.

Safety: every command is validated (:mod:`teleop_ros.validation`) and clipped to the torque
limits (saturations counted); the clocks say what replaces a bad or missing one.

``graph.plant_sides`` ``master`` or ``slave`` makes this process simulate and publish one side
only, and read only that side's command: one plant per host when the two sides run on
different machines, or two plants on one machine (``graph.plant_per_side``, teleop-launch).
In lock-step each then advances as soon as its own side's command is in: with the relay's
lookahead the two plant-controller loops run in parallel, and the results are the same to the
bit (the arms are independent given their torques). The plant with the master side owns
``/clock``. With ``graph.master_from_bag`` the master side is published from a replay source
(:mod:`plant_sim.replay`) and only the slave arm is integrated.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, Sequence

import numpy as np
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from teleop_core.descriptions import prefixed_urdf
from teleop_core.scenario import build
from teleop_ros import graph, qos, topics
from teleop_ros.conversions import side_joint_names, stamp_parts, tip_frame_id
from teleop_ros.lockstep_input import input_bytes
from teleop_ros.params import ParameterError, declare_scenario
from teleop_ros.runner import delivered, run_node
from teleop_ros.validation import InputGuard
from teleop_ros.wire import (decode_joint_state, encode_clock, encode_joint_state,
                             encode_pose_stamped, encode_twist_stamped, encode_wrench)

from .clocks import LockStepClock, RealTimeClock
from .core import SIDES, PlantCore
from .replay import ReplaySource, open_source
from .tip import tips

__all__ = ['PlantSim', 'side_plant', 'main']


class PlantSim(Node):
    def __init__(self, name: str = 'plant_sim', replay: ReplaySource | None = None,
                 **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.scenario = scn = declare_scenario(self)
        self.setup = build(scn)
        choice = scn.graph.plant_sides  # (one side with a replayed master: refused)
        self.core = PlantCore(self.setup, SIDES if choice == 'both' else (choice,))
        self.plant = self.core.plant  # before any endpoint, its compiled code loaded
        self.tc, self.mode = scn.control_period_s, scn.graph.mode
        self.simulated = self.core.simulated
        duration = scn.duration_s
        #: the run's steps (an endless run: inf; a replayed side: at most the recording's)
        self.steps: float = round(duration / self.tc) if math.isfinite(duration) else math.inf
        #: the sides commanded here (the simulated ones whose controller runs)
        self.sides = tuple(s for s in self.simulated if s in graph.command_sides(scn))
        self.combined = self.mode == 'lockstep' and scn.graph.lockstep_input
        replay = replay if replay is not None else self._open_replay()
        #: the sides published from a replay source instead of integrated
        self.replayed = {s: replay for s in self.simulated
                         if replay is not None and replay.side == s}
        self.names = {s: side_joint_names(self.setup, s) for s in SIDES}
        self.frames = {s: tip_frame_id(self.setup, s) for s in SIDES}
        self._create_publishers()
        self.guard = InputGuard(self, self.setup, self._status)
        self.topic_cmd = {s: self.resolve_topic_name(topics.effort_command(s)) for s in SIDES}
        reader = qos.reader_for_mode(self.mode, reliability=scn.graph.realtime_reliability)
        self.subs = {s: self.create_subscription(
            JointState, topics.effort_command(s), lambda m, s=s: self.on_command(s, m), reader,
            raw=True) for s in self.sides}
        #: the graph's nodes that read each topic and write each command (teleop_ros.graph)
        self.readers = graph.plant_readers(self.setup, self.simulated)
        self.writers = graph.plant_writers(self.setup, self.sides)
        self.done, self.exit_code, self.started = False, 0, False
        self.published = 0  # steps published (each: the joint states and wrenches of a side)
        #: task-space runs: the steps whose tip (ee_pose, ee_twist) each side published
        self.published_ee = {s: 0 for s in self.tips}
        self.t_created = time.monotonic()
        self.t_first_wall = self.t_end_wall = 0.0
        self.clock = (LockStepClock if self.mode == 'lockstep' else RealTimeClock)(self)
        self.ready_timer = self.create_timer(0.02, self.check_ready)
        arms = '' if self.simulated == SIDES else f', the {self.simulated[0]} arm only'
        self.get_logger().info(f'plant_sim: {scn.name}, {self.steps} steps of '
                               f'{self.tc * 1e3:g} ms, {self.mode}{arms}; waiting for the graph')

    def _open_replay(self) -> ReplaySource | None:
        bag = self.scenario.graph.master_from_bag
        if not bag:
            return None
        if self.mode != 'lockstep':
            raise ParameterError('graph.master_from_bag', bag, 'lock-step mode')
        source = open_source(bag, self.tc, self.combined)
        if source.last_step < self.steps:
            self.get_logger().warn(f'the bag covers {source.last_step * self.tc:g} s; '
                                   'running that long')
            self.steps = source.last_step
        self.get_logger().info(f'{source.side} side replayed from {bag} '
                               f'({source.last_step + 1} steps)')
        return source

    def _create_publishers(self) -> None:
        q = qos.for_mode(self.mode, self.scenario.graph.realtime_reliability)
        # the topics of the sides simulated here only (two plants: each side has one writer)
        self.pub_js = {s: self.create_publisher(JointState, topics.joint_states(s), q)
                       for s in self.simulated}
        self.pub_w = {s: self.create_publisher(WrenchStamped, topics.wrench(s), q)
                      for s in self.simulated}
        # lock-step: state and wrench in one message for the controllers and the relay; the
        # two topics above then go to their own subscribers only (teleop_ros.lockstep_input)
        self.pub_in = ({s: self.create_publisher(JointState, topics.lockstep_input(s), q)
                        for s in self.simulated} if self.combined else {})
        self.pub_clock = (self.create_publisher(Clock, topics.CLOCK, q)
                          if self.mode == 'lockstep' and 'master' in self.simulated else None)
        # a task-space run: each side's tip, pose and twist (none in joint space)
        self.tips = tips(self.setup, self.simulated)
        self.pub_ee = {s: (self.create_publisher(PoseStamped, topics.ee_pose(s), q),
                           self.create_publisher(TwistStamped, topics.ee_twist(s), q))
                       for s in self.tips}
        # each URDF arm's description, as robot_state_publisher publishes it (a bag carries it),
        # its links named <side>/<link> as the graph's frames are (both arms may be one robot)
        self.pub_description = {}
        for s in self.simulated:
            side = self.setup.side(s)
            text = (side.kind or self.setup.kind).source_description(side.arm)
            if text:
                pub = self.create_publisher(String, topics.robot_description(s), qos.LATCHED)
                pub.publish(String(data=prefixed_urdf(text, f'{s}/')))
                self.pub_description[s] = pub

    @property
    def rejected(self) -> int:
        return self.guard.total_rejected

    @property
    def saturations(self) -> dict[str, int]:
        return self.core.saturations

    # the real-time clock's state, by the names a caller driving the node itself uses
    @property
    def realtime(self) -> RealTimeClock:
        if not isinstance(self.clock, RealTimeClock):
            raise AttributeError('a lock-step plant has no real-time clock')
        return self.clock

    @property
    def latest(self) -> dict[str, np.ndarray]:
        return self.realtime.latest

    @property
    def last_command_wall(self) -> dict[str, float]:
        return self.realtime.last_command_wall

    @last_command_wall.setter
    def last_command_wall(self, value: dict[str, float]) -> None:
        self.realtime.last_command_wall = value

    def realtime_tick(self) -> None:
        self.realtime.tick()

    def _status(self) -> dict[str, object]:
        out: dict[str, object] = {'step': self.plant.k}
        # the recorder expects this many messages on each state topic of a real-time run
        out.update({f'{s} published_steps': self.published for s in self.simulated})
        out.update({f'{s} published_ee_steps': n for s, n in self.published_ee.items()})
        out.update(self.clock.status())
        for s in self.simulated:
            out[f'{s} torque_saturations'] = self.core.saturations[s]
            out[f'{s} safe_commands'] = self.core.safe_commands[s]
            out[f'{s} command_timeouts'] = self.core.command_timeouts[s]
        return out

    # start-up: never step before every endpoint is matched
    def unmatched(self) -> list[str]:
        """What has not matched yet: each topic short of its readers (the graph's, and on a
        topic observers read, the observers), each command short of its writers."""
        extra = self.scenario.graph.expected_observers
        # (topic, publisher, read by the observers)
        outputs = [(topics.joint_states(s), p, True) for s, p in self.pub_js.items()]
        outputs += [(topics.wrench(s), p, True) for s, p in self.pub_w.items()]
        outputs += [(topics.lockstep_input(s), p, False) for s, p in self.pub_in.items()]
        if self.pub_clock is not None:
            outputs.append((topics.CLOCK, self.pub_clock, True))
        missing = []
        for topic, pub, observed in outputs:
            who = list(self.readers.get(topic, ())) + ([f'{extra} observers']
                                                        if observed and extra else [])
            want = len(self.readers.get(topic, ())) + (extra if observed else 0)
            if pub.get_subscription_count() < want:
                missing.append(f'{topic}: {pub.get_subscription_count()} of {want} readers '
                               f'({", ".join(who)})')
        for s, sub in self.subs.items():
            who = list(self.writers.get(topics.effort_command(s), ()))
            if sub.get_publisher_count() < len(who):
                missing.append(f'{topics.effort_command(s)}: {sub.get_publisher_count()} of '
                               f'{len(who)} writers ({", ".join(who)})')
        return missing

    def check_ready(self) -> None:
        missing = self.unmatched()
        if not missing:
            self.destroy_timer(self.ready_timer)
            self.started = True
            self.t_first_wall = time.monotonic()
            self.get_logger().info('graph connected; stepping')
            self.clock.start()
        elif time.monotonic() - self.t_created > self.scenario.graph.startup_timeout_s:
            self.get_logger().error('graph did not connect within '
                                    f'{self.scenario.graph.startup_timeout_s:g} s: missing '
                                    + '; '.join(missing))
            self.exit_code, self.done = 1, True

    def publish_step(self, stamp_t: float | None = None) -> None:
        """The state of the current step, stamped ``stamp_t`` [s] (default: its sim time)."""
        k = self.plant.k
        sec, nsec = stamp_parts(self.plant.t if stamp_t is None else stamp_t)
        # serialized here (teleop_ros.wire): a third of the cost of rclpy's message objects
        if self.pub_clock is not None and self.pub_clock.get_subscription_count():
            # (no one on /clock in a graph without observers: no message to build)
            self.pub_clock.publish(encode_clock(sec, nsec))
        state, applied = self.core.state(), self.core.applied
        # with the lock-step input, the joint states and wrenches go to whoever subscribes to
        # them, and before the inputs: a recorder stopped mid-run then holds no command whose
        # state it lacks (a command needs the input)
        for s, pub in self.pub_js.items():
            if not self.combined or pub.get_subscription_count():
                q, qd, _ = state[s]
                src = self.replayed.get(s)
                pub.publish(src.joint_states(k) if src is not None else
                            encode_joint_state(self.names[s], sec, nsec, q, qd, applied[s]))
        for s, pub in self.pub_w.items():
            if not self.combined or pub.get_subscription_count():
                src = self.replayed.get(s)
                pub.publish(src.wrench(k) if src is not None else
                            encode_wrench(self.frames[s], sec, nsec, state[s][2]))
        for s, pub in self.pub_in.items():
            q, qd, f = state[s]
            src = self.replayed.get(s)
            pub.publish(src.lockstep_input(k) if src is not None else
                        input_bytes(self.names[s], self.frames[s], sec, nsec, q, qd,
                                    applied[s], f))
        # the tips after the inputs: off the controllers' path, and only for a subscriber
        for s, (pub_pose, pub_twist) in self.pub_ee.items():
            if pub_pose.get_subscription_count() or pub_twist.get_subscription_count():
                src = self.replayed.get(s)
                if src is not None:  # the recorded state's tip
                    js = decode_joint_state(src.joint_states(k))
                    q, qd = js.position, js.velocity
                else:
                    q, qd, _ = state[s]
                tip = self.tips[s]
                p, quat, v, w = tip.state(q, qd)
                pub_pose.publish(encode_pose_stamped(tip.frame_id, sec, nsec, p, quat))
                pub_twist.publish(encode_twist_stamped(tip.frame_id, sec, nsec, v, w))
                self.published_ee[s] += 1
        self.published += 1

    def on_command(self, side: str, data: bytes) -> None:
        if side not in self.sides:
            return  # not simulated here
        topic = self.topic_cmd[side]
        msg = self.guard.decode(topic, decode_joint_state, data)
        if msg is not None:
            self.clock.command(side, topic, msg)

    def finish(self) -> None:
        self.t_end_wall = time.monotonic()
        self.clock.stop()
        # every subscriber must have the last steps before this process may go away
        # (an acknowledgement answers a heartbeat: teleop_ros/fastdds_profile.xml makes that
        # 50 ms, where Fast DDS's default of 3 s kept every run waiting here)
        clock = () if self.pub_clock is None else (self.pub_clock,)
        self.guard.publish()  # the final counts (a recorder checks its bag against them)
        delivered((*self.pub_in.values(), *self.pub_js.values(), *self.pub_w.values(), *clock,
                   *(p for pair in self.pub_ee.values() for p in pair), self.guard.pub))
        self.report()
        self.done = True

    def report(self) -> None:
        """The run's timing in the log: the real-time factor, and the clock's own report."""
        if not self.started:
            return
        wall = (self.t_end_wall or time.monotonic()) - self.t_first_wall
        sim = self.plant.k * self.tc
        self.get_logger().info(f'done: {sim:g} s simulated in {wall:.2f} s wall '
                               f'(real-time factor {sim / wall:.2f})')
        self.clock.report()

    def destroy_node(self) -> None:
        if not self.done:  # stopped by a signal (an endless run ends so)
            self.report()
        self.guard.publish_final()
        super().destroy_node()


def side_plant(side: str, parameter_overrides: Sequence[Parameter] = (),
               **kwargs: Any) -> PlantSim:
    """``plant_<side>``: a plant_sim of one side's arm (``graph.plant_sides`` set to it over
    whatever ``parameter_overrides`` say), as a plant per side and a site run it."""
    return PlantSim(f'plant_{side}', parameter_overrides=[
        *(p for p in parameter_overrides if p.name != 'graph.plant_sides'),
        Parameter('graph.plant_sides', value=side)], **kwargs)


def main(args: list[str] | None = None) -> int:
    return run_node(PlantSim, 'plant_sim', args)


if __name__ == '__main__':
    sys.exit(main())
