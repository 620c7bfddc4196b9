"""The registry of arm kinds: every registered kind describes itself and appears, from the
registry, in the scenario schema and the docs' table; a new kind is one module that registers
itself, and then loads from a scenario, builds and simulates with nothing else edited; no
module outside the kinds' own tests a kind by its name; a kind that does not describe itself,
takes a name, or comes after the schema was made is refused."""

from __future__ import annotations

import ast
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from helpers import on_path
from teleop_core.engines import ENGINE_NAMES
from teleop_core.errors import ScenarioError
from teleop_core.models import kinds
from teleop_core.models.kinds import ARM_KINDS, ArmKind, register
from teleop_core.scenario import ArmConfig, build, load_scenario, scenario_names
from teleop_core.simulation import simulate, simulate_stepwise

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / 'src'
KINDS = sorted(ARM_KINDS)

#: a whole new arm kind, in one module: a two-axis Cartesian device (a point mass on two
#: prismatic joints), its model, its keys and its kind, integrated by the generic engine
TOY = '''
"""A toy arm kind: a point mass m on two prismatic joints along x and y."""

from dataclasses import dataclass

import numpy as np

from teleop_core.models.base import ArmModel, JointLimits
from teleop_core.models.kinds import ArmKind, per_joint, register
from teleop_core.schema import param


class CartesianArm(ArmModel):
    """M = m I, C = 0, G = (0, m g), X = offset + q, J = I."""

    task_dim = 2

    def __init__(self, mass, offset, viscous, coulomb, gravity):
        self.n, self.m, self.gravity = 2, float(mass), float(gravity)
        self.offset = np.asarray(offset, dtype=np.float64)
        self.viscous = np.asarray(viscous, dtype=np.float64)
        self.coulomb = np.asarray(coulomb, dtype=np.float64)
        self.joint_names = ('x', 'y')
        self.limits = JointLimits.unlimited(2)

    def inertia(self, q):
        return self.m * np.eye(2)

    def coriolis(self, q, qd):
        return np.zeros((2, 2))

    def gravity_torque(self, q):
        return np.array([0.0, self.m * self.gravity])

    def friction(self, qd):
        v = self._q(qd, 'qd')
        return self.viscous * v + self.coulomb * np.sign(v)

    def fk(self, q):
        return self.offset + self._q(q)

    def jacobian(self, q):
        return np.eye(2)

    def link_points(self, q):
        return np.vstack([self.offset, self.fk(q)])

    def jtf(self, q, force):
        return self._f(force).copy()

    def gravity_regressor(self, q):
        return np.array([[0.0], [1.0]])

    def gravity_parameters(self):
        return np.array([self.m * self.gravity])

    def acceleration(self, q, qd, tau_net):
        return (self._q(tau_net, 'tau_net') - self.friction(qd)
                - self.gravity_torque(q)) / self.m


@dataclass(frozen=True)
class CartesianKeys:
    mass_kg: float = param(1.0, 'kg', 'model toy: the moving mass', lo=0.0, lo_open=True)
    offset_m: tuple[float, ...] = param((0.0, 0.0), 'm', 'model toy: the tip at q = 0',
                                        length=2)


class ToyKind(ArmKind):
    name = 'toy'
    description = 'a point mass on two prismatic joints (task space: their plane, 2-D)'
    section = CartesianKeys
    engines = ('generic',)
    task_dim = 2
    model_type = CartesianArm

    def joint_count(self, cfg, ctx):
        return 2

    def make_arm(self, cfg, ctx):
        keys = self.keys(cfg)
        return CartesianArm(keys.mass_kg, keys.offset_m, per_joint(cfg.viscous_friction, 2),
                            per_joint(cfg.coulomb_friction, 2), ctx.gravity_m_s2)


TOY = register(ToyKind())
'''

#: what the subprocess runs with the toy installed: load, build, simulate both ways
RUN = '''
import json, sys
import numpy as np
from teleop_core.errors import ScenarioError
from teleop_core.models.kinds import kinds_table
from teleop_core.scenario import build, load_scenario, scenario_dict
from teleop_core.simulation import simulate, simulate_stepwise
scn = load_scenario(sys.argv[1])
setup = build(scn)
from teleop_core.descriptions import prefixed_urdf
import pinocchio
urdf = prefixed_urdf(setup.kind.robot_description(setup.slave_arm, 'slave'), 'slave/')
model = pinocchio.buildModelFromXML(urdf)
poses = setup.kind.link_poses(setup.slave_arm, np.array(scn.slave.q0_rad))
described = all(model.existFrame('slave/' + name) for name, _, _ in poses)
tip = [p.tolist() for name, p, _ in poses if name == 'tip']
a, b = simulate(scn), simulate_stepwise(scn)
try:
    load_scenario(sys.argv[1], ['plant.engine=builtin'])
    bad = ''
except ScenarioError as exc:
    bad = str(exc)
print(json.dumps({
    'kind': setup.kind.name, 'engine': setup.engine, 'n': setup.joint_count,
    'names': setup.master.joint_names, 'frame': setup.slave.tip_frame,
    'limits': setup.master.torque_limits, 'mass': scn.master.mass_kg,
    'engine_used': a.extra.get('engine'), 'finite': bool(np.all(np.isfinite(a.q_m))),
    'moved': float(np.max(np.abs(a.q_m[-1] - a.q_m[0]))),
    'same': float(np.max(np.abs(a.q_m - b.q_m)) + np.max(np.abs(a.q_s - b.q_s))),
    'tau_s': float(np.max(np.abs(a.tau_s))), 'table': kinds_table(),
    'dumped': scenario_dict(scn)['slave']['offset_m'], 'bad_engine': bad,
    'described': described, 'tip': tip}))
'''


TOY_SCENARIO = textwrap.dedent('''\
    name: toy
    duration_s: 2.0
    master: {model: toy, mass_kg: 2.0, q0_rad: [0.1, 0.2]}
    slave: {model: toy, mass_kg: 1.5, offset_m: [0.1, 0.0], q0_rad: [0.0, 0.3]}
    operator: {rest_point_m: [0.5, 0.5], force: {amplitude_n: [2.0, 0.0]}}
    environment: {rest_point_m: [0.4, 0.4]}
    controller: {name: nuno}
    ''')


def _install_toy(folder: Path) -> None:
    """The toy kind as an installed package would be: its module, and a distribution's
    metadata declaring it in the entry-point group (what pip writes for
    ``[project.entry-points."teleop_testbed.arm_kinds"]``)."""
    (folder / 'toy_arm.py').write_text(TOY)
    meta = folder / 'toy_arm-0.1.dist-info'
    meta.mkdir()
    (meta / 'METADATA').write_text('Metadata-Version: 2.1\nName: toy-arm\nVersion: 0.1\n')
    (meta / 'entry_points.txt').write_text(f'[{kinds.ENTRY_POINT_GROUP}]\ntoy = toy_arm\n')


def test_a_new_kind_is_one_module_that_loads_builds_and_simulates(tmp_path):
    """A toy kind (its own model, keys and engine list, in one module found through the
    entry-point group): a scenario of two toy arms with its keys loads, builds into a setup
    of that kind (its joint names, frame and torque limits resolved), simulates through the
    engines' Python loop equal to the node objects' stepping, dumps its keys, and an engine
    the kind does not list is a named error; the registry's table has its row; its default
    robot description is a URDF with the links its default poses name; teleop-sim runs it."""
    _install_toy(tmp_path)
    scenario = tmp_path / 'toy.yaml'
    scenario.write_text(TOY_SCENARIO)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path),
                                                       os.environ.get('PYTHONPATH', '')]))
    p = subprocess.run([sys.executable, '-c', RUN, str(scenario)], capture_output=True,
                       text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    assert (got['kind'], got['engine'], got['n'], got['mass']) == ('toy', 'generic', 2, 2.0)
    assert got['names'] == ['master_joint1', 'master_joint2'] and got['frame'] == 'slave_tool'
    assert got['limits'] == [100.0, 100.0]  # safety.torque_limit_nm: the model has none
    assert got['engine_used'] == 'generic' and got['finite'] and got['moved'] > 1e-3
    assert got['tau_s'] > 0.0  # the slave's law acted
    assert got['same'] <= 1e-12
    assert got['dumped'] == [0.1, 0.0]
    assert got['bad_engine'].startswith("plant.engine: got 'builtin', expected generic for "
                                        'toy arms (builtin integrates planar arms only)')
    assert '| `toy` | a point mass on two prismatic joints' in got['table']
    # what teleop-bag annotate draws, by the kinds' defaults: a URDF with a link per point
    assert got['described'] and got['tip'] == [[0.1, 0.3, 0.0]]  # offset + q0, in z = 0
    # and an application takes it as it is: teleop-sim runs it, metrics and figures
    out = tmp_path / 'out'
    p = subprocess.run([on_path('teleop_apps', 'teleop-sim'), '--scenario', str(scenario),
                        '--out', str(out)], capture_output=True, text=True, timeout=300,
                       env=env)
    assert p.returncode == 0, p.stderr
    assert json.loads((out / 'metrics.json').read_text())


def test_a_new_built_in_kind_is_one_new_file_in_models(tmp_path):
    """The same toy module dropped into a copy of teleop_core/models/ (and nothing else
    changed) is a kind of the schema, after the built-ins: a scenario of it loads and builds."""
    shutil.copytree(Path(kinds.__file__).parents[1], tmp_path / 'teleop_core',
                    ignore=shutil.ignore_patterns('__pycache__'))
    (tmp_path / 'teleop_core' / 'models' / 'toy_arm.py').write_text(TOY)
    (tmp_path / 'toy.yaml').write_text(TOY_SCENARIO)
    code = ('import json, sys, teleop_core\n'
            'from teleop_core.models.kinds import ARM_KINDS\n'
            'from teleop_core.scenario import build, load_scenario\n'
            'setup = build(load_scenario(sys.argv[1]))\n'
            'print(json.dumps([teleop_core.__file__, list(ARM_KINDS), setup.kind.name,\n'
            '                  setup.engine]))\n')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path),
                                                       os.environ.get('PYTHONPATH', '')]))
    p = subprocess.run([sys.executable, '-c', code, str(tmp_path / 'toy.yaml')],
                       capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    where, names, kind, engine = json.loads(p.stdout.strip().splitlines()[-1])
    assert where.startswith(str(tmp_path))
    assert names == [*ARM_KINDS, 'toy'] and (kind, engine) == ('toy', 'generic')


@pytest.mark.parametrize('name', KINDS)
def test_every_kind_runs_end_to_end(name):
    """A built-in scenario of each registered kind (else the paper scenario with the kind's
    ``example`` overrides) builds into a setup of that kind (each
    side's joint names, wrench frame and torque limits resolved by it) and its first 50 ms
    simulate alike in the monolithic run and the node objects' stepping."""
    kind = ARM_KINDS[name]
    scenarios = [s for s in scenario_names()
                 if load_scenario(s).master.model == load_scenario(s).slave.model == name]
    assert scenarios or kind.example, f'no built-in scenario and no example of the arm kind {name}'
    scn = (load_scenario(scenarios[0], ['duration_s=0.05']) if scenarios
           else load_scenario('paper', [*kind.example, 'duration_s=0.05']))
    assert scn.master.model == scn.slave.model == name
    setup = build(scn)
    assert setup.kind is kind and setup.task_dim == kind.task_dim
    assert setup.engine in kind.engines
    for side in ('master', 'slave'):
        s = setup.side(side)
        assert len(s.joint_names) == len(s.torque_limits) == setup.joint_count
        assert s.tip_frame
    a, b = simulate(scn), simulate_stepwise(scn)
    assert np.abs(a.q_m - b.q_m).max() <= 1e-12 and np.abs(a.q_s - b.q_s).max() <= 1e-12


@pytest.mark.parametrize('name', KINDS)
def test_every_kind_describes_itself_and_is_in_the_schema(name):
    """Its description is the schema's text of ``model``, its name among the choices, each
    of its keys an arm key with the same unit, limits and default, its engines known, its
    model type an ArmModel; the docs' table has its row."""
    kind = ARM_KINDS[name]
    fields = {f.name: f for f in dataclasses.fields(ArmConfig)}
    info = fields['model'].metadata['info']
    assert name in info.choices and f'{name}: {kind.description}' in info.description
    for f in dataclasses.fields(kind.section):
        assert fields[f.name].metadata['info'] == f.metadata['info'], f.name
        assert fields[f.name].default == f.default, f.name
    assert kind.engines and set(kind.engines) <= set(ENGINE_NAMES)
    assert f'| `{name}`' in (ROOT / 'docs' / 'robots.md').read_text()


def test_the_docs_table_of_kinds_is_the_registry_s():
    """docs/robots.md's table of arm kinds is the one the registry makes."""
    p = subprocess.run([sys.executable, str(ROOT / 'tools' / 'docs_tables.py'), '--check'],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert kinds.kinds_table() in (ROOT / 'docs' / 'robots.md').read_text()


def test_a_kind_that_does_not_describe_itself_is_refused():
    """register names what is missing, a taken name, a bad task dimension, and a new kind
    once the scenario's schema has been made from the registry."""
    base = type(ARM_KINDS['planar'])

    class NoDescription(base):  # type: ignore[misc, valid-type]
        name = 'no_description'
        description = ''
    with pytest.raises(TypeError, match='description'):
        register(NoDescription())

    class Taken(ArmKind):
        name, description, section = 'urdf', 'another', base.section
        engines, task_dim, model_type = ('generic',), 3, base.model_type
    with pytest.raises(TypeError, match='taken'):
        register(Taken())

    class Flat(base):  # type: ignore[misc, valid-type]
        name, task_dim = 'flat', 1
    with pytest.raises(TypeError, match='task_dim'):
        register(Flat())

    class Late(base):  # type: ignore[misc, valid-type]
        name = 'late'
    with pytest.raises(TypeError, match='after the scenario schema was made'):
        register(Late())
    assert sorted(ARM_KINDS) == KINDS and type(ARM_KINDS['urdf']) is not Taken
    with pytest.raises(ScenarioError, match=r"master\.model: got 'late', expected one of"):
        load_scenario('paper', ['master.model=late'])


# ---- no kind tested by its name outside its own module

def kind_tests(tree: ast.AST, names: set[str]) -> list[tuple[int, str]]:
    """(line, code) of every place in ``tree`` that tests a kind by its name: a comparison
    with a kind's name (``==``, ``!=``, ``in`` a collection holding one), a ``case`` of one,
    and a hand-kept collection of two kinds' names or more (a tuple, list, set or dict
    keys), the way ``MODELS = ('planar', 'urdf')`` was."""
    def named(node: ast.AST) -> bool:
        return isinstance(node, ast.Constant) and node.value in names

    def holds(node: ast.AST) -> bool:
        return isinstance(node, (ast.Tuple, ast.List, ast.Set)) and any(map(named, node.elts))

    found = []
    for node in ast.walk(tree):
        hit = False
        if isinstance(node, ast.Compare):
            hit = any(named(x) or holds(x) for x in [node.left, *node.comparators])
        elif isinstance(node, ast.MatchValue):
            hit = named(node.value)
        elif isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            hit = sum(map(named, node.elts)) >= 2
        elif isinstance(node, ast.Dict):
            hit = sum(named(k) for k in node.keys if k is not None) >= 2
        if hit:
            found.append((node.lineno, ast.unparse(node)))
    return found


def kinds_modules() -> set[Path]:
    """The registry's module and each registered kind's own."""
    return {Path(sys.modules[m].__file__).resolve()
            for m in {kinds.__name__} | {type(k).__module__ for k in ARM_KINDS.values()}}


def test_no_kind_is_tested_by_its_name_outside_its_own_module():
    """Across src/ (every package), only the kinds' modules and the registry's name a kind
    in a test or a list: everything else looks the kind up and asks it."""
    names, own = set(ARM_KINDS), kinds_modules()
    assert len(own) >= 3
    bad = {}
    for path in sorted(SRC.rglob('*.py')):
        if path.resolve() in own:
            continue
        found = kind_tests(ast.parse(path.read_text(), str(path)), names)
        if found:
            bad[str(path.relative_to(ROOT))] = found
    assert not bad, bad


def test_the_scan_finds_a_kind_tested_by_its_name():
    """The scan is not blind: the forms the old code had are found, a key named like a kind
    in an f-string or a call is not."""
    code = textwrap.dedent('''\
        MODELS = ('planar', 'urdf')
        if cfg.model == 'urdf':
            pass
        dim = 2 if 'planar' != scn.master.model else 3
        if model in ('urdf',):
            pass
        match kind:
            case 'planar':
                pass
        table = {'planar': 1, 'urdf': 2}
        key = f'{side}.urdf'
        err = UrdfError('urdf', value, expected)
        ''')
    lines = [line for line, _ in kind_tests(ast.parse(code), {'planar', 'urdf'})]
    assert sorted(set(lines)) == [1, 2, 4, 5, 8, 10]
