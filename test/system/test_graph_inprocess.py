"""The ROS graph in one process (teleop_bringup.inprocess.run_graph), against the monolithic
simulation of the same scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from teleop_bringup.inprocess import run_graph
from teleop_core.controllers import CONTROLLERS
from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate

FIELDS = ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s', 'f_h', 'f_e')


def _assert_equal_to_monolithic(res, overrides, tol=1e-9, scenario='paper', indices=True):
    mono = simulate(load_scenario(scenario, overrides))
    for name in FIELDS:
        a, b = getattr(res, name), getattr(mono, name)
        assert np.all(np.isfinite(a)), f'{name} has gaps'
        assert np.abs(a - b).max() <= tol, (name, np.abs(a - b).max())
    # the controllers' diagnostics: the estimates' norms at every step that reports them, the
    # run's last step too (they come on a topic of their own, and trailed the rest once)
    every = load_scenario(scenario, overrides).graph.diagnostics_every
    reported = np.arange(0, res.norms.shape[0], every)
    assert reported[-1] >= res.norms.shape[0] - every
    assert np.abs(res.norms[reported] - mono.norms[reported]).max() <= tol
    if not indices:
        return
    np.testing.assert_array_equal(np.maximum(res.idx_f, 0), np.maximum(mono.idx_f, 0))
    np.testing.assert_array_equal(np.maximum(res.idx_b, 0), np.maximum(mono.idx_b, 0))


def test_lockstep_graph_equals_monolithic(domain_id):
    """Paper scenario, 3 s (past both delays many times): every joint at every step within
    1e-9 rad of the monolithic run (in fact identical)."""
    over = ['duration_s=3']
    res = run_graph('paper', over, domain_id=domain_id)
    _assert_equal_to_monolithic(res, over)


def test_relay_answers_in_batches_and_one_step_at_a_time_without_lookahead(domain_id):
    """With lookahead (paper: 200 and 100 steps) the relay sends its answers in batches of
    ANSWER_BATCH steps, and reads its inputs in batches (a drain: it took every state);
    without it, one per step, each state on arrival. Both runs are the monolithic run."""
    from delay_channel.relay_node import ANSWER_BATCH

    for lookahead in ('true', 'false'):
        seen = {}

        def inspect(nodes):
            relay = nodes['delay_channel']
            seen.update(batches=dict(relay.batches), answered=dict(relay.answered),
                        batch=dict(relay.batch),
                        drained=None if relay.drain is None else relay.drain.taken)

        over = ['duration_s=1', f'graph.lookahead={lookahead}']
        res = run_graph('paper', over, domain_id=domain_id, inspect=inspect)
        _assert_equal_to_monolithic(res, over)
        assert seen['answered'] == {'forward': 1000, 'backward': 1000}
        if lookahead == 'true':
            assert seen['batch'] == {'forward': ANSWER_BATCH, 'backward': ANSWER_BATCH}
            # the first batch holds the lookahead, then one per ANSWER_BATCH steps, the last
            # one flushed at the end
            for d in ('forward', 'backward'):
                assert 1000 // ANSWER_BATCH - 20 <= seen['batches'][d] <= 1000 // ANSWER_BATCH
            # both sides' states, up to the last step less the lookahead at least (the last
            # answers need no later one; a few may still wait when the run is complete)
            assert 2 * 901 <= seen['drained'] <= 2 * 1001
        else:
            assert seen['drained'] is None
            assert seen['batch'] == {'forward': 1, 'backward': 1}
            assert seen['batches'] == {'forward': 1001, 'backward': 1001}


@pytest.mark.parametrize('combined', [True, False], ids=['lockstep-input', 'separate'])
def test_who_reads_the_states_and_wrenches_in_lockstep(domain_id, combined):
    """graph.lockstep_input (the default): the controllers and the relay read each side's
    lock-step input, and only the observer (the collector) joint_states and wrench, which it
    gets in full (the monolithic run's); false: the graph reads those two."""
    seen = {}

    def inspect(nodes):
        node = nodes['plant_sim']
        for s in ('master', 'slave'):
            for t in (f'/{s}/lockstep_input', f'/{s}/joint_states', f'/{s}/wrench'):
                seen[t] = sorted(i.node_name for i in node.get_subscriptions_info_by_topic(t))

    over = ['duration_s=0.5', f'graph.lockstep_input={str(combined).lower()}']
    res = run_graph('paper', over, domain_id=domain_id, inspect=inspect)
    _assert_equal_to_monolithic(res, over, tol=0.0)
    graph = {'master': ['delay_channel', 'master_controller'],
             'slave': ['delay_channel', 'slave_controller']}
    for s in ('master', 'slave'):
        if combined:
            assert seen[f'/{s}/lockstep_input'] == graph[s]
            assert seen[f'/{s}/joint_states'] == seen[f'/{s}/wrench'] == ['teleop_collector']
        else:
            assert seen[f'/{s}/lockstep_input'] == []
            assert seen[f'/{s}/joint_states'] == sorted(graph[s] + ['teleop_collector'])
            assert seen[f'/{s}/wrench'] == sorted([f'{s}_controller', 'teleop_collector'])


def test_lockstep_graph_repeats_exactly(domain_id):
    over = ['duration_s=1.5']
    a = run_graph('paper', over, domain_id=domain_id)
    b = run_graph('paper', over, domain_id=domain_id)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize('over', [
    ['duration_s=2', 'delay.semantics=packet', 'delay.packet.loss_probability=0.2',
     'delay.packet.ordering=reorder', 'delay.forward.kind=jitter',
     'delay.forward.jitter_amplitude_s=0.05'],
    ['duration_s=1.5', 'controller.name=case3'],
    ['duration_s=1.5', 'controller.name=case2', 'master.torque_limit_nm=[12, 4]'],
    ['duration_s=1.5', 'graph.lookahead=false'],
    ['duration_s=1.5', 'graph.lockstep_input=false'],
    ['duration_s=1.5', 'delay.forward.kind=trace',
     'delay.forward.trace_file=' + str(Path(__file__).parent.parent / 'data' / 'trace.csv')],
])
def test_graph_equals_monolithic_variants(domain_id, over):
    """Packet semantics with seeded loss and reordering (the lookahead path: the relay
    answers up to 200 and 100 steps ahead), the baselines, torque limits, the relay one step
    at a time (no lookahead), the controllers and the relay reading joint_states and wrench
    (no lock-step input), a trace's lower bound."""
    res = run_graph('paper', over, domain_id=domain_id)
    _assert_equal_to_monolithic(res, over)


@pytest.mark.parametrize('scenario,over', [
    ('paper', ['duration_s=1.5']),
    ('paper', ['duration_s=1.5', 'delay.semantics=packet', 'delay.packet.loss_probability=0.2',
               'delay.packet.ordering=reorder', 'delay.forward.kind=jitter',
               'delay.forward.jitter_amplitude_s=0.05']),
    ('wall', ['duration_s=1.2', 'controller.name=wave'] + ['environment.wall.point_m=[0.72,0.0]']),
    ('wall', ['duration_s=1.2', 'controller.name=fourchannel', 'delay.forward.kind=constant',
              'delay.backward.kind=constant', 'delay.forward.offset_s=0',
              'delay.backward.offset_s=0']),
    ('panda', ['duration_s=0.6']),
], ids=['paper', 'packet-loss-reorder', 'wave', 'fourchannel-zero-delay', 'panda'])
def test_plant_per_side_equals_monolithic(domain_id, scenario, over):
    """graph.plant_per_side: plant_master and plant_slave, each stepping when its own side
    has answered (lookahead in the relay; none at zero delay), give the monolithic run to the
    bit, and each arm is integrated by one plant only."""
    seen = {}

    def inspect(nodes):
        seen.update({name: node.plant.k for name, node in nodes.items() if name.startswith('plant')})
        seen['subs'] = {name: sorted(node.subs) for name, node in nodes.items()
                        if name.startswith('plant')}
        # the arm a plant does not simulate stays at its initial state
        seen['still'] = (np.array_equal(nodes['plant_master'].plant.qs,
                                        load_scenario(scenario, over).slave.q0_rad),
                         np.array_equal(nodes['plant_slave'].plant.qm,
                                        load_scenario(scenario, over).master.q0_rad))

    over = over + ['graph.plant_per_side=true']
    res = run_graph(scenario, over, domain_id=domain_id, inspect=inspect)
    _assert_equal_to_monolithic(res, over, tol=0.0, scenario=scenario)
    steps = round(float(over[0].split('=')[1]) / 1e-3)
    assert seen['plant_master'] == seen['plant_slave'] == steps
    assert seen['subs'] == {'plant_master': ['master'], 'plant_slave': ['slave']}
    assert seen['still'] == (True, True)


def test_ros2_control_commands(domain_id):
    """With graph.ros2_control_commands the controllers also publish Float64MultiArray on
    <side>_effort_controller/commands, the same torques as effort_command."""
    from rclpy.node import Node
    from std_msgs.msg import Float64MultiArray

    got = {'master': [], 'slave': []}

    def observer(ctx):
        node = Node('ros2_control_observer', context=ctx)
        for side in got:
            node.create_subscription(Float64MultiArray, f'{side}_effort_controller/commands',
                                     lambda m, s=side: got[s].append(list(m.data)), 1000)
        return node

    res = run_graph('paper', ['duration_s=0.5', 'graph.ros2_control_commands=true'],
                    domain_id=domain_id, extra_nodes=[observer])
    for side, tau in (('master', res.tau_m), ('slave', res.tau_s)):
        assert len(got[side]) >= 400  # it may join a few steps late (it is not waited for)
        rows = {tuple(r) for r in tau}
        assert all(tuple(v) in rows for v in got[side])  # each is one of the applied torques


def test_lockstep_graph_with_panda_arms_equals_monolithic(domain_id):
    """Panda on both sides (pinocchio engine), 1 s: the graph's run equals the monolithic one
    within 1e-9 rad, with the URDF's joint names and 3-D wrenches on the wire."""
    over = ['duration_s=1']
    res = run_graph('panda', over, domain_id=domain_id)
    mono = simulate(load_scenario('panda', over))
    assert res.f_h.shape == mono.f_h.shape == (1001, 3)
    for name in FIELDS:
        a, b = getattr(res, name), getattr(mono, name)
        assert np.all(np.isfinite(a)), f'{name} has gaps'
        assert np.abs(a - b).max() <= 1e-9, (name, np.abs(a - b).max())


#: panda_wall, short: the push starts at once and the wall is 8 mm ahead of the slave's tip
WALL_SOON = ['duration_s=1.5', 'operator.force.t_rise_start_s=0',
             'operator.force.t_rise_end_s=0.2', 'environment.wall.point_m=[0.325, 0, 0]']


def test_lockstep_graph_on_mujoco_with_contact_equals_monolithic(domain_id):
    """The mujoco engine in the graph: the slave reaches the wall; states, torques and the
    measured contact force equal the monolithic run's within 1e-9."""
    res = run_graph('panda_wall', WALL_SOON, domain_id=domain_id)
    mono = simulate(load_scenario('panda_wall', WALL_SOON))
    assert mono.f_e[-1, 0] > 1.0  # in contact at the end
    for name in FIELDS:
        a, b = getattr(res, name), getattr(mono, name)
        assert np.all(np.isfinite(a)), f'{name} has gaps'
        assert np.abs(a - b).max() <= 1e-9, (name, np.abs(a - b).max())


# the wall 13 mm ahead of the arms' start and the hand's push at full strength from 0.3 s:
# every family is in contact from 0.4-0.5 s and still at 1.2 s (the wave's slave rebounds, and
# is back on the wall then)
WALL_NEAR = ['environment.wall.point_m=[0.72,0.0]', 'operator.force.t_rise_start_s=0',
             'operator.force.t_rise_end_s=0.3']


def _assert_wall_run_equals_monolithic(res, over):
    """In contact by the end (the slave pushes the wall), and equal to the monolithic run,
    the delay indices too (exactly for a computed payload, whose initial one is index -1)."""
    mono = simulate(load_scenario('wall', over))
    assert mono.f_e[-1, 0] > 0.2
    _assert_equal_to_monolithic(res, over, scenario='wall')
    if CONTROLLERS[mono.controller].lag:
        np.testing.assert_array_equal(res.idx_f, mono.idx_f)
        np.testing.assert_array_equal(res.idx_b, mono.idx_b)


def test_lockstep_graph_with_the_stiff_wall_equals_monolithic(domain_id):
    """The planar `wall` scenario (the built-in model's unilateral wall), 1.2 s: the slave is
    in contact by the end; the graph equals the monolithic run within 1e-9."""
    over = ['duration_s=1.2'] + WALL_NEAR
    _assert_wall_run_equals_monolithic(run_graph('wall', over, domain_id=domain_id), over)


@pytest.mark.parametrize('law,extra', [
    ('wave', []),
    ('tdpa', ['delay.semantics=packet', 'delay.packet.loss_probability=0.2']),
    ('fourchannel', ['delay.forward.kind=constant', 'delay.backward.kind=constant',
                     'delay.forward.offset_s=0', 'delay.backward.offset_s=0']),
    ('fourchannel', ['delay.forward.kind=constant', 'delay.backward.kind=constant',
                     'delay.forward.offset_s=0', 'delay.backward.offset_s=0',
                     'graph.lockstep_input=false']),
], ids=['wave', 'tdpa-loss', 'fourchannel-zero-delay', 'fourchannel-separate-inputs'])
def test_lockstep_graph_runs_each_family_as_the_monolithic_run(domain_id, law, extra):
    """Each family's payload (teleop_ros.channel) crosses the one relay: in contact with the
    wall, the graph equals the monolithic run within 1e-9 (computed payloads one period late,
    TDPA's energies through 20 % loss, the four-channel forces at zero delay, those also with
    the state and the wrench on their own topics: graph.lockstep_input false)."""
    over = [f'controller.name={law}', 'duration_s=1.2'] + WALL_NEAR + extra
    _assert_wall_run_equals_monolithic(run_graph('wall', over, domain_id=domain_id), over)


def test_benchmark_graph_cells_equal_the_monolithic_runs(domain_id):
    """`teleop-benchmark --graph`: a TDPA cell with 20 % loss and a wave cell under the paper's
    delays, each through the ROS graph, equal to the monolithic run; exit 0 and the check
    printed."""
    import subprocess
    p = subprocess.run(['teleop-benchmark', '--graph', 'tdpa/wall@1000/loss:0.2',
                        'wave/free/paper:1', '--set', 'duration_s=0.6', '--domain-id',
                        str(domain_id)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert 'tdpa/wall@1000/loss:0.2: graph - monolithic' in p.stdout
    assert 'graph = monolithic within 1e-9 rad' in p.stdout


def test_collector_waits_for_the_last_diagnostics(ctx, monkeypatch):
    """A run whose per-step series are all in is not complete before each controller's
    diagnostics of the last reporting step are (they come on a topic of their own), or a
    grace period has passed (a controller in safe mode at the end sends none)."""
    from types import SimpleNamespace

    from teleop_bringup import collector as col

    scn = load_scenario('paper', ['duration_s=0.1'])
    c = col.Collector(scn, context=ctx)
    run = c.run
    assert run.steps == 100 and not run.diagnostics_complete
    for side in ('master', 'slave'):
        run.on_diag(side, SimpleNamespace(data=[0.09, 1.0, 2.0, 0.0, 0.0]))
    assert not run.diagnostics_complete  # step 90: not the last that reports
    run.on_diag('master', SimpleNamespace(data=[0.1, 1.0, 2.0, 0.0, 0.0]))
    assert not run.diagnostics_complete
    run.on_diag('slave', SimpleNamespace(data=[0.1, 1.0, 2.0, 0.0, 0.0]))
    assert run.diagnostics_complete
    # the collector's view: series complete, diagnostics not yet, then the grace runs out
    fake = SimpleNamespace(complete=True, diagnostics_complete=False)
    c.run = fake
    clock = [100.0]
    monkeypatch.setattr(col.time, 'monotonic', lambda: clock[0])
    assert not c.complete
    clock[0] += col.DIAGNOSTICS_GRACE_S * 0.9
    assert not c.complete
    clock[0] += col.DIAGNOSTICS_GRACE_S * 0.2
    assert c.complete
    c.complete_since, fake.diagnostics_complete = None, True
    assert c.complete
    c.run = run
    c.destroy_node()

