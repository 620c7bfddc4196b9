"""Benchmarks of the ROS graph (imported by bench.py): bare rclpy round trip, lock-step real-time
factor, real-time jitter and deadlines, delay accuracy."""

from __future__ import annotations

import json
import random
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from teleop_bringup.launch import NODES, executable, plant_labels, ros_env, run
from teleop_core.scenario import apply_overrides, load_scenario
from teleop_ros.params import write_params_file

HERE = Path(__file__).resolve().parent


def _domain() -> int:
    return random.randint(150, 230)


def _last_json(out: str) -> dict[str, Any]:
    """The one JSON line a bench script prints last."""
    return json.loads(out.strip().splitlines()[-1])


def _script(name: str, *args: str, env: dict[str, str] | None = None,
            timeout: float = 120) -> dict[str, Any]:
    """Run ``bench/<name>`` with ``args`` to its end; its last JSON line."""
    return _last_json(subprocess.run([sys.executable, str(HERE / name), *args], env=env,
                                     capture_output=True, text=True, timeout=timeout).stdout)


def bare_round_trip(count: int = 3000) -> dict[str, float]:
    env = ros_env(_domain())
    echo = subprocess.Popen([sys.executable, str(HERE / 'pingpong.py'), 'echo'], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        return _script('pingpong.py', 'ping', str(count), env=env)
    finally:
        echo.terminate()
        echo.wait(10)


def publish_cost(profile: str, count: int = 4000) -> dict[str, float]:
    """bench/publish_cost.py's figures with the Fast DDS profile file ``profile``."""
    env = {**ros_env(_domain()), 'FASTRTPS_DEFAULT_PROFILES_FILE': profile}
    sub = subprocess.Popen([sys.executable, str(HERE / 'publish_cost.py'), 'sub', str(count)],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        res = _script('publish_cost.py', 'pub', str(count), env=env)
    finally:
        taken = sub.communicate(timeout=30)[0]
    got = _last_json(taken)
    res.update(take_cpu_us=got['cpu_us'], take_switches=got['switches'])
    return res


def publish_cost_in_process(count: int = 4000) -> dict[str, float]:
    """bench/publish_cost.py ``both``: publisher and subscriber in one process (as within a
    site), the testbed's profile: CPU per message of both ends together."""
    from teleop_ros.runner import DDS_PROFILE
    env = {**ros_env(_domain()), 'FASTRTPS_DEFAULT_PROFILES_FILE': DDS_PROFILE}
    return _script('publish_cost.py', 'both', str(count), env=env)


def publish_costs(reps: int) -> tuple[dict[str, float], dict[str, float]]:
    """Per-publish cost with the testbed's profile and with the same profile less its nack
    suppression (Fast DDS's default, 0), alternated; medians."""
    from teleop_ros.runner import DDS_PROFILE
    text = Path(DDS_PROFILE).read_text()
    without = re.sub(r'\s*<nackSupressionDuration>.*?</nackSupressionDuration>', '', text)
    assert without != text
    runs: dict[str, list[dict[str, float]]] = {'ours': [], 'none': []}
    with tempfile.TemporaryDirectory() as tmp:
        plain = Path(tmp) / 'no_nack_suppression.xml'
        plain.write_text(without)
        for _ in range(reps):
            runs['ours'].append(publish_cost(DDS_PROFILE))
            runs['none'].append(publish_cost(str(plain)))
    keys = ('cpu_us', 'switches', 'take_cpu_us', 'take_switches')
    return tuple({k: statistics.median(r[k] for r in runs[w]) for k in keys}
                 for w in ('ours', 'none'))  # type: ignore[return-value]


def relay_hop() -> dict[str, float]:
    """Median one-way latency of one hop through delay_channel's relay (zero delay, lock-step)
    and through a bare rclpy relay, measured by the same pinger."""
    out = {}
    for label in ('bare', 'ours'):
        env = ros_env(_domain())
        if label == 'bare':
            relay = subprocess.Popen([sys.executable, str(HERE / 'relay_hop.py'), 'bare'], env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        else:
            relay = subprocess.Popen([str(executable('delay_channel', 'relay')), '--ros-args',
                                      '-p', 'delay.forward.kind:=constant',
                                      '-p', 'delay.forward.offset_s:=0.0',
                                      '-p', 'delay.backward.kind:=constant',
                                      '-p', 'delay.backward.offset_s:=0.0',
                                      # (the pinger sends a plain joint state)
                                      '-p', 'graph.lockstep_input:=false'], env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            out[label] = _script('relay_hop.py', 'ping', '3000', env=env)
        finally:
            relay.terminate()
            relay.wait(10)
    return out


def graph_alone(duration: float, mode: str = 'lockstep', priority: int = 0,
                over: tuple[str, ...] = (), per_side: bool = False,
                sites: bool = False) -> dict[str, float]:
    """The four node processes and nothing else; figures from plant_sim's own report.
    ``per_side``: a plant process per side (the master's report; the two step together
    within the relay's lookahead). ``sites``: a process per site (graph.sites: each side's
    plant and controller in one) and the relay, three processes."""
    scn = load_scenario('paper', [f'duration_s={duration!r}', f'graph.mode={mode}',
                                  f'graph.realtime_priority={priority}', *over])
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        write_params_file(scn, str(params))
        env = ros_env(_domain())
        site = [str(executable('teleop_bringup', 'site'))]
        procs = [subprocess.Popen([str(executable(pkg, exe)), '--ros-args', '--params-file',
                                   str(params)], env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True)
                 for pkg, exe in NODES[1:] if not sites or exe == 'relay']
        plant_cmd = [str(executable(*NODES[0])), '--ros-args', '--params-file', str(params)]
        if sites:
            procs.append(subprocess.Popen(
                [*site, 'slave', '--ros-args', '--params-file', str(params)],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT))
            plant_cmd = [*site, 'master', '--ros-args', '--params-file', str(params)]
        elif per_side:
            procs.append(subprocess.Popen(
                [*plant_cmd, '-p', 'graph.plant_sides:=slave', '-r', '__node:=plant_slave'],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT))
            plant_cmd += ['-p', 'graph.plant_sides:=master', '-r', '__node:=plant_master']
        plant = subprocess.run(plant_cmd, env=env, capture_output=True, text=True, timeout=600)
        if per_side or sites:
            procs[-1].wait(30)  # the slave's plant ends within the lookahead of the master's
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(10)
    log = plant.stdout + plant.stderr
    out: dict[str, float] = {}
    m = re.search(r'real-time factor ([0-9.]+)', log)
    if m:
        out['rtf'] = float(m.group(1))
    m = re.search(r'tick period p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, max ([0-9.]+) ms, '
                  r'missed (\d+) of (\d+)', log)
    if m:
        out.update(p50_ms=float(m.group(1)), p99_ms=float(m.group(2)), max_ms=float(m.group(3)),
                   missed=int(m.group(4)), ticks=int(m.group(5)))
    m = re.search(r'jitter \|period - [0-9.]+ ms\| p50 ([0-9.]+) ms, p99 ([0-9.]+) ms', log)
    if m:
        out.update(jit50_ms=float(m.group(1)), jit99_ms=float(m.group(2)))
    m = re.search(r'tick work p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, max ([0-9.]+) ms; (\d+) '
                  r'garbage collections \((\d+) of the oldest generation\), ([0-9.]+) ms in '
                  r'all, longest ([0-9.]+) ms; this process used (\d+)% of one core; the '
                  r"machine's (\d+) cores were (\d+)% busy", log)
    if m:
        g = m.groups()
        out.update(work50_ms=float(g[0]), work99_ms=float(g[1]), workmax_ms=float(g[2]),
                   gc_n=int(g[3]), gc_old=int(g[4]), gc_ms=float(g[5]), gc_max_ms=float(g[6]),
                   cpu=int(g[7]) / 100, cores=int(g[8]), busy=int(g[9]) / 100)
    return out


def bare_loop(seconds: float = 10.0) -> dict[str, float]:
    """The machine's floor for a 1 kHz loop (bench/bare_loop.py: no ROS, no other process):
    jitter p50, p99 and the longest period [ms], and the periods over 2 ms."""
    return _script('bare_loop.py', repr(seconds), timeout=seconds + 60)


def _plant_log(scn: Any, logs: Path) -> str:
    return (logs / f'{plant_labels(scn.graph.plant_per_side, scn.graph.sites)[0]}.log').read_text()


def lockstep_with_observer(duration: float, foxglove: bool = False,
                           over: tuple[str, ...] = ()) -> float:
    scn = load_scenario('paper', [f'duration_s={duration!r}', *over])
    scn = apply_overrides(scn, ['graph.expected_observers=1'])
    with tempfile.TemporaryDirectory() as tmp:
        status, _ = run(scn, Path(tmp), _domain(), quiet=True,
                        foxglove_port=0 if foxglove else None)
        log = _plant_log(scn, Path(tmp) / 'logs')
    m = re.search(r'real-time factor ([0-9.]+)', log)  # stepping only, as graph_alone
    return float(m.group(1)) if status == 0 and m else float('nan')


def lockstep_recorded(duration: float, over: tuple[str, ...] = ()) -> float:
    """RTF of the lock-step graph with the recorder writing every topic (teleop-launch
    --record): plant_sim's stepping figure, as graph_alone."""
    from teleop_bringup.launch import run_recorded
    scn = load_scenario('paper', [f'duration_s={duration!r}', *over])
    scn = apply_overrides(scn, ['graph.expected_observers=1'])  # the recorder, as --record
    with tempfile.TemporaryDirectory() as tmp:
        status = run_recorded(scn, Path(tmp), Path(tmp) / 'bag', _domain(), quiet=True)
        log = _plant_log(scn, Path(tmp) / 'logs')
    m = re.search(r'real-time factor ([0-9.]+)', log)
    return float(m.group(1)) if status == 0 and m else float('nan')


def launch_phases(duration: float = 0.5, exec_nodes: bool = False) -> dict[str, float]:
    """teleop-launch as a user runs it: wall time from the command to plant_sim's step 0
    (process start, imports, discovery), the stepping, and from the last step to the exit.
    ``exec_nodes``: the nodes from their executables (--exec-nodes), not forked."""
    import time
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.time()
        p = subprocess.run(['teleop-launch', '--duration', repr(duration), '--out', tmp,
                            '--domain-id', str(_domain()), '--no-figures', '--quiet',
                            *(['--exec-nodes'] if exec_nodes else [])],
                           capture_output=True, text=True, timeout=300)
        total = time.time() - t0
        log = (Path(tmp) / 'logs' / 'plant_sim.log').read_text()
    stamp = {k: float(re.search(r'\[(\d+\.\d+)\] \[plant_sim\]: ' + pat, log).group(1))
             for k, pat in (('start', 'graph connected'), ('end', 'done:'))}
    if p.returncode != 0:
        return {}
    return {'to_step0_s': stamp['start'] - t0, 'stepping_s': stamp['end'] - stamp['start'],
            'after_s': t0 + total - stamp['end'], 'total_s': total}


def delay_accuracy(duration: float) -> dict[str, float]:
    """Applied minus requested delay per forwarded message: lock-step (in-process, on the grid)
    and real time (multi-process, wall clock)."""
    from teleop_bringup.inprocess import run_graph

    res = run_graph('paper', [f'duration_s={duration!r}'], domain_id=_domain())
    ok = res.t - res.d_m >= 0.0  # from the first real sample on (before it: the initial state)
    err_ls = (res.t - res.t[np.maximum(res.idx_f, 0)] - res.d_m)[ok]
    scn = load_scenario('paper', [f'duration_s={duration!r}', 'graph.mode=realtime',
                                  'graph.realtime_priority=80'])
    scn = apply_overrides(scn, ['graph.expected_observers=1'])
    with tempfile.TemporaryDirectory() as tmp:
        status, rt = run(scn, Path(tmp), _domain(), quiet=True)
    pairs = []
    if rt is not None:
        for side in ('master', 'slave'):
            pairs += rt.extra['delay_pairs'][side]
    e = np.array([a - r for r, a in pairs]) if pairs else np.array([np.nan])
    return {'lockstep_min_ms': float(err_ls.min() * 1e3), 'lockstep_max_ms': float(err_ls.max() * 1e3),
            'rt_p50_ms': float(np.percentile(e, 50) * 1e3), 'rt_p99_ms': float(np.percentile(e, 99) * 1e3),
            'rt_messages': int(e.size)}


def validation_cost(n: int = 20000) -> dict[str, float]:
    """Per-message cost [s] of the input checks, beside one step of the control law."""
    import timeit

    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from teleop_ros.controller_node import ControllerNode
    from teleop_ros.conversions import joint_names, make_joint_state, make_wrench
    from teleop_ros.params import scenario_params
    ctx = Context()
    rclpy.init(context=ctx, domain_id=_domain())
    try:
        params = [Parameter(k, value=v) for k, v in scenario_params(load_scenario('paper')).items()
                  if not (isinstance(v, list) and not v)]
        node = ControllerNode('slave', context=ctx, parameter_overrides=params)
        g, names = node.guard, joint_names('slave', 2)
        js = make_joint_state(names, 0.5, np.array([0.1, 0.2]), np.array([0.0, 0.1]), np.zeros(2))
        w = make_wrench('tool', 0.5, np.array([1.0, 2.0]))
        q = np.array([0.1, 0.2])
        out = {
            'state': timeit.timeit(lambda: (g.stamp_ok('/t', js.header.stamp, monotonic=False),
                                            g.joint_values('/t', js, names)), number=n) / n,
            'wrench': timeit.timeit(lambda: g.force('/t', w), number=n) / n,
            'law': timeit.timeit(lambda: node.controller.step(q, q, node.controller.state_payload(q, q), np.zeros(2)), number=n) / n,
        }
        node.destroy_node()
        return out
    finally:
        rclpy.try_shutdown(context=ctx)


def codec_cost(n: int = 20000) -> dict[str, float]:
    """Per-message cost [s] of building and serializing a JointState and of decoding one:
    teleop_ros.wire (what the nodes do) against rclpy's message objects."""
    import timeit

    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    from teleop_ros import wire
    from teleop_ros.conversions import joint_names, joint_state_bytes, make_joint_state
    names = joint_names('master', 2)
    q, qd = np.array([0.1, 0.2]), np.array([0.0, 0.1])
    data = joint_state_bytes(names, 0.5, q, qd, q)
    return {
        'wire_encode': timeit.timeit(lambda: joint_state_bytes(names, 0.5, q, qd, q), number=n) / n,
        'wire_decode': timeit.timeit(lambda: wire.decode_joint_state(data), number=n) / n,
        'rclpy_encode': timeit.timeit(lambda: serialize_message(make_joint_state(names, 0.5, q, qd, q)),
                                      number=n) / n,
        'rclpy_decode': timeit.timeit(lambda: deserialize_message(data, JointState), number=n) / n,
    }


def _median_run(runs: list[dict[str, float]]) -> dict[str, float]:
    """Each figure's median over the runs (a figure a run lacks counts as NaN)."""
    keys = {k for r in runs for k in r}
    return {k: float(np.median([r.get(k, float('nan')) for r in runs])) for k in keys}


def rows(reps: int) -> list[dict[str, str]]:
    from rows import row
    bare = [bare_round_trip() for _ in range(max(1, reps // 3))]
    rtt = statistics.median(b['median_s'] for b in bare)
    p99 = statistics.median(b['p99_s'] for b in bare)
    per_s = statistics.median(b['per_s'] for b in bare)
    ls = [graph_alone(5.0) for _ in range(max(1, reps // 3))]
    rtf = statistics.median(x.get('rtf', float('nan')) for x in ls)
    step = 1e-3 / rtf  # wall per 1 ms step [s]
    one = [graph_alone(5.0, over=('graph.lookahead=false',)) for _ in range(max(1, reps // 3))]
    rtf_one = statistics.median(x.get('rtf', float('nan')) for x in one)
    split = [graph_alone(5.0, per_side=True) for _ in range(max(1, reps // 3))]
    rtf_split = statistics.median(x.get('rtf', float('nan')) for x in split)
    sited = [graph_alone(5.0, sites=True) for _ in range(max(1, reps // 3))]
    rtf_sites = statistics.median(x.get('rtf', float('nan')) for x in sited)
    obs = statistics.median(lockstep_with_observer(5.0) for _ in range(max(1, reps // 3)))
    fox = statistics.median(lockstep_with_observer(5.0, foxglove=True)
                            for _ in range(max(1, reps // 3)))
    recd = statistics.median(lockstep_recorded(5.0) for _ in range(max(1, reps // 3)))
    recd_sites = statistics.median(lockstep_recorded(5.0, over=('graph.sites=true',))
                                   for _ in range(max(1, reps // 3)))
    nan = float('nan')
    phases = [launch_phases() for _ in range(max(1, reps // 2))]
    ph = {k: statistics.median(x.get(k, nan) for x in phases) for k in
          ('to_step0_s', 'stepping_s', 'after_s', 'total_s')}
    ex = [launch_phases(exec_nodes=True) for _ in range(max(1, reps // 2))]
    ph_exec = {k: statistics.median(x.get(k, nan) for x in ex) for k in ('to_step0_s', 'total_s')}
    # normal scheduling with the default graph.nice (5) and with 0, alternated, and the
    # machine's floor (a bare loop alone) between them
    pairs, floors = [], []
    for _ in range(max(2, reps // 2)):
        pairs.append((graph_alone(10.0, 'realtime'),
                      graph_alone(10.0, 'realtime', over=('graph.nice=0',))))
        floors.append(bare_loop(10.0))
    rt = _median_run([a for a, _ in pairs])
    rt0 = _median_run([b for _, b in pairs])
    floor = _median_run(floors)
    rtp = graph_alone(10.0, 'realtime', priority=80)
    hop = relay_hop()
    pc_ours, pc_none = publish_costs(max(2, reps // 2))
    pc_in = _median_run([publish_cost_in_process() for _ in range(max(2, reps // 2))])
    acc = delay_accuracy(5.0)
    val = validation_cost()
    cod = codec_cost()
    us = {k: v * 1e6 for k, v in cod.items()}
    return [
        row('wire codec per JointState (2 joints): build + serialize, decode (teleop_ros.wire)',
            f"{us['wire_encode']:.1f} us, {us['wire_decode']:.1f} us",
            f"rclpy message objects {us['rclpy_encode']:.1f} us, {us['rclpy_decode']:.1f} us",
            f"{(us['rclpy_encode'] + us['rclpy_decode']) / (us['wire_encode'] + us['wire_decode']):.1f}x "
            'cheaper'),
        row('input validation per message (stamp, count, names, finite, limits)',
            f"JointState {val['state'] * 1e6:.1f} us, WrenchStamped {val['wrench'] * 1e6:.1f} us",
            f"one step of the proposed law {val['law'] * 1e6:.1f} us",
            f"{val['state'] / val['law']:.2f}x the law per state"),
        row('one reliable publish (JointState, 2 kHz, one subscriber in another process): CPU of '
            'the publishing process, all threads (the testbed\'s Fast DDS profile)',
            f"{pc_ours['cpu_us']:.1f} us, {pc_ours['switches']:.2f} voluntary thread switches",
            f"without its nack suppression (Fast DDS's 0): {pc_none['cpu_us']:.1f} us, "
            f"{pc_none['switches']:.2f} switches", f"{pc_none['cpu_us'] / pc_ours['cpu_us']:.2f}x "
            'cheaper'),
        row('taking that message in the subscribing process (EventsExecutor, raw bytes, a '
            'callback that counts): CPU of the process, all threads',
            f"{pc_ours['take_cpu_us']:.1f} us, {pc_ours['take_switches']:.2f} voluntary thread "
            'switches', f"the publish above {pc_ours['cpu_us']:.1f} us",
            f"{pc_ours['take_cpu_us'] / pc_ours['cpu_us']:.1f}x a publish"),
        row('the same message published and taken in one process (as within a site, '
            'graph.sites): CPU of the process, both ends',
            f"{pc_in['cpu_us']:.1f} us, {pc_in['switches']:.2f} voluntary thread switches",
            f"across two processes: publish {pc_ours['cpu_us']:.1f} us + take "
            f"{pc_ours['take_cpu_us']:.1f} us",
            f"{(pc_ours['cpu_us'] + pc_ours['take_cpu_us']) / pc_in['cpu_us']:.1f}x cheaper "
            '(the 2 kHz sleeps\' own wake-ups in every figure)'),
        row('bare rclpy: two-process publish/answer round trip (JointState)',
            f'median {rtt * 1e6:.0f} us, p99 {p99 * 1e6:.0f} us, {per_s:,.0f}/s',
            bar='the reference for the rows below'),
        row('lock-step graph, 4 processes, 1 kHz, paper scenario (5 s), relay lookahead',
            f'RTF {rtf:.2f} ({step * 1e3:.2f} ms per step)', f'bare round trip {rtt * 1e3:.3f} ms',
            f'{step / rtt:.1f} round trips per step', 'RTF >= 1.5'),
        row('the same, relay one step at a time (graph.lookahead: false)', f'RTF {rtf_one:.2f}',
            f'lookahead RTF {rtf:.2f}', f'lookahead {rtf / rtf_one:.2f}x faster'),
        row('the same, a plant process per side (graph.plant_per_side: 5 processes, the two '
            'loops in parallel)', f'RTF {rtf_split:.2f}', f'one plant RTF {rtf:.2f}',
            f'{rtf_split / rtf:.2f}x'),
        row('the same, a process per site (graph.sites: 3 processes, each side\'s plant and '
            'controller in one, and the relay)', f'RTF {rtf_sites:.2f} '
            f'({1.0 / rtf_sites:.2f} ms per step)', f'4 processes RTF {rtf:.2f}',
            f'{rtf_sites / rtf:.2f}x', 'RTF >= 1.5 (for the 4-process graph)'),
        row('the same with the collector observing 10 topics (teleop-launch)', f'RTF {obs:.2f}',
            f'graph alone RTF {rtf:.2f}', f'{obs / rtf:.2f}x'),
        row('the same with the Foxglove live server on (teleop-launch --foxglove, no client)',
            f'RTF {fox:.2f}', f'collector alone RTF {obs:.2f}', f'{fox / obs:.2f}x',
            'within 10 %'),
        row('teleop-launch --duration 0.5 (lock-step, 4 node processes forked from the launcher, '
            'and the collector)',
            f"command to step 0: {ph['to_step0_s']:.2f} s; stepping {ph['stepping_s']:.2f} s; "
            f"last step to exit {ph['after_s']:.2f} s; total {ph['total_s']:.2f} s",
            f"--exec-nodes (from the executables): step 0 {ph_exec['to_step0_s']:.2f} s, total "
            f"{ph_exec['total_s']:.2f} s",
            f"step 0 {ph_exec['to_step0_s'] / ph['to_step0_s']:.2f}x sooner",
            'step 0 within 2 s'),
        row('the same with the recorder writing every topic (teleop-launch --record)',
            f'RTF {recd:.2f}', f'graph alone RTF {rtf:.2f}', f'{recd / rtf:.2f}x', 'RTF >= 1.0'),
        row('the same with a process per site (graph.sites) and the recorder',
            f'RTF {recd_sites:.2f}', f'4 processes and the recorder RTF {recd:.2f}',
            f'{recd_sites / recd:.2f}x', 'RTF >= 1.0'),
        *[row(f'real time, 1 kHz plant timer (10 s), {label}: control period',
              f"jitter p50 {r.get('jit50_ms', nan):.3f} ms, p99 {r.get('jit99_ms', nan):.3f} ms; "
              f"period max {r.get('max_ms', nan):.1f} ms, {r.get('missed', nan):.0f} of {r.get('ticks', nan):.0f} "
              'missed (period > 2 ms)', f'bare round trip {rtt * 1e3:.3f} ms',
              f"p99 jitter = {r.get('jit99_ms', nan) * 1e-3 / rtt:.1f} round trips", bar)
          for label, r, bar in (
              (f'normal scheduling, relay and controllers at niceness 5 (graph.nice, the '
               f'default; medians of {len(pairs)} runs)', rt,
               'jitter p99 <= 0.5 ms, none over 2 ms'),
              ('plant and relay SCHED_FIFO 80', rtp, 'jitter p99 <= 0.5 ms'))],
        row('the machine\'s floor: a bare 1 kHz loop alone (bench/bare_loop.py: clock_nanosleep '
            'to absolute deadlines, no ROS, no other process; 10 s, alternated with the rows '
            f'above, medians of {len(floors)} runs)',
            f"jitter p50 {floor.get('jit50_ms', nan):.3f} ms, p99 {floor.get('jit99_ms', nan):.3f} "
            f"ms; period max {floor.get('max_ms', nan):.1f} ms, {floor.get('missed', nan):.0f} of "
            f"{floor.get('periods', nan):.0f} over 2 ms",
            f"plant_sim (normal scheduling): p99 {rt.get('jit99_ms', nan):.3f} ms, "
            f"{rt.get('missed', nan):.0f} missed",
            f"plant_sim / floor: missed {rt.get('missed', nan) / max(floor.get('missed', nan), 1):.1f}x, "
            f"jitter p99 {rt.get('jit99_ms', nan) / max(floor.get('jit99_ms', nan), 1e-6):.1f}x",
            'missed and jitter p99 each <= 2x the floor\'s (the floor is the bar)'),
        row('the same, normal scheduling, graph.nice: 0 (every node at the same niceness; '
            'alternated with the row above)',
            f"jitter p99 {rt0.get('jit99_ms', nan):.3f} ms; period max "
            f"{rt0.get('max_ms', nan):.1f} ms, {rt0.get('missed', nan):.0f} of "
            f"{rt0.get('ticks', nan):.0f} missed",
            f"graph.nice 5: p99 {rt.get('jit99_ms', nan):.3f} ms, {rt.get('missed', nan):.0f} "
            'missed', f"graph.nice 5: {rt0.get('missed', nan) / max(rt.get('missed', nan), 1):.1f}x "
            'fewer missed'),
        *[row(f'the same, {label}: where the control period went (plant_sim\'s own account)',
              f"tick work p50 {r.get('work50_ms', nan):.3f} ms, p99 {r.get('work99_ms', nan):.3f} "
              f"ms; {r.get('gc_n', nan):.0f} garbage collections, {r.get('gc_ms', nan):.2f} ms in all "
              f"(longest {r.get('gc_max_ms', nan):.2f} ms); plant process {r.get('cpu', nan):.0%} "
              f"of a core", f"the machine's {r.get('cores', nan):.0f} cores {r.get('busy', nan):.0%} busy",
              f"jitter p99 {r.get('jit99_ms', nan):.3f} ms")
          for label, r in (('normal scheduling', rt), ('plant and relay SCHED_FIFO 80', rtp))],
        row('one hop through the relay (zero delay), publish -> forwarded receive',
            f"ours {hop['ours']['median_s'] * 1e6:.0f} us (p99 {hop['ours']['p99_s'] * 1e6:.0f})",
            f"bare rclpy relay {hop['bare']['median_s'] * 1e6:.0f} us (p99 {hop['bare']['p99_s'] * 1e6:.0f})",
            f"{(hop['ours']['median_s'] - hop['bare']['median_s']) * 1e6:+.0f} us per hop"),
        row('delay accuracy, applied - requested per forwarded message',
            f"lock-step {acc['lockstep_min_ms']:.4f}..{acc['lockstep_max_ms']:.4f} ms (< 1 step); real time (FIFO 80) p50 "
            f"{acc['rt_p50_ms']:.3f} ms, p99 {acc['rt_p99_ms']:.3f} ms ({acc['rt_messages']} msgs)",
            f'bare round trip {rtt * 1e3:.3f} ms',
            f"real-time p99 = {acc['rt_p99_ms'] * 1e-3 / rtt:.1f} round trips",
            'lock-step < 1 step; real time p99 <= 1 ms'),
    ]
