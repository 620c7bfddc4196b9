"""The figures and the table of docs/taskspace.md: every task-space law on the built-in
device scenarios (monolithic), their task metrics as a Markdown table, and the figures of
``device_panda`` and ``device_panda_wall`` (ts_pd) in docs/figures/.

    python tools/taskspace_results.py [--duration S] [--figures]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ('device_panda', 'device_panda_wall', 'device_ur5', 'device_planar')


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=0.0,
                    help='shorten every run to this many seconds (0: the scenarios\' own)')
    ap.add_argument('--figures', action='store_true', help='write docs/figures/taskspace_*.png')
    args = ap.parse_args(argv)
    from teleop_apps.report import result_metrics, write_run
    from teleop_core.controllers import CONTROLLERS
    from teleop_core.controllers.taskspace import is_task_law
    from teleop_core.scenario import load_scenario
    from teleop_core.simulation import simulate
    laws = [n for n, law in CONTROLLERS.items() if is_task_law(law)]
    rows = ['| scenario | law | tip error RMS [mm] | delay-aligned RMS [mm] | max [mm] | force '
            'error in contact RMS [N] | channel energy min [J] | master force peak [N] | '
            'saturations (master, slave) |', '|---|---|---|---|---|---|---|---|---|']
    total = len(SCENARIOS) * len(laws)
    done = 0
    for scenario in SCENARIOS:
        for law in laws:
            done += 1
            extra = [f'controller.name={law}']
            if args.duration:
                extra.append(f'duration_s={args.duration}')
            scn = load_scenario(scenario, extra)
            print(f'[{done}/{total}] {scenario} / {law} ({scn.duration_s:g} s)', file=sys.stderr,
                  flush=True)
            res = simulate(scn)
            m = result_metrics(res)
            fe = m['force_error_rms_n']
            rows.append(f'| {scenario} | `{law}` | {m["ee_error_rms_m"] * 1e3:.1f} | '
                        f'{m["ee_aligned_error_rms_m"] * 1e3:.1f} | '
                        f'{m["ee_error_max_m"] * 1e3:.1f} | '
                        f'{"-" if fe is None else f"{fe:.2f}"} | '
                        f'{m["channel_energy_min_j"]:.3g} | {m["device_force_peak_n"]:.2f} | '
                        f'{m["saturations"][0]}, {m["saturations"][1]} |')
            if args.figures and law == 'ts_pd' and scenario in ('device_panda',
                                                                'device_panda_wall'):
                with tempfile.TemporaryDirectory() as tmp:
                    write_run(res, tmp)
                    for png in Path(tmp).glob('taskspace_*.png'):
                        dest = ROOT / 'docs' / 'figures' / f'{scenario}_{png.name}'
                        shutil.copy(png, dest)
                        print(f'wrote {dest.relative_to(ROOT)}', file=sys.stderr)
    print('\n'.join(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
