"""One compiled entry point for every control law, selected by the law's ``kind`` number.

The monolithic simulation, the batch sweeps and the controller nodes all call
:func:`_k_control`, so they run the same arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..arm import _k_jacobian
from .nuno import _k_nuno_step
from .proposed import _k_proposed_norms, _k_proposed_step


@njit(cache=True)
def _k_control(kind, p, s, masses, lengths, gravity, q, qd, qr, qdr, force, dt, limit, tau):
    """Fill ``tau`` [N m] and advance the law's state ``s`` by one control period ``dt`` [s].

    ``force`` is the measured end-point force F (2,) [N]; ``limit`` the per-joint torque limit
    [N m] (inf for none). Returns the number of joints that saturated.
    """
    n = q.shape[0]
    jac = _k_jacobian(lengths, q)
    jtf = np.zeros(n)
    for i in range(n):
        jtf[i] = jac[0, i] * force[0] + jac[1, i] * force[1]
    if kind == 0:
        _k_proposed_step(p, s, q, qd, qr, jtf, dt, tau)
    elif kind == 1:
        _k_nuno_step(p, masses, lengths, gravity, q, qd, qr, tau)
    else:
        for i in range(n):
            tau[i] = math.nan
    saturated = 0
    for i in range(n):
        if tau[i] > limit[i]:
            tau[i] = limit[i]
            saturated += 1
        elif tau[i] < -limit[i]:
            tau[i] = -limit[i]
            saturated += 1
    return saturated


@njit(cache=True)
def _k_estimate_norms(kind, p, s, n, out):
    """The two adaptive-estimate norms of a law (0 for laws without estimates)."""
    out[0] = 0.0
    out[1] = 0.0
    if kind == 0:
        _k_proposed_norms(p, s, n, out)
