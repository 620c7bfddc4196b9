"""The tips plant_sim publishes in a task-space run: ``<side>/ee_pose`` and ``<side>/ee_twist``.

No ROS here: :class:`Tip` turns a side's joint state into its tip's pose and twist, in the
side's own base frame, named as the graph's /tf frames are (``<side>/<base link>``: the first
link of the arm kind's ``link_poses``, under the side's prefix, as plant_sim's robot
description and ``teleop-bag annotate`` name it).

* pose: the tip link's position [m] and orientation (unit quaternion x, y, z, w) as
  ``kind.link_poses(arm, q)`` gives them for its last link, the tip. A URDF arm's is read from
  its tip frame alone (``arm.tip_pose``: the same frame and numbers, without placing every
  other body, 4 us against 230 us for the Panda); a planar arm's lies in the plane z = 0 and is
  turned about z by q_1 + ... + q_n; a device's handle is unrotated.
* twist: linear ``J(q) qdot`` [m/s] (``arm.jacobian``; a planar arm's 2 rows padded with
  z = 0), angular ``J_w(q) qdot`` [rad/s] from ``arm.spatial_jacobian`` where the arm has
  one (URDF arms: the base frame's axes at the tip). An arm without one (the device, whose
  handle does not turn; the planar arm, whose tip does turn about z) gets zeros.

Only a task-space run publishes them (:func:`tips`: none for a joint-space run, whose topics
and cost stay as they were).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from teleop_core.models.kinds import quat_from_matrix

__all__ = ['Tip', 'tips']

Vec = npt.NDArray[np.float64]
ZERO3 = (0.0, 0.0, 0.0)


class Tip:
    """One side's tip: :meth:`state` of a joint state."""

    def __init__(self, setup: Any, side: str) -> None:
        s = setup.side(side)
        self.arm = s.arm
        self.kind = s.kind or setup.kind
        links = self.kind.link_poses(self.arm, np.zeros(self.arm.n))
        #: the frame the pose and twist are in: the arm's base link, under the side's prefix
        self.frame_id = f'{side}/{links[0][0]}'
        #: the tip link (the last of link_poses)
        self.link = links[-1][0]
        # a URDF arm: its tip frame alone, if that is the last link (it is for every arm
        # here; otherwise link_poses' last, as the brief of the topic says)
        pose = getattr(self.arm, 'tip_pose', None)
        self._tip_pose = pose if pose is not None and getattr(self.arm, 'tip', None) == \
            self.link else None
        self._spatial = getattr(self.arm, 'spatial_jacobian', None)

    def pose(self, q: Sequence[float]) -> tuple[Vec, tuple[float, ...]]:
        """The tip's position (3,) [m] and quaternion (x, y, z, w) in the base frame."""
        if self._tip_pose is not None:
            p, rot = self._tip_pose(q)
            return p, tuple(float(v) for v in quat_from_matrix(rot))
        _, p, quat = self.kind.link_poses(self.arm, q)[-1]
        return p, tuple(float(v) for v in quat)

    def twist(self, q: Sequence[float], qd: Sequence[float]) -> tuple[Vec, Vec | tuple]:
        """The tip's linear (3,) [m/s] and angular (3,) [rad/s] velocity in the base frame."""
        qd = np.asarray(qd, dtype=np.float64)
        if self._spatial is not None:
            jac = self._spatial(q)
            return jac[:3] @ qd, jac[3:] @ qd
        v = self.arm.jacobian(q) @ qd
        return np.concatenate([v, np.zeros(3 - v.size)]) if v.size < 3 else v, ZERO3

    def state(self, q: Sequence[float], qd: Sequence[float]
              ) -> tuple[Vec, tuple[float, ...], Vec, Vec | tuple]:
        """position [m], quaternion, linear [m/s] and angular [rad/s] velocity."""
        q = np.asarray(q, dtype=np.float64)
        p, quat = self.pose(q)
        v, w = self.twist(q, qd)
        return p, quat, v, w


def tips(setup: Any, sides: Sequence[str]) -> dict[str, Tip]:
    """The tips of ``sides`` a plant publishes: all of them in a task-space run
    (``setup.task_space``), none otherwise."""
    return {s: Tip(setup, s) for s in sides} if setup.task_space else {}
