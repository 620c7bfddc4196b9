"""Communication delay profiles d(t) and the delay line that applies them.

Profiles (all times in s): constant, sum of sinusoids, piecewise-linear trace from a CSV file,
and seeded bounded jitter on top of another profile. Each reports its bound ``d_bar`` (the
constant of Assumption 1) and its maximum rate ``max rate`` [s/s].

Delay line semantics (REPRODUCTION.md):

* ``sample`` (the paper's): the receiver at time t sees the sender's newest sample with stamp
  ``<= t - d(t)``, i.e. ``q_sd(t) = q_m(t - d_m(t))`` on the sample grid; before any sample is
  that old it sees the sender's initial state.
* ``packet`` (a real network's): the message sent at s arrives at ``s + d(s)``, is lost with a
  seeded probability, and is delivered either in FIFO order (a message never overtakes an
  earlier one) or as it arrives (reordering). The receiver holds the last delivered message.

:class:`DelayLine` is the streaming form (the ROS relay pushes messages and asks what is visible
now); :func:`visible_indices` gives, for a whole run on a fixed grid, the index of the sample
visible at each receive step, by exactly the same comparisons.
"""

from __future__ import annotations

import bisect
import csv
import heapq
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt
from numba import njit

from .errors import ScenarioError

__all__ = ['DelayProfile', 'ConstantDelay', 'SinusoidDelay', 'TraceDelay', 'JitterDelay', 'ScaledDelay',
           'DelayLine', 'visible_indices', 'lookahead_steps', 'TOLERANCE_S', 'block_uniform']

Arr = npt.NDArray[np.float64]
#: Stamps within this of the cut-off count as old enough (guards float rounding on the grid).
TOLERANCE_S = 1e-9
_BLOCK = 1024
_GRID_BLOCK = 4096


def block_uniform(seed: int, start: int, count: int) -> Arr:
    """Uniform [0, 1) numbers ``start .. start+count-1`` of a seeded stream, reproducible in any
    chunking (blocks of 1024 drawn from ``default_rng([seed, block])``)."""
    out = np.empty(count)
    i = 0
    while i < count:
        block, off = divmod(start + i, _BLOCK)
        vals = np.random.default_rng([seed, block]).random(_BLOCK)
        take = min(_BLOCK - off, count - i)
        out[i:i + take] = vals[off:off + take]
        i += take
    return out


class DelayProfile:
    """A delay d(t) >= 0 [s] with a known bound, lower bound and maximum rate."""

    bound: float
    lower: float = 0.0  # a profile that does not know its lower bound claims none
    max_rate: float

    def __call__(self, t: npt.ArrayLike) -> Any:
        arr = np.asarray(t, dtype=np.float64)
        out = np.maximum(self._eval(np.atleast_1d(arr)), 0.0)
        return float(out[0]) if arr.ndim == 0 else out

    def at(self, t: float) -> float:
        """d(t) [s] at one time, for a node on the wall clock (real time): the same formula in
        plain Python where a profile has one (a sinusoid's may differ from ``self(t)`` in the
        last bit: ``math.sin`` is not NumPy's), else ``float(self(t))``. Lock-step nodes use
        :meth:`on_grid`, which gives ``self``'s very numbers."""
        return float(self(t))

    def on_grid(self, step: int, period_s: float) -> float:
        """d(step * period_s) [s], the value ``self(step * period_s)`` gives, from a cached
        block of 4,096 grid times (one array evaluation instead of one per step: a node that
        asks at every control step spends a few us, not tens)."""
        block, i = divmod(step, _GRID_BLOCK)
        cache = self.__dict__.get('_grid')
        if cache is None or cache[0] != (block, period_s):
            start = block * _GRID_BLOCK
            values = self(np.arange(start, start + _GRID_BLOCK) * period_s)
            cache = self._grid = ((block, period_s), values.tolist())
        return cache[1][i]

    def _eval(self, t: Arr) -> Arr:
        raise NotImplementedError

    def describe(self) -> str:
        return (f'{type(self).__name__}(lower {self.lower:.4g} s, bound {self.bound:.4g} s, '
                f'max rate {self.max_rate:.4g} s/s)')


class ConstantDelay(DelayProfile):
    """d(t) = value [s]."""

    def __init__(self, value_s: float) -> None:
        if not (math.isfinite(value_s) and value_s >= 0.0):
            raise ScenarioError('delay.offset_s', value_s, 'a finite number >= 0 [s]')
        self.value = float(value_s)
        self.bound, self.lower, self.max_rate = self.value, self.value, 0.0

    def _eval(self, t: Arr) -> Arr:
        return np.full(t.shape, self.value)

    def at(self, t: float) -> float:
        return self.value


class SinusoidDelay(DelayProfile):
    """d(t) = offset + sum_i A_i sin(w_i t + phi_i) [s]; bound offset + sum |A_i|."""

    def __init__(self, offset_s: float, amplitudes_s: Sequence[float],
                 frequencies_rad_s: Sequence[float], phases_rad: Sequence[float]) -> None:
        a = np.asarray(amplitudes_s, dtype=np.float64)
        w = np.asarray(frequencies_rad_s, dtype=np.float64)
        ph = np.asarray(phases_rad, dtype=np.float64)
        if not (a.shape == w.shape == ph.shape and a.ndim == 1):
            raise ScenarioError('delay.amplitudes_s', list(amplitudes_s),
                                'amplitudes, frequencies and phases of equal length')
        if offset_s - float(np.sum(np.abs(a))) < 0.0:
            raise ScenarioError('delay.offset_s', offset_s,
                                f'>= sum of |amplitudes| = {np.sum(np.abs(a)):g} s, so that d >= 0')
        self.offset, self.a, self.w, self.ph = float(offset_s), a, w, ph
        # the terms as plain floats, for :meth:`at`
        self._terms = list(zip(a.tolist(), w.tolist(), ph.tolist()))
        self.bound = self.offset + float(np.sum(np.abs(a)))
        self.lower = self.offset - float(np.sum(np.abs(a)))
        self.max_rate = float(np.sum(np.abs(a * w)))

    def _eval(self, t: Arr) -> Arr:
        out = np.full(t.shape, self.offset)
        for a, w, ph in zip(self.a, self.w, self.ph):
            out = out + a * np.sin(w * t + ph)
        return out

    def at(self, t: float) -> float:
        out = self.offset
        for a, w, ph in self._terms:
            out = out + a * math.sin(w * t + ph)
        return max(out, 0.0)


class TraceDelay(DelayProfile):
    """Piecewise-linear d(t) through (t_i, d_i) points, held constant outside them.

    ``from_csv`` reads two columns ``t_s, delay_s`` (a header line is optional; lines starting
    with ``#`` are comments).
    """

    def __init__(self, times_s: Sequence[float], delays_s: Sequence[float],
                 source: str = 'trace') -> None:
        t = np.asarray(times_s, dtype=np.float64)
        d = np.asarray(delays_s, dtype=np.float64)
        if t.ndim != 1 or t.shape != d.shape or t.size < 1:
            raise ScenarioError(source, f'{t.size} times, {d.size} delays',
                                'at least one (t, delay) row')
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))):
            raise ScenarioError(source, 'non-finite value', 'finite times and delays')
        if np.any(np.diff(t) <= 0.0):
            raise ScenarioError(source, 'times not strictly increasing',
                                'strictly increasing times')
        if np.any(d < 0.0):
            raise ScenarioError(source, float(d.min()), 'delays >= 0 [s]')
        self.t, self.d = t, d
        self.bound, self.lower = float(d.max()), float(d.min())
        self.max_rate = float(np.max(np.abs(np.diff(d) / np.diff(t)))) if t.size > 1 else 0.0

    @classmethod
    def from_csv(cls, path: str | Path) -> 'TraceDelay':
        p = Path(path)
        if not p.is_file():
            raise ScenarioError('delay.trace_file', str(path), 'an existing CSV file')
        times, delays = [], []
        header = False
        with p.open(newline='') as fh:
            for lineno, row in enumerate(csv.reader(fh), start=1):
                if not row or row[0].strip().startswith('#'):
                    continue
                try:
                    tv, dv = float(row[0]), float(row[1])
                except (ValueError, IndexError):
                    if not header and not times:
                        header = True
                        continue  # one header line before the data (comments may precede it)
                    raise ScenarioError(f'{p.name} line {lineno}', ','.join(row),
                                        'two numbers: t_s, delay_s') from None
                times.append(tv)
                delays.append(dv)
        return cls(times, delays, source=f'delay.trace_file {p.name}')

    def _eval(self, t: Arr) -> Arr:
        return np.interp(t, self.t, self.d)


class JitterDelay(DelayProfile):
    """``base(t)`` plus seeded jitter in [-amplitude, amplitude] [s], linear between knots
    ``correlation_s`` apart: bounded (bound base + amplitude) with a bounded rate."""

    def __init__(self, base: DelayProfile, amplitude_s: float, correlation_s: float,
                 seed: int) -> None:
        if not (math.isfinite(amplitude_s) and amplitude_s >= 0.0):
            raise ScenarioError('delay.jitter_amplitude_s', amplitude_s, 'a number >= 0 [s]')
        if not (math.isfinite(correlation_s) and correlation_s > 0.0):
            raise ScenarioError('delay.jitter_correlation_s', correlation_s, 'a number > 0 [s]')
        self.base, self.amp, self.corr, self.seed = base, float(amplitude_s), float(correlation_s), int(seed)
        self.bound = base.bound + self.amp
        self.lower = max(base.lower - self.amp, 0.0)
        self.max_rate = base.max_rate + 2.0 * self.amp / self.corr

    def _eval(self, t: Arr) -> Arr:
        u = np.clip(t, 0.0, None) / self.corr
        k = np.floor(u).astype(np.int64)
        k0 = int(k.min()) if k.size else 0
        count = (int(k.max()) - k0 + 2) if k.size else 2
        knots = self.amp * (2.0 * block_uniform(self.seed, k0, count) - 1.0)
        frac = u - k
        return self.base(t) + knots[k - k0] * (1.0 - frac) + knots[k - k0 + 1] * frac


class ScaledDelay(DelayProfile):
    """``factor * base(t)``: bound and rate scale with it (the sweeps' delay_scale)."""

    def __init__(self, base: DelayProfile, factor: float) -> None:
        if not (math.isfinite(factor) and factor >= 0.0):
            raise ScenarioError('delay.scale', factor, 'a finite number >= 0')
        self.base, self.factor = base, float(factor)
        self.bound, self.max_rate = base.bound * self.factor, base.max_rate * self.factor
        self.lower = base.lower * self.factor

    def _eval(self, t: Arr) -> Arr:
        return self.factor * self.base(t)

    def at(self, t: float) -> float:
        return max(self.factor * self.base.at(t), 0.0)


def lookahead_steps(profile: DelayProfile, period_s: float) -> int:
    """How many control periods ahead a receiver's sample is known: the largest L such that
    a sample sent after t_k can never be visible at t_k+L (it arrives at or after
    t_k+1 + d_min > t_k+L + the tolerance), from the profile's lower bound d_min, for both
    semantics, any loss and either ordering. 0 when d_min is zero (no lookahead). A margin of
    1 ns covers the rounding of d(t) near its bound."""
    x = (profile.lower - TOLERANCE_S - 1e-9) / period_s
    return max(0, int(math.ceil(x))) if math.isfinite(x) else 0


class DelayLine:
    """Streaming delay line for one direction.

    ``push(stamp, payload)`` as the sender's messages come in; ``visible(now)`` returns the
    (stamp, payload) the receiver sees at ``now`` (``initial`` before anything is visible).
    The history is bounded: a sample older than the one visible can never be visible again
    (with ``sample`` semantics and a delay rate below 1) and is dropped; ``capacity`` bounds
    what is kept regardless, sized from the profile's bound.
    """

    def __init__(self, profile: DelayProfile, initial: Any, *, semantics: str = 'sample',
                 period_s: float = 1e-3, loss_probability: float = 0.0, ordering: str = 'fifo',
                 seed: int = 0) -> None:
        if semantics not in ('sample', 'packet'):
            raise ScenarioError('delay.semantics', semantics, "'sample' or 'packet'")
        if ordering not in ('fifo', 'reorder'):
            raise ScenarioError('delay.packet.ordering', ordering, "'fifo' or 'reorder'")
        if not 0.0 <= loss_probability < 1.0:
            raise ScenarioError('delay.packet.loss_probability', loss_probability, 'in [0, 1)')
        self.profile, self.semantics, self.ordering = profile, semantics, ordering
        self.loss, self.seed = float(loss_probability), int(seed)
        self.capacity = int(math.ceil(profile.bound / period_s)) + 8
        self._held: tuple[float, Any] = (-math.inf, initial)
        self._stamps: list[float] = []                   # sample: stamps, increasing
        self._payloads: list[Any] = []
        self._heap: list[tuple[float, int, float, Any]] = []  # packet: (arrival, seq, stamp, payload)
        self._seq = 0
        self._last_arrival = -math.inf
        self.sent = self.lost = self.delivered = 0

    def push(self, stamp: float, payload: Any, delay: float | None = None) -> None:
        """Send ``payload`` at ``stamp`` [s]; ``delay``: the profile's d(stamp) [s] if the
        caller has it (packet semantics use it)."""
        self.sent += 1
        if self.semantics == 'sample':
            if self._stamps and stamp < self._stamps[-1]:
                return  # out of order on the sender side: keep the grid monotone
            self._stamps.append(stamp)
            self._payloads.append(payload)
            if len(self._stamps) > 4 * self.capacity:
                drop = len(self._stamps) - 4 * self.capacity
                del self._stamps[:drop], self._payloads[:drop]
            return
        seq = self._seq
        self._seq += 1
        if self.loss > 0.0 and block_uniform(self.seed, seq, 1)[0] < self.loss:
            self.lost += 1
            return
        arrival = stamp + (float(self.profile(stamp)) if delay is None else delay)
        if self.ordering == 'fifo':
            arrival = max(arrival, self._last_arrival)
            self._last_arrival = arrival
        heapq.heappush(self._heap, (arrival, seq, stamp, payload))

    def visible(self, now: float, delay: float | None = None) -> tuple[float, Any]:
        """(stamp, payload) seen by the receiver at ``now``; stamp -inf means the initial state.
        ``delay``: the profile's d(now) [s] if the caller has it (:meth:`DelayProfile.on_grid`)."""
        if self.semantics == 'sample':
            d = float(self.profile(now)) if delay is None else delay
            cutoff = now - d + TOLERANCE_S
            k = bisect.bisect_right(self._stamps, cutoff) - 1
            if k >= 0:
                self._held = (self._stamps[k], self._payloads[k])
                self.delivered += 1
                del self._stamps[:k], self._payloads[:k]  # older ones are never visible again
            return self._held
        while self._heap and self._heap[0][0] <= now + TOLERANCE_S:
            _, _, stamp, payload = heapq.heappop(self._heap)
            self._held = (stamp, payload)
            self.delivered += 1
        return self._held


@njit(cache=True)
def _k_visible_sorted(send, cutoff, out):
    """``maximum.accumulate(searchsorted(send, cutoff, 'right') - 1)`` for sorted ``send``
    and finite ``cutoff``, by one walk along both: the cutoffs of a run rise almost
    monotonically, so the walk is linear (the binary searches were a third of a batch
    scenario's set-up)."""
    j, best, n = 0, -1, send.shape[0]
    for i in range(cutoff.shape[0]):
        c = cutoff[i]
        while j < n and send[j] <= c:
            j += 1
        while j > 0 and send[j - 1] > c:
            j -= 1
        if j - 1 > best:
            best = j - 1
        out[i] = best


def visible_indices(profile: DelayProfile, send_times: Arr, recv_times: Arr, *,
                    semantics: str = 'sample', loss_probability: float = 0.0,
                    ordering: str = 'fifo', seed: int = 0) -> npt.NDArray[np.int64]:
    """For each receive time, the index of the sent sample the receiver sees (-1: the initial
    state). Same comparisons as :class:`DelayLine`, for a whole run at once."""
    send_times = np.asarray(send_times, dtype=np.float64)
    recv_times = np.asarray(recv_times, dtype=np.float64)
    if semantics == 'sample':
        cutoff = recv_times - profile(recv_times) + TOLERANCE_S
        if (send_times.ndim == cutoff.ndim == 1 and np.all(np.isfinite(cutoff))
                and np.all(send_times[1:] >= send_times[:-1])):
            out = np.empty(cutoff.shape, dtype=np.int64)
            _k_visible_sorted(send_times, cutoff, out)
            return out
        idx = np.searchsorted(send_times, cutoff, side='right') - 1
        # DelayLine keeps the newest it has shown: the index never goes back
        return np.maximum.accumulate(idx)
    if semantics != 'packet':
        raise ScenarioError('delay.semantics', semantics, "'sample' or 'packet'")
    n = send_times.size
    keep = np.ones(n, dtype=bool)
    if loss_probability > 0.0:
        keep = block_uniform(seed, 0, n) >= loss_probability
    seqs = np.nonzero(keep)[0]
    arrival = send_times[seqs] + profile(send_times[seqs])
    if ordering == 'fifo':
        arrival = np.maximum.accumulate(arrival) if arrival.size else arrival
        order = np.arange(seqs.size)
    else:
        order = np.lexsort((seqs, arrival))
    arr_sorted = arrival[order]
    pos = np.searchsorted(arr_sorted, recv_times + TOLERANCE_S, side='right') - 1
    out = np.full(recv_times.shape, -1, dtype=np.int64)
    ok = pos >= 0
    out[ok] = seqs[order[pos[ok]]]
    return out
