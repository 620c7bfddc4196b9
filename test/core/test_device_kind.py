"""The arm kind ``device`` (teleop_core/models/device.py): a catalogue device's handle as a
point mass on x, y, z prismatic joints. A scenario of two devices loads, builds into a setup of
that kind on the generic engine and simulates; the two handles synchronise under a joint-space
law; pushed out hard, the handle is held at the workspace by the end stops; the commanded force
never leaves the device's rating; measured positions are whole counts of the resolution."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from teleop_core.devices import DEVICES
from teleop_core.errors import ScenarioError
from teleop_core.models.device import DEVICE, DeviceArm
from teleop_core.models.kinds import ArmContext
from teleop_core.scenario import build, load_scenario
from teleop_core.simulation import SimResult, simulate, simulate_stepwise

#: two omega.3 handles (cylinder: diameter 0.16 m, height 0.11 m; 0.2 kg, 0.5 N s/m per axis;
#: peak 12 N) coupled by Nuno's P+d, P = 50 N/m, K = 5 N s/m, 10 ms each way; no spring at
#: either end, so only the law (and, when set, the operator's push) moves them
PAIR = textwrap.dedent('''\
    name: device_pair
    duration_s: 1.5
    master: {model: device, device: omega3, q0_rad: [0.03, 0.0, 0.0], qd0_rad_s: [0.0, 0.0, 0.0]}
    slave: {model: device, device: omega3, q0_rad: [-0.02, 0.01, 0.0],
            qd0_rad_s: [0.0, 0.0, 0.0]}
    operator:
      stiffness_n_per_m: 0.0
      damping_n_s_per_m: 0.0
      rest_point_m: [0.0, 0.0, 0.0]
      force: {amplitude_n: [0.0, 0.0, 0.0]}
    environment: {stiffness_n_per_m: 0.0, damping_n_s_per_m: 0.0, rest_point_m: [0.0, 0.0, 0.0]}
    delay:
      forward: {kind: constant, offset_s: 0.01}
      backward: {kind: constant, offset_s: 0.01}
    controller: {name: nuno, nuno: {damping: [5.0], stiffness: [50.0],
                                    gravity_compensation: false}}
    ''')
#: the operator pushes the master out of the workspace with 50 N in the x-y plane (the arm
#: feels -F: towards -x, -y), ramped in over 0.1 s and held: 4x the device's peak
PUSH = ['duration_s=1.0', 'operator.force.amplitude_n=[40.0, 30.0, 0.0]',
        'operator.force.t_rise_start_s=0.0', 'operator.force.t_rise_end_s=0.1',
        'operator.force.t_fall_start_s=5.0', 'operator.force.t_fall_end_s=6.0']
RADIUS = 0.08       # omega.3 workspace radius [m]
STOP_K = 2.0e4      # its end stops' stiffness [N/m]
PEAK = 12.0         # its peak force [N]


@pytest.fixture(scope='module')
def pair_file(tmp_path_factory):
    path = tmp_path_factory.mktemp('device') / 'pair.yaml'
    path.write_text(PAIR)
    return path


@pytest.fixture(scope='module')
def free(pair_file) -> SimResult:
    return simulate(load_scenario(pair_file))


@pytest.fixture(scope='module')
def pushed(pair_file) -> SimResult:
    return simulate(load_scenario(pair_file, PUSH))


def test_a_scenario_of_two_devices_loads_and_builds_into_the_device_kind(pair_file):
    """master.model and slave.model ``device``: the kind resolves the generic engine, three
    joints named by axis, the handle's frame, per-axis limits peak / sqrt(3), and the
    catalogue's numbers in the model."""
    setup = build(load_scenario(pair_file))
    assert setup.kind is DEVICE and setup.engine == 'generic'
    assert (setup.joint_count, setup.task_dim) == (3, 3)
    assert setup.master.joint_names == ('master_x', 'master_y', 'master_z')
    assert setup.slave.joint_names == ('slave_x', 'slave_y', 'slave_z')
    assert setup.master.tip_frame == 'master/handle'
    np.testing.assert_allclose(setup.master.torque_limits, [PEAK / math.sqrt(3)] * 3)
    arm = setup.master_arm
    assert isinstance(arm, DeviceArm) and arm.device == DEVICES['omega3']
    assert setup.master.state_bounds is None
    names = [name for name, _, _ in DEVICE.link_poses(arm, np.zeros(3))]
    assert names == ['base', 'handle']
    assert all(f'<link name="{n}">' in DEVICE.robot_description(arm, 'master') for n in names)


def test_the_monolithic_run_equals_the_node_objects_stepping(pair_file):
    """What test_arm_kinds checks of every kind on a built-in scenario, here on the pair (the
    kind ships no built-in scenario): the first 50 ms of simulate and simulate_stepwise agree
    to rounding, on the generic engine."""
    scn = load_scenario(pair_file, ['duration_s=0.05'])
    a, b = simulate(scn), simulate_stepwise(scn)
    assert a.extra.get('engine') == 'generic'
    assert np.abs(a.q_m - b.q_m).max() <= 1e-12 and np.abs(a.q_s - b.q_s).max() <= 1e-12


def test_the_model_is_a_damped_point_mass_without_gravity():
    """M = diag(m), C = 0, G = 0 whatever g, J = I, fk = q; inside the workspace
    qdd = (tau_net - b qd) / m; the regressor is a zero column."""
    arm = DEVICE.make_arm(_side_cfg(['master.device=touch']), _ctx())
    q, qd, tau = np.array([0.01, -0.02, 0.005]), np.array([0.1, 0.2, -0.3]), np.array([1., 2, 3])
    np.testing.assert_allclose(arm.inertia(q), np.diag([0.045] * 3))
    assert not arm.coriolis(q, qd).any() and not arm.gravity_torque(q).any()
    np.testing.assert_allclose(arm.fk(q), q)
    np.testing.assert_allclose(arm.jacobian(q), np.eye(3))
    np.testing.assert_allclose(arm.jtf(q, tau), tau)
    # qdd_x = (1 - 0.2 x 0.1) / 0.045 = 21.777... m/s^2
    np.testing.assert_allclose(arm.acceleration(q, qd, tau), (tau - 0.2 * qd) / 0.045)
    assert arm.gravity_regressor(q).shape == (3, 1) and not arm.gravity_regressor(q).any()


def test_the_end_stops_push_inward_outside_the_workspace_only():
    """Zero inside; 1 mm beyond the omega.3's radius, at rest: -k d n = 20 N inward, in the
    model's acceleration."""
    arm = DeviceArm(DEVICES['omega3'])
    zero = np.zeros(3)
    assert not arm.stop_force([0.07, 0.0, 0.0], zero).any()
    np.testing.assert_allclose(arm.stop_force([RADIUS + 1e-3, 0.0, 0.0], zero),
                               [-STOP_K * 1e-3, 0.0, 0.0], rtol=1e-9)
    np.testing.assert_allclose(arm.acceleration([RADIUS + 1e-3, 0.0, 0.0], zero, zero),
                               [-STOP_K * 1e-3 / 0.2, 0.0, 0.0], rtol=1e-9)


def test_the_two_handles_synchronise(free):
    """From 5 cm apart, with nothing else acting, Nuno's P+d brings the handles together
    (error below 0.1 mm after 1.5 s) at their mean position (the law is symmetric, the two
    handles equal)."""
    e = np.abs(free.q_m - free.q_s)
    np.testing.assert_allclose(e[0], [0.05, 0.01, 0.0], atol=1e-12)
    assert e[-1].max() < 1e-4
    np.testing.assert_allclose(free.q_m[-1], [0.005, 0.005, 0.0], atol=1e-4)
    assert np.all(np.isfinite(free.q_m)) and np.all(np.isfinite(free.q_s))


def test_pushed_out_the_handle_is_held_at_the_workspace(pushed):
    """50 N outwards (4x the peak the motors can resist): without the stops the 0.2 kg handle
    would be metres away in 1 s; with them it goes no deeper than 1 cm beyond the boundary on
    impact and settles at the static deflection, the stop's force balancing the push."""
    r = np.linalg.norm(pushed.q_m[:, :2], axis=1)
    assert r.max() > RADIUS  # it did reach the stop
    assert r.max() < RADIUS + 0.01
    push = float(np.linalg.norm(pushed.f_h[-1]))
    np.testing.assert_allclose(push, 50.0)
    # at rest: k d = push - the law's (saturated) pull back, which is at most the peak
    depth = r[-1] - RADIUS
    assert (push - PEAK) / STOP_K <= depth <= push / STOP_K
    arm = DeviceArm(DEVICES['omega3'])
    stop = arm.stop_force(pushed.q_m[-1], pushed.qd_m[-1])
    assert float(stop @ pushed.q_m[-1]) < 0.0  # inward
    np.testing.assert_allclose(np.linalg.norm(pushed.qd_m[-1]), 0.0, atol=1e-3)
    assert np.all(np.abs(pushed.q_m[:, 2]) <= 0.055)  # the cylinder's half height


def test_the_commanded_force_stays_within_the_device_rating(pushed):
    """The laws saturate (the push drives the coupling error far), each axis at
    peak / sqrt(3), so the force's magnitude never exceeds the 12 N peak; the model's own
    limiter is Euclidean (direction kept)."""
    assert pushed.saturations[0] > 0
    for tau in (pushed.tau_m, pushed.tau_s):
        assert np.abs(tau).max() <= PEAK / math.sqrt(3) + 1e-12
        assert np.linalg.norm(tau, axis=1).max() <= PEAK + 1e-12
    arm = DeviceArm(DEVICES['omega3'])
    out = arm.saturate([30.0, 40.0, 0.0])  # |F| = 50 N -> 12 N along (0.6, 0.8, 0)
    np.testing.assert_allclose(out, [7.2, 9.6, 0.0])
    np.testing.assert_allclose(arm.saturate([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])


def test_measured_positions_are_whole_counts_of_the_resolution(free, pushed):
    """The position the encoders report is a multiple of the resolution (omega.3: 10 um),
    within half a count of the true one; an override changes the count."""
    arm = DeviceArm(DEVICES['omega3'])
    res = arm.resolution_m
    for q in np.vstack([free.q_m, pushed.q_m, pushed.q_s]):
        x = arm.measured(q)
        np.testing.assert_allclose(x / res, np.round(x / res), atol=1e-6)
        assert np.abs(x - q).max() <= res / 2 + 1e-15
    coarse = DEVICE.make_arm(_side_cfg(['master.device_resolution_m=[1e-3]']), _ctx())
    np.testing.assert_allclose(coarse.measured([0.0123, -0.0456, 0.0]), [0.012, -0.046, 0.0])


def test_the_overrides_and_the_checks_name_their_key():
    """Mass, damping, peak and resolution override the catalogue; a start outside the
    workspace, a per-axis limit above the peak, friction keys a device does not have, a
    2-axis device with a 3-axis initial state and an engine the kind does not list are errors
    naming the key."""
    arm = DEVICE.make_arm(_side_cfg(['master.device_mass_kg=[0.5]',
                                     'master.device_damping_n_s_m=[1, 2, 3]',
                                     'master.device_force_peak_n=6.0']), _ctx())
    np.testing.assert_allclose(arm.mass, [0.5] * 3)
    np.testing.assert_allclose(arm.damping, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(DEVICE.torque_limits(arm, 100.0), [6.0 / math.sqrt(3)] * 3)
    cases = [('master.q0_rad=[0.2, 0.0, 0.0]', r'master\.q0_rad: .*inside the omega3'),
             ('master.torque_limit_nm=[20, 20, 20]', r'master\.torque_limit_nm: .*<= the peak'),
             ('master.viscous_friction=[1.0]', r'master\.viscous_friction: .*device_damping'),
             ('master.device=planar2', r'master\.q0_rad: got \[0\.0, 0\.0, 0\.0\], expected a list '
              r'of 2 numbers'),
             ('master.device_mass_kg=[1, 2]', r'master\.device_mass_kg: .*one per axis'),
             ('plant.engine=builtin', r'plant\.engine: .*generic for device arms')]
    for override, match in cases:
        with pytest.raises(ScenarioError, match=match):
            build(load_scenario('paper', _pair_overrides() + [override]))


def _pair_overrides() -> list[str]:
    """The paper scenario turned into a pair of omega.3 handles at rest inside."""
    out = []
    for side in ('master', 'slave'):
        out += [f'{side}.model=device', f'{side}.device=omega3', f'{side}.q0_rad=[0, 0, 0]',
                f'{side}.qd0_rad_s=[0, 0, 0]']
    return out + [f'{k}=[0, 0, 0]' for k in ('operator.rest_point_m',
                                            'operator.force.amplitude_n',
                                            'environment.rest_point_m')]


def _side_cfg(overrides: list[str]):
    return load_scenario('paper', _pair_overrides() + overrides).master


def _ctx() -> ArmContext:
    return ArmContext('master', 9.81)
