"""`make demo`: the paper scenario, run and reported.

Runs the installed teleop-sim (the same executable `ros2 run teleop_core teleop-sim` starts) on
the paper scenario, prints its metrics table and says where the results are.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from ament_index_python.packages import get_package_prefix

from teleop_core.plots import FIGURES

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    out = ROOT / 'runs' / 'demo' / 'monolithic'
    exe = Path(get_package_prefix('teleop_core')) / 'lib' / 'teleop_core' / 'teleop-sim'
    print(f'==> paper scenario, proposed controller: {exe.name} --scenario paper --out {out}')
    rc = subprocess.call([str(exe), '--scenario', 'paper', '--out', str(out)])
    if rc != 0:
        print(f'demo: teleop-sim failed with exit status {rc}', file=sys.stderr)
        return rc
    print(f'\nresults in {out}/')
    print('  metrics.json      the metrics above, machine-readable (SI units)')
    print('  timeseries.csv    t, q, qdot, tau of both arms, delays, forces, estimate norms')
    print('  scenario.yaml     the resolved scenario (teleop-sim --scenario it to repeat the run)')
    for name, what in FIGURES.items():
        print(f'  {name:<22} {what}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
