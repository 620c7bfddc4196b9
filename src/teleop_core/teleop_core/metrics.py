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

__all__ = ['settling_time', 'compute_metrics', 'write_metrics', 'format_table', 'METRIC_UNITS']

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


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def write_metrics(metrics: dict[str, Any], path: str | Path) -> None:
    Path(path).write_text(json.dumps(_clean(metrics), indent=2) + '\n')


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return 'not settled'
    if isinstance(v, float):
        return f'{v:.{digits}g}'
    return str(v)


def format_table(rows: list[tuple[str, dict[str, Any]]]) -> str:
    """A plain-text table of the main metrics, one column per run (label, metrics)."""
    keys = [('settling_time_s', 'settling time [s]'),
            ('steady_state_rms_rad', 'steady-state RMS [rad]'),
            ('max_abs_error_rad', 'max |e| [rad]'),
            ('iae_rad_s', 'IAE [rad s]'),
            ('task_steady_state_rms_m', 'task steady-state RMS [m]'),
            ('peak_torque_nm', 'peak |tau| master, slave [N m]'),
            ('final_error_rad', 'final e [rad]')]
    header = ['metric'] + [label for label, _ in rows]
    lines = [header]
    for key, title in keys:
        cells = [title]
        for _, m in rows:
            v = m.get(key)
            cells.append(', '.join(_fmt(x) for x in v) if isinstance(v, list) else _fmt(v))
        lines.append(cells)
    widths = [max(len(r[i]) for r in lines) for i in range(len(header))]
    text = []
    for j, r in enumerate(lines):
        text.append('  '.join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if j == 0:
            text.append('  '.join('-' * w for w in widths))
    return '\n'.join(text)
