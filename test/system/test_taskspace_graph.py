"""Task-space pairs on the ROS graph: a haptic device (3 prismatic axes) at the master and a
7-joint Panda or a 6-joint UR5 at the slave, coupled by a task-space law, so the two sides'
joint counts, kinds and engines differ. In lock-step the graph computes what the monolithic
simulation computes, and the channel carries the task-space payload (the tips in the slave's
base frame), not joint states."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from helpers import bag_series, exe
from teleop_bag.analyze import analyze_bag
from teleop_bag.reader import BagReader
from teleop_bringup.inprocess import run_graph
from teleop_core.scenario import build, load_scenario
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


@pytest.mark.parametrize('scenario,n_s', [('device_panda', 7), ('device_ur5', 6)])
def test_multiprocess_lockstep_records_the_monolithic_run(tmp_path, domain_id, scenario, n_s):
    """teleop-launch, one process per node, recorded: exit 0, every per-step topic complete in
    the bag, and the run analysed from the bag equals the monolithic run within 1e-9 (the
    device's 3 axes and the arm's n joints, torques, forces and both tips); the master's
    channel messages are its task payload (x, xdot in B, named task/x ..), the monolithic
    run's, step by step."""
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
        seen.update({name: node.plant.k for name, node in nodes.items()
                     if name.startswith('plant')})

    res = run_graph('device_panda', over, domain_id=domain_id, inspect=inspect)
    scn = load_scenario('device_panda', over)
    mono = simulate(scn)
    _assert_equal_to_monolithic(res, mono, 7)
    assert seen == {'plant_master': 600, 'plant_slave': 600}
    port = build(scn).master.controller.port
    unclutched = np.array([port.map_state(q, qd)[0] for q, qd in zip(mono.q_m, mono.qd_m)])
    assert np.abs(unclutched[-1] - mono.extra['x_m'][-1]).max() > 1e-2
