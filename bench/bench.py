"""Benchmarks: `make bench` prints a table (medians of repeated runs in one process).

Speed targets live here, never as timed assertions in tests.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

ROOT = Path(__file__).resolve().parent.parent


def median_time(fn: Callable[[], float], reps: int) -> tuple[float, list[float]]:
    times = [fn() for _ in range(reps)]
    return statistics.median(times), times


def bench_monolithic(reps: int) -> list[dict[str, str]]:
    scn = load_scenario('paper')
    simulate(scn)  # compile / load the cache
    steps = scn.steps
    med, _ = median_time(lambda: simulate(scn).wall_time_s, reps)
    rows = [{'benchmark': 'monolithic paper scenario (20 s, RK4 at 1 ms, fused kernel)',
             'figure': f'{med:.4f} s wall, {steps / med:,.0f} plant steps/s, '
                       f'{scn.duration_s / med:,.0f}x real time',
             'bar': '<= 1 s', 'command': 'make bench'}]
    short = load_scenario('paper', ['duration_s=2'])
    simulate_stepwise(short, steps=10)
    med_sw, _ = median_time(lambda: _timed(lambda: simulate_stepwise(short)), max(1, reps // 3))
    med_f, _ = median_time(lambda: simulate(short).wall_time_s, reps)
    rows.append({'benchmark': 'node-by-node objects vs fused kernel (2 s paper scenario)',
                 'figure': f'{med_sw:.3f} s vs {med_f:.4f} s: fused is {med_sw / med_f:.0f}x faster',
                 'bar': 'same result to the bit (test)', 'command': 'make bench'})
    return rows


def bench_batch(reps: int) -> list[dict[str, str]]:
    from teleop_core.batch import simulate_batch

    scn = load_scenario('paper')
    batch = [scn] * 256
    simulate_batch(batch[:2])  # compile / load the cache
    med, _ = median_time(lambda: simulate_batch(batch, chunk=64).wall_time_s, max(1, reps // 2))
    single, _ = median_time(lambda: simulate(scn).wall_time_s, reps)
    rate = 256 * scn.duration_s / med
    return [{'benchmark': 'sweep batch: 256 paper scenarios (20 s each, 1 ms), 2 threads',
             'figure': f'{med:.2f} s wall = {rate:,.0f} scenario-s per wall-s; 256 single runs '
                       f'would take {256 * single:.2f} s ({med / (256 * single):.2f}x)',
             'bar': '>= 200 scenario-s/s', 'command': 'make bench'}]


def _timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def table(rows: list[dict[str, str]]) -> str:
    cols = ['benchmark', 'figure', 'bar', 'command']
    widths = {c: max(len(c), *(len(r[c]) for r in rows)) for c in cols}
    lines = ['| ' + ' | '.join(c.ljust(widths[c]) for c in cols) + ' |',
             '|' + '|'.join('-' * (widths[c] + 2) for c in cols) + '|']
    for r in rows:
        lines.append('| ' + ' | '.join(r[c].ljust(widths[c]) for c in cols) + ' |')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--reps', type=int, default=7, help='repetitions per figure (median)')
    ap.add_argument('--write', type=Path, default=ROOT / 'BENCHMARKS.md')
    ap.add_argument('--core-only', action='store_true', help='skip the ROS graph benchmarks')
    args = ap.parse_args(argv)
    print(f'benchmarks, median of {args.reps} runs each ...', file=sys.stderr)
    rows = bench_monolithic(args.reps) + bench_batch(args.reps)
    if not args.core_only:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import graph_bench
        print('graph benchmarks (multi-process runs, about 3 minutes) ...', file=sys.stderr)
        rows += graph_bench.rows(args.reps)
        import bag_bench
        print('bag benchmarks ...', file=sys.stderr)
        rows += bag_bench.rows(args.reps)
    text = table(rows)
    print(text)
    stamp = datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    machine = f'{platform.machine()}, {platform.processor() or "cpu"}, Python {platform.python_version()}'
    args.write.write_text(f'# Benchmarks\n\nMeasured {stamp} on {machine} '
                          f'(medians of {args.reps} runs; the machine is shared, so read ratios '
                          f'more than absolute times).\n\n{text}\n')
    print(f'\nwritten to {args.write}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
