"""The core's safe-mode pieces: the watchdog, the safe torque, clipping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_core.safety import Watchdog, clip_torque, safe_torque


def test_watchdog_trips_after_the_timeout_and_clears_on_data():
    """Without a delay bound: trips once silent for longer than the timeout, clears on data."""
    w = Watchdog(0.2)
    assert not w.check(0.0)            # starts counting at the first check
    assert not w.check(0.2)            # exactly the timeout: not yet
    assert w.check(0.21) and w.trips == 1
    assert w.check(0.5) and w.trips == 1
    w.feed(0.6)
    assert not w.check(0.6)
    assert w.time_tripped_s == pytest.approx(0.6 - 0.21)
    assert not w.check(0.79) and w.check(0.81) and w.trips == 2
    assert w.silent_for(0.81) == pytest.approx(0.21)


def test_watchdog_never_fed_trips_too():
    """Without a delay bound, a channel that never delivers trips after the timeout from the
    start."""
    w = Watchdog(0.1)
    w.check(10.0)
    assert w.check(10.2)


def test_watchdog_with_a_delay_bound_does_not_trip_before_the_first_message_is_due():
    """Started at 10 s with d-bar 0.3 s and a 0.2 s timeout, a first message that has not come
    trips it only after 10 + 0.3 + 0.2 = 10.5 s: the channel's own delay is no silence."""
    w = Watchdog(0.2, delay_bound_s=0.3)
    assert w.overdue_at == math.inf  # (not started)
    assert not w.check(10.0) and w.state == 'waiting' and w.reason is None
    assert w.overdue_at == pytest.approx(10.5)
    # past the timeout since the start (the old rule tripped at 10.2 s), within d-bar + timeout
    for t in (10.21, 10.3, 10.45, 10.5):
        assert not w.check(t), t
    assert w.trips == 0 and w.state == 'waiting'
    # the first message arrives within the bound: armed from it, and fine
    w.feed(10.32)
    assert not w.check(10.5) and w.state == 'receiving' and w.trips == 0


def test_watchdog_never_connected_trips_once_the_first_message_is_overdue():
    """Nothing ever arrives: it trips just after start + d-bar + timeout with reason
    ``never connected``, stays tripped, and the first message clears it."""
    w = Watchdog(0.2, delay_bound_s=0.3)
    w.check(10.0)
    assert not w.check(10.5)
    assert w.check(10.51) and w.trips == 1
    assert w.reason == 'never connected' == w.state
    # silent since the start: 0.51 s, not 0.51 - 0.3
    assert w.silent_for(10.51) == pytest.approx(0.51)
    assert w.check(12.0) and w.trips == 1 and w.reason == 'never connected'
    w.feed(12.1)
    assert not w.check(12.1) and w.state == 'receiving' and w.reason is None
    assert w.time_tripped_s == pytest.approx(12.1 - 10.51)


def test_watchdog_trips_silent_after_a_silence_once_fed_and_counts_trips():
    """Once a message has come, a silence longer than the timeout trips it with reason
    ``silent``, even before the first message would have been due (armed by the first message,
    whichever comes first); every trip is counted."""
    w = Watchdog(0.2, delay_bound_s=0.3)
    w.check(10.0)
    w.feed(10.05)  # early: armed now, not at 10.5 s
    assert not w.check(10.25)
    assert w.check(10.26) and w.trips == 1 and w.reason == 'silent'
    assert w.silent_for(10.26) == pytest.approx(0.21)
    w.feed(11.0)
    assert not w.check(11.0) and w.state == 'receiving'
    assert not w.check(11.2) and w.check(11.21) and w.trips == 2 and w.reason == 'silent'
    # never connected, then silent: each trip counted once, with its own reason
    v = Watchdog(0.1, delay_bound_s=0.05)
    v.check(0.0)
    assert v.check(0.16) and v.reason == 'never connected'
    v.feed(0.2)
    assert not v.check(0.2)
    assert v.check(0.31) and v.reason == 'silent' and v.trips == 2


def test_watchdog_rejects_a_bad_timeout():
    with pytest.raises(ValueError, match='must be > 0'):
        Watchdog(0.0)
    for bound in (-0.1, math.inf, math.nan):
        with pytest.raises(ValueError, match='delay bound'):
            Watchdog(0.2, delay_bound_s=bound)


def test_safe_torque_is_damping_within_limits_and_zero_without_a_velocity():
    np.testing.assert_allclose(safe_torque([1.0, -2.0], 2.0, [100.0, 100.0], 2), [-2.0, 4.0])
    np.testing.assert_allclose(safe_torque([100.0, -1.0], 2.0, [50.0, 50.0], 2), [-50.0, 2.0])
    for bad in (None, [math.nan, 0.0], [1.0], [math.inf, 1.0]):
        np.testing.assert_array_equal(safe_torque(bad, 2.0, [10.0, 10.0], 2), [0.0, 0.0])


def test_clip_counts_saturated_joints():
    tau, n = clip_torque([150.0, -3.0, -1e9], [100.0, 100.0, 5.0])
    np.testing.assert_array_equal(tau, [100.0, -3.0, -5.0])
    assert n == 2


def test_clip_per_joint_equals_numpy_clip_value_for_value():
    """The per-joint path (a limit vector per joint) gives np.clip's numbers, signed zeros,
    NaN and infinities included, and the same saturation count."""
    rng = np.random.default_rng(3)
    specials = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 100.0, -100.0, 1e-310])
    for _ in range(500):
        n = int(rng.integers(1, 8))
        tau = np.where(rng.random(n) < 0.3, rng.choice(specials, n), rng.normal(0, 150, n))
        lim = rng.choice([5.0, 100.0, np.inf], n)
        got, sat = clip_torque(tau, lim)
        want = np.clip(tau, -lim, lim)
        assert got.dtype == np.float64 and got.shape == tau.shape
        assert [v.hex() for v in got.tolist()] == [v.hex() for v in want.tolist()]
        assert sat == int(np.count_nonzero(np.abs(tau) > lim))
