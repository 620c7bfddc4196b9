"""teleop-benchmark: the grid, its files, bad input, diverging cells, the bisections."""

from __future__ import annotations

import csv
import json
import subprocess

import pytest

from teleop_core.benchmark import Cell, bisect_delay, main, parse_delay, run_cell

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


def test_a_diverging_cell_is_a_result():
    row = run_cell(Cell('nuno', 'free', 'const:0.5', extra=('controller.nuno.stiffness=[3000]',)))
    assert row['diverged'] is True and 0.0 < row['diverged_at_s'] < 20.0


def test_bisection_finds_the_largest_stable_delay():
    """P+d with a stiff coupling diverges beyond some delay; the bisection brackets it to
    5 ms: stable at the answer, unstable 5 ms above it."""
    extra = ('controller.nuno.stiffness=[3000]', 'duration_s=6')
    found = bisect_delay('nuno', hi=0.5, scenario='free', extra=extra)
    d = found['max_stable_delay_s']
    assert d is not None and 0.0 < d < 0.5, found
    assert not run_cell(Cell('nuno', 'free', f'const:{d:.6f}', extra=extra))['diverged']
    assert run_cell(Cell('nuno', 'free', f'const:{d + 0.006:.6f}', extra=extra))['diverged']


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
