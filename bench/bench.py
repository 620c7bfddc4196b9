"""Benchmarks: `make bench` prints one table (medians of repeated runs, one process, one
machine) and writes it to BENCHMARKS.md: each row our figure, the peer's figure (what a user
would reach for instead), the ratio, the bar, and the command that reproduces it.

Speed targets live here, never as timed assertions in tests.
"""

from __future__ import annotations

import argparse
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from rows import COLS, row, table  # noqa: E402,F401
from timing import median_time, timed as _timed  # noqa: E402


def bench_simulation(reps: int, with_peers: bool) -> list[dict[str, str]]:
    scn = load_scenario('paper')
    simulate(scn)  # compile / load the cache
    med = median_time(lambda: simulate(scn).wall_time_s, reps)
    rows = [row('monolithic paper scenario, 20 s, RK4 at 1 ms (fused compiled kernel)',
                f'{med:.4f} s ({scn.steps / med:,.0f} steps/s, {scn.duration_s / med:,.0f}x real time)',
                bar='<= 0.04 s')]
    short = load_scenario('paper', ['duration_s=2'])
    simulate_stepwise(short, steps=10)
    sw = median_time(lambda: _timed(lambda: simulate_stepwise(short)), max(1, reps // 3))
    fu = median_time(lambda: simulate(short).wall_time_s, reps)
    rows.append(row('the same loop through the node-by-node core objects (2 s)',
                    f'fused {fu:.4f} s', f'objects {sw:.3f} s', f'{sw / fu:.0f}x',
                    'identical to the bit (test)'))
    if with_peers:
        sys.path.insert(0, str(HERE))
        import peers
        ref = simulate(scn)
        w_dde, t_dde, x_dde = peers.run_ddeint(scn, step_s=1e-3)
        d_dde = max(np.abs(x_dde[:, 0:2] - ref.q_m).max(), np.abs(x_dde[:, 4:6] - ref.q_s).max())
        rows.append(row('paper scenario 20 s vs ddeint (same model, continuous time, 1 ms grid)',
                        f'{med:.4f} s', f'ddeint {w_dde:.1f} s', f'{w_dde / med:,.0f}x faster',
                        f'largest joint difference {d_dde:.2g} rad'))
        w_ivp, t_ivp, x_ivp = peers.run_solve_ivp(scn, rtol=1e-3, atol=1e-6)
        d_ivp = max(np.abs(x_ivp[:, 0:2] - ref.q_m).max(), np.abs(x_ivp[:, 4:6] - ref.q_s).max())
        rows.append(row('paper scenario 20 s vs SciPy solve_ivp RK45 (method of steps, default tol)',
                        f'{med:.4f} s', f'solve_ivp {w_ivp:.1f} s', f'{w_ivp / med:,.0f}x faster',
                        f'largest joint difference {d_ivp:.2g} rad'))
    return rows


def bench_batch(reps: int) -> list[dict[str, str]]:
    from teleop_core.batch import simulate_batch
    scn = load_scenario('paper')
    batch = [scn] * 256
    simulate_batch(batch[:2])
    med = median_time(lambda: simulate_batch(batch, chunk=64).wall_time_s, max(1, reps // 2))
    single = median_time(lambda: simulate(scn).wall_time_s, reps)
    rate = 256 * scn.duration_s / med
    return [row('sweep batch: 256 paper scenarios (20 s each at 1 ms), 2 threads',
                f'{med:.2f} s = {rate:,.0f} scenario-s per wall-s',
                f'256 single runs {256 * single:.2f} s', f'{256 * single / med:.2f}x',
                '>= 1,200 scenario-s/s')]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--reps', type=int, default=5, help='repetitions per figure (median)')
    ap.add_argument('--write', type=Path, default=ROOT / 'BENCHMARKS.md')
    ap.add_argument('--core-only', action='store_true', help='only the simulation rows')
    ap.add_argument('--no-peers', action='store_true', help='skip ddeint and solve_ivp (slow)')
    args = ap.parse_args(argv)
    print(f'benchmarks, medians of {args.reps} runs; simulation ...', file=sys.stderr)
    rows = bench_simulation(args.reps, not args.no_peers) + bench_batch(args.reps)
    sys.path.insert(0, str(HERE))
    import robot_bench
    print('URDF arms (Panda: pinocchio, MuJoCo) ...', file=sys.stderr)
    rows += robot_bench.rows(args.reps, row)
    import campaign_bench
    print('campaigns on Dask ...', file=sys.stderr)
    rows += campaign_bench.rows(args.reps, row)
    if not args.core_only:
        sys.path.insert(0, str(HERE))
        import bag_bench
        import graph_bench
        print('ROS graph (multi-process runs, a few minutes) ...', file=sys.stderr)
        rows += graph_bench.rows(args.reps)
        print('bags ...', file=sys.stderr)
        rows += bag_bench.rows(args.reps)
    text = table(rows)
    print(text)
    stamp = datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    machine = (f'{platform.machine()}, {platform.processor() or "cpu"}, '
               f'{__import__("os").cpu_count()} cores, Python {platform.python_version()}')
    args.write.write_text(
        f'# Benchmarks\n\nMeasured {stamp} on {machine}, by `make bench` (medians of {args.reps} '
        'runs; the machine is shared, so read the ratios more than the absolute times).\n\n'
        f'{text}\n')
    print(f'\nwritten to {args.write}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
