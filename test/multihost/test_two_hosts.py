"""Two hosts: the master side and the slave side in two network namespaces joined by a veth
link, DDS discovering across it, the link adding delay, jitter and loss on top of the relay's
delays, and cut completely for a while. The link is ``tc netem`` where the kernel has it, else
the user-space bridge ``linkem.py`` in a third namespace (the same settings).

Control at 200 Hz (``control_period_s`` 5 ms; this machine has two cores for seven
processes). Operator station (namespace ``m``): plant_sim for the master arm only
(``graph.plant_sides: master``), master_controller, and the relay. Remote robot (namespace
``s``): plant_sim for the slave arm, slave_controller, and the recorder, which records every
topic as it arrives on that host. Real time (the only mode that spans hosts).

Runs only as root with network namespaces available; otherwise it skips, saying why. Traffic
stays inside the namespaces this test creates.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from helpers import bag_series, exe, mode_events, wait_for_text
from node_logs import log_time, mode_log
from reliability_report import record
from teleop_bag.reader import BagReader
from teleop_core.scenario import load_scenario
from teleop_ros.params import write_params_file

#: wall-clock timing matters here: run one at a time (conftest, Makefile)
pytestmark = pytest.mark.timing

IMPAIRED = {'delay_ms': 20.0, 'jitter_ms': 5.0, 'loss': 0.02, 'cut': False}
PHASES = [  # (from t [s], link settings, both directions)
    (0.0, IMPAIRED),
    (3.5, dict(IMPAIRED, cut=True)),
    (5.0, IMPAIRED),
]
#: the run goes on this long after the link is restored, then every process gets SIGINT
AFTER_S = 10.5
#: RMS of q_m - q_s [rad] from 8 to 10 s after the restore, per joint: the sides are back
#: together (the safe mode holds each arm; with damping only it was 0.14-0.29 rad, and with
#: reliable control-path readers over the lossy link, which stalled again and again, 0.2 rad)
RECOVERED_RAD = 0.1
#: runs per reliability (the link's impairments are random; each run is about 27 s)
REPEATS = 1
BAD = ('Traceback', '[FATAL]', 'terminate called', 'Fatal Python error', 'Exception in ')
WATCHDOG = 0.3
#: 200 Hz: seven processes and the user-space link share this machine's two cores
CONTROL_PERIOD = 0.005
LINKEM = Path(__file__).with_name('linkem.py')


def _sh(*cmd: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(list(cmd), capture_output=True, text=True, check=check)


def _why_not() -> str | None:
    if os.geteuid() != 0:
        return 'network namespaces need root'
    if not shutil.which('ip') or not shutil.which('tc'):
        return 'iproute2 (ip, tc) is not installed'
    probe = f'tqprobe{os.getpid()}'
    p = _sh('ip', 'netns', 'add', probe, check=False)
    if p.returncode != 0:
        return f'cannot create a network namespace: {p.stderr.strip()}'
    _sh('ip', 'netns', 'del', probe, check=False)
    return None


class Link:
    """The link between the two hosts: tc netem where the kernel has it, else the user-space
    bridge linkem.py in a third namespace (this kernel: CONFIG_NET_SCH_NETEM is not set)."""

    def __init__(self, tag: str, workdir: Path) -> None:
        self.ns = {'m': f'tq{tag}m', 's': f'tq{tag}s', 'l': f'tq{tag}l'}
        self.dev = {'m': f'tqv{tag}m', 's': f'tqv{tag}s', 'lm': f'tqv{tag}lm', 'ls': f'tqv{tag}ls'}
        net = 10 + int(tag) % 200
        self.ip = {'m': f'10.231.{net}.1', 's': f'10.231.{net}.2'}
        self.control = workdir / 'link.json'
        self.bridge: subprocess.Popen | None = None
        for h in 'ms':
            _sh('ip', 'netns', 'add', self.ns[h])
        _sh('ip', 'link', 'add', self.dev['m'], 'type', 'veth', 'peer', 'name', self.dev['s'])
        self._place('m', self.dev['m'])
        self._place('s', self.dev['s'])
        ok = _sh('tc', '-n', self.ns['m'], 'qdisc', 'add', 'dev', self.dev['m'], 'root', 'netem',
                 'delay', '1ms', check=False)
        if ok.returncode == 0:
            self.backend = 'tc netem'
            _sh('tc', '-n', self.ns['s'], 'qdisc', 'add', 'dev', self.dev['s'], 'root', 'netem',
                'delay', '1ms')
        else:
            self.backend = 'linkem.py (user-space bridge; the kernel has no sch_netem)'
            self.netem_error = ok.stderr.strip()
            # m <-> l <-> s: two veth pairs, frames bridged in the "link" namespace
            _sh('ip', '-n', self.ns['m'], 'link', 'del', self.dev['m'])
            _sh('ip', 'netns', 'add', self.ns['l'])
            _sh('ip', 'link', 'add', self.dev['m'], 'type', 'veth', 'peer', 'name', self.dev['lm'])
            _sh('ip', 'link', 'add', self.dev['s'], 'type', 'veth', 'peer', 'name', self.dev['ls'])
            self._place('m', self.dev['m'])
            self._place('s', self.dev['s'])
            for d in ('lm', 'ls'):
                _sh('ip', 'link', 'set', self.dev[d], 'netns', self.ns['l'])
                _sh('ip', '-n', self.ns['l'], 'link', 'set', self.dev[d], 'up')
            self.control.write_text(json.dumps({'delay_ms': 0, 'jitter_ms': 0, 'loss': 0, 'cut': False}))
            self.bridge = subprocess.Popen(
                ['ip', 'netns', 'exec', self.ns['l'], sys.executable, str(LINKEM), self.dev['lm'],
                 self.dev['ls'], '--control', str(self.control)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            deadline = time.monotonic() + 10
            while not self.control.with_suffix('.ready').exists():
                assert self.bridge.poll() is None, self.bridge.communicate()[0]
                assert time.monotonic() < deadline, 'linkem did not start'
                time.sleep(0.02)

    def _place(self, h: str, dev: str) -> None:
        _sh('ip', 'link', 'set', dev, 'netns', self.ns[h])
        _sh('ip', '-n', self.ns[h], 'addr', 'add', f'{self.ip[h]}/24', 'dev', dev)
        _sh('ip', '-n', self.ns[h], 'link', 'set', dev, 'up')
        _sh('ip', '-n', self.ns[h], 'link', 'set', 'lo', 'up')
        # DDS discovery multicasts: route it onto the link
        _sh('ip', '-n', self.ns[h], 'route', 'add', '224.0.0.0/4', 'dev', dev)

    def set(self, delay_ms: float, jitter_ms: float, loss: float, cut: bool) -> None:
        if self.bridge is None:
            args = (['loss', '100%'] if cut else
                    ['delay', f'{delay_ms}ms', f'{jitter_ms}ms', 'distribution', 'normal',
                     'loss', f'{loss * 100:g}%'])
            for h in 'ms':
                _sh('tc', '-n', self.ns[h], 'qdisc', 'change', 'dev', self.dev[h], 'root',
                    'netem', *args)
        else:
            tmp = self.control.with_suffix('.tmp')
            tmp.write_text(json.dumps({'delay_ms': delay_ms, 'jitter_ms': jitter_ms,
                                       'loss': loss, 'cut': cut}))
            tmp.replace(self.control)

    def close(self) -> dict:
        if getattr(self, 'closed', None) is not None:
            return self.closed
        stats = {}
        if self.bridge is not None and self.bridge.poll() is None:
            self.bridge.send_signal(signal.SIGTERM)
            try:
                self.bridge.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.bridge.kill()
            st = self.control.with_suffix('.stats')
            if st.exists():
                stats = json.loads(st.read_text())
        for h in 'msl':
            _sh('ip', 'netns', 'del', self.ns[h], check=False)
        self.closed = stats
        return stats


@pytest.fixture
def link(tmp_path):
    why = _why_not()
    if why:
        pytest.skip(why)
    lk = Link(f'{os.getpid() % 10000}', tmp_path)
    try:
        yield lk
    finally:
        lk.close()


@pytest.mark.parametrize('rep', range(REPEATS))
@pytest.mark.parametrize('reliability', ['reliable', 'best_effort'])
def test_two_hosts_over_an_impaired_link(reliability, rep, link, tmp_path, domain_id):
    """The layout of docs/deployment.md, started as it says, run until stopped, the link cut
    for 1.5 s, then SIGINT to every process: each exits 0 without a traceback; the bag agrees
    with itself; both controllers' safe periods are in the robot-side bag; no command was
    rejected for its clock at start-up; neither controller tripped at start-up (its watchdog is
    armed by the first message, or once that is overdue: not by the channel's delay), and each
    trip has its reason; 10 s after the cut the sides track again."""
    ns = link.ns
    scn = load_scenario('paper', ['duration_s=.inf', 'graph.mode=realtime',
                                  f'graph.realtime_reliability={reliability}',
                                  f'control_period_s={CONTROL_PERIOD}',
                                  'graph.expected_observers=1', 'graph.startup_timeout_s=90',
                                  f'safety.watchdog_timeout_s={WATCHDOG}'])
    params = tmp_path / 'params.yaml'
    write_params_file(scn, str(params))
    bag = tmp_path / 'bag'
    logs = tmp_path / 'logs'
    logs.mkdir()
    # UDP only: the namespaces share /dev/shm, and shared-memory transport would bypass the link
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4', PYTHONUNBUFFERED='1')
    env.pop('ROS_STATIC_PEERS', None)
    procs: dict[str, subprocess.Popen] = {}

    def start(host: str, label: str, cmd: list[str]) -> None:
        fh = (logs / f'{label}.log').open('w')
        procs[label] = subprocess.Popen(['ip', 'netns', 'exec', ns[host], *cmd], env=env,
                                        stdout=fh, stderr=subprocess.STDOUT,
                                        start_new_session=True)
        fh.close()

    node_args = ['--ros-args', '--params-file', str(params)]
    try:
        start('s', 'recorder', [exe('teleop_bag', 'recorder'), '--ros-args', '--params-file',
                                str(params), '-p', f'bag:={bag}'])
        start('m', 'plant_master', [exe('plant_sim', 'plant_sim'), *node_args, '-p',
                                    'graph.plant_sides:=master', '-r', '__node:=plant_master'])
        start('s', 'plant_slave', [exe('plant_sim', 'plant_sim'), *node_args, '-p',
                                   'graph.plant_sides:=slave', '-r', '__node:=plant_slave'])
        start('m', 'relay', [exe('delay_channel', 'relay'), *node_args])
        start('m', 'master_controller', [exe('teleop_master', 'master_controller'), *node_args])
        start('s', 'slave_controller', [exe('teleop_slave', 'slave_controller'), *node_args])
        for plant in ('plant_master', 'plant_slave'):
            wait_for_text(logs / f'{plant}.log', 'stepping', 120)
        t0 = time.time()
        applied = []
        for at, setting in PHASES:
            time.sleep(max(0.0, t0 + at - time.time()))
            link.set(**setting)
            applied.append((time.time(), setting))
        time.sleep(max(0.0, applied[-1][0] + AFTER_S - time.time()))
        for label, p in procs.items():  # Ctrl-C, as a user ends an endless run
            os.killpg(p.pid, signal.SIGINT)
        codes = {label: p.wait(timeout=30) for label, p in procs.items()}
    finally:
        for label, p in procs.items():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
    frames = link.close()
    for label, code in codes.items():
        text = (logs / f'{label}.log').read_text()
        assert code == 0, f'{label} exited {code}:\n{text[-3000:]}'
        assert not any(b in text for b in BAD), f'{label}:\n{text[-3000:]}'
        if label.startswith('plant'):  # warm start: the first command is on time
            assert not re.search(r'effort_command: wrong_clock', text), text[-3000:]
    cut_wall, restore_wall = applied[1][0], applied[2][0]
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']

    reader = BagReader(bag)
    counts: dict[str, int] = {}
    for raw in reader.raw():
        counts[raw.topic] = counts.get(raw.topic, 0) + 1
    assert sum(counts.values()) == meta['message_count'] == reader.summary().statistics.message_count

    # the master side's topics crossed the link: their arrival minus stamp is the link delay
    mjs = bag_series(reader, '/master/joint_states')
    assert len(mjs) > 1000, counts
    lat = np.array([t - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) for t, m in mjs
                    if applied[0][0] + 0.3 < t < cut_wall - 0.1])
    # at least the link's delay (20 ms, sd 5 ms); above it, DDS and the recorder's own lag on a
    # loaded machine (log time is when the recorder took the message)
    assert np.percentile(lat, 10) > 0.010, np.percentile(lat, 10)
    # the cut: no master state arrives across the link while it lasts
    during = [t for t, _ in mjs if cut_wall + 0.3 < t < restore_wall]  # (the recorder's own lag)
    assert not during, f'{len(during)} messages crossed a cut link'
    after = [t for t, _ in mjs if t > restore_wall]
    assert after, 'nothing crossed the link after it was restored'
    # the slave controller (remote host) went to safe mode and back: the mode topic is in the
    # bag, and the controller's own log (its clock; the recorder may lag) says when
    recorded = {m.data for t, m in bag_series(reader, '/slave/controller/mode')}
    assert recorded == {'safe', 'normal'}, recorded
    modes = mode_log(logs / 'slave_controller.log')

    def mode_at(t: float) -> str:
        return ([m for tm, m in modes if tm <= t] or ['none'])[-1]

    # in safe mode by the watchdog timeout after the cut (or already: a stream stalled by
    # retransmissions just before it), normal again after the restore
    assert mode_at(cut_wall + WATCHDOG + 0.4) == 'safe', (cut_wall, modes)
    normal = [t for t, m in modes if m == 'normal' and t > cut_wall + WATCHDOG]
    assert normal, modes
    # the master side's safe period too, though the master controller is across the link:
    # every change is kept and sent once the link returns, stamped with its switch time
    assert {m.data for t, m in bag_series(reader, '/master/controller/mode')} >= {'safe', 'normal'}
    events = [(ts, word) for ts, word, _ in
              mode_events([m for _, m in bag_series(reader, '/master/controller/mode_events')])]
    assert any(word == 'safe' and cut_wall - 0.5 < ts < restore_wall + 0.5
               for ts, word in events), (cut_wall, restore_wall, events)
    # no start-up trip: the channel's delay at t = 0 (d_m(0) 0.3 s, d_s(0) 0.28 s, plus the
    # link's) is about the watchdog's timeout, but the watchdog arms only with the first
    # message, or once it is overdue (the start + d-bar + timeout). The two plants start on
    # their own, each once its endpoints have matched: a side whose other side began stepping
    # more than the timeout (less the link's delay) after its own start has had no message by
    # then and may trip, as `never connected`. Else each side is normal from the start to the
    # cut (a stream stalled by retransmissions just before it may trip it a moment early),
    # and a trip after messages flowed says `silent`.
    began = {side: next(log_time(ln) for ln in (logs / f'plant_{side}.log').read_text()
                        .splitlines() if 'graph connected; stepping' in ln)
             for side in ('master', 'slave')}
    skews = {}
    for side, other in (('master', 'slave'), ('slave', 'master')):
        evs = mode_events([m for _, m in bag_series(reader, f'/{side}/controller/mode_events')])
        assert evs and evs[0][1] == 'normal', (side, evs)
        skews[side] = began[other] - evs[0][0]  # (the first event: its first local state)
        early = [e for e in evs if e[1] == 'safe' and e[0] < cut_wall - 0.5]
        assert all(e[2]['reason'] == 'never connected' for e in early), (side, evs)
        if skews[side] < WATCHDOG - 0.1:
            assert not early, (side, skews[side], evs)
        late = [e for e in evs if e[1] == 'safe' and e[0] >= cut_wall - 0.5]
        assert all(e[2]['reason'] == 'silent' for e in late), (side, evs)
    # recovery: the sides track again (master states interpolated to the slave's stamps)
    def by_stamp(topic):
        rows = [(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, *m.position)
                for _, m in bag_series(reader, topic)]
        return np.array(sorted(rows))
    qm, qs = by_stamp('/master/joint_states'), by_stamp('/slave/joint_states')
    sel = (qs[:, 0] > restore_wall + 8.0) & (qs[:, 0] < restore_wall + 10.0)
    err = np.column_stack([np.interp(qs[sel, 0], qm[:, 0], qm[:, j]) - qs[sel, j]
                           for j in (1, 2)])
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    assert sel.sum() > 100
    flaps = sum(1 for _, m in modes if m == 'safe')
    assert np.all(rms < RECOVERED_RAD), (rms, flaps)
    entered = [t for t, m in modes if m == 'safe' and t > cut_wall]
    detect = ('already in safe mode at the cut (a stalled stream)' if mode_at(cut_wall) == 'safe'
              else f'safe mode after {entered[0] - cut_wall:.3f} s')
    # stable: both arms finite and bounded
    for side in ('master', 'slave'):
        q = np.array([m.position for _, m in bag_series(reader, f'/{side}/joint_states')])
        assert q.size and np.all(np.isfinite(q)) and np.abs(q).max() < 2 * np.pi, side
    ticks = {}
    for plant in ('plant_master', 'plant_slave'):
        text = (logs / f'{plant}.log').read_text()
        ticks[plant] = int(text.split(' missed ')[1].split(' of ')[1].split(' ')[0]) + 1
    m_rec, s_rec = counts.get('/master/joint_states', 0), counts.get('/slave/joint_states', 0)
    rows = [
        {'phase': f'link emulation: {link.backend}; QoS {reliability}', 'observed': ''},
        {'phase': 'delay 20 ms +- 5 ms (normal), 2 % loss, both ways',
         'observed': f'/master/joint_states recorded on the slave host, log time minus stamp '
                     f'(the link, DDS and the recorder\'s lag): p10 '
                     f'{np.percentile(lat, 10) * 1e3:.1f} ms, median {np.median(lat) * 1e3:.1f} ms, '
                     f'p99 {np.percentile(lat, 99) * 1e3:.1f} ms'},
        {'phase': f'link cut (loss 100 %) for {restore_wall - cut_wall:.2f} s',
         'observed': f'no message crossed; slave_controller {detect}, normal '
                     f'{normal[0] - restore_wall:.3f} s after '
                     'the restore'},
        {'phase': 'whole run (delivered / published)',
         'observed': f'/master/joint_states across the link {m_rec} of {ticks["plant_master"]} '
                     f'({100 * m_rec / ticks["plant_master"]:.1f} %); /slave/joint_states on its '
                     f'own host {s_rec} of {ticks["plant_slave"]}; lost: the samples queued '
                     'beyond the writers\' history while the link was cut, and what the '
                     'real-time readers skipped'},
        {'phase': 'start-up', 'observed': '; '.join(
            f'plant_{o} began stepping {skews[k]:+.3f} s from the {k} controller\'s first state'
            for k, o in (('master', 'slave'), ('slave', 'master')))
            + '; no start-up trip where that was under the watchdog timeout'},
        {'phase': 'stability', 'observed': 'both arms finite and within 2 pi rad throughout'},
        {'phase': 'recovery, 8-10 s after the restore',
         'observed': f'RMS q_m - q_s {rms[0]:.3f}, {rms[1]:.3f} rad (safe mode '
                     f'{scn.safety.safe_mode}); slave controller entered safe mode {flaps} '
                     'times in the run; master safe period in the robot-side bag'},
        {'phase': 'SIGINT to all six processes at the end',
         'observed': 'every one exited 0, no traceback; bag summary, metadata.yaml and '
                     f'the messages read agree ({meta["message_count"]})'},
    ]
    if frames:
        rows.append({'phase': 'link frames (linkem counts)', 'observed': '; '.join(
            f'{d}: forwarded {c["forwarded"]}, lost {c["dropped_loss"]}, cut {c["dropped_cut"]}'
            for d, c in frames.items())})
    for r in rows:
        record('network', f'test_two_hosts_over_an_impaired_link[{reliability}-{rep}]', r)
    (tmp_path / 'summary.yaml').write_text(yaml.safe_dump({'counts': counts, 'ticks': ticks}))
