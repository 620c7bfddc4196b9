"""The laws' kernels behind one compiled entry point, selected by the law's ``kind`` number.

The fused simulation and the batch sweeps (planar arms) call :func:`_k_control`; a
:class:`~teleop_core.controllers.base.Controller` calls its own law's kernel and the same
:func:`~teleop_core.controllers.base._k_clip`, so both run the same arithmetic. The arrows point
one way: this module imports the laws, the laws import ``base``, ``base`` imports neither.

The laws' kernels are inlined into :func:`_k_control` and :func:`_k_emit` (Numba's
``inline='always'``: the arrays they take are then not reference-counted at every call), and
:func:`_k_estimate_norms` into the fused loop. Every law kernel and every kernel of this
module compiles with NumPy's error model, as the engines' do: inlined code takes its
caller's error model, so the standalone kernel a Controller calls and the inlined one stay
the same code (a division by zero gives inf or NaN, a diverged run or a safe torque, in
both).
"""

from __future__ import annotations

import math

from numba import njit

from .base import _k_clip, _k_emit_state, _k_frobenius_norms, _k_no_norms
from .case2 import _k_case2_step
from .case3 import _k_case3_step
from .fourchannel import _k_fourchannel_emit, _k_fourchannel_step
from .nuno import _k_nuno_step
from .proposed import _k_proposed_norms, _k_proposed_step
from .tdpa import _k_tdpa_emit, _k_tdpa_step
from .wave import _k_wave_emit, _k_wave_step


@njit(cache=True, error_model='numpy')
def _k_control(kind, p, s, q, qd, rem, jtf, grav, reg, dt, limit, tau, aux):
    """Fill ``tau`` [N m] and ``aux`` and advance the law's state ``s`` by one control period
    ``dt`` [s], for the delivered remote payload ``rem``.

    ``jtf`` = J(q)^T F [N m], ``grav`` = G(q) [N m], ``reg`` = Y(q) (see ``base``); ``limit``
    the per-joint torque limit [N m] (inf for none). Returns the number of joints that
    saturated.
    """
    if kind == 0:
        _k_proposed_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 1 or kind == 2:  # Nuno's P+d and Case 1 share the P+d + G kernel
        _k_nuno_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 3:
        _k_case2_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 4:
        _k_case3_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 5:
        _k_wave_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 6:
        _k_tdpa_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    elif kind == 7:
        _k_fourchannel_step(p, s, q, qd, rem, jtf, grav, reg, dt, tau, aux)
    else:
        for i in range(q.shape[0]):
            tau[i] = math.nan
    return _k_clip(tau, limit)


@njit(cache=True, error_model='numpy')
def _k_emit(kind, p, s, q, qd, jtf, out):
    """This side's channel payload into ``out`` (see ``base``)."""
    if kind == 5:
        _k_wave_emit(p, s, q, qd, jtf, out)
    elif kind == 6:
        _k_tdpa_emit(p, s, q, qd, jtf, out)
    elif kind == 7:
        _k_fourchannel_emit(p, s, q, qd, jtf, out)
    else:
        _k_emit_state(p, s, q, qd, jtf, out)


@njit(cache=True, error_model='numpy', inline='always')
def _k_estimate_norms(kind, p, s, n, out):
    """The two adaptive-estimate norms of a law (0 for laws without estimates)."""
    if kind == 0:
        _k_proposed_norms(p, s, n, out)
    elif kind == 3 or kind == 4:
        _k_frobenius_norms(p, s, n, out)
    else:
        _k_no_norms(p, s, n, out)
