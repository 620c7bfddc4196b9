"""The time-domain passivity approach (TDPA) for a delayed channel: a position-position
coupling with a passivity observer and a passivity controller at each port.

Coupling (the two-port network: the PD coupling and the channel), per side::

    tau_c = P (q_r - q) + D (qdot_r - qdot)        [N m]

with q_r, qdot_r the delayed remote state. The arm puts the power p = -tau_c . qdot [W] into
the network at its port. Each port sorts its energy into what flows in and what flows out
(Ryu, Kwon & Hannaford 2004, eq. (5)-(6); summed over the control periods T)::

    E_in(k)  = E_in(k-1)  + T max(p, 0)        E_out(k) = E_out(k-1) + T max(-p, 0)    [J]

and sends E_in with its signal. The observer at the other port compares the energy that
came in at the far port, as received, with what its own port let out (Ryu & Preusche 2007,
eq. (7); Artigas et al. 2011 for the position-position form)::

    W(k) = E_in_remote(k - d) - E_out(k) >= 0

Only the delayed energy is needed, so it holds under a time-varying delay and packet loss (a
lost sample leaves the last one received, which is conservative). When W(k) < 0 the passivity
controller, a variable damper at the impedance-type port (torque out), takes exactly the
excess out of this period's output: ``tau_c <- tau_c - beta qdot`` with
``beta = -W / (T |qdot|^2)`` (eq. (9) of Ryu et al. 2004); E_out is then E_in_remote, so W = 0.
Since W(k-1) >= 0 and E_in_remote never decreases, the excess is at most this period's output,
and |beta qdot| <= |tau_c|: the damper never more than cancels the coupling.

The whole torque: ``tau = tau_c - B qdot + g_c G(q)``. ``passivity_controller: false`` runs the
observer alone (for comparison: W then goes negative where the plain coupling is active).

Payload (``lag`` 1: E_in includes this period's flow): [q, qdot, E_in].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..schema import param
from .base import NEEDS_GRAVITY, Controller, joint_damping, register

__all__ = ['TdpaGains', 'TdpaController']


@dataclass(frozen=True)
class TdpaGains:
    """TDPA on a PD position-position coupling; defaults used by every run that sets none."""

    stiffness: tuple[float, ...] = param((20.0,), 'N m/rad', 'P: coupling stiffness on '
                                         'q_remote - q (diagonal; one value: every joint)',
                                         lo=0.0, min_length=1)
    coupling_damping: tuple[float, ...] = param((2.0,), 'N m s/rad', 'D: coupling damping on '
                                                'qdot_remote - qdot (diagonal)', lo=0.0,
                                                min_length=1)
    damping: tuple[float, ...] = joint_damping('B', 1.0)
    passivity_controller: bool = param(True, '', 'act on an observed violation (false: '
                                       'observe only)')
    gravity_compensation: bool = param(True, '', 'add the exact model gravity G(q)')


# p layout: [g_c, pc on, P (n), D (n), B (n)]
# s layout: [E_in, E_out, E_in_remote (largest received), dissipated total]
@njit(cache=True, error_model='numpy', inline='always')
def _k_tdpa_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux):
    n = q.shape[0]
    gc, pc = p[0], p[1]
    power = 0.0
    v2 = 0.0
    for i in range(n):
        tc = p[2 + i] * (rem[i] - q[i]) + p[2 + n + i] * (rem[n + i] - qd[i])
        aux[i] = tc
        power -= tc * qd[i]
        v2 += qd[i] * qd[i]
    e_remote = rem[2 * n]
    if e_remote > s[2]:
        s[2] = e_remote
    if power > 0.0:
        s[0] += power * dt
    e_out = s[1] + (-power * dt if power < 0.0 else 0.0)
    w = s[2] - e_out
    dissipated = 0.0
    violated = 0.0
    if w < 0.0:
        violated = 1.0
        if pc != 0.0 and v2 > 0.0:
            beta = -w / (dt * v2)
            for i in range(n):
                aux[i] -= beta * qd[i]
            dissipated = -w
            e_out = s[2]
            w = 0.0
    s[1] = e_out
    s[3] += dissipated
    for i in range(n):
        tau[i] = aux[i] - p[2 + 2 * n + i] * qd[i] + gc * grav[i]
    aux[n] = w
    aux[n + 1] = dissipated
    aux[n + 2] = violated


@njit(cache=True, error_model='numpy', inline='always')
def _k_tdpa_emit(p, s, q, qd, jtf, out):
    n = q.shape[0]
    for i in range(n):
        out[i] = q[i]
        out[n + i] = qd[i]
    out[2 * n] = s[0]


@register
class TdpaController(Controller):
    """TDPA: PD position-position coupling, passivity observer and controller on both ports."""

    name = 'tdpa'
    family = 'TDPA'
    description = ('time-domain passivity approach (Ryu & Preusche 2007) on a PD '
                   'position-position coupling')
    label = 'TDPA'
    certificates = ('passivity',)
    sources = 'Ryu, Kwon & Hannaford 2004 eq. (5)-(9); Ryu & Preusche 2007 eq. (7); Artigas et al. 2011'
    kind = 6
    gains_type = TdpaGains
    kernel = _k_tdpa_step
    emit_kernel = _k_tdpa_emit
    needs = NEEDS_GRAVITY
    lag = 1
    channel_scalars = (('energy_in', 'J'),)
    has_observer = True

    def _pack(self, g: TdpaGains) -> np.ndarray:
        return np.concatenate([[1.0 if g.gravity_compensation else 0.0,
                                1.0 if g.passivity_controller else 0.0],
                               self._joint_vec('stiffness', g.stiffness),
                               self._joint_vec('coupling_damping', g.coupling_damping),
                               self._joint_vec('damping', g.damping)])

    def _state_size(self, g: TdpaGains) -> int:
        return 4
