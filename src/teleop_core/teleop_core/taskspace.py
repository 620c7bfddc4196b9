"""Task-space helpers for a haptic device at the master and any arm at the slave (ROS-free):
damped least squares near singularities, the null-space projector of a posture
task, a Cartesian pose error, the task-space torque, and the device -> robot mapping with a
clutch.

Conventions: a task Jacobian ``J`` is (m, n) for m task coordinates and n joints; ``M(q)`` is
the (n, n) joint-space inertia [kg m^2]; forces and torques in SI (N, N m).

* Damped least squares (Nakamura & Hanafusa 1986, "Inverse kinematic solutions with
  singularity robustness for robot manipulator control", ASME J. Dyn. Syst. Meas. Control
  108(3):163-171; Chiaverini, Siciliano & Egeland 1994, IEEE Trans. Control Syst. Technol.
  2(2):123-134 for the review and the singular-value variant):
  ``J# = J^T (J J^T + lambda^2 I)^-1`` with the damping raised only near a singularity, from
  Yoshikawa's manipulability ``w = sqrt(det(J J^T))``:
  ``lambda^2 = lambda_max^2 (1 - w / w0)^2`` for ``w < w0``, else 0. Far from singularities
  ``J#`` is the pseudo-inverse; at one, ``||J#|| <= 1 / (2 lambda_max)``.
* Null space (Khatib 1987, "A unified approach for motion and force control of robot
  manipulators: the operational space formulation", IEEE J. Robot. Autom. 3(1):43-53): the
  dynamically consistent generalised inverse ``Jbar = M^-1 J^T (J M^-1 J^T)^-1``, the
  velocity-level projector ``N = I - Jbar J`` and the torque-level one ``N^T = I - J^T
  Jbar^T``. A torque ``N^T tau_0`` gives the end effector no acceleration
  (``J M^-1 N^T = 0``), so the posture task does no work on it; that is why torque control
  needs this projector. The plain one, ``I - J^+ J``, is symmetric and only dynamically
  consistent when M is a multiple of I: with it the posture torque pushes the end effector.
* Pose error: position ``p_d - p`` and orientation the rotation vector (axis times angle, the
  SO(3) log) of ``R_d R^T``, in the base frame, angle in [0, pi].
* Torque: ``tau = J^T F + N^T tau_0 (+ G)``, each joint clipped to its limit. A clipped joint
  breaks the decoupling; the count of clipped joints says when that happened.

Device -> robot (:class:`DeviceMap`): ``x_r = o + s R x_d`` (position scale s, rotation R from
the device frame to the robot base, offset o), ``F_d = k_f R^T F_r`` back (force-feedback
scale k_f). The power the operator feels is ``F_d . v_d = (k_f / s) F_r . v_r``: the map
scales energy by k_f / s. A :class:`Clutch` (indexing) holds the robot target while released
and, when re-engaged, takes a new offset so that the command does not jump.

The compiled kernels (``k_*``, public so that a controller's compiled loop can import them)
take plain arrays and check nothing; the functions without the prefix check shapes and values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit

from .errors import ScenarioError
from .models.base import ArmModel, JointLimits

__all__ = ['TaskAxes', 'PortOptions', 'TaskPort', 'rpy_matrix', 'manipulability', 'dls_damping',
           'dls_inverse', 'dynamically_consistent_inverse',
           'nullspace_torque_projector', 'plain_nullspace_projector', 'rotation_error',
           'pose_error', 'taskspace_torque', 'DeviceMap', 'Clutch',
           # compiled kernels, public so that a controller's compiled loop can call them
           'k_manipulability', 'k_dls_damping', 'k_dls', 'k_dyn_inverse', 'k_torque_projector',
           'k_rotation_error', 'k_taskspace_torque']

Mat = npt.NDArray[np.float64]


# -- kernels -----------------------------------------------------------------------------------

@njit(cache=True, error_model='numpy')
def k_manipulability(jac):
    """w = sqrt(det(J J^T)) (0 when J J^T is singular)."""
    det = np.linalg.det(jac @ jac.T)
    return math.sqrt(det) if det > 0.0 else 0.0


@njit(cache=True, error_model='numpy')
def k_dls_damping(w, lam_max, w0):
    """lambda^2 = lambda_max^2 (1 - w / w0)^2 for w < w0, else 0 (Nakamura & Hanafusa)."""
    if w >= w0:
        return 0.0
    r = 1.0 - w / w0
    return lam_max * lam_max * r * r


@njit(cache=True, error_model='numpy')
def k_dls(jac, lam_max, w0):
    """(J^T (J J^T + lambda^2 I)^-1, lambda^2)."""
    m = jac.shape[0]
    lam2 = k_dls_damping(k_manipulability(jac), lam_max, w0)
    a = jac @ jac.T + lam2 * np.eye(m)
    # a is symmetric: J^T a^-1 = (a^-1 J)^T
    return np.linalg.solve(a, jac).T.copy(), lam2


@njit(cache=True, error_model='numpy')
def k_dyn_inverse(jac, mass, lam2):
    """Jbar = M^-1 J^T (J M^-1 J^T + lambda^2 I)^-1 (lambda^2 = 0: Khatib's)."""
    minv_jt = np.linalg.solve(mass, jac.T.copy())
    a = jac @ minv_jt + lam2 * np.eye(jac.shape[0])
    # Jbar^T = a^-1 (M^-1 J^T)^T, a symmetric
    return np.linalg.solve(a, minv_jt.T.copy()).T.copy()


@njit(cache=True, error_model='numpy')
def k_torque_projector(jac, mass, lam2):
    """N^T = I - J^T Jbar^T."""
    jbar = k_dyn_inverse(jac, mass, lam2)
    return np.eye(jac.shape[1]) - jac.T @ jbar.T


@njit(cache=True, error_model='numpy')
def k_rotation_error(r_des, r):
    """The rotation vector of R_d R^T (theta u, theta in [0, pi])."""
    re = r_des @ r.T
    v = np.array([re[2, 1] - re[1, 2], re[0, 2] - re[2, 0], re[1, 0] - re[0, 1]])
    c = min(max(0.5 * (re[0, 0] + re[1, 1] + re[2, 2] - 1.0), -1.0), 1.0)
    s = 0.5 * math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])    # sin(theta)
    # atan2, not acos: acos loses half the digits near 0 and pi
    theta = math.atan2(s, c)
    if s == 0.0 and c > 0.0:
        return np.zeros(3)
    if s > 1e-4 or c > 0.0:
        return (theta / (2.0 * s)) * v
    # near pi: R + R^T = 2 c I + 2 (1 - c) u u^T; u from the largest diagonal, signed by v
    k = 0
    for i in range(1, 3):
        if re[i, i] > re[k, k]:
            k = i
    u = np.empty(3)
    uk = math.sqrt(max((re[k, k] - c) / (1.0 - c), 0.0))
    for i in range(3):
        u[i] = 0.5 * (re[i, k] + re[k, i]) / ((1.0 - c) * uk) if i != k else uk
    if u[0] * v[0] + u[1] * v[1] + u[2] * v[2] < 0.0:
        u = -u
    return theta * u


@njit(cache=True, error_model='numpy')
def k_taskspace_torque(jac, force, tau_post, projector, gravity, limit, out):
    """out = clip(J^T F + P tau_0 + G, +-limit); returns how many joints were clipped."""
    n = jac.shape[1]
    tau = jac.T @ force + projector @ tau_post + gravity
    clipped = 0
    for i in range(n):
        t = tau[i]
        if t > limit[i]:
            t = limit[i]
            clipped += 1
        elif t < -limit[i]:
            t = -limit[i]
            clipped += 1
        out[i] = t
    return clipped


# -- checked front ends ------------------------------------------------------------------------

def _mat(name: str, value: object, shape: tuple[int | None, ...]) -> Mat:
    arr = np.array(value, dtype=np.float64)
    if arr.ndim != len(shape) or any(s is not None and a != s
                                     for a, s in zip(arr.shape, shape)):
        want = '(' + ', '.join('k' if s is None else str(s) for s in shape) + \
            (',)' if len(shape) == 1 else ')')
        raise ValueError(f'{name} must have shape {want}, got {arr.shape}')
    return arr


def manipulability(jac: npt.ArrayLike) -> float:
    """Yoshikawa's manipulability ``w = sqrt(det(J J^T))`` (0 at a singularity)."""
    return float(k_manipulability(_mat('J', jac, (None, None))))


def dls_damping(w: float, lambda_max: float, w0: float) -> float:
    """The damping ``lambda^2`` for manipulability ``w``: ``lambda_max^2 (1 - w / w0)^2``
    below the threshold ``w0`` (same units as w), 0 above; it rises smoothly as the arm
    approaches a singularity and is ``lambda_max^2`` at one (Nakamura & Hanafusa 1986)."""
    _check_dls(lambda_max, w0)
    return float(k_dls_damping(float(w), float(lambda_max), float(w0)))


def _check_dls(lambda_max: float, w0: float) -> None:
    if not (math.isfinite(lambda_max) and lambda_max >= 0.0):
        raise ScenarioError('lambda_max', lambda_max, 'a finite damping >= 0')
    if not (math.isfinite(w0) and w0 >= 0.0):
        raise ScenarioError('w0', w0, 'a finite manipulability threshold >= 0')


def dls_inverse(jac: npt.ArrayLike, lambda_max: float, w0: float) -> tuple[Mat, float]:
    """``(J#, lambda^2)``: the damped least-squares inverse ``J^T (J J^T + lambda^2 I)^-1``,
    (n, m), with the manipulability-based damping of :func:`dls_damping`. With
    ``lambda_max = 0`` (or far from singularities) it is the pseudo-inverse of a full-row-rank
    J; at a singularity its norm stays below ``1 / (2 lambda_max)``."""
    _check_dls(lambda_max, w0)
    j = _mat('J', jac, (None, None))
    inv, lam2 = k_dls(j, float(lambda_max), float(w0))
    return inv, float(lam2)


def _mass(mass: npt.ArrayLike, n: int) -> Mat:
    m = _mat('M', mass, (n, n))
    if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12):
        raise ScenarioError('M', 'not symmetric', 'a symmetric positive definite inertia')
    return m


def dynamically_consistent_inverse(jac: npt.ArrayLike, mass: npt.ArrayLike,
                                   damping: float = 0.0) -> Mat:
    """Khatib's ``Jbar = M^-1 J^T (J M^-1 J^T + lambda^2 I)^-1``, (n, m). ``damping``
    (lambda^2, e.g. from :func:`dls_damping`) keeps it bounded at a singularity, at the price
    of exact consistency."""
    j = _mat('J', jac, (None, None))
    return k_dyn_inverse(j, _mass(mass, j.shape[1]), float(damping))


def nullspace_torque_projector(jac: npt.ArrayLike, mass: npt.ArrayLike,
                               damping: float = 0.0) -> Mat:
    """The dynamically consistent torque projector ``N^T = I - J^T Jbar^T``, (n, n), with
    ``N = I - Jbar J`` (Khatib 1987): ``J M^-1 N^T tau_0 = 0`` for every ``tau_0``, so a
    posture torque projected with it does no work on the end effector, and
    ``N^T J^T = 0``."""
    j = _mat('J', jac, (None, None))
    return k_torque_projector(j, _mass(mass, j.shape[1]), float(damping))


def plain_nullspace_projector(jac: npt.ArrayLike) -> Mat:
    """``I - J^+ J``, (n, n), symmetric: the projector of joint velocities (kinematic
    redundancy). As a torque projector it is consistent only when M is a multiple of I."""
    j = _mat('J', jac, (None, None))
    return np.eye(j.shape[1]) - np.linalg.pinv(j) @ j


def _rotation(name: str, value: npt.ArrayLike, dim: int = 3) -> Mat:
    r = _mat(name, value, (dim, dim))
    if not (np.allclose(r @ r.T, np.eye(dim), atol=1e-9) and np.linalg.det(r) > 0.0):
        raise ScenarioError(name, np.round(r, 6).tolist(),
                            f'a {dim}x{dim} rotation matrix (R R^T = I, det R = +1)')
    return r


def rotation_error(r_des: npt.ArrayLike, r: npt.ArrayLike) -> Mat:
    """The orientation error ``theta u`` [rad], the rotation vector of ``R_d R^T`` in the base
    frame: the rotation that takes R to R_d, angle theta in [0, pi] (robust near 0 and pi)."""
    return k_rotation_error(_rotation('R_des', r_des), _rotation('R', r))


def pose_error(p_des: npt.ArrayLike, r_des: npt.ArrayLike, p: npt.ArrayLike,
               r: npt.ArrayLike) -> Mat:
    """``[p_d - p, theta u]``, (6,): position error [m] and :func:`rotation_error` [rad], both
    in the base frame (the error a Cartesian PD, ``F = K e - D xdot``, acts on)."""
    pd, pp = _mat('p_des', p_des, (3,)), _mat('p', p, (3,))
    return np.concatenate([pd - pp, rotation_error(r_des, r)])


def taskspace_torque(jac: npt.ArrayLike, force: npt.ArrayLike,
                     tau_posture: npt.ArrayLike | None = None,
                     mass: npt.ArrayLike | None = None, gravity: npt.ArrayLike | None = None,
                     limit: npt.ArrayLike | None = None,
                     damping: float = 0.0) -> tuple[Mat, int]:
    """``(tau, clipped)``: ``tau = J^T F + N^T tau_0 + G`` [N m], each joint clipped to
    +-``limit``, and how many were clipped.

    ``force``: the task wrench (m,) [N, N m]; ``tau_posture`` (n,): the posture task's torque,
    projected with the dynamically consistent :func:`nullspace_torque_projector` when ``mass``
    is given, else with :func:`plain_nullspace_projector` (kinematic only: it does work on the
    end effector); ``gravity`` (n,): added unprojected; ``limit``: a scalar or (n,) [N m]."""
    j = _mat('J', jac, (None, None))
    m, n = j.shape
    f = _mat('force', force, (m,))
    if tau_posture is None:
        post, proj = np.zeros(n), np.zeros((n, n))
    else:
        post = _mat('tau_posture', tau_posture, (n,))
        proj = (nullspace_torque_projector(j, mass, damping) if mass is not None
                else plain_nullspace_projector(j))
    grav = np.zeros(n) if gravity is None else _mat('gravity', gravity, (n,))
    lim = np.full(n, np.inf) if limit is None else \
        np.broadcast_to(np.asarray(limit, dtype=np.float64), (n,)).copy()
    if np.any(~(lim >= 0.0)):
        raise ScenarioError('torque_limit_nm', lim.tolist(), 'limits >= 0 N m')
    out = np.empty(n)
    clipped = k_taskspace_torque(j, f, post, proj, grav, lim, out)
    return out, int(clipped)


# -- device -> robot ---------------------------------------------------------------------------

@dataclass(frozen=True)
class DeviceMap:
    """``x_r = o + s R x_d``, ``v_r = s R v_d``, ``F_d = k_f R^T F_r``.

    ``position_scale`` s [robot m per device m], ``rotation`` R (d, d) from the device frame to
    the robot base, ``offset_m`` o [m] the robot point the device origin maps to,
    ``force_scale`` k_f [device N per robot N]. d is 2 (planar device and arm) or 3."""

    position_scale: float = 1.0
    rotation: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                                               (0.0, 0.0, 1.0))
    offset_m: tuple[float, ...] = (0.0, 0.0, 0.0)
    force_scale: float = 1.0

    def __post_init__(self) -> None:
        rot = np.array(self.rotation, dtype=np.float64)
        dim = rot.shape[0] if rot.ndim == 2 else 0
        if dim not in (2, 3):
            raise ScenarioError('mapping.rotation', self.rotation, 'a 2x2 or 3x3 matrix')
        _rotation('mapping.rotation', rot, dim)
        if len(self.offset_m) != dim or not all(math.isfinite(v) for v in self.offset_m):
            raise ScenarioError('mapping.offset_m', self.offset_m, f'{dim} finite numbers [m]')
        if not (math.isfinite(self.position_scale) and self.position_scale > 0.0):
            raise ScenarioError('mapping.position_scale', self.position_scale,
                                'a finite scale > 0')
        if not (math.isfinite(self.force_scale) and self.force_scale >= 0.0):
            raise ScenarioError('mapping.force_scale', self.force_scale, 'a finite scale >= 0')
        object.__setattr__(self, 'rotation', tuple(tuple(float(v) for v in row) for row in rot))
        object.__setattr__(self, 'offset_m', tuple(float(v) for v in self.offset_m))

    @property
    def dim(self) -> int:
        return len(self.offset_m)

    @property
    def matrix(self) -> Mat:
        """R as an array (a copy)."""
        return np.array(self.rotation, dtype=np.float64)

    @property
    def power_scale(self) -> float:
        """k_f / s: device power per robot power (1: the map neither adds nor removes
        energy)."""
        return self.force_scale / self.position_scale

    def _vec(self, name: str, value: npt.ArrayLike) -> Mat:
        return _mat(name, value, (self.dim,))

    def to_robot(self, x_dev: npt.ArrayLike, offset: npt.ArrayLike | None = None) -> Mat:
        """``o + s R x_d`` [m] (``offset`` replaces o: the clutch's)."""
        o = np.array(self.offset_m) if offset is None else self._vec('offset', offset)
        return o + self.position_scale * (self.matrix @ self._vec('x_dev', x_dev))

    def velocity_to_robot(self, v_dev: npt.ArrayLike) -> Mat:
        """``s R v_d`` [m/s]."""
        return self.position_scale * (self.matrix @ self._vec('v_dev', v_dev))

    def force_to_device(self, f_robot: npt.ArrayLike) -> Mat:
        """``k_f R^T F_r`` [N]: the robot-side force, in the device frame, scaled."""
        return self.force_scale * (self.matrix.T @ self._vec('f_robot', f_robot))


class Clutch:
    """Indexing between a device and the robot target.

    Engaged, the target follows the device: ``x_r = o_c + s R x_d``. Released, the target is
    held where it was and the device can be moved back without moving the robot; the feedback
    force is zero. On re-engaging, the offset becomes ``o_c = x_held - s R x_d`` so the target
    is continuous: it starts from where it was held and follows the device from there.
    """

    def __init__(self, mapping: DeviceMap, x_dev: npt.ArrayLike, engaged: bool = True) -> None:
        self.mapping = mapping
        self.offset = np.array(mapping.offset_m, dtype=np.float64)
        self.engaged = bool(engaged)
        self._target = mapping.to_robot(x_dev, self.offset)

    @property
    def target(self) -> Mat:
        """The robot target [m] (a copy)."""
        return self._target.copy()

    def update(self, x_dev: npt.ArrayLike, engaged: bool) -> Mat:
        """The target [m] for the device at ``x_dev`` [m] with the clutch ``engaged`` or not."""
        m = self.mapping
        xd = m._vec('x_dev', x_dev)
        if engaged and not self.engaged:
            self.offset = self._target - m.position_scale * (m.matrix @ xd)
        self.engaged = bool(engaged)
        if self.engaged:
            self._target = m.to_robot(xd, self.offset)
        return self._target.copy()

    def feedback(self, f_robot: npt.ArrayLike) -> Mat:
        """The force for the device [N]: the mapped robot force while engaged, else zero."""
        f = self.mapping.force_to_device(f_robot)
        return f if self.engaged else np.zeros_like(f)


# -- task ports (the task-space laws' side of a pair: teleop_core.controllers.taskspace) ---

def rpy_matrix(rpy: tuple[float, ...]) -> Vec:
    """R = Rz(yaw) Ry(pitch) Rx(roll) for (roll, pitch, yaw) [rad] (the URDF's convention)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class TaskAxes(ArmModel):
    """The inner law's arm: d task axes as joints (identity kinematics, no gravity), so a
    joint-space law's packing, state and kernels run unchanged on task coordinates."""

    def __init__(self, d: int) -> None:
        self.n = self.task_dim = d
        self.gravity = 0.0
        self.joint_names = ('x', 'y', 'z')[:d]
        self.limits = JointLimits.unlimited(d)

    def jtf(self, q: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        return np.asarray(force, dtype=np.float64)

    def gravity_torque(self, q: npt.ArrayLike) -> Vec:
        return np.zeros(self.n)

    def gravity_regressor(self, q: npt.ArrayLike) -> Vec:
        return np.zeros((self.n, 1))

    def gravity_parameters(self) -> Vec:
        return np.zeros(1)

    def fk(self, q: npt.ArrayLike) -> Vec:
        return np.asarray(q, dtype=np.float64).copy()

    def jacobian(self, q: npt.ArrayLike) -> Vec:
        return np.eye(self.n)


@dataclass(frozen=True)
class PortOptions:
    """What a task port needs of the scenario (``taskspace`` and, at the master, ``mapping``;
    built by the scenario's builder)."""

    side: str
    q0: tuple[float, ...]
    mapping: DeviceMap | None = None
    clutch_released_s: tuple[float, ...] = ()
    orientation: str = 'hold'
    orientation_stiffness: float = 50.0
    orientation_damping: float = 5.0
    posture_stiffness: float = 10.0
    posture_damping: float = 2.0
    dls_lambda_max: float = 0.05
    dls_w0: float = 1e-3
    joint_limit_margin: float = 0.1
    joint_limit_stiffness: float = 100.0
    velocity_limit_fraction: float = 0.9
    velocity_limit_damping: float = 10.0
    posture: tuple[float, ...] = ()


class TaskPort:
    """One side's task port: its tip's state in B, the measured force in B, and the joint
    torque for a task force (see the module docstring)."""

    def __init__(self, arm: ArmModel, opts: PortOptions, control_period_s: float,
                 model_gravity: bool) -> None:
        self.arm, self.opts = arm, opts
        self.dt = float(control_period_s)
        self.d = arm.task_dim
        self.model_gravity = model_gravity
        q0 = np.asarray(opts.q0, dtype=np.float64)
        #: the posture task's target [rad] (the initial joints unless the scenario gives one)
        self.q0 = np.asarray(opts.posture or opts.q0, dtype=np.float64).copy()
        self.k = 0
        self.map = opts.mapping
        self.clutch = Clutch(self.map, arm.fk(q0)) if self.map is not None else None
        self.released = tuple(zip(opts.clutch_released_s[0::2], opts.clutch_released_s[1::2]))
        # the slave's tip holds its orientation; a master's is the operator's
        self.orient = (opts.side == 'slave' and opts.orientation == 'hold'
                       and hasattr(arm, 'tip_pose') and hasattr(arm, 'spatial_jacobian'))
        self.r0 = arm.tip_pose(q0)[1] if self.orient else None
        rows = self.d + (3 if self.orient else 0)
        self.redundant = arm.n > rows
        self.device_like = hasattr(arm, 'saturate')
        lim = arm.limits
        self.q_lo, self.q_hi, self.v_max = lim.position_lo, lim.position_hi, lim.velocity
        self.clipped = 0
        #: the last control period's tip state in B [m, m/s] and whether the clutch held
        self.x = self.map_state(q0, np.zeros(arm.n))[0]
        self.xd = np.zeros(self.d)

    # -- state --------------------------------------------------------------------------------
    def engaged(self, t: float) -> bool:
        return not any(a <= t < b for a, b in self.released)

    def map_state(self, q: Vec, qd: Vec) -> tuple[Vec, Vec]:
        """(x, xdot) of the tip in B [m, m/s], without advancing the clutch."""
        x, xd = self.arm.fk(q), self.arm.jacobian(q) @ qd
        if self.map is None:
            return x, xd
        assert self.clutch is not None
        return self.map.to_robot(x, self.clutch.offset), self.map.velocity_to_robot(xd)

    def state(self, q: Vec, qd: Vec, advance: bool) -> tuple[Vec, Vec]:
        """(x, xdot) in B now; ``advance``: this is the control period's step (the clutch
        moves on; the period's count goes up)."""
        if self.map is None:
            x, xd = self.arm.fk(q), self.arm.jacobian(q) @ qd
        else:
            assert self.clutch is not None
            dev = self.arm.fk(q)
            t = self.k * self.dt
            if advance:
                x = self.clutch.update(dev, self.engaged(t))
            else:
                x = self.clutch.target if not self.clutch.engaged else \
                    self.map.to_robot(dev, self.clutch.offset)
            xd = (self.map.velocity_to_robot(self.arm.jacobian(q) @ qd) if self.clutch.engaged
                  else np.zeros(self.d))
        if advance:
            self.x, self.xd = x.copy(), xd.copy()
        return x, xd

    def force_in_b(self, q: Vec, force: Vec) -> Vec:
        """The measured tip force in B [N] (the master's through the map: R f / k_f, the
        inverse of the force feedback: the device renders k_f R^T F, so a force f at the
        handle stands for R f / k_f at the robot)."""
        f = np.asarray(force, dtype=np.float64)
        if self.map is None:
            return f.copy()
        kf = self.map.force_scale
        return (self.map.matrix @ f) / kf if kf > 0.0 else np.zeros(self.d)

    # -- torque -------------------------------------------------------------------------------
    def torque(self, q: Vec, qd: Vec, force_b: Vec, limit: Vec) -> Vec:
        """The joint torque [N m] (a device's motor force [N]) for the task force ``force_b``
        [N] in B; advances the period's count."""
        arm, o = self.arm, self.opts
        self.k += 1
        if self.map is not None:  # the master: the force through the map and the clutch
            assert self.clutch is not None
            force = self.clutch.feedback(force_b)
            if self.device_like:  # the device's rating holds the force's norm, exactly
                held = arm.saturate(force)  # type: ignore[attr-defined]
                if not np.array_equal(held, force):
                    self.clipped += 1
                    force = held
        else:
            force = force_b
        if self.orient:
            rot = arm.tip_pose(q)[1]  # type: ignore[attr-defined]
            j6 = arm.spatial_jacobian(q)  # type: ignore[attr-defined]
            moment = (o.orientation_stiffness * k_rotation_error(self.r0, rot)
                      - o.orientation_damping * (j6[3:] @ qd))
            jac, wrench = j6, np.concatenate([force, moment])
        else:
            jac, wrench = arm.jacobian(q), force
        tau = jac.T @ wrench
        if arm.gravity:
            grav = arm.gravity_torque(q)
        if self.redundant:
            lam2 = k_dls_damping(k_manipulability(jac), o.dls_lambda_max, o.dls_w0)
            proj = k_torque_projector(np.ascontiguousarray(jac), arm.inertia(q), lam2)
            tau = tau + proj @ (-o.posture_stiffness * (q - self.q0) - o.posture_damping * qd)
            if arm.gravity:
                tau = tau + (grav if self.model_gravity else proj @ grav)
        elif arm.gravity and self.model_gravity:
            tau = tau + grav
        if not self.device_like:
            tau = tau + self._limit_torque(q, qd)
        return self._clip(tau, limit)

    def _limit_torque(self, q: Vec, qd: Vec) -> Vec:
        o = self.opts
        out = np.zeros(q.shape)
        lo_gap = q - (self.q_lo + o.joint_limit_margin)
        hi_gap = q - (self.q_hi - o.joint_limit_margin)
        out = np.where(np.isfinite(self.q_lo) & (lo_gap < 0.0),
                       -o.joint_limit_stiffness * lo_gap, out)
        out = np.where(np.isfinite(self.q_hi) & (hi_gap > 0.0),
                       -o.joint_limit_stiffness * hi_gap, out)
        fast = np.isfinite(self.v_max) & (np.abs(qd) > o.velocity_limit_fraction * self.v_max)
        return out - np.where(fast, o.velocity_limit_damping * qd, 0.0)

    def _clip(self, tau: Vec, limit: Vec) -> Vec:
        out = np.clip(tau, -limit, limit)
        self.clipped += int(np.count_nonzero(out != tau))
        return out
