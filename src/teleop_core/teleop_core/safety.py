"""Safe-mode torque and the channel watchdog (ROS-free; the nodes wrap them).

Safe mode is local damping only, tau = -b qdot, clipped to the torque limits: no coupling to
remote data that may be stale, no adaptation. The watchdog trips when the channel has been
silent for longer than its timeout and clears by itself on the next message.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = ['safe_torque', 'clip_torque', 'Watchdog']


def clip_torque(tau: npt.ArrayLike, limit: npt.ArrayLike) -> tuple[np.ndarray, int]:
    """``tau`` clipped to +-``limit`` [N m], and how many joints were saturated."""
    tau = np.asarray(tau, dtype=np.float64)
    lim = np.broadcast_to(np.asarray(limit, dtype=np.float64), tau.shape)
    saturated = int(np.count_nonzero(np.abs(tau) > lim))
    return np.clip(tau, -lim, lim), saturated


def safe_torque(qd: npt.ArrayLike | None, damping: float, limit: npt.ArrayLike,
                n: int) -> np.ndarray:
    """Local damping -b qdot [N m] (zero without a valid velocity), within the limits."""
    if qd is None:
        return np.zeros(n)
    qd = np.asarray(qd, dtype=np.float64)
    if qd.shape != (n,) or not np.all(np.isfinite(qd)):
        return np.zeros(n)
    return clip_torque(-damping * qd, limit)[0]


class Watchdog:
    """Trips when :meth:`feed` has not been called for longer than ``timeout_s``.

    Times are the caller's (wall seconds in real time, sim seconds in lock-step). Before the
    first feed it counts from ``start`` (the first :meth:`check`), so a channel that never
    delivers trips too.
    """

    def __init__(self, timeout_s: float) -> None:
        if not timeout_s > 0:
            raise ValueError(f'watchdog timeout {timeout_s} s must be > 0')
        self.timeout_s = float(timeout_s)
        self.last = -math.inf
        self.started = -math.inf
        self.tripped = False
        self.trips = 0
        self.time_tripped_s = 0.0
        self._tripped_at = 0.0

    def feed(self, now: float) -> None:
        self.last = now

    def check(self, now: float) -> bool:
        """True while tripped (the safe mode is on). Counts trips and the time spent tripped."""
        if self.started == -math.inf:
            self.started = now
        silent_since = max(self.last, self.started)
        tripped = now - silent_since > self.timeout_s
        if tripped and not self.tripped:
            self.trips += 1
            self._tripped_at = now
        elif self.tripped and not tripped:
            self.time_tripped_s += now - self._tripped_at
        self.tripped = tripped
        return tripped

    def silent_for(self, now: float) -> float:
        return now - max(self.last, self.started)
