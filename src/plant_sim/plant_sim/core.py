"""The plant core: the arms one plant_sim integrates, and what becomes of a torque before it is
applied. No ROS: the node (:mod:`plant_sim.plant_node`) feeds it commands and publishes its
state; a clock (:mod:`plant_sim.clocks`) says when it advances.

A command is clipped to its side's torque limits [N m] (each clipped joint counted as a
saturation); a side without a valid command gets the safe torque tau = -b qdot, clipped too
(``safety.safe_damping_nm_s_rad``; counted as a safe command).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from teleop_core.safety import clip_torque, safe_torque
from teleop_core.scenario import Setup
from teleop_core.simulation import Plant

__all__ = ['PlantCore', 'SIDES']

SIDES = ('master', 'slave')
Arr = npt.NDArray[np.float64]


class PlantCore:
    """Both arms of ``setup`` (a :class:`~teleop_core.simulation.Plant`, its compiled
    integrator loaded), of which ``simulated`` are integrated here."""

    def __init__(self, setup: Setup, simulated: tuple[str, ...]) -> None:
        scn = setup.scenario
        self.plant = Plant(setup)
        self.plant.warm_up()
        self.simulated = simulated
        #: each side's joint count (a task-space pair's two arms may differ: a 3-axis device
        #: and a 7-joint Panda)
        self.n = {s: setup.side(s).arm.n for s in SIDES}
        self.damping = scn.safety.safe_damping_nm_s_rad
        self.limits = {s: np.array(setup.side(s).torque_limits) for s in SIDES}
        self.saturations = {s: 0 for s in SIDES}
        self.safe_commands = {s: 0 for s in SIDES}
        #: real time: how often a side's commands fell silent (safety.command_timeout_s)
        self.command_timeouts = {s: 0 for s in SIDES}
        #: the torques held over the last period (the joint states' effort)
        self.applied = {s: np.zeros(self.n[s]) for s in SIDES}
        #: the torque of an arm not integrated here
        self._zero = {s: np.zeros(self.n[s]) for s in SIDES}

    def clip(self, side: str, tau: Arr) -> Arr:
        """``tau`` [N m] within the side's limits."""
        out, sat = clip_torque(tau, self.limits[side])
        self.saturations[side] += sat
        return out

    def safe(self, side: str) -> Arr:
        """The safe torque -b qdot [N m] for the side's arm now."""
        self.safe_commands[side] += 1
        qd = self.plant.qdm if side == 'master' else self.plant.qds
        return safe_torque(qd, self.damping, self.limits[side], self.n[side])

    def advance(self, taus: dict[str, Arr], sides: tuple[str, ...]) -> None:
        """Hold ``taus`` [N m] (by side; a side missing: zero) for one control period,
        integrating the arms of ``sides``."""
        tau_m = taus.get('master', self._zero['master'])
        tau_s = taus.get('slave', self._zero['slave'])
        self.plant.advance(tau_m, tau_s, sides)
        self.applied = {'master': tau_m, 'slave': tau_s}

    def state(self) -> dict[str, tuple[Arr, Arr, Arr]]:
        """Each arm's q [rad], qdot [rad/s] and end-point force [N] (F_h on the master, F_e on
        the slave) now."""
        p = self.plant
        f_h, f_e = p.forces()
        return {'master': (p.qm, p.qdm, f_h), 'slave': (p.qs, p.qds, f_e)}
