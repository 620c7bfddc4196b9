"""What a Python user without this project would write for the paper scenario: the same model
(arms, forces, law (7) with kappa 'smooth', adaptive laws (10), the asymmetric time-varying
delays) as one continuous-time delay differential equation in plain numpy, solved with

* SciPy's ``solve_ivp`` (RK45) by the method of steps: segments no longer than the smallest
  delay, with the delayed states interpolated from the earlier segments' dense output;
* the DDE library ``ddeint``, whose history is a callable.

Continuous time differs slightly from ours on purpose: our controllers are sampled at 1 ms with
a zero-order hold on the torque, and the delays act on the sample grid (the ROS graph's
semantics). The largest trajectory difference therefore measures the discretisation as well as
the solvers.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from teleop_core.rbf import diagonal_centers
from teleop_core.scenario import Scenario, build


def _arm(masses: np.ndarray, lengths: np.ndarray, g: float, visc: np.ndarray,
         coul: np.ndarray) -> Callable[..., Any]:
    m1, m2 = masses
    l1, l2 = lengths

    def dyn(q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        c1, s1 = math.cos(q[0]), math.sin(q[0])
        c12, s12 = math.cos(q[0] + q[1]), math.sin(q[0] + q[1])
        h = l1 * l2 * m2 * s2
        M = np.array([[l1 ** 2 * (m1 + m2) + l2 * m2 * (2 * l1 * c2 + l2), l2 ** 2 * m2 + l1 * l2 * m2 * c2],
                      [l2 ** 2 * m2 + l1 * l2 * m2 * c2, l2 ** 2 * m2]])
        C = np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
        G = np.array([(m1 + m2) * l1 * g * c1 + m2 * l2 * g * c12, m2 * l2 * g * c12])
        f = visc * qd + coul * np.sign(qd)
        X = np.array([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12])
        J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
        return M, C, G, f, X, J
    return dyn


def make_model(scn: Scenario) -> tuple[Callable[..., np.ndarray], np.ndarray, dict[str, Any]]:
    """rhs(t, x, q_m_delayed, q_s_delayed) and x0, for x = [q_m, qd_m, q_s, qd_s, W_m, w_m, W_s, w_s]."""
    s = build(scn)
    gp = scn.controller.proposed
    n, nodes = 2, gp.rbf_nodes
    centers = diagonal_centers(2 * n, nodes, gp.rbf_span)
    dyn_m = _arm(s.master_arm.masses, s.master_arm.lengths, s.master_arm.gravity,
                 s.master_arm.viscous, s.master_arm.coulomb)
    dyn_s = _arm(s.slave_arm.masses, s.slave_arm.lengths, s.slave_arm.gravity,
                 s.slave_arm.viscous, s.slave_arm.coulomb)
    kd, kp = np.asarray(gp.damping), np.asarray(gp.stiffness)
    op, env = s.operator, s.environment
    sizes = [n, n, n, n, nodes * n, n, nodes * n, n]
    cuts = np.cumsum([0] + sizes)

    def side(t: float, q: np.ndarray, qd: np.ndarray, q_r: np.ndarray, W: np.ndarray,
             w: np.ndarray, dyn: Callable[..., Any], model: Any, fext: np.ndarray) -> tuple:
        M, C, G, f, X, J = dyn(q, qd)
        F = fext + model.b * (J @ qd) + model.k * (X - model.x0)
        phi = np.exp(-np.sum((np.concatenate([q, qd]) - centers) ** 2, axis=1) / (2 * gp.rbf_width ** 2))
        e = q - q_r
        kappa = qd / (qd ** 2 + gp.kappa_eps ** 2)
        tau = -gp.error_damping * kappa * (e @ e) - kd * qd - kp * e + W.T @ phi + w + J.T @ F
        qdd = np.linalg.solve(M, tau - J.T @ F - C @ qd - G - f)
        Wd = -(1 / gp.lambda_w) * np.outer(phi, qd) - W / gp.leak_w
        wd = -(1 / gp.lambda_b) * qd - w / gp.leak_b
        return qdd, Wd, wd

    def rhs(t: float, x: np.ndarray, qm_delayed: np.ndarray, qs_delayed: np.ndarray) -> np.ndarray:
        qm, qdm, qs, qds, Wm, wm, Ws, ws = (x[cuts[i]:cuts[i + 1]] for i in range(8))
        Wm, Ws = Wm.reshape(nodes, n), Ws.reshape(nodes, n)
        fh = op.external_force(t)
        qddm, Wdm, wdm = side(t, qm, qdm, qs_delayed, Wm, wm, dyn_m, op, fh)
        qdds, Wds, wds = side(t, qs, qds, qm_delayed, Ws, ws, dyn_s, env, np.zeros(2))
        return np.concatenate([qdm, qddm, qds, qdds, Wdm.ravel(), wdm, Wds.ravel(), wds])

    x0 = np.concatenate([scn.master.q0_rad, scn.master.qd0_rad_s, scn.slave.q0_rad,
                         scn.slave.qd0_rad_s, np.zeros(nodes * n + n + nodes * n + n)])
    info = {'d_m': s.forward_delay, 'd_s': s.backward_delay, 'cuts': cuts, 'n': n}
    return rhs, x0, info


def run_solve_ivp(scn: Scenario, rtol: float = 1e-6, atol: float = 1e-8) -> tuple[float, np.ndarray, np.ndarray]:
    """Method of steps with RK45; returns (wall s, t, x(t) on the 1 ms grid)."""
    rhs, x0, info = make_model(scn)
    d_m, d_s, n = info['d_m'], info['d_s'], info['n']
    lo = min(float(np.min(d_m(np.linspace(0, scn.duration_s, 2001)))),
             float(np.min(d_s(np.linspace(0, scn.duration_s, 2001)))))
    seg = max(lo, 1e-3)
    pieces: list[Any] = []

    def state_at(tq: float) -> np.ndarray:
        if tq <= 0.0:
            return x0
        for sol in reversed(pieces):
            if sol.t_min <= tq <= sol.t_max + 1e-12:
                return sol(min(tq, sol.t_max))
        return pieces[-1](pieces[-1].t_max)

    def fun(t: float, x: np.ndarray) -> np.ndarray:
        xm = state_at(t - float(d_m(t)))
        xs = state_at(t - float(d_s(t)))
        return rhs(t, x, xm[0:n], xs[2 * n:3 * n])

    start = time.perf_counter()
    t0, x = 0.0, x0
    while t0 < scn.duration_s - 1e-12:
        t1 = min(t0 + seg, scn.duration_s)
        sol = solve_ivp(fun, (t0, t1), x, method='RK45', rtol=rtol, atol=atol, max_step=1e-2,
                        dense_output=True)
        pieces.append(sol.sol)
        t0, x = t1, sol.y[:, -1]
    wall = time.perf_counter() - start
    grid = np.arange(int(round(scn.duration_s / 1e-3)) + 1) * 1e-3
    return wall, grid, np.array([state_at(t) for t in grid])


def run_ddeint(scn: Scenario, step_s: float = 1e-3) -> tuple[float, np.ndarray, np.ndarray]:
    from ddeint import ddeint
    rhs, x0, info = make_model(scn)
    d_m, d_s, n = info['d_m'], info['d_s'], info['n']

    def model(Y: Any, t: float) -> np.ndarray:
        xm = Y(t - float(d_m(t))) if t - float(d_m(t)) > 0 else x0
        xs = Y(t - float(d_s(t))) if t - float(d_s(t)) > 0 else x0
        return rhs(t, Y(t), xm[0:n], xs[2 * n:3 * n])

    grid = np.arange(int(round(scn.duration_s / step_s)) + 1) * step_s
    start = time.perf_counter()
    xs = ddeint(model, lambda t: x0, grid)
    return time.perf_counter() - start, grid, np.asarray(xs)
