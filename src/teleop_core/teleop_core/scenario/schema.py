"""The scenario's schema: every parameter of a run once, with its default, unit, description
and limits, as frozen dataclasses (sections) of :func:`~teleop_core.schema.param` fields.

Two sections are made from registries: ``master`` and ``slave`` (:data:`ArmConfig`) from the
arm kinds (:mod:`teleop_core.models.kinds`: ``model`` is one of them, and each kind adds the
keys it reads), ``controller`` (:data:`ControllerConfig`) from the laws
(:mod:`teleop_core.controllers`). Checks that span several keys are
:mod:`~teleop_core.scenario.validate`'s.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any

from ..controllers import CONTROLLERS
from ..engines import ENGINE_NAMES
from ..models import kinds as _kinds
from ..schema import param, section

__all__ = ['Scenario', 'ArmConfig', 'PlantConfig', 'MujocoConfig', 'TrapezoidConfig',
           'OperatorConfig', 'WallConfig', 'EnvironmentConfig', 'DelayProfileConfig',
           'PacketConfig', 'DelayConfig', 'ControllerConfig', 'MetricsConfig', 'SafetyConfig',
           'GraphConfig', 'HandPathConfig', 'MappingConfig', 'TaskSpaceConfig', 'ENGINES',
           'DELAY_KINDS', 'MODELS', 'PI']

PI = math.pi

ENGINES = ('auto',) + ENGINE_NAMES


def _arm_config() -> type:
    """The ``master`` and ``slave`` sections, made from the registry of arm kinds: ``model``
    (one of the registered kinds; the first is the default), then every kind's own keys (its
    ``section``, in the registry's order), then the keys every arm has. Two kinds may share a
    key only with the same definition."""
    registered = _kinds.freeze()
    model = param(_kinds.default_kind().name, '', '; '.join(f'{k.name}: {k.description}'
                                                    for k in registered),
                  choices=tuple(k.name for k in registered))
    fields: list[tuple[str, Any, Any]] = [('model', str, model)]
    owner: dict[str, tuple[str, tuple[Any, ...]]] = {}
    for kind in registered:
        assert kind.section is not None
        hints = typing.get_type_hints(kind.section)
        for f in dataclasses.fields(kind.section):
            if 'info' not in f.metadata:
                raise TypeError(f'arm kind {kind.name}: key {f.name} is not a param(...) field')
            spec = (hints[f.name], f.default, f.metadata['info'])
            if f.name in owner:
                if owner[f.name][1] != spec:
                    raise TypeError(f'arm kind {kind.name}: key {f.name} is also arm kind '
                                    f'{owner[f.name][0]}\'s, defined otherwise')
                continue
            owner[f.name] = (kind.name, spec)
            fields.append((f.name, hints[f.name], dataclasses.field(
                default=f.default, default_factory=f.default_factory,
                metadata=f.metadata)))
    common = {f.name for f in dataclasses.fields(_CommonArmKeys)}
    clash = sorted(common & set(owner))
    if clash:
        raise TypeError(f'arm kind {owner[clash[0]][0]}: key {clash[0]} is every arm\'s')
    hints = typing.get_type_hints(_CommonArmKeys)
    fields += [(f.name, hints[f.name], dataclasses.field(default=f.default, metadata=f.metadata))
               for f in dataclasses.fields(_CommonArmKeys)]
    for kind in registered:
        bad = [e for e in kind.engines if e not in ENGINE_NAMES]
        if bad:
            raise TypeError(f'arm kind {kind.name}: unknown engines {bad} (known: '
                            f'{", ".join(ENGINE_NAMES)})')
    cls = dataclasses.make_dataclass('ArmConfig', fields, frozen=True)
    cls.__module__ = __name__  # pickled by reference, as the other sections (campaigns)
    cls.__qualname__ = 'ArmConfig'
    cls.__doc__ = ('One arm (a side): its kind (``model``), the keys of every kind, and '
                   'friction, initial state and torque limits.')
    return cls


@dataclass(frozen=True)
class _CommonArmKeys:
    """The keys every arm has, whatever its kind (the end of the arm section)."""

    viscous_friction: tuple[float, ...] = param((0.5,), 'N m s/rad', 'viscous friction per '
                                                'joint (one value: every joint)', lo=0.0,
                                                min_length=1)
    coulomb_friction: tuple[float, ...] = param((0.2,), 'N m', 'Coulomb friction per joint '
                                                '(one value: every joint)', lo=0.0,
                                                min_length=1)
    q0_rad: tuple[float, ...] = param((PI / 4, PI / 4), 'rad', 'initial joint positions',
                                      min_length=1)
    qd0_rad_s: tuple[float, ...] = param((0.0, 0.0), 'rad/s', 'initial joint velocities',
                                         min_length=1)
    torque_limit_nm: tuple[float, ...] = param((), 'N m', 'per-joint torque limit; empty: the '
                                               "URDF's effort limits, else "
                                               'safety.torque_limit_nm on every joint',
                                               lo=0.0, lo_open=True)


ArmConfig = _arm_config()
#: the arm kinds' names, as the schema offers them (the registry: teleop_core.models.kinds)
MODELS = tuple(_kinds.ARM_KINDS)


@dataclass(frozen=True)
class MujocoConfig:
    integrator: str = param('implicitfast', '', 'MuJoCo\'s integrator at plant_dt_s',
                            choices=('Euler', 'implicit', 'implicitfast', 'RK4'))
    solimp: tuple[float, ...] = param((0.9, 0.95, 0.001, 0.5, 2.0), '1', 'solimp of the wall\'s '
                                      'contact (d0, d_width, width [m], midpoint, power)',
                                      length=5)
    tip_radius_m: float = param(0.01, 'm', 'radius of the sphere at the slave\'s tip that '
                                'touches the wall', lo=0.0, lo_open=True)


@dataclass(frozen=True)
class PlantConfig:
    engine: str = param('auto', '', 'what integrates the arms: builtin (compiled RK4, planar '
                        'arms), pinocchio (ABA, the same RK4 and zero-order hold; urdf arms), '
                        'mujoco (MuJoCo\'s integrator at plant_dt_s; urdf arms, contact), '
                        'generic (any arm model by its own acceleration, the same RK4, in '
                        'Python; for arm kinds that list it); auto: the arm kind\'s first '
                        'engine (builtin for planar arms, else pinocchio)', choices=ENGINES)
    joint_limits: bool = param(True, '', 'pinocchio engine: hold URDF joints inside their '
                               'position limits (stiff end stops; MuJoCo always enforces them)')
    mujoco: MujocoConfig = section(MujocoConfig, 'the mujoco engine\'s options')


def _slave_arm() -> ArmConfig:
    return ArmConfig(masses_kg=(3.4, 0.25), q0_rad=(PI / 3, PI / 4))


@dataclass(frozen=True)
class TrapezoidConfig:
    amplitude_n: tuple[float, ...] = param((1.0, 1.0), 'N', 'plateau of f_h per task axis '
                                           '(x, y; x, y, z for a URDF arm)', min_length=2)
    t_rise_start_s: float = param(2.0, 's', 'f_h starts rising', lo=0.0)
    t_rise_end_s: float = param(3.0, 's', 'f_h reaches the plateau', lo=0.0)
    t_fall_start_s: float = param(7.0, 's', 'f_h starts falling', lo=0.0)
    t_fall_end_s: float = param(8.0, 's', 'f_h is back to zero', lo=0.0)


@dataclass(frozen=True)
class HandPathConfig:
    """A path the operator's hand traces: the set point moves as
    x_m0(t) = rest_point_m + A (sin(2 pi f (t - t_0) + phi) - sin(phi)) per axis from
    t_0 = start_s (a Lissajous curve; it starts at the rest point, so nothing jumps)."""

    amplitude_m: tuple[float, ...] = param((), 'm', 'A per task axis of the master (empty: no '
                                           'path)')
    frequency_hz: tuple[float, ...] = param((), 'Hz', 'f per task axis (one value: every '
                                            'axis)', lo=0.0)
    phase_rad: tuple[float, ...] = param((), 'rad', 'phi per task axis (empty: 0; one value: '
                                         'every axis)')
    start_s: float = param(0.0, 's', 't_0: the hand starts moving', lo=0.0)


@dataclass(frozen=True)
class OperatorConfig:
    stiffness_n_per_m: float = param(10.0, 'N/m', 'k_h', lo=0.0)
    damping_n_s_per_m: float = param(2.0, 'N s/m', 'b_h (acts on Xdot_m)', lo=0.0)
    rest_point_m: tuple[float, ...] = param((0.707, 1.707), 'm', "x_m0 (one value per task "
                                            "axis: 2 for a planar arm, 3 for a URDF arm)",
                                            min_length=2)
    set_point_travel_m: tuple[float, ...] = param((), 'm', "the hand's set point moves by this "
                                                  "with the force's envelope s(t) in [0, 1]: "
                                                  'x_m0(t) = rest_point_m + s(t) travel (a '
                                                  'stiff hand that drives the master and lets '
                                                  'go; one value per task axis; empty: fixed)')
    force: TrapezoidConfig = section(TrapezoidConfig, 'external operator force f_h(t)')
    path: HandPathConfig = section(HandPathConfig, 'a path the hand\'s set point traces (a '
                                   'stiff hand moves the master along it)')


@dataclass(frozen=True)
class WallConfig:
    enabled: bool = param(False, '', 'a wall in the slave\'s environment: a unilateral '
                          'spring-damper at a plane (builtin, pinocchio engines), MuJoCo contact '
                          '(mujoco engine)')
    point_m: tuple[float, ...] = param((0.5, 0.0, 0.4), 'm', 'a point of the wall (one value '
                                       'per task axis)', min_length=2)
    normal: tuple[float, ...] = param((-1.0, 0.0, 0.0), '1', 'the wall\'s normal, out of the '
                                      'wall towards the arm (normalised; one value per task '
                                      'axis)', min_length=2)
    stiffness_n_per_m: float = param(5000.0, 'N/m', 'contact stiffness (MuJoCo: solref[0] = '
                                     '-stiffness)', lo=0.0, lo_open=True)
    damping_n_s_per_m: float = param(50.0, 'N s/m', 'contact damping (MuJoCo: solref[1] = '
                                     '-damping)', lo=0.0)


@dataclass(frozen=True)
class EnvironmentConfig:
    stiffness_n_per_m: float = param(10.0, 'N/m', 'k_e', lo=0.0)
    damping_n_s_per_m: float = param(2.5, 'N s/m', 'b_e', lo=0.0)
    rest_point_m: tuple[float, ...] = param((0.5, 0.866), 'm', 'x_s0 (as printed; the end of '
                                            "the slave's link 1, not its initial end point; one "
                                            'value per task axis)', min_length=2)
    wall: WallConfig = section(WallConfig, 'a wall the slave\'s tip can touch, besides the '
                               'spring')


DELAY_KINDS = ('constant', 'sinusoid', 'trace', 'jitter')


@dataclass(frozen=True)
class DelayProfileConfig:
    kind: str = param('sinusoid', '', 'profile: constant (offset_s), sinusoid (offset_s + '
                      'sum A sin(w t + phi)), trace (trace_file), jitter (sinusoid + seeded '
                      'jitter)', choices=DELAY_KINDS)
    offset_s: float = param(0.3, 's', 'constant part', lo=0.0)
    amplitudes_s: tuple[float, ...] = param((0.1,), 's', 'sinusoid amplitudes A_i')
    frequencies_rad_s: tuple[float, ...] = param((1.0,), 'rad/s', 'sinusoid frequencies w_i')
    phases_rad: tuple[float, ...] = param((0.0,), 'rad', 'sinusoid phases phi_i')
    trace_file: str = param('', '', 'CSV of t_s, delay_s (kind trace), relative to the scenario')
    jitter_amplitude_s: float = param(0.0, 's', 'jitter bound (kind jitter)', lo=0.0)
    jitter_correlation_s: float = param(0.05, 's', 'jitter knot spacing (kind jitter)', lo=0.0,
                                        lo_open=True)
    seed: int = param(0, '1', 'jitter seed (kind jitter)', lo=0)


def _backward_delay() -> DelayProfileConfig:
    return DelayProfileConfig(offset_s=0.2, frequencies_rad_s=(1.5,), phases_rad=(1.0,))


@dataclass(frozen=True)
class PacketConfig:
    loss_probability: float = param(0.0, '1', 'probability a message is lost', lo=0.0, hi=0.99)
    ordering: str = param('fifo', '', 'fifo: no overtaking; reorder: delivered as they arrive',
                          choices=('fifo', 'reorder'))
    seed: int = param(0, '1', 'loss seed', lo=0)


@dataclass(frozen=True)
class DelayConfig:
    forward: DelayProfileConfig = section(DelayProfileConfig, 'd_m(t), master -> slave')
    backward: DelayProfileConfig = section(_backward_delay, 'd_s(t), slave -> master')
    scale: float = param(1.0, '1', 'factor applied to both delays (and their bounds)', lo=0.0)
    semantics: str = param('sample', '', "sample: q_sd(t) = q_m(t - d_m(t)) on the sample grid "
                           "(the paper's); packet: each message arrives at s + d(s)",
                           choices=('sample', 'packet'))
    packet: PacketConfig = section(PacketConfig, 'packet semantics options')


def _controller_config() -> type:
    """The ``controller`` section, made from the registry of laws (teleop_core.controllers):
    ``name`` (one of the registered laws), one section of gains per law (its ``gains_type``,
    with its ``description``), and the per-side overrides. A law registered by a plug-in gets
    its section like a built-in."""
    fields: list[tuple[str, Any, Any]] = [
        ('name', str, param('proposed', '', 'control law run on both sides',
                            choices=tuple(CONTROLLERS)))]
    fields += [(law.name, law.gains_type, section(law.gains_type, law.description))
               for law in CONTROLLERS.values()]
    fields += [('master', dict, param({}, '', "per-side overrides of the selected law's gains "
                                      '(master)')),
               ('slave', dict, param({}, '', "per-side overrides of the selected law's gains "
                                     '(slave)'))]
    cls = dataclasses.make_dataclass('ControllerConfig', fields, frozen=True)
    cls.__module__ = __name__  # pickled by reference, as the other sections (campaigns)
    cls.__qualname__ = 'ControllerConfig'
    cls.__doc__ = 'The control law run on both sides and every law\'s gains.'
    return cls


ControllerConfig = _controller_config()


@dataclass(frozen=True)
class MappingConfig:
    """Task-space laws: the map from the master's task frame (a device's) to the slave's base
    frame B, ``x_B = o + s R x_dev``, and the force back, ``f_dev = k_f R^T F_B``
    (teleop_core.taskspace.DeviceMap)."""

    position_scale: float = param(1.0, '1', 's: robot metres per device metre', lo=0.0,
                                  lo_open=True)
    rotation_rpy_rad: tuple[float, ...] = param((0.0, 0.0, 0.0), 'rad', 'R: roll, pitch, yaw '
                                                'of the device frame in B (R = Rz Ry Rx; a '
                                                'planar pair uses yaw only)', length=3)
    offset_m: tuple[float, ...] = param((), 'm', 'o: the point of B the device origin maps to '
                                        "(empty: chosen so that the master's initial tip maps "
                                        "onto the slave's: no jump at the start)")
    force_scale: float = param(1.0, '1', 'k_f: device newtons per task newton; the map scales '
                               'power by k_f / s (passive for k_f <= s)', lo=0.0)
    clutch_released_s: tuple[float, ...] = param((), 's', 'the clutch (indexing): released '
                                                 'from t_1 to t_2, t_3 to t_4, ... (pairs, '
                                                 'increasing); released, the command holds '
                                                 'and the device feels no force; re-engaged, '
                                                 'the command goes on from where it held')


@dataclass(frozen=True)
class TaskSpaceConfig:
    """Task-space laws: what the slave arm does besides following the tip command
    (teleop_core.controllers.taskspace)."""

    orientation: str = param('hold', '', "hold: the slave's tip keeps its initial orientation "
                             '(URDF arms); free: the tip position alone is commanded',
                             choices=('hold', 'free'))
    orientation_stiffness_nm_rad: float = param(50.0, 'N m/rad', 'K_o of the orientation hold',
                                                lo=0.0)
    orientation_damping_nm_s_rad: float = param(5.0, 'N m s/rad', 'D_o of the orientation hold',
                                                lo=0.0)
    posture_stiffness_nm_rad: float = param(10.0, 'N m/rad', 'K_0: null-space posture task '
                                            'towards the initial joints (redundant arms)',
                                            lo=0.0)
    posture_damping_nm_s_rad: float = param(2.0, 'N m s/rad', 'D_0 of the posture task', lo=0.0)
    posture_rad: tuple[float, ...] = param((), 'rad', "q_0: the slave's posture (empty: its "
                                           'initial joints, slave.q0_rad)')
    dls_lambda_max: float = param(0.05, '1', 'damped least squares: the largest damping of the '
                                  'null-space projector near a singularity', lo=0.0)
    dls_manipulability: float = param(1e-3, '1', 'damped least squares: the manipulability '
                                      'sqrt(det(J J^T)) below which damping starts', lo=0.0,
                                      lo_open=True)
    joint_limit_margin_rad: float = param(0.1, 'rad', 'a joint closer than this to a position '
                                          'limit is pushed back', lo=0.0)
    joint_limit_stiffness_nm_rad: float = param(100.0, 'N m/rad', 'stiffness of that push',
                                                lo=0.0)
    velocity_limit_fraction: float = param(0.9, '1', 'a joint faster than this fraction of its '
                                           'velocity limit is damped', lo=0.0, lo_open=True)
    velocity_limit_damping_nm_s_rad: float = param(10.0, 'N m s/rad', 'that damping', lo=0.0)


@dataclass(frozen=True)
class MetricsConfig:
    settling_band_rad: float = param(0.01, 'rad', 'joint settling band', lo=0.0, lo_open=True)
    settling_band_m: float = param(0.01, 'm', 'task-space settling band', lo=0.0, lo_open=True)
    steady_state_window_s: float = param(5.0, 's', 'steady-state window at the end of the run',
                                         lo=0.0, lo_open=True)
    divergence_speed_rad_s: float = param(20.0, 'rad/s', 'a run whose joint speed exceeds '
                                          'this has diverged (the benchmark\'s stability test)',
                                          lo=0.0, lo_open=True)
    oscillation_window_s: float = param(3.0, 's', 'the tail of the run (after the operator has '
                                        'let go) in which a sustained oscillation is looked '
                                        'for', lo=0.0, lo_open=True)
    oscillation_speed_rad_s: float = param(0.1, 'rad/s', 'a tail whose RMS joint speed (both '
                                           'arms) exceeds this while its fastest joint '
                                           'reverses at least 2 oscillation_cycles times is '
                                           'oscillating (a limit cycle: the benchmark counts '
                                           'it unstable)', lo=0.0, lo_open=True)
    oscillation_cycles: int = param(1, '1', 'full cycles the tail must show to count as an '
                                    'oscillation', lo=1)
    oscillation_sustain_ratio: float = param(0.7, '1', 'and its second half keeps at least this '
                                             "fraction of its first half's RMS speed (a "
                                             'decaying swing settles; a limit cycle does not)',
                                             lo=0.0)


@dataclass(frozen=True)
class SafetyConfig:
    torque_limit_nm: float = param(100.0, 'N m', 'torque limit of every joint whose arm gives '
                                   'none (<side>.torque_limit_nm); always enforced, saturations '
                                   'counted', lo=0.0, lo_open=True)
    watchdog_timeout_s: float = param(0.2, 's', 'a controller that has had no message from the '
                                      'channel for longer enters safe mode (safe_mode; no '
                                      'coupling) until data returns', lo=0.0, lo_open=True)
    safe_damping_nm_s_rad: float = param(2.0, 'N m s/rad', 'b of the safe torque -b qdot, per '
                                         'joint (controllers in safe mode; plant_sim for an arm '
                                         'whose command is stale or rejected)', lo=0.0)
    safe_mode: str = param('hold', '', 'a controller\'s safe mode: hold (G(q) - b qdot - k '
                           '(q - q at entry): the arm stays where it was) or damp (-b qdot: it '
                           'falls under gravity)', choices=('hold', 'damp'))
    hold_stiffness_nm_rad: float = param(50.0, 'N m/rad', 'k of the hold safe mode, per joint',
                                         lo=0.0)
    command_timeout_s: float = param(0.1, 's', 'real time: plant_sim applies the safe torque to '
                                     'an arm whose newest command is older than this (wall time)',
                                     lo=0.0, lo_open=True)
    max_position_rad: float = param(100.0, 'rad', 'inputs with a larger |joint position| are '
                                    'rejected', lo=0.0, lo_open=True)
    max_velocity_rad_s: float = param(100.0, 'rad/s', 'inputs with a larger |joint velocity| '
                                      'are rejected', lo=0.0, lo_open=True)
    urdf_position_margin_rad: float = param(0.05, 'rad', 'URDF arms: joint states further than '
                                            'this outside the URDF\'s position limits are '
                                            'rejected', lo=0.0)
    urdf_velocity_factor: float = param(2.0, '1', 'URDF arms: joint states faster than this '
                                        'times the URDF\'s velocity limit are rejected',
                                        lo=0.0, lo_open=True)
    max_force_n: float = param(1000.0, 'N', 'wrenches with a larger |force component| are '
                               'rejected', lo=0.0, lo_open=True)
    clock_tolerance_s: float = param(1.0, 's', 'wrong-clock check: real time, stamps further '
                                     'than this from the node clock (plus the delay bound for '
                                     'the channel) are rejected; lock-step, stamps outside '
                                     '[0, duration_s + this]', lo=0.0, lo_open=True)


@dataclass(frozen=True)
class GraphConfig:
    mode: str = param('lockstep', '', 'lockstep: plant_sim owns /clock and steps when every '
                      'controller has answered (deterministic); realtime: the plant steps on the '
                      'wall clock and controllers answer the newest data',
                      choices=('lockstep', 'realtime'))
    ros2_control_commands: bool = param(False, '', 'also publish std_msgs/Float64MultiArray on '
                                        '/<side>_effort_controller/commands (ros2_control)')
    diagnostics_every: int = param(10, '1', 'publish controller diagnostics every N steps', lo=1)
    expected_observers: int = param(0, '1', 'extra subscribers (recorders) plant_sim waits for '
                                    'before the first step', lo=0)
    startup_timeout_s: float = param(60.0, 's', 'how long plant_sim waits for the graph to '
                                     'connect (wall time)', lo=0.0, lo_open=True)
    step_timeout_s: float = param(10.0, 's', 'lock-step: how long plant_sim waits for a step\'s '
                                  'commands before it stops, naming the silent side (wall time)',
                                  lo=0.0, lo_open=True)
    realtime_priority: int = param(0, '1', 'real time: SCHED_FIFO priority for plant_sim and the '
                                   'relay (1-99; needs the privilege; 0: normal scheduling)',
                                   lo=0, hi=99)
    nice: int = param(5, '1', 'real time: niceness the relay and the controllers add to '
                      'their processes at start (0-19; raising it needs no privilege), so that '
                      "under contention for the cores the plant's tick goes first; not for a "
                      'process under SCHED_FIFO or one that hosts a plant (a site)', lo=0, hi=19)
    realtime_reliability: str = param('reliable', '', 'real time: QoS reliability of the '
                                      "graph's topics; best_effort avoids head-of-line blocking "
                                      'on lossy links (a lost sample stays lost)',
                                      choices=('reliable', 'best_effort'))
    plant_sides: str = param('both', '', 'the arms this plant_sim simulates and publishes '
                             '(master or slave: one plant per side, e.g. per host; in '
                             'lock-step each steps when its own side has answered)',
                             choices=('both', 'master', 'slave'))
    plant_per_side: bool = param(False, '', 'teleop-launch and the in-process runner: one '
                                 'plant_sim per side (plant_master, plant_slave), so that in '
                                 'lock-step with lookahead the two plant-controller loops step '
                                 'in parallel; false: one plant_sim for both arms')
    sites: bool = param(False, '', 'teleop-launch: a process per site: each side\'s plant and '
                        'controller in one process (site_master, site_slave; a plant per '
                        'side), as a robot\'s driver and its controller share one, and the '
                        'relay in its own; a message within a site wakes no other process')
    lookahead: bool = param(True, '', 'lock-step: the relay answers a step as soon as the '
                            "delay's lower bound d_min makes its sample certain, up to "
                            'd_min / control_period_s steps ahead (conservative lookahead: the '
                            'relay leaves the critical path; zero delay: none); false: one '
                            'step behind the other')
    lockstep_input: bool = param(True, '', 'lock-step: plant_sim sends each step\'s state and '
                                 'wrench to the controller (and the relay) as one message, '
                                 '<side>/lockstep_input, and publishes <side>/joint_states '
                                 'and <side>/wrench only to their subscribers; false: the '
                                 'controllers read those two (a controller of your own that '
                                 'reads them in lock-step)')
    master_from_bag: str = param('', '', 'lock-step: replay the master side (joint states and '
                                 'wrench) from this bag instead of simulating it; no master '
                                 'controller runs')


@dataclass(frozen=True)
class Scenario:
    name: str = param('paper', '', 'scenario name')
    description: str = param('Bao et al. 2022, section 4, with the defaults of REPRODUCTION.md',
                             '', 'free text')
    duration_s: float = param(20.0, 's', 'simulated time; .inf: until stopped (a real-time '
                              'graph only)', lo=0.0, lo_open=True, infinite_ok=True)
    plant_dt_s: float = param(1e-3, 's', 'RK4 step of the plant', lo=0.0, lo_open=True, hi=0.1)
    control_period_s: float = param(1e-3, 's', 'controller sample period (a multiple of '
                                    'plant_dt_s); torque held in between', lo=0.0, lo_open=True,
                                    hi=1.0)
    gravity_m_s2: float = param(9.81, 'm/s^2', 'gravitational acceleration (planar: along -y '
                                'of the plane; urdf: along -z of the base frame)', lo=0.0)
    plant: PlantConfig = section(PlantConfig, 'the plant engine')
    master: ArmConfig = section(ArmConfig, 'master arm (Table 1)')
    slave: ArmConfig = section(_slave_arm, 'slave arm (Table 1)')
    operator: OperatorConfig = section(OperatorConfig, 'operator force on the master')
    environment: EnvironmentConfig = section(EnvironmentConfig, 'environment force on the slave')
    delay: DelayConfig = section(DelayConfig, 'communication delays')
    controller: ControllerConfig = section(ControllerConfig, 'control law and gains')
    mapping: MappingConfig = section(MappingConfig, 'task-space laws: the device-to-robot map '
                                     'and the clutch')
    taskspace: TaskSpaceConfig = section(TaskSpaceConfig, 'task-space laws: orientation, '
                                         'posture and limits of the slave arm')
    metrics: MetricsConfig = section(MetricsConfig, 'metric settings')
    safety: SafetyConfig = section(SafetyConfig, 'limits, input validation, watchdog (the '
                                   'torque limit applies everywhere; the rest to the ROS graph)')
    graph: GraphConfig = section(GraphConfig, 'the ROS graph (ignored by the monolithic '
                                 'simulation)')
    base_dir: str = field(default='', metadata={'info': None, 'internal': True}, repr=False,
                          compare=False)

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.plant_dt_s))

    @property
    def substeps(self) -> int:
        return int(round(self.control_period_s / self.plant_dt_s))
