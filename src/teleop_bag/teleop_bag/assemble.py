"""Turn a run's messages into a :class:`teleop_core.simulation.SimResult`.

Works on any objects shaped like the ROS messages (rclpy's, or ``mcap_ros2``'s decoded ones),
so the live collector and the offline bag analysis assemble a run the same way.

Lock-step rows are steps (stamp / control period). Real-time rows are the plant's ticks in the
order they arrived, at their own stamps; the torque applied over a tick is the effort the plant
reports at the next one.

Each side has its own joint count and force axes (a task-space pair: a 3-axis device and a
7-joint Panda). A task-space run's result also holds the two tips in the slave's base frame
(``extra['x_m']``, ``extra['x_s']``, as the monolithic run's), replayed through fresh task
ports from the recorded states.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from teleop_core.scenario import Scenario, Setup, build, joint_count, task_dim
from teleop_core.simulation import SimResult

__all__ = ['RunAssembler', 'stamp_s', 'task_tips']

SIDES = ('master', 'slave')


def _finite(values: Any) -> bool:
    # plain Python on a handful of numbers: several times faster than numpy here
    return all(map(math.isfinite, values))


def stamp_s(stamp: Any) -> float:
    return (int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)) * 1e-9


def task_tips(setup: Setup, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A task-space run's tips in the slave's base frame B [m], ``x_m`` and ``x_s`` (one row
    per row of ``data``'s ``q_m``, ``qd_m``, ``q_s``, ``qd_s``), as the monolithic run records
    them: each side's task port (fresh, from ``setup``: build one per call) advanced step by
    step through the recorded states, so the master's clutch re-takes its offset as it did in
    the run. A row whose state is missing (NaN) gives NaN, and leaves the port as it was."""
    out = {}
    for side, tag in (('master', 'm'), ('slave', 's')):
        port = setup.side(side).controller.port  # type: ignore[attr-defined]
        q, qd = data[f'q_{tag}'], data[f'qd_{tag}']
        x = np.full((q.shape[0], port.d), np.nan)
        for k in range(q.shape[0]):
            if np.isfinite(q[k]).all() and np.isfinite(qd[k]).all():
                port.k = k  # the period the port is in at step k (its torque() counts them)
                port.state(q[k], qd[k], advance=True)
                x[k] = port.x
        out[f'x_{tag}'] = x
    return out


class RunAssembler:
    """``rows``: how many rows to hold (default: one per step of the scenario's duration; an
    endless real-time run, ``duration_s: .inf``, must give it, e.g. from a bag's counts)."""

    def __init__(self, scenario: Scenario, rows: int | None = None) -> None:
        self.scenario = scenario
        self.tc = scenario.control_period_s
        if rows is None:
            if not math.isfinite(scenario.duration_s):
                raise ValueError('an endless run (duration_s: .inf) needs the number of rows')
            self.steps = int(round(scenario.duration_s / self.tc))
        else:
            self.steps = int(rows) - 1
        self.lockstep = scenario.graph.mode == 'lockstep'
        rows = self.steps + 1
        #: each side's joint count and force axes (a task-space pair's two may differ)
        self.n = {s: joint_count(scenario, s) for s in SIDES}
        self.dim = {s: task_dim(scenario, s) for s in SIDES}
        self.data = {f'{k}_{s[0]}': np.full((rows, self.n[s]), np.nan)
                     for s in SIDES for k in ('q', 'qd', 'tau')}
        self.data.update({k: np.full((rows, self.dim[s]), np.nan)
                          for k, s in (('f_h', 'master'), ('f_e', 'slave'))})
        self.data['norms'] = np.full((rows, 4), np.nan)
        self.stamp_f = np.full(rows, np.nan)
        self.stamp_b = np.full(rows, np.nan)
        self.state_times: dict[str, list[float]] = {s: [] for s in SIDES}
        self.rt_rows: dict[str, dict[float, int]] = {s: {} for s in SIDES}
        self.delay_pairs: dict[str, list[tuple[float, float]]] = {s: [] for s in SIDES}
        self.commands_seen = {s: 0 for s in SIDES}
        self.latest_step = -1
        self.ignored = 0  # messages off the step grid, non-finite, or a step's second message

    def _row(self, stamp: Any) -> int | None:
        x = stamp_s(stamp) / self.tc
        k = int(round(x))
        if not (0 <= k <= self.steps) or abs(x - k) > 1e-3:
            self.ignored += 1
            return None
        return k

    def _free(self, key: str, k: int, values: Any) -> bool:
        """Lock-step: a row takes the first finite message of its step only (a row is filled
        whole, with finite values, so its first entry tells)."""
        if not math.isnan(self.data[key][k, 0]) or not _finite(values):
            self.ignored += 1
            return False
        return True

    def on_state(self, side: str, msg: Any) -> None:
        tag = 'm' if side == 'master' else 's'
        n = self.n[side]
        if len(msg.position) != n or len(msg.velocity) != n or \
                not (_finite(msg.position) and _finite(msg.velocity)):
            self.ignored += 1
            return
        t = stamp_s(msg.header.stamp)
        if self.lockstep:
            k = self._row(msg.header.stamp)
            if k is None or not self._free(f'q_{tag}', k, msg.position):
                return
            self.state_times[side].append(t)
        else:
            self.state_times[side].append(t)
            k = len(self.state_times[side]) - 1
            if k > self.steps:
                return
        self.data[f'q_{tag}'][k] = msg.position
        self.data[f'qd_{tag}'][k] = msg.velocity
        replayed = side == 'master' and self.master_replayed
        if not self.lockstep or replayed:
            self.rt_rows[side][t] = k
            if k > 0 and len(msg.effort) == n:  # the torque applied over the last step
                self.data[f'tau_{tag}'][k - 1] = msg.effort
        self.latest_step = max(self.latest_step, k)

    def on_command(self, side: str, msg: Any) -> None:
        self.commands_seen[side] += 1
        if not self.lockstep:
            return
        k = self._row(msg.header.stamp)
        key = f'tau_{"m" if side == "master" else "s"}'
        if k is not None and len(msg.effort) == self.n[side] and self._free(key, k, msg.effort):
            self.data[key][k] = msg.effort

    def on_wrench(self, side: str, msg: Any) -> None:
        k = (self._row(msg.header.stamp) if self.lockstep
             else self.rt_rows[side].get(stamp_s(msg.header.stamp)))
        key = 'f_h' if side == 'master' else 'f_e'
        f = (msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z)[:self.dim[side]]
        if k is not None and k >= 0 and (not self.lockstep or self._free(key, k, f)):
            self.data[key][k] = f

    def on_delay(self, receiver: str, msg: Any) -> None:
        if not self.lockstep:
            self.delay_pairs[receiver].append((msg.vector.x, msg.vector.y))
            return
        k = self._row(msg.header.stamp)
        if k is None:
            return
        if receiver == 'slave':
            self.stamp_f[k] = msg.vector.z
        else:
            self.stamp_b[k] = msg.vector.z

    def on_diag(self, side: str, msg: Any) -> None:
        if len(msg.data) < 3:
            return
        k = int(round(msg.data[0] / self.tc))
        if 0 <= k <= self.steps:
            col = 0 if side == 'master' else 2
            self.data['norms'][k, col:col + 2] = msg.data[1:3]

    def missing(self) -> str:
        """Which series lack which steps (for error messages)."""
        parts = []
        series = dict(self.data)
        series.update(stamp_f=self.stamp_f, stamp_b=self.stamp_b)
        for k, v in series.items():
            bad = np.nonzero(~np.isfinite(v).reshape(v.shape[0], -1).all(axis=1))[0]
            if k == 'norms' or (k == 'tau_m' and self.master_replayed):
                continue
            if bad.size:
                parts.append(f'{k}: {bad.size} steps missing (first {bad[:5].tolist()})')
        return '; '.join(parts) or 'nothing'

    @property
    def master_replayed(self) -> bool:
        return bool(self.scenario.graph.master_from_bag)

    @property
    def complete(self) -> bool:
        if self.lockstep:
            # every per-step series has every step (messages of a step arrive in any order)
            keys = ['q_m', 'qd_m', 'q_s', 'qd_s', 'tau_s', 'f_h', 'f_e']
            if not self.master_replayed:
                keys.append('tau_m')
            if not all(np.isfinite(self.data[k][-1]).all() for k in keys):
                return False
            return (all(np.isfinite(self.data[k]).all() for k in keys)
                    and bool(np.isfinite(self.stamp_f).all() and np.isfinite(self.stamp_b).all()))
        return all(len(v) >= self.steps + 1 for v in self.state_times.values())

    @property
    def diagnostics_complete(self) -> bool:
        """Lock-step: each running controller's diagnostics of the last step that reports
        them are in (they come on a topic of their own, and can trail the per-step series).
        A controller in safe mode at that step sends none: wait for this with a time limit."""
        if not self.lockstep:
            return True
        last = self.steps - self.steps % self.scenario.graph.diagnostics_every
        cols = [2] if self.master_replayed else [0, 2]
        return all(np.isfinite(self.data['norms'][last, c]) for c in cols)

    def result(self) -> SimResult:
        """The run (estimate norms forward-filled between diagnostics)."""
        t = np.arange(self.steps + 1) * self.tc
        data = self.data
        if self.master_replayed and self.lockstep:
            tau = data['tau_m']
            tau[-1] = tau[-2]
        if not self.lockstep:
            data, t = self._realtime_rows()
        rows = t.size
        norms = data['norms'].copy()
        for j in range(4):
            col = norms[:, j]
            last = 0.0
            for i in range(col.size):
                last = col[i] if np.isfinite(col[i]) else last
                col[i] = last
        setup = build(self.scenario)
        idx_f = np.where(np.isfinite(self.stamp_f), np.round(self.stamp_f / self.tc), -1).astype(np.int64)
        idx_b = np.where(np.isfinite(self.stamp_b), np.round(self.stamp_b / self.tc), -1).astype(np.int64)
        ctrl = setup.master_controller
        extra: dict[str, Any] = {'state_times': self.state_times,
                                 'rows_missing': self.steps + 1 - rows,
                                 'delay_pairs': self.delay_pairs}
        if setup.task_space:
            extra.update(task_tips(setup, data))
        return SimResult(self.scenario, self.scenario.controller.name, t, data['q_m'],
                         data['qd_m'], data['tau_m'], data['q_s'], data['qd_s'], data['tau_s'],
                         data['f_h'], data['f_e'], setup.forward_delay(t), setup.backward_delay(t),
                         idx_f[:rows], idx_b[:rows], norms, (0, 0), 0.0, ctrl.estimate_labels,
                         extra)

    def _realtime_rows(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Real time: a row per master state received, on its stamp (t from the first), with
        the slave's newest state stamped at or before it. One plant stamps both sides alike;
        two plants (one per side or per host) each skip their own late periods, so their k-th
        states need not be of the same time. Master rows before the slave's first state are
        left out."""
        tm = np.array(self.state_times['master'][:self.steps + 1])
        ts = np.array(self.state_times['slave'][:self.steps + 1])
        order = np.argsort(ts, kind='stable')  # (received in stamp order, but not relied on)
        pos = np.searchsorted(ts[order], tm, side='right') - 1
        rows_m = np.nonzero(pos >= 0)[0]
        rows_s = order[pos[rows_m]]
        slave = ('q_s', 'qd_s', 'tau_s', 'f_e')
        data = {k: v[rows_s if k in slave else rows_m].copy() for k, v in self.data.items()}
        for tag in ('m', 's'):
            tau = data[f'tau_{tag}']
            if rows_m.size > 1:
                tau[-1] = tau[-2]
        t = tm[rows_m] - tm[rows_m[0]] if rows_m.size else np.zeros(0)
        return data, t

    def handler(self, topic: str):  # noqa: ANN201
        """The method that takes messages of a graph topic (None for other topics)."""
        t = topic.lstrip('/')
        for s in SIDES:
            table = {f'{s}/joint_states': self.on_state, f'{s}/effort_command': self.on_command,
                     f'{s}/wrench': self.on_wrench, f'channel/delays/to_{s}': self.on_delay,
                     f'{s}/controller/diagnostics': self.on_diag}
            if t in table:
                return lambda m, f=table[t], s=s: f(s, m)
        return None
