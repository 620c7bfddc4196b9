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
  in real time with its receive time. The slave's base stands ``side_offset_m`` from the
  master's along the world's y axis.

tf2_msgs is not in the PyPI wheels: its messages are serialised with rosbags' typestore,
whose definition and RIHS01 hash the bag's schema and metadata carry.

The bag is rewritten: every recorded message keeps its bytes, log and publish time, every
channel its QoS and type hash, and the metadata records are copied; the added topics come
after. ``out``: write the annotated bag there and leave the original as it was.
"""

from __future__ import annotations

import math
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from .errors import BagError
from .reader import BagReader

__all__ = ['annotate_bag', 'planar_urdf', 'prefixed_urdf', 'link_poses', 'tf_message',
           'side_bases', 'SIDE_OFFSET_M']

#: how far the slave's base stands from the master's, along the world's y axis [m] (at least
#: twice an arm's reach apart: planar arms of the paper reach 2 m)
SIDE_OFFSET_M = 5.0
SIDES = ('master', 'slave')


def planar_urdf(lengths: Iterable[float], name: str = 'planar_arm') -> str:
    """A URDF of a planar arm: revolute joints about z, link i a box of its length [m]."""
    lengths = [float(v) for v in lengths]
    out = [f'<?xml version="1.0"?>', f'<robot name="{name}">', '  <link name="base"/>']
    parent, offset = 'base', 0.0
    for i, length in enumerate(lengths, start=1):
        out += [f'  <link name="link{i}">',
                '    <visual>',
                f'      <origin xyz="{length / 2:.9g} 0 0" rpy="0 0 0"/>',
                f'      <geometry><box size="{length:.9g} 0.05 0.05"/></geometry>',
                '    </visual>',
                '  </link>',
                f'  <joint name="joint{i}" type="revolute">',
                f'    <parent link="{parent}"/>',
                f'    <child link="link{i}"/>',
                f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/>',
                '    <axis xyz="0 0 1"/>',
                '    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="10"/>',
                '  </joint>']
        parent, offset = f'link{i}', length
    out += ['  <link name="tip"/>', '  <joint name="tip_joint" type="fixed">',
            f'    <parent link="{parent}"/>', '    <child link="tip"/>',
            f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/>', '  </joint>', '</robot>']
    return '\n'.join(out) + '\n'


def prefixed_urdf(text: str, prefix: str) -> str:
    """The URDF with every link (and each joint's parent and child) named ``prefix + name``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise BagError('robot description', f'not a URDF ({exc})') from None
    for link in root.iter('link'):
        link.set('name', prefix + link.get('name', ''))
    for joint in root.iter('joint'):
        joint.set('name', prefix + joint.get('name', ''))
        for tag in ('parent', 'child'):
            el = joint.find(tag)
            if el is not None:
                el.set('link', prefix + el.get('link', ''))
    return ET.tostring(root, encoding='unicode')


def _quat_z(theta: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0))


def _quat_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = float(np.trace(r))
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s)
    i = int(np.argmax(np.diag(r)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k]) * 2.0
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    q[3] = (r[k, j] - r[j, k]) / s
    return tuple(q)  # type: ignore[return-value]


def link_poses(arm: Any, q: np.ndarray) -> list[tuple[str, np.ndarray, tuple[float, ...]]]:
    """(link name, position (3,) [m], quaternion (x, y, z, w)) of every link of ``arm`` at
    ``q``, in the arm's base frame: the planar arm's generated links, or a URDF arm's bodies."""
    q = np.asarray(q, dtype=np.float64)
    if hasattr(arm, 'lengths'):  # planar
        th = np.concatenate([[0.0], np.cumsum(q)])
        pts = arm.link_points(q)  # base, joints, tip: (n + 1, 2)
        out = [('base', np.zeros(3), (0.0, 0.0, 0.0, 1.0))]
        for i in range(q.size):
            out.append((f'link{i + 1}', np.array([pts[i, 0], pts[i, 1], 0.0]), _quat_z(th[i + 1])))
        out.append(('tip', np.array([pts[-1, 0], pts[-1, 1], 0.0]), _quat_z(th[-1])))
        return out
    pin, model, data = arm.pin, arm.model, arm.data
    pin.framesForwardKinematics(model, data, arm.config(q))
    out = []
    for fid, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.BODY:
            m = data.oMf[fid]
            out.append((frame.name, np.array(m.translation), _quat_from_matrix(np.array(m.rotation))))
    return out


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


def side_bases(side_offset_m: float = SIDE_OFFSET_M) -> dict[str, np.ndarray]:
    """Where each side's base stands in ``world`` [m]."""
    return {'master': np.zeros(3), 'slave': np.array([0.0, side_offset_m, 0.0])}


def _description(setup: Any, side: str) -> str:
    arm = setup.master_arm if side == 'master' else setup.slave_arm
    cfg = getattr(setup.scenario, side)
    if cfg.model == 'planar':
        return planar_urdf(arm.lengths, f'{side}_arm')
    path = Path(cfg.urdf)
    try:
        return path.read_text()
    except OSError as exc:
        raise BagError(str(path), f'the {side} URDF cannot be read ({exc})') from None


def annotate_bag(bag: str | Path, out: str | Path | None = None, scenario: str | None = None,
                 side_offset_m: float = SIDE_OFFSET_M) -> dict[str, int]:
    """Add the robot descriptions and /tf to ``bag`` (or to a copy at ``out``); returns the
    number of messages added per topic."""
    from rosbags.typesys import Stores, get_typestore

    from teleop_core.scenario import build

    from .analyze import bag_scenario
    from .writer import BagWriter

    reader = BagReader(bag)
    types = reader.topics()
    added_topics = ['/tf'] + [f'/{s}/robot_description' for s in SIDES] + \
        [f'/{s}/remote/robot_description' for s in SIDES]
    already = [t for t in added_topics if t in types]
    if already:
        raise BagError(bag, f'already annotated (it has {", ".join(already)})')
    scn = bag_scenario(reader, scenario)
    setup = build(scn)
    arms = {'master': setup.master_arm, 'slave': setup.slave_arm}
    n = setup.master_arm.n
    base = side_bases(side_offset_m)
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types

    lockstep = scn.graph.mode == 'lockstep'
    tc = scn.control_period_s
    added: list[tuple[int, str, bytes]] = []
    remote_count = {s: 0 for s in SIDES}
    first_ns = None
    for raw, msg in reader.decoded(topics=[f'/{s}/joint_states' for s in SIDES]
                                   + [f'/channel/to_{s}/joint_states' for s in SIDES]):
        first_ns = raw.log_time_ns if first_ns is None else first_ns
        q = np.asarray(msg.position[:n], dtype=np.float64)
        if q.size != n or not np.all(np.isfinite(q)):
            continue
        m = re.fullmatch(r'/(master|slave)/joint_states', raw.topic)
        if m:
            side = m.group(1)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            added.append((raw.log_time_ns, '/tf', tf_message(ts, stamp, f'{side}/', arms[side], q,
                                                             base[side])))
            continue
        side = re.fullmatch(r'/channel/to_(master|slave)/joint_states', raw.topic).group(1)
        remote = 'slave' if side == 'master' else 'master'
        k = remote_count[side]
        remote_count[side] += 1
        stamp = int(round(k * tc * 1e9)) if lockstep else raw.log_time_ns
        added.append((raw.log_time_ns, '/tf', tf_message(ts, stamp, f'{side}/remote/', arms[remote],
                                                         q, base[side])))
    if first_ns is None:
        raise BagError(bag, 'no joint states to annotate')
    string = T['std_msgs/msg/String']
    for side in SIDES:
        remote = 'slave' if side == 'master' else 'master'
        for topic, text in ((f'/{side}/robot_description',
                             prefixed_urdf(_description(setup, side), f'{side}/')),
                            (f'/{side}/remote/robot_description',
                             prefixed_urdf(_description(setup, remote), f'{side}/remote/'))):
            added.append((first_ns, topic, bytes(ts.serialize_cdr(string(data=text),
                                                                   'std_msgs/msg/String'))))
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
    tf_def = ts.generate_msgdef('tf2_msgs/msg/TFMessage', ros_version=2)[0]
    writer.add_topic('/tf', 'tf2_msgs/msg/TFMessage', msgdef=tf_def,
                     hash_str=ts.hash_rihs01('tf2_msgs/msg/TFMessage'))
    latched = [{'history': 'keep_last', 'depth': 1, 'reliability': 'reliable',
                'durability': 'transient_local', 'deadline': {'sec': 0, 'nsec': 0},
                'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
                'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
                'avoid_ros_namespace_conventions': False}]
    for topic in added_topics[1:]:
        writer.add_topic(topic, 'std_msgs/msg/String', latched)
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
        old.unlink()
        shutil.move(str(target / writer.file_name), str(src / writer.file_name))
        shutil.move(str(target / 'metadata.yaml'), str(src / 'metadata.yaml'))
        shutil.rmtree(scratch)
    return counts


def _metadata_records(reader: BagReader) -> list[tuple[str, dict[str, str]]]:
    from mcap.reader import make_reader
    with reader.file.open('rb') as fh:
        return [(rec.name, dict(rec.metadata)) for rec in make_reader(fh).iter_metadata()]
