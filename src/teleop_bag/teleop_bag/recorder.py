"""``ros2 run teleop_bag recorder --ros-args -p bag:=DIR``: record the graph to a rosbag2 MCAP bag.

Subscribes with ``raw=True`` (the bytes that came off the wire, never re-serialised) to every
topic of the graph, or to the ``topics`` given, and to any further topic that appears when
``topics`` is empty. The subscriptions are read in batches by a drain (teleop_ros.drain), each
message with the time the middleware received it. log_time is that receive time on this node's
clock: the system clock, or with ``use_sim_time:=true`` (as the launcher sets in lock-step) the
newest /clock received before it (the node's clock with sim time when /clock is not
recorded); publish_time is the sender's source timestamp. ``scenario_yaml`` (set by
teleop-launch) is stored in the bag for analysis. SIGINT or SIGTERM finalises the bag, with
every message that has arrived.

With the scenario known, the law decides a few per-step topics: a law that sends a payload of
its own adds ``/channel/from_<side>``; a task-space law (``ts_*``) also each side's tip,
``/<side>/ee_pose`` and ``/<side>/ee_twist`` (plant_sim), subscribed before plant_sim's joint
states so that plant_sim, which waits for its observers on those, cannot step before the tips
are matched (:func:`law_topics`).
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from teleop_ros.msgtypes import message_class as get_message

from teleop_ros.drain import Drain
from teleop_ros.qos import best_effort
from teleop_ros.runner import run_node

from .completeness import COMPLETENESS, RATE, completeness_lines
from .reader import cdr_stamp_ns
from .writer import BagWriter, qos_dict

__all__ = ['Recorder', 'GRAPH_TOPICS', 'TIP_TOPICS', 'law_topics']

SIDES = ('master', 'slave')
#: Every topic of the graph with its type (recorded from the first message, no discovery wait).
GRAPH_TOPICS = {'/clock': 'rosgraph_msgs/msg/Clock',
                '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
for _s in SIDES:
    GRAPH_TOPICS.update({
        f'/{_s}/joint_states': 'sensor_msgs/msg/JointState',
        f'/{_s}/wrench': 'geometry_msgs/msg/WrenchStamped',
        f'/{_s}/effort_command': 'sensor_msgs/msg/JointState',
        f'/channel/to_{_s}/joint_states': 'sensor_msgs/msg/JointState',
        f'/channel/delays/to_{_s}': 'geometry_msgs/msg/Vector3Stamped',
        f'/{_s}/controller/diagnostics': 'std_msgs/msg/Float64MultiArray',
        f'/{_s}/controller/mode': 'std_msgs/msg/String',
        f'/{_s}/controller/mode_events': 'diagnostic_msgs/msg/DiagnosticArray',
        f'/{_s}/robot_description': 'std_msgs/msg/String',
        f'/{_s}/lockstep_input': 'sensor_msgs/msg/JointState',
    })
#: plant_sim's lock-step inputs (graph.lockstep_input): per step in a lock-step graph that
#: sends them; absent otherwise
LOCKSTEP_INPUTS = {f'/{_s}/lockstep_input' for _s in SIDES}
IGNORED = {'/rosout', '/parameter_events'}
PER_STEP = {t for t in GRAPH_TOPICS if 'diagnostics' not in t and '/controller/mode' not in t
            and 'robot_description' not in t}
#: every change must be in the bag: transient-local and reliable whatever the graph's QoS
#: (the robots' descriptions too: published once, latched)
EVENT_TOPICS = {t for t in GRAPH_TOPICS if '/controller/mode' in t or 'robot_description' in t}
#: plant_sim's tips in a task-space run (per step there; a joint-space run has none)
TIP_TOPICS = {f'/{_s}/{t}': mtype for _s in SIDES for t, mtype in
              (('ee_pose', 'geometry_msgs/msg/PoseStamped'),
               ('ee_twist', 'geometry_msgs/msg/TwistStamped'))}
PLANT_TOPICS = {'/clock', '/master/joint_states', '/slave/joint_states', '/master/wrench',
                '/slave/wrench', *LOCKSTEP_INPUTS, *TIP_TOPICS}


def _law(scenario_yaml: str) -> Any:
    """The recorded scenario's law (its class), or None."""
    import yaml

    from teleop_core.controllers import CONTROLLERS
    try:
        name = (yaml.safe_load(scenario_yaml) or {}).get('controller', {}).get('name', 'proposed')
    except (yaml.YAMLError, AttributeError):
        return None
    return CONTROLLERS.get(name)


def _sends_payload(scenario_yaml: str) -> bool:
    """Whether the recorded scenario's law sends a payload of its own (teleop_ros.channel)."""
    from teleop_ros.channel import sends_state
    law = _law(scenario_yaml)
    return law is not None and not sends_state(law)


def _task_space(scenario_yaml: str) -> bool:
    """Whether the recorded scenario's law couples the tips (a task-space law: plant_sim then
    publishes the tips, ``<side>/ee_pose`` and ``<side>/ee_twist``)."""
    from teleop_core.controllers.taskspace import is_task_law
    law = _law(scenario_yaml)
    return law is not None and is_task_law(law)


def law_topics(scenario_yaml: str) -> dict[str, str]:
    """The per-step topics the recorded scenario's law adds to :data:`GRAPH_TOPICS`, with their
    types: ``/channel/from_<side>`` for a law that sends a payload, and the tips
    (:data:`TIP_TOPICS`) for a task-space law; none for a joint-space law that sends its
    state, or without a scenario."""
    out: dict[str, str] = {}
    if scenario_yaml and _sends_payload(scenario_yaml):
        out.update({f'/channel/from_{side}': 'sensor_msgs/msg/JointState' for side in SIDES})
    if scenario_yaml and _task_space(scenario_yaml):
        out.update(TIP_TOPICS)
    return out


RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# lock-step writers are transient-local: a reader that matches late still gets their history
RECORD_QOS_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
_ENUM = {'history': {1: 'keep_last', 2: 'keep_all'}, 'reliability': {1: 'reliable', 2: 'best_effort'},
         'durability': {1: 'transient_local', 2: 'volatile'}}


def _qos_of(profile: Any) -> dict[str, Any]:
    return qos_dict(history=_ENUM['history'].get(int(profile.history), 'keep_last'),
                    depth=int(profile.depth),
                    reliability=_ENUM['reliability'].get(int(profile.reliability), 'reliable'),
                    durability=_ENUM['durability'].get(int(profile.durability), 'volatile'))


def _starts_with_stamp(cls: type) -> bool:
    fields = list(getattr(cls, '_fields_and_field_types', {}).values())
    return bool(fields) and fields[0] in ('std_msgs/Header', 'builtin_interfaces/Time')


#: The recorder's own parameters: (name, default, description [unit]).
PARAMETERS: tuple[tuple[str, Any, str], ...] = (
    ('bag', '', 'bag directory to create (must not exist or be empty); required'),
    ('topics', [''], 'topics to record; empty: the whole graph and any topic that appears'),
    ('compression', 'zstd', 'chunk compression: zstd, lz4 or none'),
    ('scenario_yaml', '', 'resolved scenario to store in the bag (teleop-launch sets it); '
     'empty: the scenario given by the scenario parameters (a params file from teleop-params), '
     'if any'),
    ('lockstep', False, 'the graph runs in lock-step (its per-step topics are transient-local); '
     'default: from graph.mode when the scenario parameters are given'),
    ('stop_at_s', -1.0, 'finish the bag and exit once both effort commands stamped at or after '
     'this time [s] are recorded (the end of a lock-step run); < 0: run until SIGINT or '
     'SIGTERM'),
    ('best_effort', False, 'subscribe best-effort (a real-time graph with '
     'graph.realtime_reliability: best_effort); default: from the scenario parameters'),
    ('command_sides', ['master', 'slave'], 'whose effort commands end a lock-step run'),
    ('annotate', True, 'add /tf (both arms and the delayed ghosts) and the robot descriptions '
     'while recording, as teleop-bag annotate does afterwards (needs the scenario)'),
    ('tf_rate_hz', 50.0, 'with annotate: at most this many /tf messages per second of stamps '
     'for each arm and each ghost [Hz]; 0: one per joint state'),
)


def recorder_help() -> str:
    from teleop_ros.params import format_parameter_help
    return format_parameter_help(
        'recorder', list(PARAMETERS),
        'Record the graph to a rosbag2 MCAP bag (the bytes off the wire). Give it the graph\'s '
        'params file too (--params-file params.yaml) and it stores the scenario, so that '
        '`teleop-bag analyze` needs nothing else.')


class Recorder(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__('teleop_recorder', **kwargs)
        given = set(self._parameter_overrides)
        p = {name: self.declare_parameter(name, default, ParameterDescriptor(
            description=text)).value for name, default, text in PARAMETERS}
        bag, chosen, compression = p['bag'], p['topics'], p['compression']
        scenario_yaml = p['scenario_yaml']
        self.lockstep, self.best_effort = p['lockstep'], p['best_effort']
        self.stop_at = p['stop_at_s']
        sides = p['command_sides']
        if not bag:
            from teleop_ros.params import ParameterError
            raise ParameterError('bag', bag, 'a bag directory path')
        if not scenario_yaml and 'control_period_s' in given:
            # the graph's params file: record the scenario it configures
            import yaml

            from teleop_core.scenario import scenario_dict
            from teleop_ros.params import declare_scenario
            scn = declare_scenario(self)
            scenario_yaml = yaml.safe_dump(scenario_dict(scn), sort_keys=False)
            if 'lockstep' not in given:
                self.lockstep = scn.graph.mode == 'lockstep'
            if 'best_effort' not in given:
                self.best_effort = scn.graph.realtime_reliability == 'best_effort'
        self.waiting_for = set(sides)
        # a law that sends more than its state: its controllers' payloads are per-step topics;
        # a task-space law: the tips plant_sim publishes too
        self.graph_topics, self.per_step = dict(GRAPH_TOPICS), set(PER_STEP)
        added = law_topics(scenario_yaml)
        self.graph_topics.update(added)
        self.per_step.update(added)
        self.writer = BagWriter(bag, compression=compression)
        if scenario_yaml:
            self.writer.add_metadata('teleop', {'scenario_yaml': scenario_yaml})
        self.annotator, self.described = None, False
        scn = self._scenario(scenario_yaml) if scenario_yaml else None
        # the lock-step inputs carry every step of a lock-step graph that sends them; without
        # the scenario they are recorded when they come, and not expected
        if not (self.lockstep and scn is not None and scn.graph.lockstep_input):
            self.per_step -= LOCKSTEP_INPUTS
        #: real time: each plant's final status, with its rate summary (plant_sim)
        self.plant_rate: dict[str, dict[str, str]] = {}
        if p['annotate'] and scn is not None:
            self._start_annotating(scn, float(p['tf_rate_hz']))
        self.chosen = [t if t.startswith('/') else '/' + t for t in chosen if t]
        self.subscribed: dict[str, Any] = {}
        # every topic is read by a drain: in batches, each message with its receive time
        self.drain = Drain(self)
        # log times on sim time (use_sim_time, as set when the node starts) or the system clock
        self.sim_time = self.get_clock().ros_time_is_active
        self.sim_now = self.get_clock().now().nanoseconds
        self.stamped: dict[str, bool] = {}
        self.received = 0
        self.closed = False
        self.done, self.exit_code = False, 0
        self.last_command: dict[str, float] = {s: -1.0 for s in SIDES}
        # the stamp of the first command [s]: 0 in lock-step, the wall clock's in real time
        self.first_command: float | None = None
        self.command_topics: dict[str, str | None] = {}
        self.stop_ns = int(round(self.stop_at * 1e9)) - 1000  # a stamp at the last step [ns]
        self.end_timer: Any = None
        self.fallback_since = 0.0
        # the stamped topics that carry every step; the bag ends once each has the last one
        self.final_pending = {t for t in self.per_step if (not self.chosen or t in self.chosen)
                              and (t.split('/')[1] in self.waiting_for or 'channel' in t
                                   or t.startswith('/slave') or t == '/clock')}
        # in lock-step the k-th sample on channel/to_<side> answers step k, stamped with the
        # (earlier) state it carries: those topics are complete at the last step's count
        self.counted: dict[str, int] = {}
        #: the messages each per-step topic must hold at the end (lock-step with a known end:
        #: one a step, K + 1; real time: what plant_sim says it published)
        self.expected: dict[str, int] = {}
        if self.lockstep and scn is not None and self.stop_at >= 0:
            self.last_index = int(round(self.stop_at / scn.control_period_s))
            self.counted = {t: 0 for t in self.final_pending if t.startswith('/channel/to_')}
            self.expected = {t: self.last_index + 1 for t in self.final_pending}
        # timers on the steady clock: sim time stops with the run
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self.report, clock=self.wall)
        self.create_timer(0.5, self.check_fallback, clock=self.wall)
        # Phase 1: the relay's and the controllers' topics; phase 2, once those have matched
        # their writers: plant_sim's lock-step inputs and tips; phase 3, once those have: the
        # rest of plant_sim's own. plant_sim waits for its observers on the last, so it cannot
        # take step 0 before every topic it publishes is matched here.
        phase2: list[tuple[str, str]] = []
        phase3: list[tuple[str, str]] = []
        self.phases = [phase2, phase3]
        self.gated = []
        for topic, mtype in self.graph_topics.items():
            if self.chosen and topic not in self.chosen:
                continue
            if topic in PLANT_TOPICS:
                (phase2 if topic in self.per_step & LOCKSTEP_INPUTS or topic in TIP_TOPICS
                 else phase3).append((topic, mtype))
                continue
            self._subscribe(topic, mtype)
            side = topic.split('/')[1]
            if topic in self.per_step and (not topic.endswith('effort_command') or side in self.waiting_for):
                self.gated.append(self.subscribed[topic])
        self.gate = self.create_timer(0.02, self._open_phase2,
                                      clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(0.5, self.discover, clock=self.wall)
        self.get_logger().info(f'recording {len(self.subscribed)} topics to {bag}')

    def _scenario(self, scenario_yaml: str) -> Any:
        from teleop_core.errors import TeleopError
        from teleop_core.scenario import scenario_from_yaml
        try:
            return scenario_from_yaml(scenario_yaml)
        except (TeleopError, OSError) as exc:
            self.get_logger().warn(f'the recorded scenario does not load here: {exc}')
            return None

    def _start_annotating(self, scn: Any, tf_hz: float) -> None:
        from teleop_core.errors import TeleopError

        from .annotate import Annotator
        try:
            self.annotator = Annotator(scn, tf_hz=max(0.0, tf_hz))
        except (TeleopError, OSError, ValueError) as exc:  # the recording goes on without
            self.get_logger().warn(f'no /tf while recording: {exc}')
            return
        self.annotator.add_topics(self.writer, skip=self.annotator.from_graph)

    def _annotate(self, topic: str, data: bytes, now: int) -> None:
        ann = self.annotator
        if not self.described:  # the descriptions, once, at the first recorded message
            self.described = True
            for t, payload in ann.descriptions:
                if t not in ann.from_graph:
                    self.writer.write(t, payload, now, now)
        try:
            tf = ann.on_message(topic, data, now)
        except Exception as exc:  # noqa: BLE001  a transform never costs a recorded message
            self.get_logger().warn(f'no /tf from a message on {topic}: {exc}',
                                   throttle_duration_sec=5.0)
            return
        if tf is not None:
            self.writer.write('/tf', tf[1], now, tf[0])

    def _subscribe(self, topic: str, mtype: str) -> None:
        cls = get_message(mtype)
        if topic in EVENT_TOPICS:
            qos = RECORD_QOS_LATCHED
        else:
            latched = (topic in self.per_step or topic in LOCKSTEP_INPUTS
                       or topic.endswith('/controller/diagnostics'))
            qos = RECORD_QOS_LATCHED if (self.lockstep and latched) else RECORD_QOS
            if self.best_effort and not self.lockstep:
                qos = best_effort(qos)
        self.subscribed[topic] = self.drain.subscribe(
            cls, topic, qos, lambda data, ns, t=topic, m=mtype: self.on_message(t, m, data, ns))
        self.stamped[topic] = _starts_with_stamp(cls)

    def _open_phase2(self) -> None:
        """Subscribe the next phase once the gated topics have matched their writers."""
        if not all(sub.get_publisher_count() >= 1 for sub in self.gated):
            return
        while self.phases:
            batch = self.phases.pop(0)
            for topic, mtype in batch:
                self._subscribe(topic, mtype)
            self.gated = [self.subscribed[t] for t, _ in batch]
            if self.gated and self.phases:
                return  # the next phase once these have matched
        self.destroy_timer(self.gate)

    def discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscribed or topic in IGNORED or topic in self.graph_topics or not types:
                continue  # graph topics are subscribed (or gated) by name
            if self.chosen and topic not in self.chosen:
                continue
            self._subscribe(topic, types[0])

    def on_message(self, topic: str, mtype: str, data: bytes, received_ns: int) -> None:
        """One message, with the time the middleware received it [ns, system clock]."""
        if self.closed:
            return
        if topic not in self.writer.topics:
            offered = [_qos_of(p.qos_profile) for p in self.get_publishers_info_by_topic(topic)]
            self.writer.add_topic(topic, mtype, qos=offered or None)
        if not self.sim_time:
            now = received_ns
        elif '/clock' in self.subscribed:
            # sim time: the newest /clock received before this message (messages come in
            # receive order), what the node's clock said when this one arrived
            clock = cdr_stamp_ns(data) if topic == '/clock' else None
            if clock is not None:
                self.sim_now = clock
            now = self.sim_now
        else:
            now = self.get_clock().now().nanoseconds
        # publish_time: the source time, i.e. the message's own stamp where it starts with one
        # (Header or Time: CDR bytes 4..12 after the encapsulation header); else receive time
        src = cdr_stamp_ns(data) if self.stamped[topic] else None
        self.writer.write(topic, data, now, now if src is None else src)
        self.received += 1
        if topic == '/diagnostics' and not self.lockstep:
            self._plant_status(data)
        if self.annotator is not None:
            self._annotate(topic, data, now)
        side = self._command_side(topic)
        if side is not None and src is not None:
            self.last_command[side] = src * 1e-9
            if self.first_command is None:
                self.first_command = src * 1e-9
        if self.stop_at < 0 or topic not in self.final_pending:
            return
        if topic in self.counted:
            self.counted[topic] += 1
            if self.counted[topic] >= self.last_index + 1:
                self.final_pending.discard(topic)
        elif src is not None and src >= self.stop_ns:
            self.final_pending.discard(topic)
        if not self.final_pending and self.end_timer is None:
            # every per-step topic has its last step: take stragglers, then finish
            self.end_timer = self.create_timer(0.2, self._finish, clock=self.wall)
        if (side is not None and self.end_timer is None and self.final_pending
                and all(v >= self.stop_at - 1e-9 for s, v in self.last_command.items()
                        if s in self.waiting_for)):
            self.fallback_since = self.fallback_since or time.monotonic()

    def _plant_status(self, data: bytes) -> None:
        """Real time: what plant_sim says it published (its status on /diagnostics), the
        messages its state topics must hold."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.serialization import deserialize_message
        try:
            msg = deserialize_message(data, DiagnosticArray)
        except Exception:  # noqa: BLE001  a bad status costs the record nothing
            return
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if 'ticks_per_s' in values:  # the end of a real-time run: how it held its rate
                self.plant_rate[st.name.split(':')[0]] = values
            for side in SIDES:
                for key, names in (('published_steps', ('joint_states', 'wrench')),
                                   ('published_ee_steps', ('ee_pose', 'ee_twist'))):
                    count = values.get(f'{side} {key}')
                    if count is None or not count.isdigit():
                        continue
                    for topic in (f'/{side}/{name}' for name in names):
                        if (not self.chosen or topic in self.chosen) and \
                                topic in self.graph_topics:
                            self.expected[topic] = int(count)

    def completeness(self) -> list[tuple[str, int, int]]:
        """(topic, messages expected, messages held) for every topic with an expectation."""
        held = self.writer.topics
        return [(t, n, held[t].count if t in held else 0) for t, n in sorted(self.expected.items())]

    def _command_side(self, topic: str) -> str | None:
        """The side whose effort command ``topic`` carries, else None (once per topic)."""
        try:
            return self.command_topics[topic]
        except KeyError:
            side = topic.strip('/').split('/')[0] if topic.endswith('/effort_command') else None
            side = side if side in self.last_command else None
            self.command_topics[topic] = side
            return side

    def check_fallback(self) -> None:
        # a topic that never reaches the end (not published in this run) must not block
        if self.fallback_since and time.monotonic() - self.fallback_since > 5.0 and not self.closed:
            self.get_logger().warn('ending without the last step of: '
                                   + ', '.join(sorted(self.final_pending)))
            self._finish()

    def _finish(self) -> None:
        self.close()
        self.done = True

    def report(self) -> None:
        # seconds since the run's first command, in every mode (real-time stamps are the
        # wall clock's: since the epoch)
        done = min(self.last_command.values()) - (self.first_command or 0.0)
        self.get_logger().info(f'progress t = {max(done, 0.0):.3f} s, '
                               f'{self.received} messages')

    def close(self) -> None:
        if not self.closed:
            self.drain.destroy()  # what has arrived goes in the bag
            self.closed = True
            rows = self.completeness()
            if rows:
                self.writer.add_metadata(COMPLETENESS, {t: str(n) for t, n, _ in rows})
            for node, values in sorted(self.plant_rate.items()):
                self.writer.add_metadata(f'{RATE} {node}', values)
            self.writer.close()
            self.get_logger().info(f'bag closed: {self.writer.message_count} messages')
            log = self.get_logger()
            for line in completeness_lines(rows):
                (log.info if line.startswith('complete') else log.error)(line)

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    # no stop deadline: closing a large bag (its summary and index) may take a while
    return run_node(Recorder, 'recorder', args, help_text=recorder_help, stop_deadline_s=None)


if __name__ == '__main__':
    sys.exit(main())
