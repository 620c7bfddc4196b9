"""A haptic device's handle as an arm: the arm kind ``model: device`` (docs/devices.md).

The handle of a catalogue device (:data:`teleop_core.devices.DEVICES`, ``<side>.device``) is a
point mass on three prismatic joints along the device frame's x, y, z (its origin the centre of
the workspace, CHAI3D's convention), so q [m] is the handle's position, qdot [m/s] its velocity
and tau [N] the force the motors apply. Per axis, with the end stops inside the model:

    ``m_i qdd_i = tau_i - (J^T F)_i - b_i qd_i + F_stop,i(q, qd)``   [N]

* M = diag(m), m the apparent mass per axis [kg]; C = 0 (constant M: Property 2 holds
  trivially); f(qdot) = b qdot, b the viscous damping per axis [N s/m], no Coulomb term (the
  catalogue's plant has none).
* G = 0: the devices are gravity-compensated (by counterweights or by their makers' drivers),
  so the scenario's ``gravity_m_s2`` does not act on the handle; the gravity regressor is a
  zero column, theta = [0].
* X = fk(q) = q, J = I: the task space is the joint space (``task_dim`` = 3, the device
  frame), so a joint-space law couples two devices axis by axis.
* F_stop: the mechanical end stops, :func:`~teleop_core.devices.end_stop_force` (a stiff
  unilateral spring-damper pushing inward once the handle is outside the workspace, never a
  pull), evaluated in :meth:`DeviceArm.acceleration`: the generic engine integrates it at each
  RK4 stage like the rest of the dynamics. The stops are stable at the default plant step
  (sqrt(k/m) dt = 0.67 for the 45 g Touch at 1 ms; RK4's bound is about 2.8); the kind cannot
  check ``plant_dt_s`` (its check sees only its own side's keys). The stops keep the
  catalogue's stiffness and damping when ``device_mass_kg`` is overridden.

Force limits. The makers limit the force's Euclidean norm (devices.py says why); the only
place a kind shapes the commanded force is its per-joint torque limits (the laws clip each
joint to +-limit, :meth:`ArmKind.torque_limits`), and the model's ``acceleration`` receives
tau - J^T F already summed, so it cannot saturate the command alone. The kind therefore gives
every axis ``peak / sqrt(3)``: that box lies inside the sphere |F| <= peak, so the delivered
force never exceeds the rating in any direction (the price: along one axis the device gives
58 % of its peak). :meth:`DeviceArm.saturate` is the exact Euclidean limiter
(:func:`~teleop_core.devices.saturate_force` at the peak) for code that holds the whole force
vector (a device plant or driver). The continuous (thermal) rating is not applied: it needs
the heat proxy's state (:func:`~teleop_core.devices.saturate_force_thermal`), and neither a
static torque limit nor the stateless model holds state. So a push above the continuous
rating is never derated here: trust it for about a second (the Touch holds its 3.3 N peak
about 1.5 s from cold; the omega.3's peak is its continuous rating).

Encoder quantisation. An :class:`~teleop_core.models.base.ArmModel` has no measured-versus-true
distinction (the engines hand the integrated q to the laws), so integration stays exact and
the laws see the exact q; :meth:`DeviceArm.measured` gives the position the device reports,
:func:`~teleop_core.devices.quantize_position` of fk(q) at the resolution, for whoever models
the sensor.

Keys of a side (``<side>.*``): ``device`` (a catalogue device: the 3-axis ones have a 3-D task
space, the planar ``planar2`` a 2-D one, x and y, :meth:`DeviceKind.side_task_dim`; the kind's
``task_dim`` is the 3-axis ones'), and the overrides
``device_mass_kg``, ``device_damping_n_s_m`` (empty: the catalogue's; one value: every axis),
``device_force_peak_n`` (0: the catalogue's) and ``device_resolution_m`` (empty: the
catalogue's; ``[0]``: exact). The every-arm keys read as metres here: ``q0_rad`` [m] and
``qd0_rad_s`` [m/s] are the handle's initial position (inside the workspace) and velocity,
``torque_limit_nm`` [N] per-axis force limits (at most the peak). ``viscous_friction`` and
``coulomb_friction`` are not the device's (its damping is the catalogue's): they must keep
their defaults. On the wire the joints are ``<side>_x``, ``<side>_y``, ``<side>_z``; the
wrench's frame is ``<side>/handle``, the link ``handle`` of the generated description
(``base`` at the device frame's origin). Engine: ``generic`` (the model's own acceleration).

:data:`DEVICE` (:class:`DeviceKind`) is the kind, registered here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..devices import (DEVICES, HapticDevice, get_device, inside_workspace, k_end_stop_force,
                       k_quantize, saturate_force)
from ..errors import ScenarioError
from ..schema import param
from .base import ArmModel, JointLimits
from .kinds import ArmContext, ArmKeys, ArmKind, LinkPose, register

__all__ = ['DeviceArm', 'DeviceKeys', 'DeviceKind', 'DEVICE', 'AXES', 'DEVICE_NAMES']

Vec = npt.NDArray[np.float64]

#: the joints' names, one per axis of the device frame
AXES = ('x', 'y', 'z')
#: the catalogue's devices this kind takes: every one (3 axes, or 2 for a planar device)
DEVICE_NAMES = tuple(DEVICES)


class DeviceArm(ArmModel):
    """A device's handle on ``dof`` prismatic joints (see the module docstring for the
    equation): ``device`` is the catalogue entry with the scenario's overrides applied."""

    def __init__(self, device: HapticDevice) -> None:
        self.device = device
        self.n = self.task_dim = device.dof
        self.gravity = 0.0  # gravity-compensated: G = 0 whatever the scenario's g
        self.joint_names = AXES[:device.dof]
        self.mass = np.array(device.mass_kg, dtype=np.float64)
        self.damping = np.array(device.damping_n_s_m, dtype=np.float64)
        self.peak_n = float(device.force_peak_n)
        self.resolution_m = float(device.resolution_m)
        self._ws = device.kernel_workspace()  # (shape code, half sizes, centre) for the kernels
        self._stop = (float(device.end_stop_stiffness_n_m), float(device.end_stop_damping_n_s_m))
        lo, hi = self._bounding_box()
        inf = np.full(self.n, np.inf)
        self.limits = JointLimits(lo, hi, inf, np.full(self.n, self.axis_limit_n))

    @property
    def axis_limit_n(self) -> float:
        """The per-axis force limit [N] whose box lies inside |F| <= peak: peak / sqrt(dof)."""
        return self.peak_n / math.sqrt(self.n)

    def _bounding_box(self) -> tuple[Vec, Vec]:
        """The workspace's bounding box [m] (the joints' position limits, for the record: the
        end stops, not a clamp, keep the handle there)."""
        code, half, center = self._ws
        if code == 0:  # box
            ext = half[:self.n]
        elif code == 2:  # sphere
            ext = np.full(self.n, half[0])
        else:  # cylinder: radius across, half height along the last axis
            ext = np.concatenate([np.full(self.n - 1, half[0]), [half[1]]])
        return center - ext, center + ext

    # ---- eq. (1)'s terms
    def inertia(self, q: npt.ArrayLike) -> Vec:
        """M = diag(m) [kg]."""
        self._q(q)
        return np.diag(self.mass)

    def coriolis(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Vec:
        """C = 0 (M is constant)."""
        self._q(q)
        self._q(qd, 'qd')
        return np.zeros((self.n, self.n))

    def gravity_torque(self, q: npt.ArrayLike) -> Vec:
        """G = 0: the device is gravity-compensated."""
        self._q(q)
        return np.zeros(self.n)

    def friction(self, qd: npt.ArrayLike) -> Vec:
        """f = b qdot [N] (viscous per axis)."""
        return self.damping * self._q(qd, 'qd')

    def gravity_regressor(self, q: npt.ArrayLike) -> Vec:
        """Y = 0, (n, 1): there is no gravity to estimate."""
        self._q(q)
        return np.zeros((self.n, 1))

    def gravity_parameters(self) -> Vec:
        """theta = [0]."""
        return np.zeros(1)

    # ---- the handle
    def fk(self, q: npt.ArrayLike) -> Vec:
        """X = q, the handle's position in the device frame [m]."""
        return self._q(q).copy()

    def jacobian(self, q: npt.ArrayLike) -> Vec:
        """J = I."""
        self._q(q)
        return np.eye(self.n)

    def jtf(self, q: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        """J^T F = F [N]."""
        self._q(q)
        return self._f(force).copy()

    def link_points(self, q: npt.ArrayLike) -> Vec:
        """The device frame's origin and the handle, (2, dof) [m]."""
        return np.vstack([np.zeros(self.n), self.fk(q)])

    def stop_force(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Vec:
        """The end stops' force on the handle [N]: zero inside the workspace, else
        ``-max(k d + b v.n, 0) n`` at depth d along the outward normal n
        (:func:`~teleop_core.devices.end_stop_force`'s kernel)."""
        x, v = self._q(q), self._q(qd, 'qd')
        return np.asarray(k_end_stop_force(np.ascontiguousarray(x), np.ascontiguousarray(v),
                                           *self._ws, *self._stop), dtype=np.float64)

    def acceleration(self, q: npt.ArrayLike, qd: npt.ArrayLike, tau_net: npt.ArrayLike) -> Vec:
        """qdd = (tau_net - b qdot + F_stop(q, qdot)) / m [m/s^2], tau_net = tau - J^T F [N]."""
        net = self._q(tau_net, 'tau_net')
        return (net - self.friction(qd) + self.stop_force(q, qd)) / self.mass

    # ---- what the device does that the interface has no place for
    def saturate(self, force: npt.ArrayLike) -> Vec:
        """The force the device renders for a command ``force`` [N]: scaled to |F| <= peak,
        direction kept (:func:`~teleop_core.devices.saturate_force`)."""
        return saturate_force(self._f(force), self.peak_n)

    def measured(self, q: npt.ArrayLike) -> Vec:
        """The handle's position as the encoders report it [m]: fk(q) rounded to the nearest
        multiple of the resolution per axis (error <= resolution / 2)."""
        return np.asarray(k_quantize(self.fk(q), self.resolution_m), dtype=np.float64)

    def inside(self, q: npt.ArrayLike) -> bool:
        """Whether the handle at ``q`` is in the workspace (boundary included)."""
        return inside_workspace(self.fk(q), self.device.workspace)


@dataclass(frozen=True)
class DeviceKeys:
    """The keys of a side that a device reads (besides the initial state)."""

    device: str = param('generic3', '', 'model device: the haptic device of the catalogue '
                        '(teleop_core.devices, docs/devices.md) whose handle the side is (a '
                        'planar one has 2 axes, x and y)', choices=DEVICE_NAMES)
    device_mass_kg: tuple[float, ...] = param((), 'kg', "model device: apparent mass per axis "
                                              "(empty: the catalogue's; one value: every axis)",
                                              lo=0.0, lo_open=True)
    device_damping_n_s_m: tuple[float, ...] = param((), 'N s/m', 'model device: viscous damping '
                                                    "per axis (empty: the catalogue's; one "
                                                    'value: every axis)', lo=0.0)
    device_force_peak_n: float = param(0.0, 'N', 'model device: peak force magnitude (0: the '
                                       "catalogue's); every axis is limited to peak / sqrt(3)",
                                       lo=0.0)
    device_resolution_m: tuple[float, ...] = param((), 'm', 'model device: encoder resolution '
                                                   "of measured positions (empty: the "
                                                   "catalogue's; [0]: exact)", lo=0.0)


class DeviceKind(ArmKind):
    """``model: device``: :class:`DeviceArm` of the catalogue device ``device`` with the
    side's overrides, integrated by the generic engine."""

    name = 'device'
    description = ("a haptic device's handle (`device`, from the catalogue): a point mass on "
                   'x, y, z prismatic joints, gravity-compensated, end stops at its workspace '
                   '(task space 3-D, the device frame; 2-D, x and y, for a planar device)')
    section = DeviceKeys
    engines = ('generic',)
    task_dim = 3
    model_type = DeviceArm
    #: two omega.3 handles at rest in their workspaces' centres, coupled by Nuno's P+d
    #: (no gravity to compensate), the operator and the environment without a push
    example = (*(f'{side}.{key}' for side in ('master', 'slave')
                 for key in ('model=device', 'device=omega3', 'q0_rad=[0, 0, 0]',
                             'qd0_rad_s=[0, 0, 0]')),
               'operator.rest_point_m=[0, 0, 0]', 'operator.force.amplitude_n=[0, 0, 0]',
               'environment.rest_point_m=[0, 0, 0]', 'controller.name=nuno',
               'controller.nuno.gravity_compensation=false')

    def joint_count(self, cfg: ArmKeys, ctx: ArmContext) -> int:
        return self._base(cfg, ctx).dof

    def side_task_dim(self, cfg: ArmKeys, ctx: ArmContext) -> int:
        """The device's axes: 3, or 2 for a planar device (its plane, the x, y of the
        device frame)."""
        return self._base(cfg, ctx).dof

    def _base(self, cfg: ArmKeys, ctx: ArmContext) -> HapticDevice:
        keys: DeviceKeys = self.keys(cfg)
        try:
            return get_device(keys.device)
        except ScenarioError:
            raise ScenarioError(ctx.key('device'), keys.device,
                                'one of ' + ', '.join(DEVICE_NAMES)) from None

    @staticmethod
    def _per_axis(ctx: ArmContext, key: str, value: tuple[float, ...],
                  catalogue: tuple[float, ...]) -> tuple[float, ...]:
        n = len(catalogue)
        if not value:
            return catalogue
        if len(value) == 1:
            return tuple(value) * n
        if len(value) != n:
            raise ScenarioError(ctx.key(key), list(value), f'one value or {n} (one per axis)')
        return tuple(value)

    def device(self, cfg: ArmKeys, ctx: ArmContext) -> HapticDevice:
        """The side's catalogue device with its overrides applied."""
        keys: DeviceKeys = self.keys(cfg)
        base = self._base(cfg, ctx)
        if len(keys.device_resolution_m) > 1:
            raise ScenarioError(ctx.key('device_resolution_m'), list(keys.device_resolution_m),
                                'an empty list or one resolution [m]')
        peak = keys.device_force_peak_n or base.force_peak_n
        return dataclasses.replace(
            base,
            mass_kg=self._per_axis(ctx, 'device_mass_kg', keys.device_mass_kg, base.mass_kg),
            damping_n_s_m=self._per_axis(ctx, 'device_damping_n_s_m', keys.device_damping_n_s_m,
                                         base.damping_n_s_m),
            force_peak_n=peak, force_continuous_n=min(base.force_continuous_n, peak),
            resolution_m=(keys.device_resolution_m[0] if keys.device_resolution_m
                          else base.resolution_m))

    def make_arm(self, cfg: ArmKeys, ctx: ArmContext) -> DeviceArm:
        return DeviceArm(self.device(cfg, ctx))

    def check(self, cfg: ArmKeys, ctx: ArmContext, engine: str) -> None:
        """The handle starts inside the workspace; per-axis limits the scenario gives are at
        most the peak; the every-arm friction keys keep their defaults (a device's damping is
        ``device_damping_n_s_m``)."""
        arm = self.make_arm(cfg, ctx)
        if not arm.inside(cfg.q0_rad):
            ws = arm.device.workspace
            raise ScenarioError(ctx.key('q0_rad'), list(cfg.q0_rad), f'a handle position [m] '
                                f'inside the {arm.device.name} workspace ({ws.shape}, '
                                f'{list(ws.dims_m)} m)')
        if any(v > arm.peak_n for v in cfg.torque_limit_nm):
            raise ScenarioError(ctx.key('torque_limit_nm'), list(cfg.torque_limit_nm),
                                f'per-axis force limits [N] <= the peak, {arm.peak_n:g} N')
        defaults = {f.name: f.default
                    for f in dataclasses.fields(type(cfg))}  # type: ignore[arg-type]
        for key in ('viscous_friction', 'coulomb_friction'):
            if getattr(cfg, key) != defaults.get(key, getattr(cfg, key)):
                raise ScenarioError(ctx.key(key), list(getattr(cfg, key)),
                                    f'its default {list(defaults[key])} (a device\'s friction '
                                    f'is its viscous damping, {ctx.key("device_damping_n_s_m")})')

    def torque_limits(self, arm: ArmModel, default_nm: float) -> tuple[float, ...]:
        """peak / sqrt(3) [N] on every axis: the largest per-axis box inside |F| <= peak (the
        device's rating, not ``default_nm``)."""
        assert isinstance(arm, DeviceArm)
        return (arm.axis_limit_n,) * arm.n

    def joint_names(self, arm: ArmModel, side: str) -> tuple[str, ...]:
        """``<side>_x``, ``<side>_y``, ``<side>_z``."""
        return tuple(f'{side}_{axis}' for axis in arm.joint_names)

    def tip_frame(self, arm: ArmModel, side: str) -> str:
        """``<side>/handle``: the handle's link under the side's /tf prefix."""
        return f'{side}/handle'

    def link_poses(self, arm: ArmModel, q: npt.ArrayLike) -> list[LinkPose]:
        """``base`` at the device frame's origin, ``handle`` at fk(q), both unrotated."""
        return [('base', np.zeros(3), (0.0, 0.0, 0.0, 1.0)),
                ('handle', arm.fk(q), (0.0, 0.0, 0.0, 1.0))]


DEVICE = register(DeviceKind())
