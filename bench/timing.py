"""Timing helpers the benchmark modules share."""

from __future__ import annotations

import statistics
import time
from typing import Callable


def median_time(fn: Callable[[], float], reps: int) -> float:
    """The median of ``reps`` figures that ``fn`` returns (seconds)."""
    return statistics.median(fn() for _ in range(reps))


def timed(fn: Callable[[], object]) -> float:
    """Wall time of one call [s]."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0
