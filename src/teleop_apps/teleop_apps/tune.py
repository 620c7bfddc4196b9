"""``teleop-tune``: a controller's gains searched by Optuna (TPE, seeded), under constraints.

The problem: a scenario, a controller, the gains to search (each a scenario key with a range,
log or linear), a set of delay cells (the benchmark's ``const:D``, ``paper:S``, ``jitter:A``,
``loss:P``) and an objective, a weighted sum of metrics averaged over the cells (a metric with
a value per joint or side counts by its largest). The constraints, each feasible at <= 0:

* ``theorem1``: the proposed law's Theorem 1 certificate in every cell (its margin, with the
  cell's delay bounds; :func:`teleop_core.theorem1.problem_from_scenario`);
* ``stable``: every cell neither diverged nor oscillating (the benchmark's :func:`stable`);
* ``passive``: every cell's channel energy stays above ``-passivity_tol_j`` where the law has a
  channel energy (the benchmark's ``channel_energy_min_j``).

Default: ``theorem1`` for the proposed law; ``stable`` and ``passive`` for the families built
to be passive (wave variables, TDPA); ``stable`` for the other P+d laws and four-channel, whose
channel is not passive by design (their channel energy goes negative under delay; the benchmark
reports it rather than requiring it).

Trials are asked from the study in batches of ``batch``, evaluated where the
:class:`~teleop_core.campaign.Runner` says (here, local processes, a Dask cluster), and told
in trial order; with the same seed and batch the study is the same wherever it runs. The study
lives in Optuna's SQLite storage (``DIR/study.db``) with its problem; a second call on the same
folder continues it (its sampler seeded with seed + trials done) and refuses another problem.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from .campaign import Runner, Task, campaign_options
from teleop_core.errors import ScenarioError, SimulationDiverged, TeleopError

__all__ = ['Gain', 'parse_gain', 'default_gains', 'parse_objective', 'METRICS', 'Problem',
           'evaluate', 'tune', 'main']

#: Metrics an objective may name (units in docs/campaigns.md; lists count by their largest).
METRICS = ('steady_state_rms_rad', 'max_abs_error_rad', 'final_abs_error_rad', 'iae_rad_s',
           'settling_time_s', 'peak_torque_nm', 'peak_force_n', 'aligned_error_rms_rad',
           'aligned_error_max_rad', 'error_rms_rad', 'force_error_rms_n', 'force_ratio',
           'perceived_stiffness_n_m', 'stiffness_ratio', 'channel_energy_j',
           'channel_energy_min_j', 'tail_speed_rms_rad_s')
CONSTRAINTS = ('theorem1', 'stable', 'passive')
#: The objective's value for a trial where some cell diverged (it is infeasible anyway).
DIVERGED_VALUE = 1e6
STUDY = 'teleop-tune'
#: what a law's certificates make the tuner require by default (a law with none: 'stable')
CERTIFICATE_CONSTRAINTS = {'theorem1': ('theorem1',), 'passivity': ('stable', 'passive')}


def default_constraints(controller: str) -> tuple[str, ...]:
    """The constraints a trial of ``controller`` must meet unless told otherwise: those its
    certificates promise (the registry), else stability."""
    from teleop_core.controllers import CONTROLLERS
    law = CONTROLLERS.get(controller)
    out: tuple[str, ...] = ()
    for cert in (law.certificates if law is not None else ()):
        out += tuple(c for c in CERTIFICATE_CONSTRAINTS.get(cert, ()) if c not in out)
    return out or ('stable',)


@dataclass(frozen=True)
class Gain:
    key: str      # a scenario key, e.g. controller.nuno.damping
    lo: float
    hi: float
    log: bool = True

    @property
    def spec(self) -> str:
        return f'{self.key}={"log:" if self.log else ""}{self.lo:g}:{self.hi:g}'


def _gain_fields(controller: str) -> dict[str, Any]:
    from teleop_core.controllers import CONTROLLERS
    return {f.name: f for f in dataclasses.fields(CONTROLLERS[controller].gains_type)}


def default_gains(controller: str) -> list[Gain]:
    """Every stiffness and damping gain of the law with a positive default, searched over a
    decade either side of it (log)."""
    out = []
    for name, f in _gain_fields(controller).items():
        info = f.metadata.get('info')
        if info is None or info.unit not in ('N m/rad', 'N m s/rad', 'N/m', 'N s/m'):
            continue
        d = f.default[0] if isinstance(f.default, tuple) else f.default
        if isinstance(d, (int, float)) and d > 0:
            out.append(Gain(f'controller.{controller}.{name}', 0.1 * d, 10.0 * d, True))
    return out


def parse_gain(text: str, controller: str) -> Gain:
    """``NAME=LO:HI`` (linear) or ``NAME=log:LO:HI``; NAME a gain of the law (``damping``) or a
    full scenario key (``controller.nuno.damping``)."""
    if '=' not in text:
        raise ScenarioError('--gain', text, 'NAME=LO:HI or NAME=log:LO:HI, e.g. damping=log:1:50')
    name, spec = (x.strip() for x in text.split('=', 1))
    fields = _gain_fields(controller)
    short = name.split('.')[-1] if name.startswith(f'controller.{controller}.') else name
    if short not in fields or '.' in short:
        numeric = [n for n, f in fields.items() if f.metadata.get('info') is not None
                   and not f.metadata['info'].choices and not isinstance(f.default, (bool, str))]
        raise ScenarioError('--gain', name, f'a gain of {controller} (one of: {", ".join(numeric)})')
    parts = spec.split(':')
    log = parts[0] == 'log'
    parts = parts[1:] if log else parts
    try:
        lo, hi = float(parts[0]), float(parts[1])
        if len(parts) != 2:
            raise ValueError
    except (ValueError, IndexError):
        raise ScenarioError(f'--gain {name}', spec, 'LO:HI or log:LO:HI with numbers') from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ScenarioError(f'--gain {name}', spec, 'finite LO < HI')
    if log and lo <= 0:
        raise ScenarioError(f'--gain {name}', spec, 'LO > 0 for a log range')
    return Gain(f'controller.{controller}.{short}', lo, hi, log)


def parse_objective(text: str) -> list[tuple[float, str]]:
    """``METRIC [+ W*METRIC]...`` as (weight, metric) terms."""
    terms = []
    for raw in text.replace(' ', '').split('+'):
        if not raw:
            raise ScenarioError('--objective', text, 'terms METRIC or W*METRIC joined by +')
        w, _, m = raw.rpartition('*')
        try:
            weight = float(w) if w else 1.0
        except ValueError:
            raise ScenarioError('--objective', raw, 'W*METRIC with W a number') from None
        if m not in METRICS:
            raise ScenarioError('--objective', m, 'a metric (one of: ' + ', '.join(METRICS) + ')')
        if not math.isfinite(weight):
            raise ScenarioError('--objective', raw, 'a finite weight')
        terms.append((weight, m))
    return terms


@dataclass(frozen=True)
class Problem:
    scenario: Any                  # the base Scenario (its --set overrides applied)
    controller: str
    gains: tuple[Gain, ...]
    delays: tuple[str, ...]        # benchmark delay cells
    objective: tuple[tuple[float, str], ...]
    constraints: tuple[str, ...]
    passivity_tol_j: float = 0.01

    def definition(self) -> dict[str, Any]:
        """What makes two calls the same problem (kept with the study)."""
        from teleop_core.scenario import scenario_dict
        return json.loads(json.dumps({
            'scenario': scenario_dict(self.scenario), 'controller': self.controller,
            'gains': [g.spec for g in self.gains], 'delays': list(self.delays),
            'objective': [[w, m] for w, m in self.objective],
            'constraints': list(self.constraints), 'passivity_tol_j': self.passivity_tol_j},
            sort_keys=True))

    def overrides(self, params: dict[str, float]) -> list[str]:
        return [f'controller.name={self.controller}'] + [f'{g.key}={params[g.key]!r}'
                                                         for g in self.gains]


def _largest(v: Any) -> float | None:
    if v is None:
        return None
    if isinstance(v, (list, tuple)):
        vals = [float(x) for x in v if x is not None]
        return max(vals) if vals else None
    return float(v)


def evaluate(problem: Problem, params: dict[str, float]) -> dict[str, Any]:
    """One trial: the objective (mean over the cells), the constraint values (<= 0 feasible)
    and each cell's metrics of the objective. A campaign task."""
    from .benchmark import parse_delay, stable
    from .report import result_metrics
    from teleop_core.scenario import apply_overrides
    from teleop_core.simulation import simulate
    from .sweep import certified_at
    from teleop_core.theorem1 import BOUNDARY_TOL
    scn = apply_overrides(problem.scenario, problem.overrides(params))
    values, unstable, energy_gap, cert_gap, cells = [], 0, -math.inf, -math.inf, []
    for d in problem.delays:
        cell = apply_overrides(scn, parse_delay(d))
        if 'theorem1' in problem.constraints:
            _, margin = certified_at(cell)
            cert_gap = max(cert_gap, -(margin + BOUNDARY_TOL))
        try:
            m = result_metrics(simulate(cell))
        except SimulationDiverged as exc:
            unstable += 1
            cells.append({'delay': d, 'diverged_at_s': exc.t})
            values.append(DIVERGED_VALUE)
            continue
        row = {'diverged': bool(m.get('diverged')), 'oscillating': m.get('oscillating')}
        unstable += 0 if stable(row) else 1
        e = m.get('channel_energy_min_j')
        if e is not None:
            energy_gap = max(energy_gap, -float(e) - problem.passivity_tol_j)
        total, seen = 0.0, {}
        for w, name in problem.objective:
            v = _largest(m.get(name))
            seen[name] = v
            total += w * (DIVERGED_VALUE if v is None or not math.isfinite(v) else v)
        values.append(total if not row['diverged'] else DIVERGED_VALUE)
        cells.append({'delay': d, **seen, 'stable': stable(row)})
    cons = []
    if 'theorem1' in problem.constraints:
        cons.append(cert_gap)
    if 'stable' in problem.constraints:
        cons.append(float(unstable))
    if 'passive' in problem.constraints:
        cons.append(energy_gap if math.isfinite(energy_gap) else -problem.passivity_tol_j)
    return {'value': float(sum(values) / len(values)), 'constraints': cons, 'cells': cells}


def _feasible(t: Any) -> bool:
    """All the trial's constraints (Optuna's trial.constraints) are <= 0."""
    return all(c <= 0.0 for c in t.constraints.values())


def open_study(folder: Path, problem: Problem, seed: int) -> Any:
    """The study in ``folder/study.db``: created with the problem, or loaded if it holds this
    problem (a ScenarioError if it holds another, or is not a study)."""
    import optuna
    from optuna.trial import TrialState
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / 'study.db'
    existed = path.exists()
    url = f'sqlite:///{path}'
    definition = problem.definition()
    if existed:
        try:
            storage = optuna.storages.RDBStorage(url)
            names = [s.study_name for s in optuna.get_all_study_summaries(storage)]
        except Exception as exc:  # not a database, or another program's
            raise ScenarioError('--out', str(path), f'an Optuna study of teleop-tune '
                                f'({type(exc).__name__}: {str(exc).splitlines()[0][:80]})') from None
        if STUDY not in names:
            raise ScenarioError('--out', str(path), f'an Optuna study named {STUDY!r} '
                                f'(it holds {", ".join(names) or "none"})')
        study = optuna.load_study(study_name=STUDY, storage=storage)
        old = study.user_attrs.get('problem')
        if old != definition:
            diff = sorted(k for k in set(old or {}) | set(definition)
                          if (old or {}).get(k) != definition.get(k))
            raise ScenarioError('--out', str(path), 'a study of the same problem; this one '
                                'differs in ' + (', '.join(diff) or 'everything'))
        for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            storage.set_trial_state_values(t._trial_id, TrialState.FAIL)  # cut off earlier
        done = len(study.get_trials(deepcopy=False))
    else:
        done = 0
    sampler = optuna.samplers.TPESampler(seed=seed + done,
                                         n_startup_trials=min(10, max(2, 2 * len(problem.gains) + 2)))
    study = optuna.create_study(storage=url, study_name=STUDY, sampler=sampler,
                                direction='minimize', load_if_exists=True)
    if not existed:
        study.set_user_attr('problem', definition)
        study.set_user_attr('seed', seed)
    return study


def tune(problem: Problem, folder: Path, trials: int, seed: int, runner: Runner | None = None,
         batch: int = 4, quiet: bool = False) -> dict[str, Any]:
    """Run ``trials`` more trials; returns the best feasible trial's number, value and params
    (None if no trial is feasible) and how many trials the study holds."""
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = open_study(folder, problem, seed)
    start = time.perf_counter()
    left = trials
    with (runner or Runner()) as r:
        while left > 0:
            asked = [study.ask({g.key: optuna.distributions.FloatDistribution(g.lo, g.hi, log=g.log)
                                for g in problem.gains}) for _ in range(min(batch, left))]
            tasks = [Task(f'trial/{t.number}', evaluate, (problem, dict(t.params)),
                          params=f'trial {t.number} ' + ', '.join(f'{k}={v:.6g}' for k, v in t.params.items()))
                     for t in asked]
            results = {o.task.key: o for o in r.run(tasks)}
            for t in asked:  # told in trial order: the same study wherever the trials ran
                o = results[f'trial/{t.number}']
                if not o.ok:
                    t.set_user_attr('error', o.error)
                    study.tell(t, state=optuna.trial.TrialState.FAIL)
                    if not quiet:
                        print(f'[teleop-tune] {o.task.params} raised {o.error}', file=sys.stderr)
                    continue
                for name, c in zip(problem.constraints, o.value['constraints']):
                    t.set_constraint(name, c)
                t.set_user_attr('cells', o.value['cells'])
                study.tell(t, o.value['value'])
            left -= len(asked)
            if not quiet:
                b = best_trial(study)
                print(f'[teleop-tune] trials {trials - left}/{trials} '
                      f'({time.perf_counter() - start:.0f} s); best feasible: '
                      + (f'{b.value:.6g} (trial {b.number})' if b else 'none yet'),
                      file=sys.stderr, flush=True)
    b = best_trial(study)
    return {'best': None if b is None else {'number': b.number, 'value': b.value,
                                            'params': dict(b.params)},
            'trials': len(study.get_trials(deepcopy=False)), 'study': study}


def best_trial(study: Any) -> Any:
    from optuna.trial import TrialState
    ok = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
          if _feasible(t)]
    return min(ok, key=lambda t: (t.value, t.number)) if ok else None


def write_outputs(problem: Problem, study: Any, folder: Path) -> list[Path]:
    """best.yaml (the scenario with the best gains), trials.csv, tune_history.png."""
    from optuna.trial import TrialState
    from teleop_core.scenario import apply_overrides, dump_scenario
    written = []
    b = best_trial(study)
    if b is not None:
        dump_scenario(apply_overrides(problem.scenario, problem.overrides(dict(b.params))),
                      folder / 'best.yaml')
        written.append(folder / 'best.yaml')
    trials = study.get_trials(deepcopy=False)
    keys = [g.key for g in problem.gains]
    with (folder / 'trials.csv').open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['trial', 'state', *keys, 'objective', *[f'constraint_{c}' for c in
                                                           problem.constraints], 'feasible'])
        for t in trials:
            cons = [t.constraints[c] for c in problem.constraints if c in t.constraints]
            w.writerow([t.number, t.state.name, *[f'{t.params[k]:.9g}' if k in t.params else ''
                                                  for k in keys],
                        '' if t.value is None else f'{t.value:.9g}', *[f'{c:.6g}' for c in cons],
                        int(t.state == TrialState.COMPLETE and _feasible(t))])
    written.append(folder / 'trials.csv')
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    done = [t for t in trials if t.state == TrialState.COMPLETE]
    feas = [t for t in done if _feasible(t)]
    inf = [t for t in done if not _feasible(t)]
    if feas:
        ax.scatter([t.number for t in feas], [t.value for t in feas], s=14, label='feasible')
        best, xs, ys = math.inf, [], []
        for t in sorted(feas, key=lambda t: t.number):
            best = min(best, t.value)
            xs.append(t.number)
            ys.append(best)
        ax.step(xs, ys, where='post', color='k', label='best so far')
    if inf:
        ax.scatter([t.number for t in inf], [min(t.value, DIVERGED_VALUE) for t in inf], s=14,
                   marker='x', color='red', label='infeasible')
    ax.set_yscale('log' if feas and min(t.value for t in feas) > 0 else 'linear')
    ax.set_xlabel('trial')
    ax.set_ylabel('objective: ' + ' + '.join(f'{w:g}*{m}' for w, m in problem.objective))
    ax.set_title(f'teleop-tune: {problem.controller} on {problem.scenario.name}', fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(folder / 'tune_history.png', dpi=110)
    plt.close(fig)
    written.append(folder / 'tune_history.png')
    return written


def main(argv: Sequence[str] | None = None) -> int:
    from .cliargs import add_common_args, check_laws
    from teleop_core.scenario import load_scenario
    ap = argparse.ArgumentParser(
        prog='teleop-tune', description="Search a controller's gains with Optuna (TPE, seeded) "
        'under the constraints of its family; the study is kept in DIR/study.db and a second '
        'call continues it. Writes DIR/best.yaml (a scenario for teleop-sim, teleop-launch, '
        'teleop-benchmark --gains), trials.csv and tune_history.png.')
    # --controller is the law tuned: each trial runs it (Problem.overrides), the base scenario
    # stays as --set leaves it (it identifies the study in DIR/study.db)
    add_common_args(ap, 'scenario', 'set', 'controller', 'out', 'quiet',
                    required=('controller', 'out'))
    ap.add_argument('--gain', action='append', default=[], metavar='NAME=[log:]LO:HI',
                    help='a gain to search (repeatable; default: every stiffness and damping '
                    'gain of the law, a decade either side of its default)')
    ap.add_argument('--delays', nargs='+', default=['paper:1'], metavar='CELL',
                    help="delay cells, the benchmark's const:D, paper:S, jitter:A, loss:P "
                    '(default paper:1); the objective is the mean over them')
    ap.add_argument('--objective', default='steady_state_rms_rad + 0.001*peak_torque_nm',
                    help='METRIC [+ W*METRIC]... to minimise (default: %(default)s)')
    ap.add_argument('--constraints', default=None, help='comma-separated, of '
                    + ', '.join(CONSTRAINTS) + ', or none (default: theorem1 for proposed, '
                    'stable,passive for wave and tdpa, stable for the others)')
    ap.add_argument('--passivity-tol', type=float, default=0.01, metavar='J',
                    help='channel energy allowed below zero [J] (default 0.01)')
    ap.add_argument('--trials', type=int, required=True, help='trials to run in this call')
    ap.add_argument('--seed', type=int, default=0, help='the sampler seed (default 0)')
    ap.add_argument('--batch', type=int, default=4, help='trials asked at once and run in '
                    'parallel (default 4); the study depends on it and the seed, not on where '
                    'the trials run')
    ap.add_argument('--jobs', type=int, default=1, help='local processes without Dask')
    campaign_options(ap, resume=False)
    args = ap.parse_args(argv)
    try:
        check_laws([args.controller], '--controller')
        for name, v, lo in (('--trials', args.trials, 1), ('--batch', args.batch, 1)):
            if v < lo:
                raise ScenarioError(name, v, f'an integer >= {lo}')
        if not (args.passivity_tol >= 0 and math.isfinite(args.passivity_tol)):
            raise ScenarioError('--passivity-tol', args.passivity_tol, 'a finite number >= 0 [J]')
        scn = load_scenario(args.scenario, args.overrides)
        gains = [parse_gain(g, args.controller) for g in args.gain] or default_gains(args.controller)
        if not gains:
            raise ScenarioError('--gain', None, f'at least one gain of {args.controller}')
        from .benchmark import parse_delay
        from teleop_core.scenario import apply_overrides
        for d in args.delays:
            parse_delay(d)
        if args.constraints is None:
            cons = default_constraints(args.controller)
        elif args.constraints.strip() == 'none':
            cons = ()
        else:
            cons = tuple(c.strip() for c in args.constraints.split(',') if c.strip())
            for c in cons:
                if c not in CONSTRAINTS:
                    raise ScenarioError('--constraints', c, 'one of ' + ', '.join(CONSTRAINTS) + ' or none')
            if 'theorem1' in cons and 'theorem1' not in default_constraints(args.controller):
                from teleop_core.controllers import CONTROLLERS
                claim = [n for n, law in CONTROLLERS.items() if 'theorem1' in law.certificates]
                raise ScenarioError('--constraints', 'theorem1', "the certificate of the laws that "
                                    f"claim it (only with --controller {', '.join(claim)})")
        problem = Problem(scn, args.controller, tuple(gains), tuple(args.delays),
                          tuple(parse_objective(args.objective)), cons, args.passivity_tol)
        for g in gains:  # both ends must be valid values of the key
            apply_overrides(scn, problem.overrides({k.key: (g.lo if k is g else k.lo)
                                                    for k in gains}))
            apply_overrides(scn, problem.overrides({k.key: (g.hi if k is g else k.hi)
                                                    for k in gains}))
        runner = Runner(args.scheduler, args.workers, jobs=args.jobs, timeout_s=args.connect_timeout)
        res = tune(problem, args.out, args.trials, args.seed, runner, args.batch, args.quiet)
        written = write_outputs(problem, res['study'], args.out)
    except TeleopError as exc:
        print(f'teleop-tune: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'\nteleop-tune: interrupted; the finished trials are in {args.out}/study.db '
              '(the same command continues the study)', file=sys.stderr)
        return 0
    b = res['best']
    print(f'teleop-tune: {args.controller} on {scn.name}, {res["trials"]} trials in the study '
          f'({args.out}/study.db), constraints: {", ".join(cons) or "none"}')
    if b is None:
        print('no feasible trial yet: widen the ranges, relax --constraints, or run more trials')
    else:
        print(f'best feasible: trial {b["number"]}, objective {b["value"]:.6g}')
        for g in gains:
            print(f'  {g.key} = {b["params"][g.key]:.6g}')
    print('wrote ' + ', '.join(str(p) for p in written))
    return 0


if __name__ == '__main__':
    sys.exit(main())
