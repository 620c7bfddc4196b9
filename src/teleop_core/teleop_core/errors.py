"""Exceptions of teleop_core. Each carries the context a user needs to fix the cause."""

from __future__ import annotations

from typing import Any

__all__ = ['TeleopError', 'ScenarioError', 'SimulationDiverged', 'CampaignIncomplete']


class TeleopError(Exception):
    """Base class of every error raised by teleop_core."""


class ScenarioError(TeleopError, ValueError):
    """A scenario or parameter value is invalid: names the key, the value and what was expected."""

    def __init__(self, key: str, value: Any, expected: str) -> None:
        self.key, self.value, self.expected = key, value, expected
        super().__init__(f'{key}: got {value!r}, expected {expected}')


class SimulationDiverged(TeleopError, FloatingPointError):
    """A state became NaN or Inf; carries the time [s] and the state that went bad."""

    def __init__(self, t: float, state: dict[str, Any]) -> None:
        self.t, self.state = t, state
        parts = ', '.join(f'{k}={v}' for k, v in state.items())
        super().__init__(f'simulation diverged at t = {t:.6f} s: {parts}')


class CampaignIncomplete(TeleopError):
    """Tasks of a campaign raised; the others finished and are stored. ``failed`` holds one
    line per failed task: what it computes and what it raised."""

    def __init__(self, failed: list[str], folder: Any = None) -> None:
        self.failed, self.folder = failed, folder
        where = f' (the others are in {folder}; --resume reruns these)' if folder else ''
        super().__init__(f'{len(failed)} task(s) raised{where}:\n  ' + '\n  '.join(failed))
