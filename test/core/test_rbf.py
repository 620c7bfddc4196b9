"""RBF basis of eq. (5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_core.rbf import RBFNetwork, diagonal_centers


def test_basis_value_worked_by_hand():
    """x = [0, 0], one center at [1, 1], c = 1: phi = exp(-2 / 2) = e^-1."""
    net = RBFNetwork([[1.0, 1.0], [0.0, 0.0]], 1.0)
    np.testing.assert_allclose(net.phi([0.0, 0.0]), [math.exp(-1.0), 1.0], rtol=1e-15)


def test_default_centers_are_diagonal_and_even():
    """Default: 7 centers c_i [1,1,1,1], c_i = -1.5, -1.0, ..., 1.5."""
    c = diagonal_centers(4, 7, 1.5)
    assert c.shape == (7, 4)
    np.testing.assert_allclose(c[:, 0], np.linspace(-1.5, 1.5, 7))
    np.testing.assert_allclose(c, np.repeat(c[:, :1], 4, axis=1))


def test_basis_in_unit_interval():
    """Every phi_i lies in (0, 1] and equals 1 at its own center."""
    net = RBFNetwork(diagonal_centers(4, 7, 1.5), 1.0)
    x = np.random.default_rng(1).normal(size=(100, 4))
    for row in x:
        p = net.phi(row)
        assert np.all(p > 0) and np.all(p <= 1)
    assert net.phi(net.centers[3])[3] == 1.0


def test_bad_width_and_shape():
    with pytest.raises(ValueError, match='width must be > 0'):
        RBFNetwork([[0.0]], 0.0)
    with pytest.raises(ValueError, match=r'x must have shape \(4,\)'):
        RBFNetwork(diagonal_centers(4, 7, 1.5), 1.0).phi([1.0, 2.0])
