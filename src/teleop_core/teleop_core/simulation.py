"""Monolithic simulation of the delayed bilateral teleoperator, with the ROS graph's semantics.

Time grid: the plant integrates both arms with RK4 at ``plant_dt_s``; every ``control_period_s``
(a whole multiple) the plant's state is sampled, the forces are measured, each side's
controller gets the remote state the delay line delivers, and its torque is held (zero-order
hold) until the next sample. Operator and environment forces act continuously inside the RK4
stages; the controllers see them sampled.

Two paths compute exactly the same thing from the same compiled kernels:

* :class:`Plant` + :class:`~teleop_core.controllers.Controller` + :class:`~teleop_core.delay.DelayLine`,
  stepped one control period at a time: what the ROS nodes do (:func:`simulate_stepwise`);
* :func:`simulate`, the same loop fused into one compiled kernel (about 100x faster), with the
  delay lines' choices computed up front by :func:`~teleop_core.delay.visible_indices`.

A test proves the two agree to the last bit on the paper scenario.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import numpy.typing as npt
from numba import njit

from .controllers import _dispatch
from .controllers.base import AUX_EXTRA, NEEDS_GRAVITY, NEEDS_REGRESSOR
from .engines import make_engine
from .engines.builtin import _k_force_jtf, _k_rk4_arm
from .models.planar import _k_gravity, _k_gravity_regressor
from .delay import DelayLine, visible_indices
from .errors import ScenarioError, SimulationDiverged
from .scenario import Scenario, Setup, build, engine_options, plant_engine

__all__ = ['Plant', 'SimResult', 'simulate', 'simulate_stepwise']

Arr = npt.NDArray[np.float64]
Progress = Callable[[float, float], None]


@njit(cache=True)
def _k_finite(*arrays):
    """Every value of these 1-D arrays finite (read in place, without a branch per value:
    x * 0 is 0 for a finite x and NaN for an infinite or NaN one)."""
    acc = 0.0
    for arr in arrays:
        for i in range(arr.shape[0]):
            acc += arr[i] * 0.0
    return acc == 0.0


@njit(cache=True, inline='always')
def _k_law_inputs(needs, masses, lengths, g, q, no_grav, no_reg):
    """What the planar model gives a law besides J^T F (:func:`_k_force_jtf`): G(q) and Y(q)
    where the law needs them."""
    grav = _k_gravity(masses, lengths, g, q) if needs & NEEDS_GRAVITY else no_grav
    reg = _k_gravity_regressor(q) if needs & NEEDS_REGRESSOR else no_reg
    return grav, reg


@njit(cache=True, error_model='numpy')
def _k_run(arm_m, arm_s, g, op, env, fh, ctrl_m, ctrl_s, dt, sub, tc, idx_f, idx_b,
           state, rec, k0, k1, k_last, full):
    """Control steps k0 .. k1-1 (and the final record at k_last). Returns -1, or the control
    step at which a value stopped being finite.

    ``full``: every record row by row. Otherwise (a batch's summaries) only positions,
    torques and payloads are kept per step; the velocities, forces and ``aux`` rows are
    written to row 0 and the estimates' norms are not computed. What is computed is the same
    either way.

    Payload rows (``r_pay_*``, K + 2 of them): row 0 the initial payload, row j + 1 the one
    sent at step j; the side at step k reads the other's row ``idx[k] + 1``. A measured
    payload (lag 0) is written before either law runs, a computed one (lag 1) after.
    """
    m_mass, m_len, m_visc, m_coul = arm_m
    s_mass, s_len, s_visc, s_coul = arm_s
    bh, kh, x0h, wh = op
    be, ke, x0e, we = env
    kind_m, p_m, st_m, lim_m, needs_m, lag_m = ctrl_m
    kind_s, p_s, st_s, lim_s, needs_s, lag_s = ctrl_s
    qm, qdm, qs, qds = state
    (r_qm, r_qdm, r_taum, r_qs, r_qds, r_taus, r_fh, r_fe, r_norm, r_sat, r_pm, r_ps, r_am,
     r_as) = rec
    n = qm.shape[0]
    zero2 = np.zeros(2)
    norms = np.zeros(2)
    no_grav = np.zeros(n)
    no_reg = np.zeros((n, 0))
    tau_m = np.empty(n)
    tau_s = np.empty(n)
    jtf_m = np.empty(n)
    jtf_s = np.empty(n)
    for k in range(k0, k1):
        kr = k if full else 0  # the row of the records a batch does not keep
        r_qm[k] = qm
        r_qdm[kr] = qdm
        r_qs[k] = qs
        r_qds[kr] = qds
        i0 = (k - k0) * sub  # plant step index within this chunk
        f_h, f_e = r_fh[kr], r_fe[kr]  # written in place, with the laws' J^T F
        _k_force_jtf(m_len, qm, qdm, bh, kh, x0h, wh, fh[2 * i0], f_h, jtf_m)
        _k_force_jtf(s_len, qs, qds, be, ke, x0e, we, zero2, f_e, jtf_s)
        if full:
            _dispatch._k_estimate_norms(kind_m, p_m, st_m, n, norms)
            r_norm[k, 0] = norms[0]
            r_norm[k, 1] = norms[1]
            _dispatch._k_estimate_norms(kind_s, p_s, st_s, n, norms)
            r_norm[k, 2] = norms[0]
            r_norm[k, 3] = norms[1]
        grav_m, reg_m = _k_law_inputs(needs_m, m_mass, m_len, g, qm, no_grav, no_reg)
        grav_s, reg_s = _k_law_inputs(needs_s, s_mass, s_len, g, qs, no_grav, no_reg)
        if lag_m == 0:
            _dispatch._k_emit(kind_m, p_m, st_m, qm, qdm, jtf_m, r_pm[k + 1])
        if lag_s == 0:
            _dispatch._k_emit(kind_s, p_s, st_s, qs, qds, jtf_s, r_ps[k + 1])
        r_sat[0] += _dispatch._k_control(kind_m, p_m, st_m, qm, qdm, r_ps[idx_b[k] + 1],
                                         jtf_m, grav_m, reg_m, tc, lim_m, tau_m, r_am[kr])
        r_sat[1] += _dispatch._k_control(kind_s, p_s, st_s, qs, qds, r_pm[idx_f[k] + 1],
                                         jtf_s, grav_s, reg_s, tc, lim_s, tau_s, r_as[kr])
        if lag_m != 0:
            _dispatch._k_emit(kind_m, p_m, st_m, qm, qdm, jtf_m, r_pm[k + 1])
        if lag_s != 0:
            _dispatch._k_emit(kind_s, p_s, st_s, qs, qds, jtf_s, r_ps[k + 1])
        r_taum[k] = tau_m
        r_taus[k] = tau_s
        if not _k_finite(tau_m, tau_s):
            return k
        if k == k_last:
            break
        for j in range(sub):
            i = i0 + j
            _k_rk4_arm(m_mass, m_len, g, m_visc, m_coul, qm, qdm, tau_m, bh, kh, x0h, wh,
                       fh[2 * i], fh[2 * i + 1], fh[2 * i + 2], dt)
            _k_rk4_arm(s_mass, s_len, g, s_visc, s_coul, qs, qds, tau_s, be, ke, x0e, we,
                       zero2, zero2, zero2, dt)
        if not _k_finite(qm, qdm, qs, qds):
            return k + 1
    return -1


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
        name = plant_engine(scn)
        self.engine_name = name
        self.master = _engine(name, setup, 'master', self.dt)
        self.slave = _engine(name, setup, 'slave', self.dt)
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
        s = self.setup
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


def _delay_indices(scn: Scenario, setup: Setup, t: Arr) -> tuple[Any, Any]:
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
    n, dim = setup.master_arm.n, setup.master_arm.task_dim
    rows = K + 1
    names = ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s')
    rec = {k: np.full((rows, n), np.nan) for k in names}
    rec['f_h'] = np.full((rows, dim), np.nan)
    rec['f_e'] = np.full((rows, dim), np.nan)
    rec['norms'] = np.full((rows, 4), np.nan)
    for side, c in (('m', setup.master_controller), ('s', setup.slave_controller)):
        rec['aux_' + side] = np.full((rows, n + AUX_EXTRA), np.nan)
        pay = np.full((rows + 1, c.payload_width(n)), np.nan)
        arm = getattr(setup.scenario, 'master' if side == 'm' else 'slave')
        pay[0] = c.initial_payload(arm.q0_rad, arm.qd0_rad_s)
        rec['payload_' + side] = pay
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
    if plant_engine(scn) != 'builtin' or not _fused(scn):
        return _simulate_engines(scn, progress, chunk_s)
    setup = build(scn)
    tc, sub = scn.control_period_s, scn.substeps
    K = control_steps(scn)
    t = np.arange(K + 1) * tc
    idx_f, idx_b = _delay_indices(scn, setup, t)
    rec = _alloc(setup, K)
    sat = np.zeros(2, dtype=np.int64)
    cm, cs = setup.master_controller, setup.slave_controller
    ma, sa = setup.master_arm, setup.slave_arm
    state = (np.array(scn.master.q0_rad, dtype=np.float64),
             np.array(scn.master.qd0_rad_s, dtype=np.float64),
             np.array(scn.slave.q0_rad, dtype=np.float64),
             np.array(scn.slave.qd0_rad_s, dtype=np.float64))
    op, env = setup.operator, setup.environment
    recs = (rec['q_m'], rec['qd_m'], rec['tau_m'], rec['q_s'], rec['qd_s'], rec['tau_s'],
            rec['f_h'], rec['f_e'], rec['norms'], sat, rec['payload_m'], rec['payload_s'],
            rec['aux_m'], rec['aux_s'])
    per_chunk = max(1, int(round(chunk_s / tc)))
    # the operator's force at every plant step and half step of the run (the numbers a chunk
    # of its own computed: the same grid times), computed once
    fh_all = op.external_force(np.arange(2 * (K + 1) * sub + 1) * 0.5 * scn.plant_dt_s)

    def run_chunk(k0: int, k1: int, k_last: int, st: Any, rc: Any, ctrl_states: Any) -> int:
        fh = fh_all[2 * k0 * sub:2 * k1 * sub + 1]
        return int(_k_run((ma.masses, ma.lengths, ma.viscous, ma.coulomb),
                          (sa.masses, sa.lengths, sa.viscous, sa.coulomb), ma.gravity,
                          (op.b, op.k, op.x0, op.wall), (env.b, env.k, env.x0, env.wall), fh,
                          (cm.kind, cm.params, ctrl_states[0], cm.limit, cm.needs, cm.lag),
                          (cs.kind, cs.params, ctrl_states[1], cs.limit, cs.needs, cs.lag),
                          scn.plant_dt_s, sub,
                          tc, idx_f, idx_b, st, rc, k0, k1, k_last, True))

    # compile (or load from cache) on scratch copies, so the timing below is the run alone
    start = time.perf_counter()
    run_chunk(0, 1, 0, tuple(a.copy() for a in state), tuple(a.copy() for a in recs),
              (cm.state.copy(), cs.state.copy()))
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    k0, reported = 0, -1
    while k0 <= K:
        k1 = min(k0 + per_chunk, K + 1)
        bad = run_chunk(k0, k1, K, state, recs, (cm.state, cs.state))
        if bad >= 0:
            raise _diverged(rec, bad, tc)
        if progress is not None and min(k1, K) > reported:
            reported = min(k1, K)
            progress(reported * tc, K * tc)
        k0 = k1
    wall = time.perf_counter() - start
    return _result(setup, t, rec, idx_f, idx_b, (int(sat[0]), int(sat[1])), wall,
                   {'compile_s': compile_s})


def _fused(scn: Scenario) -> bool:
    """Whether the fused kernel runs ``scn``'s law (a built-in; a plug-in's law runs in the
    Python loop of :func:`_simulate_engines`, on every engine)."""
    from .controllers import CONTROLLERS, compiled
    return compiled(CONTROLLERS[scn.controller.name])


def _simulate_engines(scn: Scenario, progress: Progress | None, chunk_s: float) -> SimResult:
    """The monolithic run on an engine other than builtin, or of a law the fused kernel does
    not dispatch to (a plug-in's): the engines' steps and the laws'
    kernels in a Python loop, with the delay lines' choices and the operator's force computed
    up front (as the fused kernel does). Equal to :func:`simulate_stepwise` (a test)."""
    setup = build(scn)
    tc, sub, dt = scn.control_period_s, scn.substeps, scn.plant_dt_s
    K = control_steps(scn)
    t = np.arange(K + 1) * tc
    idx_f, idx_b = _delay_indices(scn, setup, t)
    rec = _alloc(setup, K)
    plant = Plant(setup)
    em, es = plant.master, plant.slave
    qm, qdm, qs, qds = plant.qm, plant.qdm, plant.qs, plant.qds
    # the plant's force grid over the whole run: the same numbers as Plant.advance's
    fh = setup.operator.external_force(np.arange(2 * K * sub + 1) * 0.5 * dt)
    zero = plant._zero
    cm, cs = setup.master_controller, setup.slave_controller
    r_qm, r_qdm, r_qs, r_qds = rec['q_m'], rec['qd_m'], rec['q_s'], rec['qd_s']
    r_fh, r_fe, r_tm, r_ts, r_norm = rec['f_h'], rec['f_e'], rec['tau_m'], rec['tau_s'], rec['norms']
    r_pm, r_ps, r_am, r_as = rec['payload_m'], rec['payload_s'], rec['aux_m'], rec['aux_s']
    per_chunk = max(1, int(round(chunk_s / tc)))
    start = time.perf_counter()
    for k in range(K + 1):
        r_qm[k], r_qdm[k], r_qs[k], r_qds[k] = qm, qdm, qs, qds
        i0 = k * sub
        f_h = em.tip_force(qm, qdm, fh[2 * i0])
        f_e = es.tip_force(qs, qds, zero)
        r_fh[k], r_fe[k] = f_h, f_e
        r_norm[k] = (*cm.estimate_norms(), *cs.estimate_norms())
        if not cm.lag:
            r_pm[k + 1] = cm.emit(qm, qdm, f_h)
        if not cs.lag:
            r_ps[k + 1] = cs.emit(qs, qds, f_e)
        tau_m = cm.step(qm, qdm, r_ps[idx_b[k] + 1], f_h)
        r_am[k] = cm.aux
        tau_s = cs.step(qs, qds, r_pm[idx_f[k] + 1], f_e)
        r_as[k] = cs.aux
        if cm.lag:
            r_pm[k + 1] = cm.emit(qm, qdm, f_h)
        if cs.lag:
            r_ps[k + 1] = cs.emit(qs, qds, f_e)
        r_tm[k], r_ts[k] = tau_m, tau_s
        if not _k_finite(tau_m, tau_s):
            raise _diverged(rec, k, tc)
        if progress is not None and k > 0 and (k % per_chunk == 0 or k == K):
            progress(k * tc, K * tc)
        if k == K:
            break
        for j in range(sub):
            i = i0 + j
            em.step(qm, qdm, tau_m, fh[2 * i], fh[2 * i + 1], fh[2 * i + 2])
            es.step(qs, qds, tau_s, zero, zero, zero)
        if not _k_finite(qm, qdm, qs, qds):
            raise SimulationDiverged((k + 1) * tc, {'q_m': qm.tolist(), 'q_s': qs.tolist()})
    wall = time.perf_counter() - start
    return _result(setup, t, rec, idx_f, idx_b, (cm.saturations, cs.saturations), wall,
                   {'engine': plant.engine_name})


def simulate_stepwise(scn: Scenario, steps: int | None = None,
                      progress: Progress | None = None, chunk_s: float = 1.0) -> SimResult:
    """The same run, stepped through the objects the ROS nodes use: the reference for the
    builtin engine (slower than the fused kernel), the simulation for the others."""
    setup = build(scn)
    tc = scn.control_period_s
    K = control_steps(scn) if steps is None else steps
    t = np.arange(K + 1) * tc
    rec = _alloc(setup, K)
    per_chunk = max(1, int(round(chunk_s / tc)))
    plant = Plant(setup)
    d, pk = scn.delay, scn.delay.packet
    kw = dict(semantics=d.semantics, period_s=tc, loss_probability=pk.loss_probability,
              ordering=pk.ordering)
    cm, cs = setup.master_controller, setup.slave_controller
    # a line carries (payload, sent step); it starts with the initial payload
    fwd = DelayLine(setup.forward_delay, (rec['payload_m'][0], -1), seed=pk.seed, **kw)
    bwd = DelayLine(setup.backward_delay, (rec['payload_s'][0], -1), seed=pk.seed + 1, **kw)
    idx_f = np.empty(K + 1, dtype=np.int64)
    idx_b = np.empty(K + 1, dtype=np.int64)
    start = time.perf_counter()
    for k in range(K + 1):
        tk = t[k]
        rec['q_m'][k], rec['qd_m'][k] = plant.qm, plant.qdm
        rec['q_s'][k], rec['qd_s'][k] = plant.qs, plant.qds
        f_h, f_e = plant.forces()
        rec['f_h'][k], rec['f_e'][k] = f_h, f_e
        # a measured payload goes out before the laws run, a computed one after (one
        # control period later: the controller's compute cycle)
        for c, line, q, qd, f, key in ((cm, fwd, plant.qm, plant.qdm, f_h, 'payload_m'),
                                       (cs, bwd, plant.qs, plant.qds, f_e, 'payload_s')):
            if not c.lag:
                rec[key][k + 1] = pay = c.emit(q, qd, f)
                line.push(tk, (pay, k))
        _, (rem_f, jf) = fwd.visible(tk)
        _, (rem_b, jb) = bwd.visible(tk)
        idx_f[k], idx_b[k] = jf, jb
        rec['norms'][k] = (*cm.estimate_norms(), *cs.estimate_norms())
        tau_m = cm.step(plant.qm, plant.qdm, rem_b, f_h)
        rec['aux_m'][k] = cm.aux
        tau_s = cs.step(plant.qs, plant.qds, rem_f, f_e)
        rec['aux_s'][k] = cs.aux
        for c, line, q, qd, f, key in ((cm, fwd, plant.qm, plant.qdm, f_h, 'payload_m'),
                                       (cs, bwd, plant.qs, plant.qds, f_e, 'payload_s')):
            if c.lag:
                rec[key][k + 1] = pay = c.emit(q, qd, f)
                line.push(t[k] + c.lag * tc, (pay, k))
        rec['tau_m'][k], rec['tau_s'][k] = tau_m, tau_s
        if not _k_finite(tau_m, tau_s):
            raise _diverged(rec, k, tc)
        if progress is not None and k > 0 and (k % per_chunk == 0 or k == K):
            progress(k * tc, K * tc)
        if k == K:
            break
        plant.advance(tau_m, tau_s)
        if not _k_finite(plant.qm, plant.qdm, plant.qs, plant.qds):
            raise SimulationDiverged((k + 1) * tc, {'q_m': plant.qm.tolist(),
                                                    'q_s': plant.qs.tolist()})
    wall = time.perf_counter() - start
    return _result(setup, t, rec, idx_f, idx_b, (cm.saturations, cs.saturations), wall,
                   {'engine': plant.engine_name})
