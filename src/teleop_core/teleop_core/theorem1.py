"""Theorem 1 (eq. 11) as a decision procedure: are the gains certified for the delay bounds?

Theorem 1 asks for lambda in (0, 1) and Q_m, Q_s (read: symmetric positive definite; the paper's
"positive definite skew-symmetric" is impossible) such that::

    Gamma = (K_m1 + K_s1) I - d_s/(1-lambda) Q_s^-1 - d_m/(1-lambda) Q_m^-1      >= 0
    Psi_m = K_m - d_m Q_m - d_s/(4 lambda) P Q_s^-1 P                             >= 0
    Psi_s = K_s - d_s Q_s - d_m/(4 lambda) P Q_m^-1 P                             >= 0

with d_m, d_s the delay bounds of Assumption 1.

Diagonal Q is no restriction here. Our gains K_m, K_s, P are diagonal and K_j1 are scalars.
For any SPD Q, (Q^-1)_ii >= 1/Q_ii. Look at the i-th diagonal entry of each inequality and
replace Q by diag(Q_11, ..., Q_nn): every entry can only grow. So if a general SPD pair is
feasible, so is its diagonal, and a diagonal matrix is PSD exactly when its entries are >= 0.
The search therefore runs per joint on scalars (q_m,i, q_s,i), with one lambda shared by all
joints: a grid over lambda and log q, then a Nelder-Mead refinement.

The margin we maximise is min over joints of min(Gamma_i / (K_m1 + K_s1), Psi_m,i / K_m,i,
Psi_s,i / K_s,i). Its sign is the verdict. A margin within ``BOUNDARY_TOL`` of 0 is reported as
on the boundary (PSD with a zero eigenvalue; certified, since the theorem asks for >= 0).

Caveat: the proof uses (9), qdot^T kappa = 1, which holds for the paper's kappa = 1/qdot. The
smooth, sign and tanh forms weaken the error-damping term near rest, so the certificate is
exact for kappa = paper and indicative for the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.optimize import minimize

from .errors import ScenarioError
from .scenario import Scenario, build, controller_gains, joint_count, per_joint

__all__ = ['GainProblem', 'Certificate', 'certify', 'delay_margin', 'classic_pd_condition',
           'problem_from_scenario', 'theorem1_matrices', 'BOUNDARY_TOL']

Arr = npt.NDArray[np.float64]
BOUNDARY_TOL = 1e-6
_LAMBDAS = np.linspace(0.0025, 0.9975, 399)
_LOGQ = np.linspace(-6.0, 8.0, 141)  # natural log of q


@dataclass(frozen=True)
class GainProblem:
    """The data of Theorem 1: scalars K_m1, K_s1 [N m/rad^2], diagonal K_m, K_s [N m s/rad], P
    [N m/rad] (per joint), and the delay bounds d_m, d_s [s]."""

    k1_m: float
    k1_s: float
    damping_m: tuple[float, ...]
    damping_s: tuple[float, ...]
    stiffness: tuple[float, ...]
    d_m: float
    d_s: float

    def scaled(self, factor: float) -> 'GainProblem':
        return GainProblem(self.k1_m, self.k1_s, self.damping_m, self.damping_s, self.stiffness,
                           self.d_m * factor, self.d_s * factor)


@dataclass
class Certificate:
    certified: bool
    on_boundary: bool
    margin: float
    lam: float
    q_m: Arr
    q_s: Arr
    min_eig_gamma: float
    min_eig_psi_m: float
    min_eig_psi_s: float
    problem: GainProblem
    extra: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        if not self.certified:
            return 'NOT certified'
        return 'certified (on the boundary)' if self.on_boundary else 'certified'


def theorem1_matrices(pb: GainProblem, lam: float, q_m: Arr, q_s: Arr) -> tuple[Arr, Arr, Arr]:
    """Gamma, Psi_m, Psi_s of eq. (11) for Q_m, Q_s given as matrices or diagonals."""
    qm = np.diag(q_m) if np.ndim(q_m) == 1 else np.asarray(q_m)
    qs = np.diag(q_s) if np.ndim(q_s) == 1 else np.asarray(q_s)
    n = qm.shape[0]
    p = np.diag(pb.stiffness)
    qmi, qsi = np.linalg.inv(qm), np.linalg.inv(qs)
    gamma = ((pb.k1_m + pb.k1_s) * np.eye(n) - pb.d_s / (1 - lam) * qsi
             - pb.d_m / (1 - lam) * qmi)
    psi_m = np.diag(pb.damping_m) - pb.d_m * qm - pb.d_s / (4 * lam) * p @ qsi @ p.T
    psi_s = np.diag(pb.damping_s) - pb.d_s * qs - pb.d_m / (4 * lam) * p @ qmi @ p.T
    return gamma, psi_m, psi_s


def _scales(pb: GainProblem) -> tuple[float, Arr, Arr]:
    k1 = pb.k1_m + pb.k1_s
    km = np.asarray(pb.damping_m, dtype=np.float64)
    ks = np.asarray(pb.damping_s, dtype=np.float64)
    return (k1 if k1 > 0 else 1.0), np.where(km > 0, km, 1.0), np.where(ks > 0, ks, 1.0)


def _margins(pb: GainProblem, lam: Arr, qm: Arr, qs: Arr, joint: int) -> Arr:
    """Normalised margin of joint ``joint`` for broadcastable lambda, q_m, q_s."""
    sk1, skm, sks = _scales(pb)
    k1 = pb.k1_m + pb.k1_s
    p2 = pb.stiffness[joint] ** 2
    g = (k1 - (pb.d_s / qs + pb.d_m / qm) / (1 - lam)) / sk1
    pm = (pb.damping_m[joint] - pb.d_m * qm - pb.d_s / (4 * lam) * p2 / qs) / skm[joint]
    ps = (pb.damping_s[joint] - pb.d_s * qs - pb.d_m / (4 * lam) * p2 / qm) / sks[joint]
    return np.minimum(g, np.minimum(pm, ps))


@njit(cache=True, error_model='numpy')
def _k_grid(k1, sk1, km, ks, skm, sks, p2, d_m, d_s, lambdas, q, worst, at):
    """:func:`_margins` over the grid lambdas x q x q, for every joint, in the same operations
    (the same numbers): per lambda, the worst joint's best margin (``worst``) and where each
    joint's best lies (``at[i, j]`` = indices of q_m, q_s; the first of equal ones, as
    np.argmax)."""
    nq, n = q.size, km.size
    dm_q, ds_q = d_m / q, d_s / q
    dm_qm = np.empty((n, nq))  # K_m - d_m q_m, K_s - d_s q_s per joint
    ds_qs = np.empty((n, nq))
    for j in range(n):
        for a in range(nq):
            dm_qm[j, a] = km[j] - d_m * q[a]
            ds_qs[j, a] = ks[j] - d_s * q[a]
    top = np.empty(n)
    ta = np.zeros(n, dtype=np.int64)
    tb = np.zeros(n, dtype=np.int64)
    cm = np.empty(n)
    cs = np.empty(n)
    for i in range(lambdas.size):
        lam = lambdas[i]
        one_lam = 1 - lam
        for j in range(n):
            cm[j] = d_s / (4 * lam) * p2[j]
            cs[j] = d_m / (4 * lam) * p2[j]
        first = True
        for a in range(nq):
            qm = q[a]
            for b in range(nq):
                qs = q[b]
                g = (k1 - (ds_q[b] + dm_q[a]) / one_lam) / sk1
                for j in range(n):
                    pm = (dm_qm[j, a] - cm[j] / qs) / skm[j]
                    ps = (ds_qs[j, b] - cs[j] / qm) / sks[j]
                    m = pm if (pm != pm or pm < ps) else ps  # np.minimum: NaN wins
                    m = g if (g != g or g < m) else m
                    if first or m > top[j] or (m != m and top[j] == top[j]):
                        top[j], ta[j], tb[j] = m, a, b
                first = False
        w = math.inf
        for j in range(n):
            at[i, j, 0], at[i, j, 1] = ta[j], tb[j]
            if top[j] < w:
                w = top[j]
        worst[i] = w


def _margin_at(pb: GainProblem, scales: tuple[Any, ...], lam: float, qm: float, qs: float,
               joint: int) -> float:
    """:func:`_margins` at one point, in floats (the same operations: the same number),
    for the local search; ``scales``: :func:`_scales` as floats and lists."""
    sk1, skm, sks = scales
    k1 = pb.k1_m + pb.k1_s
    p2 = float(pb.stiffness[joint]) ** 2
    g = (k1 - (pb.d_s / qs + pb.d_m / qm) / (1 - lam)) / sk1
    pm = (float(pb.damping_m[joint]) - pb.d_m * qm - pb.d_s / (4 * lam) * p2 / qs) / skm[joint]
    ps = (float(pb.damping_s[joint]) - pb.d_s * qs - pb.d_m / (4 * lam) * p2 / qm) / sks[joint]
    return min(g, pm, ps)


def search_margin(pb: GainProblem, lambdas: Arr = _LAMBDAS, logq: Arr = _LOGQ,
                  refine: bool = True) -> tuple[float, float, Arr, Arr]:
    """The largest Theorem 1 margin over the grid of lambda and log q (refined around the best
    point unless ``refine`` is False): (margin, lambda, q_m, q_s)."""
    n = len(pb.stiffness)
    q = np.exp(logq)
    best = (-math.inf, 0.5, np.ones(n), np.ones(n))
    sk1, skm, sks = _scales(pb)
    lam_all = np.ascontiguousarray(lambdas, dtype=np.float64)
    worst = np.empty(lam_all.size)
    at = np.empty((lam_all.size, n, 2), dtype=np.int64)
    _k_grid(float(pb.k1_m + pb.k1_s), float(sk1), np.asarray(pb.damping_m, dtype=np.float64),
            np.asarray(pb.damping_s, dtype=np.float64), skm, sks,
            np.asarray(pb.stiffness, dtype=np.float64) ** 2, float(pb.d_m), float(pb.d_s),
            lam_all, q, worst, at)
    for i in range(lam_all.size):  # the first lambda with the largest worst margin
        if worst[i] > best[0]:
            best = (float(worst[i]), float(lam_all[i]), q[at[i, :, 0]], q[at[i, :, 1]])
    if not refine:
        return best
    margin, lam0, qm0, qs0 = best

    def neg(x: Arr) -> float:
        lam = 1.0 / (1.0 + math.exp(-x[0]))
        if not 0.0 < lam < 1.0:
            return math.inf
        qmv, qsv = np.exp(x[1:1 + n]).tolist(), np.exp(x[1 + n:]).tolist()
        return -min(_margin_at(pb, scales, lam, qmv[j], qsv[j], j) for j in range(n))

    scales = tuple(float(v) if np.ndim(v) == 0 else v.tolist() for v in _scales(pb))

    x0 = np.concatenate([[math.log(lam0 / (1 - lam0))], np.log(qm0), np.log(qs0)])
    res = minimize(neg, x0, method='Nelder-Mead',
                   options={'xatol': 1e-10, 'fatol': 1e-12, 'maxiter': 4000 * (1 + 2 * n)})
    if -res.fun > margin:
        lam = 1.0 / (1.0 + math.exp(-res.x[0]))
        return -float(res.fun), lam, np.exp(res.x[1:1 + n]), np.exp(res.x[1 + n:])
    return best


def certify(pb: GainProblem) -> Certificate:
    """Search lambda, Q_m, Q_s; the verdict, the witness and the smallest eigenvalues."""
    _validate(pb)
    margin, lam, qm, qs = search_margin(pb)
    gamma, psi_m, psi_s = theorem1_matrices(pb, lam, qm, qs)
    eig = [float(np.linalg.eigvalsh(m).min()) for m in (gamma, psi_m, psi_s)]
    certified = margin >= -BOUNDARY_TOL
    return Certificate(certified, certified and abs(margin) <= BOUNDARY_TOL, margin, lam, qm, qs,
                       *eig, pb)


def _feasible(pb: GainProblem) -> bool:
    coarse = search_margin(pb, np.linspace(0.01, 0.99, 99), np.linspace(-6, 8, 71), refine=False)
    if coarse[0] >= 0:
        return True
    return search_margin(pb)[0] >= -BOUNDARY_TOL


def delay_margin(pb: GainProblem, tol: float = 1e-4, cap: float = 1e4) -> float:
    """Largest factor s such that the gains stay certified for s d_m and s d_s (bisection;
    inf if certified up to ``cap``, 0 if not even at vanishing delays)."""
    _validate(pb)
    if pb.d_m == 0 and pb.d_s == 0:
        return math.inf
    lo, hi = 0.0, 1.0
    while _feasible(pb.scaled(hi)):
        lo, hi = hi, hi * 2.0
        if hi > cap:
            return math.inf
    while hi - lo > tol * max(1.0, lo):
        mid = 0.5 * (lo + hi)
        if _feasible(pb.scaled(mid)):
            lo = mid
        else:
            hi = mid
    return lo


def classic_pd_condition(pb: GainProblem) -> dict[str, object]:
    """Nuno et al.'s P+d condition for variable delays, per joint: 4 K_m K_s > (d_m^2 + d_s^2)
    P^2 (same P both sides). Returns whether it holds and the largest delay factor it allows."""
    km, ks = np.asarray(pb.damping_m), np.asarray(pb.damping_s)
    p2 = np.asarray(pb.stiffness) ** 2
    dd = pb.d_m ** 2 + pb.d_s ** 2
    lhs, rhs = 4 * km * ks, dd * p2
    with np.errstate(divide='ignore'):
        factor = np.where(rhs > 0, np.sqrt(lhs / np.where(rhs > 0, rhs, 1.0)), np.inf)
    return {'holds': bool(np.all(lhs > rhs)), 'lhs': lhs.tolist(), 'rhs': rhs.tolist(),
            'delay_factor': float(np.min(factor))}


def _validate(pb: GainProblem) -> None:
    n = len(pb.stiffness)
    for name, vec in (('damping_m', pb.damping_m), ('damping_s', pb.damping_s)):
        if len(vec) != n:
            raise ScenarioError(name, list(vec), f'{n} values (one per joint)')
        if any(v < 0 for v in vec):
            raise ScenarioError(name, list(vec), 'values >= 0')
    for name, v in (('d_m', pb.d_m), ('d_s', pb.d_s), ('k1_m', pb.k1_m), ('k1_s', pb.k1_s)):
        if not (math.isfinite(v) and v >= 0):
            raise ScenarioError(name, v, 'a finite number >= 0')


def problem_from_scenario(scn: Scenario) -> GainProblem:
    """Theorem 1's data from a scenario's proposed-law gains and delay bounds."""
    setup = build(scn)
    n = joint_count(scn)
    gm = controller_gains_for(scn, 'master')
    gs = controller_gains_for(scn, 'slave')

    def vec(v: tuple[float, ...]) -> tuple[float, ...]:
        return per_joint(v, n)

    if vec(gm.stiffness) != vec(gs.stiffness):
        raise ScenarioError('controller.slave.stiffness', list(gs.stiffness),
                            f'the master\'s P {list(gm.stiffness)}: Theorem 1 has one P for both sides')
    return GainProblem(gm.error_damping, gs.error_damping, vec(gm.damping), vec(gs.damping),
                       vec(gm.stiffness), setup.forward_delay.bound, setup.backward_delay.bound)


def controller_gains_for(scn: Scenario, side: str):  # noqa: ANN201
    """The proposed law's gains of one side (whatever controller the scenario selects)."""
    from .scenario import apply_overrides
    if scn.controller.name != 'proposed':
        scn = apply_overrides(scn, ['controller.name=proposed'])
    return controller_gains(scn, side)
