"""Monolithic simulation of the delayed bilateral teleoperator, with the ROS graph's semantics.

Time grid: the plant integrates both arms with RK4 at ``plant_dt_s``; every ``control_period_s``
(a whole multiple) the plant's state is sampled, the forces are measured, each side's
controller gets the remote state the delay line delivers, and its torque is held (zero-order
hold) until the next sample. Operator and environment forces act continuously inside the RK4
stages; the controllers see them sampled.

Two paths compute exactly the same thing from the same compiled kernels:

* :class:`Plant` + :class:`~teleop_core.controllers.Controller` +
  :class:`~teleop_core.delay.DelayLine`, stepped one control period at a time: what the ROS
  nodes do (:func:`simulate_stepwise`);
* :func:`simulate`, the same loop fused into one compiled kernel (about 100x faster:
  :func:`teleop_core.kernels.k_run`), with the delay lines' choices computed up front by
  :func:`~teleop_core.delay.visible_indices`.

Both go through one control period in the same order (the steps of :mod:`teleop_core.kernels`;
the objects' loop is :func:`_run_objects`, for the delay lines and for the choices computed up
front alike).

A test proves the two agree to the last bit on the paper scenario.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from . import kernels
from .controllers import compiled
from .controllers._dispatch import laws
from .controllers.base import AUX_EXTRA
from .engines import make_engine
from .kernels import Grid, Trace, k_finite, k_run
from .delay import DelayLine, visible_indices
from .errors import ScenarioError, SimulationDiverged
from .scenario import Scenario, Setup, build, engine_options, plant_engine

__all__ = ['Plant', 'SimResult', 'simulate', 'simulate_stepwise', 'delay_indices']

Arr = npt.NDArray[np.float64]
Progress = Callable[[float, float], None]


def _engine(name: str, setup: Setup, side: str, dt: float) -> Any:
    """The engine of one side; a model it cannot load is a named error."""
    scn = setup.scenario
    arm = setup.master_arm if side == 'master' else setup.slave_arm
    spring = setup.operator if side == 'master' else setup.environment
    options = engine_options(scn, side)
    try:
        return make_engine(name, arm, spring, dt, **options)
    except (ValueError, TypeError) as exc:
        key = f'{side}.mjcf' if options.get('mjcf') else 'plant.engine'
        value = options.get('mjcf') or name
        raise ScenarioError(key, value, f'a model the {name} engine can load ({exc})') from None


class Plant:
    """Both arms with their force models, stepped one control period at a time (plant_sim and
    the stepped simulation), each by the scenario's engine (``plant.engine``)."""

    def __init__(self, setup: Setup) -> None:
        scn = setup.scenario
        self.setup = setup
        self.dt, self.sub = scn.plant_dt_s, scn.substeps
        self.tc = scn.control_period_s
        self.qm = np.array(scn.master.q0_rad, dtype=np.float64)
        self.qdm = np.array(scn.master.qd0_rad_s, dtype=np.float64)
        self.qs = np.array(scn.slave.q0_rad, dtype=np.float64)
        self.qds = np.array(scn.slave.qd0_rad_s, dtype=np.float64)
        self.k = 0
        names = {side: setup.side(side).engine or plant_engine(scn, side)
                 for side in ('master', 'slave')}
        #: the engine of the slave (both sides' unless a task-space pair's differ)
        self.engine_name = names['slave']
        self.engine_names = names
        self.master = _engine(names['master'], setup, 'master', self.dt)
        self.slave = _engine(names['slave'], setup, 'slave', self.dt)
        self.master.reset(self.qm, self.qdm)
        self.slave.reset(self.qs, self.qds)
        self._zero = np.zeros(setup.environment.x0.shape)
        self._force_first = -1
        self._force_block = np.zeros((0, setup.environment.x0.shape[0]))

    @property
    def t(self) -> float:
        return self.k * self.tc

    def forces(self) -> tuple[Arr, Arr]:
        """Operator force on the master and environment force on the slave now, one component
        per task axis each [N]."""
        # the same time expression as the fused kernel's force grid, to the bit
        f_h = self.master.tip_force(self.qm, self.qdm, self._operator_force(2 * self.k * self.sub))
        f_e = self.slave.tip_force(self.qs, self.qds, self._zero)
        return f_h, f_e

    #: half plant steps of operator force computed at a time (:meth:`_operator_force`)
    FORCE_BLOCK = 4096

    def _operator_force(self, i: int) -> Arr:
        """The operator's force [N] at half plant step ``i`` (t = i dt / 2): the fused
        kernel's grid, to the bit, computed a block of ``FORCE_BLOCK`` at a time (an endless
        run keeps one block)."""
        first = i - i % self.FORCE_BLOCK
        if first != self._force_first:
            times = (first + np.arange(self.FORCE_BLOCK + 1)) * 0.5 * self.dt
            self._force_block = self.setup.operator.external_force(times)
            self._force_first = first
        return self._force_block[i - first]

    def warm_up(self) -> None:
        """Load the compiled integrator (see :meth:`Controller.warm_up`); the state stays."""
        saved = (self.qm.copy(), self.qdm.copy(), self.qs.copy(), self.qds.copy(), self.k)
        try:
            self.forces()
            self.advance(np.zeros_like(self.qm), np.zeros_like(self.qs))
        finally:
            self.qm[:], self.qdm[:], self.qs[:], self.qds[:] = saved[:4]
            self.k = saved[4]
            self.master.reset(self.qm, self.qdm)
            self.slave.reset(self.qs, self.qds)

    def advance(self, tau_m: Arr, tau_s: Arr,
                sides: tuple[str, ...] = ('master', 'slave')) -> None:
        """Hold the torques [N m] for one control period (``sub`` plant steps). ``sides``:
        the arms integrated (the two are independent: a plant of one side leaves the other
        where it is)."""
        zero = self._zero
        tm = np.asarray(tau_m, dtype=np.float64)
        ts = np.asarray(tau_s, dtype=np.float64)
        if 'master' in sides:
            i0 = 2 * self.k * self.sub
            force = self._operator_force
            for j in range(self.sub):
                i = i0 + 2 * j
                self.master.step(self.qm, self.qdm, tm, force(i), force(i + 1), force(i + 2))
        if 'slave' in sides:
            for _ in range(self.sub):
                self.slave.step(self.qs, self.qds, ts, zero, zero, zero)
        self.k += 1


@dataclass
class SimResult:
    """Time series of a run, one row per control instant t_k = k T_c (k = 0 .. K)."""

    scenario: Scenario
    controller: str
    t: Arr
    q_m: Arr
    qd_m: Arr
    tau_m: Arr
    q_s: Arr
    qd_s: Arr
    tau_s: Arr
    f_h: Arr
    f_e: Arr
    d_m: Arr          # requested forward delay d_m(t_k) [s]
    d_s: Arr          # requested backward delay d_s(t_k) [s]
    idx_f: npt.NDArray[np.int64]  # master sample seen by the slave at t_k (-1: initial)
    idx_b: npt.NDArray[np.int64]  # slave sample seen by the master at t_k
    norms: Arr        # |W_m|, |w_m|, |W_s|, |w_s|
    saturations: tuple[int, int] = (0, 0)
    wall_time_s: float = 0.0
    estimate_labels: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)
    #: per row: the port torque (n) [N m], then the observer's energy after the passivity
    #: controller [J], the energy it dissipated in the period [J], 1 if violated (see
    #: controllers.base); None for a result read back without them
    aux_m: Arr | None = None
    aux_s: Arr | None = None
    #: the payloads sent (row 0: the initial one, row j + 1: sent at step j)
    payload_m: Arr | None = None
    payload_s: Arr | None = None

    @property
    def applied_forward(self) -> Arr:
        """Age of the master sample the slave used, t_k - stamp [s] (the delay applied)."""
        return self.t - self.t[np.maximum(self.idx_f, 0)]

    @property
    def applied_backward(self) -> Arr:
        return self.t - self.t[np.maximum(self.idx_b, 0)]


def control_steps(scn: Scenario) -> int:
    """Control periods in the scenario's duration (a simulation needs a finite one)."""
    if not math.isfinite(scn.duration_s):
        raise ScenarioError('duration_s', scn.duration_s, 'a finite number for a simulation '
                            '(.inf is for a real-time graph, run until stopped)')
    return int(round(scn.duration_s / scn.control_period_s))


def delay_indices(scn: Scenario, setup: Setup, t: Arr) -> tuple[Any, Any]:
    """Which payload each side sees at each step: a computed payload (``lag`` 1) leaves one
    control period after the state it answers."""
    d, pk = scn.delay, scn.delay.packet
    kw = dict(semantics=d.semantics, loss_probability=pk.loss_probability,
              ordering=pk.ordering)
    tc = scn.control_period_s
    lag_m, lag_s = setup.master_controller.lag, setup.slave_controller.lag
    idx_f = visible_indices(setup.forward_delay, t + lag_m * tc if lag_m else t, t,
                            seed=pk.seed, **kw)
    idx_b = visible_indices(setup.backward_delay, t + lag_s * tc if lag_s else t, t,
                            seed=pk.seed + 1, **kw)
    return idx_f, idx_b


def _alloc(setup: Setup, K: int) -> dict[str, Arr]:
    rows = K + 1
    rec: dict[str, Arr] = {}
    rec['norms'] = np.full((rows, 4), np.nan)
    for side, r, f in (('master', 'm', 'f_h'), ('slave', 's', 'f_e')):
        c, arm = setup.side(side).controller, setup.side(side).arm
        for k in ('q_', 'qd_', 'tau_'):
            rec[k + r] = np.full((rows, arm.n), np.nan)
        rec[f] = np.full((rows, arm.task_dim), np.nan)
        rec['aux_' + r] = np.full((rows, c.aux.size), np.nan)
        pay = np.full((rows + 1, c.initial_payload(np.zeros(arm.n), np.zeros(arm.n)).size),
                      np.nan)
        cfg = getattr(setup.scenario, side)
        pay[0] = c.initial_payload(cfg.q0_rad, cfg.qd0_rad_s)
        rec['payload_' + r] = pay
        if setup.task_space:  # the tips in the slave's base frame (the master's mapped)
            rec['x_' + r] = np.full((rows, arm.task_dim), np.nan)
    return rec


def _result(setup: Setup, t: Arr, rec: dict[str, Arr], idx_f: Any, idx_b: Any,
            saturations: tuple[int, int], wall: float, extra: dict[str, Any]) -> SimResult:
    scn = setup.scenario
    return SimResult(scn, scn.controller.name, t, rec['q_m'], rec['qd_m'], rec['tau_m'],
                     rec['q_s'], rec['qd_s'], rec['tau_s'], rec['f_h'], rec['f_e'],
                     setup.forward_delay(t), setup.backward_delay(t), idx_f, idx_b,
                     rec['norms'], saturations, wall, setup.master_controller.estimate_labels,
                     extra, rec['aux_m'], rec['aux_s'], rec['payload_m'], rec['payload_s'])


def _diverged(res_rec: dict[str, Arr], k: int, tc: float) -> SimulationDiverged:
    state = {name: res_rec[name][min(k, len(res_rec[name]) - 1)].tolist()
             for name in ('q_m', 'qd_m', 'q_s', 'qd_s', 'tau_m', 'tau_s')}
    return SimulationDiverged(k * tc, state)


def simulate(scn: Scenario, progress: Progress | None = None, chunk_s: float = 1.0) -> SimResult:
    """Run a scenario: planar arms on the builtin engine with the fused kernel, other engines
    through :func:`simulate_stepwise`. ``progress(t_done, t_total)`` is called per chunk.

    Raises :class:`SimulationDiverged` at the first non-finite state or torque.
    """
    setup = build(scn)
    if plant_engine(scn) != 'builtin' or not _fused(setup):
        return _simulate_engines(setup, progress, chunk_s)
    return _simulate_fused(setup, progress, chunk_s)


def _traces(rec: dict[str, Arr], sat: npt.NDArray[np.int64]) -> tuple[Trace, Trace]:
    """Both sides' records as the kernels take them (views of ``rec`` and ``sat``)."""
    norms = rec['norms']
    return (Trace(rec['q_m'], rec['qd_m'], rec['tau_m'], rec['f_h'], rec['aux_m'],
                  rec['payload_m'], norms[:, :2], sat[:1]),
            Trace(rec['q_s'], rec['qd_s'], rec['tau_s'], rec['f_e'], rec['aux_s'],
                  rec['payload_s'], norms[:, 2:], sat[1:]))


def _simulate_fused(setup: Setup, progress: Progress | None, chunk_s: float) -> SimResult:
    """:func:`simulate` of a law the fused kernels dispatch to, on the builtin engine."""
    scn = setup.scenario
    tc, sub = scn.control_period_s, scn.substeps
    K = control_steps(scn)
    t = np.arange(K + 1) * tc
    idx_f, idx_b = delay_indices(scn, setup, t)
    rec = _alloc(setup, K)
    sat = np.zeros(2, dtype=np.int64)
    # the operator's force at every plant step and half step of the run (the numbers a chunk
    # of its own computed: the same grid times), computed once; none on the slave (one row)
    fh = setup.operator.external_force(np.arange(2 * (K + 1) * sub + 1) * 0.5 * scn.plant_dt_s)
    no_force = np.zeros((1, fh.shape[1]))
    trace_m, trace_s = _traces(rec, sat)
    m = kernels.side(setup.master_arm, setup.operator, setup.master_controller,
                     scn.master.q0_rad, scn.master.qd0_rad_s, fh, idx_b, trace_m)
    s = kernels.side(setup.slave_arm, setup.environment, setup.slave_controller,
                     scn.slave.q0_rad, scn.slave.qd0_rad_s, no_force, idx_f, trace_s)
    grid = Grid(scn.plant_dt_s, sub)
    fused_laws = laws()
    per_chunk = max(1, int(round(chunk_s / tc)))

    def run_chunk(m: kernels.Side, s: kernels.Side, k0: int, k1: int, k_last: int) -> int:
        rows = slice(2 * k0 * sub, 2 * k1 * sub + 1)
        return int(k_run(fused_laws, m._replace(fext=m.fext[rows]), s, grid, k0, k1, k_last,
                         True))

    # compile (or load from cache) on scratch copies, so the timing below is the run alone
    start = time.perf_counter()
    copies = _traces({k: v.copy() for k, v in rec.items()}, sat.copy())
    run_chunk(kernels.scratch(m, copies[0]), kernels.scratch(s, copies[1]), 0, 1, 0)
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    k0, reported = 0, -1
    while k0 <= K:
        k1 = min(k0 + per_chunk, K + 1)
        bad = run_chunk(m, s, k0, k1, K)
        if bad >= 0:
            raise _diverged(rec, bad, tc)
        if progress is not None and min(k1, K) > reported:
            reported = min(k1, K)
            progress(reported * tc, K * tc)
        k0 = k1
    wall = time.perf_counter() - start
    return _result(setup, t, rec, idx_f, idx_b, (int(sat[0]), int(sat[1])), wall,
                   {'compile_s': compile_s})


def _fused(setup: Setup) -> bool:
    """Whether the fused kernel runs the setup's law (one with a ``kind``; a plug-in's law
    runs in the Python loop of :func:`_simulate_engines`, on every engine)."""
    return compiled(setup.master_controller) and compiled(setup.slave_controller)


class _Precomputed:
    """The channel of :func:`_simulate_engines`: the delay lines' choices computed up front
    (:func:`delay_indices`, as for the fused kernel); a side sees the other's payload row."""

    def __init__(self, setup: Setup, t: Arr, rec: dict[str, Arr]) -> None:
        self.idx_f, self.idx_b = delay_indices(setup.scenario, setup, t)
        self.rec = rec

    def send(self, side: str, k: int, t: float, payload: Arr) -> None:
        pass  # the payload is in its row already

    def deliver(self, side: str, k: int, t: float) -> Arr:
        if side == 'master':
            return self.rec['payload_s'][self.idx_b[k] + 1]
        return self.rec['payload_m'][self.idx_f[k] + 1]


class _Lines:
    """The channel of :func:`simulate_stepwise`: one :class:`DelayLine` each way, as the
    relay nodes run them; the payloads seen are recorded in ``idx_f``, ``idx_b``."""

    def __init__(self, setup: Setup, t: Arr, rec: dict[str, Arr]) -> None:
        scn = setup.scenario
        d, pk = scn.delay, scn.delay.packet
        kw = dict(semantics=d.semantics, period_s=scn.control_period_s,
                  loss_probability=pk.loss_probability, ordering=pk.ordering)
        # a line carries (payload, sent step); it starts with the initial payload
        self.fwd = DelayLine(setup.forward_delay, (rec['payload_m'][0], -1), seed=pk.seed, **kw)
        self.bwd = DelayLine(setup.backward_delay, (rec['payload_s'][0], -1), seed=pk.seed + 1,
                             **kw)
        self.idx_f = np.empty(len(t), dtype=np.int64)
        self.idx_b = np.empty(len(t), dtype=np.int64)

    def send(self, side: str, k: int, t: float, payload: Arr) -> None:
        (self.fwd if side == 'master' else self.bwd).push(t, (payload, k))

    def deliver(self, side: str, k: int, t: float) -> Arr:
        line, idx = (self.bwd, self.idx_b) if side == 'master' else (self.fwd, self.idx_f)
        _, (payload, idx[k]) = line.visible(t)
        return payload


def _run_objects(setup: Setup, K: int, channel: type[_Precomputed] | type[_Lines],
                 progress: Progress | None, chunk_s: float) -> SimResult:
    """K control periods of the node objects (:class:`Plant`, the controllers, ``channel``),
    in the fused kernel's order (:mod:`teleop_core.kernels`, steps 1-5)."""
    scn = setup.scenario
    tc = scn.control_period_s
    t = np.arange(K + 1) * tc
    rec = _alloc(setup, K)
    ch = channel(setup, t, rec)
    plant = Plant(setup)
    sides = (('master', setup.master_controller, plant.qm, plant.qdm, '_m'),
             ('slave', setup.slave_controller, plant.qs, plant.qds, '_s'))
    per_chunk = max(1, int(round(chunk_s / tc)))
    task = setup.task_space
    start = time.perf_counter()
    for k in range(K + 1):
        tk = t[k]
        # 1. the state and the tip forces
        forces = plant.forces()
        for (_, c, q, qd, r), f, name in zip(sides, forces, ('f_h', 'f_e')):
            rec['q' + r][k], rec['qd' + r][k], rec[name][k] = q, qd, f
        rec['norms'][k] = (*sides[0][1].estimate_norms(), *sides[1][1].estimate_norms())
        # 2. a measured payload goes out before the laws run, 4. a computed one after (one
        # control period later: the controller's compute cycle); 3. the laws
        for (side, c, q, qd, r), f in zip(sides, forces):
            if not c.lag:
                rec['payload' + r][k + 1] = pay = c.emit(q, qd, f)
                ch.send(side, k, tk, pay)
        taus = []
        for (side, c, q, qd, r), f in zip(sides, forces):
            taus.append(c.step(q, qd, ch.deliver(side, k, tk), f))
            rec['aux' + r][k] = c.aux
            if task:
                rec['x' + r][k] = c.port.x
        for (side, c, q, qd, r), f in zip(sides, forces):
            if c.lag:
                rec['payload' + r][k + 1] = pay = c.emit(q, qd, f)
                ch.send(side, k, tk + c.lag * tc, pay)
        # 5. the torques, held over the plant steps
        rec['tau_m'][k], rec['tau_s'][k] = taus
        if not k_finite(*taus):
            raise _diverged(rec, k, tc)
        if progress is not None and k > 0 and (k % per_chunk == 0 or k == K):
            progress(k * tc, K * tc)
        if k == K:
            break
        plant.advance(*taus)
        if not k_finite(plant.qm, plant.qdm, plant.qs, plant.qds):
            raise SimulationDiverged((k + 1) * tc, {'q_m': plant.qm.tolist(),
                                                    'q_s': plant.qs.tolist()})
    wall = time.perf_counter() - start
    cm, cs = setup.master_controller, setup.slave_controller
    extra: dict[str, Any] = {'engine': plant.engine_name}
    if task:
        extra.update(x_m=rec['x_m'], x_s=rec['x_s'], engines=plant.engine_names)
    return _result(setup, t, rec, ch.idx_f, ch.idx_b, (cm.saturations, cs.saturations), wall,
                   extra)


def _simulate_engines(setup: Setup, progress: Progress | None, chunk_s: float) -> SimResult:
    """The monolithic run on an engine other than builtin, or of a law the fused kernel does
    not dispatch to (a plug-in's): the node objects in a Python loop, with the delay lines'
    choices computed up front (as the fused kernel does). Equal to :func:`simulate_stepwise`
    (a test)."""
    return _run_objects(setup, control_steps(setup.scenario), _Precomputed, progress, chunk_s)


def simulate_stepwise(scn: Scenario, steps: int | None = None,
                      progress: Progress | None = None, chunk_s: float = 1.0) -> SimResult:
    """The same run, stepped through the objects the ROS nodes use, the delays through delay
    lines as the relays run them: the reference for the builtin engine (slower than the
    fused kernel), the simulation for the others."""
    K = control_steps(scn) if steps is None else steps
    return _run_objects(build(scn), K, _Lines, progress, chunk_s)
