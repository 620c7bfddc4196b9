"""``ros2 run plant_sim plant_sim``: both arms, the operator and the environment.

A thin shell over :class:`teleop_core.simulation.Plant`. Publishes ``<side>/joint_states``
(position [rad], velocity [rad/s], effort = the torque being applied [N m]), ``<side>/wrench``
(F_h on the master, F_e on the slave [N]) and, in lock-step, ``/clock``. It applies
``<side>/effort_command`` with a zero-order hold. In lock-step (``graph.lockstep_input``, the
default) the controllers and the relay read ``<side>/lockstep_input``, the state and wrench
of a step in one message (:mod:`teleop_ros.lockstep_input`), and the joint states and
wrenches go to their subscribers only (observers: recorders, Foxglove, a collector).

Lock-step: once the graph is connected, it publishes step 0 and then advances one control
period each time both commands stamped with the current step have arrived, until the scenario's
duration; a missing command for ``graph.step_timeout_s`` stops it with exit status 1, naming
the silent side. Real time: it steps on a wall-clock timer at the control rate, applying the
newest commands.

Safety: every command is validated (:mod:`teleop_ros.validation`) and clipped to the torque
limits (saturations counted). A rejected command in lock-step is replaced by the safe torque
-b qdot for its step, so the run goes on; in real time the previous command stays, and an arm
whose newest command is older than ``safety.command_timeout_s`` gets the safe torque.

``graph.plant_sides`` ``master`` or ``slave`` makes this process simulate and publish one side
only, and read only that side's command: one plant per host when the two sides run on
different machines, or two plants on one machine (``graph.plant_per_side``, teleop-launch).
In lock-step each then advances as soon as its own side's command is in: with the relay's
lookahead the two plant-controller loops run in parallel, and the results are the same to the
bit (the arms are independent given their torques). The plant with the master side owns
``/clock``.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from typing import Sequence

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from teleop_core.descriptions import prefixed_urdf
from teleop_core.safety import clip_torque, safe_torque
from teleop_core.scenario import build, torque_limits
from teleop_core.simulation import Plant
from teleop_ros import qos, topics
from teleop_ros.channel import sends_state
from teleop_ros.conversions import side_joint_names, stamp_parts, step_of, tip_frame_id
from teleop_ros.lockstep_input import input_bytes
from teleop_ros.loopload import LoopLoad
from teleop_ros.params import ParameterError, declare_scenario
from teleop_ros.runner import delivered, realtime_priority, run_node
from teleop_ros.validation import InputGuard
from teleop_ros.wire import decode_joint_state, encode_clock, encode_joint_state, encode_wrench

SIDES = ('master', 'slave')
#: real time: the most control periods one late tick may advance (the rest is dropped)
MAX_CATCH_UP = 20


class PlantSim(Node):
    def __init__(self, name: str = 'plant_sim', **kwargs: object) -> None:
        super().__init__(name, **kwargs)
        self.scenario = declare_scenario(self)
        self.setup = build(self.scenario)
        self.plant = Plant(self.setup)
        self.law = self.setup.master_controller
        self.plant.warm_up()  # before any endpoint: see ControllerNode
        self.tc = self.scenario.control_period_s
        duration = self.scenario.duration_s
        self.steps: float = int(round(duration / self.tc)) if math.isfinite(duration) else math.inf
        self.mode = self.scenario.graph.mode
        n = self.setup.master_arm.n
        self.n = n
        self.safety = self.scenario.safety
        self.limits = {s: np.array(torque_limits(self.scenario, s)) for s in SIDES}
        self.simulated = self._simulated_sides(self.scenario.graph.plant_sides)
        self.saturations = {s: 0 for s in SIDES}
        self.safe_commands = {s: 0 for s in SIDES}
        self.command_timeouts = {s: 0 for s in SIDES}
        self.last_command_wall = {s: 0.0 for s in SIDES}
        self.stale = {s: False for s in SIDES}
        self.names = {s: side_joint_names(self.scenario, s) for s in SIDES}
        self.frames = {s: tip_frame_id(self.scenario, s) for s in SIDES}
        self.applied = {s: np.zeros(n) for s in SIDES}
        self.commands: dict[str, dict[int, np.ndarray]] = {s: {} for s in SIDES}
        self.latest = {s: np.zeros(n) for s in SIDES}
        self._zero = np.zeros(n)  # the torque of an arm not integrated here (never written)
        rel = self.scenario.graph.realtime_reliability
        q = qos.for_mode(self.mode, rel)
        # the topics of the sides simulated here only (two plants: each side has one writer)
        self.pub_js = {s: self.create_publisher(JointState, topics.joint_states(s), q)
                       for s in self.simulated}
        self.pub_w = {s: self.create_publisher(WrenchStamped, topics.wrench(s), q)
                      for s in self.simulated}
        # lock-step: state and wrench in one message for the controllers and the relay; the
        # two topics above then go to their own subscribers only (teleop_ros.lockstep_input)
        self.combined = self.mode == 'lockstep' and self.scenario.graph.lockstep_input
        self.pub_in = ({s: self.create_publisher(JointState, topics.lockstep_input(s), q)
                        for s in self.simulated} if self.combined else {})
        self.pub_clock = (self.create_publisher(Clock, topics.CLOCK, q)
                          if self.mode == 'lockstep' and 'master' in self.simulated else None)
        # each URDF arm's description, as robot_state_publisher publishes it (a bag carries it),
        # its links named <side>/<link> as the graph's frames are (both arms may be one robot)
        self.pub_description = {}
        for s in self.simulated:
            arm = self.setup.master_arm if s == 'master' else self.setup.slave_arm
            if getattr(arm, 'urdf_text', None):
                pub = self.create_publisher(String, topics.robot_description(s), qos.LATCHED)
                pub.publish(String(data=prefixed_urdf(arm.urdf_text, f'{s}/')))
                self.pub_description[s] = pub
        self.guard = InputGuard(self, self.scenario, self._status)
        self.replay: dict[str, dict[int, bytes]] | None = None
        if self.scenario.graph.master_from_bag:
            self.replay = self._load_master(self.scenario.graph.master_from_bag)
        # the sides published from the bag (the master's, when replayed)
        self.replayed = {s: self.replay is not None and s == 'master' for s in self.simulated}
        self.topic_cmd = {s: self.resolve_topic_name(topics.effort_command(s)) for s in SIDES}
        self.subs = {s: self.create_subscription(
            JointState, topics.effort_command(s), lambda m, s=s: self.on_command(s, m),
            qos.reader_for_mode(self.mode, reliability=rel), raw=True)
            for s in self.sides}
        self.done, self.exit_code = False, 0
        self.published = 0  # steps published (each: the joint states and wrenches of a side)
        self.rate: dict[str, object] = {}  # real time, at the end: rate_summary()
        self.started = False
        self.t_wait = time.monotonic()
        self.t_start_wall = self.t_first_wall = self.t_end_wall = 0.0
        self.tick_times: deque[float] = deque(maxlen=1_000_000)  # an endless run: the newest
        self.stamp0 = 0.0
        self.late_ticks = self.periods_caught_up = 0
        self.load = LoopLoad()  # real time: where the tick's time goes (the report)
        self.time_lost_s = 0.0
        if self.scenario.graph.mode == 'realtime':
            realtime_priority(self, self.scenario.graph.realtime_priority)
        self.ready_timer = self.create_timer(0.02, self.check_ready)
        arms = '' if self.simulated == SIDES else f', the {self.simulated[0]} arm only'
        self.get_logger().info(f'plant_sim: {self.scenario.name}, {self.steps} steps of '
                               f'{self.tc * 1e3:g} ms, {self.mode}{arms}; waiting for the graph')

    def _load_master(self, bag: str) -> dict[str, dict[int, bytes]]:
        """The recorded master joint states and wrenches, by step (the bytes as recorded)."""
        from rclpy.serialization import deserialize_message

        from teleop_bag.reader import BagReader
        if self.mode != 'lockstep':
            raise ParameterError('graph.master_from_bag', bag, 'lock-step mode')
        out: dict[str, dict[int, bytes]] = {'js': {}, 'w': {}}
        parsed: dict[str, dict[int, object]] = {'js': {}, 'w': {}}
        try:
            for raw in BagReader(bag).raw(topics=['/master/joint_states', '/master/wrench']):
                cls = JointState if raw.topic.endswith('joint_states') else WrenchStamped
                msg = deserialize_message(raw.data, cls)
                key, k = 'js' if cls is JointState else 'w', step_of(msg.header.stamp, self.tc)
                out[key][k], parsed[key][k] = raw.data, msg
        except Exception as exc:  # noqa: BLE001  any unreadable bag is a bad parameter
            raise ParameterError('graph.master_from_bag', bag, f'a readable bag ({exc})') from None
        last = min(max(out['js'], default=-1), max(out['w'], default=-1))
        if last < 1:
            raise ParameterError('graph.master_from_bag', bag, 'a bag with /master/joint_states '
                                 'and /master/wrench')
        if last < self.steps:
            self.get_logger().warn(f'the bag covers {last * self.tc:g} s; running that long')
            self.steps = last
        if self.combined:  # the recorded state and wrench of each step in one message
            out['in'] = {}
            for k in range(last + 1):
                js, w = parsed['js'][k], parsed['w'][k]
                f, tq = w.wrench.force, w.wrench.torque
                out['in'][k] = input_bytes(js.name, w.header.frame_id, js.header.stamp.sec,
                                           js.header.stamp.nanosec, js.position, js.velocity,
                                           js.effort, (f.x, f.y, f.z), (tq.x, tq.y, tq.z))
        self.get_logger().info(f'master side replayed from {bag} ({last + 1} steps)')
        return out

    @staticmethod
    def _simulated_sides(choice: str) -> tuple[str, ...]:
        # (one side with graph.master_from_bag is refused by the scenario's validation)
        return SIDES if choice == 'both' else (choice,)

    @property
    def sides(self) -> tuple[str, ...]:
        """The sides whose controllers run (just the slave when the master is replayed)."""
        if self.replay is not None:
            return ('slave',)
        return self.simulated

    @property
    def rejected(self) -> int:
        return self.guard.total_rejected

    def _status(self) -> dict[str, object]:
        out: dict[str, object] = {'step': self.plant.k}
        # the recorder expects this many messages on each state topic of a real-time run
        out.update({f'{s} published_steps': self.published for s in self.simulated})
        if self.mode == 'realtime':
            out.update(self.clock_stats())
        for s in self.simulated:
            out[f'{s} torque_saturations'] = self.saturations[s]
            out[f'{s} safe_commands'] = self.safe_commands[s]
            out[f'{s} command_timeouts'] = self.command_timeouts[s]
        return out

    # start-up: never step before every endpoint is matched
    def check_ready(self) -> None:
        extra = self.scenario.graph.expected_observers
        own = 0 if self.replay is not None else 1  # the master controller listens too
        # the relay reads the states only for a law that sends them (the P+d family); the
        # others' controllers send their payload (teleop_ros.channel)
        relay = 1 if sends_state(self.law) else 0
        graph = {s: (relay + own if s == 'master' else relay + 1) for s in self.simulated}
        if self.combined:  # the graph reads the lock-step input; the observers the rest
            ok = all(self.pub_in[s].get_subscription_count() >= graph[s] for s in self.simulated)
            ok = ok and all(self.pub_js[s].get_subscription_count() >= extra
                            and self.pub_w[s].get_subscription_count() >= extra
                            for s in self.simulated)
        else:
            ok = all(self.pub_js[s].get_subscription_count() >= graph[s] + extra
                     for s in self.simulated)
            ok = ok and all(self.pub_w[s].get_subscription_count() >= 1 + extra
                            for s in self.sides)
        ok = ok and (self.pub_clock is None or self.pub_clock.get_subscription_count() >= extra)
        ok = ok and all(self.subs[s].get_publisher_count() >= 1 for s in self.sides)
        if ok:
            self.destroy_timer(self.ready_timer)
            self.started = True
            self.t_start_wall = self.t_first_wall = time.monotonic()
            self.last_command_wall = {s: self.t_start_wall for s in SIDES}
            self.get_logger().info('graph connected; stepping')
            if self.mode == 'lockstep':
                self.watchdog = self.create_timer(0.1, self.check_step_timeout)
                self.publish_step()
            else:
                self.stamp0 = self.get_clock().now().nanoseconds * 1e-9
                self.load.start()
                self.publish_step(self.stamp0)
                self.create_timer(self.tc, self.realtime_tick)
        elif time.monotonic() - self.t_wait > self.scenario.graph.startup_timeout_s:
            missing = [f'{s} controller' for s in self.sides if self.subs[s].get_publisher_count() < 1]
            readers, observers = (self.pub_in, 0) if self.combined else (self.pub_js, extra)
            if any(readers[s].get_subscription_count() < graph[s] + observers
                   for s in self.simulated):
                missing.append('delay_channel relay')
            if any(self.pub_js[s].get_subscription_count() < extra for s in self.simulated):
                missing.append(f'observers ({extra} expected)')
            self.get_logger().error('graph did not connect within '
                                    f'{self.scenario.graph.startup_timeout_s:g} s: missing '
                                    + ', '.join(missing))
            self.exit_code, self.done = 1, True

    def publish_step(self, stamp_t: float | None = None) -> None:
        p = self.plant
        t = p.t if stamp_t is None else stamp_t
        f_h, f_e = p.forces()
        sec, nsec = stamp_parts(t)
        # serialized here (teleop_ros.wire): a third of the cost of rclpy's message objects
        if self.pub_clock is not None and self.pub_clock.get_subscription_count():
            # (no one on /clock in a graph without observers: no message to build)
            self.pub_clock.publish(encode_clock(sec, nsec))
        parts = {'master': (p.qm, p.qdm, f_h), 'slave': (p.qs, p.qds, f_e)}
        replayed = self.replayed
        # with the lock-step input, the joint states and wrenches go to whoever subscribes to
        # them, and before the inputs: a recorder stopped mid-run then holds no command whose
        # state it lacks (a command needs the input)
        for s in self.simulated:
            if not self.combined or self.pub_js[s].get_subscription_count():
                q, qd, _ = parts[s]
                self.pub_js[s].publish(self.replay['js'][p.k] if replayed[s] else
                                       encode_joint_state(self.names[s], sec, nsec, q, qd,
                                                          self.applied[s]))
        for s in self.simulated:
            if not self.combined or self.pub_w[s].get_subscription_count():
                self.pub_w[s].publish(self.replay['w'][p.k] if replayed[s] else
                                      encode_wrench(self.frames[s], sec, nsec, parts[s][2]))
        for s, pub in self.pub_in.items():
            q, qd, f = parts[s]
            pub.publish(self.replay['in'][p.k] if replayed[s] else
                        input_bytes(self.names[s], self.frames[s], sec, nsec, q, qd,
                                    self.applied[s], f))
        self.published += 1
        self.t_wait = time.monotonic()

    def _velocity(self, side: str) -> np.ndarray:
        return self.plant.qdm if side == 'master' else self.plant.qds

    def _safe(self, side: str) -> np.ndarray:
        self.safe_commands[side] += 1
        return safe_torque(self._velocity(side), self.safety.safe_damping_nm_s_rad,
                           self.limits[side], self.n)

    def on_command(self, side: str, data: bytes) -> None:
        topic = self.topic_cmd[side]
        if side not in self.sides:
            return  # not simulated here
        msg = self.guard.decode(topic, decode_joint_state, data)
        if msg is None:
            return
        if self.mode == 'realtime':
            ns = self.guard.stamp_ok(topic, msg.header.stamp)
            tau = None if ns is None else self.guard.effort(topic, msg, self.names[side])
            if tau is None:
                return  # the previous command stays; the command timeout covers a silence
            self.guard.accept(topic, ns)
            tau, sat = clip_torque(tau, self.limits[side])
            self.saturations[side] += sat
            self.latest[side] = tau
            self.last_command_wall[side] = time.monotonic()
            return
        k = self.guard.step(topic, msg.header.stamp)
        if k is None:
            return
        if k < self.plant.k or k in self.commands[side]:
            self.guard.reject(topic, 'stamp_backwards', f'step {k} already received or applied')
            return
        if k > self.plant.k:
            self.guard.reject(topic, 'wrong_clock', f'step {k}: the plant is at step {self.plant.k}')
            return
        tau = self.guard.effort(topic, msg, self.names[side])
        if tau is None:
            tau = self._safe(side)  # this step's command was bad: the run goes on, safely
        else:
            self.guard.accept(topic)
            tau, sat = clip_torque(tau, self.limits[side])
            self.saturations[side] += sat
        self.commands[side][k] = tau
        k = self.plant.k
        if all(k in self.commands[s] for s in self.sides):
            # only the sides whose controllers run here are integrated (a replayed master's
            # recorded states are published instead)
            taus = {s: self.commands[s].pop(k) for s in self.sides}
            if k >= self.steps:
                self.finish()
                return
            tau_m, tau_s = taus.get('master', self._zero), taus.get('slave', self._zero)
            self.plant.advance(tau_m, tau_s, self.sides)
            self.applied = {'master': tau_m, 'slave': tau_s}
            self.publish_step()

    def check_step_timeout(self) -> None:
        if self.done or time.monotonic() - self.t_wait < self.scenario.graph.step_timeout_s:
            return
        k = self.plant.k
        silent = [s for s in self.sides if k not in self.commands[s]]
        self.get_logger().error(f'no effort command for step {k} (t = {k * self.tc:.3f} s) '
                                f'from: {", ".join(f"{s}_controller" for s in silent)} within '
                                f'{self.scenario.graph.step_timeout_s:g} s')
        self.exit_code, self.done = 1, True

    def realtime_tick(self) -> None:
        """Advance the plant to the wall clock, then publish its state.

        Step k is due at t_start + k T_c on the steady clock. A late tick advances every period
        that is due (the held torques act over each), at most ``MAX_CATCH_UP`` of them; time
        further behind than that is dropped (the plant's clock is moved on, and the time lost
        counted). The state is stamped with its due time on the ROS clock, so stamps keep to
        the wall clock and a receiver's age check stays true. The tick's own work is counted
        (:class:`~teleop_ros.loopload.LoopLoad`).
        """
        now = time.monotonic()
        self.tick_times.append(now)
        try:
            self._advance_to(now)
        finally:
            self.load.add_work(time.monotonic() - now)

    def _advance_to(self, now: float) -> None:
        due = int((now - self.t_start_wall) / self.tc)
        behind = due - self.plant.k
        if behind <= 0:
            return  # early: nothing is due yet
        if behind > MAX_CATCH_UP:
            dropped = behind - MAX_CATCH_UP
            self.t_start_wall += dropped * self.tc
            self.time_lost_s += dropped * self.tc
            behind = MAX_CATCH_UP
        self.late_ticks += behind > 1
        self.periods_caught_up += behind - 1
        for side in self.simulated:
            stale = now - self.last_command_wall[side] > self.safety.command_timeout_s
            if stale and not self.stale[side]:
                self.command_timeouts[side] += 1
                self.get_logger().warn(f'no valid {side} command for '
                                       f'{self.safety.command_timeout_s:g} s: safe torque')
            elif self.stale[side] and not stale:
                self.get_logger().info(f'{side} commands are back')
            self.stale[side] = stale
        for _ in range(behind):
            if self.plant.k >= self.steps:
                break
            for side in self.simulated:
                if self.stale[side]:
                    self.latest[side] = self._safe(side)
            tau_m, tau_s = self.latest['master'], self.latest['slave']
            self.plant.advance(tau_m, tau_s, self.simulated)
            self.applied = {'master': tau_m, 'slave': tau_s}
        self.publish_step(self.stamp0 + self.time_lost_s + self.plant.k * self.tc)
        if self.plant.k >= self.steps:
            self.finish()

    def clock_stats(self) -> dict[str, object]:
        """How well the real-time plant kept to the wall clock (diagnostics and the log);
        at the end of a run, the whole :meth:`rate_summary` too."""
        out: dict[str, object] = {'ticks': len(self.tick_times), 'late_ticks': self.late_ticks,
                                  'periods_caught_up': self.periods_caught_up,
                                  'time_lost_s': round(self.time_lost_s, 6)}
        out.update(self.rate)
        return out

    def rate_summary(self) -> dict[str, object]:
        """Whether a real-time run held its rate: the ticks and ticks per wall second, the
        control periods due on the wall clock, those advanced by a late tick (caught up),
        those dropped (the time lost), and the tick intervals over twice the period (missed).
        Empty in lock-step and before the first tick."""
        if self.mode != 'realtime' or not self.started or len(self.tick_times) < 2:
            return {}
        wall = (self.t_end_wall or time.monotonic()) - self.t_first_wall
        period = np.diff(self.tick_times)
        dropped = int(round(self.time_lost_s / self.tc))
        return {'wall_s': round(wall, 3), 'sim_s': round(self.plant.k * self.tc, 6),
                'ticks_per_s': round(len(self.tick_times) / wall, 1) if wall > 0 else 0.0,
                'periods_due': self.plant.k + dropped, 'periods_dropped': dropped,
                'missed_periods': int(np.sum(period > 2.0 * self.tc)),
                'tick_intervals': int(period.size)}

    def rate_line(self) -> str:
        """:meth:`rate_summary` in one line, as teleop-launch repeats it at the end."""
        r = self.clock_stats()
        due = max(int(r['periods_due']), 1)
        return (f"rate summary: {r['ticks']} ticks in {r['wall_s']:g} s wall "
                f"({r['ticks_per_s']:g} per second, control rate {1 / self.tc:g} Hz); "
                f"{r['periods_caught_up']} periods caught up by late ticks, "
                f"{r['missed_periods']} of {r['tick_intervals']} tick intervals missed (over "
                f"{2e3 * self.tc:g} ms), {r['periods_dropped']} of {due} periods dropped "
                f"({r['time_lost_s']:g} s, {100 * int(r['periods_dropped']) / due:.2f} %); "
                f"{r['sim_s']:g} s simulated")

    def finish(self) -> None:
        self.t_end_wall = time.monotonic()
        self.load.stop()
        # every subscriber must have the last steps before this process may go away
        # (an acknowledgement answers a heartbeat: teleop_ros/fastdds_profile.xml makes that
        # 50 ms, where Fast DDS's default of 3 s kept every run waiting here)
        clock = () if self.pub_clock is None else (self.pub_clock,)
        self.rate = self.rate_summary()
        self.guard.publish()  # the final counts (a recorder checks its bag against them)
        delivered((*self.pub_in.values(), *self.pub_js.values(), *self.pub_w.values(), *clock,
                   self.guard.pub))
        self.report()
        self.done = True

    def report(self) -> None:
        """The run's timing in the log: the real-time factor, and in real time the tick
        periods and how the plant kept to the wall clock."""
        if not self.started:
            return
        wall = (self.t_end_wall or time.monotonic()) - self.t_first_wall
        sim = self.plant.k * self.tc
        self.get_logger().info(f'done: {sim:g} s simulated in {wall:.2f} s wall '
                               f'(real-time factor {sim / wall:.2f})')
        if len(self.tick_times) > 2:
            period = np.diff(self.tick_times) * 1e3
            missed = int(np.sum(period > 2.0 * self.tc * 1e3))
            jitter = np.abs(period - self.tc * 1e3)
            self.get_logger().info(
                f'tick period p50 {np.median(period):.3f} ms, p99 {np.percentile(period, 99):.3f} '
                f'ms, max {period.max():.3f} ms, missed {missed} of {period.size} '
                f'(a miss: a period over twice {self.tc * 1e3:g} ms); jitter |period - '
                f'{self.tc * 1e3:g} ms| p50 {np.median(jitter):.3f} ms, p99 '
                f'{np.percentile(jitter, 99):.3f} ms')
            st = self.clock_stats()
            self.get_logger().info(
                f"wall clock kept: {st['late_ticks']} late ticks advanced "
                f"{st['periods_caught_up']} extra periods; {st['time_lost_s']:g} s dropped "
                f'(more than {MAX_CATCH_UP} periods behind)')
            self.get_logger().info(self.load.describe())
            if not self.rate:  # stopped by a signal: the summary up to now
                self.rate = self.rate_summary()
            if self.rate:
                self.get_logger().info(self.rate_line())

    def destroy_node(self) -> None:
        if not self.done:  # stopped by a signal (an endless run ends so)
            self.report()
        self.guard.publish_final()
        super().destroy_node()


def side_plant(side: str, parameter_overrides: Sequence[Parameter] = (),
               **kwargs: object) -> PlantSim:
    """``plant_<side>``: a plant_sim of one side's arm (``graph.plant_sides`` set to it over
    whatever ``parameter_overrides`` say), as a plant per side and a site run it."""
    return PlantSim(f'plant_{side}', parameter_overrides=[
        *(p for p in parameter_overrides if p.name != 'graph.plant_sides'),
        Parameter('graph.plant_sides', value=side)], **kwargs)


def main(args: list[str] | None = None) -> int:
    return run_node(PlantSim, 'plant_sim', args)


if __name__ == '__main__':
    sys.exit(main())
