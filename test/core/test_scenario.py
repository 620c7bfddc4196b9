"""Scenario files: defaults, validation with named errors, overrides, round trip; the setup
they build (once, typed, immutable); the names the tree imports from the package."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import teleop_core.scenario
from teleop_core.errors import ScenarioError
from teleop_core.scenario import (SCENARIO_DIR, Scenario, build, dump_scenario, load_scenario,
                                  scenario_dict, torque_limits)

ROOT = Path(__file__).resolve().parents[2]


def test_paper_file_equals_builtin_defaults():
    """scenarios/paper.yaml spells out exactly the defaults (so either can be read as the paper)."""
    assert scenario_dict(load_scenario('paper')) == scenario_dict(Scenario())


def test_paper_values(paper):
    """Section 4 and REPRODUCTION.md values."""
    assert paper.master.masses_kg == (4.0, 0.5) and paper.slave.masses_kg == (3.4, 0.25)
    assert paper.slave.q0_rad == pytest.approx((math.pi / 3, math.pi / 4))
    assert paper.controller.proposed.damping == (10.0,)  # 10 I
    assert paper.controller.proposed.stiffness == (5.0,)
    assert paper.controller.proposed.error_damping == 0.1
    s = build(paper)
    assert s.forward_delay.bound == pytest.approx(0.4)
    assert s.backward_delay.bound == pytest.approx(0.3)


@pytest.mark.parametrize('override, match', [
    ('controller.proposed.dampin=3', r"controller\.proposed\.dampin: got 3, expected a known key"),
    ('duration_s=-1', r"duration_s: got -1, expected a number \(or \.inf\) > 0 \[s\]"),
    ('duration_s=.inf', r"duration_s: got inf, expected a finite number \(\.inf, until stopped, "
                        r"needs graph\.mode: realtime\)"),
    ('duration_s=abc', r"duration_s: got 'abc', expected a number"),
    ('master.q0_rad=[1, 2, 3]', r'master\.q0_rad: got \[1\.0, 2\.0, 3\.0\], expected a list of 2'),
    ('controller.name=pd', r"controller\.name: got 'pd', expected one of"),
    ('delay.forward.offset_s=0.05', r'delay\.forward\.offset_s: got 0\.05, expected >= sum'),
    ('control_period_s=0.0015', r'control_period_s: got 0\.0015, expected a whole multiple'),
    ('controller.proposed.kappa_eps=0', r'kappa_eps: got 0, expected a finite number > 0'),
    ('delay.semantics=both', r"delay\.semantics: got 'both'"),
    ('controller.master={dampin: 1}', r"controller\.master\.dampin: got 1, expected a known key"),
    ('noequals', r"--set: got 'noequals', expected key=value"),
    ('delay.forward.kind=trace', r'delay\.forward\.trace_file'),
    ('operator.force.amplitude_n=[1]', r'operator\.force\.amplitude_n: got \[1\], expected a list of at least 2'),
    ('operator.force.amplitude_n=[1,1,1]', r'operator\.force\.amplitude_n: got \[1.0, 1.0, 1.0\], expected 2 numbers \(one per task axis of the master, a planar arm\)'),
    ('environment.rest_point_m=[0,0,1]', r'environment\.rest_point_m: got \[0.0, 0.0, 1.0\], expected 2 numbers'),
    ('plant.engine=pinocchio', r'plant\.engine: got .pinocchio., expected builtin for planar arms'),
    ('master.model=urdf', r'master\.urdf: got .., expected a URDF path or a robot name'),
    ('master.masses_kg=true', r'master\.masses_kg: got True'),
])
def test_invalid_overrides_named(override, match):
    """Each bad value is rejected with its key, the value and what was expected."""
    with pytest.raises(ScenarioError, match=match):
        load_scenario('paper', [override])


def test_unknown_key_in_file(tmp_path):
    p = tmp_path / 's.yaml'
    p.write_text('operator:\n  stifness_n_per_m: 3\n')
    with pytest.raises(ScenarioError, match=r'operator\.stifness_n_per_m: got 3'):
        load_scenario(p)


def test_malformed_yaml_and_missing_file(tmp_path):
    p = tmp_path / 'bad.yaml'
    p.write_text('duration_s: [1, 2\n')
    with pytest.raises(ScenarioError, match='valid YAML'):
        load_scenario(p)
    with pytest.raises(ScenarioError, match='an existing YAML file'):
        load_scenario(tmp_path / 'nope.yaml')
    with pytest.raises(ScenarioError, match='one of: device_panda, device_panda_wall, device_planar, device_ur5, panda, panda_wall, paper, ur5'):
        load_scenario('nope')


def test_partial_file_keeps_defaults(tmp_path):
    p = tmp_path / 's.yaml'
    p.write_text('name: short\nduration_s: 2.0\ncontroller: {name: nuno}\n')
    s = load_scenario(p)
    assert (s.name, s.duration_s, s.controller.name) == ('short', 2.0, 'nuno')
    assert s.master.masses_kg == (4.0, 0.5)


def test_overrides_and_per_side_gains():
    s = load_scenario('paper', ['controller.proposed.damping=20', 'controller.slave={stiffness: [1, 2]}'])
    setup = build(s)
    assert list(setup.master_controller.params[10:12]) == [20.0, 20.0]
    assert list(setup.slave_controller.params[12:14]) == [1.0, 2.0]


def test_dump_and_reload_round_trip(tmp_path, paper):
    s = load_scenario('paper', ['delay.forward.kind=jitter', 'delay.forward.jitter_amplitude_s=0.02'])
    dump_scenario(s, tmp_path / 'r.yaml')
    assert scenario_dict(load_scenario(tmp_path / 'r.yaml')) == scenario_dict(s)


def test_trace_file_relative_to_scenario(tmp_path):
    (tmp_path / 'd.csv').write_text('0,0.1\n10,0.2\n')
    p = tmp_path / 's.yaml'
    p.write_text(yaml.safe_dump({'delay': {'forward': {'kind': 'trace', 'trace_file': 'd.csv'}}}))
    s = load_scenario(p)
    assert build(s).forward_delay.bound == pytest.approx(0.2)
    assert scenario_dict(s)['delay']['forward']['trace_file'] == str(tmp_path / 'd.csv')


def test_builtin_scenarios_all_load():
    """Every built-in scenario file loads by its name, validates and builds into a setup of
    two arms of its own joint count and delays of a finite bound; the built-ins the docs name
    are among them."""
    paths = sorted(SCENARIO_DIR.glob('*.yaml'))
    assert {'paper', 'wall', 'panda', 'panda_wall', 'ur5'} <= {p.stem for p in paths}
    for path in paths:
        scn = load_scenario(path.stem)
        assert scn.name == path.stem, (scn.name, path)
        setup = build(scn)
        assert setup.master_arm.n >= 2 and setup.slave_arm.n >= 2, path.stem
        for delay in (setup.forward_delay, setup.backward_delay):
            assert 0 <= delay.bound < float('inf'), (path.stem, delay.bound)


def test_the_setup_is_built_once_typed_and_immutable(paper):
    """build resolves the arm kind, the engine, the joint count and the task axes, and each
    side's torque limits (the law clips to them), joint names, wrench frame and state bounds;
    the setup and its sides are frozen."""
    s = build(paper)
    assert (s.kind.name, s.engine, s.joint_count, s.task_dim) == ('planar', 'builtin', 2, 2)
    assert s.master.torque_limits == torque_limits(paper, 'master') == (100.0, 100.0)
    np.testing.assert_array_equal(s.master_controller.limit, s.master.torque_limits)
    assert s.master.joint_names == ('master_joint1', 'master_joint2')
    assert (s.slave.tip_frame, s.master.state_bounds) == ('slave_tool', None)
    assert s.master_arm is s.master.arm and s.side('slave') is s.slave
    assert s.slave_controller is s.slave.controller and s.master.engine_kwargs() == {}
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.engine = 'mujoco'  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.master.torque_limits = ()  # type: ignore[misc]


def test_a_urdf_setup_carries_what_the_ros_glue_needs():
    """The Panda: its joint names, the /tf-prefixed tip frame, its effort limits, its
    position and velocity limits as state bounds, the pinocchio engine's options."""
    pytest.importorskip('pinocchio')
    s = build(load_scenario('panda'))
    assert (s.kind.name, s.engine, s.joint_count, s.task_dim) == ('urdf', 'pinocchio', 7, 3)
    assert s.slave.joint_names == tuple(f'panda_joint{i}' for i in range(1, 8))
    assert s.master.tip_frame == 'master/panda_hand_tcp'
    assert s.master.torque_limits == (87.0,) * 4 + (12.0,) * 3
    lo, hi, vmax = s.master.state_bounds
    assert lo[3] == pytest.approx(-3.0718 - 0.05) and vmax[0] == pytest.approx(2 * 2.175)
    kw = s.slave.engine_kwargs()
    assert kw['joint_limits'] is True and kw['q0'].shape == (7,)


def _imported_names() -> dict[str, set[str]]:
    """Every name the tree imports from teleop_core.scenario (src, test, tools, bench,
    examples), with where."""
    out: dict[str, set[str]] = {}
    for top in ('src', 'test', 'tools', 'bench', 'examples'):
        for path in (ROOT / top).rglob('*.py'):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.ImportFrom) and (
                        node.module == 'teleop_core.scenario'
                        or (node.level == 1 and node.module == 'scenario'
                            and path.parent == ROOT / 'src' / 'teleop_core' / 'teleop_core')):
                    for a in node.names:
                        out.setdefault(a.name, set()).add(str(path.relative_to(ROOT)))
    return out


def test_every_name_the_tree_imports_from_the_package_is_there():
    """The split into schema, io, derive, validate and build kept ``from
    teleop_core.scenario import X`` working for every X the tree uses."""
    names = _imported_names()
    assert {'load_scenario', 'build', 'Scenario', 'Setup', 'torque_limits'} <= set(names)
    missing = {n: w for n, w in names.items() if not hasattr(teleop_core.scenario, n)}
    assert not missing, missing
