"""Laws in task space: any device or arm at either side, coupled through its tip's position.

A task-space law couples the two tips, not the joints, so the two sides may have different
kinematics (a 3-axis haptic device and a 7-joint Panda; a 2-axis device and the paper's planar
arm). Each is one of the joint-space laws of this package run on the d task axes of a common
frame, the slave's base frame B (d = 3, or 2 for planar pairs), between two task ports
(:class:`TaskPort`):

1. **State in B.** The slave's tip ``x_s = fk(q_s)``, ``xdot_s = J(q_s) qdot_s``; the master's
   through the device map of ``mapping`` (:class:`~teleop_core.taskspace.DeviceMap`)::

       x_m = o + s R fk(q_m),   xdot_m = s R J(q_m) qdot_m        [m, m/s]

   with the clutch (:class:`~teleop_core.taskspace.Clutch`): while released the master's
   x_m holds and its force is zero; on re-engaging, o is re-taken so x_m does not jump.
2. **The law** (the inner joint-space law, on the task axes as its joints, gains in N/m and
   N s/m) turns (x, xdot), the delivered remote payload (task-space, in B) and the measured
   external force in B into a task force F [N] in B. Its payload is the inner law's, in B:
   ``[x, xdot, signal, scalars]``, so what crosses the channel is the same for every pair.
3. **The joint torque.** The slave (URDF or planar arm)::

       tau = J^T F + J_w^T M_o + N^T tau_0 + g + tau_lim                         [N m]

   ``M_o = K_o log(R_0 R^T) - D_o omega`` holds the tip's initial orientation (URDF arms,
   ``taskspace.orientation: hold``); ``N^T`` is Khatib's dynamically consistent projector of
   the stacked task Jacobian, so the posture task ``tau_0 = -K_0 (q - q_0) - D_0 qdot``
   (redundant arms: the Panda's seventh joint) does no work on the tip, with damped least
   squares near a singularity; ``g = G(q)`` for a law that compensates gravity by its model,
   else ``N^T G(q)`` (the part its task force cannot reach); ``tau_lim`` pushes a joint back
   from within ``joint_limit_margin_rad`` of a position limit and damps one faster than
   ``velocity_limit_fraction`` of its limit (safety first: not projected). Each joint is then
   clipped to its torque limit. The master (a device, J = I): ``tau = k_f R^T F``, limited in
   norm to the device's peak force (exact, not per axis).

The passivity of the channel carries over: the map is a lossless transformer with power gain
``k_f / s`` (the device's power is ``k_f / s`` times the task port's), so for ``k_f <= s`` the
master port adds no energy. docs/taskspace.md gives each law's equations and sources.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ..schema import param
from ..taskspace import PortOptions, TaskAxes, TaskPort, rpy_matrix
from .base import AUX_EXTRA, NEEDS_GRAVITY, Controller, register
from .fourchannel import FourChannelController
from .nuno import NunoController
from .proposed import ProposedController
from .tdpa import TdpaController
from .wave import WaveController

__all__ = ['TaskSpaceController', 'task_law', 'TASK_LAWS', 'is_task_law', 'PortOptions',
           'TaskPort', 'rpy_matrix']

Vec = npt.NDArray[np.float64]

#: joint-space units and their task-space counterparts (the gains of a task law)
_UNITS = {'N m s/rad': 'N s/m', 'N m/rad': 'N/m', 'N m/rad^2': 'N/m^2', 'rad/s': 'm/s',
          'rad, rad/s': 'm, m/s', 'rad': 'm', 'N m': 'N'}


class TaskSpaceController(Controller):
    """A joint-space law (``inner``) run on the task axes between two task ports: the base of
    every task-space law (:func:`task_law` makes them). Its gains are the inner law's with
    task units; ``arm`` is the side's model (an ArmModel), the port's options (``port``) come
    from the scenario's builder."""

    space: ClassVar[str] = 'task'
    inner: ClassVar[type[Controller]]

    def __init__(self, arm: Any, gains: Any = None, control_period_s: float = 1e-3,
                 torque_limit_nm: npt.ArrayLike | None = None,
                 port: PortOptions | None = None) -> None:
        super().__init__(arm, gains, control_period_s, torque_limit_nm)
        self.axes = TaskAxes(arm.task_dim)
        own = {f.name for f in dataclasses.fields(self.inner.gains_type)}
        inner_gains = self.inner.gains_type(**{f.name: getattr(self.gains, f.name)
                                               for f in dataclasses.fields(self.gains)
                                               if f.name in own})
        self.law_ = self.inner(self.axes, inner_gains, control_period_s=control_period_s)
        # the inner law's packed gains and state are this law's (one controller to the fused
        # records and the nodes)
        self.params, self.state = self.law_.params, self.law_.state
        self.aux = np.zeros(self.axes.n + AUX_EXTRA)
        opts = port if port is not None else PortOptions('slave', tuple(np.zeros(arm.n)))
        self.port = TaskPort(arm, opts, control_period_s,
                             bool(getattr(self.gains, 'gravity_compensation', False)))
        self._zero_grav = np.zeros(self.axes.n)
        self._zero_reg = np.zeros((self.axes.n, 0))

    @classmethod
    def payload_width(cls, n: int) -> int:  # n: the task axes here
        return cls.inner.payload_width(n)

    def payload_size(self) -> int:
        return self.inner.payload_width(self.axes.n)

    def _pack(self, g: Any) -> Vec:
        return np.zeros(0)  # the inner law's (set in __init__)

    def _state_size(self, g: Any) -> int:
        return 0

    def initial_payload(self, q0: npt.ArrayLike, qd0: npt.ArrayLike) -> Vec:
        x, xd = self.port.map_state(np.asarray(q0, dtype=np.float64),
                                    np.asarray(qd0, dtype=np.float64))
        return self.law_.initial_payload(x, xd)

    def state_payload(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Vec:
        x, xd = self.port.map_state(np.asarray(q, dtype=np.float64),
                                    np.asarray(qd, dtype=np.float64))
        return self.law_.state_payload(x, xd)

    def emit(self, q: npt.ArrayLike, qd: npt.ArrayLike, force: npt.ArrayLike) -> Vec:
        q = np.asarray(q, dtype=np.float64)
        qd = np.asarray(qd, dtype=np.float64)
        if self.lag:  # after the step: the port's state of this period
            x, xd = self.port.x, self.port.xd
        else:
            x, xd = self.port.state(q, qd, advance=False)
        out = np.empty(self.payload_size())
        type(self.law_).emit_kernel(self.params, self.state, x, xd,
                                    self.port.force_in_b(q, np.asarray(force)), out)
        return out

    def step(self, q: npt.ArrayLike, qd: npt.ArrayLike, remote: npt.ArrayLike,
             force: npt.ArrayLike) -> Vec:
        q = np.asarray(q, dtype=np.float64)
        qd = np.asarray(qd, dtype=np.float64)
        remote = np.asarray(remote, dtype=np.float64)
        n = self.arm.n
        for label, v, shape in (('q', q, (n,)), ('qd', qd, (n,)),
                                ('remote', remote, (self.payload_size(),))):
            if v.shape != shape:
                raise ValueError(f'{label} must have shape {shape}, got {v.shape}')
        x, xd = self.port.state(q, qd, advance=True)
        f_b = self.port.force_in_b(q, np.asarray(force, dtype=np.float64))
        force_b = np.empty(self.axes.n)
        type(self.law_).kernel(self.params, self.state, x, xd, remote, f_b, self._zero_grav,
                               self._zero_reg, self.dt, force_b, self.aux)
        before = self.port.clipped
        tau = self.port.torque(q, qd, force_b, self.limit)
        self.saturations += self.port.clipped - before
        return tau

    def warm_up(self) -> None:
        k, clipped, x, xd = self.port.k, self.port.clipped, self.port.x.copy(), \
            self.port.xd.copy()
        offset = self.port.clutch.offset.copy() if self.port.clutch else None
        engaged = self.port.clutch.engaged if self.port.clutch else True
        target = self.port.clutch.target if self.port.clutch else None
        try:
            super().warm_up()
        finally:
            self.port.k, self.port.clipped, self.port.x, self.port.xd = k, clipped, x, xd
            if self.port.clutch is not None:
                self.port.clutch.offset, self.port.clutch.engaged = offset, engaged
                self.port.clutch._target = target

    def estimate_norms(self) -> tuple[float, float]:
        return self.law_.estimate_norms()

    def estimates(self) -> dict[str, Vec]:
        return self.law_.estimates()

    def reset(self) -> None:
        self.law_.reset()
        self.saturations = 0


def _task_gains(inner: type[Controller], name: str,
                defaults: dict[str, Any]) -> type:
    """The inner law's gains dataclass with task units and the task law's defaults."""
    fields = []
    for f in dataclasses.fields(inner.gains_type):
        info = f.metadata['info']
        unit = _UNITS.get(info.unit, info.unit)
        desc = info.description.replace('(diagonal; one value: every joint)',
                                        '(per task axis; one value: every axis)')
        desc = desc.replace('q - q_remote', 'x - x_remote').replace('G(q)', 'G(q) in joint '
                                                                     'space')
        new = dataclasses.replace(info, unit=unit, description=desc)
        default = defaults.get(f.name, f.default)
        fields.append((f.name, f.type, dataclasses.field(default=default,
                                                         metadata={'info': new})))
    if 'gravity_compensation' not in {f[0] for f in fields}:
        # a law that compensates gravity by its own estimates in joint space: in task space
        # they reach only the task directions, so the model's G(q) may carry the rest
        fields.append(('gravity_compensation', bool, param(
            defaults.get('gravity_compensation', True), '', 'add the model gravity G(q) in '
            'joint space (the adaptive terms then compensate the rest: friction, model '
            'errors); false: only its null-space part N^T G(q), the adaptive terms the task '
            'directions')))
    cls = dataclasses.make_dataclass(f'{name.title().replace("_", "")}Gains', fields,
                                     frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = f'Gains of {name}: {inner.name}\'s, on the task axes (units per axis).'
    return cls


def task_law(inner: type[Controller], name: str, description: str, sources: str,
             defaults: dict[str, Any], certificates: tuple[str, ...] = ()) -> type[Controller]:
    """Register the task-space law ``name``: ``inner`` on the task axes (see the module
    docstring); ``defaults``: its gains' defaults in task units."""
    gains = _task_gains(inner, name, defaults)
    globals()[gains.__name__] = gains  # pickled by reference (campaigns)
    gains.__qualname__ = gains.__name__
    attrs = dict(name=name, family=f'task space: {inner.family}', description=description,
                 label=f'{name} (task)', certificates=certificates, sources=sources,
                 kind=None, gains_type=gains, kernel=inner.kernel,
                 emit_kernel=inner.emit_kernel, norms_kernel=inner.norms_kernel,
                 needs=inner.needs & ~NEEDS_GRAVITY, estimate_labels=inner.estimate_labels,
                 channel_signal=inner.channel_signal, channel_scalars=inner.channel_scalars,
                 lag=inner.lag, has_observer=inner.has_observer, inner=inner,
                 __module__=__name__, __doc__=description)
    cls = type(f'{name.title().replace("_", "")}Controller', (TaskSpaceController,), attrs)
    globals()[cls.__name__] = cls
    return register(cls)


def is_task_law(law: type[Controller] | Controller) -> bool:
    """Whether a law couples task spaces (a :class:`TaskSpaceController`)."""
    return getattr(law, 'space', 'joint') == 'task'


_PD = {'damping': (20.0,), 'stiffness': (200.0,)}
TASK_LAWS = (
    task_law(NunoController, 'ts_pd', 'P+d synchronisation of the tips in task space under '
             'time-varying delay (Nuno et al. 2008 on the task axes; Liu & Chopra 2012 for '
             'heterogeneous robots)', 'Nuno, Ortega, Barabanov & Basanez 2008; Liu & Chopra '
             '2012', _PD),
    task_law(ProposedController, 'ts_adaptive', "the paper's adaptive P+d with RBF "
             'compensation carried to task space (docs/taskspace.md: what of Theorem 1 holds)',
             'Bao et al. 2022 eq. (7), (10) in operational space (Khatib 1987)',
             # the measured force is not cancelled: at a device it is the operator's hand
             {**_PD, 'rbf_span': 1.0, 'rbf_width': 0.5, 'force_compensation': 'none'}),
    task_law(WaveController, 'ts_wave', 'wave variables per Cartesian axis, with the received '
             "wave scaled by sqrt(1 - d') for a time-varying delay", 'Niemeyer & Slotine 1991, '
             '2004; Lozano, Chopra & Spong 2002', {'impedance': (20.0,)}, ('passivity',)),
    task_law(TdpaController, 'ts_tdpa', 'TDPA with Cartesian ports: one passivity observer '
             'and controller per port on the total Cartesian power', 'Ryu, Kwon & Hannaford '
             '2004; Ryu & Preusche 2007; Artigas et al. 2011',
             {'stiffness': (200.0,), 'coupling_damping': (20.0,)}, ('passivity',)),
    task_law(FourChannelController, 'ts_fourchannel', 'four-channel (Lawrence) in task '
             'space: position, velocity and force channels between the tips', 'Lawrence 1993; '
             'Hashtrudi-Zaad & Salcudean 2001', {'stiffness': (200.0,),
                                                 'coupling_damping': (20.0,)}),
)
