"""The golden results: every built-in scenario x every registered law (monolithic), and the sweep
batch of the planar laws, to the last bit. ``python tools/golden.py --write`` records them in
test/data/golden.json; test/core/test_golden.py computes them again and requires equality, so a
change of structure that keeps the numbers keeps every hash.

Each run is shortened to ``DURATION_S`` (``TASK_DURATION_S`` for a task-space law; the numbers of a shorter run are a prefix of the longer
one's: the same code, step by step). A run is summarised by the SHA-256 of its time series'
bytes (t, both arms' q, qdot, tau, F_h, F_e, the estimate norms, the ports' aux series) and a
few metrics in exact hex floats, for a reader who wants to see what changed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / 'test' / 'data' / 'golden.json'
DURATION_S = 2.0
#: the task-space cells' (a device and a URDF arm in a Python loop: slower per second)
TASK_DURATION_S = 0.5
#: the planar scenarios' batch (sweep) cells: the laws the batch kernel runs
BATCH_OFFSETS = (0.1, 0.3, 0.6)


def _hash(*arrays: Any) -> str:
    h = hashlib.sha256()
    for a in arrays:
        if a is None:
            h.update(b'none')
            continue
        arr = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
        h.update(str(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def run_cell(scenario: str, law: str) -> dict[str, Any]:
    """One built-in scenario with one law, monolithic."""
    from teleop_core.scenario import load_scenario
    from teleop_core.simulation import simulate
    from teleop_core.controllers import CONTROLLERS
    from teleop_core.controllers.taskspace import is_task_law
    task = is_task_law(CONTROLLERS[law])
    scn = load_scenario(scenario, [f'controller.name={law}',
                                   f'duration_s={TASK_DURATION_S if task else DURATION_S}'])
    r = simulate(scn)
    if task:  # the tips in the slave's base frame: what the law couples
        x_m, x_s = r.extra['x_m'], r.extra['x_s']
        return {'series_sha256': _hash(r.t, r.q_m, r.qd_m, r.tau_m, r.q_s, r.qd_s, r.tau_s,
                                       r.f_h, r.f_e, r.norms, r.aux_m, r.aux_s, x_m, x_s),
                'final_q_m': [float(v).hex() for v in r.q_m[-1]],
                'final_q_s': [float(v).hex() for v in r.q_s[-1]],
                'max_abs_error': [float(v).hex() for v in np.max(np.abs(x_m - x_s), axis=0)],
                'saturations': list(r.saturations)}
    e = r.q_m - r.q_s
    return {'series_sha256': _hash(r.t, r.q_m, r.qd_m, r.tau_m, r.q_s, r.qd_s, r.tau_s, r.f_h,
                                   r.f_e, r.norms, r.aux_m, r.aux_s),
            'final_q_m': [float(v).hex() for v in r.q_m[-1]],
            'final_q_s': [float(v).hex() for v in r.q_s[-1]],
            'max_abs_error': [float(v).hex() for v in np.max(np.abs(e), axis=0)],
            'saturations': list(r.saturations)}


def run_batch(law: str) -> dict[str, Any]:
    """The sweep batch kernel: the paper scenario at three forward-delay offsets."""
    from teleop_core.batch import simulate_batch
    from teleop_core.scenario import load_scenario
    scns = [load_scenario('paper', [f'controller.name={law}', f'duration_s={DURATION_S}',
                                    f'delay.forward.offset_s={o}']) for o in BATCH_OFFSETS]
    b = simulate_batch(scns)
    return {'summary_sha256': _hash(b.diverged_at_s, b.final_abs_error_rad,
                                    b.steady_state_rms_rad, b.max_abs_error_rad, b.iae_rad_s,
                                    b.settling_time_s, b.peak_torque_nm)}


def cells() -> list[tuple[str, str]]:
    """Every built-in scenario with every law of its space: a scenario whose own law couples
    task spaces (a device and an arm) with every task-space law, the others with every
    joint-space law."""
    from teleop_core.controllers import CONTROLLERS
    from teleop_core.controllers.taskspace import is_task_law
    from teleop_core.scenario import load_scenario, scenario_names
    out = []
    for s in scenario_names():
        task = is_task_law(CONTROLLERS[load_scenario(s).controller.name])
        out += [(s, law) for law in sorted(CONTROLLERS)
                if is_task_law(CONTROLLERS[law]) == task]
    return out


def batch_laws() -> list[str]:
    """The laws the batch kernel runs (the compiled ones)."""
    from teleop_core.controllers import CONTROLLERS, compiled
    return sorted(name for name, law in CONTROLLERS.items() if compiled(law))


def compute(progress: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {'duration_s': DURATION_S, 'monolithic': {}, 'batch': {}}
    todo = cells()
    for i, (scenario, law) in enumerate(todo):
        if progress:
            print(f'[golden] {i + 1}/{len(todo)} {scenario} / {law}', file=sys.stderr)
        out['monolithic'][f'{scenario}/{law}'] = run_cell(scenario, law)
    for law in batch_laws():
        out['batch'][law] = run_batch(law)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--write', action='store_true', help=f'record them in {GOLDEN}')
    args = ap.parse_args(argv)
    data = compute(progress=True)
    if args.write:
        GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + '\n')
        print(f'wrote {GOLDEN}: {len(data["monolithic"])} runs, {len(data["batch"])} batches')
    else:
        print(json.dumps(data, indent=1, sort_keys=True))
    return 0


if __name__ == '__main__':
    sys.exit(main())
