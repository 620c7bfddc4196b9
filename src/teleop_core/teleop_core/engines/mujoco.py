"""The mujoco engine: MuJoCo's own integrator at the plant step, and contact.

The arm comes from its URDF: MuJoCo loads the kinematic tree and the inertias; visual and
collision meshes are dropped (MuJoCo's URDF loader cannot resolve ``package://`` paths, and
only the tip touches anything here). Joints that are not controlled are welded at their locked
positions, so that MuJoCo integrates the same n-joint arm as Pinocchio. The URDF's damping and
friction are replaced by the scenario's: viscous friction becomes MuJoCo's joint damping
(integrated implicitly by the implicit integrators) and Coulomb friction its frictionloss (a
constraint: a joint at rest stays at rest, where a Coulomb torque applied with the joint torque
would flip sign every step on a light wrist joint). The URDF's position limits stay (MuJoCo
enforces them as constraints; the pinocchio engine does not).

Each plant step: ``qfrc_applied = tau - J^T F_spring`` (the spring-damper of the tip,
evaluated at the start of the step and held over it), then ``mj_step`` with the scenario's
integrator (``plant.mujoco.integrator``).

The environment (slave side): an optional wall (``environment.wall``), a plane through
``point_m`` with the normal ``normal`` (pointing out of the wall), touched by a sphere of
``plant.mujoco.tip_radius_m`` at the tip; its stiffness and damping go to MuJoCo as
``solref = (-k, -b)`` (MuJoCo's direct form) with ``plant.mujoco.solimp``. The measured tip force is ``F_spring + F_contact``, where ``F_contact`` is the
force the tip exerts on the wall (minus the contact force MuJoCo computes on the tip), in the
base frame: what the wrench topic carries and the controller sees.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from ..models.urdf import UrdfArm
from .base import Arr, Engine

__all__ = ['MujocoEngine', 'mujoco_model']

INTEGRATORS = ('Euler', 'implicit', 'implicitfast', 'RK4')


def _strip_geometry(urdf: str) -> str:
    text = re.sub(r'<visual\b.*?</visual>', '', urdf, flags=re.S)
    text = re.sub(r'<collision\b.*?</collision>', '', text, flags=re.S)
    text = re.sub(r'<mujoco\b.*?</mujoco>', '', text, flags=re.S)
    return text.replace('</robot>', '<mujoco><compiler discardvisual="true" '
                        'fusestatic="false"/></mujoco></robot>')


def _axis_angle_quat(axis: Arr, angle: float) -> Arr:
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * a])


def mujoco_model(arm: UrdfArm, dt: float, integrator: str = 'implicitfast',
                 wall: Any = None, mjcf: str = '', solimp: Any = (0.9, 0.95, 0.001, 0.5, 2.0),
                 tip_radius_m: float = 0.01) -> tuple[Any, int, int, np.ndarray, np.ndarray]:
    """(MjModel, tip site id, wall geom id or -1, qpos indices, dof indices) of ``arm``:
    from its URDF, or from ``mjcf`` (an MJCF file of the same arm: its joint names, a body
    named as the tip frame; its geoms are kept and may touch the wall; its actuators are
    dropped, the joint torque is applied directly)."""
    import mujoco
    if mjcf:
        spec = mujoco.MjSpec.from_file(mjcf)
        for act in list(spec.actuators):
            spec.delete(act)
    else:
        spec = mujoco.MjSpec.from_string(_strip_geometry(arm.urdf_text))
    for eq in list(spec.equalities):  # a URDF mimic of a locked joint (the Panda's fingers)
        if eq.name1 in arm.locked or eq.name2 in arm.locked:
            spec.delete(eq)
    friction = dict(zip(arm.joint_names, zip(arm.viscous, arm.coulomb)))
    for j in list(spec.joints):
        if j.name in arm.locked:  # weld it where it is locked
            body, pos = j.parent, arm.locked[j.name]
            if j.type == mujoco.mjtJoint.mjJNT_HINGE and pos != 0.0:
                q = np.empty(4)
                mujoco.mju_mulQuat(q, np.array(body.quat), _axis_angle_quat(j.axis, pos))
                body.quat = q
            elif j.type == mujoco.mjtJoint.mjJNT_SLIDE and pos != 0.0:
                r = np.empty(9)
                mujoco.mju_quat2Mat(r, np.array(body.quat))
                body.pos = np.array(body.pos) + r.reshape(3, 3) @ (np.array(j.axis) * pos)
            spec.delete(j)
        else:
            viscous, coulomb = friction.get(j.name, (0.0, 0.0))
            damping = np.zeros(3)
            damping[0] = viscous
            j.damping = damping
            j.frictionloss = float(coulomb)
            j.armature = 0.0
    tip = spec.body(arm.tip)
    if tip is None:
        raise TypeError(f'tip frame {arm.tip!r}: the mujoco engine needs a link of the URDF')
    site = tip.add_site(name='teleop_tip')
    spec.option.timestep = dt
    spec.option.gravity = np.array([0.0, 0.0, -arm.gravity])
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f'mjINT_{integrator.upper()}')
    if wall is not None:
        # collision bits: the sphere (2) touches the wall (1 | 2) only, never the arm's own
        # geoms (an MJCF's, bit 1), which touch the wall too
        tip.add_geom(name='teleop_tip_sphere', type=mujoco.mjtGeom.mjGEOM_SPHERE,
                            size=[tip_radius_m, 0, 0], contype=2, conaffinity=0,
                            density=0.0, condim=1)
        normal = np.asarray(wall.normal, dtype=np.float64)
        normal = normal / np.linalg.norm(normal)
        quat = np.empty(4)
        mujoco.mju_quatZ2Vec(quat, normal)
        spec.worldbody.add_geom(name='teleop_wall', type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[0, 0, 0.01], pos=np.asarray(wall.point_m, dtype=np.float64),
                                quat=quat, contype=0, conaffinity=3, condim=1,
                                solref=[-wall.stiffness_n_per_m, -wall.damping_n_s_per_m],
                                solimp=list(solimp))
    model = spec.compile()
    names = [model.joint(i).name for i in range(model.njnt)]
    if names != list(arm.joint_names):
        raise TypeError(f'MuJoCo kept joints {names}, expected {list(arm.joint_names)}')
    qidx = np.array([model.jnt_qposadr[i] for i in range(model.njnt)])
    didx = np.array([model.jnt_dofadr[i] for i in range(model.njnt)])
    gid = model.geom('teleop_wall').id if wall is not None else -1
    return model, model.site(site.name).id, gid, qidx, didx


class MujocoEngine(Engine):
    name = 'mujoco'

    def __init__(self, arm: UrdfArm, spring: Any, dt: float, integrator: str = 'implicitfast',
                 wall: Any = None, mjcf: str = '', solimp: Any = (0.9, 0.95, 0.001, 0.5, 2.0),
                 tip_radius_m: float = 0.01) -> None:
        if not isinstance(arm, UrdfArm):
            raise TypeError('the mujoco engine loads URDF arms')
        super().__init__(arm, spring, dt)
        import mujoco
        self._mj = mujoco
        self.model, self.site, self.wall_geom, self.qidx, self.didx = mujoco_model(
            arm, dt, integrator, wall, mjcf, solimp, tip_radius_m)
        self.data = mujoco.MjData(self.model)
        self._b, self._k = float(spring.b), float(spring.k)
        self._x0 = np.asarray(spring.x0, dtype=np.float64)
        self._jacp = np.zeros((3, self.model.nv))
        self._f6 = np.zeros(6)
        self.contact_force = np.zeros(3)

    def _set(self, q: Arr, qd: Arr) -> None:
        self.data.qpos[self.qidx] = q
        self.data.qvel[self.didx] = qd

    def reset(self, q: Arr, qd: Arr) -> None:
        self._mj.mj_resetData(self.model, self.data)
        self._set(q, qd)
        self._mj.mj_forward(self.model, self.data)

    def _spring(self, qd: Arr, fext: Arr) -> tuple[Arr, Arr]:
        """The spring-damper force at the data's current positions, and the tip Jacobian."""
        self._mj.mj_jacSite(self.model, self.data, self._jacp, None, self.site)
        jac = self._jacp[:, self.didx]
        x = self.data.site_xpos[self.site]
        return fext + self._b * (jac @ qd) + self._k * (x - self._x0), jac

    def _contact(self) -> Arr:
        """Force the arm exerts on the wall now [N], base frame (the tip's sphere; with an
        MJCF, any of its geoms that touches the wall)."""
        total = np.zeros(3)
        d = self.data
        for i in range(d.ncon):
            c = d.contact[i]
            if self.wall_geom not in (c.geom1, c.geom2):
                continue
            self._mj.mj_contactForce(self.model, d, i, self._f6)
            on_geom2 = c.frame.reshape(3, 3).T @ self._f6[:3]  # from geom1 on geom2
            on_wall = on_geom2 if c.geom2 == self.wall_geom else -on_geom2
            total += on_wall
        return total

    def tip_force(self, q: Arr, qd: Arr, fext: Arr) -> Arr:
        self._set(q, qd)
        self._mj.mj_forward(self.model, self.data)
        f, _ = self._spring(np.asarray(qd, dtype=np.float64), np.asarray(fext, dtype=np.float64))
        self.contact_force = self._contact() if self.wall_geom >= 0 else np.zeros(3)
        return f + self.contact_force

    def step(self, q: Arr, qd: Arr, tau: Arr, f0: Arr, fh: Arr, f1: Arr) -> None:
        m, d = self.model, self.data
        self._set(q, qd)
        self._mj.mj_kinematics(m, d)
        self._mj.mj_comPos(m, d)
        f, jac = self._spring(qd, f0)
        d.qfrc_applied[self.didx] = tau - jac.T @ f
        self._mj.mj_step(m, d)
        q[:] = d.qpos[self.qidx]
        qd[:] = d.qvel[self.didx]
