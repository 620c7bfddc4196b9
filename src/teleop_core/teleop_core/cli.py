"""Command-line tools of teleop_core: ``teleop-sim``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from .errors import ScenarioError, SimulationDiverged, TeleopError
from .metrics import format_table
from .scenario import Scenario, load_scenario, scenario_names
from .schema import describe

__all__ = ['sim_main', 'ProgressBar']


class ProgressBar:
    """Progress in simulated time on stderr: ``[#####.....] 10.0/20.0 s sim``."""

    def __init__(self, label: str, enabled: bool = True, width: int = 30) -> None:
        self.label, self.enabled, self.width = label, enabled, width
        self.start = time.perf_counter()

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled:
            return
        frac = 0.0 if total <= 0 else min(done / total, 1.0)
        bar = '#' * int(frac * self.width)
        wall = time.perf_counter() - self.start
        sys.stderr.write(f'\r{self.label} [{bar:<{self.width}}] {done:6.1f}/{total:.1f} s sim '
                         f'({wall:.1f} s wall)')
        if frac >= 1.0:
            sys.stderr.write('\n')
        sys.stderr.flush()


def _parameters_table() -> str:
    rows = []
    for key, default, info in describe(Scenario):
        if info is None:
            continue
        shown = list(default) if isinstance(default, tuple) else default
        unit = f' [{info.unit}]' if info.unit else ''
        rows.append(f'{key} = {shown!r}{unit}\n    {info.description}')
    return '\n'.join(rows)


def common_scenario_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--scenario', default='paper',
                        help='built-in scenario name or YAML path (default: paper; built-in: '
                        + ', '.join(scenario_names()) + ')')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='KEY=VALUE',
                        help='override a scenario key, e.g. --set delay.forward.offset_s=0.5 '
                        '(repeatable; VALUE is YAML)')


def sim_main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='teleop-sim', description='Simulate the delayed bilateral teleoperator '
        '(monolithic, the ROS graph\'s semantics) and write metrics, time series and figures.')
    common_scenario_args(parser)
    parser.add_argument('--controller', help='control law on both sides (proposed, nuno); '
                        'default: the scenario\'s')
    parser.add_argument('--out', type=Path, help='output folder (default: runs/<scenario>-<controller>)')
    parser.add_argument('--no-figures', action='store_true', help='skip the PNG figures')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.add_argument('--list-parameters', action='store_true',
                        help='print every scenario key with its default and unit, then exit')
    args = parser.parse_args(argv)
    if args.list_parameters:
        print(_parameters_table())
        return 0
    from .report import result_metrics, write_run
    from .simulation import simulate
    try:
        overrides = list(args.overrides)
        if args.controller:
            overrides.append(f'controller.name={args.controller}')
        scn = load_scenario(args.scenario, overrides)
        out = args.out or Path('runs') / f'{scn.name}-{scn.controller.name}'
        bar = ProgressBar(f'{scn.name}/{scn.controller.name}', enabled=not args.quiet)
        res = simulate(scn, progress=bar)
    except ScenarioError as exc:
        print(f'teleop-sim: error: {exc}', file=sys.stderr)
        return 2
    except SimulationDiverged as exc:
        print(f'teleop-sim: {exc}', file=sys.stderr)
        return 3
    except TeleopError as exc:
        print(f'teleop-sim: error: {exc}', file=sys.stderr)
        return 2
    if args.no_figures:
        from .metrics import write_metrics
        from .report import write_timeseries
        from .scenario import dump_scenario
        out.mkdir(parents=True, exist_ok=True)
        metrics = result_metrics(res)
        write_metrics(metrics, out / 'metrics.json')
        write_timeseries(res, out / 'timeseries.csv')
        dump_scenario(scn, out / 'scenario.yaml')
    else:
        metrics = write_run(res, out)
    print(f'scenario {scn.name}, controller {scn.controller.name}, {scn.duration_s:g} s at '
          f'dt = {scn.plant_dt_s * 1e3:g} ms (RK4), control period {scn.control_period_s * 1e3:g} ms; '
          f'simulated in {res.wall_time_s:.3f} s wall')
    print(format_table([(scn.controller.name, metrics)]))
    print(f'wrote {out}/: metrics.json, timeseries.csv, scenario.yaml'
          + ('' if args.no_figures else ', figures *.png'))
    return 0


if __name__ == '__main__':
    sys.exit(sim_main())
