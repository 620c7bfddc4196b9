"""Arm kinds: what a side of a scenario can be (``<side>.model``), each one object that says
what it is, declared in its model's module and registered there (:func:`register`).

A kind declares:

* ``name`` (the value of ``<side>.model``) and a one-line ``description``;
* ``section``: a frozen dataclass of :func:`~teleop_core.schema.param` fields, the keys of a
  side it reads, with units and limits. The scenario's arm section is the union of the kinds'
  sections and the keys every arm has (friction, initial state, torque limits), so a file
  keeps writing ``master: {model: urdf, urdf: panda}``;
* ``engines``: the plant engines that integrate it (``plant.engine``); the first is what
  ``auto`` picks;
* ``task_dim``: its task space's axes (2: a planar arm's plane; 3: a base frame);
* ``model_type`` and :meth:`ArmKind.make_arm`: the :class:`~teleop_core.models.base.ArmModel`
  it builds from its keys, with errors naming the key;
* what the ROS glue and the bags need of it: the joint names on the wire, the wrench's frame,
  the input guard's state bounds, the robot description and every link's pose for /tf.

Nothing outside a kind's own module tests a kind by its name: callers look the kind up
(:func:`arm_kind`, :func:`kind_of`) and ask it. The built-in kinds register when
:mod:`teleop_core.models` is imported (it imports every module it holds, so a built-in kind is
one new module there); a package of its own adds kinds through the entry-point
group ``teleop_testbed.arm_kinds`` (:func:`load_plugins`: an entry point names an ArmKind, or a
module that registers its kinds when imported). The scenario's schema is made from
:data:`ARM_KINDS` when :mod:`teleop_core.scenario` is first imported, so a kind registers
before that; a later one is refused with an error that says so.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Protocol, Sequence

import numpy as np
import numpy.typing as npt

from ..errors import ScenarioError
from .base import ArmModel

__all__ = ['ArmKind', 'ArmContext', 'ArmKeys', 'ARM_KINDS', 'ENTRY_POINT_GROUP', 'register',
           'load_plugins', 'arm_kind', 'kind_of', 'default_kind', 'kinds_table',
           'numbered_joint_names', 'per_joint', 'quat_z', 'quat_from_matrix', 'LinkPose',
           'freeze', 'DESCRIBED']

Vec = npt.NDArray[np.float64]
#: (link name, position (3,) [m], orientation as a unit quaternion (x, y, z, w)), base frame
LinkPose = tuple[str, Vec, tuple[float, float, float, float]]

ARM_KINDS: dict[str, 'ArmKind'] = {}
#: the entry-point group through which a package of its own registers arm kinds
ENTRY_POINT_GROUP = 'teleop_testbed.arm_kinds'
#: what a kind must say of itself (register checks it)
DESCRIBED = ('name', 'description', 'section', 'engines', 'task_dim', 'model_type')
#: set when the scenario's schema has been made from the registry (see :func:`freeze`)
_frozen = False


class ArmKeys(Protocol):
    """The keys every side has, whatever its kind (the scenario's ``master``, ``slave``); a
    kind reads its own through :meth:`ArmKind.keys`."""

    model: str
    viscous_friction: tuple[float, ...]
    coulomb_friction: tuple[float, ...]
    q0_rad: tuple[float, ...]
    qd0_rad_s: tuple[float, ...]
    torque_limit_nm: tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class ArmContext:
    """What a kind needs besides its side's keys: the side (the keys its errors name), the
    scenario's gravitational acceleration [m/s^2] and the folder that relative paths in the
    scenario start from ('' for none)."""

    side: str
    gravity_m_s2: float
    base_dir: str = ''

    def key(self, name: str) -> str:
        """The dotted scenario key of one of this side's keys (``master.urdf``)."""
        return f'{self.side}.{name}'


def per_joint(value: Sequence[float], n: int) -> tuple[float, ...]:
    """A per-joint list: one value repeated for every joint, else as it is."""
    return tuple(value) * n if len(value) == 1 and n != 1 else tuple(value)


def numbered_joint_names(side: str, n: int) -> tuple[str, ...]:
    """Joint names on the wire of an arm whose model names none of its own:
    ``<side>_joint1`` ..."""
    return tuple(f'{side}_joint{i + 1}' for i in range(n))


def quat_z(theta: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``theta`` [rad] about z."""
    return (0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0))


def quat_from_matrix(r: npt.ArrayLike) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    r = np.asarray(r, dtype=np.float64)
    tr = float(np.trace(r))
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s,
                0.25 * s)
    i = int(np.argmax(np.diag(r)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k]) * 2.0
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    q[3] = (r[k, j] - r[j, k]) / s
    return (q[0], q[1], q[2], q[3])


class ArmKind:
    """Base class of the arm kinds: a subclass sets the class attributes of :data:`DESCRIBED`
    and gives :meth:`make_arm`; the other methods have defaults that suit an arm whose model
    names no joints and has no description file of its own."""

    #: the value of ``<side>.model``: lower case letters, digits and _
    name: ClassVar[str] = ''
    #: one line: what the arm is (the schema's text of ``model``, the docs' table)
    description: ClassVar[str] = ''
    #: a frozen dataclass of param fields: the keys of a side this kind reads
    section: ClassVar[type | None] = None
    #: the plant engines that integrate this kind; the first is ``plant.engine: auto``'s
    engines: ClassVar[tuple[str, ...]] = ()
    #: task-space axes: 2 (a plane) or 3 (a base frame)
    task_dim: ClassVar[int] = 0
    #: the model it builds
    model_type: ClassVar[type[ArmModel] | None] = None
    #: the key that sets how many joints the arm has (named when the two sides differ)
    count_key: ClassVar[str] = 'q0_rad'
    #: overrides of the built-in ``paper`` scenario that make it a scenario of this kind, for a
    #: kind that no built-in scenario uses (its tests and ``teleop-sim --set`` examples run it)
    example: ClassVar[tuple[str, ...]] = ()

    # ---- the model
    def keys(self, cfg: ArmKeys) -> Any:
        """This kind's own keys of a side, as its ``section``."""
        assert self.section is not None
        return self.section(**{f.name: getattr(cfg, f.name)
                               for f in dataclasses.fields(self.section)})

    def make_arm(self, cfg: ArmKeys, ctx: ArmContext) -> ArmModel:
        """The side's model; a key it cannot use is a :class:`ScenarioError` naming it."""
        raise NotImplementedError

    def joint_count(self, cfg: ArmKeys, ctx: ArmContext) -> int:
        """Controlled joints (default: the model's, so the model is made)."""
        return self.make_arm(cfg, ctx).n

    def side_task_dim(self, cfg: ArmKeys, ctx: ArmContext) -> int:
        """Task-space axes of this side's arm (default: the kind's ``task_dim``; a kind whose
        arms differ, e.g. a device of 2 or 3 axes, says per arm)."""
        return self.task_dim

    def count_value(self, cfg: ArmKeys, ctx: ArmContext) -> Any:
        """What ``count_key`` holds, as an error shows it."""
        return list(getattr(cfg, self.count_key))

    def check(self, cfg: ArmKeys, ctx: ArmContext, engine: str) -> None:
        """Checks of this kind's keys against the rest of the scenario (``engine``: the
        resolved ``plant.engine``); raises :class:`ScenarioError`."""

    def engine_options(self, cfg: ArmKeys, ctx: ArmContext, engine: str) -> dict[str, Any]:
        """Options this kind gives the engine ``engine`` besides the engine's own."""
        return {}

    # ---- what the safety layer and the ROS glue need
    def torque_limits(self, arm: ArmModel, default_nm: float) -> tuple[float, ...]:
        """Per-joint torque limits [N m] when the scenario gives none: the model's effort
        limits, ``default_nm`` where it has none."""
        return tuple(float(e) if math.isfinite(e) else float(default_nm)
                     for e in arm.limits.effort)

    def joint_names(self, arm: ArmModel, side: str) -> tuple[str, ...]:
        """The JointState names of ``side``'s arm (default: ``<side>_joint<i>``)."""
        return numbered_joint_names(side, arm.n)

    def tip_frame(self, arm: ArmModel, side: str) -> str:
        """The frame_id of ``side``'s wrench (default: ``<side>_tool``)."""
        return f'{side}_tool'

    def state_bounds(self, arm: ArmModel, position_margin_rad: float,
                     velocity_factor: float) -> tuple[Vec, Vec, Vec] | None:
        """Per-joint bounds (q_lo, q_hi [rad], |qdot| max [rad/s]) the input guard holds the
        joint states to from the model's own limits, or None (the scalar safety limits
        only)."""
        return None

    # ---- what the bags (teleop-bag annotate) need
    def source_description(self, arm: ArmModel) -> str:
        """The robot description the model was loaded from (URDF text), '' if none: plant_sim
        publishes it on ``<side>/robot_description``."""
        return ''

    def robot_description(self, arm: ArmModel, side: str) -> str:
        """A URDF of the arm whose links :meth:`link_poses` places (default: a small sphere
        per point of ``link_points``, each link joined to ``base`` by a floating joint: /tf
        places every link)."""
        names = [name for name, _, _ in self.link_poses(arm, np.zeros(arm.n))]
        sphere = '<visual><geometry><sphere radius="0.02"/></geometry></visual>'
        out = ['<?xml version="1.0"?>', f'<robot name="{side}_arm">']
        out += [f'  <link name="{name}">{sphere}</link>' for name in names]
        out += [f'  <joint name="{name}_joint" type="floating"><parent link="{names[0]}"/>'
                f'<child link="{name}"/></joint>' for name in names[1:]]
        return '\n'.join(out + ['</robot>']) + '\n'

    def link_poses(self, arm: ArmModel, q: npt.ArrayLike) -> list[LinkPose]:
        """Every link of the description at ``q``, in the arm's base frame (default: the
        points of ``link_points``, ``base`` .. ``tip``, unrotated; a 2-D task space in the
        plane z = 0)."""
        pts = np.asarray(arm.link_points(q), dtype=np.float64)
        last = len(pts) - 1
        return [('base' if i == 0 else 'tip' if i == last else f'link{i}',
                 np.concatenate([p, np.zeros(3 - p.size)]), (0.0, 0.0, 0.0, 1.0))
                for i, p in enumerate(pts)]

    def __repr__(self) -> str:
        return f'<arm kind {self.name}>'


def register(kind: ArmKind) -> ArmKind:
    """Add a kind to :data:`ARM_KINDS`; returns it. It must describe itself (see
    :data:`DESCRIBED`); a name already taken by another kind, or a kind registered once the
    scenario's schema has been made, is refused."""
    cls = type(kind)
    missing = [a for a in DESCRIBED if not getattr(kind, a, None)]
    if missing:
        raise TypeError(f'arm kind {cls.__name__} does not say its {", ".join(missing)}')
    if not (kind.name.isidentifier() and kind.name == kind.name.lower()):
        raise TypeError(f'arm kind name {kind.name!r}: lower case letters, digits and _ only')
    if not (isinstance(kind.section, type) and dataclasses.is_dataclass(kind.section)):
        raise TypeError(f'arm kind {kind.name}: section must be a dataclass')
    if kind.task_dim not in (2, 3):
        raise TypeError(f'arm kind {kind.name}: task_dim must be 2 or 3, got {kind.task_dim}')
    if not (isinstance(kind.model_type, type) and issubclass(kind.model_type, ArmModel)):
        raise TypeError(f'arm kind {kind.name}: model_type must be an ArmModel subclass')
    other = ARM_KINDS.get(kind.name)
    same = other is not None and (type(other).__module__, type(other).__qualname__) == (
        cls.__module__, cls.__qualname__)
    if other is not None and not same:
        raise TypeError(f'arm kind name {kind.name!r} is taken by {type(other).__module__}.'
                        f'{type(other).__qualname__}')
    if _frozen and other is None:
        raise TypeError(f'arm kind {kind.name!r} registered after the scenario schema was made '
                        f'from the registry: declare it in the entry-point group '
                        f'{ENTRY_POINT_GROUP!r}, or import its module before teleop_core.scenario')
    ARM_KINDS[kind.name] = kind
    return kind


def freeze() -> list[ArmKind]:
    """The registered kinds, once the scenario's schema is made from them (no kind may be
    added after that)."""
    global _frozen
    _frozen = True
    return list(ARM_KINDS.values())


def load_plugins() -> list[str]:
    """Register the kinds of the installed packages that declare :data:`ENTRY_POINT_GROUP`;
    returns their entry points' names. A plug-in that fails to load is reported on stderr,
    naming it, and left out (the built-in kinds still work)."""
    import sys
    from importlib.metadata import entry_points
    loaded = []
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
            if isinstance(obj, ArmKind):
                register(obj)
            elif isinstance(obj, type) and issubclass(obj, ArmKind):
                register(obj())
        except Exception as exc:  # noqa: BLE001  one broken plug-in must not stop the rest
            print(f'teleop: the arm kind plug-in {ep.name!r} ({ep.value}) did not load: '
                  f'{type(exc).__name__}: {exc}', file=sys.stderr)
            continue
        loaded.append(ep.name)
    return loaded


def arm_kind(name: str, key: str = 'model') -> ArmKind:
    """The kind registered as ``name``; an unknown one is a :class:`ScenarioError` naming
    ``key``."""
    try:
        return ARM_KINDS[name]
    except KeyError:
        raise ScenarioError(key, name, 'one of ' + ', '.join(repr(k) for k in ARM_KINDS)) \
            from None


def kind_of(arm: ArmModel) -> ArmKind:
    """The kind whose model ``arm`` is (the most derived ``model_type`` that matches)."""
    found = [k for k in ARM_KINDS.values()
             if k.model_type is not None and isinstance(arm, k.model_type)]
    if not found:
        raise TypeError(f'{type(arm).__name__} is the model of no registered arm kind')
    return max(found, key=lambda k: len(k.model_type.__mro__))  # type: ignore[union-attr]


def default_kind() -> ArmKind:
    """The kind a side is when the scenario does not say: the first registered (the paper's
    planar chain, registered first by :mod:`teleop_core.models`)."""
    return next(iter(ARM_KINDS.values()))


def kinds_table() -> str:
    """The docs' table of arm kinds (docs/robots.md), made from the registry."""
    rows = ['| `model` | what it is | its keys (`<side>.*`) | engines (`plant.engine`; the '
            'first: `auto`) | task space |', '|---|---|---|---|---|']
    first = default_kind()
    for kind in ARM_KINDS.values():
        assert kind.section is not None
        keys = ', '.join(f'`{f.name}`' for f in dataclasses.fields(kind.section)) or '-'
        axes = 'x, y' if kind.task_dim == 2 else 'x, y, z'
        rows.append(f'| `{kind.name}`{" (default)" if kind is first else ""} | '
                    f'{kind.description} | {keys} | {", ".join(kind.engines)} | '
                    f'{kind.task_dim}-D ({axes}) |')
    return '\n'.join(rows)
