"""The reconstructed baselines Case 1-3: their own properties."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.models.planar import ArmParams, PlanarArm
from teleop_core.controllers import (Case1Controller, Case1Gains, Case2Controller, Case2Gains,
                                     Case3Controller, Case3Gains, NunoController)
from teleop_core.controllers.case3 import fuzzy_basis, rule_centers
from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

RNG = np.random.default_rng(34)


@pytest.mark.parametrize('n', [2, 3, 4])
def test_case2_regressor_reproduces_gravity(n):
    """Y(q) theta equals G(q) exactly for the true parameters."""
    arm = PlanarArm(ArmParams(tuple(RNG.uniform(0.2, 3, n)), tuple(RNG.uniform(0.3, 1.5, n))))
    theta = arm.gravity_parameters()
    for q in RNG.uniform(-np.pi, np.pi, (50, n)):
        np.testing.assert_allclose(arm.gravity_regressor(q) @ theta, arm.gravity_torque(q),
                                   rtol=1e-12, atol=1e-12)


def test_case2_law_and_adaptation_by_hand(master_arm):
    """theta_hat = true theta (initial_fraction 1) and F = 0: tau = -K qd - P e + G(q);
    then theta_hat += dt (-Gamma Y^T qd)."""
    c = Case2Controller(master_arm, Case2Gains(initial_fraction=1.0))
    q, qd, qr = np.array([0.3, 0.5]), np.array([0.2, -0.1]), np.array([0.1, 0.4])
    theta0 = c.state.copy()
    tau = c.step(q, qd, c.state_payload(qr, np.zeros(2)), np.zeros(2))
    np.testing.assert_allclose(tau, -10 * qd - 5 * (q - qr) + master_arm.gravity_torque(q),
                               rtol=1e-12)
    np.testing.assert_allclose(c.state, theta0 - 1e-3 * c.arm.gravity_regressor(q).T @ qd, rtol=1e-14)
    c.reset()
    np.testing.assert_allclose(c.state, theta0)


def test_case3_fuzzy_basis_normalised():
    """xi(x) >= 0 and sum_i xi_i = 1 everywhere, also far outside every rule."""
    centers = rule_centers(4, 3, 1.5)
    assert centers.shape == (81, 4)
    for x in np.vstack([RNG.normal(0, 2, (100, 4)), [[1e3, -1e3, 50, 0]]]):
        xi = fuzzy_basis(centers, 1.0, x)
        assert np.all(xi >= 0)
        assert xi.sum() == pytest.approx(1.0, abs=1e-12)


def test_case3_law_by_hand(master_arm):
    """Zero fuzzy weights: tau = -K qd - P (q - q_r) - D (qd - qd_r); no gravity, no force."""
    c = Case3Controller(master_arm, Case3Gains())
    q, qd, qr, qdr = (np.array(v) for v in ([0.3, 0.5], [0.2, -0.1], [0.1, 0.4], [0.5, 0.5]))
    tau = c.step(q, qd, c.state_payload(qr, qdr), np.array([3.0, 4.0]))
    np.testing.assert_allclose(tau, -10 * qd - 5 * (q - qr) - 2 * (qd - qdr), rtol=1e-14)
    xi = fuzzy_basis(rule_centers(4, 3, 1.5), 1.0, np.concatenate([q, qd]))
    np.testing.assert_allclose(c.estimates()['Theta_hat'], -1e-3 * np.outer(xi, qd), rtol=1e-13)



def _stepped(c, q, qd, qr, qdr, f):
    return c.step(q, qd, c.state_payload(qr, qdr), f)

def test_case1_is_pd_plus_model_gravity(master_arm):
    """Case 1 computes what Nuno's P+d with exact gravity computes; scale 0 drops G."""
    q, qd, qr = np.array([0.3, 0.5]), np.array([0.2, -0.1]), np.array([0.1, 0.4])
    a = _stepped(Case1Controller(master_arm), q, qd, qr, qd, np.zeros(2))
    b = _stepped(NunoController(master_arm), q, qd, qr, qd, np.zeros(2))
    np.testing.assert_array_equal(a, b)
    c = Case1Controller(master_arm, Case1Gains(gravity_model_scale=0.0))
    np.testing.assert_allclose(c.step(q, qd, c.state_payload(qr, qd), np.zeros(2)), -10 * qd - 5 * (q - qr))


@pytest.mark.parametrize('name', ['case1', 'case2', 'case3'])
def test_case_runs_bounded_and_fused_equals_stepwise(name):
    """Each case runs the paper scenario bounded, and the fused kernel equals the objects."""
    scn = load_scenario('paper', [f'controller.name={name}', 'duration_s=3'])
    a, b = simulate(scn), simulate_stepwise(scn)
    np.testing.assert_array_equal(a.q_m, b.q_m)
    np.testing.assert_array_equal(a.tau_s, b.tau_s)
    np.testing.assert_array_equal(a.norms, b.norms)
    full = simulate(load_scenario('paper', [f'controller.name={name}']))
    assert np.all(np.isfinite(full.q_m)) and np.abs(full.q_m - full.q_s).max() < 1.0
