"""A lock-step recording holds every step on every per-step topic, and says so; a topic that the
recorder matched late is reported, in its log and by ``teleop-bag info``, as incomplete."""

from __future__ import annotations

import contextlib

import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.parameter import Parameter

from teleop_bag import recorder as recorder_module
from teleop_bag.completeness import completeness_lines, incomplete
from teleop_bag.info import bag_info, format_info
from teleop_bag.recorder import LOCKSTEP_INPUTS, RECORD_QOS, Recorder
from teleop_bringup.inprocess import run_graph
from teleop_core.scenario import load_scenario, scenario_dict
from helpers import spinning, wait_until

pytestmark = pytest.mark.xdist_group('test_record')

DURATION = 1.0
STEPS = 1001  # one message a step, steps 0..1000


@contextlib.contextmanager
def _recorder(bag, domain_id):
    """A recorder of the run in a context and thread of its own; yields it, and after the
    block waits (at most 60 s) until it has finished the bag by itself."""
    scn = load_scenario('paper', [f'duration_s={DURATION}'])
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    rec = Recorder(context=ctx, parameter_overrides=[
        Parameter('bag', value=str(bag)), Parameter('lockstep', value=True),
        Parameter('stop_at_s', value=DURATION), Parameter('annotate', value=False),
        Parameter('scenario_yaml', value=yaml.safe_dump(scenario_dict(scn), sort_keys=False))])
    with spinning(ctx, rec, shutdown=True):
        yield rec
        wait_until(lambda: rec.done, 60)


class _Matched:
    """Stands in for a subscription not made yet, as one matched to its writer."""

    @staticmethod
    def get_publisher_count() -> int:
        return 1


def _run(bag, domain_id):
    with _recorder(bag, domain_id) as rec:
        # the recorder is one more observer plant_sim waits for (besides the collector)
        run_graph('paper', ['graph.expected_observers=1'], duration=DURATION,
                  domain_id=domain_id)
    return rec


def test_every_per_step_topic_holds_every_step(tmp_path, domain_id, capfd):
    """The lock-step inputs too (they were matched late and lost their first steps): every
    per-step topic holds K + 1 messages; the recorder's summary and teleop-bag info say
    'complete'."""
    rec = _run(tmp_path / 'bag', domain_id)
    rows = rec.completeness()
    assert {t for t, _, _ in rows} >= LOCKSTEP_INPUTS | {'/master/joint_states', '/clock'}
    assert all(expected == STEPS for _, expected, _ in rows), rows
    assert incomplete(rows) == []
    info = bag_info(tmp_path / 'bag')
    held = {t['topic']: t['count'] for t in info['topics']}
    for topic in LOCKSTEP_INPUTS:
        assert held[topic] == STEPS, (topic, held[topic])
    assert info['completeness'] == completeness_lines(rows)
    assert info['completeness'][0].startswith('complete: every per-step topic')
    assert 'complete: every per-step topic' in capfd.readouterr().err


def test_a_topic_matched_late_is_reported_incomplete(tmp_path, domain_id, monkeypatch, capfd):
    """The lock-step inputs subscribed once the run has taken 50 steps, volatile (the late
    discovery that lost them before): the recorder logs an error naming each and how many are missing,
    and teleop-bag info prints INCOMPLETE for them."""
    subscribe = Recorder._subscribe

    def late(self, topic, mtype):
        if topic not in LOCKSTEP_INPUTS:
            return subscribe(self, topic, mtype)
        from teleop_ros.msgtypes import message_class

        def now():
            clock = self.writer.topics.get('/clock')
            if clock is None or clock.count < 50:
                return  # late: once the run has taken its first 50 steps
            timer.cancel()
            self.subscribed[topic] = self.drain.subscribe(
                message_class(mtype), topic, RECORD_QOS,
                lambda data, ns: self.on_message(topic, mtype, data, ns))
            self.stamped[topic] = True
        self.subscribed[topic] = _Matched()  # until then: the phases go on as if matched
        timer = self.create_timer(0.02, now, clock=self.wall)
    monkeypatch.setattr(recorder_module.Recorder, '_subscribe', late)
    rec = _run(tmp_path / 'bag', domain_id)
    bad = {t: (e, h) for t, e, h in incomplete(rec.completeness())}
    assert set(bad) == LOCKSTEP_INPUTS, bad
    assert all(h < e == STEPS for e, h in bad.values()), bad
    err = capfd.readouterr().err
    for topic, (e, h) in bad.items():
        assert f'INCOMPLETE: {topic} holds {h:,} of the {e:,} messages expected' in err, err[-2000:]
    text = format_info(bag_info(tmp_path / 'bag'))
    assert sum(line.startswith('INCOMPLETE: ') for line in text.splitlines()) == 2, text


@pytest.mark.timing
def test_a_real_time_recording_shows_seconds_and_ends_with_its_rate(tmp_path, domain_id):
    """teleop-launch --real-time --record, its output to a file: the progress lines are plain
    lines in seconds since the start (not the wall clock's epoch), and the output and the bag
    end with the plant's rate summary and the recorder's check (the state topics hold what
    plant_sim published)."""
    import os
    import re
    import subprocess

    from helpers import exe
    launch = exe('teleop_bringup', 'teleop-launch')
    log = tmp_path / 'launch.log'
    with open(log, 'w') as fh:
        p = subprocess.run([launch, '--real-time', '--duration', '2', '--record',
                            str(tmp_path / 'bag'), '--out', str(tmp_path / 'out'),
                            '--domain-id', str(domain_id), '--no-figures'],
                           stdout=fh, stderr=subprocess.STDOUT, timeout=300,
                           env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    text = log.read_text()
    assert p.returncode == 0, text[-2000:]
    assert '\r' not in text
    shown = [float(v) for v in re.findall(r'recording: +(\S+) / 2 s sim', text)]
    assert shown and all(0.0 <= v <= 2.5 for v in shown), shown
    assert re.search(r'\[teleop-launch\] plant_sim \d+ ticks in \S+ s wall', text), text[-2000:]
    assert '[teleop-launch] complete: every per-step topic holds the messages expected' in text
    info = bag_info(tmp_path / 'bag')
    assert info['completeness'][0].startswith('complete:'), info['completeness']
    assert len(info['rate']) == 1 and info['rate'][0].startswith('rate of /plant_sim: '), info
    expected = {t['topic']: t['expected'] for t in info['topics'] if t['expected'] is not None}
    assert set(expected) == {'/master/joint_states', '/slave/joint_states', '/master/wrench',
                             '/slave/wrench'}, expected


def test_a_recording_whose_recorder_is_not_counted_is_refused(tmp_path):
    """run_recorded with a scenario that does not count the recorder among plant_sim's
    observers (plant_sim would take its first steps before the recorder matched, and never
    publish them to it): refused before anything starts, naming the key."""
    from teleop_bringup.launch import run_recorded
    from teleop_core.errors import ScenarioError
    with pytest.raises(ScenarioError, match='graph.expected_observers'):
        run_recorded(load_scenario('paper'), tmp_path, tmp_path / 'bag', 0, quiet=True)
    assert not (tmp_path / 'bag').exists() and not (tmp_path / 'params.yaml').exists()
