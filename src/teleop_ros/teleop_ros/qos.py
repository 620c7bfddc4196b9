"""QoS profiles.

Lock-step: reliable, transient-local, deep history. Every step's message must arrive, and a
subscriber that matches a moment late still gets what was sent (discovery takes up to seconds).
Real time: reliable and volatile. Writers keep a deep history (observers must be able to
catch up); controllers read with depth 1, so they always act on the newest sample.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
REALTIME = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
REALTIME_NEWEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
#: What observers (recorders, collectors) subscribe with: matches both of the above.
OBSERVER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: Observers of lock-step per-step topics: transient-local, so a reader that matches a moment
#: after a writer's first message still gets it from the writer's history.
OBSERVER_LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)


def observer_for(mode: str, per_step: bool) -> QoSProfile:
    """Observer QoS for a topic: transient-local only where the writers are (lock-step)."""
    return OBSERVER_LOCKSTEP if mode == 'lockstep' and per_step else OBSERVER


def for_mode(mode: str) -> QoSProfile:
    return LOCKSTEP if mode == 'lockstep' else REALTIME


def newest_for_mode(mode: str) -> QoSProfile:
    """For subscriptions that act on the newest sample only (controllers in real time)."""
    return LOCKSTEP if mode == 'lockstep' else REALTIME_NEWEST
