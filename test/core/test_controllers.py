"""Control laws: law (7) and adaptive laws (10) by hand, kappa options, Nuno's P+d."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teleop_core.controllers import (KAPPA_MODES, NunoController, NunoGains, ProposedController,
                                     ProposedGains, make_controller)
from teleop_core.errors import ScenarioError
from teleop_core.rbf import RBFNetwork, diagonal_centers
from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate


def test_proposed_law_worked_by_hand(master_arm):
    """kappa = sign, zero estimates, F = 0; q = [.5, .2], q_r = [.3, .1], qd = [1, -2]:
    e = [.2, .1], e^T e = .05, tau = -0.1 [1, -1] .05 - 10 qd - 5 e = [-11.005, 19.505];
    then what = -dt qd = [-.001, .002] and What = -dt phi(x) qd^T."""
    c = ProposedController(master_arm, ProposedGains(kappa='sign'), control_period_s=1e-3)
    q, qr, qd = np.array([0.5, 0.2]), np.array([0.3, 0.1]), np.array([1.0, -2.0])
    tau = c.step(q, qd, c.state_payload(qr, np.zeros(2)), np.zeros(2))
    np.testing.assert_allclose(tau, [-11.005, 19.505], rtol=1e-14)
    est = c.estimates()
    np.testing.assert_allclose(est['w_hat'], [-0.001, 0.002], rtol=1e-14)
    phi = RBFNetwork(diagonal_centers(4, 7, 1.5), 1.0).phi(np.concatenate([q, qd]))
    np.testing.assert_allclose(est['W_hat'], -1e-3 * np.outer(phi, qd), rtol=1e-14)


def test_proposed_uses_estimates_and_force(master_arm):
    """With estimates set, tau gains What^T phi + what; with F, + J^T F (as printed)."""
    g = ProposedGains(kappa='sign', error_damping=0.0, damping=(0.0, 0.0), stiffness=(0.0, 0.0))
    c = ProposedController(master_arm, g)
    c.state[:] = np.arange(c.state.size) * 0.01
    q, qd = np.array([0.1, 0.2]), np.zeros(2)
    est = c.estimates()
    phi = RBFNetwork(diagonal_centers(4, 7, 1.5), 1.0).phi(np.concatenate([q, qd]))
    force = np.array([1.0, -2.0])
    tau = c.step(q, qd, c.state_payload(q, qd), force)
    expected = est['W_hat'].T @ phi + est['w_hat'] + master_arm.jacobian(q).T @ force
    np.testing.assert_allclose(tau, expected, rtol=1e-13)
    c2 = ProposedController(master_arm, ProposedGains(force_compensation='inverted',
                                                      damping=(0.0, 0.0)))
    tau2 = c2.step(q, qd, c2.state_payload(q, qd), force)
    np.testing.assert_allclose(tau2, -master_arm.jacobian(q).T @ force, rtol=1e-13)


@pytest.mark.parametrize('mode', KAPPA_MODES)
def test_kappa_term_only_dissipates(master_arm, mode):
    """For every kappa option the error-damping term's power qd^T (-K1 kappa e^T e) <= 0."""
    rng = np.random.default_rng(3)
    g = ProposedGains(kappa=mode, damping=(0.0, 0.0), stiffness=(0.0, 0.0), error_damping=1.0)
    for _ in range(200):
        c = ProposedController(master_arm, g)
        q, qr = rng.normal(size=2), rng.normal(size=2)
        qd = rng.normal(size=2) * rng.choice([1e-4, 1e-2, 1.0])
        qd[rng.integers(2)] *= rng.choice([0.0, 1.0])
        tau = c.step(q, qd, c.state_payload(qr, np.zeros(2)), np.zeros(2))
        # estimates are zero before the first step, so tau is the kappa term alone
        assert qd @ tau <= 1e-12


def test_kappa_paper_is_reciprocal(master_arm):
    """kappa 'paper': 1/qd_i, 0 where qd_i = 0 exactly (eq. 8)."""
    g = ProposedGains(kappa='paper', damping=(0.0, 0.0), stiffness=(0.0, 0.0),
                      error_damping=1.0)
    c = ProposedController(master_arm, g)
    tau = c.step([1.0, 0.0], [0.5, 0.0], c.state_payload([0.0, 0.0], [0.0, 0.0]), [0.0, 0.0])
    np.testing.assert_allclose(tau, [-1.0 / 0.5 * 1.0, 0.0])


def test_adaptive_leakage_decays_estimates(master_arm):
    """At rest the estimates decay as (1 - dt/K)^k: the leakage term of (10)."""
    c = ProposedController(master_arm, ProposedGains())
    c.state[:] = 1.0
    for _ in range(1000):
        c.step([0.2, 0.3], [0.0, 0.0], c.state_payload([0.2, 0.3], [0.0, 0.0]), [0.0, 0.0])
    np.testing.assert_allclose(c.state, (1 - 1e-3) ** 1000, rtol=1e-12)


def test_nuno_law_by_hand(master_arm):
    """tau = -K qd - P (q - q_r) + G(q)."""
    c = NunoController(master_arm, NunoGains())
    q, qd, qr = np.array([0.4, -0.2]), np.array([0.1, 0.3]), np.array([0.0, 0.1])
    tau = c.step(q, qd, c.state_payload(qr, np.zeros(2)), np.zeros(2))
    np.testing.assert_allclose(tau, -10 * qd - 5 * (q - qr) + master_arm.gravity_torque(q))
    c = NunoController(master_arm, NunoGains(gravity_compensation=False))
    np.testing.assert_allclose(c.step(q, qd, c.state_payload(qr, np.zeros(2)), np.zeros(2)),
                               -10 * qd - 5 * (q - qr))


def test_nuno_with_gravity_compensation_brings_arms_together():
    """Zero delay, zero forces, no Coulomb friction: P+d with exact gravity compensation
    brings both arms to rest at a common position."""
    scn = load_scenario('paper', [
        'controller.name=nuno', 'duration_s=30', 'delay.forward.kind=constant',
        'delay.forward.offset_s=0', 'delay.backward.kind=constant', 'delay.backward.offset_s=0',
        'operator.stiffness_n_per_m=0', 'operator.damping_n_s_per_m=0',
        'operator.force.amplitude_n=[0, 0]', 'environment.stiffness_n_per_m=0',
        'environment.damping_n_s_per_m=0', 'master.coulomb_friction=[0, 0]',
        'slave.coulomb_friction=[0, 0]'])
    r = simulate(scn)
    assert np.abs(r.q_m[-1] - r.q_s[-1]).max() < 1e-4
    assert np.abs(r.qd_m[-1]).max() < 1e-4 and np.abs(r.qd_s[-1]).max() < 1e-4
    assert np.abs(r.q_m[0] - r.q_s[0]).max() > 0.2


def test_torque_limit_enforced_and_counted(master_arm):
    """Torques are clipped to the per-joint limit and each clipped joint is counted."""
    c = NunoController(master_arm, NunoGains(gravity_compensation=False),
                       torque_limit_nm=[1.0, 50.0])
    tau = c.step([0.0, 0.0], [5.0, 0.0], c.state_payload([0.0, 0.0], [0.0, 0.0]), [0.0, 0.0])
    assert tau[0] == -1.0 and abs(tau[1]) < 50.0
    assert c.saturations == 1


def test_unknown_controller_named():
    with pytest.raises(ScenarioError, match="controller: got 'pd'"):
        make_controller('pd', None)


def test_gain_vector_length_checked(master_arm):
    with pytest.raises(ScenarioError, match='damping'):
        ProposedController(master_arm, ProposedGains(damping=(1.0, 2.0, 3.0)))


def test_estimate_norms(master_arm):
    c = ProposedController(master_arm, ProposedGains())
    c.state[:] = 0.0
    c.state[0] = 3.0
    c.state[-1] = 4.0
    assert c.estimate_norms() == (3.0, 4.0)
    assert math.isclose(NunoController(master_arm).estimate_norms()[0], 0.0)
