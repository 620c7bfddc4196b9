"""The interface every control law shares.

A controller runs on one side (master or slave). At each control instant it gets its own arm's
state, the remote side's state as delivered by the channel, and the measured tip force, and
returns the joint torque; its adaptive state advances by one control period.

A law sees joint-space quantities only. Its compiled kernel (``kernel``) takes, for every law
alike::

    kernel(p, s, q, qd, q_remote, qd_remote, jtf, grav, reg, dt, tau)

with the law's packed gains ``p``, its state ``s`` (advanced in place), ``jtf = J(q)^T F``
[N m], ``grav = G(q)`` [N m] and ``reg = Y(q)`` (G = Y theta), which the arm's model
(:mod:`teleop_core.models`) computes: ``grav`` and ``reg`` only for a law whose ``needs`` asks
for them (zeros and an (n, 0) array otherwise). No law imports a model, and no model a law.
The fused simulation calls the same kernels through :mod:`._dispatch`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, ClassVar

import numpy as np
import numpy.typing as npt
from numba import njit

from ..errors import ScenarioError
from ..models.base import ArmModel
from ..schema import param

__all__ = ['Controller', 'register', 'CONTROLLERS', 'make_controller', 'NEEDS_GRAVITY',
           'NEEDS_REGRESSOR']

Vec = npt.NDArray[np.float64]
CONTROLLERS: dict[str, type['Controller']] = {}
#: bits of ``Controller.needs``: the law uses G(q); the law uses the gravity regressor Y(q)
NEEDS_GRAVITY = 1
NEEDS_REGRESSOR = 2


def joint_damping(symbol: str = 'K', default: float = 10.0) -> Any:
    """The P+d family's joint damping gain field (diagonal, per joint)."""
    return param((default,), 'N m s/rad', f'{symbol}: joint damping (diagonal; one value: '
                 'every joint)', lo=0.0, min_length=1)


def joint_stiffness(default: float = 5.0) -> Any:
    """The P+d family's coupling gain field: P on q - q_remote (diagonal, per joint)."""
    return param((default,), 'N m/rad', 'P: proportional gain on q - q_remote (diagonal; one '
                 'value: every joint)', lo=0.0, min_length=1)


@njit(cache=True)
def _k_clip(tau, limit):
    """Clip ``tau`` to +-``limit`` in place; returns how many joints saturated."""
    saturated = 0
    for i in range(tau.shape[0]):
        if tau[i] > limit[i]:
            tau[i] = limit[i]
            saturated += 1
        elif tau[i] < -limit[i]:
            tau[i] = -limit[i]
            saturated += 1
    return saturated


@njit(cache=True)
def _k_no_norms(p, s, n, out):
    out[0] = 0.0
    out[1] = 0.0


@njit(cache=True)
def _k_frobenius(s):
    a = 0.0
    for v in s:
        a += v * v
    return math.sqrt(a)


@njit(cache=True)
def _k_frobenius_norms(p, s, n, out):
    """One estimate (the whole state): its Frobenius norm."""
    out[0] = _k_frobenius(s)
    out[1] = 0.0


def register(cls: type['Controller']) -> type['Controller']:
    CONTROLLERS[cls.name] = cls
    return cls


class Controller:
    """Base class: subclasses give ``name``, ``kind`` (the fused dispatch's number),
    ``gains_type``, ``kernel``, ``_pack``, ``_state_size``; ``needs`` and ``norms_kernel`` where
    they differ from the defaults."""

    name: ClassVar[str]
    kind: ClassVar[int]
    gains_type: ClassVar[type]
    kernel: ClassVar[Callable[..., None]]
    norms_kernel: ClassVar[Callable[..., None]] = _k_no_norms
    needs: ClassVar[int] = 0
    estimate_labels: ClassVar[tuple[str, ...]] = ()

    def __init__(self, arm: ArmModel, gains: Any = None, control_period_s: float = 1e-3,
                 torque_limit_nm: npt.ArrayLike | None = None) -> None:
        self.arm = arm
        self._no_grav = np.zeros(arm.n)
        self._no_reg = np.zeros((arm.n, 0))
        self.gains = gains if gains is not None else self.gains_type()
        if not isinstance(self.gains, self.gains_type):
            raise TypeError(f'{self.name} needs {self.gains_type.__name__}, got {type(gains)}')
        if not control_period_s > 0.0:
            raise ValueError(f'control_period_s must be > 0, got {control_period_s}')
        self.dt = float(control_period_s)
        if torque_limit_nm is None:
            self.limit = np.full(arm.n, np.inf)
        else:
            self.limit = np.broadcast_to(np.asarray(torque_limit_nm, dtype=np.float64),
                                         (arm.n,)).copy()
        self.params = self._pack(self.gains)
        self.state = np.zeros(self._state_size(self.gains))
        self.state[:] = self._initial_state()
        self.saturations = 0

    def _joint_vec(self, name: str, value: tuple[float, ...]) -> Vec:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape == (1,):
            arr = np.repeat(arr, self.arm.n)
        if arr.shape != (self.arm.n,):
            raise ScenarioError(f'{self.name}.{name}', list(value),
                                f'a list of {self.arm.n} numbers (one per joint)')
        return arr

    def _pack(self, g: Any) -> Vec:
        raise NotImplementedError

    def _state_size(self, g: Any) -> int:
        raise NotImplementedError

    def _initial_state(self) -> Vec | float:
        return 0.0

    def reset(self) -> None:
        """Back to the initial estimates (zero for the paper's laws)."""
        self.state[:] = self._initial_state()
        self.saturations = 0

    def step(self, q: npt.ArrayLike, qd: npt.ArrayLike, q_remote: npt.ArrayLike,
             qd_remote: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        """Torque [N m] for own state (q [rad], qd [rad/s]), the delivered remote state and the
        measured tip force (task_dim,) [N]; advances the adaptive state by one control period."""
        n = self.arm.n
        args = [np.asarray(v, dtype=np.float64) for v in (q, qd, q_remote, qd_remote)]
        for label, v in zip(('q', 'qd', 'q_remote', 'qd_remote'), args):
            if v.shape != (n,):
                raise ValueError(f'{label} must have shape ({n},), got {v.shape}')
        model = self.arm
        jtf = model.jtf(args[0], force)
        grav = model.gravity_torque(args[0]) if self.needs & NEEDS_GRAVITY else self._no_grav
        reg = model.gravity_regressor(args[0]) if self.needs & NEEDS_REGRESSOR else self._no_reg
        tau = np.empty(n)
        type(self).kernel(self.params, self.state, *args, jtf, grav, reg, self.dt, tau)
        self.saturations += _k_clip(tau, self.limit)
        return tau

    def warm_up(self) -> None:
        """Run the compiled law once and put the state back: the first call loads (or
        compiles) the kernels, 0.3 s or more, which a node must not spend on its first real
        step."""
        state, saturations = self.state.copy(), self.saturations
        z = np.zeros(self.arm.n)
        try:
            self.step(z, z, z, z, np.zeros(self.arm.task_dim))
            self.estimate_norms()
        finally:
            self.state[:] = state
            self.saturations = saturations

    def estimate_norms(self) -> tuple[float, float]:
        """Norms of the adaptive estimates (e.g. |W_hat|_F, |w_hat|); zeros if none."""
        out = np.zeros(2)
        type(self).norms_kernel(self.params, self.state, self.arm.n, out)
        return float(out[0]), float(out[1])

    def estimates(self) -> dict[str, Vec]:
        return {}

    def describe(self) -> dict[str, Any]:
        return {'name': self.name, 'gains': dataclasses.asdict(self.gains)}


def make_controller(name: str, arm: ArmModel, gains: Any = None, **kw: Any) -> Controller:
    """Controller by registered name (``proposed``, ``nuno``, ...)."""
    if name not in CONTROLLERS:
        raise ScenarioError('controller', name, 'one of ' + ', '.join(sorted(CONTROLLERS)))
    return CONTROLLERS[name](arm, gains, **kw)
