"""Where a real-time loop's time goes: its own work per tick, garbage collection, and the CPU
that this process and the whole machine used while it ran (plant_sim's real-time report).

A control-period jitter comes from one of three places: the tick's own work (a late tick runs
long), a pause inside the process (the garbage collector stops every thread of the
interpreter), or a wake-up that waited for a CPU (the scheduler had other runnable work). The
first two are measured here directly; the third is what is left, and the machine's busy share
says how likely it is: on a machine whose cores are all busy, a timer's wake-up waits for
another process's time slice.

``/proc/stat`` (Linux) gives the machine's share; elsewhere it is reported as unknown.
"""

from __future__ import annotations

import gc
import os
import time
from collections import deque
from typing import Any

import numpy as np

__all__ = ['LoopLoad', 'machine_cpu_times']


def machine_cpu_times() -> tuple[float, float] | None:
    """(busy, total) CPU time of all cores since boot [s], or None where /proc/stat is
    missing. Busy is everything but idle and I/O wait."""
    try:
        with open('/proc/stat', encoding='ascii') as f:
            fields = f.readline().split()
    except OSError:
        return None
    if not fields or fields[0] != 'cpu':
        return None
    ticks = [int(v) for v in fields[1:9]]  # user nice system idle iowait irq softirq steal
    hz = os.sysconf('SC_CLK_TCK') if hasattr(os, 'sysconf') else 100
    total = sum(ticks)
    return (total - ticks[3] - ticks[4]) / hz, total / hz  # (counted in whole ticks)


class LoopLoad:
    """Counts one loop's work and the process's garbage collections between :meth:`start`
    and :meth:`stop`; :meth:`summary` and :meth:`describe` report them."""

    def __init__(self, maxlen: int = 1_000_000) -> None:
        self.work_s: deque[float] = deque(maxlen=maxlen)  # an endless run keeps the newest
        self.gc_counts = [0, 0, 0]
        self.gc_total_s = 0.0
        self.gc_max_s = 0.0
        self._gc_started: float | None = None
        self._t0 = self._t1 = 0.0
        self._cpu0 = self._cpu1 = 0.0
        self._machine0: tuple[float, float] | None = None
        self._machine1: tuple[float, float] | None = None
        self.running = False

    def start(self) -> None:
        self._t0 = time.monotonic()
        self._cpu0 = time.process_time()
        self._machine0 = machine_cpu_times()
        gc.callbacks.append(self._on_gc)
        self.running = True

    def stop(self) -> None:
        if not self.running:
            return
        self.running = False
        if self._on_gc in gc.callbacks:
            gc.callbacks.remove(self._on_gc)
        self._t1 = time.monotonic()
        self._cpu1 = time.process_time()
        self._machine1 = machine_cpu_times()

    def add_work(self, seconds: float) -> None:
        """One tick's own work [s] (from its callback's start to its end)."""
        self.work_s.append(seconds)

    def _on_gc(self, phase: str, info: dict[str, Any]) -> None:
        if phase == 'start':
            self._gc_started = time.perf_counter()
            return
        if self._gc_started is None:
            return
        d = time.perf_counter() - self._gc_started
        self._gc_started = None
        gen = int(info.get('generation', 0))
        self.gc_counts[min(max(gen, 0), 2)] += 1
        self.gc_total_s += d
        self.gc_max_s = max(self.gc_max_s, d)

    def summary(self) -> dict[str, float]:
        """The figures of the run (times in ms, shares in 0..1; NaN where unknown)."""
        if self.running:
            self.stop()
        nan = float('nan')
        wall = self._t1 - self._t0
        work = np.array(self.work_s) * 1e3
        out = {
            'work_p50_ms': float(np.median(work)) if work.size else nan,
            'work_p99_ms': float(np.percentile(work, 99)) if work.size else nan,
            'work_max_ms': float(work.max()) if work.size else nan,
            'gc_collections': float(sum(self.gc_counts)),
            'gc_oldest': float(self.gc_counts[2]),
            'gc_total_ms': self.gc_total_s * 1e3,
            'gc_max_ms': self.gc_max_s * 1e3,
            'process_cpu': (self._cpu1 - self._cpu0) / wall if wall > 0 else nan,
            'machine_busy': nan,
            'cores': float(os.cpu_count() or 1),
        }
        m0, m1 = self._machine0, self._machine1
        if m0 is not None and m1 is not None and m1[1] > m0[1]:
            # within [0, 1]: the two differences are of rounded tick counts, and the kernel's
            # iowait count may even step back
            out['machine_busy'] = min(max((m1[0] - m0[0]) / (m1[1] - m0[1]), 0.0), 1.0)
        return out

    def describe(self) -> str:
        """One log line: ``where the time went: ...``."""
        s = self.summary()
        busy = ('unknown' if s['machine_busy'] != s['machine_busy']
                else f"{s['machine_busy']:.0%} busy")
        return (f"where the time went: tick work p50 {s['work_p50_ms']:.3f} ms, p99 "
                f"{s['work_p99_ms']:.3f} ms, max {s['work_max_ms']:.3f} ms; "
                f"{s['gc_collections']:.0f} garbage collections ({s['gc_oldest']:.0f} of the "
                f"oldest generation), {s['gc_total_ms']:.2f} ms in all, longest "
                f"{s['gc_max_ms']:.3f} ms; this process used {s['process_cpu']:.0%} of one "
                f"core; the machine's {s['cores']:.0f} cores were {busy}")
