"""The test suite itself: every test asserts something that can fail, and a test run changes no
tracked file."""

from __future__ import annotations

import ast
from pathlib import Path

TEST_DIR = Path(__file__).resolve().parents[1]
#: what counts as a check: an assert, a raise, or one of these calls
CHECKS = {'raises', 'warns', 'fail', 'assert_allclose', 'assert_array_equal', 'assert_equal',
          'assert_array_less', 'assert_almost_equal'}


def _checks(fn: ast.FunctionDef, helpers: dict[str, ast.FunctionDef],
            seen: frozenset[str] = frozenset()) -> bool:
    """Whether ``fn`` asserts, raises or calls a check, itself or through a helper of its module
    that does."""
    for node in ast.walk(fn):
        if isinstance(node, (ast.Assert, ast.Raise)):
            return True
        if isinstance(node, ast.Attribute) and node.attr in CHECKS:
            return True
        if isinstance(node, ast.Name) and node.id in CHECKS:
            return True
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id in helpers and node.func.id not in seen | {fn.name}):
            if _checks(helpers[node.func.id], helpers, seen | {fn.name}):
                return True
    return False


def unchecked_tests(root: Path = TEST_DIR) -> list[str]:
    """``path:name`` of every test function that checks nothing."""
    out = []
    for path in sorted(root.rglob('test_*.py')):
        tree = ast.parse(path.read_text(), filename=str(path))
        funcs = {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        out += [f'{path.relative_to(root)}:{name}' for name, fn in funcs.items()
                if name.startswith('test_') and not _checks(fn, funcs)]
    return out


def test_every_test_checks_something():
    """No test function in test/ lacks an assert, a raise or a check call (directly or in a
    helper of its own module): a test with none cannot fail."""
    assert unchecked_tests() == []


def test_the_scan_finds_a_test_that_checks_nothing(tmp_path):
    """The scan above is not blind: a test that only runs code is found, one that asserts
    through a helper is not."""
    (tmp_path / 'test_x.py').write_text(
        'def _helper(v):\n    assert v\n\n'
        'def test_runs_only():\n    sum(range(3))\n\n'
        'def test_through_helper():\n    _helper(1)\n')
    assert unchecked_tests(tmp_path) == ['test_x.py:test_runs_only']


def test_reports_go_to_an_untracked_folder():
    """The reliability report a test run writes goes under runs/ (ignored by git), never to
    the tracked docs/reliability.md, which only `make report` writes."""
    import sys
    sys.path.insert(0, str(TEST_DIR))
    import reliability_report
    root = TEST_DIR.parent
    for path in (reliability_report.DOC, reliability_report.STORE):
        assert path.resolve().is_relative_to(root / 'runs'), path
    assert 'runs/' in (root / '.gitignore').read_text().split()
