"""The lock-step input of one side: its arm's state and its tip wrench of one step in one
``sensor_msgs/JointState`` on ``<side>/lockstep_input`` (``graph.lockstep_input``, on by
default in lock-step).

In lock-step a step's state and wrench always travel together, and every delivery costs its
receiver a wake-up. plant_sim therefore publishes them as one message, which the side's
controller reads (and the relay, for a law that sends its arm's state), and publishes
``<side>/joint_states`` and ``<side>/wrench`` only to the subscribers they have (recorders,
Foxglove, a collector): one publication and two deliveries per side and step, where the two
topics took two publications and three deliveries. Those two topics, and every recorded bag,
stay as they are. The fields:

* ``header.stamp``: the step's time t_k [s]; ``header.frame_id``: the wrench's frame (as on
  ``<side>/wrench``);
* ``name``: the arm's joint names, then ``wrench/x``, ``wrench/y``, ``wrench/z``;
* ``position``: q [rad] per joint, then the tip force F_x, F_y, F_z [N] (a planar arm's
  F_z is 0);
* ``velocity``: qdot [rad/s] per joint, then 0, 0, 0;
* ``effort``: the torque being applied [N m] per joint (as on ``<side>/joint_states``), then
  the wrench's torque x, y, z [N m] (0).

The state part re-serialized (:func:`state_bytes`) is the very message plant_sim publishes on
``<side>/joint_states`` for the step, byte for byte: what the relay delays.
"""

from __future__ import annotations

from typing import Any, Sequence

from .wire import (Header, JointStateView, Vector3, Wrench, WrenchStampedView,
                   encode_joint_state)

__all__ = ['WRENCH_NAMES', 'input_bytes', 'split', 'state_bytes']

WRENCH_NAMES = ('wrench/x', 'wrench/y', 'wrench/z')
_ZEROS = (0.0, 0.0, 0.0)


def input_bytes(names: Sequence[str], frame_id: str, sec: int, nanosec: int, q: Sequence[float],
                qd: Sequence[float], applied: Sequence[float], force: Sequence[float],
                torque: Sequence[float] = _ZEROS) -> bytes:
    """The serialized message of one step (``force`` [N] of 2 or 3 values: a planar arm's
    has no z)."""
    f = tuple(force)
    if len(f) < 3:
        f += (0.0,) * (3 - len(f))
    return encode_joint_state((*names, *WRENCH_NAMES), sec, nanosec, (*q, *f), (*qd, *_ZEROS),
                              (*applied, *torque), frame_id)


def split(guard: Any, topic_name: str, msg: JointStateView
          ) -> tuple[JointStateView, WrenchStampedView] | None:
    """The state and the wrench one message carries, shaped as the messages of
    ``<side>/joint_states`` and ``<side>/wrench`` (each then validated as those are), or None
    (rejected and counted: the last three entries are not the wrench's)."""
    name, pos, eff = msg.name, msg.position, msg.effort
    if tuple(name[-3:]) != WRENCH_NAMES:
        guard.reject(topic_name, 'joint_names', f'{list(name)[-3:]} as the last names instead '
                     f'of {list(WRENCH_NAMES)}')
        return None
    if len(pos) < 3 or len(eff) < 3 or len(msg.velocity) < 3:
        guard.reject(topic_name, 'joint_count', f'{len(pos)} positions, {len(msg.velocity)} '
                     f'velocities and {len(eff)} efforts: the wrench needs the last 3 of each')
        return None
    header = msg.header
    state = JointStateView(Header(header.stamp), name[:-3], pos[:-3], msg.velocity[:-3],
                           eff[:-3])
    wrench = WrenchStampedView(header, Wrench(Vector3(*pos[-3:]), Vector3(*eff[-3:])))
    return state, wrench


def state_bytes(state: JointStateView) -> bytes:
    """A state part as plant_sim's ``<side>/joint_states`` message of its step."""
    s = state.header.stamp
    return encode_joint_state(state.name, s.sec, s.nanosec, state.position, state.velocity,
                              state.effort)
