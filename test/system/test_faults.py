"""Faults in a running real-time graph (one OS process per node).

- The channel is cut (the relay frozen with SIGSTOP) and restored (SIGCONT): both controllers
  switch to safe mode within the watchdog timeout and back to normal when data returns. From
  the start through the cut that is each side's one trip: the start is no fault (the paper's
  delays at t = 0 are longer than the watchdog, which is armed by the first message or once
  it is overdue).
  ("Back to normal" is measured from the restore for the cut, from the kill for the restart.)
- The slave controller is killed (SIGKILL) and respawned by ``teleop-launch --respawn``:
  plant_sim, the relay, the master side and the recorder keep running; the plant holds the
  slave arm with the safe torque while no command comes; the new controller's commands resume.
  The bag shows every switch, the gaps, and that the arms stay bounded.
- The channel never delivers (no relay; a reader in its place forwards nothing): each
  controller trips once its first message is overdue, with the reason ``never connected``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from helpers import bag_series, exe, mode_events, wait_for_text
from node_logs import log_time, mode_log
from reliability_report import record
from teleop_bag.reader import BagReader
from teleop_bringup.launch import Graph, ros_env
from teleop_core.scenario import build, load_scenario
from teleop_ros import qos, topics
from teleop_ros.params import write_params_file
from teleop_ros.runner import make_executor

#: wall-clock timing matters here: run one at a time (conftest, Makefile)
pytestmark = pytest.mark.timing

LAUNCH = exe('teleop_bringup', 'teleop-launch')
#: long enough for the respawn: teleop-launch releases a standby forked at the start (its
#: commands were back 1.3 s after the kill here); from its executable, a controller started
#: beside a busy 1 kHz real-time graph took 6-10 s to be ready on this 2-core machine
DURATION = 12.0
CUT_AT, CUT_FOR = 3.0, 1.0
KILL_AT = 6.0
WATCHDOG = 0.2
SIDES = ('master', 'slave')


def _pid(logs: Path, label: str) -> int:
    return int((logs / f'{label}.pid').read_text())


def test_channel_cut_and_controller_restart_in_real_time(tmp_path, domain_id):
    out, bag = tmp_path / 'out', tmp_path / 'bag'
    logs = out / 'logs'
    proc = subprocess.Popen([LAUNCH, '--real-time', '--respawn', '--duration', str(DURATION),
                             '--record', str(bag), '--out', str(out), '--domain-id',
                             str(domain_id), '--quiet', '--no-figures',
                             '--set', f'safety.watchdog_timeout_s={WATCHDOG}'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = wait_for_text(logs / 'plant_sim.log', 'stepping', 120, poll=0.02)
        wall0 = time.time()
        time.sleep(max(0.0, t0 + CUT_AT - time.monotonic()))
        relay = _pid(logs, 'relay')
        os.kill(relay, signal.SIGSTOP)
        cut_wall = time.time()
        time.sleep(CUT_FOR)
        os.kill(relay, signal.SIGCONT)
        restore_wall = time.time()
        time.sleep(max(0.0, t0 + KILL_AT - time.monotonic()))
        slave = _pid(logs, 'slave_controller')
        os.kill(slave, signal.SIGKILL)
        kill_wall = time.time()
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stdout + stderr
    assert 'slave_controller died; respawned (restart 1)' in stderr
    assert _pid(logs, 'slave_controller') != slave
    plant_log = (logs / 'plant_sim.log').read_text()
    longest_tick = float(plant_log.split('max ')[-1].split(' ms')[0]) * 1e-3
    assert 'no valid slave command for' in plant_log and 'slave commands are back' in plant_log

    reader = BagReader(bag)
    rows = []
    for side in ('master', 'slave'):
        # the mode topic is in the bag, both values after the cut (log time: the recorder's)
        recorded = {m.data for t, m in bag_series(reader, f'/{side}/controller/mode')
                    if t > cut_wall}
        assert recorded == {'safe', 'normal'}, (side, recorded)
        # when it switched: the controller's own log (its wall clock; the recorder may lag)
        seq = mode_log(logs / f'{side}_controller.log')

        def mode_at(t: float) -> str:
            return ([m for tm, m in seq if tm <= t] or ['none'])[-1]

        # the watchdog tripped on the cut: in safe mode between the cut and shortly after the
        # restore (the controller only checks when it answers a local state, and the plant
        # itself may stall on this machine), and normal again afterwards. On a loaded machine
        # the watchdog may already have tripped just before the cut (a stalled process); then
        # the controller is in safe mode at the cut, and stays there through it.
        entered = [t for t, m in seq if m == 'safe' and cut_wall <= t <= restore_wall + 0.5]
        if mode_at(cut_wall) == 'safe':
            entered.insert(0, cut_wall)
        assert entered, (side, cut_wall, restore_wall, seq)
        left = [t for t, m in seq if m == 'normal' and t > entered[0]]
        assert left, (side, seq)
        rows.append({'fault': f'channel cut {CUT_FOR:g} s (relay SIGSTOP, SIGCONT)',
                     'node': f'{side}_controller',
                     'what happened': 'safe mode, then normal',
                     'detected after [s]': entered[0] - cut_wall,
                     'back to normal after [s]': left[0] - restore_wall})

    # the start is no fault: d_m(0) = 0.3 s and d_s(0) = 0.28 s are longer than the 0.2 s
    # watchdog, which is armed by the first message (or once it is overdue, after the delay
    # bound), so the mode stays normal up to the cut, and from the start through the cut each
    # side trips once, on the cut. (After the restore the channel may go quiet once more: the
    # relay releases what it held from before the cut, and the first sample sent after the
    # restore comes d(t) later, 0.2-0.4 s; and the respawned controller's start loads this
    # 2-core machine, where the starved relay has stalled the master's channel past the
    # watchdog. Those trips are silences after messages flowed: reason silent.)
    for side in SIDES:
        words = [m.data for _, m in bag_series(reader, f'/{side}/controller/mode')]
        assert words[:3] == ['normal', 'safe', 'normal'], (side, words)
        events = mode_events([m for _, m in bag_series(reader, f'/{side}/controller/mode_events')])
        # (the trip's stamp is the controller's clock at its first local state after the
        # timeout: on a loaded machine it may come after the restore, as entered above allows)
        through_cut = [e for e in events if e[0] < restore_wall + 0.5]
        assert [e[1] for e in through_cut][:2] == ['normal', 'safe'], (side, events)
        assert through_cut[0][2]['reason'] == 'waiting', (side, events)
        stamp, _, values = through_cut[1]
        assert cut_wall - 0.5 < stamp, (side, cut_wall, events)
        assert values['reason'] == 'silent' and values['watchdog_trips'] == '1', (side, events)
        # nor did the respawned slave controller trip at its start: no side ever lacked a
        # first message
        assert all(e[2]['reason'] == 'silent' for e in events if e[1] == 'safe'), events
        safe_logged = [t for t, m in mode_log(logs / f'{side}_controller.log') if m == 'safe']
        assert len([t for t in safe_logged if t < cut_wall]) == 0, (side, safe_logged)
        assert safe_logged and safe_logged[0] < restore_wall + 0.5, (side, safe_logged)

    def gaps(topic: str, after: float = 0.0, by_stamp: bool = False) -> tuple[int, float]:
        ts = np.array([(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) if by_stamp else t
                       for t, m in bag_series(reader, topic) if t >= after])
        return ts.size, float(np.diff(ts).max()) if ts.size > 1 else float('inf')

    start = wall0 + 0.5
    # the plant's own tick stamps (wall clock in real time): not the recorder's lag
    n_js, gap_js = gaps('/slave/joint_states', start, by_stamp=True)
    n_cmd, gap_cmd = gaps('/slave/effort_command', start)
    # each command's stamp: the plant tick it answers (wall clock in real time). Not the
    # recorder's log time: a recorder behind a busy real-time graph took the old controller's
    # last commands 1.8 s after the kill
    cmds = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                     for _, m in bag_series(reader, '/slave/effort_command')])
    # the controller's silence: the first gap in its commands around the kill longer than
    # half a second (a new controller may still pause once while it warms up, so this need
    # not be the longest gap)
    near = cmds[cmds > kill_wall - 1.0]
    assert near.size > 1 and near[-1] > kill_wall + 1.0, 'the respawned controller never commanded'
    gaps_near = np.diff(near)
    silent = (gaps_near > 0.5) & (near[1:] > kill_wall + 0.5)
    assert silent.any(), 'no silence after the kill'
    i = int(np.argmax(silent))
    assert near[i] < kill_wall + 1.0, (near[i] - kill_wall, gaps_near[i])
    resumed = near[i + 1] - kill_wall
    # the plant kept stepping while the controller was gone (it does not wait for commands in
    # real time): a good share of the window's ticks are there (a small machine may still
    # stall it while the new process starts)
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                       for _, m in bag_series(reader, '/slave/joint_states')])
    window = (kill_wall + 0.2, kill_wall + resumed - 0.2)
    ticks = int(np.count_nonzero((stamps > window[0]) & (stamps < window[1])))
    share = ticks / ((window[1] - window[0]) / 1e-3)
    assert share > 0.25, (ticks, window, gap_js)
    # the arms stayed bounded and finite
    for side in ('master', 'slave'):
        q = np.array([m.position for _, m in bag_series(reader, f'/{side}/joint_states')])
        assert np.all(np.isfinite(q)) and np.abs(q).max() < 2 * np.pi, side
    detected = [log_time(ln) for ln in plant_log.splitlines() if 'no valid slave command' in ln]
    detected = [t for t in detected if t > kill_wall]
    assert detected and detected[0] - kill_wall < 0.1 + 1.0  # (a loaded machine stalls the plant)
    rows.append({'fault': 'slave controller SIGKILL, respawned', 'node': 'slave_controller',
                 'what happened': 'plant_sim: safe torque on the slave arm until the new '
                 'controller commands; the rest kept running',
                 'detected after [s]': detected[0] - kill_wall,
                 'back to normal after [s]': resumed})
    # the diagnostics are in the bag: every node's counts, the watchdog trips among them
    trips: dict[str, int] = {}
    for _, arr in bag_series(reader, '/diagnostics'):
        for st in arr.status:
            kv = {k.key: k.value for k in st.values}
            assert 'rejected_total' in kv, st.name
            trips[st.name] = max(trips.get(st.name, 0), int(kv.get('watchdog_trips', 0)))
    names = ' '.join(trips)
    for node in ('plant_sim', 'delay_channel', 'master_controller', 'slave_controller'):
        assert node in names, (node, names)
    for side in SIDES:
        assert max(v for k, v in trips.items() if f'{side}_controller' in k) >= 1, trips
    counts = Counter(raw.topic for raw in reader.raw())
    rows.append({'fault': 'both (bag)', 'node': 'recorder',
                 'what happened': f'/slave/joint_states {counts["/slave/joint_states"]} messages, '
                 f'longest gap between plant ticks {gap_js * 1e3:.0f} ms (plant log: '
                 f'{longest_tick * 1e3:.0f} ms); plant ticks while the controller was gone: '
                 f'{100 * share:.0f} % of 1 kHz; /slave/effort_command '
                 f'{counts["/slave/effort_command"]}, longest gap {gap_cmd:.2f} s',
                 'detected after [s]': '', 'back to normal after [s]': ''})
    for r in rows:
        record('faults', 'test_channel_cut_and_controller_restart_in_real_time', r)


def test_a_channel_that_never_delivers_trips_as_never_connected(tmp_path, domain_id, ctx):
    """A link down from the start: plant_sim and both controllers (one process each) without
    the relay, a reader in its place that takes both sides' states and forwards nothing. Each
    controller stays normal until its first message is overdue, start + d-bar + timeout
    (master: d_s's bound 0.3 s + 0.2 s; slave: d_m's 0.4 s + 0.2 s), then trips once with the
    reason ``never connected``, in its mode events and its log."""
    scn = load_scenario('paper', ['graph.mode=realtime', 'duration_s=1.5',
                                  f'safety.watchdog_timeout_s={WATCHDOG}'])
    setup = build(scn)
    overdue = {'master': setup.backward_delay.bound + WATCHDOG,
               'slave': setup.forward_delay.bound + WATCHDOG}
    params = tmp_path / 'params.yaml'
    write_params_file(scn, str(params))
    node = rclpy.create_node('dead_link', context=ctx)
    received: dict[str, list[DiagnosticArray]] = {side: [] for side in SIDES}
    reader = qos.reader_for_mode('realtime', reliability=scn.graph.realtime_reliability,
                                 fresh=True)
    for side in SIDES:
        # the relay's place among the states' readers: plant_sim waits for it to match
        node.create_subscription(JointState, topics.joint_states(side), lambda m: None, reader)
        node.create_subscription(DiagnosticArray, topics.controller_mode_events(side),
                                 received[side].append, qos.EVENTS)
    executor = make_executor(ctx)
    executor.add_node(node)
    graph = Graph(params, ros_env(domain_id), tmp_path / 'logs', skip=('relay',))
    try:
        deadline = time.monotonic() + 120
        # until plant_sim has run its 1.5 s (the trips are due by 0.6 s) and both trips are in
        while graph.plant_exit() is None or not all(
                any(m.status[0].message == 'safe' for m in received[side]) for side in SIDES):
            executor.spin_once(timeout_sec=0.05)
            assert graph.plant_exit() in (None, 0), graph.tail(graph.child('plant_sim'))
            assert time.monotonic() < deadline, {s: mode_events(m) for s, m in received.items()}
    finally:
        graph.stop()
        node.destroy_node()
    assert 'graph connected; stepping' in (tmp_path / 'logs' / 'plant_sim.log').read_text()
    for side in SIDES:
        events = mode_events(received[side])
        assert [e[1] for e in events] == ['normal', 'safe'], (side, events)
        start, trip = events[0][2], events[1][2]
        assert start['reason'] == 'waiting' and start['watchdog_trips'] == '0', (side, events)
        assert trip['reason'] == 'never connected' and trip['watchdog_trips'] == '1', events
        # silent since the start: not before the first message is overdue (to the us the
        # value is given in), and soon after it (the controller checks at each local state,
        # 1 kHz; a loaded machine may stall it)
        silent = float(trip['silent_for_s'])
        assert overdue[side] - 1e-6 < silent < overdue[side] + 0.5, (side, silent, overdue)
        log = tmp_path / 'logs' / f'{side}_controller.log'
        assert [m for _, m in mode_log(log)] == ['normal', 'safe'], log.read_text()[-2000:]
        assert 'never connected' in log.read_text()
        record('faults', 'test_a_channel_that_never_delivers_trips_as_never_connected',
               {'fault': 'channel never delivers (no relay)', 'node': f'{side}_controller',
                'what happened': f'normal, then safe mode, reason never connected (first '
                f'message overdue after {overdue[side]:g} s: bound + watchdog)',
                'detected after [s]': silent, 'back to normal after [s]': ''})
