"""Metrics on synthetic errors with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.metrics import compute_metrics, settling_time


def test_settling_time():
    """|e| = exp(-t): inside 0.01 from t = ln 100 = 4.605 s; None if it ends outside."""
    t = np.linspace(0, 10, 10001)
    assert settling_time(t, np.exp(-t), 0.01) == pytest.approx(np.log(100), abs=1e-3)
    assert settling_time(t, np.ones_like(t), 0.01) is None
    assert settling_time(t, np.zeros_like(t), 0.01) == 0.0
    e = np.exp(-t)
    e[8000] = 0.5  # a late excursion resets it
    assert settling_time(t, e, 0.01) == pytest.approx(t[8001])


def test_rms_iae_max_and_torque():
    """e_1 = 0.1 constant, e_2 = 0.2 cos(2 pi t): RMS .1 and .2/sqrt2, IAE .1 T and .4 T/pi."""
    t = np.linspace(0, 10, 100001)
    q_s = np.zeros((t.size, 2))
    q_m = np.column_stack([np.full(t.size, 0.1), 0.2 * np.cos(2 * np.pi * t)])
    tau = np.column_stack([np.sin(t), 3 * np.cos(t)])
    x = np.zeros((t.size, 2))
    m = compute_metrics(t, q_m, q_s, tau, -2 * tau, x, x, None, controller='x', window_s=5.0)
    assert m['steady_state_rms_rad'] == pytest.approx([0.1, 0.2 / np.sqrt(2)], rel=1e-3)
    assert m['iae_rad_s'] == pytest.approx([1.0, 0.4 * 10 / np.pi], rel=1e-3)
    assert m['max_abs_error_rad'] == pytest.approx([0.1, 0.2], rel=1e-6)
    assert m['peak_torque_nm'] == pytest.approx([3.0, 6.0])
    assert m['settling_time_s'] == [None, None]
