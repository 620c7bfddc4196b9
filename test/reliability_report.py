"""The reliability report: each reliability test records what it tried and what happened with
:func:`record`; at the end of the session conftest merges the records into
``runs/reliability/records.json`` and renders them to ``runs/reliability/reliability.md``
(untracked: a test run changes no tracked file; a test that runs again replaces its own rows).

The tracked ``docs/reliability.md`` is made only on purpose, by ``make report``
(``python test/reliability_report.py --out docs/reliability.md``), from the stored records; it
says when and by which command, and keeps its ``## Soak`` section (written by ``make soak``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / 'runs' / 'reliability'
STORE = Path(os.environ.get('TELEOP_RELIABILITY_STORE', RUNS / 'records.json'))
DOC = Path(os.environ.get('TELEOP_RELIABILITY_DOC', RUNS / 'reliability.md'))
#: the section of docs/reliability.md that the report keeps as it is (make soak writes it)
KEPT = '## Soak'

SECTIONS = {
    'bad_input': ('Bad input', 'Messages given to each node type through its subscription '
                  'callbacks (hypothesis-generated), and injected on the wire into running graphs.'),
    'files': ('Invalid files and parameters', 'Each invalid input on the command line of the '
              'tool named; every one must end with a clear one-line error and a non-zero exit, '
              'never a traceback.'),
    'faults': ('Faults injected', 'Processes killed, channels cut, recorders killed, while the '
               'graph runs.'),
    'network': ('Real networks', 'Two network namespaces as two hosts, joined by a link that '
                'delays, jitters, drops and is cut: tc netem where the kernel has it, else the '
                'user-space bridge test/multihost/linkem.py (the backend used is in the first row).'),
}

_session: dict[str, list[dict[str, Any]]] = {}


def record(section: str, test_id: str, row: dict[str, Any], case: str = '') -> None:
    """Add one row (a dict of column -> value) under ``section`` for the test ``test_id``;
    ``case``: which case of a parametrized test recording under one ``test_id`` (its rows are
    kept apart, and in the order of ``case``: pytest-xdist runs the cases in several
    processes, and a test's rows replace that test's rows of an earlier session)."""
    if section not in SECTIONS:
        raise KeyError(f'unknown report section {section!r}')
    key = f'{section}|{test_id}' + (f'|{case}' if case else '')
    _session.setdefault(key, []).append(row)


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f'{v:.4g}'
    return str(v).replace('|', '\\|').replace('\n', ' ')


#: the modules whose tests record rows; a session that ran all of them starts the store afresh
MODULES = ('test_fuzz', 'test_invalid_files', 'test_injection', 'test_faults', 'test_record',
           'test_two_hosts')


def render(modules_run: set[str] | frozenset[str] = frozenset()) -> None:
    """Merge this session's rows into the store (or replace it, when every recording module
    ran) and write the page."""
    if not _session:
        return
    STORE.parent.mkdir(parents=True, exist_ok=True)
    import fcntl
    # pytest-xdist workers end their sessions at once: one read-merge-write at a time
    with open(STORE.with_suffix('.lock'), 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        _merge_and_write(modules_run)


def _merge_and_write(modules_run: set[str] | frozenset[str]) -> None:
    store = json.loads(STORE.read_text()) if STORE.exists() else {}
    if set(MODULES) <= set(modules_run):
        store = {}
    stamp = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    for key, rows in _session.items():
        store.pop(key.rsplit('|', 1)[0] if key.count('|') == 2 else '', None)  # (kept whole)
        store[key] = {'rows': rows, 'when': stamp}
    STORE.write_text(json.dumps(store, indent=1))
    made = (f'Written by the test suite (`make test`; see `test/reliability_report.py`), from '
            f'the last run of each test; last written {stamp}.')
    DOC.write_text(render_page(store, made))


def render_page(store: dict[str, Any], made: str, kept: str = '') -> str:
    """The page from the stored records; ``made``: who made it and when; ``kept``: a section
    to end it with as it is."""
    out = ['# Reliability report', '',
           f'{made} Machine: {platform.machine()}, Python {platform.python_version()}, '
           f'{os.cpu_count()} CPUs.', '',
           'Every node validates what it receives (joint count and names, NaN or Inf, '
           'magnitudes over the `safety.*` limits, stamps going backwards, stamps on the wrong '
           'clock, bytes that are not a message), rejects and counts bad messages by topic and reason on `/diagnostics`, and '
           'keeps running; the controllers go to their safe mode (hold, by default) when the '
           'channel is quiet for `safety.watchdog_timeout_s`. Design and parameters: '
           '[deployment.md](deployment.md#safety).', '']
    for section, (title, intro) in SECTIONS.items():
        keys = sorted(k for k in store if k.startswith(section + '|'))
        if not keys:
            continue
        out += [f'## {title}', '', intro, '']
        by_columns: dict[tuple[str, ...], list[tuple[str, dict[str, Any]]]] = {}
        for k in keys:
            for row in store[k]['rows']:
                by_columns.setdefault(tuple(row), []).append((k.split('|')[1], row))
        for cols, rows in by_columns.items():
            out.append('| test | ' + ' | '.join(cols) + ' |')
            out.append('|---' * (len(cols) + 1) + '|')
            for test_id, row in rows:
                out.append(f'| `{test_id}` | ' + ' | '.join(_cell(row[c]) for c in cols) + ' |')
            out.append('')
    text = '\n'.join(out)
    return text + ('\n' + kept.strip() + '\n' if kept.strip() else '')


def kept_section(page: Path) -> str:
    """The ``## Soak`` section of an existing page (to its end), or ''."""
    if not page.exists():
        return ''
    text = page.read_text()
    at = text.find('\n' + KEPT)
    return text[at + 1:] if at >= 0 else ''


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description='Write the reliability report from the records '
                                 'the last test runs stored (make report).')
    ap.add_argument('--out', type=Path, default=ROOT / 'docs' / 'reliability.md',
                    help='the page to write (default docs/reliability.md)')
    ap.add_argument('--store', type=Path, default=STORE, help=f'the records (default {STORE})')
    args = ap.parse_args(argv)
    if not args.store.exists():
        print(f'reliability_report: no records at {args.store}: run make test first',
              file=sys.stderr)
        return 2
    store = json.loads(args.store.read_text())
    when = sorted({v['when'] for v in store.values()})
    stamp = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    span = when[0] if len(when) == 1 else f'{when[0]} to {when[-1]}'
    made = (f'Made by `make report` (`python test/reliability_report.py --out '
            f'docs/reliability.md`) on {stamp}, from the records of the test runs of {span} '
            '(`make test` stores them in runs/reliability/).')
    args.out.write_text(render_page(store, made, kept_section(args.out)))
    print(f'wrote {args.out} ({len(store)} tests\' records)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
