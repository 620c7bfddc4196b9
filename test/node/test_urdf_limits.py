"""A URDF arm's limits are the defaults of the safety limits: the input guard rejects joint
states outside the URDF's position limits (plus a margin) or faster than a factor times its
velocity limits; planar arms keep the scalar bounds."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.node import Node

from helpers import localhost_context
from teleop_core.scenario import load_scenario
from teleop_ros.conversions import make_joint_state
from teleop_ros.validation import InputGuard, joint_bounds

NAMES = [f'panda_joint{i}' for i in range(1, 8)]
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope='module')
def guard():
    with localhost_context(96) as ctx:  # nothing is spun; a domain no other test takes
        node = Node('guard_test', context=ctx)
        yield InputGuard(node, load_scenario('panda'))
        node.destroy_node()


def _state(q, qd):
    return make_joint_state(NAMES, 1.0, q, qd)


def test_bounds_come_from_the_urdf():
    lo, hi, vmax = joint_bounds(load_scenario('panda'), 'master')
    assert lo[3] == pytest.approx(-3.0718 - 0.05) and hi[3] == pytest.approx(-0.0698 + 0.05)
    np.testing.assert_allclose(vmax, 2 * np.array([2.175] * 4 + [2.61] * 3))
    assert joint_bounds(load_scenario('paper'), 'master') is None


@pytest.mark.parametrize('joint, q, qd, ok', [
    (None, 0.0, 0.0, True),              # the ready pose
    (3, -3.10, 0.0, True),               # joint 4 inside the margin beyond its limit
    (3, -3.15, 0.0, False),              # further out
    (1, 1.80, 0.0, True),
    (1, 1.82, 0.0, False),               # joint 2's limit 1.7628 + 0.05
    (0, 0.0, 4.3, True),                 # under twice 2.175 rad/s
    (0, 0.0, -4.4, False),
])
def test_states_outside_the_urdf_limits_are_rejected(guard, joint, q, qd, ok):
    pos, vel = READY.copy(), np.zeros(7)
    if joint is not None:
        pos[joint], vel[joint] = (q if q else pos[joint]), qd
    before = guard.rejected[('/master/joint_states', 'out_of_limits')]
    got = guard.joint_values('/master/joint_states', _state(pos, vel), NAMES, 'master')
    assert (got is not None) == ok
    after = guard.rejected[('/master/joint_states', 'out_of_limits')]
    assert after - before == (0 if ok else 1)
    # without the side (the old call) only the scalar bounds apply: accepted
    assert guard.joint_values('/x', _state(pos, vel), NAMES) is not None
