"""What a scenario's keys resolve to, one piece at a time: the arm kind (looked up in the
registry, :mod:`teleop_core.models.kinds`) and the engine, each side's arm model, torque
limits and engine options, the laws' gains and the delay profiles.

The checks (:mod:`.validate`) and the builder (:mod:`.build`) both take their pieces from
here; code below the builder receives the built :class:`~teleop_core.scenario.build.Setup`
instead. The functions stay public for callers that hold only a scenario.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..delay import (ConstantDelay, DelayProfile, JitterDelay, ScaledDelay, SinusoidDelay,
                     TraceDelay)
from ..errors import ScenarioError
from ..models.base import ArmModel
from ..models.kinds import ARM_KINDS, ArmContext, ArmKind, arm_kind as _lookup, per_joint
from ..schema import from_dict
from .schema import DelayProfileConfig, Scenario

__all__ = ['SIDES', 'arm_kind', 'arm_context', 'plant_engine', 'joint_count', 'task_dim',
           'make_arm', 'torque_limits', 'engine_options', 'controller_gains', 'make_profile',
           'per_joint']

SIDES = ('master', 'slave')


def arm_kind(scn: Scenario, side: str = 'master') -> ArmKind:
    """The kind of ``side``'s arm (``<side>.model``, from the registry)."""
    return _lookup(getattr(scn, side).model, f'{side}.model')


def arm_context(scn: Scenario, side: str) -> ArmContext:
    """What ``side``'s kind needs from the rest of the scenario."""
    return ArmContext(side, scn.gravity_m_s2, scn.base_dir)


def plant_engine(scn: Scenario, side: str = 'slave') -> str:
    """The engine that integrates ``side``'s arm (``plant.engine``, with ``auto`` resolved: the
    arm kind's first engine). A pair of two kinds (a task-space law's) runs each side on
    ``plant.engine`` where its kind lists it and on its kind's first engine where only the
    other's does; an engine neither kind lists is an error naming the ones they do."""
    engine, kind = scn.plant.engine, arm_kind(scn, side)
    if engine == 'auto':
        return kind.engines[0]
    if engine in kind.engines:
        return engine
    other = arm_kind(scn, 'master' if side == 'slave' else 'slave')
    if other is not kind and engine in other.engines:
        return kind.engines[0]
    others = [k.name for k in ARM_KINDS.values() if engine in k.engines]
    does = (f'{engine} integrates {" and ".join(others)} arms only' if others
            else f'no registered arm kind lists {engine}')
    raise ScenarioError('plant.engine', engine,
                        f'{" or ".join(kind.engines)} for {kind.name} arms ({does})')


def joint_count(scn: Scenario, side: str = 'master') -> int:
    """Controlled joints of a side (the kind's count: a URDF arm's from its model)."""
    return arm_kind(scn, side).joint_count(getattr(scn, side), arm_context(scn, side))


def task_dim(scn: Scenario, side: str = 'master') -> int:
    """Task-space axes of a side: its kind's (2 for planar arms, their plane; 3 for URDF arms,
    the base frame; a device's, its own)."""
    return arm_kind(scn, side).side_task_dim(getattr(scn, side), arm_context(scn, side))


def make_arm(scn: Scenario, side: str) -> ArmModel:
    """The arm model of one side, made by its kind (URDF models are loaded once per process
    and shared)."""
    return arm_kind(scn, side).make_arm(getattr(scn, side), arm_context(scn, side))


def torque_limits(scn: Scenario, side: str, arm: ArmModel | None = None) -> tuple[float, ...]:
    """Per-joint torque limits of one side [N m]: the scenario's, else the model's (a URDF's
    effort limits), else the safety default (also for joints the URDF leaves unlimited).
    ``arm``: the side's model if made already."""
    a = getattr(scn, side)
    if a.torque_limit_nm:
        return tuple(a.torque_limit_nm)
    return arm_kind(scn, side).torque_limits(arm if arm is not None else make_arm(scn, side),
                                             scn.safety.torque_limit_nm)


def engine_options(scn: Scenario, side: str) -> dict[str, Any]:
    """Options of the engine of one side: the engine's own (the environment MuJoCo models for
    the slave) and what the side's kind gives it (an MJCF)."""
    engine = plant_engine(scn, side)
    extra = arm_kind(scn, side).engine_options(getattr(scn, side), arm_context(scn, side),
                                               engine)
    if engine == 'pinocchio':
        return {'q0': np.array(getattr(scn, side).q0_rad, dtype=np.float64),
                'joint_limits': scn.plant.joint_limits, **extra}
    if engine != 'mujoco':
        return extra
    mj = scn.plant.mujoco
    w = scn.environment.wall
    wall = w if (side == 'slave' and w.enabled) else None
    return {'integrator': mj.integrator, 'wall': wall, 'solimp': mj.solimp,
            'tip_radius_m': mj.tip_radius_m, **extra}


def controller_gains(scn: Scenario, side: str) -> Any:
    """Gains of the selected law for one side, with that side's overrides applied."""
    name = scn.controller.name
    base = getattr(scn.controller, name)
    overrides = getattr(scn.controller, side)
    return from_dict(type(base), overrides, f'controller.{side}', base=base)


def make_profile(scn: Scenario, direction: str) -> DelayProfile:
    """The delay profile of ``direction`` (forward: d_m, backward: d_s), scaled."""
    base = _make_base_profile(scn, direction)
    return base if scn.delay.scale == 1.0 else ScaledDelay(base, scn.delay.scale)


def _make_base_profile(scn: Scenario, direction: str) -> DelayProfile:
    cfg: DelayProfileConfig = getattr(scn.delay, direction)
    key = f'delay.{direction}'
    if cfg.kind == 'constant':
        return ConstantDelay(cfg.offset_s)
    if cfg.kind == 'trace':
        if not cfg.trace_file:
            raise ScenarioError(f'{key}.trace_file', cfg.trace_file, 'a CSV path (kind trace)')
        path = Path(cfg.trace_file)
        if not path.is_absolute() and scn.base_dir:
            path = Path(scn.base_dir) / path
        return TraceDelay.from_csv(path)
    if not (len(cfg.amplitudes_s) == len(cfg.frequencies_rad_s) == len(cfg.phases_rad)):
        raise ScenarioError(f'{key}.amplitudes_s', list(cfg.amplitudes_s),
                            'as many amplitudes as frequencies_rad_s and phases_rad')
    total = sum(abs(a) for a in cfg.amplitudes_s)
    if cfg.offset_s < total:
        raise ScenarioError(f'{key}.offset_s', cfg.offset_s,
                            f'>= sum of |amplitudes_s| = {total:g} s, so that the delay is >= 0')
    base = SinusoidDelay(cfg.offset_s, cfg.amplitudes_s, cfg.frequencies_rad_s, cfg.phases_rad)
    if cfg.kind == 'jitter':
        return JitterDelay(base, cfg.jitter_amplitude_s, cfg.jitter_correlation_s, cfg.seed)
    return base
