"""What a plant engine does: advance one arm by one plant step.

``step(q, qd, tau, f0, fh, f1)`` integrates the arm over ``dt`` [s] under the held joint
torque ``tau`` [N m] and its tip's spring-damper (the operator on the master, the environment
on the slave: ``F = f_ext + b Xdot + k (X - x0)``), with the external force ``f_ext`` at
t, t + dt/2 and t + dt; ``q``, ``qd`` are updated in place. ``tip_force`` is the force the arm's
sensor measures now: what the controller sees and the wrench topic carries. An engine with its
own contact model (MuJoCo) adds its contact force there. plant_sim and the simulation drive
every engine through these two methods; a new engine is one module.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ['Engine']

Arr = npt.NDArray[np.float64]


class Engine:
    """Base class; ``name`` is the scenario's ``plant.engine``."""

    name = ''

    def __init__(self, arm: Any, spring: Any, dt: float) -> None:
        self.arm, self.spring, self.dt = arm, spring, float(dt)

    def tip_force(self, q: Arr, qd: Arr, fext: Arr) -> Arr:
        raise NotImplementedError

    def step(self, q: Arr, qd: Arr, tau: Arr, f0: Arr, fh: Arr, f1: Arr) -> None:
        raise NotImplementedError

    def reset(self, q: Arr, qd: Arr) -> None:
        """The state was set from outside (an engine with its own state copies it in)."""
