"""Models and laws meet in joint space: the imports point one way, and the fused dispatch runs
every registered law's own kernel. The test suite writes each of its helpers once
(test/helpers.py)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import teleop_core
from teleop_core.controllers import CONTROLLERS, _dispatch, compiled
from teleop_core.controllers.base import NEEDS_GRAVITY, NEEDS_REGRESSOR, Controller
from teleop_core.models.planar import ArmParams, PlanarArm

PKG = Path(teleop_core.__file__).parent
LAWS = sorted(p for p in (PKG / 'controllers').glob('*.py')
              if p.stem not in ('__init__', 'base', '_dispatch'))
TESTS = Path(__file__).resolve().parents[1]
SHARED = TESTS / 'helpers.py'
#: the names the copies of the shared helpers went by before they were shared
FORMER_NAMES = {'wait_for', 'wait_stepping'}
#: how a copy of ``exe`` finds an executable
LOOKUP = 'get_package_prefix'
#: copies a module may keep (none: every module uses the shared helpers)
PENDING: dict[str, set[str]] = {}


def _imports(path: Path) -> set[str]:
    """Every module a file imports (relative imports resolved inside teleop_core)."""
    tree = ast.parse(path.read_text())
    pkg = path.relative_to(PKG.parent).with_suffix('').parts[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = list(pkg[:len(pkg) - node.level + 1]) if node.level else []
            mod = '.'.join(base + ([node.module] if node.module else []))
            found.add(mod)
            found.update(f'{mod}.{a.name}' for a in node.names)
    return found


def test_models_import_no_law():
    for path in (PKG / 'models').glob('*.py'):
        bad = {m for m in _imports(path) if m.startswith('teleop_core.controllers')}
        assert not bad, (path.name, bad)


def test_the_law_interface_imports_no_law_and_no_model_implementation():
    mods = _imports(PKG / 'controllers' / 'base.py')
    bad = {m for m in mods if m.startswith('teleop_core.controllers.')
           or m.startswith('teleop_core.models.planar') or m.startswith('teleop_core.models.urdf')}
    assert not bad, bad


@pytest.mark.parametrize('law', LAWS, ids=lambda p: p.stem)
def test_a_law_imports_neither_a_model_nor_the_dispatch(law):
    mods = _imports(law)
    bad = {m for m in mods if m.startswith('teleop_core.models')
           or m.startswith('teleop_core.controllers._dispatch')}
    assert not bad, bad


@pytest.mark.parametrize('name', sorted(n for n, law in CONTROLLERS.items() if compiled(law)))
@pytest.mark.parametrize('n', [2, 3])
def test_the_dispatch_runs_each_laws_own_kernel(name, n):
    """The fused entry point and Controller.step give the same torque and state, to the bit."""
    rng = np.random.default_rng(7)
    arm = PlanarArm(ArmParams(tuple(rng.uniform(0.3, 3.0, n)), tuple(rng.uniform(0.4, 1.2, n))))
    cls = CONTROLLERS[name]
    gains = cls.gains_type()
    kw = {f.name: (getattr(gains, f.name)[0],) for f in gains.__dataclass_fields__.values()
          if isinstance(getattr(gains, f.name), tuple)}  # per-joint gains for n joints
    if name == 'case3':
        kw['membership_count'] = 2
    ctrl: Controller = cls(arm, cls.gains_type(**kw), torque_limit_nm=30.0)
    twin: Controller = cls(arm, cls.gains_type(**kw), torque_limit_nm=30.0)
    for k in range(20):
        q, qd = (rng.uniform(-1.5, 1.5, n) for _ in range(2))
        remote = rng.uniform(-1.5, 1.5, cls.payload_width(n))
        if cls.channel_scalars:
            remote[-1] = k  # a step count or an energy: increasing
        f = rng.uniform(-20, 20, 2)
        tau = ctrl.step(q, qd, remote, f)
        grav = arm.gravity_torque(q) if cls.needs & NEEDS_GRAVITY else np.zeros(n)
        reg = arm.gravity_regressor(q) if cls.needs & NEEDS_REGRESSOR else np.zeros((n, 0))
        out, aux = np.empty(n), np.empty(n + 3)
        _dispatch._k_control(cls.kind, twin.params, twin.state, q, qd, remote,
                             arm.jtf(q, f), grav, reg, twin.dt, twin.limit, out, aux)
        np.testing.assert_array_equal(tau, out)
        np.testing.assert_array_equal(ctrl.aux, aux)
        np.testing.assert_array_equal(ctrl.state, twin.state)
        pay = np.empty(cls.payload_width(n))
        _dispatch._k_emit(cls.kind, twin.params, twin.state, q, qd, arm.jtf(q, f), pay)
        np.testing.assert_array_equal(ctrl.emit(q, qd, f), pay)
        a, b = np.zeros(2), np.zeros(2)
        _dispatch._k_estimate_norms(cls.kind, twin.params, twin.state, n, b)
        a[:] = ctrl.estimate_norms()
        np.testing.assert_array_equal(a, b)


def shared_helpers(path: Path = SHARED) -> set[str]:
    """The names in the shared module's ``__all__``."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, 'id', '') == '__all__'
                                                for t in node.targets):
            return set(ast.literal_eval(node.value))
    raise AssertionError(f'{path} has no __all__')


def helper_copies(path: Path, shared: set[str]) -> set[str]:
    """What in ``path`` copies a shared helper: each function named as one (leading
    underscores aside) or as a copy was named before, and ``get_package_prefix`` if the module
    looks executables up itself."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if node.name.lstrip('_') in shared | FORMER_NAMES:
                found.add(node.name)
        elif isinstance(node, ast.ImportFrom):
            if any(a.name == LOOKUP for a in node.names):
                found.add(LOOKUP)
        elif isinstance(node, ast.Attribute) and node.attr == LOOKUP:
            found.add(LOOKUP)
    return found


def copies_in(root: Path, shared_module: Path) -> dict[str, set[str]]:
    """``{path: copies}`` for every Python file under ``root`` but the shared module, beyond
    the copies PENDING allows."""
    shared = shared_helpers(shared_module)
    out = {}
    for path in sorted(root.rglob('*.py')):
        if path == shared_module:
            continue
        rel = path.relative_to(root).as_posix()
        extra = helper_copies(path, shared) - PENDING.get(rel, set())
        if extra:
            out[rel] = extra
    return out


def test_the_shared_helpers_are_defined_there():
    """Every name in test/helpers.py's ``__all__`` is a function of that module, with a
    docstring."""
    defs = {n.name: n for n in ast.parse(SHARED.read_text()).body
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
    names = shared_helpers()
    assert {'exe', 'wait_until', 'wait_for_text'} <= names
    for name in names:
        assert name in defs and ast.get_docstring(defs[name]), name


def test_no_test_module_copies_a_shared_helper():
    """No module under test/ defines its own ``exe``, ``wait_for_text`` or any other helper of
    test/helpers.py (nor one by a name a copy had, ``_wait_for``, ``_wait_stepping``), nor
    looks executables up with get_package_prefix: each helper is written once."""
    assert copies_in(TESTS, SHARED) == {}


def test_the_scan_finds_a_copy(tmp_path):
    """The scan above is not blind: a private ``_exe``, a ``_wait_for`` and a
    get_package_prefix lookup are found, a module importing the helpers is not."""
    shared = tmp_path / 'helpers.py'
    shared.write_text("__all__ = ['exe', 'wait_for_text']\n\n\ndef exe(pkg, name):\n"
                      "    from ament_index_python.packages import get_package_prefix\n"
                      "    return get_package_prefix(pkg)\n")
    (tmp_path / 'sub').mkdir()
    (tmp_path / 'sub' / 'test_copy.py').write_text(
        'import ament_index_python.packages as aip\n\n\n'
        'def _exe(pkg, name):\n    return aip.get_package_prefix(pkg)\n\n\n'
        'def _wait_for(path, text):\n    pass\n')
    (tmp_path / 'test_clean.py').write_text(
        'from helpers import exe, wait_for_text\n\n\n'
        'def _wait_for_recording(path):\n    wait_for_text(path, exe, 1)\n')
    assert copies_in(tmp_path, shared) == {'sub/test_copy.py': {'_exe', '_wait_for', LOOKUP}}
