"""The interface every control law shares.

A controller runs on one side (master or slave). At each control instant it gets its own arm's
state, the remote side's state as delivered by the channel, and the measured end-point force,
and returns the joint torque; its adaptive state advances by one control period.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ..arm import PlanarArm
from ..errors import ScenarioError

__all__ = ['Controller', 'register', 'CONTROLLERS', 'make_controller']

Vec = npt.NDArray[np.float64]
CONTROLLERS: dict[str, type['Controller']] = {}


def register(cls: type['Controller']) -> type['Controller']:
    CONTROLLERS[cls.name] = cls
    return cls


class Controller:
    """Base class: subclasses give ``name``, ``kind``, ``gains_type``, ``_pack``, ``_state_size``."""

    name: ClassVar[str]
    kind: ClassVar[int]
    gains_type: ClassVar[type]
    estimate_labels: ClassVar[tuple[str, ...]] = ()

    def __init__(self, arm: PlanarArm, gains: Any = None, control_period_s: float = 1e-3,
                 torque_limit_nm: npt.ArrayLike | None = None) -> None:
        from . import _dispatch  # the dispatch imports every law, so it cannot load earlier
        self._control = _dispatch._k_control
        self._norms = _dispatch._k_estimate_norms
        self.arm = arm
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
        measured end-point force (2,) [N]; advances the adaptive state by one control period."""
        n = self.arm.n
        args = [np.asarray(v, dtype=np.float64) for v in (q, qd, q_remote, qd_remote)]
        for label, v in zip(('q', 'qd', 'q_remote', 'qd_remote'), args):
            if v.shape != (n,):
                raise ValueError(f'{label} must have shape ({n},), got {v.shape}')
        f = np.asarray(force, dtype=np.float64)
        if f.shape != (2,):
            raise ValueError(f'force must have shape (2,), got {f.shape}')
        tau = np.empty(n)
        self.saturations += self._control(self.kind, self.params, self.state, self.arm.masses,
                                          self.arm.lengths, self.arm.gravity, *args, f, self.dt,
                                          self.limit, tau)
        return tau

    def warm_up(self) -> None:
        """Run the compiled law once and put the state back: the first call loads (or
        compiles) the kernels, 0.3 s or more, which a node must not spend on its first real
        step."""
        state, saturations = self.state.copy(), self.saturations
        z = np.zeros(self.arm.n)
        try:
            self.step(z, z, z, z, np.zeros(2))
            self.estimate_norms()
        finally:
            self.state[:] = state
            self.saturations = saturations

    def estimate_norms(self) -> tuple[float, float]:
        """Norms of the adaptive estimates (e.g. |W_hat|_F, |w_hat|); zeros if none."""
        out = np.zeros(2)
        self._norms(self.kind, self.params, self.state, self.arm.n, out)
        return float(out[0]), float(out[1])

    def estimates(self) -> dict[str, Vec]:
        return {}

    def describe(self) -> dict[str, Any]:
        return {'name': self.name, 'gains': dataclasses.asdict(self.gains)}


def make_controller(name: str, arm: PlanarArm, gains: Any = None, **kw: Any) -> Controller:
    """Controller by registered name (``proposed``, ``nuno``, ...)."""
    if name not in CONTROLLERS:
        raise ScenarioError('controller', name, 'one of ' + ', '.join(sorted(CONTROLLERS)))
    return CONTROLLERS[name](arm, gains, **kw)
