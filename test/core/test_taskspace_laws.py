"""Task-space laws on heterogeneous pairs (a haptic device at the master, another arm at the
slave): the properties docs/taskspace.md claims, each checked from the time series, and each
with a case that shows the check can fail."""

from __future__ import annotations

import numpy as np
import pytest

import teleop_core.taskspace as ts
from teleop_core.errors import ScenarioError
from teleop_core.metrics import channel_energy
from teleop_core.scenario import build, load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

#: a wall in the planar slave's plane, 11 cm ahead of its initial tip (x = 0.24 m) along +x
WALL = ['environment.wall.enabled=true', 'environment.wall.point_m=[0.35, 0]',
        'environment.wall.normal=[-1, 0]', 'environment.wall.stiffness_n_per_m=2000',
        'environment.wall.damping_n_s_per_m=20']
#: the hand moves from the start, faster and further than the built-in scenario's
BUSY = ['operator.path.start_s=0', 'operator.path.amplitude_m=[0.06, 0.04]',
        'operator.path.frequency_hz=[0.7, 1.1]']
#: the paper's delays varying fast (d' up to 0.6 forward, 0.8 backward) with 20 % loss
VARYING = ['delay.semantics=packet', 'delay.packet.loss_probability=0.2',
           'delay.forward.frequencies_rad_s=[6]', 'delay.backward.frequencies_rad_s=[8]']
ZERO_DELAY = ['delay.forward.kind=constant', 'delay.backward.kind=constant',
              'delay.forward.offset_s=0', 'delay.backward.offset_s=0']


def _energy(r):
    d = r.extra['x_m'].shape[1]
    return channel_energy(r.extra['x_m'], r.extra['x_s'], r.aux_m[:, :d], r.aux_s[:, :d])


def test_wave_variables_stay_passive_on_a_device_arm_pair():
    """A planar device moving the planar arm into a wall, the delays varying fast with loss:
    the energy the two task ports put into the wave channel (computed from the held port
    forces and the tips' motion) never goes below -1e-8 J. The same metric sees a channel
    that generates energy: without the wave filter at zero delay the waves ring."""
    r = simulate(load_scenario('device_planar', ['controller.name=ts_wave', 'duration_s=6']
                               + WALL + BUSY + VARYING))
    assert np.count_nonzero(np.linalg.norm(r.f_e, axis=1) > 0) > 100  # it touched the wall
    assert _energy(r).min() >= -1e-8
    bad = simulate(load_scenario('device_planar', ['controller.name=ts_wave', 'duration_s=4',
                                                   'controller.ts_wave.wave_filter_hz=0']
                                 + WALL + BUSY + ZERO_DELAY))
    assert _energy(bad).min() < -1e-2


def test_tdpa_with_cartesian_ports_keeps_its_observed_energy_nonnegative():
    """The same pair and delays: at both Cartesian ports the observer's energy after the
    passivity controller acted is >= 0 at every step, and the controller did act; with the
    controller off the observer goes negative."""
    base = ['controller.name=ts_tdpa', 'duration_s=6'] + WALL + BUSY + VARYING
    r = simulate(load_scenario('device_planar', base))
    d = 2
    assert min(r.aux_m[:, d].min(), r.aux_s[:, d].min()) >= -1e-9
    assert r.aux_m[:, d + 1].sum() + r.aux_s[:, d + 1].sum() > 0.0  # it dissipated
    off = simulate(load_scenario('device_planar',
                                 base + ['controller.ts_tdpa.passivity_controller=false']))
    assert min(off.aux_m[:, d].min(), off.aux_s[:, d].min()) < -0.1


def _tip_speed_against_joint_speed(overrides):
    scn = load_scenario('device_panda', ['duration_s=1.0', 'operator.path.amplitude_m=[]',
                                         'taskspace.posture_rad=[0.3, -0.785, 0.5, -2.356, 0, '
                                         '1.571, 0.785]', 'taskspace.posture_stiffness_nm_rad=40',
                                         'delay.forward.kind=constant',
                                         'delay.backward.kind=constant'] + overrides)
    r = simulate(scn)
    arm = build(scn).slave_arm
    tip = max(np.linalg.norm(arm.jacobian(q) @ qd) for q, qd in zip(r.q_s[::20], r.qd_s[::20]))
    return tip, np.abs(r.qd_s).max(), r


def test_the_nullspace_posture_task_does_not_move_the_tip(monkeypatch):
    """The Panda's posture target differs from its start in joints 1 and 3: the posture task
    turns the arm through its self-motion while the tip nearly stays: the largest tip speed
    |J qdot| is under 0.1 m/s per rad/s of the fastest joint (what is left is the motion's own
    Coriolis coupling, which the task force then holds; at one instant the projected torque
    gives the tip no acceleration, test_taskspace.py). With the plain torque, not projected,
    the same task moves the tip at over 0.3 m/s per rad/s and over 50 times faster."""
    tip, joints, r = _tip_speed_against_joint_speed([])
    assert joints > 0.05  # the self-motion happened
    assert tip < 0.1 * joints, (tip, joints)
    monkeypatch.setattr(ts, 'k_torque_projector', lambda jac, mass, lam2: np.eye(jac.shape[1]))
    tip_plain, joints_plain, _ = _tip_speed_against_joint_speed([])
    assert tip_plain > 50 * tip and tip_plain > 0.3 * joints_plain


def test_the_device_never_exceeds_its_peak_force():
    """The Touch (3.3 N peak) against stiff task gains: its force is limited in norm, so the
    limiter acted and no period's force is above the peak."""
    scn = load_scenario('device_ur5', ['duration_s=1.0', 'mapping.force_scale=1.0',
                                       'operator.path.start_s=0',
                                       'controller.ts_pd.stiffness=[2000]'])
    r = simulate(scn)
    peak = build(scn).master_arm.peak_n
    assert r.saturations[0] > 0
    assert np.linalg.norm(r.tau_m, axis=1).max() <= peak * (1 + 1e-12)


def test_a_workspace_end_stop_is_a_contact_not_a_crash():
    """The hand pulls the planar device's handle 10 cm past its workspace's x bound (10 cm):
    the run ends normally, the handle stops within 2 cm of the bound (the stop's spring pushes
    it back) and the robot's command stays finite."""
    scn = load_scenario('device_planar', ['duration_s=3', 'operator.path.start_s=0',
                                          'operator.path.amplitude_m=[0.2, 0.0]',
                                          'operator.path.frequency_hz=[0.25]'])
    r = simulate(scn)
    half = build(scn).master_arm.device.workspace.dims_m[0] / 2.0
    assert r.q_m[:, 0].max() > half  # it reached the stop
    assert r.q_m[:, 0].max() < half + 0.02
    assert np.all(np.isfinite(r.extra['x_m'])) and np.all(np.isfinite(r.tau_s))


def test_the_clutch_releases_holds_and_takes_up_again_without_a_jump():
    """Released from 1 s to 2 s while the hand keeps moving the device: the command holds
    and the device gets no force; re-engaged, the command goes on from where it held (its
    largest step is a moving device's, not a jump), and then follows the device again."""
    scn = load_scenario('device_planar', ['duration_s=3', 'operator.path.start_s=0',
                                          'mapping.clutch_released_s=[1.0, 2.0]'])
    r = simulate(scn)
    x = r.extra['x_m']
    k1, k2 = 1000, 2000
    held = x[k1 + 1:k2]
    assert np.abs(held - held[0]).max() == 0.0
    assert np.abs(r.tau_m[k1 + 1:k2]).max() == 0.0
    moved = np.abs(r.q_m[k2] - r.q_m[k1]).max()
    assert moved > 0.005  # the device moved while released
    steps = np.linalg.norm(np.diff(x, axis=0), axis=1)
    scale = scn.mapping.position_scale
    speed = np.linalg.norm(np.diff(r.q_m, axis=0), axis=1).max() * scale
    assert steps[k2 - 2:k2 + 2].max() <= 1.5 * speed  # no jump at the take-up
    assert np.abs(x[-1] - x[k2]).max() > 0.001  # it follows again


def test_the_clutch_check_sees_a_jump():
    """Without the new offset at the take-up (the old map) the command jumps by the device's
    travel while released: the step the previous test bounds is much larger."""
    scn = load_scenario('device_planar', ['duration_s=2.2', 'operator.path.start_s=0',
                                          'mapping.clutch_released_s=[1.0, 2.0]'])
    orig = ts.Clutch.update

    def no_reindex(self, x_dev, engaged):  # holds while released, keeps the old offset
        self.engaged = bool(engaged)
        if self.engaged:
            self._target = self.mapping.to_robot(x_dev, self.offset)
        return self._target.copy()

    setup_run = simulate(scn)
    ts.Clutch.update = no_reindex
    try:
        jumped = simulate(scn)
    finally:
        ts.Clutch.update = orig
    def worst(r):
        return np.linalg.norm(np.diff(r.extra['x_m'], axis=0), axis=1)[1995:2005].max()
    assert worst(jumped) > 10 * worst(setup_run)


def test_monolithic_and_stepwise_agree_on_a_device_panda_pair():
    """0.2 s of device -> Panda: the delays chosen up front and the relays' delay lines give
    the same run, to the bit."""
    scn = load_scenario('device_panda', ['duration_s=0.2', 'operator.path.start_s=0'])
    a, b = simulate(scn), simulate_stepwise(scn)
    for name in ('q_m', 'q_s', 'tau_m', 'tau_s'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.q_m.shape[1] == 3 and a.q_s.shape[1] == 7


@pytest.mark.parametrize('override, match', [
    ('controller.name=nuno', r'slave\.joints: .*as many joints as the master \(3; a pair of '
                             r'different arms needs a task-space law'),
    ('controller.ts_pd.stiffness=[1, 2]', r'controller\.ts_pd\.stiffness: got \[1\.0, 2\.0\], '
                                          r'expected a list of 3 numbers \(one per task axis\)'),
    ('mapping.clutch_released_s=[2, 1]', r'mapping\.clutch_released_s: .*pairs of times'),
    ('mapping.offset_m=[0, 0]', r'mapping\.offset_m: .*3 numbers'),
    ('taskspace.posture_rad=[0, 0]', r'taskspace\.posture_rad: .*7 numbers'),
    ('operator.path.amplitude_m=[0.01, 0.01]', r'operator\.path\.amplitude_m: .*3 numbers'),
])
def test_bad_task_space_keys_are_named(override, match):
    with pytest.raises(ScenarioError, match=match):
        build(load_scenario('device_panda', [override]))


def test_the_map_puts_the_device_centre_on_the_slave_tip():
    """With an empty offset the device's initial handle maps onto the slave's initial tip: the
    run starts without a jump (the first command is the slave's tip, to rounding)."""
    scn = load_scenario('device_panda', ['duration_s=0.01'])
    r = simulate(scn)
    np.testing.assert_allclose(r.extra['x_m'][0], r.extra['x_s'][0], atol=1e-12)
    np.testing.assert_allclose(r.tau_m[0], 0.0, atol=1e-9)


def test_teleop_sim_writes_the_task_space_results(tmp_path, capsys):
    """teleop-sim on a device -> arm scenario: the task metrics (tip errors in m, the channel
    energy, the device's peak force), a time series with each side's own joints and both
    tips, and the task-space figures."""
    import json
    from teleop_apps.cli import sim_main
    from teleop_apps.taskreport import task_columns
    rc = sim_main(['--scenario', 'device_planar', '--set', 'duration_s=0.5',
                   '--set', 'operator.path.start_s=0', '--out', str(tmp_path), '--quiet'])
    assert rc == 0
    printed = capsys.readouterr().out
    assert 'tip error RMS [m]' in printed and 'master force peak [N]' in printed
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert 0.0 < m['ee_error_max_m'] < 0.05 and m['channel_energy_min_j'] is not None
    assert m['device_force_peak_n'] > 0.0
    header = (tmp_path / 'timeseries.csv').read_text().splitlines()[0].split(',')
    assert header == task_columns(2, 2, 2) and 'x_s_y_m' in header
    for name in ('paths', 'error', 'forces', 'energy'):
        assert (tmp_path / f'taskspace_{name}.png').stat().st_size > 10_000


def test_a_mujoco_wall_is_the_metrics_wall_too():
    """On MuJoCo the contact is the engine's, so the environment's spring has no wall; the task
    metrics take the scenario's (for the perceived stiffness) instead of none."""
    from teleop_apps.taskreport import metrics_wall
    setup = build(load_scenario('device_panda_wall'))
    assert setup.environment.wall[0] == 0.0
    np.testing.assert_array_equal(metrics_wall(setup),
                                  [5000.0, 50.0, 0.347, 0.0, 0.0, -1.0, 0.0, 0.0])
    assert metrics_wall(build(load_scenario('device_panda'))) is None
