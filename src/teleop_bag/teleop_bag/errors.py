"""Errors of teleop_bag."""

from __future__ import annotations

from teleop_core.errors import TeleopError


class BagError(TeleopError):
    """A bag that cannot be read or written; names the path and the reason."""

    def __init__(self, path: object, reason: str) -> None:
        self.path, self.reason = str(path), reason
        super().__init__(f'{path}: {reason}')
