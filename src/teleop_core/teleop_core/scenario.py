"""Scenarios: every parameter of a run, with its unit, loadable from YAML and checked.

``paper`` (the default) is section 4 of the paper with the resolutions of REPRODUCTION.md.
A scenario file holds any subset of the keys below; what it leaves out keeps the default.
Unknown keys and invalid values raise :class:`ScenarioError` naming the key, the value and
what was expected. ``--set a.b=value`` overrides (value parsed as YAML) go through the same
checks.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .models.base import ArmModel
from .models.planar import ArmParams, PlanarArm
from .controllers import CONTROLLERS, Controller
from .delay import (ConstantDelay, DelayProfile, JitterDelay, ScaledDelay, SinusoidDelay,
                    TraceDelay)
from .errors import ScenarioError
from .forces import SpringDamper, Trapezoid
from .schema import from_dict, param, section, to_dict

__all__ = ['Scenario', 'load_scenario', 'apply_overrides', 'scenario_names', 'dump_scenario',
           'Setup', 'build', 'torque_limits', 'SCENARIO_DIR', 'joint_count', 'task_dim',
           'make_arm', 'plant_engine']

SCENARIO_DIR = Path(__file__).resolve().parent / 'scenarios'
PI = math.pi


MODELS = ('planar', 'urdf')
ENGINES = ('auto', 'builtin', 'pinocchio', 'mujoco')


@dataclass(frozen=True)
class ArmConfig:
    model: str = param('planar', '', 'planar: the point-mass chain of masses_kg and lengths_m '
                       '(the task space is its plane, 2-D); urdf: the serial arm of `urdf` '
                       '(task space 3-D, in its base frame)', choices=MODELS)
    masses_kg: tuple[float, ...] = param((4.0, 0.5), 'kg', 'model planar: point mass at the end '
                                         'of each link', lo=0.0, lo_open=True, min_length=1)
    lengths_m: tuple[float, ...] = param((1.0, 1.0), 'm', 'model planar: link lengths', lo=0.0,
                                         lo_open=True, min_length=1)
    urdf: str = param('', '', 'model urdf: a URDF file (relative to the scenario file) or a '
                      'robot of example-robot-data: panda, ur3, ur5, ur10, kinova, z1, xarm7, '
                      'two_dof, double_pendulum')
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
                        'mujoco (MuJoCo\'s integrator at plant_dt_s; urdf arms, contact); auto: '
                        'builtin for two planar arms, else pinocchio', choices=ENGINES)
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
    cls.__doc__ = 'The control law run on both sides and every law\'s gains.'
    return cls


ControllerConfig = _controller_config()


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
                      'wall clock and controllers answer the newest data', choices=('lockstep', 'realtime'))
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
    metrics: MetricsConfig = section(MetricsConfig, 'metric settings')
    safety: SafetyConfig = section(SafetyConfig, 'limits, input validation, watchdog (the '
                                   'torque limit applies everywhere; the rest to the ROS graph)')
    graph: GraphConfig = section(GraphConfig, 'the ROS graph (ignored by the monolithic simulation)')
    base_dir: str = field(default='', metadata={'info': None, 'internal': True}, repr=False,
                          compare=False)

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.plant_dt_s))

    @property
    def substeps(self) -> int:
        return int(round(self.control_period_s / self.plant_dt_s))


def _public(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k != 'base_dir'}


def scenario_names() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob('*.yaml'))


def _read_yaml(path: Path) -> Any:
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError('scenario', str(path), f'a readable file ({exc.strerror})') from None
    try:
        # libyaml's loader where PyYAML has it (the wheels do): the same result, 6x faster
        return yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        raise ScenarioError('scenario', str(path), f'valid YAML (parse error{where})') from None


def load_scenario(name_or_path: str | Path = 'paper', overrides: list[str] | None = None) -> Scenario:
    """A scenario by built-in name (``paper``, ...) or YAML path, then ``key=value`` overrides."""
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        p = SCENARIO_DIR / f'{name_or_path}.yaml'
        if not p.exists():
            raise ScenarioError('scenario', str(name_or_path),
                                'a YAML file or one of: ' + ', '.join(scenario_names()))
    elif not p.is_file():
        raise ScenarioError('scenario', str(name_or_path), 'an existing YAML file')
    data = _read_yaml(p)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError('scenario', str(p), 'a YAML mapping at the top level')
    data = _from_params_file(data, p)
    if 'base_dir' in data:
        raise ScenarioError('base_dir', data['base_dir'], 'no such key in a scenario file')
    scn = from_dict(Scenario, data)
    scn = dataclasses.replace(scn, base_dir=str(p.resolve().parent))
    if overrides:
        scn = apply_overrides(scn, overrides)
    validate(scn)
    return scn


#: parameters a ROS params file may hold besides the scenario's (ignored here)
_ROS_ONLY_PARAMS = ('use_sim_time',)


def scenario_from_yaml(text: str) -> Scenario:
    """A scenario from YAML text (one a bag or a node recorded: :func:`scenario_dict` dumped),
    read as :func:`load_scenario` reads a file."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'scenario.yaml'
        path.write_text(text)
        return load_scenario(path)


def _from_params_file(data: dict[str, Any], path: Path) -> dict[str, Any]:
    """A ROS 2 params file (``{node: {ros__parameters: {dotted.key: value}}}``, as
    teleop-params writes) read as the scenario mapping it configures; any other mapping as it
    is. The ``/**`` entry is used, else the only entry."""
    entries = {k: v for k, v in data.items()
               if isinstance(v, dict) and 'ros__parameters' in v}
    if not entries:
        return data
    if len(entries) != len(data):
        raise ScenarioError('scenario', str(path), 'a scenario file, or a params file whose '
                            'every entry has ros__parameters')
    entry = entries.get('/**') or (next(iter(entries.values())) if len(entries) == 1 else None)
    if entry is None:
        raise ScenarioError('scenario', str(path), "a params file with a '/**' entry or a "
                            'single node entry')
    flat = dict(entry['ros__parameters'] or {})
    base = flat.pop('scenario', None)
    out: dict[str, Any] = {}
    if base not in (None, '', 'paper'):
        out = _read_yaml(Path(base) if Path(base).suffix else SCENARIO_DIR / f'{base}.yaml') or {}
    for key, value in flat.items():
        if key in _ROS_ONLY_PARAMS:
            continue
        if key in ('controller.master', 'controller.slave') and isinstance(value, str):
            value = yaml.safe_load(value) or {}
        cur = out
        parts = key.split('.')
        for part in parts[:-1]:
            cur = cur.setdefault(part, {})
        cur[parts[-1]] = value
    return out


def _nested(key: str, value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    cur = out
    parts = key.split('.')
    for part in parts[:-1]:
        cur[part] = {}
        cur = cur[part]
    cur[parts[-1]] = value
    return out


def _numeric(value: Any) -> Any:
    """YAML 1.1 reads 1e9 as a string; on the command line it means the number."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if isinstance(value, list):
        return [_numeric(v) for v in value]
    return value


def apply_overrides(scn: Scenario, overrides: list[str]) -> Scenario:
    """Apply ``dotted.key=value`` strings (value parsed as YAML, e.g. ``[1, 2]`` or ``0.5``)."""
    for item in overrides:
        if '=' not in item:
            raise ScenarioError('--set', item, 'key=value')
        key, raw = item.split('=', 1)
        key = key.strip()
        if not key or any(not part for part in key.split('.')) or key == 'base_dir':
            raise ScenarioError('--set', item, 'a dotted key such as delay.forward.offset_s')
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            raise ScenarioError(key, raw, 'a YAML value') from None
        value = _numeric(value)
        scn = from_dict(Scenario, _nested(key, value), base=scn)
    validate(scn)
    return scn


def _check_len(key: str, value: tuple[float, ...], n: int, allow_one: bool = False,
               allow_empty: bool = False) -> None:
    ok = len(value) == n or (allow_one and len(value) == 1) or (allow_empty and not value)
    if not ok:
        raise ScenarioError(key, list(value), f'a list of {n} numbers (one per joint)')


def validate(scn: Scenario) -> None:
    """Checks that span several keys (joint counts, time grid, delay profiles)."""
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
    counts = {}
    for side in ('master', 'slave'):
        arm: ArmConfig = getattr(scn, side)
        if arm.model == 'planar':
            n = len(arm.masses_kg)
            _check_len(f'{side}.lengths_m', arm.lengths_m, n)
        else:
            n = make_arm(scn, side).n
        counts[side] = n
        for fname in ('viscous_friction', 'coulomb_friction'):
            _check_len(f'{side}.{fname}', getattr(arm, fname), n, allow_one=True)
        for fname in ('q0_rad', 'qd0_rad_s'):
            _check_len(f'{side}.{fname}', getattr(arm, fname), n)
        _check_len(f'{side}.torque_limit_nm', arm.torque_limit_nm, n, allow_empty=True)
    if counts['master'] != counts['slave']:
        key = 'slave.masses_kg' if scn.slave.model == 'planar' else 'slave.joints'
        shown = list(scn.slave.masses_kg) if scn.slave.model == 'planar' else list(
            make_arm(scn, 'slave').joint_names)
        raise ScenarioError(key, shown, f'as many joints as the master ({counts["master"]})')
    if scn.master.model != scn.slave.model:
        raise ScenarioError('slave.model', scn.slave.model, f"the master's kind of model "
                            f"({scn.master.model!r}): the two task spaces must match")
    dim = 2 if scn.master.model == 'planar' else 3
    for key, value in (('operator.rest_point_m', scn.operator.rest_point_m),
                       ('operator.force.amplitude_n', scn.operator.force.amplitude_n),
                       *((('operator.set_point_travel_m', scn.operator.set_point_travel_m),)
                         if scn.operator.set_point_travel_m else ()),
                       ('environment.rest_point_m', scn.environment.rest_point_m)):
        if len(value) != dim:
            raise ScenarioError(key, list(value), f'{dim} numbers (one per task axis of a '
                                f'{scn.master.model} arm)')
    engine = plant_engine(scn)
    w = scn.environment.wall
    if w.enabled:
        for key, value in (('environment.wall.point_m', w.point_m),
                           ('environment.wall.normal', w.normal)):
            if len(value) != dim:
                raise ScenarioError(key, list(value), f'{dim} numbers (one per task axis)')
        if not math.sqrt(sum(v * v for v in w.normal)) > 0.0:
            raise ScenarioError('environment.wall.normal', list(w.normal), 'a non-zero vector')
        # the arm's base (the task frame's origin) must lie on the free side of the plane
        if sum(p * v for p, v in zip(w.point_m, w.normal)) >= 0.0:
            raise ScenarioError('environment.wall.point_m', list(w.point_m),
                                'a wall in front of the slave arm\'s base (the base at the '
                                'origin lies behind this plane, inside the wall)')
    for side in ('master', 'slave'):
        mjcf = getattr(scn, side).mjcf
        if mjcf and engine != 'mujoco':
            raise ScenarioError(f'{side}.mjcf', mjcf, f'plant.engine mujoco (the engine is '
                                f'{engine})')
        if mjcf and not Path(engine_options(scn, side)['mjcf']).is_file():
            raise ScenarioError(f'{side}.mjcf', mjcf, 'an existing MJCF file')
    if engine == 'mujoco':
        for side in ('master', 'slave'):
            arm = make_arm(scn, side)
            if not arm.tip_is_link:
                raise ScenarioError(f'{side}.tip_frame', arm.tip, 'a link of the URDF for the '
                                    'mujoco engine (it measures the tip on a body)')
    n = counts['master']
    for side in ('master', 'slave'):
        gains = controller_gains(scn, side)
        for f in dataclasses.fields(gains):
            v = getattr(gains, f.name)
            if isinstance(v, tuple):
                _check_len(f'controller.{scn.controller.name}.{f.name}', v, n, allow_one=True)
    for direction in ('forward', 'backward'):
        make_profile(scn, direction)  # raises on an inconsistent profile


def controller_gains(scn: Scenario, side: str) -> Any:
    """Gains of the selected law for one side, with that side's overrides applied."""
    name = scn.controller.name
    base = getattr(scn.controller, name)
    overrides = getattr(scn.controller, side)
    return from_dict(type(base), overrides, f'controller.{side}', base=base)


def make_profile(scn: Scenario, direction: str) -> DelayProfile:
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


def scenario_dict(scn: Scenario) -> dict[str, Any]:
    """The fully resolved scenario as a plain dict (trace paths made absolute)."""
    d = _public(to_dict(scn))
    for direction in ('forward', 'backward'):
        tf = d['delay'][direction]['trace_file']
        if tf and not Path(tf).is_absolute() and scn.base_dir:
            d['delay'][direction]['trace_file'] = str((Path(scn.base_dir) / tf).resolve())
    return d


def dump_scenario(scn: Scenario, path: str | Path) -> None:
    """Write the resolved scenario, loadable again with :func:`load_scenario`."""
    Path(path).write_text(yaml.safe_dump(scenario_dict(scn), sort_keys=False))


@dataclass
class Setup:
    """The core objects a scenario describes: what the simulation and the nodes are made of."""

    scenario: Scenario
    master_arm: ArmModel
    slave_arm: ArmModel
    master_controller: Controller
    slave_controller: Controller
    forward_delay: DelayProfile
    backward_delay: DelayProfile
    operator: SpringDamper
    environment: SpringDamper


def plant_engine(scn: Scenario) -> str:
    """The engine that integrates the arms (``plant.engine``, with ``auto`` resolved)."""
    engine, model = scn.plant.engine, scn.master.model
    if engine == 'auto':
        return 'builtin' if model == 'planar' else 'pinocchio'
    if engine == 'builtin' and model != 'planar':
        raise ScenarioError('plant.engine', engine, 'pinocchio or mujoco for urdf arms (builtin '
                            'integrates planar arms only)')
    if engine in ('pinocchio', 'mujoco') and model != 'urdf':
        raise ScenarioError('plant.engine', engine, f'builtin for planar arms ({engine} '
                            'integrates urdf arms)')
    return engine


def joint_count(scn: Scenario) -> int:
    """Controlled joints per side (a URDF arm's from its model)."""
    a = scn.master
    return len(a.masses_kg) if a.model == 'planar' else make_arm(scn, 'master').n


def task_dim(scn: Scenario) -> int:
    """Task-space axes: 2 for planar arms (their plane), 3 for URDF arms (the base frame)."""
    return 2 if scn.master.model == 'planar' else 3


def engine_options(scn: Scenario, side: str) -> dict[str, Any]:
    """Options of the engine of one side (the environment MuJoCo models for the slave)."""
    engine = plant_engine(scn)
    if engine == 'pinocchio':
        return {'q0': np.array(getattr(scn, side).q0_rad, dtype=np.float64),
                'joint_limits': scn.plant.joint_limits}
    if engine != 'mujoco':
        return {}
    mj = scn.plant.mujoco
    w = scn.environment.wall
    wall = w if (side == 'slave' and w.enabled) else None
    mjcf = getattr(scn, side).mjcf
    if mjcf and not Path(mjcf).expanduser().is_absolute() and scn.base_dir:
        mjcf = str(Path(scn.base_dir) / mjcf)
    return {'integrator': mj.integrator, 'wall': wall, 'mjcf': mjcf, 'solimp': mj.solimp,
            'tip_radius_m': mj.tip_radius_m}


def per_joint(value: tuple[float, ...], n: int) -> tuple[float, ...]:
    return tuple(value) * n if len(value) == 1 and n != 1 else tuple(value)


_URDF_KEYS = {'urdf': 'urdf', 'robot': 'urdf', 'joint': 'joints', 'joints': 'joints',
              'tip frame': 'tip_frame', 'locked joint': 'locked_joints',
              'viscous': 'viscous_friction', 'coulomb': 'coulomb_friction'}


@functools.lru_cache(maxsize=32)
def _load_urdf(path: str, joints: tuple[str, ...], tip: str, locked: tuple[tuple[str, float], ...],
               viscous: tuple[float, ...], coulomb: tuple[float, ...], gravity: float) -> ArmModel:
    from .models.urdf import UrdfArm
    return UrdfArm(path, joints, tip, dict(locked), viscous, coulomb, gravity=gravity)


def make_arm(scn: Scenario, side: str) -> ArmModel:
    """The arm model of one side (URDF models are loaded once per process and shared)."""
    a: ArmConfig = getattr(scn, side)
    if a.model == 'planar':
        n = len(a.masses_kg)
        return PlanarArm(ArmParams(a.masses_kg, a.lengths_m, per_joint(a.viscous_friction, n),
                                   per_joint(a.coulomb_friction, n), scn.gravity_m_s2))
    if not a.urdf:
        raise ScenarioError(f'{side}.urdf', a.urdf, 'a URDF path or a robot name (model urdf)')
    from .models.urdf import ROBOTS, UrdfError
    path = a.urdf
    looks_like_path = Path(path).suffix.lower() in ('.urdf', '.xml') or '/' in path
    if (path not in ROBOTS and looks_like_path and not Path(path).expanduser().is_absolute()
            and scn.base_dir):
        path = str(Path(scn.base_dir) / path)
    if len(a.locked_joints) != len(a.locked_positions):
        raise ScenarioError(f'{side}.locked_positions', list(a.locked_positions),
                            f'one position per locked joint ({len(a.locked_joints)})')
    try:  # the arm checks the friction lists (one value, or one per joint)
        return _load_urdf(path, tuple(a.joints), a.tip_frame,
                          tuple(zip(a.locked_joints, a.locked_positions)),
                          tuple(a.viscous_friction), tuple(a.coulomb_friction), scn.gravity_m_s2)
    except UrdfError as exc:
        key = _URDF_KEYS.get(exc.what, 'urdf')
        raise ScenarioError(f'{side}.{key}', exc.value, exc.expected) from None


def make_side_controller(scn: Scenario, side: str, arm: ArmModel) -> Controller:
    a: ArmConfig = getattr(scn, side)
    cls = CONTROLLERS[scn.controller.name]
    return cls(arm, controller_gains(scn, side), control_period_s=scn.control_period_s,
               torque_limit_nm=torque_limits(scn, side))


def torque_limits(scn: Scenario, side: str) -> tuple[float, ...]:
    """Per-joint torque limits of one side [N m]: the scenario's, else the model's (a URDF's
    effort limits), else the safety default (also for joints the URDF leaves unlimited)."""
    a: ArmConfig = getattr(scn, side)
    if a.torque_limit_nm:
        return tuple(a.torque_limit_nm)
    if a.model == 'planar':
        return (scn.safety.torque_limit_nm,) * len(a.masses_kg)
    effort = make_arm(scn, side).limits.effort
    return tuple(float(e) if math.isfinite(e) else scn.safety.torque_limit_nm for e in effort)


def build(scn: Scenario) -> Setup:
    validate(scn)
    m_arm, s_arm = make_arm(scn, 'master'), make_arm(scn, 'slave')
    f = scn.operator.force
    # a moving set point x_m0 + s(t) travel adds -k_h s(t) travel to F_h: it is carried as
    # part of the trapezoid (same envelope), so every engine and kernel sees it unchanged
    amp = np.asarray(f.amplitude_n, dtype=np.float64)
    if scn.operator.set_point_travel_m:
        amp = amp - scn.operator.stiffness_n_per_m * np.asarray(scn.operator.set_point_travel_m)
    op = SpringDamper(scn.operator.damping_n_s_per_m, scn.operator.stiffness_n_per_m,
                      scn.operator.rest_point_m,
                      Trapezoid(amp, f.t_rise_start_s, f.t_rise_end_s,
                                f.t_fall_start_s, f.t_fall_end_s))
    w = scn.environment.wall
    # the builtin and pinocchio engines model the wall as a unilateral spring-damper; MuJoCo
    # as its own contact (engine_options)
    wall = ((w.stiffness_n_per_m, w.damping_n_s_per_m, w.point_m, w.normal)
            if w.enabled and plant_engine(scn) != 'mujoco' else None)
    env = SpringDamper(scn.environment.damping_n_s_per_m, scn.environment.stiffness_n_per_m,
                       scn.environment.rest_point_m, wall=wall)
    return Setup(scn, m_arm, s_arm, make_side_controller(scn, 'master', m_arm),
                 make_side_controller(scn, 'slave', s_arm), make_profile(scn, 'forward'),
                 make_profile(scn, 'backward'), op, env)
