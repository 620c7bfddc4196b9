"""Tracking metrics of a run, on e = q_m - q_s (joint space) and X_m - X_s (task space).

Per joint (and per task-space axis): settling time into a band (the first time after which
|e| stays inside it to the end; None if it never does), steady-state RMS over the last window,
max |e|, IAE = integral of |e| dt (trapezoid). Also peak torques and the final and peak norms
of the adaptive estimates.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .models.planar import PlanarArm

__all__ = ['settling_time', 'compute_metrics', 'write_metrics', 'format_table', 'METRIC_UNITS',
           'channel_energy', 'aligned_error', 'perceived_stiffness', 'field_metrics',
           'FIELD_METRICS', 'TASK_METRICS', 'task_metrics', 'force_metrics',
           'tail_oscillation']

Arr = npt.NDArray[np.float64]

METRIC_UNITS = {
    'settling_time_s': 's', 'steady_state_rms_rad': 'rad', 'max_abs_error_rad': 'rad',
    'iae_rad_s': 'rad s', 'task_settling_time_s': 's', 'task_steady_state_rms_m': 'm',
    'task_max_abs_error_m': 'm', 'task_iae_m_s': 'm s', 'peak_torque_nm': 'N m',
}


def settling_time(t: Arr, err: Arr, band: float) -> float | None:
    """First time after which |err| <= band until the end; None if the last sample is outside."""
    outside = np.abs(err) > band
    if outside[-1]:
        return None
    idx = np.nonzero(outside)[0]
    return float(t[0]) if idx.size == 0 else float(t[idx[-1] + 1])


def _per_column(t: Arr, e: Arr, band: float, window: float) -> dict[str, list[Any]]:
    ss = t >= t[-1] - window
    iae = np.trapezoid(np.abs(e), t, axis=0) if hasattr(np, 'trapezoid') else np.trapz(
        np.abs(e), t, axis=0)
    return {
        'settling': [settling_time(t, e[:, i], band) for i in range(e.shape[1])],
        'rms': np.sqrt(np.mean(e[ss] ** 2, axis=0)).tolist(),
        'max': np.max(np.abs(e), axis=0).tolist(),
        'iae': np.asarray(iae).tolist(),
    }


def task_positions(arm: PlanarArm, q: Arr) -> Arr:
    return np.array([arm.fk(row) for row in q])


def compute_metrics(t: Arr, q_m: Arr, q_s: Arr, tau_m: Arr, tau_s: Arr, x_m: Arr, x_s: Arr,
                    norms: Arr | None, *, controller: str, band_rad: float = 0.01,
                    band_m: float = 0.01, window_s: float = 5.0,
                    estimate_labels: tuple[str, ...] = ()) -> dict[str, Any]:
    """The metrics.json content for one run (lists over joints or axes, SI units)."""
    joint = _per_column(t, q_m - q_s, band_rad, window_s)
    task = _per_column(t, x_m - x_s, band_m, window_s)
    out: dict[str, Any] = {
        'controller': controller,
        'duration_s': float(t[-1] - t[0]),
        'settling_band_rad': band_rad,
        'settling_band_m': band_m,
        'steady_state_window_s': window_s,
        'settling_time_s': joint['settling'],
        'steady_state_rms_rad': joint['rms'],
        'max_abs_error_rad': joint['max'],
        'iae_rad_s': joint['iae'],
        'task_settling_time_s': task['settling'],
        'task_steady_state_rms_m': task['rms'],
        'task_max_abs_error_m': task['max'],
        'task_iae_m_s': task['iae'],
        'peak_torque_nm': [float(np.max(np.abs(tau_m))), float(np.max(np.abs(tau_s)))],
        'final_error_rad': (q_m[-1] - q_s[-1]).tolist(),
        'final_q_master_rad': q_m[-1].tolist(),
        'final_q_slave_rad': q_s[-1].tolist(),
        'final_x_master_m': x_m[-1].tolist(),
        'final_x_slave_m': x_s[-1].tolist(),
    }
    if norms is not None and estimate_labels:
        # columns: master estimate 1, 2, slave estimate 1, 2
        out['estimate_norms'] = {
            f'{side}_{j + 1}': {'label': label, 'final': float(norms[-1, 2 * s + j]),
                                'peak': float(np.max(norms[:, 2 * s + j]))}
            for s, side in enumerate(('master', 'slave'))
            for j, label in enumerate(estimate_labels)}
    return out


#: the benchmark's metrics (FIELD.md), name -> (unit, better: 'low', 'high' or 'one' (ratio
#: nearest 1), description)
FIELD_METRICS: dict[str, tuple[str, str, str]] = {
    'aligned_error_rms_rad': ('rad', 'low', 'RMS over the run of |q_m(t - d_m(t)) - q_s(t)|'),
    'aligned_error_max_rad': ('rad', 'low', 'max over the run of |q_m(t - d_m(t)) - q_s(t)|'),
    'error_rms_rad': ('rad', 'low', 'RMS over the run of |q_m(t) - q_s(t)|'),
    'force_error_rms_n': ('N', 'low', 'RMS in contact of |-F_h(t) - F_e(t - d_s(t))|: the '
                          "operator's force against the environment's, delayed"),
    'force_ratio': ('1', 'one', "in contact, the operator's force over the environment's "
                    '(least squares; 1: the operator feels the environment)'),
    'perceived_stiffness_n_m': ('N/m', 'one', 'in contact with the wall while the operator\'s '
                                "force ramps down: dF/dx of the operator's force against the "
                                "master's tip along the wall normal (least squares)"),
    'stiffness_ratio': ('1', 'one', 'perceived stiffness over the wall stiffness (ideal 1)'),
    'channel_energy_j': ('J', 'high', 'energy the arms put into the channel and its coupling '
                         'over the run (< 0: the channel generated energy)'),
    'channel_energy_min_j': ('J', 'high', 'the minimum over the run of that energy'),
    'po_violations': ('1', 'low', 'control periods in which a passivity observer saw W < 0 '
                      'before its controller acted (both sides)'),
    'po_energy_min_j': ('J', 'high', "the observers' energy W after the controllers acted, "
                        'its minimum (both sides)'),
    'pc_dissipated_j': ('J', 'low', 'energy the passivity controllers dissipated (both sides)'),
    'tail_speed_rms_rad_s': ('rad/s', 'low', 'RMS joint speed of both arms over the tail '
                             '(the last metrics.oscillation_window_s)'),
    'tail_reversals': ('1', 'low', "sign changes of the tail's fastest joint velocity"),
    'tail_sustain': ('1', 'low', "the RMS speed of the tail's second half over its first's"),
    'oscillating': ('', 'low', 'a sustained oscillation in the tail: its RMS speed above '
                    'metrics.oscillation_speed_rad_s and at least 2 '
                    'metrics.oscillation_cycles reversals, not decaying (the second half keeps '
                    'metrics.oscillation_sustain_ratio of the first half\'s RMS speed): a limit '
                    'cycle, bounded but not settling'),
    'diverged': ('', 'low', 'the run left the bounded region (non-finite, or a joint faster '
                 'than metrics.divergence_speed_rad_s)'),
    'diverged_at_s': ('s', 'high', 'when it did'),
}


def channel_energy(q_m: Arr, q_s: Arr, port_m: Arr, port_s: Arr) -> Arr:
    """E(t_k) [J]: the energy the arms put into the channel (and its coupling) up to t_k.

    A port torque is held over each control period, so the energy it exchanges over one is
    exactly ``port_k . (q_{k+1} - q_k)``; the arm puts in the opposite. E >= 0 throughout
    for a passive channel."""
    dq_m, dq_s = np.diff(q_m, axis=0), np.diff(q_s, axis=0)
    step = -(np.sum(port_m[:-1] * dq_m, axis=1) + np.sum(port_s[:-1] * dq_s, axis=1))
    return np.concatenate([[0.0], np.cumsum(step)])


def aligned_error(t: Arr, q_m: Arr, q_s: Arr, d_m: Arr) -> Arr:
    """q_m(t - d_m(t)) - q_s(t) [rad], q_m interpolated (held at q_m(0) before t = 0)."""
    back = np.clip(t - d_m, t[0], None)
    shifted = np.column_stack([np.interp(back, t, q_m[:, i]) for i in range(q_m.shape[1])])
    return shifted - q_s


def _dot(a: Arr, b: Arr) -> float:
    """sum(a * b) by numpy's pairwise summation: the same bits on any machine and thread count
    (BLAS dot and gemv split long vectors over threads, and the last bits follow the split)."""
    return float(np.sum(np.multiply(a, b)))


def _project(x: Arr, u: Arr) -> Arr:
    """Rows of ``x`` (K, d) dotted with ``u`` (d,), without BLAS."""
    out = np.zeros(x.shape[0])
    for j in range(x.shape[1]):
        out = out + x[:, j] * u[j]
    return out


def _slope(x: Arr, y: Arr) -> float | None:
    """The least-squares slope of y on x (with an intercept)."""
    if x.size < 3 or float(np.ptp(x)) <= 0.0:
        return None
    dx, dy = x - np.mean(x), y - np.mean(y)
    return _dot(dx, dy) / _dot(dx, dx)


def perceived_stiffness(x_m: Arr, f_h: Arr, normal: Arr, contact: npt.NDArray[np.bool_]) -> float | None:
    """dF/dx [N/m] of the operator's force on the master, -F_h, against the master's tip, both
    along the wall's inward direction -n, over the samples in contact (least squares)."""
    u = -np.asarray(normal, dtype=np.float64)
    if np.count_nonzero(contact) < 3:
        return None
    return _slope(_project(x_m[contact], u), _project(-f_h[contact], u))


def force_metrics(t: Arr, d_s: Arr, f_h: Arr, f_e: Arr, x_m: Arr, wall: Arr | None,
                  ramp: npt.NDArray[np.bool_] | None = None) -> dict[str, Any]:
    """Force tracking where the environment pushes back (``f_e`` not zero): the RMS error of
    the operator's force against the environment's delayed by d_s [N], their ratio, and with a
    packed wall the perceived stiffness [N/m] (fitted on the contact samples, those of
    ``ramp`` only if given) and its ratio to the wall's."""
    out: dict[str, Any] = {}
    contact = np.linalg.norm(f_e, axis=1) > 0.0
    back = np.clip(t - d_s, t[0], None)
    f_e_al = np.column_stack([np.interp(back, t, f_e[:, i]) for i in range(f_e.shape[1])])
    if np.any(contact):
        ef = -f_h[contact] - f_e_al[contact]
        out['force_error_rms_n'] = float(np.sqrt(np.mean(np.sum(ef ** 2, axis=1))))
        fe = f_e_al[contact].ravel()
        out['force_ratio'] = (_dot(fe, -f_h[contact].ravel()) / _dot(fe, fe)
                              if _dot(fe, fe) > 0.0 else None)
    else:
        out['force_error_rms_n'] = None
        out['force_ratio'] = None
    out['perceived_stiffness_n_m'] = out['stiffness_ratio'] = None
    if wall is not None and wall[0] > 0.0:
        dim = x_m.shape[1]
        normal = wall[2 + dim:2 + 2 * dim]
        k = perceived_stiffness(x_m, f_h, normal, contact if ramp is None else contact & ramp)
        out['perceived_stiffness_n_m'] = k
        out['stiffness_ratio'] = None if k is None else k / float(wall[0])
    return out


def field_metrics(res: Any, x_m: Arr, x_s: Arr, wall: Arr | None, *, observer: bool = False,
                  speed_bound: float = 20.0, ramp: npt.NDArray[np.bool_] | None = None,
                  tail_s: float = 3.0, tail_speed: float = 0.1, tail_cycles: int = 1,
                  tail_sustain: float = 0.7) -> dict[str, Any]:
    """The benchmark's metrics (FIELD_METRICS) of one run: a SimResult-like ``res`` with the
    laws' ``aux`` series, the tips ``x_m``, ``x_s`` [m], and the packed wall (stiffness,
    damping, point, normal) or None. ``ramp`` marks the samples where the operator's force
    ramps down (the unloading): the perceived stiffness is fitted on those in contact."""
    t = res.t
    n = res.q_m.shape[1]
    e = res.q_m - res.q_s
    al = aligned_error(t, res.q_m, res.q_s, res.d_m)
    out: dict[str, Any] = {
        'aligned_error_rms_rad': float(np.sqrt(np.mean(np.sum(al ** 2, axis=1)))),
        'aligned_error_max_rad': float(np.max(np.linalg.norm(al, axis=1))),
        'error_rms_rad': float(np.sqrt(np.mean(np.sum(e ** 2, axis=1)))),
    }
    out.update(force_metrics(t, res.d_s, res.f_h, res.f_e, x_m, wall, ramp))
    aux_m, aux_s = getattr(res, 'aux_m', None), getattr(res, 'aux_s', None)
    if aux_m is not None and aux_s is not None:
        energy = channel_energy(res.q_m, res.q_s, aux_m[:, :n], aux_s[:, :n])
        out['channel_energy_j'] = float(energy[-1])
        out['channel_energy_min_j'] = float(np.min(energy))
    else:
        out['channel_energy_j'] = out['channel_energy_min_j'] = None
    out['po_violations'] = out['pc_dissipated_j'] = out['po_energy_min_j'] = None
    if observer and aux_m is not None and aux_s is not None:
        observed = aux_m[:, n + 2] + aux_s[:, n + 2]
        out['po_violations'] = int(np.sum(observed))
        out['pc_dissipated_j'] = float(np.sum(aux_m[:, n + 1]) + np.sum(aux_s[:, n + 1]))
        out['po_energy_min_j'] = float(min(np.min(aux_m[:, n]), np.min(aux_s[:, n])))
    qd = np.hstack([res.qd_m, res.qd_s])
    out.update(tail_oscillation(t, qd, tail_s, tail_speed, tail_cycles, tail_sustain))
    fast = np.nonzero(np.max(np.abs(qd), axis=1) > speed_bound)[0]
    out['diverged'] = bool(fast.size)
    out['diverged_at_s'] = float(t[fast[0]]) if fast.size else None
    return out


#: the metrics of a task-space run (a device and an arm; teleop_core.controllers.taskspace):
#: name -> (unit, better, description), as FIELD_METRICS
TASK_METRICS: dict[str, tuple[str, str, str]] = {
    'ee_error_rms_m': ('m', 'low', 'RMS over the run of |x_m(t) - x_s(t)|: the master\'s tip '
                       "(mapped into the slave's base frame) against the slave's"),
    'ee_error_max_m': ('m', 'low', 'max over the run of |x_m(t) - x_s(t)|'),
    'ee_aligned_error_rms_m': ('m', 'low', 'RMS over the run of |x_m(t - d_m(t)) - x_s(t)|: '
                               'the command the slave had, against where it was'),
    'ee_aligned_error_max_m': ('m', 'low', 'max over the run of |x_m(t - d_m(t)) - x_s(t)|'),
    'ee_final_error_m': ('m', 'low', '|x_m - x_s| at the end'),
    'force_error_rms_n': ('N', 'low', 'RMS in contact of |F_h,B(t) - F_e(t - d_s(t))|: the '
                          "operator's force mapped into B against the environment's, delayed"),
    'force_ratio': ('1', 'one', "in contact, the operator's force over the environment's "
                    '(least squares; 1: the operator feels the environment, scaled)'),
    'perceived_stiffness_n_m': ('N/m', 'one', "in contact with the wall: dF/dx of the "
                                "operator's force (in B) against the master's mapped tip along "
                                'the wall normal (least squares)'),
    'stiffness_ratio': ('1', 'one', 'perceived stiffness over the wall stiffness (ideal 1)'),
    'channel_energy_j': ('J', 'high', 'energy the two task ports put into the channel over '
                         'the run (< 0: the channel generated energy)'),
    'channel_energy_min_j': ('J', 'high', 'the minimum over the run of that energy'),
    'po_violations': ('1', 'low', 'control periods in which a passivity observer saw W < 0 '
                      'before its controller acted (both sides)'),
    'device_force_peak_n': ('N', 'low', "the largest |force| the master's motors applied"),
    'saturations': ('1', 'low', 'control periods (or joints) at a force or torque limit, '
                    'master and slave'),
}


def task_metrics(t: Arr, x_m: Arr, x_s: Arr, d_m: Arr, d_s: Arr, f_h_b: Arr, f_e: Arr,
                 port_m: Arr | None, port_s: Arr | None, observed: Arr | None,
                 tau_m: Arr, saturations: tuple[int, int],
                 wall: Arr | None = None) -> dict[str, Any]:
    """:data:`TASK_METRICS` of one task-space run: the tips ``x_m``, ``x_s`` [m] in the slave's
    base frame B, the operator's force mapped into B ``f_h_b`` and the environment's ``f_e``
    [N], the two ports' task forces [N] (the laws' ``aux``), the observers' violation flags
    (or None), the master's motor forces [N] and the packed wall (or None)."""
    e = x_m - x_s
    al = aligned_error(t, x_m, x_s, d_m)
    en = np.linalg.norm(e, axis=1)
    aln = np.linalg.norm(al, axis=1)
    out: dict[str, Any] = {
        'ee_error_rms_m': float(np.sqrt(np.mean(en ** 2))),
        'ee_error_max_m': float(np.max(en)),
        'ee_aligned_error_rms_m': float(np.sqrt(np.mean(aln ** 2))),
        'ee_aligned_error_max_m': float(np.max(aln)),
        'ee_final_error_m': float(en[-1]),
    }
    out.update(force_metrics(t, d_s, f_h_b, f_e, x_m, wall))
    out['channel_energy_j'] = out['channel_energy_min_j'] = None
    if port_m is not None and port_s is not None:
        energy = channel_energy(x_m, x_s, port_m, port_s)
        out['channel_energy_j'] = float(energy[-1])
        out['channel_energy_min_j'] = float(np.min(energy))
    out['po_violations'] = None if observed is None else int(np.sum(observed))
    out['device_force_peak_n'] = float(np.max(np.linalg.norm(tau_m, axis=1)))
    out['saturations'] = list(saturations)
    return out


def tail_oscillation(t: Arr, qd: Arr, window_s: float, speed: float, cycles: int,
                     sustain: float = 0.7) -> dict[str, Any]:
    """A sustained oscillation over the last ``window_s`` [s] of joint speeds ``qd`` (K, m)
    [rad/s]: RMS speed above ``speed``, the fastest joint reversing at least 2 ``cycles``
    times, and the second half of the window keeping at least ``sustain`` of the first half's
    RMS speed. A settling arm, a slow return and a decaying swing fail one of the three; a
    limit cycle (or a growing oscillation) passes all."""
    tail = t >= t[-1] - window_s
    q = qd[tail]
    if q.shape[0] < 4 or not np.all(np.isfinite(q)):
        return {'tail_speed_rms_rad_s': None, 'tail_reversals': None, 'tail_sustain': None,
                'oscillating': None}
    speed_sq = np.sum(q ** 2, axis=1)
    rms = float(np.sqrt(np.mean(speed_sq)))
    half = speed_sq.size // 2
    first, second = float(np.sqrt(np.mean(speed_sq[:half]))), float(np.sqrt(np.mean(speed_sq[half:])))
    kept = second / first if first > 0.0 else 0.0
    j = int(np.argmax(np.mean(q ** 2, axis=0)))
    sign = np.sign(q[:, j])
    sign = sign[sign != 0.0]
    reversals = int(np.count_nonzero(np.diff(sign)))
    return {'tail_speed_rms_rad_s': rms, 'tail_reversals': reversals, 'tail_sustain': kept,
            'oscillating': bool(rms > speed and reversals >= 2 * cycles and kept >= sustain)}


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def write_metrics(metrics: dict[str, Any], path: str | Path) -> None:
    Path(path).write_text(json.dumps(json_safe(metrics), indent=2) + '\n')


def _fmt(v: Any, digits: int = 4, none: str = 'not settled') -> str:
    if v is None:
        return none
    if isinstance(v, float):
        return f'{v:.{digits}g}'
    return str(v)


def format_table(rows: list[tuple[str, dict[str, Any]]]) -> str:
    """A plain-text table of the main metrics, one column per run (label, metrics)."""
    if rows and all('ee_error_rms_m' in m for _, m in rows):
        keys = [('ee_error_rms_m', 'tip error RMS [m]'), ('ee_error_max_m', 'tip error max [m]'),
                ('ee_aligned_error_rms_m', 'tip error, delay-aligned, RMS [m]'),
                ('ee_final_error_m', 'final tip error [m]'),
                ('force_error_rms_n', 'force error in contact, RMS [N]'),
                ('channel_energy_min_j', 'channel energy, min [J]'),
                ('device_force_peak_n', 'master force peak [N]'),
                ('peak_torque_nm', 'peak |tau| master [N], slave [N m]'),
                ('saturations', 'saturations master, slave')]
        return _table(rows, keys, 'n/a')
    keys = [('settling_time_s', 'settling time [s]'),
            ('steady_state_rms_rad', 'steady-state RMS [rad]'),
            ('max_abs_error_rad', 'max |e| [rad]'),
            ('iae_rad_s', 'IAE [rad s]'),
            ('task_steady_state_rms_m', 'task steady-state RMS [m]'),
            ('peak_torque_nm', 'peak |tau| master, slave [N m]'),
            ('final_error_rad', 'final e [rad]')]
    return _table(rows, keys)


def _table(rows: list[tuple[str, dict[str, Any]]], keys: list[tuple[str, str]],
           none: str = 'not settled') -> str:
    header = ['metric'] + [label for label, _ in rows]
    lines = [header]
    for key, title in keys:
        cells = [title]
        for _, m in rows:
            v = m.get(key)
            cells.append(', '.join(_fmt(x, none=none) for x in v) if isinstance(v, list)
                         else _fmt(v, none=none))
        lines.append(cells)
    widths = [max(len(r[i]) for r in lines) for i in range(len(header))]
    text = []
    for j, r in enumerate(lines):
        text.append('  '.join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if j == 0:
            text.append('  '.join('-' * w for w in widths))
    return '\n'.join(text)
