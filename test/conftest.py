"""Shared fixtures: the paper's arms and scenario."""

from __future__ import annotations

import pytest

from teleop_core.arm import paper_master, paper_slave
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
