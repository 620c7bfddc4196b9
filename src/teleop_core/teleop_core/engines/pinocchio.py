"""The pinocchio engine: forward dynamics by ABA, the builtin's RK4 and zero-order hold.

Each of the four RK4 stages evaluates, at the stage's state: the tip's position and Jacobian
(one ``computeFrameJacobian``, which also places the tip frame), the spring-damper force
``F = f_ext + b J qdot + k (X - x0)``, and ``qddot = aba(q, qdot, tau - f(qdot) - J^T F)``.
Any URDF arm (:class:`~teleop_core.models.urdf.UrdfArm`).
"""

from __future__ import annotations

import numpy as np

from ..models.urdf import UrdfArm
from .base import Arr, Engine

__all__ = ['PinocchioEngine']


class PinocchioEngine(Engine):
    name = 'pinocchio'

    def __init__(self, arm: UrdfArm, spring, dt: float) -> None:  # noqa: ANN001
        if not isinstance(arm, UrdfArm):
            raise TypeError('the pinocchio engine integrates URDF arms')
        super().__init__(arm, spring, dt)
        pin = arm.pin
        self._jac = pin.computeFrameJacobian
        self._aba = pin.aba
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._m, self._d, self._fid = arm.model, arm.data, arm.fid
        self._visc, self._coul = arm.viscous, arm.coulomb
        self._b, self._k = float(spring.b), float(spring.k)
        self._x0 = np.asarray(spring.x0, dtype=np.float64)
        if arm.model.nq != arm.model.nv:
            raise TypeError('continuous joints: use the joints\' angle form (not supported by '
                            'the pinocchio engine yet)')

    def _force(self, q: Arr, qd: Arr, fext: Arr) -> tuple[Arr, Arr]:
        jac = self._jac(self._m, self._d, q, self._fid, self._lwa)[:3]
        x = self._d.oMf[self._fid].translation
        return fext + self._b * (jac @ qd) + self._k * (x - self._x0), jac

    def tip_force(self, q: Arr, qd: Arr, fext: Arr) -> Arr:
        return self._force(np.asarray(q, dtype=np.float64), np.asarray(qd, dtype=np.float64),
                           np.asarray(fext, dtype=np.float64))[0]

    def _accel(self, q: Arr, qd: Arr, tau: Arr, fext: Arr) -> Arr:
        f, jac = self._force(q, qd, fext)
        net = tau - jac.T @ f - (self._visc * qd + self._coul * np.sign(qd))
        return self._aba(self._m, self._d, q, qd, net)

    def step(self, q: Arr, qd: Arr, tau: Arr, f0: Arr, fh: Arr, f1: Arr) -> None:
        dt = self.dt
        a1 = self._accel(q, qd, tau, f0)
        v1 = qd.copy()
        q2 = q + 0.5 * dt * v1
        v2 = qd + 0.5 * dt * a1
        a2 = self._accel(q2, v2, tau, fh)
        q3 = q + 0.5 * dt * v2
        v3 = qd + 0.5 * dt * a2
        a3 = self._accel(q3, v3, tau, fh)
        q4 = q + dt * v3
        v4 = qd + dt * a3
        a4 = self._accel(q4, v4, tau, f1)
        q += dt / 6.0 * (v1 + 2.0 * v2 + 2.0 * v3 + v4)
        qd += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
