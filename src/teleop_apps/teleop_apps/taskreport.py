"""What a task-space run writes (a device or an arm at the master, any arm at the slave, a
``ts_*`` law): the task metrics (:data:`teleop_core.metrics.TASK_METRICS`), the time series
of both sides with their own joint counts and the tips in the slave's base frame B, and the
figures: the paths of the device and of the two tips, the tip error, the forces, the channel
energy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from teleop_core.controllers import CONTROLLERS
from teleop_core.metrics import channel_energy, task_metrics
from teleop_core.scenario import Setup, build
from teleop_core.simulation import SimResult

__all__ = ['task_result_metrics', 'write_task_timeseries', 'plot_task_run', 'task_columns',
           'metrics_wall', 'operator_force_in_b']

Arr = np.ndarray


def operator_force_in_b(setup: Setup, f_h: Arr) -> Arr:
    """The operator's force on the master mapped into B [N] (``R f / k_f``, the inverse of
    the force feedback, as the master's law takes it; zero for k_f = 0)."""
    port = setup.master_controller.port  # type: ignore[attr-defined]
    return np.array([port.force_in_b(np.zeros(setup.master_arm.n), f) for f in f_h]) \
        if len(f_h) else np.zeros((0, setup.task_dim))


def _ports(setup: Setup, res: SimResult) -> tuple[Arr | None, Arr | None, Arr | None]:
    d = res.extra['x_m'].shape[1]
    if res.aux_m is None or res.aux_s is None:
        return None, None, None
    observed = None
    if CONTROLLERS[res.controller].has_observer:
        observed = res.aux_m[:, d + 2] + res.aux_s[:, d + 2]
    return res.aux_m[:, :d], res.aux_s[:, :d], observed


def metrics_wall(setup: Setup) -> Arr | None:
    """The scenario's wall packed as the metrics take it ([k, b, point, normal]), or None:
    the spring-damper's, or on MuJoCo (whose contact is the engine's own, so the environment's
    spring has none) the scenario's."""
    if setup.environment.wall[0] > 0.0:
        return setup.environment.wall
    w = setup.scenario.environment.wall
    if not w.enabled:
        return None
    n = np.asarray(w.normal, dtype=np.float64)
    return np.concatenate([[w.stiffness_n_per_m, w.damping_n_s_per_m],
                           np.asarray(w.point_m, dtype=np.float64), n / np.linalg.norm(n)])


def task_result_metrics(res: SimResult, setup: Setup | None = None) -> dict[str, Any]:
    """metrics.json of a task-space run."""
    setup = setup or build(res.scenario)
    scn = res.scenario
    x_m, x_s = res.extra['x_m'], res.extra['x_s']
    port_m, port_s, observed = _ports(setup, res)
    wall = metrics_wall(setup)
    m: dict[str, Any] = {'controller': res.controller, 'scenario': scn.name,
                         'duration_s': float(res.t[-1] - res.t[0]),
                         'master': f'{scn.master.model} ({setup.master_arm.n} joints)',
                         'slave': f'{scn.slave.model} ({setup.slave_arm.n} joints)'}
    m.update(task_metrics(res.t, x_m, x_s, res.d_m, res.d_s,
                          operator_force_in_b(setup, res.f_h), res.f_e, port_m, port_s,
                          observed, res.tau_m, res.saturations,
                          wall))
    m['peak_torque_nm'] = [float(np.max(np.abs(res.tau_m))), float(np.max(np.abs(res.tau_s)))]
    m['peak_force_n'] = [float(np.nanmax(np.linalg.norm(res.f_h, axis=1))),
                         float(np.nanmax(np.linalg.norm(res.f_e, axis=1)))]
    m['final_x_master_m'] = x_m[-1].tolist()
    m['final_x_slave_m'] = x_s[-1].tolist()
    m['final_q_master'] = res.q_m[-1].tolist()
    m['final_q_slave_rad'] = res.q_s[-1].tolist()
    m['wall_time_s'] = res.wall_time_s
    return m


def task_columns(n_m: int, n_s: int, d: int) -> list[str]:
    """Column names: each side's joints (the master's in its own units: m for a device), the
    delays, the forces, the tips in B and the ports."""
    axes = 'xyz'[:d]
    cols = ['t_s']
    for side, n in (('m', n_m), ('s', n_s)):
        cols += [f'q_{side}{i + 1}' for i in range(n)]
        cols += [f'qd_{side}{i + 1}' for i in range(n)]
        cols += [f'tau_{side}{i + 1}' for i in range(n)]
    cols += ['d_m_s', 'd_s_s', 'applied_d_m_s', 'applied_d_s_s']
    cols += [f'f_h_{a}_n' for a in axes] + [f'f_e_{a}_n' for a in axes]
    cols += [f'x_m_{a}_m' for a in axes] + [f'x_s_{a}_m' for a in axes]
    cols += [f'port_m_{a}_n' for a in axes] + [f'port_s_{a}_n' for a in axes]
    cols += ['channel_energy_j']
    return cols


def write_task_timeseries(res: SimResult, path: Path) -> None:
    """timeseries.csv of a task-space run (units in the header; the master's joints are a
    device's metres and newtons, or an arm's radians and newton metres)."""
    x_m, x_s = res.extra['x_m'], res.extra['x_s']
    d = x_m.shape[1]
    if res.aux_m is not None and res.aux_s is not None:
        pm, ps = res.aux_m[:, :d], res.aux_s[:, :d]
        energy = channel_energy(x_m, x_s, pm, ps)
    else:
        pm = ps = np.full((res.t.size, d), np.nan)
        energy = np.full(res.t.size, np.nan)
    data = np.column_stack([res.t, res.q_m, res.qd_m, res.tau_m, res.q_s, res.qd_s, res.tau_s,
                            res.d_m, res.d_s, res.applied_forward, res.applied_backward,
                            res.f_h, res.f_e, x_m, x_s, pm, ps, energy])
    np.savetxt(path, data, delimiter=',', comments='', fmt='%.17g',
               header=','.join(task_columns(res.q_m.shape[1], res.q_s.shape[1], d)))


def plot_task_run(out: Path, res: SimResult, setup: Setup, title: str) -> list[Path]:
    """taskspace_paths.png (the device's path in its frame; both tips in B, 3-D for 3 axes),
    taskspace_error.png (tip error, raw and delay-aligned), taskspace_forces.png (operator,
    device and environment forces) and taskspace_energy.png (channel energy)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from teleop_core.metrics import aligned_error
    t = res.t
    x_m, x_s = res.extra['x_m'], res.extra['x_s']
    d = x_m.shape[1]
    dev = np.array([setup.master_arm.fk(q) for q in res.q_m[::10]])
    written = []
    fig = plt.figure(figsize=(11, 5))
    if d == 3:
        ax1 = fig.add_subplot(1, 2, 1, projection='3d')
        ax1.plot(*dev.T, color='tab:purple')
        ax1.set_xlabel('x [m]')
        ax1.set_ylabel('y [m]')
        ax1.set_zlabel('z [m]')
        _equal(ax1, dev)
        ax2 = fig.add_subplot(1, 2, 2, projection='3d')
        ax2.plot(*x_m[::10].T, label='master tip, mapped (command)', color='tab:blue')
        ax2.plot(*x_s[::10].T, label='slave tip', color='tab:orange')
        ax2.set_xlabel('x [m]')
        ax2.set_ylabel('y [m]')
        ax2.set_zlabel('z [m]')
        _equal(ax2, np.vstack([x_m, x_s]))
    else:
        ax1 = fig.add_subplot(1, 2, 1)
        ax1.plot(dev[:, 0], dev[:, 1], color='tab:purple')
        ax1.set_xlabel('x [m]')
        ax1.set_ylabel('y [m]')
        ax1.set_aspect('equal', adjustable='datalim')
        ax2 = fig.add_subplot(1, 2, 2)
        ax2.plot(x_m[:, 0], x_m[:, 1], label='master tip, mapped (command)', color='tab:blue')
        ax2.plot(x_s[:, 0], x_s[:, 1], label='slave tip', color='tab:orange')
        ax2.set_xlabel('x [m]')
        ax2.set_ylabel('y [m]')
        ax2.set_aspect('equal', adjustable='datalim')
    ax1.set_title(f'master: {res.scenario.master.model} handle, its own frame')
    ax2.set_title("both tips in the slave's base frame")
    ax2.legend(loc='upper left', fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    written.append(_save(fig, out / 'taskspace_paths.png'))
    e = np.linalg.norm(x_m - x_s, axis=1)
    al = np.linalg.norm(aligned_error(t, x_m, x_s, res.d_m), axis=1)
    written.append(_lines(out / 'taskspace_error.png', t, title, 'tip error [mm]',
                          [(e * 1e3, '|x_m(t) - x_s(t)|'),
                           (al * 1e3, '|x_m(t - d_m(t)) - x_s(t)| (delay-aligned)')]))
    written.append(_lines(out / 'taskspace_forces.png', t, title, 'force [N]',
                          [(np.linalg.norm(res.f_h, axis=1),
                            "|F_h|: the operator's hand on the handle"),
                           (np.linalg.norm(res.tau_m, axis=1), "|f_dev|: the master's motors"),
                           (np.linalg.norm(res.f_e, axis=1),
                            '|F_e|: the environment on the slave tip')]))
    if res.aux_m is not None and res.aux_s is not None:
        fig, ax = plt.subplots(figsize=(9, 3.5))
        ax.plot(t, channel_energy(x_m, x_s, res.aux_m[:, :d], res.aux_s[:, :d]))
        ax.axhline(0.0, color='k', lw=0.5)
        ax.set_xlabel('t [s]')
        ax.set_ylabel('channel energy [J]')
        ax.set_title(f'{title}: energy the ports put into the channel (< 0: generated)')
        fig.tight_layout()
        written.append(_save(fig, out / 'taskspace_energy.png'))
    return written


def _lines(path: Path, t: Arr, title: str, ylabel: str,
           series: list[tuple[Arr, str]]) -> Path:
    """One figure of time series (value, label) against t [s]."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for y, label in series:
        ax.plot(t, y, label=label)
    ax.set_xlabel('t [s]')
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return _save(fig, path)


def _equal(ax: Any, pts: Arr) -> None:
    """Equal scales on the three axes (a path is not stretched), at least 1 cm across."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, 0.005)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
