"""Message <-> core conversions (SI units throughout)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

__all__ = ['to_stamp', 'from_stamp', 'stamp_ns', 'joint_names', 'make_joint_state',
           'make_wrench', 'wrench_force', 'step_of']


def to_stamp(t: float) -> Time:
    """Seconds -> builtin_interfaces/Time (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def from_stamp(stamp: Time) -> float:
    return stamp_ns(stamp) * 1e-9


def step_of(stamp: Time, period_s: float) -> int:
    """The control step a stamp belongs to (stamps are k * period)."""
    return int(round(stamp_ns(stamp) * 1e-9 / period_s))


def joint_names(side: str, n: int) -> list[str]:
    return [f'{side}_joint{i + 1}' for i in range(n)]


def make_joint_state(names: list[str], t: float, q: np.ndarray | None = None,
                     qd: np.ndarray | None = None, effort: np.ndarray | None = None) -> JointState:
    msg = JointState()
    msg.header.stamp = to_stamp(t)
    msg.name = names
    if q is not None:
        msg.position = [float(v) for v in q]
    if qd is not None:
        msg.velocity = [float(v) for v in qd]
    if effort is not None:
        msg.effort = [float(v) for v in effort]
    return msg


def make_wrench(frame: str, t: float, force: np.ndarray) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp = to_stamp(t)
    msg.header.frame_id = frame
    msg.wrench.force.x = float(force[0])
    msg.wrench.force.y = float(force[1])
    return msg


def wrench_force(msg: WrenchStamped) -> np.ndarray:
    return np.array([msg.wrench.force.x, msg.wrench.force.y])
