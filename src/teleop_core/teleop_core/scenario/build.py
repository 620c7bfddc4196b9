"""The builder: a checked scenario in, one typed, immutable :class:`Setup` out.

The setup holds the core objects a scenario describes (arms, laws, delay profiles, operator
and environment) and what was resolved on the way (the arm kind, the engine, the joint count,
the task-space axes, each side's torque limits, joint names, wrench frame, state bounds and
engine options). The simulation, the nodes and the applications receive it; nothing below the
builder needs to read the raw scenario again to re-derive those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..controllers import CONTROLLERS, Controller
from ..delay import DelayProfile
from ..controllers.taskspace import PortOptions, is_task_law, rpy_matrix
from ..forces import HandPath, SpringDamper, Trapezoid
from ..models.base import ArmModel
from ..models.kinds import ArmKind
from ..taskspace import DeviceMap
from .derive import (SIDES, arm_context, controller_gains, engine_options, make_arm, task_dim,
                     torque_limits)
from .schema import Scenario
from .validate import checked

__all__ = ['Setup', 'SideSetup', 'build', 'make_side_controller', 'device_map', 'port_options']

Vec = npt.NDArray[np.float64]


@dataclass(frozen=True)
class SideSetup:
    """One side, built: its arm model and law, and what its kind resolved for it.

    ``torque_limits`` [N m] per joint; ``joint_names``: the JointState names on the wire;
    ``tip_frame``: the wrench's frame_id; ``state_bounds``: the input guard's per-joint bounds
    (q_lo, q_hi [rad], |qdot| max [rad/s]) from the model's limits, or None;
    ``engine_options``: (name, value) pairs the side's engine is made with
    (:meth:`engine_kwargs`); ``kind``, ``engine``: the side's arm kind and engine."""

    name: str
    arm: ArmModel
    controller: Controller
    torque_limits: tuple[float, ...]
    joint_names: tuple[str, ...]
    tip_frame: str
    state_bounds: tuple[Vec, Vec, Vec] | None
    engine_options: tuple[tuple[str, Any], ...]
    #: the side's arm kind and engine (a task-space pair's two sides may differ)
    kind: ArmKind | None = None
    engine: str = ''

    def engine_kwargs(self) -> dict[str, Any]:
        """The engine options as keyword arguments (a new dict)."""
        return dict(self.engine_options)


@dataclass(frozen=True)
class Setup:
    """The core objects a scenario describes: what the simulation and the nodes are made of.

    ``kind``: the master's arm kind (both sides' for a joint-space law; each side's is its
    :class:`SideSetup`'s); ``engine``: ``plant.engine`` resolved for the slave;
    ``joint_count``: the master's; ``task_dim``: task-space axes; ``master``, ``slave``: each
    side's :class:`SideSetup`; ``task_space``: a task-space law couples the two tips. The laws keep their state in their controllers, which a run
    advances: build a setup per run."""

    scenario: Scenario
    kind: ArmKind
    engine: str
    joint_count: int
    task_dim: int
    master: SideSetup
    slave: SideSetup
    forward_delay: DelayProfile
    backward_delay: DelayProfile
    operator: SpringDamper
    environment: SpringDamper
    task_space: bool = False

    def side(self, name: str) -> SideSetup:
        """``master`` or ``slave``."""
        if name not in SIDES:
            raise ValueError(f'side must be one of {SIDES}, got {name!r}')
        return self.master if name == 'master' else self.slave

    @property
    def master_arm(self) -> ArmModel:
        return self.master.arm

    @property
    def slave_arm(self) -> ArmModel:
        return self.slave.arm

    @property
    def master_controller(self) -> Controller:
        return self.master.controller

    @property
    def slave_controller(self) -> Controller:
        return self.slave.controller


def make_side_controller(scn: Scenario, side: str, arm: ArmModel,
                         limits: tuple[float, ...] | None = None) -> Controller:
    """The selected law for one side, on ``arm``, with the side's gains and torque limits
    (``limits``, if resolved already); a task-space law with its port
    (:func:`port_options`)."""
    cls = CONTROLLERS[scn.controller.name]
    kw: dict[str, Any] = {}
    if is_task_law(cls):
        kw['port'] = port_options(scn, side)
    return cls(arm, controller_gains(scn, side), control_period_s=scn.control_period_s,
               torque_limit_nm=limits if limits is not None else torque_limits(scn, side, arm),
               **kw)


def device_map(scn: Scenario) -> DeviceMap:
    """The master-to-B map of ``mapping``, its offset resolved: an empty ``offset_m`` maps the
    master's initial tip onto the slave's (no jump at the start)."""
    m = scn.mapping
    dim = task_dim(scn, 'slave')
    rot = rpy_matrix(m.rotation_rpy_rad)
    if dim == 2:  # a planar pair: the yaw alone
        yaw = m.rotation_rpy_rad[2]
        rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    if m.offset_m:
        offset = np.asarray(m.offset_m, dtype=np.float64)
    else:
        x_m = make_arm(scn, 'master').fk(np.asarray(scn.master.q0_rad, dtype=np.float64))
        x_s = make_arm(scn, 'slave').fk(np.asarray(scn.slave.q0_rad, dtype=np.float64))
        offset = x_s - m.position_scale * (rot @ x_m)
    return DeviceMap(m.position_scale, tuple(map(tuple, rot)), tuple(offset.tolist()),
                     m.force_scale)


def port_options(scn: Scenario, side: str) -> PortOptions:
    """What a task-space law's port on ``side`` needs of the scenario."""
    t = scn.taskspace
    master = side == 'master'
    return PortOptions(side, tuple(getattr(scn, side).q0_rad),
                       device_map(scn) if master else None,
                       scn.mapping.clutch_released_s if master else (),
                       t.orientation, t.orientation_stiffness_nm_rad,
                       t.orientation_damping_nm_s_rad, t.posture_stiffness_nm_rad,
                       t.posture_damping_nm_s_rad, t.dls_lambda_max, t.dls_manipulability,
                       t.joint_limit_margin_rad, t.joint_limit_stiffness_nm_rad,
                       t.velocity_limit_fraction, t.velocity_limit_damping_nm_s_rad,
                       () if master else tuple(t.posture_rad))


def _side(scn: Scenario, kind: ArmKind, side: str, engine: str) -> SideSetup:
    arm = kind.make_arm(getattr(scn, side), arm_context(scn, side))
    limits = torque_limits(scn, side, arm)
    peak = getattr(arm, 'peak_n', None)
    if peak is not None and is_task_law(CONTROLLERS[scn.controller.name]) \
            and not getattr(scn, side).torque_limit_nm:
        # a device behind a task-space law: its port limits the force's norm to the peak
        # exactly, so no axis needs the box inside the sphere (peak / sqrt(3))
        limits = (float(peak),) * arm.n
    s = scn.safety
    return SideSetup(side, arm, make_side_controller(scn, side, arm, limits), limits,
                     kind.joint_names(arm, side), kind.tip_frame(arm, side),
                     kind.state_bounds(arm, s.urdf_position_margin_rad, s.urdf_velocity_factor),
                     tuple(engine_options(scn, side).items()), kind, engine)


def build(scn: Scenario) -> Setup:
    """Check ``scn`` (:func:`~teleop_core.scenario.validate.validate`) and build its setup."""
    parts = checked(scn)
    master, slave = (_side(scn, parts.kinds[side], side, parts.engines[side])
                     for side in SIDES)
    f = scn.operator.force
    # a moving set point x_m0 + s(t) travel adds -k_h s(t) travel to F_h: it is carried as
    # part of the trapezoid (same envelope), so every engine and kernel sees it unchanged
    amp = np.asarray(f.amplitude_n, dtype=np.float64)
    if scn.operator.set_point_travel_m:
        amp = amp - scn.operator.stiffness_n_per_m * np.asarray(scn.operator.set_point_travel_m)
    p = scn.operator.path
    drive = Trapezoid(amp, f.t_rise_start_s, f.t_rise_end_s, f.t_fall_start_s, f.t_fall_end_s)
    if p.amplitude_m:
        # the hand's set point on its path: -k_h (x_m0(t) - rest) joins the external force
        drive = HandPath(drive, scn.operator.stiffness_n_per_m, p.amplitude_m,
                         p.frequency_hz, p.phase_rad or (0.0,), p.start_s)
    op = SpringDamper(scn.operator.damping_n_s_per_m, scn.operator.stiffness_n_per_m,
                      scn.operator.rest_point_m, drive)
    w = scn.environment.wall
    # the builtin and pinocchio engines model the wall as a unilateral spring-damper; MuJoCo
    # as its own contact (engine_options)
    wall = ((w.stiffness_n_per_m, w.damping_n_s_per_m, w.point_m, w.normal)
            if w.enabled and parts.engines['slave'] != 'mujoco' else None)
    env = SpringDamper(scn.environment.damping_n_s_per_m, scn.environment.stiffness_n_per_m,
                       scn.environment.rest_point_m, wall=wall)
    return Setup(scn, parts.kind, parts.engine, parts.joint_count, parts.task_dim, master,
                 slave, parts.forward_delay, parts.backward_delay, op, env, parts.task_space)
