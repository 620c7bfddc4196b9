"""A PD coupling with damping injection, as a law of its own: the worked example of
docs/extending.md.

    tau = -K qdot - P (q - q_remote) - D (qdot - qdot_remote) + g_c G(q)      [N m]

The P+d law of Nuno et al. with a damping term on the velocity error, as in the PD coupling of
Lee & Spong (IEEE T-RO 2006). K [N m s/rad] damps the arm's own motion, P [N m/rad] couples the
positions, and D [N m s/rad] couples the velocities across the channel. g_c = 1 adds the model's
gravity G(q). It sends what the P+d family sends, q and qdot, so every delay line and relay
carries it unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from teleop_core.controllers.base import (NEEDS_GRAVITY, Controller, joint_damping,
                                         joint_stiffness, register)
from teleop_core.schema import param

__all__ = ['PdCouplingGains', 'PdCouplingController']


@dataclass(frozen=True)
class PdCouplingGains:
    """The law's gains: its section ``controller.pd_coupling`` of the scenario schema."""

    damping: tuple[float, ...] = joint_damping('K')  # the P+d family's fields, reused
    stiffness: tuple[float, ...] = joint_stiffness()
    coupling_damping: tuple[float, ...] = param((1.0,), 'N m s/rad', 'D: velocity coupling '
                                                '(one value, or one per joint)', lo=0.0,
                                                min_length=1)
    gravity_compensation: bool = param(True, '', 'add the exact model gravity G(q)')


# p layout: [g_c, K (n), P (n), D (n)]; no state
@njit(cache=True, error_model='numpy')
def _k_pd_coupling_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux):
    n = q.shape[0]
    gc = p[0]
    for i in range(n):
        port = -p[1 + n + i] * (q[i] - rem[i]) - p[1 + 2 * n + i] * (qd[i] - rem[n + i])
        tau[i] = -p[1 + i] * qd[i] + port + gc * grav[i]
        aux[i] = port  # the part that couples to the other side
    aux[n] = 0.0
    aux[n + 1] = 0.0
    aux[n + 2] = 0.0


@register
class PdCouplingController(Controller):
    """PD coupling with damping injection."""

    name = 'pd_coupling'
    family = 'P+d'
    description = ('PD coupling with damping injection (Lee & Spong 2006): P+d plus a damping '
                   'of the velocity error; a plug-in (examples/teleop_law_example)')
    label = 'PD coupling (plug-in)'
    certificates = ()
    gains_type = PdCouplingGains
    kernel = _k_pd_coupling_step
    needs = NEEDS_GRAVITY

    def _pack(self, g: PdCouplingGains) -> np.ndarray:
        return np.concatenate([[1.0 if g.gravity_compensation else 0.0],
                               self._joint_vec('damping', g.damping),
                               self._joint_vec('stiffness', g.stiffness),
                               self._joint_vec('coupling_damping', g.coupling_damping)])

    def _state_size(self, g: PdCouplingGains) -> int:
        return 0
