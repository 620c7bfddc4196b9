"""Models and laws meet in joint space: the imports point one way, and the fused dispatch runs
every registered law's own kernel."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import teleop_core
from teleop_core.controllers import CONTROLLERS, _dispatch
from teleop_core.controllers.base import NEEDS_GRAVITY, NEEDS_REGRESSOR, Controller
from teleop_core.models.planar import ArmParams, PlanarArm

PKG = Path(teleop_core.__file__).parent
LAWS = sorted(p for p in (PKG / 'controllers').glob('*.py')
              if p.stem not in ('__init__', 'base', '_dispatch'))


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


@pytest.mark.parametrize('name', sorted(CONTROLLERS))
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
