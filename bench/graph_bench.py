"""Benchmarks of the ROS graph (imported by bench.py): bare rclpy round trip, lock-step real-time
factor, real-time jitter and deadlines, delay accuracy."""

from __future__ import annotations

import random
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from teleop_bringup.launch import NODES, executable, ros_env, run
from teleop_core.scenario import apply_overrides, load_scenario
from teleop_ros.params import write_params_file

HERE = Path(__file__).resolve().parent


def _domain() -> int:
    return random.randint(150, 230)


def bare_round_trip(count: int = 3000) -> dict[str, float]:
    env = ros_env(_domain())
    echo = subprocess.Popen([sys.executable, str(HERE / 'pingpong.py'), 'echo'], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        out = subprocess.run([sys.executable, str(HERE / 'pingpong.py'), 'ping', str(count)],
                             env=env, capture_output=True, text=True, timeout=120).stdout
    finally:
        echo.terminate()
        echo.wait(10)
    import json
    return json.loads(out.strip().splitlines()[-1])


def graph_alone(duration: float, mode: str = 'lockstep') -> dict[str, float]:
    """The four node processes and nothing else; figures from plant_sim's own report."""
    scn = load_scenario('paper', [f'duration_s={duration!r}', f'graph.mode={mode}'])
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        write_params_file(scn, str(params))
        env = ros_env(_domain())
        procs = [subprocess.Popen([str(executable(pkg, exe)), '--ros-args', '--params-file',
                                   str(params)], env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True)
                 for pkg, exe in NODES[1:]]
        plant = subprocess.run([str(executable(*NODES[0])), '--ros-args', '--params-file',
                                str(params)], env=env, capture_output=True, text=True,
                               timeout=600)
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
    return out


def lockstep_with_observer(duration: float) -> float:
    scn = load_scenario('paper', [f'duration_s={duration!r}'])
    scn = apply_overrides(scn, ['graph.expected_observers=1'])
    with tempfile.TemporaryDirectory() as tmp:
        status, _ = run(scn, Path(tmp), _domain(), quiet=True)
        log = (Path(tmp) / 'logs' / 'plant_sim.log').read_text()
    m = re.search(r'real-time factor ([0-9.]+)', log)  # stepping only, as graph_alone
    return float(m.group(1)) if status == 0 and m else float('nan')


def delay_accuracy(duration: float) -> dict[str, float]:
    """Applied minus requested delay per forwarded message: lock-step (in-process, on the grid)
    and real time (multi-process, wall clock)."""
    from teleop_bringup.inprocess import run_graph

    res = run_graph('paper', [f'duration_s={duration!r}'], domain_id=_domain())
    ok = res.t - res.d_m >= 0.0  # from the first real sample on (before it: the initial state)
    err_ls = (res.t - res.t[np.maximum(res.idx_f, 0)] - res.d_m)[ok]
    scn = load_scenario('paper', [f'duration_s={duration!r}', 'graph.mode=realtime'])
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


def rows(reps: int) -> list[dict[str, str]]:
    bare = [bare_round_trip() for _ in range(max(1, reps // 3))]
    rtt = statistics.median(b['median_s'] for b in bare)
    p99 = statistics.median(b['p99_s'] for b in bare)
    per_s = statistics.median(b['per_s'] for b in bare)
    ls = [graph_alone(5.0) for _ in range(max(1, reps // 3))]
    rtf = statistics.median(x.get('rtf', float('nan')) for x in ls)
    step_ms = 1.0 / rtf  # wall per 1 ms step
    obs = statistics.median(lockstep_with_observer(5.0) for _ in range(max(1, reps // 3)))
    rt = graph_alone(10.0, 'realtime')
    acc = delay_accuracy(5.0)
    return [
        {'benchmark': 'bare rclpy: two-process publish/answer round trip (JointState)',
         'figure': f'median {rtt * 1e6:.0f} us, p99 {p99 * 1e6:.0f} us, {per_s:,.0f} round trips/s',
         'bar': 'the reference', 'command': 'make bench'},
        {'benchmark': 'lock-step graph, 4 processes, 1 kHz, paper scenario (5 s)',
         'figure': f'real-time factor {rtf:.2f} ({step_ms:.2f} ms wall per step = '
                   f'{step_ms * 1e-3 / rtt:.1f}x the bare round trip)',
         'bar': 'RTF >= 0.5', 'command': 'make bench'},
        {'benchmark': 'lock-step graph + collector observing 10 topics (teleop-launch)',
         'figure': f'real-time factor {obs:.2f}', 'bar': '-', 'command': 'make bench'},
        {'benchmark': 'real-time mode, 1 kHz plant timer (10 s), 4 processes',
         'figure': (f"period p50 {rt.get('p50_ms', float('nan')):.3f} ms, p99 "
                    f"{rt.get('p99_ms', float('nan')):.3f} ms, max {rt.get('max_ms', float('nan')):.1f} ms; "
                    f"missed deadlines {rt.get('missed', -1)} of {rt.get('ticks', -1)}; p99 jitter = "
                    f"{(rt.get('p99_ms', float('nan')) - 1.0) * 1e-3 / rtt:.1f}x the bare round trip"),
         'bar': 'p99 <= 1 ms', 'command': 'make bench'},
        {'benchmark': 'delay accuracy, applied - requested per message',
         'figure': (f"lock-step {acc['lockstep_min_ms']:.3f}..{acc['lockstep_max_ms']:.3f} ms "
                    f"(exact to the 1 ms step); real time p50 {acc['rt_p50_ms']:.3f} ms, p99 "
                    f"{acc['rt_p99_ms']:.3f} ms over {acc['rt_messages']} messages"),
         'bar': 'lock-step < 1 step; real time p99 <= 1 ms', 'command': 'make bench'},
    ]
