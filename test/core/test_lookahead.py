"""Conservative lookahead (teleop_core.delay.lookahead_steps): a relay that answers step k + L
as soon as sample k is in gives what the whole run's visible_indices gives, for every profile
kind, both semantics, loss, reordering and a computed payload's lag; one step more is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.delay import (ConstantDelay, DelayLine, JitterDelay, ScaledDelay, SinusoidDelay,
                               TraceDelay, lookahead_steps, visible_indices)

DT = 1e-3
K = 1500

PROFILES = {
    'constant': ConstantDelay(0.05),
    'paper_forward': SinusoidDelay(0.3, [0.1], [1.0], [0.0]),
    'sinusoid_two': SinusoidDelay(0.2, [0.05, 0.1], [2.0, 7.0], [0.3, 1.0]),
    'jitter': JitterDelay(SinusoidDelay(0.1, [0.03], [3.0], [0.0]), 0.02, 0.05, 4),
    'trace': TraceDelay([0.0, 0.4, 0.9, 1.3], [0.08, 0.021, 0.15, 0.06]),
    'scaled': ScaledDelay(SinusoidDelay(0.2, [0.1], [5.0], [0.0]), 0.35),
}
LINES = {
    'sample': {'semantics': 'sample'},
    'packet': {'semantics': 'packet'},
    'packet_loss': {'semantics': 'packet', 'loss_probability': 0.2},
    'packet_reorder': {'semantics': 'packet', 'loss_probability': 0.05, 'ordering': 'reorder'},
}


def _streamed(profile, line_kw, lag, ahead):
    """What a lock-step relay answers: after sample k, every step up to k + lag + ahead."""
    line = DelayLine(profile, -1, period_s=DT, seed=9, **line_kw)
    out = np.full(K + 1, -2, dtype=np.int64)
    answered = -1
    for k in range(K + 1):
        line.push(k * DT + lag * DT, k)
        last = min(k + lag + ahead, K)
        for m in range(answered + 1, last + 1):
            out[m] = line.visible(m * DT)[1]
        answered = max(answered, last)
    return out


def _whole(profile, line_kw, lag):
    t = np.arange(K + 1) * DT
    kw = {k: v for k, v in line_kw.items()}
    return visible_indices(profile, t + lag * DT, t, seed=9, **kw)


@pytest.mark.parametrize('lag', [0, 1])
@pytest.mark.parametrize('line', sorted(LINES))
@pytest.mark.parametrize('name', sorted(PROFILES))
def test_answering_ahead_changes_nothing(name, line, lag):
    profile = PROFILES[name]
    ahead = lookahead_steps(profile, DT)
    assert ahead >= 1
    np.testing.assert_array_equal(_streamed(profile, LINES[line], lag, ahead),
                                  _whole(profile, LINES[line], lag))


@pytest.mark.parametrize('name', ['constant', 'trace'])
def test_one_step_more_is_wrong(name):
    """The bound is tight: answering L + 1 ahead misses samples that would have arrived."""
    profile = PROFILES[name]
    ahead = lookahead_steps(profile, DT)
    assert not np.array_equal(_streamed(profile, LINES['sample'], 0, ahead + 1),
                              _whole(profile, LINES['sample'], 0))


def test_lookahead_is_the_lower_bound_in_periods():
    assert lookahead_steps(ConstantDelay(0.1), 1e-3) == 100
    assert lookahead_steps(ConstantDelay(0.0), 1e-3) == 0
    assert lookahead_steps(ConstantDelay(0.0005), 1e-3) == 1
    assert lookahead_steps(SinusoidDelay(0.3, [0.1], [1.0], [0.0]), 1e-3) == 200
    assert lookahead_steps(PROFILES['trace'], 1e-3) == 21
    # jitter can take the delay to zero: no lookahead
    assert lookahead_steps(JitterDelay(ConstantDelay(0.01), 0.02, 0.05, 1), 1e-3) == 0
    assert PROFILES['scaled'].lower == pytest.approx(0.035)
