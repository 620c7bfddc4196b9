"""Robots in a bag: ``<side>/robot_description`` and ``/tf`` from the recorded joint states,
added without touching a recorded message (``teleop-bag annotate BAG``).

What is added (every field in SI units):

* ``/master/robot_description``, ``/slave/robot_description`` (std_msgs/String, one message
  at the bag's start): the arm's URDF with every link named ``<side>/<link>``. A planar arm
  gets a generated URDF: links ``base``, ``link1`` .. ``linkN`` (a box of its length along
  its x axis) and ``tip``; joint i turns link i about z at the end of link i - 1.
* ``/master/remote/robot_description``, ``/slave/remote/robot_description``: the other
  side's URDF, links named ``<side>/remote/<link>``: the ghost, drawn on ``<side>``'s base.
* ``/tf`` (tf2_msgs/TFMessage), one message per recorded joint state of either side, stamped
  with it: ``world`` -> ``<side>/<link>`` for every link, the pose of the link's frame [m]
  (translation) and its orientation (unit quaternion x, y, z, w). The ghost's transforms
  ``world`` -> ``<side>/remote/<link>`` come with each message the side received on
  ``channel/to_<side>/joint_states`` (its first n positions: the remote joint angles
  [rad]), stamped in lock-step with the step it was used (the k-th message answers step k),
  in real time with its receive time; none for a task-space law, whose channel carries the
  remote tip in task coordinates. The slave's base stands ``side_offset_m`` from the
  master's along the world's y axis.
* In a task-space run, ``world`` -> ``slave/command`` (no rotation) with each message the
  master sent on ``/channel/from_master``, stamped with it: the master's mapped tip command
  (its entries ``task/x``, ``task/y``, ``task/z``, positions [m] in the slave's base frame;
  a planar pair's z = 0) on the slave's base, so a 3-D viewer draws the command beside the
  slave's tip (the command as sent: the slave receives it d_m(t) later).

tf2_msgs is not in the PyPI wheels: its messages are serialised with rosbags' typestore,
whose definition and RIHS01 hash the bag's schema and metadata carry.

The bag is rewritten: every recorded message keeps its bytes, log and publish time, every
channel its QoS and type hash, and the metadata records are copied; the added topics come
after. ``out``: write the annotated bag there and leave the original as it was.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from teleop_core.descriptions import planar_urdf
from teleop_core.models.kinds import kind_of
# its name here before the kinds gave the poses (the tests compare with it)
from teleop_core.models.kinds import quat_from_matrix as _quat_from_matrix  # noqa: F401

from .errors import BagError
from .reader import BagReader, cdr_stamp_ns
from .writer import qos_dict

__all__ = ['annotate_bag', 'planar_urdf', 'prefixed_urdf', 'link_poses', 'tf_message',
           'command_tf_message', 'side_bases', 'SIDE_OFFSET_M', 'COMMAND_FRAME',
           'COMMAND_TOPIC']

#: how far the slave's base stands from the master's, along the world's y axis [m] (at least
#: twice an arm's reach apart: planar arms of the paper reach 2 m)
SIDE_OFFSET_M = 5.0
SIDES = ('master', 'slave')
#: a task-space run: the master's mapped tip command, as sent, and its frame on the slave's base
COMMAND_TOPIC = '/channel/from_master'
COMMAND_FRAME = 'slave/command'
TASK_AXES = ('task/x', 'task/y', 'task/z')


def prefixed_urdf(text: str, prefix: str) -> str:
    """:func:`teleop_core.descriptions.prefixed_urdf`, a BagError for text that is not a URDF."""
    from teleop_core.descriptions import prefixed_urdf as _prefixed
    from teleop_core.errors import ScenarioError
    try:
        return _prefixed(text, prefix)
    except ScenarioError as exc:
        raise BagError('robot description', exc.expected) from None


def link_poses(arm: Any, q: np.ndarray) -> list[tuple[str, np.ndarray, tuple[float, ...]]]:
    """(link name, position (3,) [m], quaternion (x, y, z, w)) of every link of ``arm`` at
    ``q``, in the arm's base frame, as its arm kind places them: the planar arm's generated
    links, or a URDF arm's bodies."""
    return kind_of(arm).link_poses(arm, q)


def tf_message(ts: Any, stamp_ns: int, prefix: str, arm: Any, q: np.ndarray,
               origin: np.ndarray) -> bytes:
    """A tf2_msgs/TFMessage (CDR, rosbags' typestore ``ts``): ``world`` -> ``prefix + link``
    for every link of ``arm`` at ``q``, the arm's base at ``origin`` [m]."""
    T = ts.types
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    stamp = T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec)
    transforms = []
    for name, p, quat in link_poses(arm, q):
        transforms.append(T['geometry_msgs/msg/TransformStamped'](
            header=T['std_msgs/msg/Header'](stamp=stamp, frame_id='world'),
            child_frame_id=prefix + name,
            transform=T['geometry_msgs/msg/Transform'](
                translation=T['geometry_msgs/msg/Vector3'](x=float(p[0] + origin[0]),
                                                           y=float(p[1] + origin[1]),
                                                           z=float(p[2] + origin[2])),
                rotation=T['geometry_msgs/msg/Quaternion'](x=quat[0], y=quat[1], z=quat[2],
                                                           w=quat[3]))))
    return bytes(ts.serialize_cdr(T['tf2_msgs/msg/TFMessage'](transforms=transforms),
                                  'tf2_msgs/msg/TFMessage'))


def command_tf_message(ts: Any, stamp_ns: int, position: np.ndarray,
                       origin: np.ndarray) -> bytes:
    """A tf2_msgs/TFMessage (CDR): ``world`` -> :data:`COMMAND_FRAME` at ``position`` [m] in
    the slave's base frame, the base at ``origin`` [m], unrotated."""
    T = ts.types
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    stamp = T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec)
    p = [float(position[i] + origin[i]) for i in range(3)]
    transform = T['geometry_msgs/msg/TransformStamped'](
        header=T['std_msgs/msg/Header'](stamp=stamp, frame_id='world'),
        child_frame_id=COMMAND_FRAME,
        transform=T['geometry_msgs/msg/Transform'](
            translation=T['geometry_msgs/msg/Vector3'](x=p[0], y=p[1], z=p[2]),
            rotation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
    return bytes(ts.serialize_cdr(T['tf2_msgs/msg/TFMessage'](transforms=[transform]),
                                  'tf2_msgs/msg/TFMessage'))


def side_bases(side_offset_m: float = SIDE_OFFSET_M) -> dict[str, np.ndarray]:
    """Where each side's base stands in ``world`` [m]."""
    return {'master': np.zeros(3), 'slave': np.array([0.0, side_offset_m, 0.0])}


def _description(setup: Any, side: str) -> str:
    """``side``'s robot description, as its arm kind gives it (a URDF arm: the text its model
    was built from; a planar arm: the generated URDF)."""
    s = setup.side(side)
    return (s.kind or setup.kind).robot_description(s.arm, side)


LATCHED_QOS = [qos_dict(depth=1, durability='transient_local')]
DESCRIPTION_TOPICS = tuple(f'/{s}/robot_description' for s in SIDES) + \
    tuple(f'/{s}/remote/robot_description' for s in SIDES)


class Annotator:
    """/tf and the robot descriptions from a stream of recorded messages: the code
    ``teleop-bag annotate`` runs over a bag, the recorder while it records and the live
    Foxglove server while it serves.

    :meth:`on_message` takes each message of ``/<side>/joint_states`` and
    ``/channel/to_<side>/joint_states``, and in a task-space run of ``/channel/from_master``
    (CDR bytes, in the order they came; any other topic gives None) and returns the
    ``/tf`` message it gives (stamp [ns], CDR bytes) or None. ``tf_hz`` > 0 keeps at most that
    many per second of stamps for each side, each ghost and the command (0: one per
    message)."""

    def __init__(self, scenario: Any, tf_hz: float = 0.0,
                 side_offset_m: float = SIDE_OFFSET_M) -> None:
        """``scenario``: the run's built setup (or its scenario, built here).
        ``descriptions``: (topic, CDR String) of the four descriptions; plant_sim already
        publishes ``/<side>/robot_description`` of a URDF arm (see :attr:`from_graph`)."""
        from rosbags.typesys import Stores, get_typestore

        from teleop_core.scenario import Setup, build
        setup = scenario if isinstance(scenario, Setup) else build(scenario)
        scenario = setup.scenario
        self.ts = get_typestore(Stores.ROS2_JAZZY)
        self.arms = {'master': setup.master_arm, 'slave': setup.slave_arm}
        #: each arm's joint count (a task-space pair's two may differ)
        self.n = {side: arm.n for side, arm in self.arms.items()}
        #: a task-space law's channel carries the remote tip in task coordinates, not its
        #: joint angles: no ghost is posed from it
        self.ghosts = not setup.task_space
        #: ... and the master's tip command (its payload's task/x..z, in the slave's base frame)
        #: gets a frame of its own on the slave's base
        self.command = setup.task_space
        self.base = side_bases(side_offset_m)
        self.lockstep = scenario.graph.mode == 'lockstep'
        self.tc = scenario.control_period_s
        self.period_ns = int(round(1e9 / tf_hz)) if tf_hz > 0 else 0
        self.next_ns: dict[str, int] = {}
        self.remote_count = {s: 0 for s in SIDES}
        self.routes: dict[str, tuple[str, bool] | None] = {}
        string = self.ts.types['std_msgs/msg/String']
        self.descriptions: list[tuple[str, bytes]] = []
        for side in SIDES:
            remote = 'slave' if side == 'master' else 'master'
            for topic, text in ((f'/{side}/robot_description',
                                 prefixed_urdf(_description(setup, side), f'{side}/')),
                                (f'/{side}/remote/robot_description',
                                 prefixed_urdf(_description(setup, remote), f'{side}/remote/'))):
                self.descriptions.append((topic, bytes(self.ts.serialize_cdr(
                    string(data=text), 'std_msgs/msg/String'))))
        #: the description topics plant_sim publishes itself (its URDF arms, prefixed alike)
        self.from_graph = {f'/{side}/robot_description' for side in SIDES
                           if (setup.side(side).kind or setup.kind)
                           .source_description(self.arms[side])}

    @property
    def tf_definition(self) -> str:
        return self.ts.generate_msgdef('tf2_msgs/msg/TFMessage', ros_version=2)[0]

    @property
    def tf_hash(self) -> str:
        return self.ts.hash_rihs01('tf2_msgs/msg/TFMessage')

    def add_topics(self, writer: Any, skip: Iterable[str] = ()) -> None:
        """/tf and the descriptions (but those in ``skip``), on a bag writer."""
        writer.add_topic('/tf', 'tf2_msgs/msg/TFMessage', msgdef=self.tf_definition,
                         hash_str=self.tf_hash)
        for topic in DESCRIPTION_TOPICS:
            if topic not in skip:
                writer.add_topic(topic, 'std_msgs/msg/String', LATCHED_QOS)

    def _due(self, key: str, stamp: int) -> bool:
        if not self.period_ns:
            return True
        if stamp < self.next_ns.get(key, -1 << 62):
            return False
        self.next_ns[key] = stamp + self.period_ns
        return True

    def _route(self, topic: str) -> tuple[str, bool] | None:
        """(side, whether the topic carries the remote arm's samples) for a topic that gets
        transforms, else None; worked out once per topic."""
        try:
            return self.routes[topic]
        except KeyError:
            pass
        own = re.fullmatch(r'/(master|slave)/joint_states', topic)
        ghost = None if own else re.fullmatch(r'/channel/to_(master|slave)/joint_states', topic)
        route = (own.group(1), False) if own else (ghost.group(1), True) if ghost else None
        self.routes[topic] = route
        return route

    def _command(self, data: bytes) -> tuple[int, bytes] | None:
        """The /tf of the master's tip command in a payload it sent, stamped with it."""
        stamp = cdr_stamp_ns(data)
        if stamp is None or not self._due(COMMAND_FRAME, stamp):
            return None
        try:
            msg = self.ts.deserialize_cdr(bytes(data), 'sensor_msgs/msg/JointState')
            names = list(msg.name)
            x = np.array([msg.position[names.index(a)] if a in names else 0.0
                          for a in TASK_AXES], dtype=np.float64)
        except Exception:  # noqa: BLE001  not a payload with the tip: no transform
            return None
        if not any(a in names for a in TASK_AXES) or not np.all(np.isfinite(x)):
            return None
        return stamp, command_tf_message(self.ts, stamp, x, self.base['slave'])

    def on_message(self, topic: str, data: bytes, recv_ns: int) -> tuple[int, bytes] | None:
        if topic == COMMAND_TOPIC:
            return self._command(data) if self.command else None
        route = self._route(topic)
        if route is None:
            return None
        side, remote = route
        if remote and not self.ghosts:
            return None
        if not remote:
            prefix, arm = f'{side}/', self.arms[side]
            stamp = cdr_stamp_ns(data)  # the joint state's own stamp
        else:
            prefix, arm = f'{side}/remote/', self.arms['slave' if side == 'master' else 'master']
            k = self.remote_count[side]
            self.remote_count[side] += 1
            # in lock-step the k-th sample answers step k; in real time it is used on arrival
            stamp = int(round(k * self.tc * 1e9)) if self.lockstep else recv_ns
        if stamp is None or not self._due(prefix, stamp):
            return None
        try:
            msg = self.ts.deserialize_cdr(bytes(data), 'sensor_msgs/msg/JointState')
            q = np.asarray(msg.position[:arm.n], dtype=np.float64)
        except Exception:  # noqa: BLE001  bytes that are not a joint state: no transform
            return None
        if q.size != arm.n or not np.all(np.isfinite(q)):
            return None
        return stamp, tf_message(self.ts, stamp, prefix, arm, q, self.base[side])


def annotate_bag(bag: str | Path, out: str | Path | None = None, scenario: str | None = None,
                 side_offset_m: float = SIDE_OFFSET_M) -> dict[str, int]:
    """Add the robot descriptions and /tf to ``bag`` (or to a copy at ``out``); returns the
    number of messages added per topic."""
    from .analyze import bag_scenario
    from .writer import BagWriter

    reader = BagReader(bag)
    types = reader.topics()
    already = [t for t in ['/tf'] + [f'/{s}/remote/robot_description' for s in SIDES]
               if t in types]
    if already:
        raise BagError(bag, f'already annotated (it has {", ".join(already)})')
    scn = bag_scenario(reader, scenario)
    ann = Annotator(scn, side_offset_m=side_offset_m)
    added: list[tuple[int, str, bytes]] = []
    first_ns = None
    for raw in reader.raw(topics=[f'/{s}/joint_states' for s in SIDES]
                          + [f'/channel/to_{s}/joint_states' for s in SIDES]
                          + ([COMMAND_TOPIC] if ann.command else [])):
        first_ns = raw.log_time_ns if first_ns is None else first_ns
        tf = ann.on_message(raw.topic, raw.data, raw.log_time_ns)
        if tf is not None:
            added.append((raw.log_time_ns, '/tf', tf[1]))
    if first_ns is None:
        raise BagError(bag, 'no joint states to annotate')
    # a description the bag holds already (plant_sim's, of a URDF arm) is not added again
    added += [(first_ns, topic, data) for topic, data in ann.descriptions if topic not in types]
    added.sort(key=lambda a: a[0])

    src = reader.bag if reader.bag.is_dir() else reader.file.parent
    scratch = None
    if out is not None:
        target = Path(out)
    else:  # beside the bag, under the bag's own name (so the file keeps its name)
        import tempfile
        scratch = Path(tempfile.mkdtemp(prefix='.annotating-', dir=src.parent))
        target = scratch / src.name
    summary = reader.summary()
    writer = BagWriter(target)
    for rec_name, rec in _metadata_records(reader):
        if rec_name != 'rosbag2':  # the writer writes its own, with the added topics
            writer.add_metadata(rec_name, rec)
    for cid, ch in sorted(summary.channels.items()):
        schema = summary.schemas[ch.schema_id]
        qos = yaml.safe_load(ch.metadata.get('offered_qos_profiles', '') or '[]') or None
        writer.add_topic(ch.topic, schema.name, qos, msgdef=schema.data.decode(),
                         hash_str=ch.metadata.get('topic_type_hash', ''))
    ann.add_topics(writer, skip=types)
    counts: dict[str, int] = {}
    it = iter(added)
    pending = next(it, None)
    for raw in reader.raw():
        while pending is not None and pending[0] <= raw.log_time_ns:
            writer.write(pending[1], pending[2], pending[0], pending[0])
            counts[pending[1]] = counts.get(pending[1], 0) + 1
            pending = next(it, None)
        writer.write(raw.topic, raw.data, raw.log_time_ns, raw.publish_time_ns)
    while pending is not None:
        writer.write(pending[1], pending[2], pending[0], pending[0])
        counts[pending[1]] = counts.get(pending[1], 0) + 1
        pending = next(it, None)
    writer.close()
    if scratch is not None:  # replace the original's files with the annotated ones
        old = reader.file
        for f in old.parent.glob('*.mcap'):
            if f != old:
                raise BagError(src, f'more than one .mcap file ({f.name})')
        # each file replaced in one step (the scratch folder is on the same file system), so
        # that an interruption leaves the original bag or the annotated one, never neither
        os.replace(target / writer.file_name, src / writer.file_name)
        if old.name != writer.file_name:
            old.unlink()
        os.replace(target / 'metadata.yaml', src / 'metadata.yaml')
        shutil.rmtree(scratch)
    return counts


def _metadata_records(reader: BagReader) -> list[tuple[str, dict[str, str]]]:
    from mcap.reader import make_reader
    with reader.file.open('rb') as fh:
        return [(rec.name, dict(rec.metadata)) for rec in make_reader(fh).iter_metadata()]
