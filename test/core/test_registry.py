"""The registry of laws: every registered law describes itself and appears, from the registry,
in the scenario schema, the benchmark's families, the tuner's search space and constraints and
the docs' table of laws, and runs; a law that does not describe itself is refused."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from teleop_apps import benchmark, tune
from teleop_core.controllers import CONTROLLERS, compiled
from teleop_core.controllers.taskspace import is_task_law
from teleop_core.controllers.base import CERTIFICATES, Controller, register
from teleop_core.scenario import ControllerConfig, load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

ROOT = Path(__file__).resolve().parents[2]
LAWS = sorted(CONTROLLERS)


@pytest.mark.parametrize('name', LAWS)
def test_every_law_describes_itself_and_is_everywhere(name):
    """Its family, description, label and certificates; its section and its name among the
    schema's choices; its family in the benchmark; gains to search and constraints in the
    tuner."""
    law = CONTROLLERS[name]
    assert law.family and law.description and set(law.certificates) <= set(CERTIFICATES)
    fields = {f.name: f for f in dataclasses.fields(ControllerConfig)}
    assert fields[name].metadata['section'] == law.description
    assert name in fields['name'].metadata['info'].choices
    assert benchmark.FAMILY[name] == law.family
    assert tune.default_gains(name), name  # its stiffness and damping gains, from its schema
    cons = tune.default_constraints(name)
    assert cons and set(cons) <= set(tune.CONSTRAINTS)
    assert ('theorem1' in cons) == ('theorem1' in law.certificates)


JOINT_LAWS = [n for n in LAWS if not is_task_law(CONTROLLERS[n])]
TASK_LAWS = [n for n in LAWS if is_task_law(CONTROLLERS[n])]


@pytest.mark.parametrize('name', JOINT_LAWS)
def test_every_law_runs_fused_and_stepwise_alike(name):
    """0.2 s of the paper scenario: the fused kernel (its dispatch) and the node objects give
    the same trajectory."""
    scn = load_scenario('paper', [f'controller.name={name}', 'duration_s=0.2'])
    a, b = simulate(scn), simulate_stepwise(scn)
    assert compiled(CONTROLLERS[name])
    np.testing.assert_allclose(a.q_m, b.q_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.q_s, b.q_s, rtol=0, atol=1e-12)


@pytest.mark.parametrize('name', TASK_LAWS)
def test_every_task_law_runs_monolithic_and_stepwise_alike(name):
    """0.2 s of the planar device at the master, the planar arm at the slave: the monolithic
    run (the delays chosen up front) and the node objects' stepping (the relays' delay lines)
    give the same trajectory, and the two sides have different kinds."""
    scn = load_scenario('device_planar', [f'controller.name={name}', 'duration_s=0.2',
                                          'operator.path.start_s=0'])
    a, b = simulate(scn), simulate_stepwise(scn)
    assert scn.master.model == 'device' and scn.slave.model == 'planar'
    np.testing.assert_array_equal(a.q_m, b.q_m)
    np.testing.assert_array_equal(a.q_s, b.q_s)
    assert np.abs(a.q_m[-1]).max() > 0.0  # the device moved


def test_the_docs_table_of_laws_is_the_registry_s():
    """docs/benchmark.md's table is the one the registry makes (tools/docs_tables.py)."""
    p = subprocess.run([sys.executable, str(ROOT / 'tools' / 'docs_tables.py'), '--check'],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    text = (ROOT / 'docs' / 'benchmark.md').read_text()
    for name in LAWS:
        assert f'| `{name}` |' in text


def test_a_law_that_does_not_describe_itself_is_refused():
    """register names what is missing (no family, no description), a taken name, an unknown
    certificate."""
    base = CONTROLLERS['nuno']

    class NoFamily(base):  # type: ignore[misc, valid-type]
        name = 'no_family'
        family = ''
    with pytest.raises(TypeError, match='family'):
        register(NoFamily)

    class Taken(base):  # type: ignore[misc, valid-type]
        name = 'proposed'
    with pytest.raises(TypeError, match='taken'):
        register(Taken)

    class BadCert(base):  # type: ignore[misc, valid-type]
        name = 'bad_cert'
        certificates = ('magic',)
    with pytest.raises(TypeError, match='certificates'):
        register(BadCert)
    assert {'no_family', 'bad_cert'}.isdisjoint(CONTROLLERS) and CONTROLLERS['proposed'] \
        is not Taken
    assert issubclass(base, Controller)
