"""Replaying a bag: the recorded bytes, with the recorded timing (or stepped).

Options as ``ros2 bag play``: rate, /clock, loop, topic selection, start offset, remapping,
start paused. ``step=True`` releases each message only once every matched subscriber has
acknowledged the previous one (reliable delivery), so every topic arrives complete and in the
recorded order. A consumer reading with KEEP_ALL history (as the lock-step nodes do) therefore
takes every message, and a lock-step consumer is driven identically every time.

Timing (not stepped): the schedule is fixed when the first message goes out. A message recorded
``dt`` after the start (the first message, or the start offset) is due ``dt / rate`` after that
moment. A player that falls behind (a stall: the machine, a garbage collection) publishes what is
due at once and is back on that schedule, as ``ros2 bag play`` does; it never moves the
schedule. Lateness is taken against it after each publish, so the report shows a stall: its
maximum and the messages more than 5 ms late, beside p50 and p99 (one 20 ms stall in 10 s of two
1 kHz topics puts 40 messages behind, 0.2 % of them: under the p99). Before the first message,
:meth:`Player.warm_up` moves out of the loop what would be one stall inside it, as the nodes of
the testbed warm up before any endpoint.
"""

from __future__ import annotations

import gc
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from teleop_ros.msgtypes import message_class as get_message
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from .errors import BagError
from .reader import BagReader

__all__ = ['PlayOptions', 'Player', 'parse_remaps', 'LATE_S']

#: a message this much behind its schedule counts as late in the report [s]
LATE_S = 0.005

# transient-local offered: matches volatile readers and the lock-step nodes' transient-local ones
PLAY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass
class PlayOptions:
    rate: float = 1.0
    clock_hz: float | None = None
    loop: bool = False
    topics: Sequence[str] = ()
    exclude: Sequence[str] = ()
    start_offset_s: float = 0.0
    remap: dict[str, str] = field(default_factory=dict)
    start_paused: bool = False
    step: bool = False
    wait_for_subscribers_s: float = 5.0
    min_subscribers: int = 1


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for it in items:
        if ':=' not in it:
            raise BagError('--remap', f'{it!r} is not from:=to')
        a, b = it.split(':=', 1)
        out['/' + a.lstrip('/')] = '/' + b.lstrip('/')
    return out


class Player(Node):
    def __init__(self, bag: str | Path, opts: PlayOptions,
                 stop: threading.Event | None = None, **kwargs: object) -> None:
        super().__init__('teleop_player', **kwargs)
        #: set from outside (a signal): playing ends after the message in flight
        self.stop = stop if stop is not None else threading.Event()
        if opts.rate <= 0:
            raise BagError('--rate', f'{opts.rate} must be > 0')
        self.opts = opts
        reader = BagReader(bag)
        types = reader.topics()
        chosen = {('/' + t.lstrip('/')) for t in opts.topics}
        excluded = {('/' + t.lstrip('/')) for t in opts.exclude}
        for t in chosen | excluded:
            if t not in types:
                raise BagError(bag, f'topic {t} is not in the bag (it has: {", ".join(sorted(types))})')
        keep = [t for t in types if (not chosen or t in chosen) and t not in excluded]
        # a topic whose type this install lacks (tf2_msgs: not among the PyPI wheels) cannot be
        # published: skipped with a warning, as ros2 bag play does; asked for by name, an error
        classes, self.skipped = {}, []
        for t in keep:
            try:
                classes[t] = get_message(types[t])
            except ValueError:
                if t in chosen:
                    raise BagError(bag, f'topic {t} has type {types[t]}, which is not installed '
                                   'here, so it cannot be played') from None
                self.skipped.append(t)
        if self.skipped:
            self.get_logger().warn('not playing ' + ', '.join(
                f'{t} ({types[t]}: not installed)' for t in self.skipped))
        keep = [t for t in keep if t in classes]
        self.messages = [(m.log_time_ns, m.topic, m.data) for m in reader.raw(topics=keep)]
        if not self.messages:
            raise BagError(bag, 'no messages to play')
        self.t_first = self.messages[0][0] + int(opts.start_offset_s * 1e9)
        self.messages = [m for m in self.messages if m[0] >= self.t_first]
        self.pubs = {t: self.create_publisher(classes[t], opts.remap.get(t, t), PLAY_QOS)
                     for t in keep}
        self.clock_pub = self.create_publisher(Clock, '/clock', 10) if opts.clock_hz else None
        self.resumed = threading.Event()
        if not opts.start_paused:
            self.resumed.set()
        self.create_service(Trigger, '~/resume', self._resume)
        self.lateness: list[float] = []
        self.published = 0

    def _resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.resumed.set()
        response.success, response.message = True, 'playing'
        return response

    def wait_for_subscribers(self) -> None:
        deadline = time.monotonic() + self.opts.wait_for_subscribers_s
        while time.monotonic() < deadline and not self.stop.is_set():
            if all(p.get_subscription_count() >= self.opts.min_subscribers
                   for p in self.pubs.values()):
                return
            time.sleep(0.02)

    def warm_up(self) -> None:
        """Before the first message: collect the start-up garbage and freeze what is left
        (the bag's messages, the imported modules: about 70,000 objects), so that no full
        collection traverses them inside the timed loop. One costs 60-120 ms here (measured
        with the 10 s bag of the bench loaded) and would come as a single stall: allocations
        while playing (the executor's callbacks in the spin thread, say) count towards it, and
        start-up leaves the counters part way. What play allocates is still collected."""
        gc.collect()
        gc.freeze()

    def play(self) -> None:
        """Play once (or forever with loop); blocks. Spin the node in another thread."""
        while not self.resumed.wait(0.1):
            if self.stop.is_set():
                return
        self.warm_up()
        try:
            while not self.stop.is_set():
                self._play_once()
                if not self.opts.loop:
                    return
        finally:
            gc.unfreeze()

    def _play_once(self) -> None:
        # the schedule, fixed here for the whole pass: message i is due at t0_wall + its bag
        # time from t_first over the rate; a late message never moves it
        t0_wall = time.monotonic()
        next_clock = 0.0
        period = 1.0 / self.opts.clock_hz if self.opts.clock_hz else None
        for log_ns, topic, data in self.messages:
            if self.stop.is_set():
                return
            bag_dt = (log_ns - self.t_first) * 1e-9
            target = t0_wall + bag_dt / self.opts.rate
            if not self.opts.step:
                while True:
                    now = time.monotonic()
                    # /clock ticks that are due, but never past the message about to go out:
                    # a late loop must not run the clock ahead of the data (or past the end)
                    if (period is not None and now - t0_wall >= next_clock
                            and next_clock <= bag_dt / self.opts.rate):
                        self._publish_clock(self.t_first + int(next_clock * self.opts.rate * 1e9))
                        next_clock += period
                        continue
                    if now >= target:
                        break
                    wait = target - now
                    if period is not None:
                        wait = min(wait, t0_wall + next_clock - now)
                    if wait > 0.0005:
                        time.sleep(min(wait - 0.0003, 0.1))  # sleep most of it, spin the rest
                    if self.stop.is_set():
                        return
            elif period is not None:
                self._publish_clock(log_ns)
            pub = self.pubs[topic]
            pub.publish(data)
            self.published += 1
            if self.opts.step:
                for _ in range(100):  # at most 10 s, as before, in slices a signal can end
                    if pub.wait_for_all_acked(Duration(seconds=0.1)) or self.stop.is_set():
                        break
            else:
                self.lateness.append(time.monotonic() - target)

    def _publish_clock(self, t_ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def lateness_stats(self) -> dict[str, float]:
        """Lateness against the schedule fixed at the first message [ms]: p50, p99, max, and
        ``late``: the messages more than :data:`LATE_S` behind it."""
        if not self.lateness:
            return {}
        a = np.array(self.lateness) * 1e3
        return {'p50_ms': float(np.median(a)), 'p99_ms': float(np.percentile(a, 99)),
                'max_ms': float(a.max()), 'late': int(np.sum(a > LATE_S * 1e3)),
                'messages': int(a.size)}

    def report(self) -> str:
        """One line: what was played and how late, against the fixed schedule."""
        stats = self.lateness_stats()
        line = f'played {self.published} messages'
        if stats:
            line += (f"; lateness against the schedule: p50 {stats['p50_ms']:.3f} ms, "
                     f"p99 {stats['p99_ms']:.3f} ms, max {stats['max_ms']:.3f} ms, "
                     f"{stats['late']} messages more than {LATE_S * 1e3:g} ms late")
        return line
