"""What a robot model provides: the joint-space quantities of eq. (1) and the tip's kinematics.

A control law never looks inside a model. It sees q, qdot, the remote side's signals and
what the model computes for it: J(q)^T F (the measured tip force in joint space), G(q) and, for
adaptive gravity compensation, a gravity regressor Y(q) with G(q) = Y(q) theta. An engine
(the plant) integrates ``M(q) qddot + C(q, qdot) qdot + G(q) + f(qdot) = tau - J^T F``
through :meth:`ArmModel.acceleration`. A new robot is a new model; laws and engines stay.

Units: q [rad], qdot [rad/s], tau [N m], tip position [m], tip force [N]. ``task_dim`` is 2 for
the planar arms (a force in the arm's plane) and 3 for URDF arms (a force at the tip frame's
origin, in the base frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ['ArmModel', 'JointLimits']

Vec = npt.NDArray[np.float64]


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits (inf where the model gives none): position [rad], velocity [rad/s],
    effort [N m]."""

    position_lo: Vec
    position_hi: Vec
    velocity: Vec
    effort: Vec

    @staticmethod
    def unlimited(n: int) -> 'JointLimits':
        inf = np.full(n, np.inf)
        return JointLimits(-inf, inf.copy(), inf.copy(), inf.copy())


class ArmModel:
    """The interface; subclasses give every method. ``n``: controlled joints."""

    n: int
    task_dim: int
    gravity: float
    joint_names: tuple[str, ...]
    limits: JointLimits

    def inertia(self, q: npt.ArrayLike) -> Vec:
        """M(q), (n, n) [kg m^2], symmetric positive definite (Property 1)."""
        raise NotImplementedError

    def coriolis(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Vec:
        """C(q, qdot), (n, n) [kg m^2/s], with Mdot - 2C skew-symmetric (Property 2)."""
        raise NotImplementedError

    def gravity_torque(self, q: npt.ArrayLike) -> Vec:
        """G(q), (n,) [N m]."""
        raise NotImplementedError

    def friction(self, qd: npt.ArrayLike) -> Vec:
        """Viscous plus Coulomb friction, (n,) [N m]."""
        raise NotImplementedError

    def fk(self, q: npt.ArrayLike) -> Vec:
        """Tip position, (task_dim,) [m]."""
        raise NotImplementedError

    def jacobian(self, q: npt.ArrayLike) -> Vec:
        """Tip Jacobian d fk / d q, (task_dim, n) [m/rad]."""
        raise NotImplementedError

    def link_points(self, q: npt.ArrayLike) -> Vec:
        """Points along the arm from the base to the tip, (k, task_dim) [m] (for drawing)."""
        raise NotImplementedError

    def jtf(self, q: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        """J(q)^T F, (n,) [N m], for a tip force F (task_dim,) [N]."""
        raise NotImplementedError

    def gravity_regressor(self, q: npt.ArrayLike) -> Vec:
        """Y(q), (n, p), with G(q) = Y(q) theta (theta: :meth:`gravity_parameters`)."""
        raise NotImplementedError

    def gravity_parameters(self) -> Vec:
        """theta, (p,), the model's true gravity parameters (units per model)."""
        raise NotImplementedError

    def acceleration(self, q: npt.ArrayLike, qd: npt.ArrayLike, tau_net: npt.ArrayLike) -> Vec:
        """qddot [rad/s^2] for the net joint torque tau_net = tau - J^T F [N m] (friction
        included)."""
        raise NotImplementedError

    def _q(self, q: object, name: str = 'q') -> Vec:
        arr = np.asarray(q, dtype=np.float64)
        if arr.shape != (self.n,):
            raise ValueError(f'{name} must have shape ({self.n},), got {arr.shape}')
        return arr

    def _f(self, force: object) -> Vec:
        arr = np.asarray(force, dtype=np.float64)
        if arr.shape != (self.task_dim,):
            raise ValueError(f'force must have shape ({self.task_dim},), got {arr.shape}')
        return arr
