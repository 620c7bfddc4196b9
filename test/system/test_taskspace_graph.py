"""Task-space pairs on the ROS graph: a haptic device (3 prismatic axes) at the master and a
7-joint Panda or a 6-joint UR5 at the slave, coupled by a task-space law, so the two sides'
joint counts, kinds and engines differ. In lock-step the graph computes what the monolithic
simulation computes, and the channel carries the task-space payload (the tips in the slave's
base frame), not joint states. plant_sim publishes both tips (ee_pose, ee_twist) in task-space
runs only, and the recorder records them per step."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import yaml

from helpers import bag_series, exe
from teleop_bag.analyze import analyze_bag
from teleop_bag.annotate import SIDE_OFFSET_M
from teleop_bag.reader import BagReader
from teleop_bringup.inprocess import run_graph
from teleop_core.scenario import build, load_scenario, scenario_dict
from teleop_core.simulation import simulate

LAUNCH = exe('teleop_bringup', 'teleop-launch')
FIELDS = ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s', 'f_h', 'f_e')
#: the hand on its path from the start (the scenarios start it at 1 s): the tips move within a
#: short run
MOVING = ['operator.path.start_s=0']
#: the per-step topics of a task-space lock-step run (every task law sends its payload)
PER_STEP = [f'/{s}/{t}' for s in ('master', 'slave')
            for t in ('joint_states', 'wrench', 'effort_command', 'lockstep_input')] + \
    [f'/channel/{t}' for t in ('from_master', 'from_slave', 'to_master/joint_states',
                               'to_slave/joint_states', 'delays/to_master', 'delays/to_slave')]
#: plant_sim's tips, per step in a task-space run only
TIPS = [f'/{s}/{t}' for s in ('master', 'slave') for t in ('ee_pose', 'ee_twist')]
PER_STEP += TIPS


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _assert_tips_are_the_recorded_states(reader, setup, frames):
    """Each side's ee_pose and ee_twist: one per joint state, stamped as it, in the side's
    base frame ``frames[side]`` (a link of the side's robot description where the bag has
    one), equal to 1e-9 to the tip of the recorded joint state: link_poses' last link (and
    the arm's fk; the device's handle is its q), J qdot, and the spatial Jacobian's angular
    rows times qdot (URDF arms; zeros for the device)."""
    for side in ('master', 'slave'):
        s = setup.side(side)
        arm, kind = s.arm, s.kind or setup.kind
        states = {_stamp_ns(m): (np.array(m.position), np.array(m.velocity))
                  for _, m in bag_series(reader, f'/{side}/joint_states')}
        poses = {_stamp_ns(m): m for _, m in bag_series(reader, f'/{side}/ee_pose')}
        twists = {_stamp_ns(m): m for _, m in bag_series(reader, f'/{side}/ee_twist')}
        assert len(states) == len(poses) == len(twists) and set(poses) == set(twists) == \
            set(states)
        assert {m.header.frame_id for m in (*poses.values(), *twists.values())} == \
            {frames[side]}
        urdf = [m.data for _, m in bag_series(reader, f'/{side}/robot_description')]
        if urdf:  # plant_sim's, its links named <side>/<link> as the tips' frame is
            assert f'link name="{frames[side]}"' in urdf[0]
        got, want = [], []
        for stamp, (q, qd) in states.items():
            links = kind.link_poses(arm, q)
            assert f'{side}/{links[0][0]}' == frames[side]
            _, p, quat = links[-1]
            np.testing.assert_allclose(p, arm.fk(q), rtol=0, atol=1e-12)
            lin = arm.jacobian(q) @ qd
            ang = (arm.spatial_jacobian(q)[3:] @ qd if hasattr(arm, 'spatial_jacobian')
                   else np.zeros(3))
            pose, twist = poses[stamp].pose, twists[stamp].twist
            got.append([pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
                        pose.orientation.y, pose.orientation.z, pose.orientation.w,
                        twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x,
                        twist.angular.y, twist.angular.z])
            want.append([*p, *quat, *lin, *ang])
        got, want = np.array(got), np.array(want)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        # the tips moved (the slave's only a little yet: it follows 0.2-0.4 s late)
        assert np.ptp(got[:, :3], axis=0).max() > 1e-6 and np.abs(got[:, 7:10]).max() > 1e-6
        if side == 'slave':  # the arm's tip turns a little while it holds its orientation
            assert np.abs(got[:, 10:]).max() > 0
        else:  # the device's handle does not turn
            assert not got[:, 10:].any()


def _assert_equal_to_monolithic(res, mono, n_s, tol=1e-9):
    """Both sides' states, torques and forces, each with its own width, and the tips in the
    slave's base frame, within ``tol`` of the monolithic run at every step."""
    assert res.q_m.shape == mono.q_m.shape == (mono.t.size, 3)
    assert res.q_s.shape == mono.q_s.shape == (mono.t.size, n_s)
    assert res.tau_s.shape == (mono.t.size, n_s)
    for name in FIELDS:
        a, b = getattr(res, name), getattr(mono, name)
        assert np.all(np.isfinite(a)), f'{name} has gaps'
        assert np.abs(a - b).max() <= tol, (name, np.abs(a - b).max())
    for name in ('x_m', 'x_s'):
        a, b = res.extra[name], mono.extra[name]
        assert a.shape == b.shape == (mono.t.size, 3)
        assert np.abs(a - b).max() <= tol, (name, np.abs(a - b).max())


@pytest.mark.parametrize('scenario,n_s,base', [('device_panda', 7, 'panda_link0'),
                                               ('device_ur5', 6, 'world')])
def test_multiprocess_lockstep_records_the_monolithic_run(tmp_path, domain_id, scenario, n_s,
                                                          base):
    """teleop-launch, one process per node, recorded: exit 0, every per-step topic complete in
    the bag (both sides' ee_pose and ee_twist among them: one message a step), and the run
    analysed from the bag equals the monolithic run within 1e-9 (the device's 3 axes and the
    arm's n joints, torques, forces and both tips); the master's channel messages are its
    task payload (x, xdot in B, named task/x ..), the monolithic run's, step by step; each
    side's ee_pose and ee_twist are the tip of its recorded joint state to 1e-9, in its base
    frame; the recorder's /tf puts ``slave/command`` at the master's sent command on the
    slave's base."""
    over = ['duration_s=0.5', *MOVING]
    bag = tmp_path / 'bag'
    p = subprocess.run([LAUNCH, '--scenario', scenario, *[a for o in over for a in ('--set', o)],
                        '--record', str(bag), '--out', str(tmp_path / 'out'), '--domain-id',
                        str(domain_id), '--no-figures', '--quiet'],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    mono = simulate(load_scenario(scenario, over))
    assert np.ptp(mono.extra['x_m'], axis=0).max() > 5e-3  # the mapped device tip moved
    reader = BagReader(bag)
    counts = reader.topic_counts()
    assert {t: counts.get(t, 0) for t in PER_STEP} == {t: mono.t.size for t in PER_STEP}
    assert counts.get('/slave/robot_description') == 1  # the URDF arm's, from plant_sim
    res, _ = analyze_bag(bag)
    _assert_equal_to_monolithic(res, mono, n_s)
    sent = sorted((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m)
                  for _, m in bag_series(reader, '/channel/from_master'))
    assert [list(m.name) for _, m in sent[:1]] == [['task/x', 'task/y', 'task/z']]
    payload = np.array([list(m.position) + list(m.velocity) for _, m in sent])
    assert payload.shape == (mono.t.size, 6) == mono.payload_m[1:].shape
    np.testing.assert_allclose(payload, mono.payload_m[1:], rtol=0, atol=1e-9)
    setup = build(load_scenario(scenario, over))
    _assert_tips_are_the_recorded_states(reader, setup, {'master': 'master/base',
                                                         'slave': f'slave/{base}'})
    # the command beside the slave's tip: 50 per second of stamps, each the payload's task/x..z
    # on the slave's base (SIDE_OFFSET_M along y)
    sent_at = {stamp: np.array(m.position) for stamp, m in sent}
    command = [(_stamp_ns(t), t.transform) for _, m in bag_series(reader, '/tf')
               for t in m.transforms if t.child_frame_id == 'slave/command']
    due, next_ns = [], -1
    for stamp in sorted(sent_at):  # the recorder's tf_rate_hz, 50 by default
        if stamp >= next_ns:
            due.append(stamp)
            next_ns = stamp + 20_000_000
    assert sorted(stamp for stamp, _ in command) == due and len(due) >= 25
    for stamp, tr in command:
        np.testing.assert_allclose([tr.translation.x, tr.translation.y, tr.translation.z],
                                   sent_at[stamp] + [0.0, SIDE_OFFSET_M, 0.0], rtol=0,
                                   atol=1e-12)
        assert (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w) == (0, 0, 0, 1)


def test_the_tips_are_topics_of_task_space_runs_only():
    """The recorder's per-step topics: a task-space law adds both sides' ee_pose and ee_twist
    (and its payloads); a joint-space law none of them (the paper's law; wave variables, which
    send a payload, only the payloads); plant_sim makes tips of a task-space pair only."""
    from plant_sim.tip import tips
    from teleop_bag.recorder import law_topics

    def selected(name, over=()):
        return law_topics(yaml.safe_dump(scenario_dict(load_scenario(name, list(over)))))

    pose = 'geometry_msgs/msg/PoseStamped'
    twist = 'geometry_msgs/msg/TwistStamped'
    for name in ('device_panda', 'device_ur5', 'device_planar'):
        assert {t: m for t, m in selected(name).items() if t in TIPS} == {
            '/master/ee_pose': pose, '/master/ee_twist': twist, '/slave/ee_pose': pose,
            '/slave/ee_twist': twist}
        assert set(tips(build(load_scenario(name)), ('master', 'slave'))) == {'master', 'slave'}
    assert selected('paper') == {}
    assert set(selected('paper', ['controller.name=wave'])) == {'/channel/from_master',
                                                                '/channel/from_slave'}
    assert tips(build(load_scenario('paper')), ('master', 'slave')) == {}
    assert tips(build(load_scenario('panda')), ('master', 'slave')) == {}


def test_clutch_and_a_plant_per_side_equal_the_monolithic_run(domain_id):
    """device_panda in one process, a plant per side, the clutch released from 0.15 s to
    0.3 s: while released the master's mapped tip holds, on re-engaging its offset is
    re-taken, which only the master's controller knows (its joint state under the initial
    map is 1 cm and more off by the end): the graph still equals the monolithic run within
    1e-9, each plant having stepped its own arm only."""
    over = ['duration_s=0.6', *MOVING, 'mapping.clutch_released_s=[0.15, 0.3]',
            'graph.plant_per_side=true']
    seen = {}

    def inspect(nodes):
        seen.update({name: (node.plant.k, tuple(node.pub_ee), node.published_ee)
                     for name, node in nodes.items() if name.startswith('plant')})

    res = run_graph('device_panda', over, domain_id=domain_id, inspect=inspect)
    scn = load_scenario('device_panda', over)
    mono = simulate(scn)
    _assert_equal_to_monolithic(res, mono, 7)
    # each plant has its own side's tip topics, and with no one reading them (the in-process
    # collector does not) publishes none
    assert seen == {'plant_master': (600, ('master',), {'master': 0}),
                    'plant_slave': (600, ('slave',), {'slave': 0})}
    port = build(scn).master.controller.port
    unclutched = np.array([port.map_state(q, qd)[0] for q, qd in zip(mono.q_m, mono.qd_m)])
    assert np.abs(unclutched[-1] - mono.extra['x_m'][-1]).max() > 1e-2
