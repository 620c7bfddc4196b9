"""Many scenarios in one compiled, parallel batch (for sweeps).

Every scenario of a batch shares the control law, the joint count, the time grid and the
duration; everything else (arms, gains, forces, delays, initial states) may differ. Each
scenario runs exactly the single-run kernel of :mod:`teleop_core.simulation`, so a batch member
equals the same scenario run alone. What comes back per scenario are the summaries a sweep
plots, not the full time series.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from .errors import ScenarioError
from .scenario import Scenario, build
from .simulation import _delay_indices, _k_run

__all__ = ['BatchResult', 'simulate_batch']

Arr = npt.NDArray[np.float64]


@njit(cache=True)
def _k_trapezoid(tp, t):
    """Same arithmetic as forces.Trapezoid: tp = [amp_x, amp_y, t0, t1, t2, t3]."""
    t0, t1, t2, t3 = tp[2], tp[3], tp[4], tp[5]
    if t1 > t0:
        up = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
    else:
        up = 1.0 if t >= t0 else 0.0
    if t3 > t2:
        down = min(max((t3 - t) / (t3 - t2), 0.0), 1.0)
    else:
        down = 1.0 if t < t3 else 0.0
    return min(up, down)


@njit(parallel=True, cache=True)
def _k_batch(kind, needs, lag, arm_m, arm_s, grav, op, env, trap, p_m, st_m, lim_m, p_s, st_s,
             lim_s, init, pay0_m, pay0_s, idx_f, idx_b, dt, sub, tc, K, window_rows, band,
             status, summ):
    """summ[b] rows: final |e|, RMS over the window, max |e|, IAE, settling time (per joint),
    then peak |tau| master, slave. Only the records the summaries read are kept row by row
    (``_k_run`` with ``full`` False)."""
    B = status.shape[0]
    n = init.shape[2]
    for b in prange(B):
        rows = K + 1
        # positions, torques and payloads row by row; the records the summaries do not read
        # (velocities, forces, norms, aux) one row each, written over at every step
        r_qm = np.full((rows, n), np.nan)
        r_qdm = np.full((1, n), np.nan)
        r_taum = np.full((rows, n), np.nan)
        r_qs = np.full((rows, n), np.nan)
        r_qds = np.full((1, n), np.nan)
        r_taus = np.full((rows, n), np.nan)
        r_fh = np.full((1, 2), np.nan)
        r_fe = np.full((1, 2), np.nan)
        r_norm = np.full((1, 4), np.nan)
        r_pm = np.full((rows + 1, pay0_m.shape[1]), np.nan)
        r_ps = np.full((rows + 1, pay0_s.shape[1]), np.nan)
        r_pm[0] = pay0_m[b]
        r_ps[0] = pay0_s[b]
        r_am = np.full((1, n + 3), np.nan)
        r_as = np.full((1, n + 3), np.nan)
        sat = np.zeros(2, dtype=np.int64)
        n_plant = K * sub
        fh = np.empty((2 * n_plant + 3, 2))
        for i in range(2 * n_plant + 3):
            env_t = _k_trapezoid(trap[b], (i * 0.5) * dt)
            fh[i, 0] = env_t * trap[b, 0]
            fh[i, 1] = env_t * trap[b, 1]
        state = (init[b, 0].copy(), init[b, 1].copy(), init[b, 2].copy(), init[b, 3].copy())
        bad = _k_run((arm_m[b, 0], arm_m[b, 1], arm_m[b, 2], arm_m[b, 3]),
                     (arm_s[b, 0], arm_s[b, 1], arm_s[b, 2], arm_s[b, 3]), grav[b],
                     (op[b, 0], op[b, 1], op[b, 2:4], op[b, 4:10]),
                     (env[b, 0], env[b, 1], env[b, 2:4], env[b, 4:10]), fh,
                     (kind, p_m[b], st_m[b].copy(), lim_m[b], needs, lag),
                     (kind, p_s[b], st_s[b].copy(), lim_s[b], needs, lag), dt, sub, tc,
                     idx_f[b], idx_b[b], state,
                     (r_qm, r_qdm, r_taum, r_qs, r_qds, r_taus, r_fh, r_fe, r_norm, sat, r_pm,
                      r_ps, r_am, r_as), 0, K + 1, K, False)
        status[b] = bad
        if bad >= 0:
            for c in range(summ.shape[1]):
                summ[b, c] = np.nan
            continue
        for j in range(n):
            e_last = r_qm[K, j] - r_qs[K, j]
            summ[b, j] = abs(e_last)
            acc, mx, iae = 0.0, 0.0, 0.0
            prev = abs(r_qm[0, j] - r_qs[0, j])
            last_out = -1
            for k in range(rows):
                e = abs(r_qm[k, j] - r_qs[k, j])
                if k >= rows - window_rows:
                    acc += e * e
                mx = max(mx, e)
                if k > 0:
                    iae += 0.5 * (e + prev) * tc
                prev = e
                if e > band:
                    last_out = k
            summ[b, n + j] = math.sqrt(acc / window_rows)
            summ[b, 2 * n + j] = mx
            summ[b, 3 * n + j] = iae
            summ[b, 4 * n + j] = np.nan if last_out == K else (last_out + 1) * tc
        pm, ps = 0.0, 0.0
        for k in range(rows):
            for j in range(n):
                pm = max(pm, abs(r_taum[k, j]))
                ps = max(ps, abs(r_taus[k, j]))
        summ[b, 5 * n] = pm
        summ[b, 5 * n + 1] = ps


@dataclass
class BatchResult:
    """Per-scenario summaries (rows follow the input order); SI units."""

    controller: str
    diverged_at_s: Arr        # NaN where the run stayed finite
    final_abs_error_rad: Arr  # (B, n)
    steady_state_rms_rad: Arr
    max_abs_error_rad: Arr
    iae_rad_s: Arr
    settling_time_s: Arr      # NaN: not settled
    peak_torque_nm: Arr       # (B, 2): master, slave
    wall_time_s: float
    simulated_s: float

    @property
    def diverged(self) -> npt.NDArray[np.bool_]:
        return ~np.isnan(self.diverged_at_s)


def _pad(rows: list[Arr], width: int) -> Arr:
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out


def simulate_batch(scenarios: Sequence[Scenario], chunk: int = 32,
                   progress: Callable[[int, int], None] | None = None) -> BatchResult:
    """Run the scenarios as one batch per ``chunk`` (parallel over scenarios)."""
    if not scenarios:
        raise ScenarioError('scenarios', 0, 'at least one scenario')
    first = scenarios[0]
    from .controllers import CONTROLLERS, compiled
    if not compiled(CONTROLLERS[first.controller.name]):
        raise ScenarioError('controller.name', first.controller.name, 'a law of the fused '
                            'kernels (a built-in) for a batch; a plug-in law runs one scenario '
                            'at a time (teleop-sim, teleop-benchmark, teleop-tune)')
    for s in scenarios:
        for key in ('plant_dt_s', 'control_period_s', 'duration_s'):
            if getattr(s, key) != getattr(first, key):
                raise ScenarioError(key, getattr(s, key),
                                    f'the same value in every scenario of a batch ({getattr(first, key)})')
        if s.controller.name != first.controller.name:
            raise ScenarioError('controller.name', s.controller.name, 'one law per batch')
    tc, sub = first.control_period_s, first.substeps
    K = int(round(first.duration_s / tc))
    t = np.arange(K + 1) * tc
    setups = [build(s) for s in scenarios]
    n = setups[0].master_arm.n
    window_rows = max(1, int(np.sum(t >= t[-1] - first.metrics.steady_state_window_s)))
    B = len(scenarios)
    status = np.full(B, -1, dtype=np.int64)
    summ = np.full((B, 5 * n + 2), np.nan)
    start = time.perf_counter()
    for c0 in range(0, B, chunk):
        part = setups[c0:c0 + chunk]
        arm_m = np.array([[x.master_arm.masses, x.master_arm.lengths, x.master_arm.viscous,
                           x.master_arm.coulomb] for x in part])
        arm_s = np.array([[x.slave_arm.masses, x.slave_arm.lengths, x.slave_arm.viscous,
                           x.slave_arm.coulomb] for x in part])
        grav = np.array([x.master_arm.gravity for x in part])
        op = np.array([[x.operator.b, x.operator.k, *x.operator.x0, *x.operator.wall]
                       for x in part])
        env = np.array([[x.environment.b, x.environment.k, *x.environment.x0,
                         *x.environment.wall] for x in part])
        trap = np.array([[*x.operator.external.amp, x.operator.external.t0, x.operator.external.t1,
                          x.operator.external.t2, x.operator.external.t3] for x in part])
        cm = [x.master_controller for x in part]
        cs = [x.slave_controller for x in part]
        pw = max(c.params.size for c in cm + cs)
        sw = max(c.state.size for c in cm + cs)
        init = np.array([[x.scenario.master.q0_rad, x.scenario.master.qd0_rad_s,
                          x.scenario.slave.q0_rad, x.scenario.slave.qd0_rad_s] for x in part],
                        dtype=np.float64)
        idx = [_delay_indices(x.scenario, x, t) for x in part]
        idx_f = np.array([a for a, _ in idx])
        idx_b = np.array([b for _, b in idx])
        st = status[c0:c0 + chunk].copy()
        sm = summ[c0:c0 + chunk].copy()
        pay0_m = np.array([c.initial_payload(x.scenario.master.q0_rad,
                                             x.scenario.master.qd0_rad_s)
                           for c, x in zip(cm, part)])
        pay0_s = np.array([c.initial_payload(x.scenario.slave.q0_rad, x.scenario.slave.qd0_rad_s)
                           for c, x in zip(cs, part)])
        _k_batch(cm[0].kind, cm[0].needs, cm[0].lag, arm_m, arm_s, grav, op, env, trap,
                 _pad([c.params for c in cm], pw), _pad([c.state for c in cm], sw),
                 np.array([c.limit for c in cm]), _pad([c.params for c in cs], pw),
                 _pad([c.state for c in cs], sw), np.array([c.limit for c in cs]), init,
                 pay0_m, pay0_s, idx_f, idx_b, first.plant_dt_s, sub, tc, K, window_rows,
                 first.metrics.settling_band_rad, st, sm)
        status[c0:c0 + chunk] = st
        summ[c0:c0 + chunk] = sm
        if progress is not None:
            progress(min(c0 + chunk, B), B)
    wall = time.perf_counter() - start
    diverged_at = np.where(status >= 0, status * tc, np.nan)
    return BatchResult(first.controller.name, diverged_at, summ[:, :n], summ[:, n:2 * n],
                       summ[:, 2 * n:3 * n], summ[:, 3 * n:4 * n], summ[:, 4 * n:5 * n],
                       summ[:, 5 * n:], wall, B * first.duration_s)
