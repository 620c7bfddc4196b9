"""Serial arms from URDF, with Pinocchio for their dynamics.

``UrdfArm(urdf, joints, tip, locked)`` loads the URDF's kinematic tree (meshes are not read),
locks every joint that is not controlled at a given position (Pinocchio's reduced model: the
bodies beyond a locked joint become part of its parent) and gives, in the controlled joints'
order:

* ``M(q)``: ``crba`` (it fills the upper triangle; the lower is mirrored here);
* ``C(q, qdot)``: ``computeCoriolisMatrix`` (Mdot - 2C is skew, Property 2);
* ``G(q)``: ``computeGeneralizedGravity``, with gravity along the base frame's -z;
* the tip: ``framesForwardKinematics`` and the frame Jacobian in ``LOCAL_WORLD_ALIGNED``
  (linear rows): the tip's position and velocity in the base frame, J^T F for a 3-D force F
  at the tip frame's origin;
* ``qddot``: ``aba`` (the articulated-body algorithm) for tau - f(qdot) - J^T F;
* the gravity regressor: ``computeJointTorqueRegressor`` at qdot = qddot = 0, keeping each
  body's mass and first moments (m, m c_x, m c_y, m c_z), the only parameters G depends on;
* the joint limits of the URDF (position, velocity, effort).

Friction is not in a URDF: viscous and Coulomb coefficients per joint come from the scenario.
Continuous joints (Pinocchio stores cos and sin) take an angle here like any revolute joint.

Robots shipped in the ``example-robot-data`` wheel are found on disk by name
(:data:`ROBOTS`); nothing is downloaded.

:data:`URDF` (:class:`UrdfKind`) is the arm kind ``model: urdf``, registered here: its keys
(``urdf``, ``joints``, ``locked_joints``, ``locked_positions``, ``tip_frame``, ``mjcf``), the
pinocchio and mujoco engines, and the joint names, tip frame, limits and URDF text the ROS glue
and the bags take from it.
"""

from __future__ import annotations

import functools
import importlib.metadata
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from ..errors import ScenarioError
from ..schema import param
from .base import ArmModel, JointLimits
from .kinds import ArmContext, ArmKeys, ArmKind, LinkPose, quat_from_matrix, register

__all__ = ['UrdfArm', 'ROBOTS', 'RobotEntry', 'robot_path', 'robots_dir', 'UrdfError',
           'UrdfKeys', 'UrdfKind', 'URDF']

Vec = npt.NDArray[np.float64]


class UrdfError(ValueError):
    """A URDF, a joint, a frame or a robot name that cannot be used; names the bad thing."""

    def __init__(self, what: str, value: object, expected: str) -> None:
        self.what, self.value, self.expected = what, value, expected
        super().__init__(f'{what}: got {value!r}, expected {expected}')


@dataclass(frozen=True)
class RobotEntry:
    """A robot of the example-robot-data wheel: its URDF (relative to the robots folder), the
    joints controlled by default (the others are locked at 0) and the tip frame."""

    urdf: str
    joints: tuple[str, ...]
    tip: str


_UR = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
       'wrist_2_joint', 'wrist_3_joint')
ROBOTS: dict[str, RobotEntry] = {
    'panda': RobotEntry('panda_description/urdf/panda.urdf',
                        tuple(f'panda_joint{i}' for i in range(1, 8)), 'panda_hand_tcp'),
    'ur3': RobotEntry('ur_description/urdf/ur3_robot.urdf', _UR, 'tool0'),
    'ur5': RobotEntry('ur_description/urdf/ur5_robot.urdf', _UR, 'tool0'),
    'ur10': RobotEntry('ur_description/urdf/ur10_robot.urdf', _UR, 'tool0'),
    'kinova': RobotEntry('kinova_description/robots/kinova.urdf',
                         tuple(f'j2s6s200_joint_{i}' for i in range(1, 7)),
                         'j2s6s200_end_effector'),
    'z1': RobotEntry('z1_description/urdf/z1.urdf', tuple(f'joint{i}' for i in range(1, 7)),
                     'gripperStator'),
    'xarm7': RobotEntry('xarm_description/urdf/xarm7.urdf',
                        tuple(f'joint{i}' for i in range(1, 8)), 'link_eef'),
    'two_dof': RobotEntry('asr_twodof_description/urdf/TwoDofs.urdf', ('J1', 'J2'), 'Tip'),
    'double_pendulum': RobotEntry('double_pendulum_description/urdf/double_pendulum.urdf',
                                  ('joint1', 'joint2'), 'link2'),
}


def robots_dir() -> Path:
    """The robots folder of the installed example-robot-data wheel."""
    try:
        dist = importlib.metadata.distribution('example-robot-data')
    except importlib.metadata.PackageNotFoundError as exc:
        raise UrdfError('robot', 'example-robot-data', 'the example-robot-data wheel installed '
                        '(pip install example-robot-data)') from exc
    return Path(str(dist.locate_file('cmeel.prefix/share/example-robot-data/robots')))


def robot_path(name_or_path: str) -> tuple[Path, RobotEntry | None]:
    """A URDF file: a path, or the name of a robot of :data:`ROBOTS`."""
    if name_or_path in ROBOTS:
        entry = ROBOTS[name_or_path]
        path = robots_dir() / entry.urdf
        if not path.is_file():
            raise UrdfError('robot', name_or_path, f'its URDF at {path} (the wheel is incomplete)')
        return path, entry
    path = Path(name_or_path).expanduser()
    if path.suffix.lower() in ('.urdf', '.xml') or '/' in name_or_path:
        if not path.is_file():
            raise UrdfError('urdf', name_or_path, 'an existing URDF file')
        return path, None
    raise UrdfError('robot', name_or_path, 'a URDF path or one of ' + ', '.join(sorted(ROBOTS)))


def _pin() -> Any:
    import pinocchio  # a large library: only loaded for URDF arms
    return pinocchio


class UrdfArm(ArmModel):
    """A serial arm from a URDF (see the module docstring). ``joints``: the controlled joints,
    in order (default: the robot's entry, else every 1-DOF joint); ``locked``: positions of the
    other joints [rad or m] (default 0); ``tip``: the frame whose origin is the tip (default: the
    robot's entry, else the last frame); ``viscous`` [N m s/rad], ``coulomb`` [N m]: friction
    per controlled joint (default 0); ``gravity`` [m/s^2] along the base frame's -z (default:
    Pinocchio's, 9.81)."""

    task_dim = 3

    def __init__(self, urdf: str, joints: Sequence[str] = (), tip: str = '',
                 locked: dict[str, float] | None = None, viscous: Sequence[float] = (),
                 coulomb: Sequence[float] = (), gravity: float | None = None) -> None:
        pin = _pin()
        self.pin = pin
        path, entry = robot_path(urdf)
        self.urdf_path = path
        self.urdf_text = path.read_text()
        try:
            full = pin.buildModelFromUrdf(str(path))
        except Exception as exc:  # noqa: BLE001  Pinocchio raises plain RuntimeErrors
            raise UrdfError('urdf', str(path), f'a URDF Pinocchio can load ({exc})') from exc
        names = list(full.names)[1:]
        if not joints:
            joints = entry.joints if entry else tuple(
                nm for nm in names if full.joints[full.getJointId(nm)].nv == 1)
        joints = tuple(joints)
        for j in joints:
            if j not in names:
                raise UrdfError('joint', j, f'a joint of {path.name} (one of: {", ".join(names)})')
            if full.joints[full.getJointId(j)].nv != 1:
                raise UrdfError('joint', j, 'a joint with one degree of freedom')
        if len(set(joints)) != len(joints):
            raise UrdfError('joints', list(joints), 'each joint once')
        if not joints:
            raise UrdfError('joints', [], 'at least one controlled joint')
        locked = dict(locked or {})
        for j in locked:
            if j not in names:
                raise UrdfError('locked joint', j, f'a joint of {path.name}')
            if j in joints:
                raise UrdfError('locked joint', j, 'a joint that is not controlled')
        lock_ids = [full.getJointId(nm) for nm in names if nm not in joints]
        q_ref = pin.neutral(full)
        for nm in names:
            if nm in locked:
                jm = full.joints[full.getJointId(nm)]
                if jm.nq != 1:
                    raise UrdfError('locked joint', nm, 'a 1-DOF joint with a plain coordinate')
                q_ref[jm.idx_q] = float(locked[nm])
        model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
        #: every joint of the URDF that is not controlled, and where it is held [rad or m]
        self.locked = {nm: float(locked.get(nm, 0.0)) for nm in names if nm not in joints}
        # the reduced model keeps the URDF's order; the controlled order is the user's
        order = [list(model.names)[1:].index(j) for j in joints]
        if order != sorted(order):
            raise UrdfError('joints', list(joints), 'the order of the URDF\'s chain ('
                            + ', '.join(nm for nm in names if nm in joints) + ')')
        if gravity is not None:
            g = model.gravity
            g.linear = np.array([0.0, 0.0, -float(gravity)])
            model.gravity = g
        self.model, self.data = model, model.createData()
        self.n = model.nv
        self.joint_names = joints
        if not tip:
            tip = entry.tip if entry else model.frames[len(model.frames) - 1].name
        matches = [i for i, f in enumerate(model.frames) if f.name == tip]
        if not matches:
            frames = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise UrdfError('tip frame', tip, f'a frame of {path.name} (links: '
                            f'{", ".join(frames)})')
        # a fixed joint and its child link may share a name: the link's frame
        bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
        self.tip = tip
        self.fid = (bodies or matches)[0]
        self.tip_is_link = bool(bodies)
        self.gravity = float(-model.gravity.linear[2])
        self._continuous = model.nq != model.nv
        self._neutral = pin.neutral(model)
        zeros = np.zeros(self.n)
        self.viscous = self._vec('viscous', viscous, zeros)
        self.coulomb = self._vec('coulomb', coulomb, zeros)
        lo = np.array(model.lowerPositionLimit, dtype=np.float64)
        hi = np.array(model.upperPositionLimit, dtype=np.float64)
        if self._continuous:  # per-joint limits in angle form
            lo, hi = self._angle_limits(lo, hi)
        vel = np.array(model.velocityLimit, dtype=np.float64)
        eff = np.array(model.effortLimit, dtype=np.float64)
        for arr in (vel, eff):
            arr[~(arr > 0.0)] = np.inf  # 0 or missing in the URDF: no limit
        self.limits = JointLimits(lo, hi, vel, eff)
        # columns of the joint-torque regressor that G depends on: m, m c (4 per body)
        self._reg_cols = np.array([10 * b + c for b in range(model.njoints - 1) for c in range(4)])
        self._theta = np.concatenate([np.asarray(model.inertias[b].toDynamicParameters())[:4]
                                      for b in range(1, model.njoints)])

    def _vec(self, name: str, value: Sequence[float], default: Vec) -> Vec:
        if len(value) == 0:
            return default.copy()
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape == (1,):
            arr = np.repeat(arr, self.n)
        if arr.shape != (self.n,) or np.any(arr < 0) or not np.all(np.isfinite(arr)):
            raise UrdfError(name, list(value), f'{self.n} numbers >= 0 (one per joint)')
        return arr

    def _angle_limits(self, lo: Vec, hi: Vec) -> tuple[Vec, Vec]:
        out_lo, out_hi = np.full(self.n, -np.inf), np.full(self.n, np.inf)
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            if jm.nq == 1:
                out_lo[jm.idx_v], out_hi[jm.idx_v] = lo[jm.idx_q], hi[jm.idx_q]
        return out_lo, out_hi

    def config(self, q: npt.ArrayLike) -> Vec:
        """Pinocchio's configuration vector for joint angles q (cos, sin for continuous)."""
        qq = self._q(q)
        return self.pin.integrate(self.model, self._neutral, qq) if self._continuous else qq

    def inertia(self, q: npt.ArrayLike) -> Vec:
        m = np.array(self.pin.crba(self.model, self.data, self.config(q)))
        return np.triu(m) + np.triu(m, 1).T

    def coriolis(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Vec:
        return np.array(self.pin.computeCoriolisMatrix(self.model, self.data, self.config(q),
                                                       self._q(qd, 'qd')))

    def gravity_torque(self, q: npt.ArrayLike) -> Vec:
        return np.array(self.pin.computeGeneralizedGravity(self.model, self.data, self.config(q)))

    def friction(self, qd: npt.ArrayLike) -> Vec:
        v = self._q(qd, 'qd')
        return self.viscous * v + self.coulomb * np.sign(v)

    def fk(self, q: npt.ArrayLike) -> Vec:
        self.pin.framesForwardKinematics(self.model, self.data, self.config(q))
        return np.array(self.data.oMf[self.fid].translation)

    def tip_pose(self, q: npt.ArrayLike) -> tuple[Vec, Vec]:
        """Tip position [m] and rotation matrix in the base frame."""
        self.pin.framesForwardKinematics(self.model, self.data, self.config(q))
        pose = self.data.oMf[self.fid]
        return np.array(pose.translation), np.array(pose.rotation)

    def link_points(self, q: npt.ArrayLike) -> Vec:
        """The base, each controlled joint's origin and the tip, (n + 2, 3) [m] (for
        drawing)."""
        self.pin.framesForwardKinematics(self.model, self.data, self.config(q))
        pts = [np.zeros(3)] + [np.array(self.data.oMi[j].translation)
                               for j in range(1, self.model.njoints)]
        return np.vstack(pts + [np.array(self.data.oMf[self.fid].translation)])

    def jacobian(self, q: npt.ArrayLike) -> Vec:
        jac = self.pin.computeFrameJacobian(self.model, self.data, self.config(q), self.fid,
                                            self.pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array(jac[:3])

    def spatial_jacobian(self, q: npt.ArrayLike) -> Vec:
        """The tip frame's Jacobian, (6, n): linear [m/rad] then angular [1] velocity rows,
        in the base frame's axes at the tip (Pinocchio's LOCAL_WORLD_ALIGNED)."""
        jac = self.pin.computeFrameJacobian(self.model, self.data, self.config(q), self.fid,
                                            self.pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array(jac)

    def jtf(self, q: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        return self.jacobian(q).T @ self._f(force)

    def gravity_regressor(self, q: npt.ArrayLike) -> Vec:
        z = np.zeros(self.n)
        y = self.pin.computeJointTorqueRegressor(self.model, self.data, self.config(q), z, z)
        return np.array(y)[:, self._reg_cols]

    def gravity_parameters(self) -> Vec:
        """Per body (the reduced model's): m [kg], m c_x, m c_y, m c_z [kg m]."""
        return self._theta.copy()

    def acceleration(self, q: npt.ArrayLike, qd: npt.ArrayLike, tau_net: npt.ArrayLike) -> Vec:
        v = self._q(qd, 'qd')
        tau = self._q(tau_net, 'tau_net') - self.friction(v)
        return np.array(self.pin.aba(self.model, self.data, self.config(q), v, tau))

    def energy(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> float:
        """Kinetic plus potential energy [J]."""
        qq, v = self.config(q), self._q(qd, 'qd')
        return float(self.pin.computeKineticEnergy(self.model, self.data, qq, v)
                     + self.pin.computePotentialEnergy(self.model, self.data, qq))


@dataclass(frozen=True)
class UrdfKeys:
    """The keys of a side that a URDF arm reads (besides friction and the initial state)."""

    urdf: str = param('', '', 'model urdf: a URDF file (relative to the scenario file) or a '
                      'robot of example-robot-data: ' + ', '.join(ROBOTS))
    joints: tuple[str, ...] = param((), '', "model urdf: the controlled joints, in the chain's "
                                    "order (empty: the robot's own list, else every 1-DOF "
                                    'joint); the others are locked', strings=True)
    locked_joints: tuple[str, ...] = param((), '', 'model urdf: joints locked at '
                                           'locked_positions (other uncontrolled joints: at 0)',
                                           strings=True)
    locked_positions: tuple[float, ...] = param((), 'rad or m', 'positions of locked_joints')
    tip_frame: str = param('', '', "model urdf: the frame whose origin is the tip, where the "
                           "forces act (empty: the robot's own, else the last frame)")
    mjcf: str = param('', '', 'mujoco engine: an MJCF of the same arm to load instead of the '
                      'URDF (its joint names; a body named as tip_frame), relative to the '
                      'scenario file; the URDF still gives the laws their model')


#: the scenario key a :class:`UrdfError` is about (its ``what``)
_KEYS = {'urdf': 'urdf', 'robot': 'urdf', 'joint': 'joints', 'joints': 'joints',
         'tip frame': 'tip_frame', 'locked joint': 'locked_joints',
         'viscous': 'viscous_friction', 'coulomb': 'coulomb_friction'}


@functools.lru_cache(maxsize=32)
def _load(path: str, joints: tuple[str, ...], tip: str, locked: tuple[tuple[str, float], ...],
          viscous: tuple[float, ...], coulomb: tuple[float, ...], gravity: float) -> UrdfArm:
    return UrdfArm(path, joints, tip, dict(locked), viscous, coulomb, gravity=gravity)


class UrdfKind(ArmKind):
    """``model: urdf``: :class:`UrdfArm` of ``urdf`` (a file or a robot by name), loaded once
    per process for a given set of keys and shared; integrated by the pinocchio or the mujoco
    engine. Its joint names, tip frame, limits and URDF text reach the ROS glue and the bags."""

    name = 'urdf'
    description = 'the serial arm of `urdf` (task space 3-D, in its base frame)'
    section = UrdfKeys
    engines = ('pinocchio', 'mujoco')
    task_dim = 3
    model_type = UrdfArm
    count_key = 'joints'

    def make_arm(self, cfg: ArmKeys, ctx: ArmContext) -> UrdfArm:
        keys: UrdfKeys = self.keys(cfg)
        if not keys.urdf:
            raise ScenarioError(ctx.key('urdf'), keys.urdf, 'a URDF path or a robot name '
                                '(model urdf)')
        path = keys.urdf
        looks_like_path = Path(path).suffix.lower() in ('.urdf', '.xml') or '/' in path
        if (path not in ROBOTS and looks_like_path and not Path(path).expanduser().is_absolute()
                and ctx.base_dir):
            path = str(Path(ctx.base_dir) / path)
        if len(keys.locked_joints) != len(keys.locked_positions):
            raise ScenarioError(ctx.key('locked_positions'), list(keys.locked_positions),
                                f'one position per locked joint ({len(keys.locked_joints)})')
        try:  # the arm checks the friction lists (one value, or one per joint)
            return _load(path, tuple(keys.joints), keys.tip_frame,
                         tuple(zip(keys.locked_joints, keys.locked_positions)),
                         tuple(cfg.viscous_friction), tuple(cfg.coulomb_friction),
                         ctx.gravity_m_s2)
        except UrdfError as exc:
            key = _KEYS.get(exc.what, 'urdf')
            raise ScenarioError(ctx.key(key), exc.value, exc.expected) from None

    def count_value(self, cfg: ArmKeys, ctx: ArmContext) -> Any:
        return list(self.make_arm(cfg, ctx).joint_names)

    @staticmethod
    def _mjcf(keys: UrdfKeys, ctx: ArmContext) -> str:
        """The MJCF's path (relative ones from the scenario's folder)."""
        mjcf = keys.mjcf
        if mjcf and not Path(mjcf).expanduser().is_absolute() and ctx.base_dir:
            mjcf = str(Path(ctx.base_dir) / mjcf)
        return mjcf

    def check(self, cfg: ArmKeys, ctx: ArmContext, engine: str) -> None:
        """An MJCF needs the mujoco engine and must exist; the mujoco engine measures the tip
        on a body, so the tip frame must be a link."""
        keys: UrdfKeys = self.keys(cfg)
        if keys.mjcf and engine != 'mujoco':
            raise ScenarioError(ctx.key('mjcf'), keys.mjcf, f'plant.engine mujoco (the engine '
                                f'is {engine})')
        if keys.mjcf and not Path(self._mjcf(keys, ctx)).is_file():
            raise ScenarioError(ctx.key('mjcf'), keys.mjcf, 'an existing MJCF file')
        if engine == 'mujoco':
            arm = self.make_arm(cfg, ctx)
            if not arm.tip_is_link:
                raise ScenarioError(ctx.key('tip_frame'), arm.tip, 'a link of the URDF for the '
                                    'mujoco engine (it measures the tip on a body)')

    def engine_options(self, cfg: ArmKeys, ctx: ArmContext, engine: str) -> dict[str, Any]:
        return {'mjcf': self._mjcf(self.keys(cfg), ctx)} if engine == 'mujoco' else {}

    def joint_names(self, arm: ArmModel, side: str) -> tuple[str, ...]:
        """The URDF's own joint names (the same on both sides when both are one robot: the
        topics' namespaces tell them apart)."""
        return tuple(arm.joint_names)

    def tip_frame(self, arm: ArmModel, side: str) -> str:
        """``<side>/<tip frame>``: the /tf prefix of the side."""
        assert isinstance(arm, UrdfArm)
        return f'{side}/{arm.tip}'

    def state_bounds(self, arm: ArmModel, position_margin_rad: float,
                     velocity_factor: float) -> tuple[Vec, Vec, Vec]:
        """The URDF's position limits widened by the margin, and the factor times its
        velocity limits: the URDF's limits as the defaults of the safety limits."""
        lim = arm.limits
        return (lim.position_lo - position_margin_rad, lim.position_hi + position_margin_rad,
                lim.velocity * velocity_factor)

    def source_description(self, arm: ArmModel) -> str:
        assert isinstance(arm, UrdfArm)
        return arm.urdf_text

    def robot_description(self, arm: ArmModel, side: str) -> str:
        """The text the model was built from (a robot by name too)."""
        return self.source_description(arm)

    def link_poses(self, arm: ArmModel, q: npt.ArrayLike) -> list[LinkPose]:
        """Every body frame of the reduced model (Pinocchio's forward kinematics)."""
        assert isinstance(arm, UrdfArm)
        pin, model, data = arm.pin, arm.model, arm.data
        pin.framesForwardKinematics(model, data, arm.config(q))
        out: list[LinkPose] = []
        for fid, frame in enumerate(model.frames):
            if frame.type == pin.FrameType.BODY:
                m = data.oMf[fid]
                out.append((frame.name, np.array(m.translation),
                            quat_from_matrix(np.array(m.rotation))))
        return out


URDF = register(UrdfKind())
