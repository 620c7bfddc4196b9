"""URDF arms through Pinocchio: the properties of eq. (1), the tip's kinematics, and the paper's
arm written as a URDF equal to the planar model."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.controllers import make_controller
from teleop_core.models.planar import ArmParams, PlanarArm, paper_master, paper_slave
from teleop_core.models.urdf import ROBOTS, UrdfArm, UrdfError, robot_path
from urdf_fixtures import point_mass_chain, write_point_mass_chain

RNG = np.random.default_rng(12)
ROBOT_CASES = ['panda', 'ur5', 'two_dof']


@pytest.fixture(scope='module', params=ROBOT_CASES)
def robot(request):
    return UrdfArm(request.param)


def _states(arm, count=25):
    lo = np.where(np.isfinite(arm.limits.position_lo), arm.limits.position_lo, -np.pi)
    hi = np.where(np.isfinite(arm.limits.position_hi), arm.limits.position_hi, np.pi)
    for _ in range(count):
        yield RNG.uniform(lo, hi), RNG.uniform(-2, 2, arm.n)


def test_property1_inertia_symmetric_positive_definite(robot):
    for q, _ in _states(robot):
        m = robot.inertia(q)
        np.testing.assert_array_equal(m, m.T)
        assert np.linalg.eigvalsh(m).min() > 0.0


def test_property2_mdot_minus_2c_is_skew(robot):
    """x^T (Mdot - 2C) x = 0 with Mdot = dM/dq . qdot by central differences."""
    h = 1e-6
    for q, qd in _states(robot):
        mdot = (robot.inertia(q + h * qd) - robot.inertia(q - h * qd)) / (2 * h)
        s = mdot - 2 * robot.coriolis(q, qd)
        scale = max(1.0, np.abs(mdot).max())
        np.testing.assert_allclose(s + s.T, 0.0, atol=1e-6 * scale)


def test_jacobian_is_the_derivative_of_the_tip_position(robot):
    h = 1e-7
    for q, _ in _states(robot, 10):
        fd = np.column_stack([(robot.fk(q + h * e) - robot.fk(q - h * e)) / (2 * h)
                              for e in np.eye(robot.n)])
        np.testing.assert_allclose(robot.jacobian(q), fd, atol=1e-7)


def test_gravity_is_the_regressor_times_the_parameters(robot):
    theta = robot.gravity_parameters()
    for q, _ in _states(robot, 10):
        np.testing.assert_allclose(robot.gravity_regressor(q) @ theta, robot.gravity_torque(q),
                                   atol=1e-10)


def test_acceleration_solves_the_equation_of_motion(robot):
    """M qddot + C qdot + G + f = tau_net for aba's qddot (friction from the scenario)."""
    arm = UrdfArm(robot.urdf_path.as_posix(), robot.joint_names, robot.tip,
                  viscous=[0.3] * robot.n, coulomb=[0.1] * robot.n)
    for q, qd in _states(arm, 10):
        tau = RNG.uniform(-5, 5, arm.n)
        qdd = arm.acceleration(q, qd, tau)
        lhs = (arm.inertia(q) @ qdd + arm.coriolis(q, qd) @ qd + arm.gravity_torque(q)
               + arm.friction(qd))
        np.testing.assert_allclose(lhs, tau, atol=1e-9)


def test_limits_come_from_the_urdf():
    panda = UrdfArm('panda')
    assert panda.joint_names == tuple(f'panda_joint{i}' for i in range(1, 8))
    np.testing.assert_array_equal(panda.limits.effort, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_array_equal(panda.limits.velocity, [2.175] * 4 + [2.61] * 3)
    assert panda.limits.position_hi[3] == pytest.approx(-0.0698)


@pytest.mark.parametrize('name', sorted(ROBOTS))
def test_every_shipped_robot_loads_from_disk(name):
    arm = UrdfArm(name)
    assert arm.n == len(ROBOTS[name].joints)
    q = np.zeros(arm.n)
    assert np.all(np.isfinite(arm.inertia(q))) and np.all(np.isfinite(arm.fk(q)))


@pytest.mark.parametrize('side, planar', [('master', paper_master), ('slave', paper_slave)])
def test_the_paper_arm_as_a_urdf_equals_the_planar_model(tmp_path, side, planar):
    """M, C, G, J, the tip and qddot to 1e-9 (the planar y is the URDF's z; the URDF's y row
    of J is zero). Point masses need no rotational inertia in Pinocchio."""
    pl = planar()
    path = write_point_mass_chain(tmp_path / f'{side}.urdf', pl.masses, pl.lengths)
    u = UrdfArm(str(path), tip='tip', viscous=pl.viscous, coulomb=pl.coulomb)
    for _ in range(50):
        q, qd = RNG.uniform(-np.pi, np.pi, 2), RNG.uniform(-3, 3, 2)
        np.testing.assert_allclose(u.inertia(q), pl.inertia(q), atol=1e-9)
        np.testing.assert_allclose(u.coriolis(q, qd), pl.coriolis(q, qd), atol=1e-9)
        np.testing.assert_allclose(u.gravity_torque(q), pl.gravity_torque(q), atol=1e-9)
        jac = u.jacobian(q)
        np.testing.assert_allclose(jac[[0, 2]], pl.jacobian(q), atol=1e-9)
        np.testing.assert_allclose(jac[1], 0.0, atol=1e-12)
        np.testing.assert_allclose(u.fk(q)[[0, 2]], pl.fk(q), atol=1e-9)
        tau = RNG.uniform(-20, 20, 2)
        np.testing.assert_allclose(u.acceleration(q, qd, tau), pl.acceleration(q, qd, tau),
                                   atol=1e-9)


@pytest.mark.parametrize('n', [3, 4])
def test_longer_point_mass_chains_equal_the_planar_model(tmp_path, n):
    pl = PlanarArm(ArmParams(tuple(RNG.uniform(0.3, 3, n)), tuple(RNG.uniform(0.3, 1.2, n))))
    u = UrdfArm(str(write_point_mass_chain(tmp_path / 'c.urdf', pl.masses, pl.lengths)), tip='tip')
    for _ in range(10):
        q, qd = RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-3, 3, n)
        np.testing.assert_allclose(u.inertia(q), pl.inertia(q), atol=1e-9)
        np.testing.assert_allclose(u.coriolis(q, qd), pl.coriolis(q, qd), atol=1e-9)
        np.testing.assert_allclose(u.gravity_torque(q), pl.gravity_torque(q), atol=1e-9)


@pytest.mark.parametrize('law', ['proposed', 'nuno', 'case1', 'case2'])
def test_a_law_on_the_urdf_arm_gives_the_planar_torque(tmp_path, law):
    """The same law on the two models of one arm: the same torque (F in the arm's plane).
    Case 2's parameters differ in form (per body: m, m c; planar: g l mu), so its estimates
    adapt differently: from the true parameters, the first torque agrees."""
    pl = paper_master()
    u = UrdfArm(str(write_point_mass_chain(tmp_path / 'm.urdf', pl.masses, pl.lengths)),
                tip='tip')
    gains = None
    if law == 'case2':
        from teleop_core.controllers import Case2Gains
        gains = Case2Gains(initial_fraction=1.0)
    a, b = make_controller(law, pl, gains), make_controller(law, u, gains)
    for _ in range(1 if law == 'case2' else 30):
        q, qd, qr, qdr = (RNG.uniform(-1, 1, 2) for _ in range(4))
        f = RNG.uniform(-10, 10, 2)
        np.testing.assert_allclose(b.step(q, qd, b.state_payload(qr, qdr), [f[0], 0.0, f[1]]),
                                   a.step(q, qd, a.state_payload(qr, qdr), f), atol=1e-9)


def test_panda_runs_each_law_on_seven_joints():
    from teleop_core.controllers import Case3Gains
    from teleop_core.errors import ScenarioError
    panda = UrdfArm('panda')
    q = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.9, 0.8])
    with pytest.raises(ScenarioError, match='controller.case3.membership_count: got 3, '
                       'expected at most 2 for 7 joints'):
        make_controller('case3', panda)  # 3^14 = 4.8 million rules
    for law, gains in (('proposed', None), ('nuno', None), ('case1', None), ('case2', None),
                       ('case3', Case3Gains(membership_count=2)),  # 2^14 = 16,384 rules
                       ('case3', Case3Gains(membership_count=1))):
        ctrl = make_controller(law, panda, gains, torque_limit_nm=panda.limits.effort)
        tau = ctrl.step(q, np.zeros(7), ctrl.state_payload(q, np.zeros(7)), np.array([1.0, 0.0, -2.0]))
        assert tau.shape == (7,) and np.all(np.isfinite(tau))
        assert np.all(np.abs(tau) <= panda.limits.effort)


@pytest.mark.parametrize('kwargs, what', [
    ({'urdf': '/nonexistent/arm.urdf'}, 'urdf'),
    ({'urdf': 'not_a_robot'}, 'robot'),
    ({'urdf': 'panda', 'joints': ['panda_joint1', 'elbow']}, 'joint'),
    ({'urdf': 'panda', 'tip': 'no_such_frame'}, 'tip frame'),
    ({'urdf': 'panda', 'joints': ['panda_joint2', 'panda_joint1']}, 'joints'),
    ({'urdf': 'panda', 'locked': {'panda_joint1': 0.1}}, 'locked joint'),
])
def test_bad_input_names_the_bad_thing(kwargs, what):
    with pytest.raises(UrdfError) as info:
        UrdfArm(**kwargs)
    assert info.value.what == what
    assert str(info.value).startswith(what)


def test_a_file_that_is_not_a_urdf(tmp_path):
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot name="x"><link name="a"/><joint name="j" type="revolute">')
    with pytest.raises(UrdfError, match='urdf'):
        UrdfArm(str(bad))


def test_robot_path_finds_the_wheels_files():
    path, entry = robot_path('ur5')
    assert path.is_file() and path.name == 'ur5_robot.urdf' and entry.tip == 'tool0'
    assert point_mass_chain((1.0,), (1.0,)).startswith('<?xml')
