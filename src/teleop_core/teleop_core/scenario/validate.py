"""Checks that span several keys: the time grid, the graph's options, joint counts per side,
the arm kinds (the same on both sides, unless a task-space law couples two kinds' tips; each
kind's own checks), task-space vectors per side, the map and the clutch, the wall,
per-joint gains and the delay profiles. Each failure is a :class:`ScenarioError` naming the
key, the value and what was expected. A single key's type and limits are the schema's
(:func:`~teleop_core.schema.from_dict`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..controllers import CONTROLLERS
from ..controllers.taskspace import is_task_law
from ..delay import DelayProfile
from ..errors import ScenarioError
from ..models.kinds import ArmKind
from .derive import (SIDES, arm_context, arm_kind, controller_gains, make_profile,
                     plant_engine)
from .schema import ArmConfig, Scenario

__all__ = ['validate', 'checked', 'Checked']


@dataclass(frozen=True)
class Checked:
    """What the checks resolved, for the builder to use as it is: the arm kind, the engine,
    the joint count, the task-space axes (the master's; per side below) and the two delay
    profiles."""

    kind: ArmKind
    engine: str
    joint_count: int
    task_dim: int
    forward_delay: DelayProfile
    backward_delay: DelayProfile
    #: per side: the kind, the engine, the joint count and the task axes
    kinds: dict[str, ArmKind]
    engines: dict[str, str]
    counts: dict[str, int]
    dims: dict[str, int]
    #: the law couples task spaces (a ts_* law)
    task_space: bool


def _check_len(key: str, value: tuple[float, ...], n: int, allow_one: bool = False,
               allow_empty: bool = False) -> None:
    ok = len(value) == n or (allow_one and len(value) == 1) or (allow_empty and not value)
    if not ok:
        raise ScenarioError(key, list(value), f'a list of {n} numbers (one per joint)')


def validate(scn: Scenario) -> None:
    """Checks that span several keys (joint counts, time grid, delay profiles)."""
    checked(scn)


def checked(scn: Scenario) -> Checked:
    """:func:`validate`, returning what it resolved."""
    ratio = scn.control_period_s / scn.plant_dt_s
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ScenarioError('control_period_s', scn.control_period_s,
                            f'a whole multiple of plant_dt_s = {scn.plant_dt_s:g} s')
    if scn.duration_s < scn.control_period_s:
        raise ScenarioError('duration_s', scn.duration_s, '>= control_period_s')
    if math.isinf(scn.duration_s) and scn.graph.mode != 'realtime':
        raise ScenarioError('duration_s', scn.duration_s, 'a finite number (.inf, until '
                            'stopped, needs graph.mode: realtime)')
    if scn.graph.master_from_bag and (scn.graph.plant_per_side or scn.graph.sites
                                      or scn.graph.plant_sides != 'both'):
        key = ('graph.plant_per_side' if scn.graph.plant_per_side else 'graph.sites'
               if scn.graph.sites else 'graph.plant_sides')
        raise ScenarioError(key, getattr(scn.graph, key.split('.')[1]),
                            "false / 'both' with graph.master_from_bag (the replayed master "
                            'and the simulated slave share one plant_sim)')
    kinds = {side: arm_kind(scn, side) for side in SIDES}
    task = is_task_law(CONTROLLERS[scn.controller.name])
    counts = {}
    for side in SIDES:
        arm: ArmConfig = getattr(scn, side)
        n = kinds[side].joint_count(arm, arm_context(scn, side))
        counts[side] = n
        for fname in ('viscous_friction', 'coulomb_friction'):
            _check_len(f'{side}.{fname}', getattr(arm, fname), n, allow_one=True)
        for fname in ('q0_rad', 'qd0_rad_s'):
            _check_len(f'{side}.{fname}', getattr(arm, fname), n)
        _check_len(f'{side}.torque_limit_nm', arm.torque_limit_nm, n, allow_empty=True)
    dims = {side: kinds[side].side_task_dim(getattr(scn, side), arm_context(scn, side))
            for side in SIDES}
    if task:
        # a task-space law couples the tips: the kinds and joint counts may differ, the task
        # spaces' axes may not
        if dims['master'] != dims['slave']:
            raise ScenarioError('slave.model', scn.slave.model, f'an arm with the master\'s '
                                f'{dims["master"]} task axes (its own has {dims["slave"]}): '
                                'a task-space law couples the two tips axis by axis')
    else:
        if counts['master'] != counts['slave']:
            slave = kinds['slave']
            raise ScenarioError(f'slave.{slave.count_key}',
                                slave.count_value(scn.slave, arm_context(scn, 'slave')),
                                f'as many joints as the master ({counts["master"]}; a pair '
                                'of different arms needs a task-space law, ts_*)')
        if kinds['slave'] is not kinds['master']:
            raise ScenarioError('slave.model', scn.slave.model, f"the master's kind of model "
                                f"({scn.master.model!r}): the two joint spaces must match "
                                '(or a task-space law, ts_*, couples the two tips)')
    kind = kinds['master']
    dim_m, dim_s = dims['master'], dims['slave']
    p = scn.operator.path
    master_vectors = [('operator.rest_point_m', scn.operator.rest_point_m),
                      ('operator.force.amplitude_n', scn.operator.force.amplitude_n)]
    if scn.operator.set_point_travel_m:
        master_vectors.append(('operator.set_point_travel_m', scn.operator.set_point_travel_m))
    if p.amplitude_m:
        master_vectors.append(('operator.path.amplitude_m', p.amplitude_m))
    for key, value in master_vectors:
        if len(value) != dim_m:
            raise ScenarioError(key, list(value), f'{dim_m} numbers (one per task axis of the '
                                f'master, a {kinds["master"].name} arm)')
    for key, value, empty_ok in (('operator.path.frequency_hz', p.frequency_hz, False),
                                 ('operator.path.phase_rad', p.phase_rad, True)):
        if p.amplitude_m and not (len(value) in (1, dim_m) or (empty_ok and not value)):
            raise ScenarioError(key, list(value), f'one value or {dim_m} (one per axis)')
    if len(scn.environment.rest_point_m) != dim_s:
        raise ScenarioError('environment.rest_point_m', list(scn.environment.rest_point_m),
                            f'{dim_s} numbers (one per task axis of the slave, a '
                            f'{kinds["slave"].name} arm)')
    engines = {side: plant_engine(scn, side) for side in SIDES}
    engine = engines['slave']
    w = scn.environment.wall
    if w.enabled:
        for key, value in (('environment.wall.point_m', w.point_m),
                           ('environment.wall.normal', w.normal)):
            if len(value) != dim_s:
                raise ScenarioError(key, list(value), f'{dim_s} numbers (one per task axis)')
        if not math.sqrt(sum(v * v for v in w.normal)) > 0.0:
            raise ScenarioError('environment.wall.normal', list(w.normal), 'a non-zero vector')
        # the arm's base (the task frame's origin) must lie on the free side of the plane
        if sum(p * v for p, v in zip(w.point_m, w.normal)) >= 0.0:
            raise ScenarioError('environment.wall.point_m', list(w.point_m),
                                'a wall in front of the slave arm\'s base (the base at the '
                                'origin lies behind this plane, inside the wall)')
    for side in SIDES:
        kinds[side].check(getattr(scn, side), arm_context(scn, side), engines[side])
    if scn.taskspace.posture_rad:
        _check_len('taskspace.posture_rad', scn.taskspace.posture_rad, counts['slave'])
    m = scn.mapping
    if m.offset_m and len(m.offset_m) != dim_s:
        raise ScenarioError('mapping.offset_m', list(m.offset_m), f'{dim_s} numbers [m] (a '
                            'point of the slave\'s base frame) or empty')
    c = m.clutch_released_s
    if len(c) % 2 or any(b <= a for a, b in zip(c, c[1:])) or any(v < 0 for v in c):
        raise ScenarioError('mapping.clutch_released_s', list(c), 'pairs of times [s], '
                            'increasing: released from t_1 to t_2, t_3 to t_4, ...')
    for side in SIDES:
        gains = controller_gains(scn, side)
        per = dims[side] if task else counts[side]
        for f in dataclasses.fields(gains):
            v = getattr(gains, f.name)
            if isinstance(v, tuple):
                ok = len(v) in (1, per)
                if not ok:
                    what = 'one per task axis' if task else 'one per joint'
                    raise ScenarioError(f'controller.{scn.controller.name}.{f.name}', list(v),
                                        f'a list of {per} numbers ({what})')
    n = counts['master']
    # raise on an inconsistent profile
    forward, backward = make_profile(scn, 'forward'), make_profile(scn, 'backward')
    return Checked(kind, engine, n, dim_m, forward, backward, kinds, engines, counts, dims,
                   task)
