"""teleop-benchmark: the grid, its files, bad input, diverging cells, the bisections."""

from __future__ import annotations

import csv
import json
import subprocess

import pytest

import numpy as np

from teleop_apps.benchmark import Cell, bisect_delay, main, parse_delay, run_cell, stable
from teleop_core.metrics import tail_oscillation

BENCH = 'teleop-benchmark'


def test_a_small_grid_writes_every_file(tmp_path):
    """Two controllers x the wall at two stiffnesses x two constant delays: results.csv and
    .json hold every metric per cell, the leaderboard ranks them, a heat map per controller."""
    out = tmp_path / 'b'
    rc = main(['--controllers', 'nuno', 'fourchannel', '--scenarios', 'wall@200', 'wall@2000',
               '--delays', 'const:0', 'const:0.05', '--no-bisect', '--jobs', '1', '--out',
               str(out), '--energy', 'fourchannel/wall@200/const:0'])
    assert rc == 0
    rows = list(csv.DictReader((out / 'results.csv').open()))
    assert len(rows) == 8
    data = json.loads((out / 'results.json').read_text())
    assert data['units']['perceived_stiffness_n_m'] == 'N/m'
    four = [c for c in data['cells'] if c['controller'] == 'fourchannel'
            and c['delay'] == 'const:0' and c['scenario'] == 'wall@200'][0]
    assert abs(four['stiffness_ratio'] - 1.0) < 0.1  # the transparency reference
    board = (out / 'leaderboard.md').read_text()
    assert '## wall@200' in board and '## Overall' in board
    for c in ('nuno', 'fourchannel'):
        assert (out / f'heatmap_{c}.png').stat().st_size > 1000
    assert (out / 'energy_fourchannel_wall@200_const-0.png').exists()


def test_task_space_cells_rank_the_task_laws_on_their_own_metrics(tmp_path):
    """The task-space grid's cells (here the planar device -> planar arm, two laws, two delay
    cells, 0.3 s): each row has the tips' errors in m and the channel energy, the leaderboard
    ranks the task laws on them, and no planar-wall search runs for them."""
    out = tmp_path / 't'
    rc = main(['--taskspace', '--controllers', 'ts_pd', 'ts_tdpa', '--scenarios',
               'device_planar', '--delays', 'const:0', 'paper:1', '--set', 'duration_s=0.3',
               '--set', 'operator.path.start_s=0', '--jobs', '1', '--out', str(out)])
    assert rc == 0
    data = json.loads((out / 'results.json').read_text())
    assert len(data['cells']) == 4 and data['limits'] == []
    assert data['units']['ee_aligned_error_rms_m'] == 'm'
    for cell in data['cells']:
        assert 0.0 < cell['ee_error_rms_m'] < 0.05 and cell['channel_energy_min_j'] is not None
    board = (out / 'leaderboard.md').read_text()
    assert '## device_planar' in board and 'ee_aligned_error_rms_m [m]' in board
    assert '| ts_pd |' in board and '| ts_tdpa |' in board


def test_a_task_law_on_a_joint_scenario_is_a_named_error(tmp_path):
    p = subprocess.run([BENCH, '--controllers', 'ts_pd', '--scenarios', 'free', '--no-bisect',
                        '--out', str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and 'a task-space scenario' in p.stderr and 'ts_pd' in p.stderr


def test_a_diverging_cell_is_a_result():
    row = run_cell(Cell('nuno', 'free', 'const:0.5', extra=('controller.nuno.stiffness=[3000]',)))
    assert row['diverged'] is True and 0.0 < row['diverged_at_s'] < 20.0


def test_bisection_finds_the_largest_stable_delay():
    """P+d with a stiff coupling diverges beyond some delay; the scan and bisection bracket it
    to 5 ms: stable at the answer, unstable 5 ms above it."""
    extra = ('controller.nuno.stiffness=[300]', 'duration_s=6')
    found = bisect_delay('nuno', grid=(0.0, 0.02, 0.05, 0.1, 0.2), scenario='free', extra=extra)
    d = found['max_stable_delay_s']
    assert d is not None and 0.0 < d < 0.5, found
    assert 'first unstable' in found['note']
    assert stable(run_cell(Cell('nuno', 'free', f'const:{d:.6f}', extra=extra)))
    assert not stable(run_cell(Cell('nuno', 'free', f'const:{d + 0.006:.6f}', extra=extra)))


def test_a_limit_cycle_is_unstable_though_bounded():
    """Four-channel against the wall: settles at zero delay, keeps oscillating at 0.2 s (a
    bounded limit cycle: not diverged, but not stable either)."""
    calm = run_cell(Cell('fourchannel', 'wall@1000', 'const:0'))
    cycle = run_cell(Cell('fourchannel', 'wall@1000', 'const:0.2'))
    assert stable(calm) and calm['oscillating'] is False
    assert cycle['diverged'] is False and cycle['oscillating'] is True
    assert not stable(cycle)
    assert cycle['tail_reversals'] >= 2 and cycle['tail_sustain'] >= 0.7


def test_tail_oscillation_tells_a_limit_cycle_from_a_settling_arm():
    t = np.arange(0.0, 10.0, 1e-3)
    sustained = np.column_stack([0.5 * np.sin(2 * np.pi * 2.0 * t), np.zeros_like(t)])
    decaying = sustained * np.exp(-t)[:, None] * np.exp(7.0)
    returning = np.column_stack([0.5 * np.exp(-(t - 7.0) ** 2), np.zeros_like(t)])
    settled = 1e-4 * np.column_stack([np.sin(50 * t), np.cos(50 * t)])
    check = lambda qd: tail_oscillation(t, qd, 3.0, 0.1, 1)['oscillating']  # noqa: E731
    assert check(sustained) is True
    assert check(decaying) is False      # the second half keeps far less than 0.7
    assert check(returning) is False     # few reversals
    assert check(settled) is False       # too slow


@pytest.mark.parametrize('args,named', [
    (['--controllers', 'pid'], 'controller'),
    (['--metrics', 'happiness'], '--metrics'),
    (['--delays', 'const:-0.1'], 'const:-0.1'),
    (['--delays', 'loss:1.0'], 'loss:1.0'),
    (['--delays', 'warp:3'], 'warp:3'),
    (['--scenarios', 'moon'], 'moon'),
    (['--set', 'environment.wall.point_m=[-0.5,0.0]'], 'environment.wall.point_m'),
    (['--graph', 'nuno/free'], 'CONTROLLER/SCENARIO/DELAY'),
])
def test_bad_input_is_a_named_error_and_exit_2(tmp_path, args, named):
    p = subprocess.run([BENCH, *args, '--scenarios', 'wall@1000', '--no-bisect', '--out',
                        str(tmp_path)] if '--scenarios' not in args else
                       [BENCH, *args, '--no-bisect', '--out', str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert named in p.stderr


def test_parse_delay_cells():
    assert 'delay.forward.offset_s=0.2' in parse_delay('const:0.2')
    assert parse_delay('loss:0.05')[-1] == 'delay.packet.loss_probability=0.05'
