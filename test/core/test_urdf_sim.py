"""URDF arms in the simulation: the paper's arms as URDFs on the pinocchio engine give the
built-in run; the shipped robot scenarios run within their URDF limits."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.errors import ScenarioError
from teleop_core.scenario import build, load_scenario, torque_limits
from teleop_core.simulation import simulate
from urdf_fixtures import write_point_mass_chain


def paper_as_urdf(tmp_path, extra=()):
    pm = write_point_mass_chain(tmp_path / 'master.urdf', (4.0, 0.5), (1.0, 1.0))
    ps = write_point_mass_chain(tmp_path / 'slave.urdf', (3.4, 0.25), (1.0, 1.0))
    # the planar y is the URDF's z: forces and rest points gain a zero y
    return ['master.model=urdf', f'master.urdf={pm}', 'master.tip_frame=tip',
            'slave.model=urdf', f'slave.urdf={ps}', 'slave.tip_frame=tip',
            'operator.rest_point_m=[0.707, 0, 1.707]', 'operator.force.amplitude_n=[1, 0, 1]',
            'environment.rest_point_m=[0.5, 0, 0.866]', *extra]


def test_paper_run_on_urdf_arms_equals_the_builtin_model(tmp_path):
    """20 s of the paper scenario: the point-mass URDFs through Pinocchio (ABA, the same RK4
    and zero-order hold) and the built-in compiled model agree to 1e-6 rad (measured: 1e-15)."""
    ref = simulate(load_scenario('paper'))
    res = simulate(load_scenario('paper', paper_as_urdf(tmp_path)))
    assert res.extra['engine'] == 'pinocchio' and 'compile_s' in ref.extra
    for a, b in ((res.q_m, ref.q_m), (res.q_s, ref.q_s)):
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= 1e-6
    np.testing.assert_allclose(res.tau_m, ref.tau_m, atol=1e-6)
    np.testing.assert_allclose(res.f_h[:, [0, 2]], ref.f_h, atol=1e-9)
    np.testing.assert_allclose(res.f_h[:, 1], 0.0, atol=1e-12)


def test_other_laws_on_urdf_arms_equal_the_builtin_model(tmp_path):
    for law in ('nuno', 'case1'):
        ref = simulate(load_scenario('paper', ['duration_s=3', f'controller.name={law}']))
        res = simulate(load_scenario('paper', paper_as_urdf(
            tmp_path, ['duration_s=3', f'controller.name={law}'])))
        assert np.abs(res.q_m - ref.q_m).max() <= 1e-6
        assert np.abs(res.q_s - ref.q_s).max() <= 1e-6


@pytest.mark.parametrize('name, n', [('panda', 7), ('ur5', 6)])
def test_shipped_robot_scenarios_run_within_their_limits(name, n):
    scn = load_scenario(name)  # 20 s
    setup = build(scn)
    limits = setup.master_arm.limits.effort
    assert torque_limits(scn, 'master') == tuple(limits)  # the URDF's effort limits
    res = simulate(scn)
    assert res.q_m.shape == (20001, n) and res.f_h.shape == (20001, 3)
    assert np.all(np.isfinite(res.q_m)) and np.all(np.isfinite(res.q_s))
    assert np.all(np.abs(res.tau_m) <= limits + 1e-12)
    assert np.all(np.abs(res.tau_s) <= limits + 1e-12)
    # the end stops hold every joint within the URDF's position limits (1 cm of a radian)
    lim = setup.master_arm.limits
    for q in (res.q_m, res.q_s):
        assert np.all(q >= lim.position_lo - 0.01) and np.all(q <= lim.position_hi + 0.01)
    # the slave follows: after 20 s the joint error is a fraction of its initial value
    e0 = np.abs(res.q_m[0] - res.q_s[0]).max()
    assert np.abs(res.q_m[-1] - res.q_s[-1]).max() < 0.25 * e0


def test_master_and_slave_may_be_different_robots_with_as_many_joints():
    scn = load_scenario('ur5', ['slave.urdf=ur3', 'duration_s=0.5'])
    res = simulate(scn)
    assert np.all(np.isfinite(res.q_s))


def test_a_planar_master_with_a_urdf_slave_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match='slave.model'):
        load_scenario('paper', ['slave.model=urdf', 'slave.urdf=two_dof'])


@pytest.mark.parametrize('name', ['panda', 'panda_wall'])
def test_the_fast_loop_equals_the_node_objects_to_the_bit(name):
    """simulate (delay choices and the operator's force computed up front) and
    simulate_stepwise (the DelayLine and Plant objects the nodes use) give the same run."""
    from teleop_core.simulation import simulate_stepwise
    scn = load_scenario(name, ['duration_s=1.5'])
    a, b = simulate(scn), simulate_stepwise(scn)
    for f in ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s', 'f_h', 'f_e', 'norms'):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    np.testing.assert_array_equal(np.maximum(a.idx_f, 0), np.maximum(b.idx_f, 0))


def test_an_arm_with_continuous_joints_runs_on_both_urdf_engines():
    """The Kinova's URDF has continuous joints (Pinocchio stores cos, sin): the state is an
    angle per joint all the same, and the two engines agree in free motion."""
    q0 = '[0.0, 2.9, 1.3, -2.1, 1.4, 0.0]'
    base = ['master.urdf=kinova', 'slave.urdf=kinova', f'master.q0_rad={q0}',
            'slave.q0_rad=[0.1, 2.8, 1.3, -2.0, 1.4, 0.1]', 'master.qd0_rad_s=[0, 0, 0, 0, 0, 0]',
            'slave.qd0_rad_s=[0, 0, 0, 0, 0, 0]', 'master.joints=[]', 'slave.joints=[]',
            "master.tip_frame=''", "slave.tip_frame=''", 'controller.name=nuno', 'duration_s=1',
            'master.viscous_friction=[0]', 'master.coulomb_friction=[0]',
            'slave.viscous_friction=[0]', 'slave.coulomb_friction=[0]',
            'operator.stiffness_n_per_m=0', 'operator.damping_n_s_per_m=0',
            'operator.force.amplitude_n=[0, 0, 0]', 'environment.stiffness_n_per_m=0',
            'environment.damping_n_s_per_m=0']
    a = simulate(load_scenario('ur5', base + ['plant.engine=pinocchio']))
    b = simulate(load_scenario('ur5', base + ['plant.engine=mujoco',
                                              'plant.mujoco.integrator=RK4']))
    assert np.abs(a.q_s - a.q_s[0]).max() > 0.01
    np.testing.assert_allclose(a.q_s, b.q_s, atol=1e-9)
