"""The pinocchio engine: forward dynamics by ABA, the builtin's RK4 and zero-order hold.

Each of the four RK4 stages evaluates, at the stage's state: the tip's position and Jacobian
(one ``computeFrameJacobian``, which also places the tip frame), the spring-damper force
``F = f_ext + b J qdot + k (X - x0)``, and ``qddot = aba(q, qdot, tau - f(qdot) - J^T F + L)``.

``L`` holds each joint inside the URDF's position limits, as a real arm's end stops and MuJoCo's
limit constraints do: beyond a limit, a spring-damper ``-k_i (q_i - limit) - b_i qdot_i``
(towards the inside only, zero within the limits). Its stiffness follows the joint's own
inertia ``I_i`` (the diagonal of M in the initial pose) and the plant step, so that RK4 stays
well inside its stability region: ``k_i = I_i (0.3 / dt)^2``, critically damped
(``b_i = 2 sqrt(k_i I_i)``); for the Panda at 1 ms that is 600 N m/rad at joint 7 and 140,000
at joint 2, 0.25 mrad into the limit under joint 4's gravity torque.
Any URDF arm (:class:`~teleop_core.models.urdf.UrdfArm`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..models.urdf import UrdfArm
from .base import Arr, Engine

__all__ = ['PinocchioEngine']


@njit(cache=True)
def _k_spring(jac6, x, x0, qd, fext, b, k, wall):
    """F = f_ext + b J qdot + k (X - x0) - lambda n [N] from the linear rows of the frame
    Jacobian; ``wall`` = [k_w, b_w, point (3), n (3)] (k_w = 0: none; see SpringDamper)."""
    f = np.empty(3)
    xd = np.zeros(3)
    n = qd.shape[0]
    for r in range(3):
        for i in range(n):
            xd[r] += jac6[r, i] * qd[i]
        f[r] = fext[r] + b * xd[r] + k * (x[r] - x0[r])
    if wall[0] != 0.0:
        d = 0.0
        dd = 0.0
        for r in range(3):
            d += (wall[2 + r] - x[r]) * wall[5 + r]
            dd -= xd[r] * wall[5 + r]
        lam = wall[0] * d + wall[1] * dd if d > 0.0 else 0.0
        if lam > 0.0:
            for r in range(3):
                f[r] -= lam * wall[5 + r]
    return f


@njit(cache=True)
def _k_net(jac6, x, x0, q, qd, tau, fext, b, k, wall, visc, coul, lo, hi, k_lim, b_lim):
    """tau - f(qdot) - J^T F + L: the torque ABA integrates (friction: viscous + Coulomb;
    L: the end stops beyond the position limits)."""
    f = _k_spring(jac6, x, x0, qd, fext, b, k, wall)
    n = qd.shape[0]
    net = np.empty(n)
    for i in range(n):
        v = qd[i]
        sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        net[i] = tau[i] - visc[i] * v - coul[i] * sgn - (jac6[0, i] * f[0] + jac6[1, i] * f[1]
                                                          + jac6[2, i] * f[2])
        if q[i] > hi[i]:
            net[i] -= k_lim[i] * (q[i] - hi[i]) + b_lim[i] * v
        elif q[i] < lo[i]:
            net[i] -= k_lim[i] * (q[i] - lo[i]) + b_lim[i] * v
    return net


@njit(cache=True)
def _k_stage(q, qd, v, a, h):
    """The next RK4 stage's state: (q + h v, qdot + h a)."""
    return q + h * v, qd + h * a


@njit(cache=True)
def _k_combine(q, qd, v1, v2, v3, v4, a1, a2, a3, a4, dt):
    for i in range(q.shape[0]):
        q[i] += dt / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
        qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])


class PinocchioEngine(Engine):
    name = 'pinocchio'

    def __init__(self, arm: UrdfArm, spring, dt: float, q0=None,  # noqa: ANN001
                 joint_limits: bool = True) -> None:
        if not isinstance(arm, UrdfArm):
            raise TypeError('the pinocchio engine integrates URDF arms')
        super().__init__(arm, spring, dt)
        lim = arm.limits
        self._lo = lim.position_lo.copy() if joint_limits else np.full(arm.n, -np.inf)
        self._hi = lim.position_hi.copy() if joint_limits else np.full(arm.n, np.inf)
        inertia = np.diag(arm.inertia(np.zeros(arm.n) if q0 is None else q0))
        self._k_lim = inertia * (0.3 / dt) ** 2
        self._b_lim = 2.0 * np.sqrt(self._k_lim * inertia)
        pin = arm.pin
        self._jac = pin.computeFrameJacobian
        self._aba = pin.aba
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._m, self._d, self._fid = arm.model, arm.data, arm.fid
        self._visc, self._coul = arm.viscous, arm.coulomb
        self._b, self._k = float(spring.b), float(spring.k)
        self._x0 = np.asarray(spring.x0, dtype=np.float64)
        self._wall = np.asarray(spring.wall, dtype=np.float64)
        # continuous joints: the state is an angle per joint, Pinocchio's configuration
        # has (cos, sin) for them: map each stage's angles onto it
        self._cfg = arm.config if arm.model.nq != arm.model.nv else (lambda q: q)

    def tip_force(self, q: Arr, qd: Arr, fext: Arr) -> Arr:
        q = np.asarray(q, dtype=np.float64)
        jac = self._jac(self._m, self._d, self._cfg(q), self._fid, self._lwa)
        return _k_spring(jac, self._d.oMf[self._fid].translation, self._x0,
                         np.asarray(qd, dtype=np.float64), np.asarray(fext, dtype=np.float64),
                         self._b, self._k, self._wall)

    def _accel(self, q: Arr, qd: Arr, tau: Arr, fext: Arr) -> Arr:
        cfg = self._cfg(q)
        jac = self._jac(self._m, self._d, cfg, self._fid, self._lwa)
        net = _k_net(jac, self._d.oMf[self._fid].translation, self._x0, q, qd, tau, fext,
                     self._b, self._k, self._wall, self._visc, self._coul, self._lo, self._hi,
                     self._k_lim, self._b_lim)
        return self._aba(self._m, self._d, cfg, qd, net)

    def step(self, q: Arr, qd: Arr, tau: Arr, f0: Arr, fh: Arr, f1: Arr) -> None:
        dt = self.dt
        v1 = qd.copy()
        a1 = self._accel(q, v1, tau, f0)
        q2, v2 = _k_stage(q, qd, v1, a1, 0.5 * dt)
        a2 = self._accel(q2, v2, tau, fh)
        q3, v3 = _k_stage(q, qd, v2, a2, 0.5 * dt)
        a3 = self._accel(q3, v3, tau, fh)
        q4, v4 = _k_stage(q, qd, v3, a3, dt)
        a4 = self._accel(q4, v4, tau, f1)
        _k_combine(q, qd, v1, v2, v3, v4, a1, a2, a3, a4, dt)
