"""Every built-in scenario x every law (monolithic) and the sweep batch give the recorded golden
results to the last bit (tools/golden.py wrote test/data/golden.json before the architecture
changed; a change of structure keeps every number)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'tools'))
import golden  # noqa: E402

RECORDED = json.loads(golden.GOLDEN.read_text())
SCENARIOS = sorted({key.split('/')[0] for key in RECORDED['monolithic']})


def test_the_golden_file_covers_every_built_in_scenario_and_law():
    """No scenario or law was added without its golden results, none is missing."""
    assert sorted(RECORDED['monolithic']) == sorted(f'{s}/{law}' for s, law in golden.cells())
    assert sorted(RECORDED['batch']) == golden.batch_laws()
    assert RECORDED['duration_s'] == golden.DURATION_S


@pytest.mark.parametrize('scenario', SCENARIOS)
def test_every_law_gives_the_golden_results(scenario):
    """Each law on this scenario: the same time series (SHA-256 of their bytes), the same
    final states and errors (exact hex floats)."""
    for key, want in RECORDED['monolithic'].items():
        if key.split('/')[0] != scenario:
            continue
        got = golden.run_cell(*key.split('/'))
        assert got == want, key


def test_the_sweep_batch_gives_the_golden_results():
    for law, want in RECORDED['batch'].items():
        assert golden.run_batch(law) == want, law
