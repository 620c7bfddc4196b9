"""Wave variables (Niemeyer & Slotine 1991, 2004; Anderson & Spong 1989 for scattering), in
joint space with both ports of impedance causality (velocity in, torque out).

With the wave impedance b > 0 (diagonal, per joint) each side turns the wave it receives,
w_in, and its own joint velocity into the torque the channel applies and the wave it sends
(Niemeyer & Slotine 1991, eq. (11)-(12) solved for a force output on both sides)::

    tau_w = sqrt(2 b) w_in - b qdot          [N m]
    w_out = sqrt(2 b) qdot - w_in             [sqrt(W)] (per joint: sqrt(N m rad/s))

so that the power the arm puts into the channel at the port, -tau_w qdot, equals
(w_out^2 - w_in^2) / 2: a constant-delay channel only stores the waves in transit and never
generates energy. The master's w_out is Niemeyer's u_m, the slave's is v_s.

**Time-varying delay** (Lozano, Chopra & Spong 2002, eq. (13)): the received wave is scaled by
sqrt(1 - d'(t)), so the energy received over a stretch equals the energy sent over the stretch
it came from. On the sample grid 1 - d' is the number of the sender's periods the newly
visible sample advanced by since the last one (``dj``; the payload carries the sample's step):
``w_in = sqrt(min(dj, max_wave_gain^2)) w``. A repeated sample (loss, a growing delay) is
received as 0, a jump passes the skipped samples' energy, capped (``max_wave_gain``; the cap
only removes energy). ``delay_rate_scaling: false`` receives the wave as it is (the plain
transform, which is not passive under a time-varying delay).

**Wave filter** (Niemeyer & Slotine 2004, section 4.2): the received wave passes a first-order
low-pass, ``w_f(k) = a w_f(k-1) + (1 - a) w_in(k)`` with ``a = exp(-2 pi f_c T)``. Its gain
never exceeds 1, so it only removes wave energy, and it absorbs the reflections that ring at
the sample rate when the delay is a few periods (at one period they make the arms chatter).
``wave_filter_hz`` 0 switches it off.

**Position drift** (wave reflections and lost samples let the positions drift apart): the
remedy of Chopra, Spong & Lozano 2008 (Automatica 44, eq. (6)): a proportional term on the
delayed remote position sent with the wave, ``drift_gain (q_remote - q)``. It is off by default
(``drift_gain`` 0): the pure wave channel is passive; with it on the channel is not, and the
benchmark's channel energy shows what it costs.

The whole torque: ``tau = tau_w + drift_gain (q_r - q) - B qdot + g_c G(q)``, with a local
damping B (default 0: the channel's b damps) and exact gravity compensation by default.

Payload (``lag`` 1: the outgoing wave needs the received one): [q, qdot, w_out, step].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..schema import param
from .base import NEEDS_GRAVITY, Controller, joint_damping, register

__all__ = ['WaveGains', 'WaveController']


@dataclass(frozen=True)
class WaveGains:
    """Wave-variable teleoperation; the defaults are used by every run that sets none."""

    impedance: tuple[float, ...] = param((10.0,), 'N m s/rad', 'b: wave impedance (diagonal; '
                                         'one value: every joint)', lo=0.0, lo_open=True,
                                         min_length=1)
    damping: tuple[float, ...] = joint_damping('B', 0.0)
    delay_rate_scaling: bool = param(True, '', 'scale the received wave by sqrt(1 - d\'(t)) '
                                     '(Lozano, Chopra & Spong 2002)')
    max_wave_gain: float = param(1.0, '1', 'cap of the received-wave gain sqrt(dj)', lo=0.0)
    wave_filter_hz: float = param(20.0, 'Hz', 'cut-off of the low-pass on the received wave '
                                  '(Niemeyer & Slotine 2004); 0: none', lo=0.0)
    drift_gain: float = param(0.0, 'N m/rad', 'P on q_remote - q against position drift '
                              '(Chopra, Spong & Lozano 2008); 0: off', lo=0.0)
    gravity_compensation: bool = param(True, '', 'add the exact model gravity G(q)')


# p layout: [g_c, drift, cap^2, scaling, a (filter pole; 0: none), b (n), B (n)]
# s layout: [step of the last sample received, own step count, w_out (n), w_f (n)]
# payload: [q (n), qd (n), w_out (n), step]
@njit(cache=True, error_model='numpy', inline='always')
def _k_wave_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux):
    n = q.shape[0]
    gc, drift, cap2, scaling, a = p[0], p[1], p[2], p[3], p[4]
    step_r = rem[3 * n]
    gain = 0.0
    if step_r >= 0.0:
        if scaling != 0.0:
            dj = step_r - s[0]
            gain = math.sqrt(min(max(dj, 0.0), cap2))
        else:
            gain = 1.0
        if step_r > s[0]:
            s[0] = step_r
    for i in range(n):
        b = p[5 + i]
        rb = math.sqrt(2.0 * b)
        w_in = a * s[2 + n + i] + (1.0 - a) * (gain * rem[2 * n + i])
        s[2 + n + i] = w_in
        tw = rb * w_in - b * qd[i]
        s[2 + i] = rb * qd[i] - w_in
        port = tw + drift * (rem[i] - q[i])
        tau[i] = port - p[5 + n + i] * qd[i] + gc * grav[i]
        aux[i] = port
    aux[n] = 0.0
    aux[n + 1] = 0.0
    aux[n + 2] = 0.0
    s[1] += 1.0


@njit(cache=True, error_model='numpy', inline='always')
def _k_wave_emit(p, s, q, qd, jtf, out):
    n = q.shape[0]
    for i in range(n):
        out[i] = q[i]
        out[n + i] = qd[i]
        out[2 * n + i] = s[2 + i]
    out[3 * n] = s[1] - 1.0  # the step just computed


@register
class WaveController(Controller):
    """Wave variables with the time-varying-delay scaling and an optional drift remedy."""

    name = 'wave'
    family = 'wave variables'
    description = ('wave variables (Niemeyer & Slotine 1991) with the time-varying-delay '
                   'scaling (Lozano, Chopra & Spong 2002)')
    label = 'wave variables'
    certificates = ('passivity',)
    sources = ('Niemeyer & Slotine 1991 eq. (11)-(12), 2004 (wave filter); Lozano, Chopra & Spong '
               '2002 eq. (13) (time-varying delay); Chopra, Spong & Lozano 2008 eq. (6) (drift, '
               'an option)')
    kind = 5
    gains_type = WaveGains
    kernel = _k_wave_step
    emit_kernel = _k_wave_emit
    needs = NEEDS_GRAVITY
    lag = 1
    channel_signal = ('wave', 'sqrt(W)')
    channel_scalars = (('step', '1'),)

    def _pack(self, g: WaveGains) -> np.ndarray:
        return np.concatenate([[1.0 if g.gravity_compensation else 0.0, g.drift_gain,
                                g.max_wave_gain ** 2, 1.0 if g.delay_rate_scaling else 0.0,
                                math.exp(-2.0 * math.pi * g.wave_filter_hz * self.dt)
                                if g.wave_filter_hz > 0.0 else 0.0],
                               self._joint_vec('impedance', g.impedance),
                               self._joint_vec('damping', g.damping)])

    def _state_size(self, g: WaveGains) -> int:
        return 2 + 2 * self.arm.n

    def _initial_state(self) -> np.ndarray:
        s = np.zeros(2 + 2 * self.arm.n)
        s[0] = -1.0  # no sample received yet
        return s

    def _initial_scalars(self) -> list[float]:
        return [-1.0]  # step -1: the initial payload, no wave
