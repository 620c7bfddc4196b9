"""The core's safe-mode pieces: the watchdog, the safe torque, clipping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_core.safety import Watchdog, clip_torque, safe_torque


def test_watchdog_trips_after_the_timeout_and_clears_on_data():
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
    w = Watchdog(0.1)
    w.check(10.0)
    assert w.check(10.2)


def test_watchdog_rejects_a_bad_timeout():
    with pytest.raises(ValueError, match='must be > 0'):
        Watchdog(0.0)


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
