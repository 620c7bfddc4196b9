"""QoS profiles.

Lock-step: reliable, transient-local, deep history. Every step's message must arrive, and a
subscriber that matches a moment late still gets what was sent (discovery takes up to seconds).
The writers keep 1000 samples, as deep as the observers read: the plant does not wait for an
observer (collector, recorder), and a reliable KEEP_LAST writer drops its oldest sample when its
history is full, acknowledged or not. With 100, an observer that paused for a tenth of a second
on a loaded machine lost a stretch of steps on every topic.
Lock-step readers keep all samples: a reliable KEEP_LAST reader acknowledges a sample even when
it later drops it from a full history, so only KEEP_ALL makes "acknowledged" mean "will be
taken" (the stepped bag player relies on that).
Real time: reliable (or best-effort, ``graph.realtime_reliability``) and volatile. Writers
keep a deep history (observers must be able to catch up); controllers read with depth 1, so
they always act on the newest sample.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: What lock-step nodes subscribe with (writers use LOCKSTEP; history is not part of matching).
LOCKSTEP_READER = QoSProfile(history=HistoryPolicy.KEEP_ALL,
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
#: Observers of lock-step topics (per-step, diagnostics): transient-local, so a reader that matches a moment
#: after a writer's first message still gets it from the writer's history.
OBSERVER_LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Latched state (a controller's mode): the newest value, to late subscribers too.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Events that must all reach the record (mode changes): a deep, reliable, transient-local
#: history. Depth 1 would keep only the newest: a 'safe' sent while a link is cut is replaced
#: by the 'normal' after it before the link returns, and no reader ever sees the safe period.
EVENTS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def best_effort(profile: QoSProfile) -> QoSProfile:
    """``profile`` with best-effort reliability (matches reliable and best-effort writers)."""
    return QoSProfile(history=profile.history, depth=profile.depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT, durability=profile.durability)


def observer_for(mode: str, reliability: str = 'reliable') -> QoSProfile:
    """Observer QoS for the graph's topics: transient-local in lock-step, where the writers are
    (per-step topics and the controllers' diagnostics); best-effort when the real-time graph
    is (a reliable reader would not match)."""
    if mode == 'lockstep':
        return OBSERVER_LOCKSTEP
    return best_effort(OBSERVER) if reliability == 'best_effort' else OBSERVER


def for_mode(mode: str, reliability: str = 'reliable') -> QoSProfile:
    """Writers of the graph's topics (``reliability`` applies in real time only)."""
    if mode == 'lockstep':
        return LOCKSTEP
    return best_effort(REALTIME) if reliability == 'best_effort' else REALTIME


def reader_for_mode(mode: str, newest: bool = False, reliability: str = 'reliable',
                    fresh: bool = False) -> QoSProfile:
    """For a node's inputs: every sample in lock-step; in real time the newest only
    (``newest``, the controllers) or a deep queue (the plant's commands, the relay).

    ``fresh`` (the control path: the controllers' inputs, the relay's): best-effort in real
    time whatever ``reliability``. A reliable reader holds back every sample behind a lost one
    until it is repaired; over a lossy link that stalled the channel past the watchdog again
    and again. A best-effort reader of a reliable writer takes what arrives, at once; the
    writers stay reliable, so a reliable observer (the recorder) still gets everything."""
    if mode == 'lockstep':
        return LOCKSTEP_READER
    q = REALTIME_NEWEST if newest else REALTIME
    return best_effort(q) if (fresh or reliability == 'best_effort') else q
