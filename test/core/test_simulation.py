"""Monolithic simulation: the fused kernel equals the node-by-node path; convergence in dt;
divergence is caught with its time and state; runs repeat exactly."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_core.errors import SimulationDiverged
from teleop_core.scenario import load_scenario
from teleop_core.simulation import simulate, simulate_stepwise

FIELDS = ('q_m', 'qd_m', 'tau_m', 'q_s', 'qd_s', 'tau_s', 'f_h', 'f_e', 'norms')


@pytest.mark.parametrize('overrides', [
    [],
    ['controller.name=nuno'],
    ['delay.semantics=packet', 'delay.packet.loss_probability=0.1', 'delay.packet.ordering=reorder',
     'delay.forward.kind=jitter', 'delay.forward.jitter_amplitude_s=0.05'],
    ['control_period_s=0.002', 'plant_dt_s=0.0005', 'master.torque_limit_nm=[15, 5]'],
])
def test_fused_equals_stepwise(overrides):
    """The fused kernel and the step-by-step objects (what the nodes run) agree bit for bit."""
    scn = load_scenario('paper', ['duration_s=4'] + overrides)
    a, b = simulate(scn), simulate_stepwise(scn)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.idx_f, b.idx_f)
    np.testing.assert_array_equal(a.idx_b, b.idx_b)
    assert a.saturations == b.saturations


def test_repeatable(paper):
    """Two runs of the paper scenario give identical trajectories."""
    a, b = simulate(paper), simulate(paper)
    np.testing.assert_array_equal(a.q_m, b.q_m)
    np.testing.assert_array_equal(a.q_s, b.q_s)


def test_halving_dt_changes_trajectories_little():
    """RK4 at 0.5 ms vs 1 ms (controller still at 1 ms): joint trajectories within 2e-5 rad
    (Coulomb friction's sign switch limits RK4 below its fourth order)."""
    a = simulate(load_scenario('paper'))
    b = simulate(load_scenario('paper', ['plant_dt_s=0.0005']))
    diff = max(np.abs(a.q_m - b.q_m).max(), np.abs(a.q_s - b.q_s).max())
    assert diff < 2e-5, diff
    assert np.abs(a.q_m[-1] - a.q_m[0]).max() > 0.5  # the arms moved a lot


def test_divergence_reports_time_and_state():
    """An unstable setting (huge P at a 10 ms control period) stops at once with t and state."""
    scn = load_scenario('paper', ['controller.name=nuno', 'controller.nuno.stiffness=1e9',
                                  'control_period_s=0.01', 'plant_dt_s=0.01',
                                  'safety.torque_limit_nm=1e12'])
    with pytest.raises(SimulationDiverged) as info:
        simulate(scn)
    err = info.value
    assert 0.0 < err.t < scn.duration_s
    assert 'q_m' in err.state and 'diverged at t =' in str(err)


def test_progress_reported(paper):
    seen = []
    simulate(load_scenario('paper', ['duration_s=3']), progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (3.0, 3.0)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert len(seen) == 3


def test_paper_run_is_bounded_and_tracks(paper):
    """The paper scenario: bounded, and joint 1 tracks within the band by 5 s (see
    docs/reproduction.md for joint 2)."""
    r = simulate(paper)
    e = r.q_m - r.q_s
    assert np.all(np.isfinite(e))
    assert np.abs(e[r.t >= 5.0, 0]).max() < 0.01
    assert np.abs(e[-1]).max() < 0.02
    assert np.nanmax(r.norms) < 10.0
