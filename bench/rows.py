"""The rows of `make bench`'s table and the table itself: a leaf every bench script imports
(bench.py runs them all; none imports bench.py)."""

from __future__ import annotations

COLS = ('benchmark', 'ours', 'peer', 'ratio', 'bar', 'command')


def row(benchmark: str, ours: str, peer: str = '-', ratio: str = '-', bar: str = '-',
        command: str = 'make bench') -> dict[str, str]:
    return dict(zip(COLS, (benchmark, ours, peer, ratio, bar, command)))


def table(rows: list[dict[str, str]]) -> str:
    widths = {c: max(len(c), *(len(r[c]) for r in rows)) for c in COLS}
    lines = ['| ' + ' | '.join(c.ljust(widths[c]) for c in COLS) + ' |',
             '|' + '|'.join('-' * (widths[c] + 2) for c in COLS) + '|']
    for r in rows:
        lines.append('| ' + ' | '.join(r[c].ljust(widths[c]) for c in COLS) + ' |')
    return '\n'.join(lines)
