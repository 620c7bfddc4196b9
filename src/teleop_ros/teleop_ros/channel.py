"""What crosses the channel, as ``sensor_msgs/JointState`` (standard types only: see DESIGN.md).

A P+d law sends its arm's state: the relay forwards plant_sim's ``<side>/joint_states``. The
other families send a payload their controller publishes on ``channel/from_<side>``, one
message per control period, which the relay delays into ``channel/to_<other side>/joint_states``
exactly as it delays a state (one DelayLine, the same sample and packet semantics, loss and
reordering). The message's fields:

* ``header.stamp``: the control instant t_k the payload answers [s];
* ``name``: the sender's joint names, then one ``channel/<scalar>`` entry per scalar;
* ``position``: q [rad] per joint, then the scalars' values (units below);
* ``velocity``: qdot [rad/s] per joint, then 0 per scalar;
* ``effort``: the law's per-joint signal, then 0 per scalar; empty for a law without one.

Per law (``Controller.channel_signal``, ``channel_scalars``):

=============  ==============================================  ==============================
law            effort (per joint)                              scalars
=============  ==============================================  ==============================
wave           the outgoing wave w_out [sqrt(W)]               ``channel/step``: the sender's
                                                               step k [1]
tdpa           (empty)                                         ``channel/energy_in``: the
                                                               energy that entered the port,
                                                               E_in [J]
fourchannel    J^T F, the arm's measured tip force in joint    (none)
               space [N m]
=============  ==============================================  ==============================

A computed payload (wave, tdpa: ``lag`` 1) leaves after the law ran; the relay treats it as
sent one control period after its stamp, so the graph computes what the monolithic
simulation does.

A task-space law (``ts_*``: :mod:`teleop_core.controllers.taskspace`) always sends a payload,
ts_pd too: it is in task coordinates, the tip in the slave's base frame B (the master's through
the device map and its clutch, which only the sender knows), not its arm's joint state, and
the two sides' joint counts may differ. Its per-joint entries are then the task axes, named
``task/x``, ``task/y`` (, ``task/z``): position x [m], velocity xdot [m/s], effort the inner
law's per-axis signal (the four-channel's F in B [N], the wave's w_out).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState

from teleop_core.controllers.base import Controller
from teleop_core.controllers.taskspace import is_task_law

from . import topics
from .conversions import stamp_parts
from .wire import encode_joint_state

__all__ = ['sends_state', 'input_topic', 'payload_axes', 'payload_names', 'payload_bytes',
           'decode_payload']


def sends_state(ctrl: Controller | type[Controller]) -> bool:
    """A law whose payload is its arm's state (the P+d family in joint space): the relay reads
    plant_sim. A task-space law's payload is in task coordinates: its controller sends it."""
    return (ctrl.channel_signal is None and not ctrl.channel_scalars and ctrl.lag == 0
            and not is_task_law(ctrl))


def payload_axes(ctrl: Controller, joint_names: list[str]) -> list[str]:
    """The names of a payload's per-joint entries: the sender's joint names, or for a
    task-space law its task axes (``task/x`` ..., one per axis of B)."""
    if is_task_law(ctrl):
        return [f'task/{a}' for a in ctrl.axes.joint_names]  # type: ignore[attr-defined]
    return list(joint_names)


def input_topic(ctrl: Controller | type[Controller], side: str, lockstep_input: bool = False
                ) -> str:
    """The topic the relay delays for ``side``'s law (``lockstep_input``: a state comes with
    its wrench, :mod:`teleop_ros.lockstep_input`)."""
    if not sends_state(ctrl):
        return topics.from_side(side)
    return topics.lockstep_input(side) if lockstep_input else topics.joint_states(side)


def payload_names(ctrl: Controller, joint_names: list[str]) -> list[str]:
    """The JointState names of ``ctrl``'s payload: :func:`payload_axes`, then the scalars."""
    return payload_axes(ctrl, joint_names) + [f'channel/{name}'
                                              for name, _ in ctrl.channel_scalars]


def payload_bytes(ctrl: Controller, joint_names: list[str], t: float,
                  payload: np.ndarray) -> bytes:
    """The serialized JointState (:mod:`teleop_ros.wire`) carrying ``payload`` (layout:
    controllers.base) stamped t [s]: what a controller publishes."""
    n = len(payload_axes(ctrl, joint_names))
    m = len(ctrl.channel_scalars)
    vals = [float(v) for v in payload]
    scalars = vals[len(vals) - m:] if m else []
    effort = vals[2 * n:3 * n] + [0.0] * m if ctrl.channel_signal else ()
    return encode_joint_state(payload_names(ctrl, joint_names), *stamp_parts(t),
                              vals[:n] + scalars, vals[n:2 * n] + [0.0] * m, effort)


def decode_payload(guard: Any, topic: str, msg: JointState, ctrl: Controller,
                   joint_names: list[str], side: str) -> np.ndarray | None:
    """The payload of a channel message of ``side``'s law, or None (rejected and counted:
    wrong names or counts, non-finite values, joint states outside the limits; a task-space
    payload is held to the scalar bounds only, not to the arm's joint limits)."""
    axes = payload_axes(ctrl, joint_names)
    n = len(axes)
    names = payload_names(ctrl, joint_names)
    m = len(names) - n
    if list(msg.name) != names or len(msg.position) != n + m or len(msg.velocity) != n + m:
        guard.reject(topic, 'joint_count' if len(msg.name) != len(names) else 'joint_names',
                     f'expected the entries {names} in name, position and velocity')
        return None
    signal = ctrl.channel_signal is not None
    if signal and len(msg.effort) != n + m:
        guard.reject(topic, 'joint_count', f'{len(msg.effort)} efforts for {n + m} entries')
        return None
    joint = SimpleNamespace(name=list(msg.name[:n]), position=list(msg.position[:n]),
                            velocity=list(msg.velocity[:n]))
    arr = guard.joint_values(topic, joint, axes, None if is_task_law(ctrl) else side)
    if arr is None:
        return None
    extra = list(msg.position[n:]) + (list(msg.effort[:n]) if signal else [])
    if not all(math.isfinite(v) for v in extra):
        guard.reject(topic, 'non_finite', 'NaN or Inf in the channel signal or scalars')
        return None
    parts = [arr[0], arr[1]]
    if signal:
        parts.append(np.array(msg.effort[:n], dtype=np.float64))
    parts.append(np.array(msg.position[n:], dtype=np.float64))
    return np.concatenate(parts)
