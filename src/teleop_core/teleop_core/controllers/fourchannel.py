"""Lawrence's four-channel architecture (Lawrence 1993, IEEE TRA 9(5), Fig. 3), in joint space:
position (and velocity) and force travel both ways.

Each side::

    tau = P (q_r - q) + D (qdot_r - qdot) - c_f tau_ext_r - B qdot + g_c G(q)      [N m]

where ``tau_ext_r = J_r^T F_r`` is the other side's measured tip force in joint space, as
received (F the force its arm exerts on the operator or the environment; the arms obey
M qddot + C qdot + G = tau - J^T F). In Lawrence's notation C_1 = -C_4 = D s + P (the position
channels), C_m = C_s = B s + the same PD as local position loops, C_2 = C_3 = c_f (the force
channels) and C_5 = C_6 = 0 (no local force feedback).

With c_f = 1 it is transparent in statics at zero delay (Hashtrudi-Zaad & Salcudean 2001,
eq. (14)): the master's balance tau_h + P (q_s - q_m) + tau_e = 0 and the slave's
tau_e + P (q_m - q_s) + tau_h = 0 give tau_h = -tau_e (the operator feels the environment's
torque) and q_m = q_s, so the master renders the wall's stiffness. A position error of a
fraction of a millimetre (Coulomb friction, a master still settling) is as large as a stiff
wall's deflection: the defaults (P 100 N m/rad, D 20 N m s/rad, B 5 N m s/rad) render the
``wall`` scenario's 200 and 2000 N/m within 10 % on the paper's arms (a test), 1e4 N/m at
1.3 times (docs/benchmark.md). It is
not passive under delay: it is the transparency reference at zero delay, and shows what a
delay does to an unprotected force loop.

Payload (``lag`` 0: all measured, sent before the law runs): [q, qdot, J^T F].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..schema import param
from .base import NEEDS_GRAVITY, Controller, joint_damping, register

__all__ = ['FourChannelGains', 'FourChannelController']


@dataclass(frozen=True)
class FourChannelGains:
    """Four-channel gains; defaults used by every run that sets none."""

    stiffness: tuple[float, ...] = param((100.0,), 'N m/rad', 'P: position channel on '
                                         'q_remote - q (diagonal; one value: every joint)',
                                         lo=0.0, min_length=1)
    coupling_damping: tuple[float, ...] = param((20.0,), 'N m s/rad', 'D: velocity channel on '
                                                'qdot_remote - qdot (diagonal)', lo=0.0,
                                                min_length=1)
    damping: tuple[float, ...] = joint_damping('B', 5.0)
    force_gain: float = param(1.0, '1', 'c_f: gain of the force channels (1: transparent)',
                              lo=0.0)
    gravity_compensation: bool = param(True, '', 'add the exact model gravity G(q)')


# p layout: [g_c, c_f, P (n), D (n), B (n)]
@njit(cache=True, error_model='numpy', inline='always')
def _k_fourchannel_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux):
    n = q.shape[0]
    gc, cf = p[0], p[1]
    for i in range(n):
        port = (p[2 + i] * (rem[i] - q[i]) + p[2 + n + i] * (rem[n + i] - qd[i])
                - cf * rem[2 * n + i])
        aux[i] = port
        tau[i] = port - p[2 + 2 * n + i] * qd[i] + gc * grav[i]
    aux[n] = 0.0
    aux[n + 1] = 0.0
    aux[n + 2] = 0.0


@njit(cache=True, error_model='numpy', inline='always')
def _k_fourchannel_emit(p, s, q, qd, jtf, out):
    n = q.shape[0]
    for i in range(n):
        out[i] = q[i]
        out[n + i] = qd[i]
        out[2 * n + i] = jtf[i]


@register
class FourChannelController(Controller):
    """Lawrence's four-channel architecture (position and force both ways)."""

    name = 'fourchannel'
    family = 'four-channel'
    description = "Lawrence's four-channel architecture (1993)"
    label = 'four-channel'
    certificates = ()
    sources = 'Lawrence 1993 Fig. 3; Hashtrudi-Zaad & Salcudean 2001 eq. (14)'
    kind = 7
    gains_type = FourChannelGains
    kernel = _k_fourchannel_step
    emit_kernel = _k_fourchannel_emit
    needs = NEEDS_GRAVITY
    lag = 0
    channel_signal = ('external_torque', 'N m')

    def _pack(self, g: FourChannelGains) -> np.ndarray:
        return np.concatenate([[1.0 if g.gravity_compensation else 0.0, g.force_gain],
                               self._joint_vec('stiffness', g.stiffness),
                               self._joint_vec('coupling_damping', g.coupling_damping),
                               self._joint_vec('damping', g.damping)])

    def _state_size(self, g: FourChannelGains) -> int:
        return 0
