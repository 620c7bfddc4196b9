"""The machine's floor for a 1 kHz loop: no ROS, nothing but a wait for the next period.

    python bench/bare_loop.py SECONDS [PERIOD_S]

Sleeps with clock_nanosleep to absolute deadlines on CLOCK_MONOTONIC (through ctypes: the
C library's call, as a C loop makes it), k * period after the start, and measures each
period between wake-ups. Prints one JSON line: periods, jitter |period - T| p50 and p99
[ms], the longest period [ms] and how many were over twice the period. A period the kernel
or the hypervisor does not give back in time shows here as it does in plant_sim's tick.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import sys
import time

import numpy as np

CLOCK_MONOTONIC = 1
TIMER_ABSTIME = 1


class _Timespec(ctypes.Structure):
    _fields_ = [('tv_sec', ctypes.c_long), ('tv_nsec', ctypes.c_long)]


def main() -> int:
    seconds = float(sys.argv[1])
    period = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-3
    libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
    sleep = libc.clock_nanosleep
    sleep.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.POINTER(_Timespec),
                      ctypes.POINTER(_Timespec)]
    n = int(round(seconds / period))
    start = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
    step = int(round(period * 1e9))
    due = _Timespec()
    wake = np.empty(n + 1, dtype=np.int64)
    wake[0] = start
    for k in range(1, n + 1):
        due.tv_sec, due.tv_nsec = divmod(start + k * step, 1_000_000_000)
        sleep(CLOCK_MONOTONIC, TIMER_ABSTIME, ctypes.byref(due), None)
        wake[k] = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
    p = np.diff(wake) * 1e-6  # [ms]
    jitter = np.abs(p - period * 1e3)
    print(json.dumps({'periods': int(p.size), 'jit50_ms': float(np.median(jitter)),
                      'jit99_ms': float(np.percentile(jitter, 99)), 'max_ms': float(p.max()),
                      'missed': int(np.sum(p > 2e3 * period))}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
