"""Shared fixtures: the paper's arms and scenario."""

from __future__ import annotations

import pytest

from teleop_core.models.planar import paper_master, paper_slave
from teleop_core.scenario import load_scenario


@pytest.fixture
def master_arm():
    return paper_master()


@pytest.fixture
def slave_arm():
    return paper_slave()


@pytest.fixture
def paper():
    return load_scenario('paper')


#: the domains tests take in turn (100..232, from a per-process start; after 232, 100 again:
#: tests run one at a time, so a domain comes round again long after its last test ended)
_START = 100 + __import__('os').getpid() % 50
_DOMAINS = __import__('itertools').cycle([*range(_START, 233), *range(100, _START)])


@pytest.fixture
def domain_id(monkeypatch):
    """A ROS domain of this test's own, with discovery kept on localhost."""
    d = next(_DOMAINS)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(d))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return d


def pytest_sessionfinish(session, exitstatus):
    """Write docs/reliability.md from what the reliability tests recorded."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    import reliability_report
    modules = {Path(str(item.fspath)).stem for item in getattr(session, 'items', [])}
    reliability_report.render(modules)


@pytest.fixture(scope='session')
def dask_runner():
    """One local Dask cluster of 2 worker processes for the campaign tests (opened once)."""
    from teleop_core.campaign import Runner
    runner = Runner(workers=2)
    with runner:
        yield runner
