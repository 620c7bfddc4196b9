"""Bad messages injected on the wire into a running lock-step graph (in one process).

An injector node publishes, on the graph's own topics while it runs, messages that are not
on the run's step grid (wall-clock stamps, stamps between steps, stamps past the run, steps
already done) with bad contents, and raw bytes that are not valid CDR at all. Every node must
keep running, reject and count exactly the injected messages that reach it (the bytes that are
not CDR as ``undecodable``), and the run must
still equal the monolithic simulation at every step: junk off the step grid cannot change a
lock-step run.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from reliability_report import record
from teleop_bringup.inprocess import run_graph
from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate
from teleop_ros import qos
from teleop_ros.conversions import to_stamp

# topic -> (type, the nodes that read it); the collector reads the joint states, wrenches and
# commands (an observer: the graph itself reads each side's lock-step input instead)
TARGETS = {
    '/master/lockstep_input': (JointState, ('master_controller', 'delay_channel')),
    '/slave/lockstep_input': (JointState, ('slave_controller', 'delay_channel')),
    '/master/joint_states': (JointState, ()),
    '/slave/wrench': (WrenchStamped, ()),
    '/master/effort_command': (JointState, ('plant_sim',)),
    '/slave/effort_command': (JointState, ('plant_sim',)),
}
COLLECTED = {'/master/joint_states', '/slave/wrench', '/master/effort_command',
             '/slave/effort_command'}
PER_TOPIC = 60          # messages with a stamp, per topic
RAW_PER_TOPIC = 20      # undecodable byte strings, per topic
STAMPS = [1.8e9, 0.0005, 0.0105, 1e4, -1.0]  # wall clock, off the grid (twice), past the run, negative


class Injector(Node):
    def __init__(self, context, duration_s: float) -> None:
        super().__init__('injector', context=context)
        self.pubs = {t: self.create_publisher(cls, t, qos.LOCKSTEP) for t, (cls, _) in TARGETS.items()}
        self.sent = {t: 0 for t in TARGETS}
        self.raw = 0
        self.timer = self.create_timer(0.01, self.tick)
        self.i = 0

    def tick(self) -> None:
        if self.i >= PER_TOPIC:
            return
        i = self.i
        self.i += 1
        for t, (cls, _) in TARGETS.items():
            msg = cls()
            st = STAMPS[i % len(STAMPS)]
            if st < 0:
                msg.header.stamp.sec, msg.header.stamp.nanosec = 0, 2**32 - 1  # nanosec >= 1e9
            else:
                msg.header.stamp = to_stamp(st)
            if cls is JointState:
                side = t.split('/')[1]
                msg.name = [f'{side}_joint1', f'{side}_joint2']
                if t.endswith('lockstep_input'):  # (its layout: teleop_ros.lockstep_input)
                    msg.name += ['wrench/x', 'wrench/y', 'wrench/z']
                bad = [math.nan, 1e308, 0.1][i % 3]
                msg.position, msg.velocity, msg.effort = [bad, 0.0], [0.0, bad], [1e6, -bad]
            else:
                msg.wrench.force.x = [math.inf, 1e9, 0.1][i % 3]
            self.pubs[t].publish(msg)
            self.sent[t] += 1
            if i < RAW_PER_TOPIC:
                self.pubs[t].publish([b'', b'\x00\x01', b'\x00\x01\x00\x00\xff\xff\xff\x7f' * 3][i % 3])
                self.raw += 1


def test_junk_on_the_wire_changes_nothing(domain_id):
    over = ['duration_s=2']
    injectors: list[Injector] = []
    seen: dict[str, dict] = {}

    def factory(ctx):
        injectors.append(Injector(ctx, 2.0))
        return injectors[-1]

    def inspect(nodes):
        seen['collector undecodable'] = nodes['teleop_collector'].undecodable
        seen['collector ignored'] = nodes['teleop_collector'].run.ignored
        for name in ('plant_sim', 'delay_channel', 'master_controller', 'slave_controller'):
            seen[name] = {'rejected': dict(nodes[name].guard.rejected),
                          'total': nodes[name].guard.total_rejected}

    res = run_graph('paper', over, domain_id=domain_id, extra_nodes=[factory], inspect=inspect)
    inj = injectors[0]
    undecodable, ignored = seen.pop('collector undecodable'), seen.pop('collector ignored')
    # the observer's raw subscriptions see those on its topics: skipped, counted
    assert undecodable == RAW_PER_TOPIC * len(COLLECTED)
    # and the junk with stamps: not in the result
    assert ignored == sum(n for t, n in inj.sent.items() if t in COLLECTED)
    assert inj.i == PER_TOPIC  # everything was sent while the graph ran
    mono = simulate(load_scenario('paper', over))
    for f in ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s'):
        np.testing.assert_array_equal(getattr(res, f), getattr(mono, f))
    expected = {n: 0 for n in seen}
    raw = {n: 0 for n in seen}
    for t, (_, readers) in TARGETS.items():
        for r in readers:
            expected[r] += inj.sent[t] + RAW_PER_TOPIC
            raw[r] += RAW_PER_TOPIC
    for name, info in seen.items():
        assert info['total'] == expected[name], (name, info)
        assert {reason for _, reason in info['rejected']} <= {'wrong_clock', 'undecodable'}
        # the nodes read raw and decode themselves (teleop_ros.wire): junk bytes are counted
        assert sum(c for (_, r), c in info['rejected'].items() if r == 'undecodable') == raw[name]
    for name, info in seen.items():
        record('bad_input', 'test_junk_on_the_wire_changes_nothing', {
            'node': f'{name} (running lock-step graph)',
            'messages': expected[name], 'known bad: rejected and counted, all': info['total'],
            'known bad by kind': ', '.join(f'{t} {r} {c}' for (t, r), c in sorted(info['rejected'].items())),
            'arbitrary content': 0, 'saturating (clipped, counted)': 0, 'crashes': 0,
            'outputs non-finite or over the limits': 0})
    record('bad_input', 'test_junk_on_the_wire_changes_nothing', {
        'node': 'all nodes and the collector: bytes that are not CDR', 'messages': inj.raw,
        'known bad: rejected and counted, all': f'every node rejects and counts them '
                                                f'(undecodable); the collector: {undecodable} '
                                                'skipped, counted',
        'known bad by kind': 'undecodable', 'arbitrary content': 0,
        'saturating (clipped, counted)': 0, 'crashes': 0,
        'outputs non-finite or over the limits': 0})
