"""The stiff wall of the built-in model: a unilateral spring-damper at a plane in task space,
and the planar `wall` scenario."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.engines.builtin import _k_force
from teleop_core.forces import SpringDamper
from teleop_core.models.planar import paper_slave
from teleop_core.scenario import build, load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

K, B = 2000.0, 20.0


def _force(x_target: float, xdot: float) -> np.ndarray:
    """The arm's force on a wall at x = 0.5 (normal -x) with the end point at x_target."""
    arm = paper_slave()
    # q with the end point at (x_target, y): link 1 vertical, link 2 at the angle that gives x
    q = np.array([np.pi / 2, np.arccos(x_target) - np.pi / 2])
    jac = arm.jacobian(q)
    qd = np.linalg.lstsq(jac, np.array([xdot, 0.0]), rcond=None)[0]
    env = SpringDamper(0.0, 0.0, (0.0, 0.0), wall=(K, B, (0.5, 0.0), (-2.0, 0.0)))
    return _k_force(arm.lengths, q, qd, env.b, env.k, env.x0, env.wall, np.zeros(2))


def test_the_wall_pushes_back_by_depth_and_rate():
    np.testing.assert_allclose(_force(0.45, 0.0), 0.0)             # in front of it: nothing
    np.testing.assert_allclose(_force(0.51, 0.0), [K * 0.01, 0.0])  # 1 cm in: k d (the arm
    np.testing.assert_allclose(_force(0.51, 0.2), [K * 0.01 + B * 0.2, 0.0])  # pushes +x)


def test_the_wall_never_pulls():
    """Leaving fast from a shallow depth, k d - b v < 0: no force, not a pull."""
    np.testing.assert_allclose(_force(0.501, -1.0), 0.0)


@pytest.fixture(scope='module')
def wall_run():
    scn = load_scenario('wall')
    return scn, simulate(scn)


def test_the_slave_is_driven_into_the_wall_and_pushes(wall_run):
    scn, res = wall_run
    x = np.array([build(scn).slave_arm.fk(q) for q in res.q_s])
    assert np.all(res.f_e[res.t < 2.5] == 0.0)
    contact = res.f_e[:, 0] > 0.0
    assert contact.any()
    first = res.t[contact][0]
    assert 2.5 < first < 3.5
    # the depth is what the force needs: |F| / k, within a millimetre
    depth = x[:, 0] - 0.5
    late = res.t > first + 1.0
    np.testing.assert_allclose(depth[late], res.f_e[late, 0] / K, atol=1e-3)
    assert depth.max() < 0.005
    assert res.f_e[:, 1].max() == 0.0 and res.f_e[:, 0].min() >= 0.0


def test_the_fused_kernel_and_the_node_objects_agree_to_the_bit(wall_run):
    scn, res = wall_run
    ref = simulate_stepwise(load_scenario('wall', ['duration_s=4']))
    np.testing.assert_array_equal(res.q_s[:4001], ref.q_s)
    np.testing.assert_array_equal(res.f_e[:4001], ref.f_e)
