"""A node that collects a run's time series from the graph's topics (what a test or the
launcher turns into metrics and figures). It only listens."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from teleop_core.scenario import Scenario, build
from teleop_core.simulation import SimResult
from teleop_ros import qos, topics
from teleop_ros.conversions import from_stamp, step_of

SIDES = ('master', 'slave')

__all__ = ['Collector']


class Collector(Node):
    def __init__(self, scenario: Scenario, **kwargs: Any) -> None:
        super().__init__('teleop_collector', **kwargs)
        self.scenario = scenario
        self.tc = scenario.control_period_s
        self.steps = int(round(scenario.duration_s / self.tc))
        self.lockstep = scenario.graph.mode == 'lockstep'
        rows = self.steps + 1
        n = len(scenario.master.masses_kg)
        self.data = {k: np.full((rows, n), np.nan) for k in
                     ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s')}
        self.data.update({k: np.full((rows, 2), np.nan) for k in ('f_h', 'f_e')})
        self.data['norms'] = np.full((rows, 4), np.nan)
        self.stamp_f = np.full(rows, np.nan)
        self.stamp_b = np.full(rows, np.nan)
        self.req_f = np.full(rows, np.nan)
        self.req_b = np.full(rows, np.nan)
        self.state_times: dict[str, list[float]] = {s: [] for s in SIDES}
        self.commands_seen = {s: 0 for s in SIDES}
        self.rt_rows: dict[str, dict[float, int]] = {s: {} for s in SIDES}
        self.delay_pairs: dict[str, list[tuple[float, float]]] = {s: [] for s in SIDES}
        self.latest_step = -1
        # raw subscriptions: keep the bytes during the run, decode afterwards (cheap per step)
        self.raw: list[tuple[Callable[[Any], None], type, bytes]] = []
        q = qos.OBSERVER
        for s in SIDES:
            for mtype, topic, handler in (
                    (JointState, topics.joint_states(s), lambda m, s=s: self.on_state(s, m)),
                    (JointState, topics.effort_command(s), lambda m, s=s: self.on_command(s, m)),
                    (WrenchStamped, topics.wrench(s), lambda m, s=s: self.on_wrench(s, m)),
                    (Vector3Stamped, topics.delays_to(s), lambda m, s=s: self.on_delay(s, m)),
                    (Float64MultiArray, topics.controller_diagnostics(s),
                     lambda m, s=s: self.on_diag(s, m))):
                self.create_subscription(
                    mtype, topic, lambda b, h=handler, t=mtype: self._keep(h, t, b), q, raw=True)
        self.commands_last = {s: -1.0 for s in SIDES}

    def _keep(self, handler: Callable[[Any], None], mtype: type, data: bytes) -> None:
        self.raw.append((handler, mtype, data))
        if mtype is JointState and len(self.raw) % 50 == 0:
            self.decode()  # keeps progress and completion current at a low cost

    def decode(self) -> None:
        pending, self.raw = self.raw, []
        for handler, mtype, data in pending:
            handler(deserialize_message(data, mtype))

    def _row(self, stamp: Any) -> int | None:
        k = step_of(stamp, self.tc)
        return k if 0 <= k <= self.steps else None

    def on_state(self, side: str, msg: JointState) -> None:
        self.state_times[side].append(from_stamp(msg.header.stamp))
        k = self._row(msg.header.stamp) if self.lockstep else len(self.state_times[side]) - 1
        if k is None or k > self.steps:
            return
        if not self.lockstep:
            self.rt_rows[side][from_stamp(msg.header.stamp)] = k
        tag = 'm' if side == 'master' else 's'
        self.data[f'q_{tag}'][k] = msg.position
        self.data[f'qd_{tag}'][k] = msg.velocity
        if not self.lockstep and k > 0 and len(msg.effort) == self.data[f'tau_{tag}'].shape[1]:
            # real time: the torque the plant applied over [t_k-1, t_k] is what it reports now
            self.data[f'tau_{tag}'][k - 1] = msg.effort
        self.latest_step = max(self.latest_step, k)

    def on_command(self, side: str, msg: JointState) -> None:
        self.commands_seen[side] += 1
        if not self.lockstep:
            return  # real time: the applied torque comes from the plant's own report
        k = self._row(msg.header.stamp)
        if k is None:
            return
        self.data[f'tau_{"m" if side == "master" else "s"}'][k] = msg.effort

    def on_wrench(self, side: str, msg: WrenchStamped) -> None:
        k = (self._row(msg.header.stamp) if self.lockstep
             else self.rt_rows[side].get(from_stamp(msg.header.stamp)))
        if k is None or k < 0:
            return
        self.data['f_h' if side == 'master' else 'f_e'][k] = (msg.wrench.force.x,
                                                              msg.wrench.force.y)

    def on_delay(self, receiver: str, msg: Vector3Stamped) -> None:
        if not self.lockstep:
            # real time: (requested, applied) per forwarded message [s]
            self.delay_pairs[receiver].append((msg.vector.x, msg.vector.y))
            return
        k = self._row(msg.header.stamp)
        if k is None:
            return
        if receiver == 'slave':
            self.req_f[k], self.stamp_f[k] = msg.vector.x, msg.vector.z
        else:
            self.req_b[k], self.stamp_b[k] = msg.vector.x, msg.vector.z

    def on_diag(self, side: str, msg: Float64MultiArray) -> None:
        if len(msg.data) < 3:
            return
        k = int(round(msg.data[0] / self.tc))
        if 0 <= k <= self.steps:
            col = 0 if side == 'master' else 2
            self.data['norms'][k, col:col + 2] = msg.data[1:3]

    @property
    def complete(self) -> bool:
        self.decode()
        if self.lockstep:
            return bool(np.all(np.isfinite(self.data['tau_m'][-1]))
                        and np.all(np.isfinite(self.data['tau_s'][-1])))
        return all(len(v) >= self.steps + 1 for v in self.state_times.values())

    def result(self) -> SimResult:
        """The run as a :class:`SimResult` (norms forward-filled between diagnostics)."""
        self.decode()
        t = np.arange(self.steps + 1) * self.tc
        data = self.data
        if not self.lockstep:
            # real time: the rows that arrived, at their true (wall-clock) stamps
            rows = min(len(self.state_times['master']), len(self.state_times['slave']),
                       self.steps + 1)
            data = {k: v[:rows].copy() for k, v in self.data.items()}
            for tag in ('m', 's'):  # the last interval has no report: hold the torque
                tau = data[f'tau_{tag}']
                if rows > 1:
                    tau[-1] = tau[-2]
            t = np.array(self.state_times['master'][:rows]) - self.state_times['master'][0]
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
        rows = t.size
        return SimResult(self.scenario, self.scenario.controller.name, t, data['q_m'],
                         data['qd_m'], data['tau_m'], data['q_s'], data['qd_s'], data['tau_s'],
                         data['f_h'], data['f_e'], setup.forward_delay(t), setup.backward_delay(t),
                         idx_f[:rows], idx_b[:rows], norms, (0, 0), 0.0, ctrl.estimate_labels,
                         {'state_times': self.state_times,
                          'rows_missing': self.steps + 1 - rows,
                          'delay_pairs': self.delay_pairs})
