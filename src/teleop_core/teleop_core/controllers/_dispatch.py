"""One compiled entry point for every control law, selected by the law's ``kind`` number.

The monolithic simulation, the batch sweeps and the controller nodes all call
:func:`_k_control`, so they run the same arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..arm import _k_jacobian
from .case2 import _k_case2_step
from .case3 import _k_case3_step, _k_frobenius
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
    elif kind == 1 or kind == 2:  # Nuno's P+d and Case 1 share the P+d + G kernel
        _k_nuno_step(p, masses, lengths, gravity, q, qd, qr, tau)
    elif kind == 3:
        _k_case2_step(p, s, q, qd, qr, jtf, dt, tau)
    elif kind == 4:
        _k_case3_step(p, s, q, qd, qr, qdr, dt, tau)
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
    elif kind == 3 or kind == 4:
        out[0] = _k_frobenius(s)
