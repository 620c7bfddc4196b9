"""Operator and environment force models (section 4).

Operator on the master end point:  ``F_h = f_h(t) + b_h Xdot_m + k_h (X_m - x_m0)``  [N]
Environment on the slave end point: ``F_e = b_e Xdot_s + k_e (X_s - x_s0)``          [N]

The paper prints ``b_h X_m``; damping acts on velocity, so ``Xdot_m`` is used. Both forces enter
the dynamics (1) as ``tau - J^T F``. ``f_h`` is the paper's trapezoid (Figure 4 is missing):
0 before 2 s, a linear ramp to the amplitude at 3 s, held to 7 s, back to 0 at 8 s, on x and y.
Forces have one component per task axis: 2 for a planar arm (its plane), 3 for a URDF arm (its
base frame).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import ScenarioError

__all__ = ['Trapezoid', 'HandPath', 'SpringDamper']

Arr = npt.NDArray[np.float64]


class Trapezoid:
    """Trapezoidal force profile f(t) (d,) [N] with corners t0 < t1 <= t2 < t3 [s]."""

    def __init__(self, amplitude_n: npt.ArrayLike, t0: float, t1: float, t2: float,
                 t3: float) -> None:
        if not (t0 <= t1 <= t2 <= t3):
            raise ScenarioError('operator.force', [t0, t1, t2, t3],
                                'corner times t_rise_start <= t_rise_end <= t_fall_start <= t_fall_end')
        self.amp = np.asarray(amplitude_n, dtype=np.float64).reshape(-1)
        self.t0, self.t1, self.t2, self.t3 = float(t0), float(t1), float(t2), float(t3)

    def shape(self, t: npt.ArrayLike) -> Arr:
        """Dimensionless envelope in [0, 1]."""
        t = np.asarray(t, dtype=np.float64)
        up = np.clip((t - self.t0) / (self.t1 - self.t0), 0.0, 1.0) if self.t1 > self.t0 \
            else (t >= self.t0).astype(np.float64)
        down = np.clip((self.t3 - t) / (self.t3 - self.t2), 0.0, 1.0) if self.t3 > self.t2 \
            else (t < self.t3).astype(np.float64)
        return np.minimum(up, down)

    def __call__(self, t: npt.ArrayLike) -> Arr:
        """f(t): shape (d,) for scalar t, (len(t), d) for an array [N]."""
        env = self.shape(t)
        return env[..., None] * self.amp


class HandPath(Trapezoid):
    """The trapezoid ``f(t)`` plus a hand whose set point traces a path: with the spring k_h
    [N/m] pulling towards ``x0 + p(t)``, ``p_i(t) = A_i (sin(2 pi f_i (t - t0) + phi_i) -
    sin(phi_i))`` for t >= t0 (0 before), the force gains ``-k_h p(t)`` [N]."""

    def __init__(self, base: Trapezoid, stiffness: float, amplitude_m: npt.ArrayLike,
                 frequency_hz: npt.ArrayLike, phase_rad: npt.ArrayLike, start_s: float) -> None:
        super().__init__(base.amp, base.t0, base.t1, base.t2, base.t3)
        d = self.amp.size
        self.k = float(stiffness)
        self.a = np.broadcast_to(np.asarray(amplitude_m, dtype=np.float64), (d,)).copy()
        self.f = np.broadcast_to(np.asarray(frequency_hz, dtype=np.float64), (d,)).copy()
        self.phi = np.broadcast_to(np.asarray(phase_rad, dtype=np.float64), (d,)).copy()
        self.start = float(start_s)

    def offset(self, t: npt.ArrayLike) -> Arr:
        """p(t) [m]: (d,) for scalar t, (len(t), d) for an array."""
        t = np.asarray(t, dtype=np.float64)
        tt = np.maximum(t - self.start, 0.0)[..., None]
        return self.a * (np.sin(2.0 * np.pi * self.f * tt + self.phi) - np.sin(self.phi))

    def __call__(self, t: npt.ArrayLike) -> Arr:
        return super().__call__(t) - self.k * self.offset(t)


class SpringDamper:
    """``F = f_ext(t) + b Xdot + k (X - x0) - lambda n`` [N]; b [N s/m], k [N/m], x0 [m].

    ``wall``: an optional unilateral wall, a plane through ``point`` with the unit normal
    ``n`` out of it, as ``(stiffness [N/m], damping [N s/m], point [m], normal)``. At depth
    d = (point - X) . n > 0 it pushes back with lambda = k_w d - b_w Xdot . n when that is
    positive (it never pulls), so the arm's force on it is -lambda n. Packed for the compiled
    kernels as ``self.wall`` = [k_w, b_w, point, n] (k_w = 0: no wall).
    """

    def __init__(self, damping: float, stiffness: float, rest_point: npt.ArrayLike,
                 external: Trapezoid | None = None,
                 wall: tuple[float, float, npt.ArrayLike, npt.ArrayLike] | None = None) -> None:
        self.b, self.k = float(damping), float(stiffness)
        self.x0 = np.asarray(rest_point, dtype=np.float64).reshape(-1)
        self.external = external
        dim = self.x0.size
        self.wall = np.zeros(2 + 2 * dim)
        if wall is not None:
            kw, bw, point, normal = wall
            n = np.asarray(normal, dtype=np.float64).reshape(-1)
            self.wall = np.concatenate([[float(kw), float(bw)],
                                        np.asarray(point, dtype=np.float64).reshape(-1),
                                        n / np.linalg.norm(n)])
        if external is not None and external.amp.shape != self.x0.shape:
            raise ScenarioError('operator.force.amplitude_n', external.amp.tolist(),
                                f'{self.x0.size} numbers, as many as rest_point_m')

    def external_force(self, t: npt.ArrayLike) -> Arr:
        t = np.asarray(t, dtype=np.float64)
        if self.external is None:
            return np.zeros(t.shape + self.x0.shape)
        return self.external(t)

    def force(self, t: float, x: Arr, xd: Arr) -> Arr:
        return self.external_force(t) + self.b * xd + self.k * (x - self.x0)
