"""Delay profiles and the delay line (sample and packet semantics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_core.delay import (ConstantDelay, DelayLine, JitterDelay, ScaledDelay, SinusoidDelay,
                               TraceDelay, block_uniform, visible_indices)
from teleop_core.errors import ScenarioError

T = np.arange(0, 20001) * 1e-3


def test_paper_profiles_bounds_and_rates():
    """d_m = 0.3 + 0.1 sin t: bound 0.4 s, rate 0.1; d_s = 0.2 + 0.1 sin(1.5 t + 1): 0.3, 0.15."""
    dm = SinusoidDelay(0.3, [0.1], [1.0], [0.0])
    ds = SinusoidDelay(0.2, [0.1], [1.5], [1.0])
    assert (dm.bound, dm.max_rate) == pytest.approx((0.4, 0.1))
    assert (ds.bound, ds.max_rate) == pytest.approx((0.3, 0.15))
    for p in (dm, ds):
        d = p(T)
        assert d.max() <= p.bound + 1e-12 and d.min() >= 0.0
        assert np.abs(np.diff(d) / 1e-3).max() <= p.max_rate + 1e-9
    assert dm(math.pi / 2) == pytest.approx(0.4)


def test_sinusoid_rejects_negative_delay():
    with pytest.raises(ScenarioError, match='offset_s'):
        SinusoidDelay(0.05, [0.1], [1.0], [0.0])


def test_trace_csv(tmp_path):
    """Piecewise-linear through the CSV points, held outside; bound and rate from the data."""
    p = tmp_path / 'trace.csv'
    p.write_text('t_s,delay_s\n0,0.1\n1,0.3\n2,0.2\n')
    tr = TraceDelay.from_csv(p)
    assert tr(0.5) == pytest.approx(0.2)
    assert tr(5.0) == pytest.approx(0.2)
    assert (tr.bound, tr.max_rate) == pytest.approx((0.3, 0.2))


@pytest.mark.parametrize('text, match', [
    ('0,0.1\n0,0.2\n', 'strictly increasing'),
    ('0,0.1\n1,-0.2\n', 'delays >= 0'),
    ('0,0.1\n1,abc\n', 'line 2'),
    ('', 'at least one'),
])
def test_trace_csv_errors(tmp_path, text, match):
    p = tmp_path / 'bad.csv'
    p.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        TraceDelay.from_csv(p)


def test_trace_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match='an existing CSV file'):
        TraceDelay.from_csv(tmp_path / 'none.csv')


def test_jitter_bounded_seeded_and_rate_limited():
    """Jitter stays within its bound and rate, repeats for a seed and differs across seeds."""
    base = ConstantDelay(0.2)
    j = JitterDelay(base, 0.05, 0.02, seed=7)
    d = j(T)
    assert d.max() <= j.bound + 1e-12 and d.min() >= 0.15 - 1e-12
    assert np.abs(np.diff(d) / 1e-3).max() <= j.max_rate + 1e-9
    np.testing.assert_array_equal(d, JitterDelay(base, 0.05, 0.02, seed=7)(T))
    assert np.abs(d - JitterDelay(base, 0.05, 0.02, seed=8)(T)).max() > 0.01
    # scalar calls agree with the vectorised one
    assert j(1.2345) == pytest.approx(j(np.array([1.2345]))[0], abs=0)


def test_block_uniform_chunking_invariant():
    """The seeded stream is the same however it is cut."""
    whole = block_uniform(3, 0, 5000)
    parts = np.concatenate([block_uniform(3, 0, 1000), block_uniform(3, 1000, 3000),
                            block_uniform(3, 4000, 1000)])
    np.testing.assert_array_equal(whole, parts)


def _stream(line, times):
    seen = []
    for k, t in enumerate(times):
        line.push(t, k)
        stamp, payload = line.visible(t)
        seen.append(payload if stamp > -math.inf else -1)
    return np.array(seen)


def test_sample_semantics_paper_meaning():
    """Receiver at t sees the newest sample with stamp <= t - d(t); initial state before."""
    prof = SinusoidDelay(0.3, [0.1], [1.0], [0.0])
    idx = visible_indices(prof, T, T)
    assert np.all(idx[T < 0.3 - 1e-9] == -1)
    for k in (500, 3000, 12345, 20000):
        expected = math.floor((T[k] - prof(T[k])) / 1e-3 + 1e-6)
        assert idx[k] == expected
    applied = T - T[np.maximum(idx, 0)]
    ok = idx >= 0
    assert np.all(applied[ok] >= prof(T)[ok] - 1e-9)
    assert np.all(applied[ok] < prof(T)[ok] + 1e-3 + 1e-9)


@pytest.mark.parametrize('kw', [
    dict(semantics='sample'),
    dict(semantics='packet', ordering='fifo'),
    dict(semantics='packet', ordering='reorder'),
    dict(semantics='packet', ordering='fifo', loss_probability=0.2, seed=4),
    dict(semantics='packet', ordering='reorder', loss_probability=0.3, seed=5),
])
def test_streaming_line_equals_precomputed(kw):
    """The streaming DelayLine (the relay) and visible_indices (the fused simulation) agree
    exactly, message by message."""
    prof = JitterDelay(SinusoidDelay(0.2, [0.1], [3.0], [0.3]), 0.08, 0.01, seed=2)
    t = T[:6000]
    line = DelayLine(prof, 'init', period_s=1e-3, **kw)
    pre_kw = {k: v for k, v in kw.items()}
    np.testing.assert_array_equal(_stream(line, t), visible_indices(prof, t, t, **pre_kw))


@pytest.mark.parametrize('period', [1e-3, 5e-4, 2e-3])
def test_on_grid_is_the_profile_at_the_grid_time(period):
    """The cached grid values (the relay's, at every lock-step step) are the very numbers a
    call at step * period gives, across block boundaries and for every kind of profile."""
    profiles = [ConstantDelay(0.1), SinusoidDelay(0.3, [0.1, 0.05], [1.0, 7.3], [0.2, 1.1]),
                TraceDelay([0.0, 1.0, 2.5, 7.0], [0.1, 0.3, 0.05, 0.2]),
                JitterDelay(SinusoidDelay(0.3, [0.1], [2.0], [0.0]), 0.02, 0.05, seed=7),
                ScaledDelay(SinusoidDelay(0.3, [0.1], [2.0], [0.3]), 1.7)]
    steps = [*range(0, 9000, 7), 4095, 4096, 8191, 8192, 3, 0]  # and back to earlier blocks
    for prof in profiles:
        got = [prof.on_grid(m, period) for m in steps]
        assert got == [float(prof(m * period)) for m in steps], type(prof).__name__


def test_at_is_the_profile_within_rounding():
    """The one-time evaluation of real-time nodes: the profile's value within a few units in
    the last place (plain-Python sines), never negative, for every kind of profile."""
    profiles = [ConstantDelay(0.1), SinusoidDelay(0.3, [0.1, 0.05], [1.0, 7.3], [0.2, 1.1]),
                SinusoidDelay(0.1, [0.1], [50.0], [0.0]),  # touches zero
                TraceDelay([0.0, 1.0, 2.5, 7.0], [0.1, 0.3, 0.05, 0.2]),
                JitterDelay(SinusoidDelay(0.3, [0.1], [2.0], [0.0]), 0.02, 0.05, seed=7),
                ScaledDelay(SinusoidDelay(0.3, [0.1], [2.0], [0.3]), 1.7)]
    times = np.random.default_rng(3).uniform(0.0, 1e5, 2000)
    for prof in profiles:
        got = np.array([prof.at(float(t)) for t in times])
        assert np.all(got >= 0.0)
        np.testing.assert_allclose(got, prof(times), rtol=0, atol=1e-12)


@pytest.mark.parametrize('kw', [dict(semantics='sample'), dict(semantics='packet')])
def test_line_with_the_callers_delay_equals_the_line_without(kw):
    """visible and push with the delay given (DelayProfile.on_grid) shows what they show when
    they evaluate the profile themselves."""
    prof = JitterDelay(SinusoidDelay(0.2, [0.1], [3.0], [0.3]), 0.08, 0.01, seed=2)
    own, given = (DelayLine(prof, 'init', period_s=1e-3, **kw) for _ in range(2))
    for k in range(3000):
        t = k * 1e-3
        own.push(t, k)
        given.push(t, k, prof.on_grid(k, 1e-3))
        assert own.visible(t) == given.visible(t, prof.on_grid(k, 1e-3))
    assert own.delivered == given.delivered > 400


def test_the_sample_walk_is_the_binary_search():
    """visible_indices' walk along sorted send times gives np.searchsorted's indices (with
    the never-going-back of DelayLine), for rising, noisy and random cutoffs, ties with send
    times, empty inputs; unsorted send times take the binary search."""
    from teleop_core.delay import _k_visible_sorted

    def reference(send, cut):
        return np.maximum.accumulate(np.searchsorted(send, cut, side='right') - 1) \
            if cut.size else np.zeros(0, dtype=np.int64)

    rng = np.random.default_rng(1)
    for trial in range(400):
        n, m = int(rng.integers(0, 50)), int(rng.integers(0, 60))
        send = np.sort(rng.choice(rng.uniform(-1.0, 2.0, 20), n)) if n else np.zeros(0)
        if trial % 3 == 0:
            cut = rng.uniform(-1.5, 2.5, m)
        else:
            cut = np.sort(rng.uniform(-1.5, 2.5, m)) + rng.normal(0.0, 0.05, m)
        if trial % 5 == 0 and n:
            cut = np.concatenate([cut, send[rng.integers(0, n, 5)]])  # equal to a send time
        out = np.empty(cut.shape, dtype=np.int64)
        _k_visible_sorted(send, cut, out)
        np.testing.assert_array_equal(out, reference(send, cut))
    prof = SinusoidDelay(0.2, [0.1], [3.0], [0.3])
    shuffled = rng.permutation(T[:3000])
    want = reference(shuffled, T[:3000] - prof(T[:3000]) + 1e-9)
    np.testing.assert_array_equal(visible_indices(prof, shuffled, T[:3000]), want)


def test_packet_reorder_really_reorders_and_fifo_does_not():
    """With a fast-falling delay, reordering delivers older stamps after newer ones; FIFO never."""
    prof = SinusoidDelay(0.3, [0.25], [20.0], [0.0])
    t = T[:3000]
    re = visible_indices(prof, t, t, semantics='packet', ordering='reorder')
    fi = visible_indices(prof, t, t, semantics='packet', ordering='fifo')
    assert np.any(np.diff(re[re >= 0]) < 0)
    assert np.all(np.diff(fi[fi >= 0]) >= 0)


def test_packet_loss_rate_and_counts():
    """About the requested fraction is lost, and the line counts it."""
    prof = ConstantDelay(0.05)
    line = DelayLine(prof, None, semantics='packet', loss_probability=0.25, seed=1)
    _stream(line, T[:8000])
    assert line.sent == 8000
    assert 0.22 < line.lost / line.sent < 0.28


def test_history_bounded():
    """The line keeps O(bound / period) samples, not the whole run."""
    prof = ConstantDelay(0.1)
    line = DelayLine(prof, None, period_s=1e-3)
    _stream(line, T)
    assert len(line._stamps) <= 4 * line.capacity


def test_bad_semantics_named():
    with pytest.raises(ScenarioError, match='delay.semantics'):
        DelayLine(ConstantDelay(0.1), None, semantics='magic')
    with pytest.raises(ScenarioError, match='loss_probability'):
        DelayLine(ConstantDelay(0.1), None, semantics='packet', loss_probability=1.5)
