"""Parameter sweeps: a grid (or seeded random samples) of scenarios, run as batches, with heat
maps of the tracking error and divergence and Theorem 1's certified region drawn on top."""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .batch import BatchResult, simulate_batch
from .errors import ScenarioError
from .scenario import Scenario, apply_overrides
from .theorem1 import _search, problem_from_scenario, BOUNDARY_TOL

__all__ = ['Axis', 'parse_vary', 'ALIASES', 'build_points', 'run_sweep', 'write_sweep']

#: Short names for common sweep axes; each expands to scenario keys.
ALIASES: dict[str, tuple[str, ...]] = {
    'delay_scale': ('delay.scale',),
    'kp': tuple(f'controller.{c}.stiffness' for c in ('proposed', 'nuno', 'case1', 'case2', 'case3')),
    'kd': tuple(f'controller.{c}.damping' for c in ('proposed', 'nuno', 'case1', 'case2', 'case3')),
    'k1': ('controller.proposed.error_damping',),
}
UNITS = {'delay_scale': '1', 'kp': 'N m/rad', 'kd': 'N m s/rad', 'k1': 'N m/rad^2'}


@dataclass(frozen=True)
class Axis:
    name: str
    lo: float
    hi: float
    count: int
    log: bool = False

    def values(self) -> np.ndarray:
        if self.log:
            return np.geomspace(self.lo, self.hi, self.count)
        return np.linspace(self.lo, self.hi, self.count)

    @property
    def keys(self) -> tuple[str, ...]:
        return ALIASES.get(self.name, (self.name,))


def parse_vary(text: str) -> Axis:
    """``name=lo:hi:count`` or ``name=log:lo:hi:count``."""
    if '=' not in text:
        raise ScenarioError('--vary', text, 'name=lo:hi:count, e.g. kp=1:20:8')
    name, spec = text.split('=', 1)
    parts = spec.split(':')
    log = bool(parts) and parts[0] == 'log'
    if log:
        parts = parts[1:]
    try:
        lo, hi, count = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise ScenarioError(f'--vary {name}', spec, 'lo:hi:count with numbers, count an integer') from None
    if count < 1 or not (math.isfinite(lo) and math.isfinite(hi)):
        raise ScenarioError(f'--vary {name}', spec, 'finite lo, hi and count >= 1')
    if log and (lo <= 0 or hi <= 0):
        raise ScenarioError(f'--vary {name}', spec, 'lo, hi > 0 for a log axis')
    return Axis(name.strip(), lo, hi, count, log)


def build_points(axes: Sequence[Axis], samples: int | None = None, seed: int = 0) -> np.ndarray:
    """Grid points (cartesian product) or ``samples`` seeded uniform samples; (P, len(axes))."""
    if samples:
        rng = np.random.default_rng(seed)
        cols = []
        for a in axes:
            u = rng.random(samples)
            cols.append(np.exp(np.log(a.lo) + u * (np.log(a.hi) - np.log(a.lo))) if a.log
                        else a.lo + u * (a.hi - a.lo))
        return np.column_stack(cols)
    return np.array(list(itertools.product(*(a.values() for a in axes))), dtype=np.float64)


def scenario_at(base: Scenario, axes: Sequence[Axis], point: np.ndarray) -> Scenario:
    overrides = [f'{key}={float(v)!r}' for a, v in zip(axes, point) for key in a.keys]
    return apply_overrides(base, overrides)


def certified_at(scn: Scenario) -> tuple[bool, float]:
    """Theorem 1 for the proposed law's gains at this point (coarse grid + refinement)."""
    pb = problem_from_scenario(scn)
    margin = _search(pb, np.linspace(0.01, 0.99, 99), np.linspace(-6, 8, 71))[0]
    return margin >= -BOUNDARY_TOL, margin


@dataclass
class SweepResult:
    axes: list[Axis]
    points: np.ndarray
    certified: np.ndarray
    margins: np.ndarray
    batches: dict[str, BatchResult]
    grid: bool


def run_sweep(base: Scenario, axes: Sequence[Axis], controllers: Sequence[str],
              samples: int | None = None, seed: int = 0,
              progress: Callable[[str, int, int], None] | None = None) -> SweepResult:
    if not axes:
        raise ScenarioError('--vary', None, 'at least one axis')
    for a in axes:  # fail early on a bad key
        scenario_at(base, [a], np.array([a.lo]))
    points = build_points(axes, samples, seed)
    cert, margins = [], []
    for i, p in enumerate(points):
        ok, mg = certified_at(scenario_at(base, axes, p))
        cert.append(ok)
        margins.append(mg)
        if progress is not None and (i + 1) % 16 == 0:
            progress('Theorem 1', i + 1, len(points))
    batches = {}
    for name in controllers:
        scns = [scenario_at(apply_overrides(base, [f'controller.name={name}']), axes, p)
                for p in points]
        batches[name] = simulate_batch(
            scns, progress=(lambda d, t, name=name: progress(name, d, t)) if progress else None)
    return SweepResult(list(axes), points, np.array(cert), np.array(margins), batches,
                       grid=not samples)


def write_sweep(res: SweepResult, out: str | Path) -> list[Path]:
    """sweep.csv and heat maps (PNG) per controller; returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / 'sweep.csv']
    names = [a.name for a in res.axes]
    n = next(iter(res.batches.values())).final_abs_error_rad.shape[1]
    with (out / 'sweep.csv').open('w', newline='') as fh:
        w = csv.writer(fh)
        header = ['controller', *names, 'theorem1_certified', 'theorem1_margin', 'diverged',
                  'diverged_at_s']
        for stat, unit in (('final_abs_error', 'rad'), ('steady_state_rms', 'rad'),
                           ('max_abs_error', 'rad'), ('iae', 'rad_s'), ('settling_time', 's')):
            header += [f'{stat}_j{j + 1}_{unit}' for j in range(n)]
        header += ['peak_torque_master_nm', 'peak_torque_slave_nm']
        w.writerow(header)
        for ctrl, b in res.batches.items():
            for i, p in enumerate(res.points):
                w.writerow([ctrl, *[f'{v:.6g}' for v in p], int(res.certified[i]),
                            f'{res.margins[i]:.6g}', int(b.diverged[i]),
                            '' if math.isnan(b.diverged_at_s[i]) else f'{b.diverged_at_s[i]:.6g}',
                            *[_num(v) for arr in (b.final_abs_error_rad, b.steady_state_rms_rad,
                                                  b.max_abs_error_rad, b.iae_rad_s,
                                                  b.settling_time_s) for v in arr[i]],
                            *[_num(v) for v in b.peak_torque_nm[i]]])
    for ctrl, b in res.batches.items():
        written.append(_plot(res, ctrl, b, out))
    return written


def _num(v: float) -> str:
    return '' if math.isnan(v) else f'{v:.6g}'


def _label(a: Axis) -> str:
    unit = UNITS.get(a.name)
    return f'{a.name} [{unit}]' if unit else a.name


def _plot(res: SweepResult, ctrl: str, b: BatchResult, out: Path) -> Path:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    final = np.nanmax(b.final_abs_error_rad, axis=1)
    rms = np.nanmax(b.steady_state_rms_rad, axis=1)
    path = out / f'sweep_{ctrl}.png'
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    panels = ((final, 'final max_j |e_j| [rad]'), (rms, 'steady-state RMS, max over joints [rad]'))
    if len(res.axes) == 2 and res.grid:
        ax0, ax1 = res.axes
        xs, ys = ax0.values(), ax1.values()
        shape = (len(xs), len(ys))
        cert = res.certified.reshape(shape).astype(float)
        div = b.diverged.reshape(shape)
        for ax, (vals, title) in zip(axes, panels):
            grid = np.where(div, np.nan, vals.reshape(shape))
            im = ax.pcolormesh(xs, ys, np.log10(np.maximum(grid, 1e-12)).T, shading='nearest',
                               cmap='viridis')
            fig.colorbar(im, ax=ax, label=f'log10 {title}')
            dx, dy = np.meshgrid(xs, ys, indexing='ij')
            if div.any():
                ax.scatter(dx[div], dy[div], marker='x', color='red', s=40, label='diverged')
            if 0 < cert.sum() < cert.size:
                ax.contour(xs, ys, cert.T, levels=[0.5], colors='white', linewidths=2)
            ax.scatter(dx[cert > 0.5], dy[cert > 0.5], marker='.', color='white', s=8,
                       label='Theorem 1 certified')
            ax.set_xlabel(_label(ax0))
            ax.set_ylabel(_label(ax1))
            ax.set_title(title, fontsize=10)
            ax.legend(loc='upper right', fontsize=7)
    elif len(res.axes) == 1:
        x = res.points[:, 0]
        for ax, (vals, title) in zip(axes, panels):
            ax.semilogy(x, np.where(b.diverged, np.nan, vals), 'o-')
            for xi, c in zip(x, res.certified):
                if c:
                    ax.axvspan(xi - 1e-9, xi + 1e-9, color='green', alpha=0.3)
            if b.diverged.any():
                ax.scatter(x[b.diverged], np.full(b.diverged.sum(), np.nanmax(vals) if
                           np.isfinite(np.nanmax(vals)) else 1.0), marker='x', color='red',
                           label='diverged')
            ax.fill_between(x, 0, 1, where=res.certified, color='green', alpha=0.12,
                            transform=ax.get_xaxis_transform(), label='Theorem 1 certified')
            ax.set_xlabel(_label(res.axes[0]))
            ax.set_title(title, fontsize=10)
            ax.legend(loc='best', fontsize=7)
            ax.grid(alpha=0.3)
    else:
        xa, ya = res.axes[0], res.axes[1]
        for ax, (vals, title) in zip(axes, panels):
            sc = ax.scatter(res.points[:, 0], res.points[:, 1], c=np.log10(np.maximum(vals, 1e-12)),
                            cmap='viridis', s=30, edgecolors=np.where(res.certified, 'white', 'none'))
            fig.colorbar(sc, ax=ax, label=f'log10 {title}')
            if b.diverged.any():
                ax.scatter(res.points[b.diverged, 0], res.points[b.diverged, 1], marker='x',
                           color='red', label='diverged')
            ax.set_xlabel(_label(xa))
            ax.set_ylabel(_label(ya))
            ax.set_title(title + ' (white edge: certified)', fontsize=9)
    fig.suptitle(f'sweep, controller {ctrl}: {b.diverged.sum()} of {len(b.diverged)} diverged')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def describe_axes(axes: Sequence[Axis]) -> str:
    return ', '.join(f'{a.name} in [{a.lo:g}, {a.hi:g}] ({a.count} {"log" if a.log else "lin"})'
                     for a in axes)


def summary_rows(res: SweepResult) -> list[dict[str, Any]]:
    rows = []
    for ctrl, b in res.batches.items():
        ok = ~b.diverged
        final = np.nanmax(b.final_abs_error_rad, axis=1)
        rows.append({'controller': ctrl, 'points': len(b.diverged), 'diverged': int(b.diverged.sum()),
                     'certified': int(res.certified.sum()),
                     'median_final_error_rad': float(np.median(final[ok])) if ok.any() else math.nan,
                     'wall_time_s': b.wall_time_s,
                     'scenario_s_per_wall_s': b.simulated_s / b.wall_time_s})
    return rows
