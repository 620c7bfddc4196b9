"""teleop_ros.loopload: the real-time report's account of where a loop's time went."""

from __future__ import annotations

import gc
import math
import time

from teleop_ros.loopload import LoopLoad, machine_cpu_times


def test_counts_the_work_and_the_collections_between_start_and_stop():
    load = LoopLoad()
    gc.collect()  # before start: not counted
    load.start()
    for ms in (1.0, 2.0, 3.0):
        load.add_work(ms * 1e-3)
    gc.collect()  # the oldest generation
    gc.collect(0)
    t0 = time.process_time()
    while time.process_time() - t0 < 0.05:  # some CPU of this process
        pass
    load.stop()
    gc.collect()  # after stop: not counted
    s = load.summary()
    assert s['work_p50_ms'] == 2.0 and s['work_max_ms'] == 3.0
    assert 2.0 < s['work_p99_ms'] <= 3.0
    assert s['gc_collections'] == 2 and s['gc_oldest'] == 1
    assert 0.0 < s['gc_max_ms'] <= s['gc_total_ms']
    assert 0.0 < s['process_cpu'] <= s['cores'] + 0.1
    if machine_cpu_times() is not None:  # Linux
        assert 0.0 < s['machine_busy'] <= 1.0
    assert load._on_gc not in gc.callbacks
    line = load.describe()
    assert line.startswith('where the time went: tick work p50 2.000 ms, p99 ')
    assert '2 garbage collections (1 of the oldest generation)' in line


def test_an_empty_run_reports_unknowns_not_errors():
    load = LoopLoad()
    load.start()
    s = load.summary()  # stops a running count
    assert not load.running and load._on_gc not in gc.callbacks
    assert math.isnan(s['work_p50_ms']) and s['gc_collections'] == 0
    assert 'tick work p50 nan ms' in load.describe()


def test_machine_cpu_times_are_busy_within_total():
    t = machine_cpu_times()
    if t is None:  # not Linux: the report says unknown
        return
    busy, total = t
    assert 0.0 <= busy <= total
