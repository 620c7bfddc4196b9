"""When plant_sim advances: the two clocks (``graph.mode``), each told every valid command and
started once the graph is connected.

Lock-step (:class:`LockStepClock`): step 0 at the start, then one control period each time
every commanding side's command stamped with the current step is in, until the scenario's
duration; a missing command for ``graph.step_timeout_s`` stops the run with exit status 1,
naming the silent side. A bad command is replaced by the safe torque for its step, so the run
goes on.

Real time (:class:`RealTimeClock`): steps on a wall-clock timer at the control rate, applying
each side's newest valid command (a zero-order hold); a bad command leaves the previous one,
and an arm whose newest command is older than ``safety.command_timeout_s`` gets the safe torque.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any, Protocol

import numpy as np

from teleop_ros.loopload import LoopLoad
from teleop_ros.runner import realtime_priority

from .core import PlantCore

__all__ = ['ClockedNode', 'LockStepClock', 'RealTimeClock', 'MAX_CATCH_UP']


class ClockedNode(Protocol):
    """What a clock needs of the plant node it drives (:class:`~.plant_node.PlantSim`): the
    plant core, the run's period and length, its publishing and its end."""

    core: PlantCore
    scenario: Any
    tc: float                            # the control period [s]
    steps: float                         # the run's steps (inf: endless)
    sides: tuple[str, ...]               # the sides commanded here
    names: dict[str, list[str]]          # each side's joint names
    guard: Any                           # the input guard (teleop_ros.validation)
    done: bool
    started: bool
    exit_code: int
    t_first_wall: float                  # [s], time.monotonic()
    t_end_wall: float

    def get_logger(self) -> Any: ...
    def get_clock(self) -> Any: ...
    def create_timer(self, period_s: float, callback: Any) -> Any: ...
    def publish_step(self, stamp_t: float | None = None) -> None: ...
    def finish(self) -> None: ...


#: real time: the most control periods one late tick may advance (the rest is dropped)
MAX_CATCH_UP = 20


class LockStepClock:
    """Sim time: the plant advances when the graph has answered the step."""

    def __init__(self, node: ClockedNode) -> None:
        self.node = node
        self.commands: dict[str, dict[int, np.ndarray]] = {s: {} for s in node.sides}
        self.t_step = time.monotonic()  # when the current step was published

    def start(self) -> None:
        self.node.create_timer(0.1, self.check_timeout)
        self.publish()

    def publish(self) -> None:
        self.node.publish_step()
        self.t_step = time.monotonic()

    def command(self, side: str, topic: str, msg: Any) -> None:
        node, core, guard = self.node, self.node.core, self.node.guard
        k = guard.step(topic, msg.header.stamp)
        if k is None:
            return
        now = core.plant.k
        if k < now or k in self.commands[side]:
            guard.reject(topic, 'stamp_backwards', f'step {k} already received or applied')
            return
        if k > now:
            guard.reject(topic, 'wrong_clock', f'step {k}: the plant is at step {now}')
            return
        tau = guard.effort(topic, msg, node.names[side])
        if tau is None:
            tau = core.safe(side)  # this step's command was bad: the run goes on, safely
        else:
            guard.accept(topic)
            tau = core.clip(side, tau)
        self.commands[side][k] = tau
        if all(now in self.commands[s] for s in node.sides):
            # only the commanding sides are integrated (a replayed side is published instead)
            taus = {s: self.commands[s].pop(now) for s in node.sides}
            if now >= node.steps:
                node.finish()
                return
            core.advance(taus, node.sides)
            self.publish()

    def check_timeout(self) -> None:
        node = self.node
        limit = node.scenario.graph.step_timeout_s
        if node.done or time.monotonic() - self.t_step < limit:
            return
        k = node.core.plant.k
        silent = [s for s in node.sides if k not in self.commands[s]]
        node.get_logger().error(f'no effort command for step {k} (t = {k * node.tc:.3f} s) '
                                f'from: {", ".join(f"{s}_controller" for s in silent)} within '
                                f'{limit:g} s')
        node.exit_code, node.done = 1, True

    def stop(self) -> None:
        pass

    def status(self) -> dict[str, object]:
        return {}

    def report(self) -> None:
        pass


class RealTimeClock:
    """Wall time: the plant keeps to the steady clock at the control rate.

    Step k is due at t_start + k T_c. A late tick advances every period that is due (the held
    torques act over each), at most :data:`MAX_CATCH_UP` of them; time further behind than that
    is dropped (the plant's clock is moved on, and the time lost counted). The state is stamped
    with its due time on the ROS clock, so stamps keep to the wall clock and a receiver's age
    check stays true. The tick's own work is counted (:class:`~teleop_ros.loopload.LoopLoad`).
    """

    def __init__(self, node: ClockedNode) -> None:
        self.node = node
        n = node.core.n  # each side's joint count
        self.latest = {s: np.zeros(n[s]) for s in node.core.limits}  # the held commands [N m]
        self.last_command_wall = {s: 0.0 for s in node.core.limits}
        self.stale = {s: False for s in node.core.limits}
        self.tick_times: deque[float] = deque(maxlen=1_000_000)  # an endless run: the newest
        self.t_start_wall = self.stamp0 = self.time_lost_s = 0.0
        self.late_ticks = self.periods_caught_up = 0
        self.load = LoopLoad()  # where the tick's time goes (the report)
        self.rate: dict[str, object] = {}  # at the end: rate_summary()
        realtime_priority(node, node.scenario.graph.realtime_priority)

    def start(self) -> None:
        node = self.node
        self.t_start_wall = node.t_first_wall
        self.last_command_wall = {s: self.t_start_wall for s in self.last_command_wall}
        self.stamp0 = node.get_clock().now().nanoseconds * 1e-9
        self.load.start()
        node.publish_step(self.stamp0)
        node.create_timer(node.tc, self.tick)

    def command(self, side: str, topic: str, msg: Any) -> None:
        guard = self.node.guard
        ns = guard.stamp_ok(topic, msg.header.stamp)
        tau = None if ns is None else guard.effort(topic, msg, self.node.names[side])
        if tau is None:
            return  # the previous command stays; the command timeout covers a silence
        guard.accept(topic, ns)
        self.latest[side] = self.node.core.clip(side, tau)
        self.last_command_wall[side] = time.monotonic()

    def tick(self) -> None:
        """Advance the plant to the wall clock, then publish its state."""
        now = time.monotonic()
        self.tick_times.append(now)
        try:
            self._advance_to(now)
        finally:
            self.load.add_work(time.monotonic() - now)

    def _advance_to(self, now: float) -> None:
        node, core = self.node, self.node.core
        tc = node.tc
        behind = int((now - self.t_start_wall) / tc) - core.plant.k
        if behind <= 0:
            return  # early: nothing is due yet
        if behind > MAX_CATCH_UP:
            dropped = behind - MAX_CATCH_UP
            self.t_start_wall += dropped * tc
            self.time_lost_s += dropped * tc
            behind = MAX_CATCH_UP
        self.late_ticks += behind > 1
        self.periods_caught_up += behind - 1
        self._check_silence(now)
        for _ in range(behind):
            if core.plant.k >= node.steps:
                break
            for side in core.simulated:
                if self.stale[side]:
                    self.latest[side] = core.safe(side)
            core.advance(self.latest, core.simulated)
        node.publish_step(self.stamp0 + self.time_lost_s + core.plant.k * tc)
        if core.plant.k >= node.steps:
            node.finish()

    def _check_silence(self, now: float) -> None:
        node, timeout = self.node, self.node.scenario.safety.command_timeout_s
        for side in node.core.simulated:
            stale = now - self.last_command_wall[side] > timeout
            if stale and not self.stale[side]:
                node.core.command_timeouts[side] += 1
                node.get_logger().warn(f'no valid {side} command for {timeout:g} s: safe torque')
            elif self.stale[side] and not stale:
                node.get_logger().info(f'{side} commands are back')
            self.stale[side] = stale

    def stop(self) -> None:
        self.load.stop()
        self.rate = self.rate_summary()

    def status(self) -> dict[str, object]:
        """How well the plant kept to the wall clock (diagnostics and the log); at the end
        of a run, the whole :meth:`rate_summary` too."""
        out: dict[str, object] = {'ticks': len(self.tick_times), 'late_ticks': self.late_ticks,
                                  'periods_caught_up': self.periods_caught_up,
                                  'time_lost_s': round(self.time_lost_s, 6)}
        out.update(self.rate)
        return out

    def rate_summary(self) -> dict[str, object]:
        """Whether the run held its rate: the ticks and ticks per wall second, the control
        periods due on the wall clock, those advanced by a late tick (caught up), those
        dropped (the time lost), and the tick intervals over twice the period (missed).
        Empty before the first ticks."""
        node = self.node
        if not node.started or len(self.tick_times) < 2:
            return {}
        wall = (node.t_end_wall or time.monotonic()) - node.t_first_wall
        period = np.diff(self.tick_times)
        dropped = int(round(self.time_lost_s / node.tc))
        k = node.core.plant.k
        return {'wall_s': round(wall, 3), 'sim_s': round(k * node.tc, 6),
                'ticks_per_s': round(len(self.tick_times) / wall, 1) if wall > 0 else 0.0,
                'periods_due': k + dropped, 'periods_dropped': dropped,
                'missed_periods': int(np.sum(period > 2.0 * node.tc)),
                'tick_intervals': int(period.size)}

    def rate_line(self) -> str:
        """:meth:`rate_summary` in one line, as teleop-launch repeats it at the end."""
        r: dict[str, Any] = self.status()
        tc = self.node.tc
        due = max(int(r['periods_due']), 1)
        return (f"rate summary: {r['ticks']} ticks in {r['wall_s']:g} s wall "
                f"({r['ticks_per_s']:g} per second, control rate {1 / tc:g} Hz); "
                f"{r['periods_caught_up']} periods caught up by late ticks, "
                f"{r['missed_periods']} of {r['tick_intervals']} tick intervals missed (over "
                f"{2e3 * tc:g} ms), {r['periods_dropped']} of {due} periods dropped "
                f"({r['time_lost_s']:g} s, {100 * int(r['periods_dropped']) / due:.2f} %); "
                f"{r['sim_s']:g} s simulated")

    def report(self) -> None:
        """The tick periods and how the plant kept to the wall clock, in the log."""
        if len(self.tick_times) <= 2:
            return
        log, tc_ms = self.node.get_logger(), self.node.tc * 1e3
        period = np.diff(self.tick_times) * 1e3
        missed = int(np.sum(period > 2.0 * tc_ms))
        jitter = np.abs(period - tc_ms)
        log.info(f'tick period p50 {np.median(period):.3f} ms, p99 '
                 f'{np.percentile(period, 99):.3f} ms, max {period.max():.3f} ms, missed '
                 f'{missed} of {period.size} (a miss: a period over twice {tc_ms:g} ms); '
                 f'jitter |period - {tc_ms:g} ms| p50 {np.median(jitter):.3f} ms, p99 '
                 f'{np.percentile(jitter, 99):.3f} ms')
        log.info(f'wall clock kept: {self.late_ticks} late ticks advanced '
                 f'{self.periods_caught_up} extra periods; {round(self.time_lost_s, 6):g} s '
                 f'dropped (more than {MAX_CATCH_UP} periods behind)')
        log.info(self.load.describe())
        if not self.rate:  # stopped by a signal: the summary up to now
            self.rate = self.rate_summary()
        if self.rate:
            log.info(self.rate_line())
