"""``teleop-benchmark``: the controller families side by side under FIELD.md's protocol.

A run of the suite is a grid: controllers x scenarios x delay cells, every cell with the same
seeds, operator, arms and each law's documented default gains (no per-cell tuning).

Scenarios: ``free`` (the paper's free motion) and ``wall@K`` (the ``wall`` scenario, the slave
pushed into a unilateral wall of stiffness K [N/m] and released), for the joint-space laws;
the task-space grid (``--taskspace``, :data:`TASKSPACE`) runs the ``ts_*`` laws on
``device_panda`` and ``device_panda_wall`` (an omega.3 moving a Panda; docs/taskspace.md), its
cells ranked on :data:`teleop_core.metrics.TASK_METRICS` (the tips' error in m, the force
error in N, the channel energy, the device's peak force), without the planar wall's stability
searches.

Delay cells (one name each, both directions unless said):

* ``const:D``   constant delay D [s] both ways (the protocol's 0, 0.01, 0.05, 0.2, 0.5, 1);
* ``paper:S``   the paper's time-varying, asymmetric profiles scaled by S;
* ``jitter:A``  the paper's profiles plus seeded jitter of amplitude A [s] (50 ms knots);
* ``loss:P``    the paper's profiles, packet semantics (FIFO), a seeded loss probability P.

Per cell: every metric of :data:`teleop_core.metrics.FIELD_METRICS` (and the tracking metrics
of metrics.json). A cell that diverges is a result (``diverged``, ``diverged_at_s``), never a
crash of the suite, and so is one that oscillates (``oscillating``: a limit cycle in the tail,
bounded but not settling). Stable means neither. Per controller, two searches: the largest
stable constant delay on ``wall@1000`` (DELAY_GRID scanned upwards to 2 s, then bisected
below the first unstable point to 5 ms) and the largest wall stiffness rendered stably under
the paper's delays (the Z-width: STIFFNESS_GRID, 1e2 to 1e6 N/m, then to a factor 1.1).
Nothing above the first unstable grid point is claimed; the table says where a search ended.

The cells run in parallel processes (``--jobs``) or on a Dask cluster (``--workers``,
``--scheduler``; docs/campaigns.md), every result stored as it arrives (``--resume``); one cell
is the compiled monolithic simulation (the fused kernel), so a cell's numbers are those
``teleop-sim`` gives.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from teleop_core.controllers import CONTROLLERS
from .campaign import (Progress, ResultStore, Runner, Task, campaign_options, interrupted,
                       run_all)
from teleop_core.errors import CampaignIncomplete, ScenarioError, SimulationDiverged, TeleopError
from teleop_core.controllers.taskspace import is_task_law
from teleop_core.metrics import FIELD_METRICS, TASK_METRICS, json_safe

__all__ = ['Cell', 'parse_delay', 'parse_scenario', 'cell_overrides', 'run_cell', 'run_suite',
           'bisect_delay', 'bisect_stiffness', 'stable', 'write_results', 'leaderboard', 'main',
           'FULL', 'QUICK', 'TASKSPACE', 'TASK_SCENARIOS', 'is_task_cell']

#: each law's family, as the law says it (the registry: plug-ins too)
FAMILY = {name: law.family for name, law in CONTROLLERS.items()}

#: the laws that couple joint spaces (the planar grid) and task spaces (the device grid)
JOINT_LAWS = sorted(n for n, law in CONTROLLERS.items() if not is_task_law(law))
TASK_LAWS = sorted(n for n, law in CONTROLLERS.items() if is_task_law(law))
FULL = {
    'controllers': JOINT_LAWS,
    'scenarios': ['free', 'wall@100', 'wall@1000', 'wall@10000'],
    'delays': ['const:0', 'const:0.01', 'const:0.05', 'const:0.2', 'const:0.5', 'const:1',
               'paper:1', 'jitter:0.02', 'loss:0.05', 'loss:0.2'],
}
QUICK = {
    'controllers': ['nuno', 'proposed', 'wave', 'tdpa', 'fourchannel'],
    'scenarios': ['free', 'wall@1000'],
    'delays': ['const:0', 'const:0.2', 'paper:1', 'loss:0.2'],
}
#: the task-space grid (``--taskspace``): an omega.3 at the master, a Panda at the slave, in
#: free motion and against a MuJoCo wall; each cell the scenario's own run (20 s, 10 s)
TASKSPACE = {
    'controllers': TASK_LAWS,
    'scenarios': ['device_panda', 'device_panda_wall'],
    'delays': ['const:0', 'const:0.05', 'const:0.2', 'paper:1', 'jitter:0.02', 'loss:0.2'],
}
#: a task-space scenario of the benchmark: a built-in one whose own law is a task-space law
TASK_SCENARIOS = ('device_panda', 'device_panda_wall', 'device_ur5', 'device_planar')
#: the tracking metrics of metrics.json a cell reports besides FIELD_METRICS
TRACKING = ('steady_state_rms_rad', 'max_abs_error_rad')


@dataclass(frozen=True)
class Cell:
    controller: str
    scenario: str
    delay: str
    seed: int = 0
    #: scenario overrides for every cell of a run (--set), recorded with the results
    extra: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return f'{self.controller}/{self.scenario}/{self.delay}'


def _number(text: str, what: str, lo: float, hi: float, hi_open: bool = False) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ScenarioError(what, text, 'a number') from None
    ok = math.isfinite(v) and lo <= v and (v < hi if hi_open else v <= hi)
    if not ok:
        raise ScenarioError(what, text, f'a number in [{lo:g}, {hi:g}{")" if hi_open else "]"}')
    return v


def parse_delay(spec: str) -> list[str]:
    """Scenario overrides for a delay cell name (see the module docstring)."""
    kind, _, arg = spec.partition(':')
    if kind == 'const':
        d = _number(arg, f'delay cell {spec!r}', 0.0, 10.0)
        return ['delay.forward.kind=constant', 'delay.backward.kind=constant',
                f'delay.forward.offset_s={d}', f'delay.backward.offset_s={d}']
    if kind == 'paper':
        return [f'delay.scale={_number(arg or "1", f"delay cell {spec!r}", 0.0, 10.0)}']
    if kind == 'jitter':
        a = _number(arg, f'delay cell {spec!r}', 0.0, 1.0)
        return ['delay.forward.kind=jitter', 'delay.backward.kind=jitter',
                f'delay.forward.jitter_amplitude_s={a}', f'delay.backward.jitter_amplitude_s={a}',
                'delay.forward.seed=1', 'delay.backward.seed=2']
    if kind == 'loss':
        p = _number(arg, f'delay cell {spec!r} (loss probability)', 0.0, 1.0, hi_open=True)
        return ['delay.semantics=packet', f'delay.packet.loss_probability={p}']
    raise ScenarioError('delay cell', spec, "const:D, paper:S, jitter:A or loss:P")


def parse_scenario(spec: str) -> tuple[str, list[str]]:
    """(scenario name, overrides) of a benchmark scenario name."""
    if spec == 'free':
        return 'paper', []
    if spec in TASK_SCENARIOS:
        return spec, []
    name, _, k = spec.partition('@')
    if name == 'wall':
        stiffness = _number(k or '2000', f'scenario {spec!r} (wall stiffness [N/m])', 1e-9, 1e9)
        return 'wall', [f'environment.wall.stiffness_n_per_m={stiffness}']
    raise ScenarioError('scenario', spec, "free, wall@K (K the wall's stiffness [N/m]) or a "
                        'task-space scenario (' + ', '.join(TASK_SCENARIOS) + ')')


def is_task_cell(cell: Cell) -> bool:
    """A cell of the task-space grid (a device at the master)."""
    return cell.scenario in TASK_SCENARIOS


def cell_overrides(cell: Cell) -> tuple[str, list[str]]:
    if cell.controller not in CONTROLLERS:
        raise ScenarioError('controller', cell.controller, 'one of ' + ', '.join(sorted(CONTROLLERS)))
    name, over = parse_scenario(cell.scenario)
    task = is_task_law(CONTROLLERS[cell.controller])
    if task != is_task_cell(cell):
        want = ('a task-space scenario (' + ', '.join(TASK_SCENARIOS) + ')' if task
                else 'free or wall@K (a task-space scenario needs a ts_* law)')
        raise ScenarioError('scenario', cell.scenario, f'{want} for {cell.controller}')
    return name, [f'controller.name={cell.controller}', f'delay.packet.seed={cell.seed}'] \
        + over + parse_delay(cell.delay) + list(cell.extra)


def _load(cell: Cell) -> Any:
    from teleop_core.scenario import load_scenario
    name, over = cell_overrides(cell)
    return load_scenario(name, over)


def run_cell(cell: Cell) -> dict[str, Any]:
    """Every metric of one cell; a diverged run gives its time and no other numbers."""
    from .report import result_metrics
    from teleop_core.simulation import simulate
    scn = _load(cell)
    row: dict[str, Any] = {'controller': cell.controller, 'family': FAMILY.get(cell.controller, ''),
                           'scenario': cell.scenario, 'delay': cell.delay, 'seed': cell.seed}
    start = time.perf_counter()
    try:
        res = simulate(scn)
    except SimulationDiverged as exc:
        row.update({k: None for k in (TASK_METRICS if is_task_cell(cell) else FIELD_METRICS)})
        row.update({'diverged': True, 'diverged_at_s': exc.t})
        row['run_s'] = time.perf_counter() - start
        return row
    m = result_metrics(res)
    if is_task_cell(cell):
        for k in TASK_METRICS:
            row[k] = m.get(k)
        row['diverged'] = False
        row['diverged_at_s'] = None
        row['run_s'] = time.perf_counter() - start
        return row
    for k in FIELD_METRICS:
        row[k] = m.get(k)
    for k in TRACKING:
        v = m.get(k)
        row[k] = float(max(v)) if isinstance(v, list) else v
    row['run_s'] = time.perf_counter() - start
    return row


def stable(row: dict[str, Any]) -> bool:
    """A cell's row is stable: bounded (finite, no joint faster than
    metrics.divergence_speed_rad_s) and settling (no sustained oscillation in its tail,
    metrics.oscillation_*)."""
    return not row['diverged'] and not row.get('oscillating')


def _stable(cell: Cell) -> bool:
    return stable(run_cell(cell))


def _scan_bisect(ok: Any, grid: Sequence[float], close: Any) -> tuple[float | None, str]:
    """The largest stable value: scan ``grid`` upwards to the first unstable point, then
    bisect between it and the stable point below until ``close(lo, hi)``. Nothing above the
    first unstable grid point is claimed (stability need not be monotone)."""
    if not ok(grid[0]):
        return None, f'unstable at {grid[0]:g}'
    lo = grid[0]
    for hi in grid[1:]:
        if not ok(hi):
            break
        lo = hi
    else:
        return lo, f'stable up to the search end {lo:g}'
    while not close(lo, hi):
        mid = 0.5 * (lo + hi) if hi - lo < 10 * lo or lo == 0.0 else math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo, f'first unstable at {hi:g}'


DELAY_GRID = (0.0, 0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
STIFFNESS_GRID = (1e2, 3e2, 1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6)


def bisect_delay(controller: str, grid: Sequence[float] = DELAY_GRID, tol: float = 0.005,
                 scenario: str = 'wall@1000', extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The largest constant delay [s] (both ways) at which ``scenario`` stays stable, to
    ``tol`` [s]: the grid scanned upwards, then bisected below its first unstable point."""
    def ok(d: float) -> bool:
        return _stable(Cell(controller, scenario, f'const:{d:.6f}', extra=extra))
    value, note = _scan_bisect(ok, grid, lambda lo, hi: hi - lo <= tol)
    return {'max_stable_delay_s': value, 'note': f'{note} s' + (
        f' (to {tol * 1e3:g} ms)' if note.startswith('first') else '')}


def bisect_stiffness(controller: str, grid: Sequence[float] = STIFFNESS_GRID,
                     factor: float = 1.1, delay: str = 'paper:1',
                     extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The largest wall stiffness [N/m] rendered stably (the Z-width's stiffness end), to a
    ``factor``: the grid scanned upwards, then bisected (geometrically) below its first
    unstable point."""
    def ok(k: float) -> bool:
        return _stable(Cell(controller, f'wall@{k:.6g}', delay, extra=extra))
    value, note = _scan_bisect(ok, grid, lambda lo, hi: hi / lo <= factor)
    return {'z_width_n_m': value, 'note': f'{note} N/m' + (
        f' (to a factor {factor:g})' if note.startswith('first') else '')}


def _delay_limit(controller: str, extra: tuple[str, ...]) -> dict[str, Any]:
    return bisect_delay(controller, extra=extra)


def _stiffness_limit(controller: str, extra: tuple[str, ...]) -> dict[str, Any]:
    z = bisect_stiffness(controller, extra=extra)
    return {'z_width_n_m': z['z_width_n_m'], 'z_note': z['note']}


def _cells(cells: Sequence[Cell]) -> list[dict[str, Any]]:
    """A chunk of cells (a campaign task)."""
    return [run_cell(c) for c in cells]


#: Cells per campaign task.
CHUNK = 4


def suite_definition(controllers: Sequence[str], scenarios: Sequence[str], delays: Sequence[str],
                     seeds: Sequence[int], bisect: bool, extra: Sequence[str],
                     chunk: int = CHUNK) -> dict[str, Any]:
    """What makes two benchmark runs the same campaign (campaign.json)."""
    return {'kind': 'benchmark', 'controllers': list(controllers), 'scenarios': list(scenarios),
            'delays': list(delays), 'seeds': list(seeds), 'bisect': bisect,
            'overrides': list(extra), 'chunk': chunk}


def run_suite(controllers: Iterable[str], scenarios: Iterable[str], delays: Iterable[str],
              seeds: Iterable[int] = (0,), jobs: int = 1, bisect: bool = True,
              extra: Sequence[str] = (), runner: Runner | None = None,
              store: ResultStore | None = None, chunk: int = CHUNK,
              quiet: bool = False) -> dict[str, Any]:
    """Every cell, then the two stability searches per controller, as campaign tasks (``chunk``
    cells, or one search, per task). ``runner`` says where they run (default: ``jobs`` local
    processes); ``store`` keeps every result as it arrives and skips those it holds."""
    cells = [Cell(c, s, d, seed, tuple(extra)) for c in controllers for s in scenarios
             for d in delays for seed in seeds]
    for cell in cells:  # every cell must be buildable before anything runs
        _load(cell)
    starts = range(0, len(cells), chunk)
    tasks = [Task(f'cells/{c0}', _cells, (cells[c0:c0 + chunk],), size=len(cells[c0:c0 + chunk]),
                  params='cells ' + ', '.join(c.name for c in cells[c0:c0 + chunk]))
             for c0 in starts]
    # the stability searches are the planar wall's (wall@1000, the Z-width): joint laws only
    names = sorted({c.controller for c in cells if not is_task_cell(c)})
    if bisect:
        for c in names:
            tasks.append(Task(f'delay/{c}', _delay_limit, (c, tuple(extra)),
                              params=f'largest stable delay of {c}'))
            tasks.append(Task(f'z_width/{c}', _stiffness_limit, (c, tuple(extra)),
                              params=f'Z-width of {c}'))
    bar = Progress('teleop-benchmark', 'cells and searches', sum(t.size for t in tasks), quiet)
    results = run_all(tasks, runner or Runner(jobs=jobs), store, bar)
    rows = [row for c0 in starts for row in results[f'cells/{c0}']]
    limits = [{'controller': c, **results[f'delay/{c}'], **results[f'z_width/{c}']}
              for c in names] if bisect else []
    return {'rows': rows, 'limits': limits, 'overrides': list(extra)}


def _fmt(v: Any) -> str:
    if v is None:
        return '-'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    if isinstance(v, float):
        return f'{v:.4g}'
    return str(v)


def _info(metric: str) -> tuple[str, str, str]:
    return FIELD_METRICS.get(metric) or TASK_METRICS[metric]


def _score(metric: str, v: float) -> float:
    better = _info(metric)[1]
    return v if better == 'low' else (-v if better == 'high' else abs(v - 1.0))


RANKED = ('aligned_error_rms_rad', 'force_error_rms_n', 'stiffness_ratio', 'channel_energy_min_j')
#: a task-space scenario's ranked metrics (the tips in the slave's base frame)
RANKED_TASK = ('ee_aligned_error_rms_m', 'ee_error_rms_m', 'force_error_rms_n',
               'stiffness_ratio', 'channel_energy_min_j')


def ranked(scenario: str) -> tuple[str, ...]:
    return RANKED_TASK if scenario in TASK_SCENARIOS else RANKED


def leaderboard(rows: list[dict[str, Any]], limits: list[dict[str, Any]]) -> str:
    """Markdown: per scenario and metric, the controllers ranked by their median over the
    cells they kept stable; then stability counts, the bisections, and the overall rank (the
    mean of the per-scenario ranks)."""
    controllers = sorted({r['controller'] for r in rows})
    scenarios = list(dict.fromkeys(r['scenario'] for r in rows))
    lines = ['# Leaderboard', '',
             'Stable: bounded and settling (no limit cycle in the tail). Medians over the delay '
             'cells a controller kept stable; rank 1 is best (more stable cells, lower '
             'error, stiffness ratio nearest 1, least energy generated); ties share a rank. A '
             'controller with no stable cell ranks last in every metric of that scenario. '
             'Gains: each law\'s documented defaults.', '']
    total: dict[str, list[int]] = {c: [] for c in controllers}
    for scn in scenarios:
        lines += [f'## {scn}', '']
        metrics = ranked(scn)
        header = ['controller', 'stable cells'] + [f'{m} [{_info(m)[0]}]' for m in metrics]
        table = []
        here = [c for c in controllers if any(r['controller'] == c and r['scenario'] == scn
                                              for r in rows)]
        for c in here:
            mine = [r for r in rows if r['controller'] == c and r['scenario'] == scn]
            ok = [r for r in mine if stable(r)]
            med = {}
            for m in metrics:
                vals = [r[m] for r in ok if r.get(m) is not None]
                med[m] = float(np.median(vals)) if vals else None
            table.append((c, len(ok), len(mine), med))
        ranks: dict[str, dict[str, int]] = {c: {} for c in here}
        # stability first (more stable cells is better); a controller with none is last in
        # every metric the others are ranked in
        by_ok = sorted(table, key=lambda x: -x[1] / max(x[2], 1))
        for c, ok, n, _ in table:
            ranks[c]['stable'] = 1 + sum(1 for _, o2, n2, _ in by_ok if o2 / max(n2, 1) > ok / max(n, 1))
        for m in metrics:
            have = [(c, med[m]) for c, _, _, med in table if med[m] is not None]
            for i, (c, _) in enumerate(sorted(have, key=lambda x: _score(m, x[1]))):
                ranks[c][m] = i + 1
            if have:
                for c, ok, _, _ in table:
                    if ok == 0:
                        ranks[c][m] = len(here)
        rows_md = []
        for c, ok, n, med in table:
            cells = [c, f'{ok}/{n} ({ranks[c]["stable"]})'] + [
                f'{_fmt(med[m])} ({ranks[c].get(m, "-")})' for m in metrics]
            rows_md.append(cells)
            got = [ranks[c][m] for m in ('stable',) + metrics if m in ranks[c]]
            if got:
                total[c].append(float(np.mean(got)))
        lines += _md_table(header, rows_md) + ['']
    if limits:
        lines += ['## Stability limits (bisection)', '']
        lines += _md_table(['controller', 'largest stable constant delay on wall@1000 [s]', 'note',
                            'Z-width: largest stable wall stiffness, paper delays [N/m]', 'note'],
                           [[d['controller'], _fmt(d['max_stable_delay_s']), d['note'],
                             _fmt(d['z_width_n_m']), d['z_note']] for d in limits]) + ['']
    lines += ['## Overall', '', 'The mean over scenarios of the mean rank over the metrics above.', '']
    overall = sorted(((float(np.mean(v)) if v else math.inf, c) for c, v in total.items()))
    lines += _md_table(['rank', 'controller', 'family', 'mean rank'],
                       [[str(i + 1), c, FAMILY.get(c, ''), _fmt(s) if math.isfinite(s) else '-']
                        for i, (s, c) in enumerate(overall)]) + ['']
    return '\n'.join(lines)


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    out += ['| ' + ' | '.join(r) + ' |' for r in rows]
    return out


def write_results(out: Path, suite: dict[str, Any], figures: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    rows = suite['rows']
    keys = list(rows[0]) if rows else []
    with (out / 'results.csv').open('w', newline='') as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ('' if r.get(k) is None else r[k]) for k in keys})
    known = {**FIELD_METRICS, **TASK_METRICS}
    units = {k: v[0] for k, v in known.items()}
    (out / 'results.json').write_text(json.dumps(json_safe({
        'units': units, 'descriptions': {k: v[2] for k, v in known.items()},
        'overrides': suite.get('overrides', []), 'cells': rows, 'limits': suite['limits']}),
        indent=1) + '\n')
    (out / 'leaderboard.md').write_text(leaderboard(rows, suite['limits']))
    written = [out / 'results.csv', out / 'results.json', out / 'leaderboard.md']
    if figures:
        written += _figures(out, rows)
    return written


def _figures(out: Path, rows: list[dict[str, Any]]) -> list[Path]:
    """Per controller: stability and tracking over constant delay x wall stiffness."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    walls = sorted({r['scenario'] for r in rows if r['scenario'].startswith('wall@')},
                   key=lambda s: float(s.split('@')[1]))
    consts = sorted({r['delay'] for r in rows if r['delay'].startswith('const:')},
                    key=lambda s: float(s.split(':')[1]))
    paths = []
    if not walls or not consts:
        return paths
    for c in sorted({r['controller'] for r in rows}):
        grid = np.full((len(walls), len(consts)), np.nan)
        stab = np.zeros((len(walls), len(consts)))
        for r in rows:
            if r['controller'] == c and r['scenario'] in walls and r['delay'] in consts:
                i, j = walls.index(r['scenario']), consts.index(r['delay'])
                stab[i, j] = 0.0 if r['diverged'] else 0.5 if r.get('oscillating') else 1.0
                if not r['diverged'] and r.get('aligned_error_rms_rad') is not None:
                    grid[i, j] = r['aligned_error_rms_rad']
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        for ax, data, title, cmap in ((axes[0], stab, 'settles (1) / oscillates (0.5) / diverged (0)',
                                       'RdYlGn'),
                                      (axes[1], grid, 'delay-aligned RMS error [rad]', 'viridis')):
            im = ax.imshow(data, origin='lower', aspect='auto', cmap=cmap,
                           **({'vmin': 0.0, 'vmax': 1.0} if data is stab else {}))
            ax.set_xticks(range(len(consts)), [d.split(':')[1] for d in consts])
            ax.set_yticks(range(len(walls)), [w.split('@')[1] for w in walls])
            ax.set_xlabel('constant delay, both ways [s]')
            ax.set_ylabel('wall stiffness [N/m]')
            ax.set_title(title)
            fig.colorbar(im, ax=ax)
        fig.suptitle(f'{c} ({FAMILY.get(c, "")}): the wall scenario')
        fig.tight_layout()
        p = out / f'heatmap_{c}.png'
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def energy_figure(out: Path, cell: Cell) -> Path:
    """The channel energy and, for TDPA, the observers' energy over one cell's run."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from teleop_core.metrics import channel_energy
    from teleop_core.simulation import simulate
    res = simulate(_load(cell))
    n = res.q_m.shape[1]
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(res.t, channel_energy(res.q_m, res.q_s, res.aux_m[:, :n], res.aux_s[:, :n]),
            label='energy into the channel [J]')
    if CONTROLLERS[cell.controller].has_observer:
        ax.plot(res.t, res.aux_m[:, n], label='observer W, master [J]')
        ax.plot(res.t, res.aux_s[:, n], label='observer W, slave [J]')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('J')
    ax.set_title(cell.name)
    ax.legend()
    fig.tight_layout()
    p = out / ('energy_' + cell.name.replace('/', '_').replace(':', '-') + '.png')
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


#: the entry-point group through which the ROS bringup offers the graph check (the benchmark
#: sits below the bringup and does not import it)
GRAPH_CHECK_GROUP = 'teleop_testbed.graph_check'


def graph_check(cell: Cell, domain_id: int) -> float:
    """Run one cell through the ROS graph (the bringup's in-process runner, found through the
    entry point group :data:`GRAPH_CHECK_GROUP`); the largest joint difference [rad] from the
    monolithic run."""
    from importlib.metadata import entry_points
    found = list(entry_points(group=GRAPH_CHECK_GROUP))
    if not found:
        raise ScenarioError('--graph', cell.name, 'the ROS workspace (source install/setup.bash)')
    name, over = cell_overrides(cell)
    return float(found[0].load()(name, over, domain_id=domain_id))


def gain_overrides(path: str | Path) -> list[str]:
    """The gains of the law a scenario file selects (``controller.name``; for example
    teleop-tune's best.yaml) as overrides ``controller.<law>.<gain>=value``, for the cells of
    that law; the other laws keep theirs."""
    from teleop_core.scenario import load_scenario, scenario_dict
    ctrl = scenario_dict(load_scenario(path))['controller']
    law = ctrl['name']
    return [f'controller.{law}.{k}={json.dumps(list(v) if isinstance(v, tuple) else v)}'
            for k, v in ctrl[law].items()]


def _cell_arg(text: str, extra: Sequence[str] = ()) -> Cell:
    parts = text.split('/')
    if len(parts) != 3:
        raise ScenarioError('--graph', text, 'CONTROLLER/SCENARIO/DELAY, e.g. tdpa/wall@1000/loss:0.2')
    return Cell(*parts, extra=tuple(extra))


def main(argv: list[str] | None = None) -> int:
    from .cliargs import add_common_args, check_laws, law_names
    ap = argparse.ArgumentParser(
        prog='teleop-benchmark', description='Run the controller families under the '
        'benchmark protocol (docs/benchmark.md): results.csv, results.json, leaderboard.md, '
        'heat maps. Times in s, stiffness in N/m. A --set applies to every cell and is '
        'recorded in results.json.')
    add_common_args(ap, 'set', 'out', 'quiet', out='benchmark')
    ap.set_defaults(out=Path('benchmark'))
    ap.add_argument('--quick', action='store_true', help='the reduced grid (under 2 minutes)')
    ap.add_argument('--taskspace', action='store_true', help='the task-space grid: the ts_* '
                    'laws on ' + ' and '.join(TASKSPACE['scenarios']) + ' (an omega.3 moving a '
                    'Panda, free and against a MuJoCo wall)')
    ap.add_argument('--controllers', nargs='+', help='laws, of ' + ', '.join(law_names())
                    + ' (default: all)')
    ap.add_argument('--scenarios', nargs='+', help='free, wall@K (default: ' + ' '.join(FULL['scenarios']) + ')')
    ap.add_argument('--delays', nargs='+', help='const:D, paper:S, jitter:A, loss:P '
                    '(default: ' + ' '.join(FULL['delays']) + ')')
    ap.add_argument('--gains', metavar='YAML', help="the gains of the law this scenario file "
                    "selects (e.g. teleop-tune's best.yaml), before --set")
    ap.add_argument('--seeds', type=int, nargs='+', default=[0], help='loss seeds (default 0)')
    ap.add_argument('--metrics', nargs='+', help='only these metrics in the printed summary')
    ap.add_argument('--no-bisect', action='store_true', help='skip the stability bisections')
    ap.add_argument('--energy', nargs='*', default=None, metavar='CELL',
                    help='energy plots for these cells (CONTROLLER/SCENARIO/DELAY)')
    ap.add_argument('--graph', nargs='+', metavar='CELL', help='run these cells through the '
                    'ROS graph (in one process) and check them equal to the monolithic runs')
    ap.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0')))
    ap.add_argument('--jobs', type=int, default=os.cpu_count() or 1, help='parallel processes')
    ap.add_argument('--no-figures', action='store_true', help='no heat maps')
    campaign_options(ap)
    args = ap.parse_args(argv)
    grid = TASKSPACE if args.taskspace else QUICK if args.quick else FULL
    store = None
    try:
        if args.gains:
            args.overrides = gain_overrides(args.gains) + args.overrides
        for m in args.metrics or []:
            known = TASK_METRICS if args.taskspace else FIELD_METRICS
            if m not in known:
                raise ScenarioError('--metrics', m, 'one of ' + ', '.join(known))
        if args.graph:
            worst = 0.0
            for text in args.graph:
                cell = _cell_arg(text, args.overrides)
                diff = graph_check(cell, args.domain_id)
                worst = max(worst, diff)
                print(f'{cell.name}: graph - monolithic, largest joint difference {diff:.3g} rad')
            ok = worst <= 1e-9
            print('graph = monolithic within 1e-9 rad' if ok else 'graph differs from monolithic')
            return 0 if ok else 1
        start = time.perf_counter()
        spec = (args.controllers or grid['controllers'], args.scenarios or grid['scenarios'],
                args.delays or grid['delays'], args.seeds)
        check_laws(spec[0])
        runner = Runner(args.scheduler, args.workers, jobs=max(1, args.jobs),
                        timeout_s=args.connect_timeout)
        store = ResultStore(args.out, suite_definition(*spec, not args.no_bisect, args.overrides),
                            resume=args.resume)
        if store.done and not args.quiet:
            print(f'teleop-benchmark: resuming: {len(store.done)} tasks already in '
                  f'{args.out}/campaign.jsonl', file=sys.stderr)
        suite = run_suite(*spec, bisect=not args.no_bisect, extra=args.overrides, runner=runner,
                          store=store, quiet=args.quiet)
        written = write_results(args.out, suite, figures=not args.no_figures)
        for text in (args.energy or []):
            written.append(energy_figure(args.out, _cell_arg(text, args.overrides)))
    except CampaignIncomplete as exc:
        print(f'teleop-benchmark: {exc}', file=sys.stderr)
        return 1
    except TeleopError as exc:
        print(f'teleop-benchmark: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return interrupted('teleop-benchmark', store)
    finally:
        if store is not None:
            store.close()
    rows = suite['rows']
    shown = args.metrics or (['ee_aligned_error_rms_m', 'force_error_rms_n',
                              'channel_energy_min_j'] if args.taskspace else
                             ['aligned_error_rms_rad', 'stiffness_ratio', 'channel_energy_min_j'])
    diverged = sum(1 for r in rows if r['diverged'])
    oscillating = sum(1 for r in rows if r.get('oscillating'))
    print(f'{len(rows)} cells ({diverged} diverged, {oscillating} oscillating) in '
          f'{time.perf_counter() - start:.1f} s wall on {runner.describe()}')
    for scn in dict.fromkeys(r['scenario'] for r in rows):
        print(f'\n{scn}: median over stable cells')
        print('  ' + 'controller'.ljust(15) + ''.join(f'{m} [{_info(m)[0]}]'.rjust(30)
                                                  for m in shown))
        for c in dict.fromkeys(r['controller'] for r in rows):
            mine = [r for r in rows if r['controller'] == c and r['scenario'] == scn and stable(r)]
            vals = []
            for m in shown:
                v = [r[m] for r in mine if r.get(m) is not None]
                vals.append(_fmt(float(np.median(v))) if v else '-')
            if mine:
                print('  ' + c.ljust(15) + ''.join(v.rjust(30) for v in vals))
    print('\nwrote ' + ', '.join(str(p) for p in written) + f', {args.out}/campaign.json(l)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
