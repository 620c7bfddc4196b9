"""teleop_bag.assemble in real time: each master state's row gets the slave's newest state
stamped at or before it, whether one plant stamps both sides alike or two plants (one per
side or per host) each skip their own late periods."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from teleop_bag.assemble import RunAssembler
from teleop_core.scenario import load_scenario


def _state(t_ns: int, value: float) -> SimpleNamespace:
    stamp = SimpleNamespace(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp), position=[value, -value],
                           velocity=[0.0, 0.0], effort=[])


def _run(master_ticks, slave_ticks, start_ns=1_700_000_000_000_000_000):
    scn = load_scenario('paper', ['graph.mode=realtime', 'duration_s=0.1'])
    run = RunAssembler(scn)
    # received side by side, in stamp order; a tick's value is its index on the 1 ms grid
    events = [(k, 'master') for k in master_ticks] + [(k, 'slave') for k in slave_ticks]
    for k, side in sorted(events):
        run.on_state(side, _state(start_ns + k * 1_000_000, float(k)))
    return run.result()


def test_one_plant_pairs_each_tick_with_itself():
    ticks = [0, 1, 2, 4, 5, 9, 10]  # late ticks skipped periods, on both sides alike
    res = _run(ticks, ticks)
    np.testing.assert_array_equal(res.q_m[:, 0], ticks)
    np.testing.assert_array_equal(res.q_s[:, 0], ticks)
    # (stamps as float seconds since 1970: about 0.2 us apart)
    np.testing.assert_allclose(res.t, np.array(ticks) * 1e-3, atol=1e-6)
    assert res.extra['rows_missing'] == 101 - len(ticks)


def test_two_plants_are_aligned_by_stamp_not_by_count():
    master = list(range(0, 40))
    slave = [k for k in range(3, 40) if k % 7]  # starts later, skips its own periods
    res = _run(master, slave)
    # the master's rows from the slave's first state on, each with the slave's newest state
    # at or before it (by count, row 10 would pair master 13 with slave 14)
    np.testing.assert_array_equal(res.q_m[:, 0], range(3, 40))
    want = [max(s for s in slave if s <= m) for m in range(3, 40)]
    np.testing.assert_array_equal(res.q_s[:, 0], want)
    np.testing.assert_allclose(res.t, np.arange(37) * 1e-3, atol=1e-6)


def test_no_slave_state_gives_no_rows():
    res = _run([0, 1, 2], [])
    assert res.t.size == 0 and res.q_m.shape[0] == 0
