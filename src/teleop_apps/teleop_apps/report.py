"""Everything a run writes: metrics.json, timeseries.csv, scenario.yaml and the figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from teleop_core.controllers import CONTROLLERS
from teleop_core.metrics import (aligned_error, channel_energy, compute_metrics, field_metrics,
                      task_positions, write_metrics)
from teleop_core.scenario import build, dump_scenario
from teleop_core.simulation import SimResult

__all__ = ['result_metrics', 'write_timeseries', 'write_run', 'timeseries_columns']


def _task_run(res: SimResult) -> bool:
    """A task-space law's run: its tips are the result (teleop_apps.taskreport)."""
    return 'x_m' in res.extra


def result_metrics(res: SimResult) -> dict[str, Any]:
    scn = res.scenario
    setup = build(scn)
    if _task_run(res):
        from .taskreport import task_result_metrics
        return task_result_metrics(res, setup)
    x_m = task_positions(setup.master_arm, res.q_m)
    x_s = task_positions(setup.slave_arm, res.q_s)
    m = compute_metrics(res.t, res.q_m, res.q_s, res.tau_m, res.tau_s, x_m, x_s, res.norms,
                        controller=res.controller, band_rad=scn.metrics.settling_band_rad,
                        band_m=scn.metrics.settling_band_m,
                        window_s=scn.metrics.steady_state_window_s,
                        estimate_labels=res.estimate_labels)
    m['scenario'] = scn.name
    # the tip forces: F_h on the master, F_e on the slave (with the mujoco engine, F_e holds
    # the wall's contact force); their largest magnitude [N] and the time F_e was not zero [s]
    f_h, f_e = np.linalg.norm(res.f_h, axis=1), np.linalg.norm(res.f_e, axis=1)
    m['peak_force_n'] = [float(np.nanmax(f_h)), float(np.nanmax(f_e))]
    m['environment_force_time_s'] = float(np.count_nonzero(f_e > 0.0) * scn.control_period_s)
    wall = setup.environment.wall
    m.update(field_metrics(res, x_m, x_s, wall if wall[0] > 0.0 else None,
                           observer=CONTROLLERS[res.controller].has_observer,
                           speed_bound=scn.metrics.divergence_speed_rad_s,
                           ramp=operator_ramp(setup.operator, res.t),
                           tail_s=scn.metrics.oscillation_window_s,
                           tail_speed=scn.metrics.oscillation_speed_rad_s,
                           tail_cycles=scn.metrics.oscillation_cycles,
                           tail_sustain=scn.metrics.oscillation_sustain_ratio))
    m['torque_saturations'] = list(res.saturations)
    m['wall_time_s'] = res.wall_time_s
    return m


def operator_ramp(operator: Any, t: np.ndarray) -> np.ndarray:
    """Where the operator's exogenous force ramps down (its trapezoid's falling edge: the
    unloading, from a settled push, where the master is quasi-static)."""
    ext = operator.external
    if ext is None:
        return np.zeros(t.shape, dtype=bool)
    return (t > ext.t2) & (t < ext.t3)


def timeseries_columns(n: int, dim: int = 2) -> list[str]:
    """Column names for n joints and ``dim`` task axes (2: planar arms, 3: URDF arms)."""
    cols = ['t_s']
    for side in ('m', 's'):
        cols += [f'q_{side}{i + 1}_rad' for i in range(n)]
        cols += [f'qd_{side}{i + 1}_rad_s' for i in range(n)]
        cols += [f'tau_{side}{i + 1}_nm' for i in range(n)]
    axes = 'xyz'[:dim]
    cols += ['d_m_s', 'd_s_s', 'applied_d_m_s', 'applied_d_s_s']
    cols += [f'f_h_{a}_n' for a in axes] + [f'f_e_{a}_n' for a in axes]
    cols += ['norm_W_m', 'norm_w_m', 'norm_W_s', 'norm_w_s']
    # the benchmark's series (metrics.FIELD_METRICS); empty for a record without them
    cols += [f'e_aligned_{i + 1}_rad' for i in range(n)]
    for side in ('m', 's'):
        cols += [f'port_{side}{i + 1}_nm' for i in range(n)]
    cols += ['channel_energy_j', 'po_energy_m_j', 'po_energy_s_j', 'pc_dissipated_m_j',
             'pc_dissipated_s_j']
    return cols


def _field_series(res: SimResult) -> np.ndarray:
    n = res.q_m.shape[1]
    rows = res.t.size
    al = aligned_error(res.t, res.q_m, res.q_s, res.d_m)
    if res.aux_m is None or res.aux_s is None:
        return np.column_stack([al, np.full((rows, 2 * n + 5), np.nan)])
    energy = channel_energy(res.q_m, res.q_s, res.aux_m[:, :n], res.aux_s[:, :n])
    return np.column_stack([al, res.aux_m[:, :n], res.aux_s[:, :n], energy, res.aux_m[:, n],
                            res.aux_s[:, n], np.cumsum(res.aux_m[:, n + 1]),
                            np.cumsum(res.aux_s[:, n + 1])])


def write_timeseries(res: SimResult, path: Path) -> None:
    if _task_run(res):
        from .taskreport import write_task_timeseries
        write_task_timeseries(res, path)
        return
    n = res.q_m.shape[1]
    data = np.column_stack([res.t, res.q_m, res.qd_m, res.tau_m, res.q_s, res.qd_s, res.tau_s,
                            res.d_m, res.d_s, res.applied_forward, res.applied_backward,
                            res.f_h, res.f_e, res.norms, _field_series(res)])
    np.savetxt(path, data, delimiter=',', header=','.join(timeseries_columns(n, res.f_h.shape[1])), comments='',
               fmt='%.17g')  # round-trips every float64 exactly


def write_run(res: SimResult, out: str | Path, title: str | None = None) -> dict[str, Any]:
    """Write the run into ``out``; returns the metrics (also in metrics.json)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = result_metrics(res)
    write_metrics(metrics, out / 'metrics.json')
    write_timeseries(res, out / 'timeseries.csv')
    dump_scenario(res.scenario, out / 'scenario.yaml')
    setup = build(res.scenario)
    if _task_run(res):
        from .taskreport import plot_task_run
        plot_task_run(out, res, setup, title or f'{res.scenario.name} / {res.controller}')
        return metrics
    x_m = task_positions(setup.master_arm, res.q_m)
    x_s = task_positions(setup.slave_arm, res.q_s)
    links_m = (setup.master_arm.link_points(res.q_m[0]), setup.master_arm.link_points(res.q_m[-1]))
    links_s = (setup.slave_arm.link_points(res.q_s[0]), setup.slave_arm.link_points(res.q_s[-1]))
    f_ext = setup.operator.external_force(res.t)
    from .plots import plot_run  # matplotlib only where figures are drawn (0.5 s to import)
    plot_run(out, title or f'{res.scenario.name} / {res.controller}', res.t, res.q_m, res.q_s,
             x_m, x_s, links_m, links_s, res.d_m, res.d_s, res.applied_forward,
             res.applied_backward, f_ext, res.f_h, res.norms, res.estimate_labels)
    return metrics
