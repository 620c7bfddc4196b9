"""Property-based fuzzing of every node type's message handling (hypothesis).

Each node is built in an rclpy context of its own and given generated messages through its
subscription callbacks, as the executor would, with its publishers captured. Every message is
either valid, invalid in one known way (wrong joint count or names, NaN or Inf, beyond the
limits, stamp going backwards, wrong clock, bytes that are not a message), or arbitrary (any
floats, names and stamps). The nodes read raw subscriptions: every message is given to them
serialized, and what they publish is decoded again.
Properties: no exception; every output finite and within the torque limits; every known-bad
message rejected and counted (exactly); a lock-step node still answers every step once.
At least 10,000 messages per node type (asserted).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from geometry_msgs.msg import WrenchStamped
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from delay_channel.relay_node import Relay
from helpers import localhost_context
from plant_sim.plant_node import PlantSim
from reliability_report import record
from teleop_core.scenario import load_scenario
from teleop_ros.controller_node import ControllerNode
from teleop_ros.conversions import joint_names, make_joint_state, make_wrench, to_stamp
from teleop_ros.lockstep_input import WRENCH_NAMES
from teleop_ros.params import scenario_params
from teleop_ros.validation import REASONS
from teleop_ros import wire

N = 2
LIMIT = 100.0  # safety.torque_limit_nm (the default)
BAD = ('joint_count', 'joint_names', 'non_finite', 'out_of_limits', 'stamp_backwards',
       'wrong_clock', 'undecodable')
KINDS = ('valid',) * 4 + BAD + ('arbitrary',)
MIN_MESSAGES = 10_000

any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
event = st.tuples(st.sampled_from(KINDS), st.integers(0, 2**31), st.lists(any_float, max_size=5),
                  st.sampled_from(['', 'x', 'master_joint1', 'slave_joint2', '\u00e9\u00df', 'a' * 300]))
events = st.lists(event, min_size=40, max_size=120)

_ctx: Context | None = None


@pytest.fixture(scope='module', autouse=True)
def context():
    # nothing is spun, so no message leaves the process; the participants still announce
    # themselves, so: a domain no other test takes (conftest hands out 100..232), on localhost
    global _ctx
    with localhost_context(97) as _ctx:
        yield _ctx
    _ctx = None


def _params(mode: str, extra: tuple[str, ...] = ()) -> list[Parameter]:
    scn = load_scenario('paper', ['duration_s=1000', f'graph.mode={mode}', *extra])
    return [Parameter(k, value=v) for k, v in scenario_params(scn).items()
            if not (isinstance(v, list) and not v)]


DECODE = {JointState: wire.decode_joint_state, WrenchStamped: wire.decode_wrench}


def _capture(pub: Any, sink: list) -> None:
    """What ``pub`` publishes, decoded (the nodes publish serialized bytes)."""
    decode = DECODE.get(pub.msg_type, lambda b: b)
    pub.publish = lambda m: sink.append(decode(m) if isinstance(m, bytes) else m)


def _wire(msg: Any) -> bytes:
    """A message as a raw subscription delivers it."""
    return msg if isinstance(msg, bytes) else serialize_message(msg)


def _junk(seed: int) -> bytes:
    """Bytes that are not a message: empty, cut short, or no CDR at all."""
    whole = serialize_message(make_joint_state(['a', 'b'], 0.001, np.ones(2), np.ones(2)))
    return [b'', b'\x00\x01', whole[:4 + seed % (len(whole) - 60)],
            b'\x00\x01\x00\x00' + b'\xff' * (seed % 40), bytes([7]) * (seed % 64)][seed % 5]


class Counts:
    def __init__(self) -> None:
        self.messages = 0  # delivered to a callback
        self.bad = 0
        self.arbitrary = 0
        self.kinds: dict[str, int] = {}
        self.crashes = 0  # callbacks that raised (measured by _call; each example asserts 0)
        self.first_crash = ''
        self.outputs = 0  # outputs checked (finite, within the limits)
        self.bad_outputs = 0  # of which failed the check (each example asserts 0)

    def call(self, fn: Any, *args: Any) -> None:
        """Deliver to a node's callback; an exception is a crash, counted (never raised
        here: :meth:`check` fails the example with the first one's traceback)."""
        try:
            fn(*args)
        except Exception:  # noqa: BLE001  counted, and the example fails on it
            self.crashes += 1
            if not self.first_crash:
                import traceback
                self.first_crash = traceback.format_exc()

    def output(self, ok: bool) -> None:
        """One output checked: ``ok`` when finite and within the limits."""
        self.outputs += 1
        self.bad_outputs += not ok

    def check(self) -> None:
        assert self.crashes == 0, f'{self.crashes} callbacks raised; the first:\n{self.first_crash}'
        assert self.bad_outputs == 0, f'{self.bad_outputs} of {self.outputs} outputs bad'

    def add(self, kind: str, delivered: int = 1) -> None:
        self.messages += delivered
        self.kinds[kind] = self.kinds.get(kind, 0) + 1
        if kind in BAD:
            self.bad += 1
        elif kind == 'arbitrary':
            self.arbitrary += 1


TOTALS: dict[str, Counts] = {}


def _check_rejections(guard: Any, c: Counts, before: int) -> None:
    c.check()
    got = guard.total_rejected - before
    assert c.bad <= got <= c.bad + c.arbitrary, (got, c.bad, c.arbitrary)
    assert {r for _, r in guard.rejected} <= set(REASONS)


# ---- message makers: a valid message, then one mutation
def _js(names: list[str], t: float, q: Any, qd: Any, eff: Any = None) -> JointState:
    return make_joint_state(names, t, np.asarray(q), np.asarray(qd),
                            None if eff is None else np.asarray(eff))


def _combine(state: JointState, wrench: WrenchStamped | None = None) -> JointState:
    """A lock-step input (teleop_ros.lockstep_input) of a state and a wrench, each as given
    (mutated or not)."""
    w = wrench or make_wrench('tool', 0.0, np.array([0.5, -0.5]))
    f, tq = w.wrench.force, w.wrench.torque
    msg = JointState()
    msg.header.stamp = state.header.stamp
    msg.name = [*state.name, *WRENCH_NAMES]
    msg.position = [*state.position, f.x, f.y, f.z]
    msg.velocity = [*state.velocity, 0.0, 0.0, 0.0]
    msg.effort = [*state.effort, tq.x, tq.y, tq.z]
    return msg


def _mutate_js(msg: JointState, kind: str, seed: int, vals: list[float], name: str,
               wrong_clock_t: float, backwards_t: float, field: str = 'position') -> JointState:
    rng = np.random.default_rng(seed)
    i = int(rng.integers(N))
    if kind == 'joint_count':
        k = [0, 1, 3, 4][seed % 4]
        setattr(msg, field, [0.1] * k)
    elif kind == 'joint_names':
        msg.name = [name or 'x', 'wrong'] if seed % 2 else list(reversed(msg.name))
    elif kind == 'non_finite':
        arr = list(getattr(msg, field))
        arr[i] = [math.nan, math.inf, -math.inf][seed % 3]
        setattr(msg, field, arr)
    elif kind == 'out_of_limits':
        arr = list(getattr(msg, field))
        arr[i] = (1.0 if seed % 2 else -1.0) * 10 ** (3 + seed % 200)
        setattr(msg, field, arr)
    elif kind == 'stamp_backwards':
        msg.header.stamp = to_stamp(backwards_t)
    elif kind == 'wrong_clock':
        msg.header.stamp = to_stamp(wrong_clock_t)
        if seed % 4 == 3:
            msg.header.stamp.nanosec = 2**32 - 1  # not a valid builtin_interfaces/Time
    elif kind == 'arbitrary':  # arbitrary content, the stamp kept
        msg.position = vals
        msg.velocity = list(reversed(vals))
        msg.effort = vals[:N]
        msg.name = [name] * (seed % 3)
    return msg


def _wrong_clock_lockstep(seed: int, t: float, tc: float) -> float:
    # a wall-clock stamp, a stamp off the step grid, or one past the run
    return [1.8e9 + seed % 1000, t + tc / 3.0, 1000.0 + 2.0 + seed % 50][seed % 3]


# ---------------------------------------------------------------- controllers, lock-step
@settings(max_examples=55, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(evts=events, side=st.sampled_from(['master', 'slave']), combined=st.booleans())
def _fuzz_controller_lockstep(evts, side, combined):
    # combined: the state and wrench of a step in one message (graph.lockstep_input)
    node = ControllerNode(side, context=_ctx, parameter_overrides=_params(
        'lockstep', (f'graph.lockstep_input={str(combined).lower()}',)))
    out: list[JointState] = []
    _capture(node.pub, out)
    c = Counts()
    tc = node.tc
    names, rnames = joint_names(side, N), joint_names('master' if side == 'slave' else 'slave', N)
    try:
        for k, (kind, seed, vals, name) in enumerate(evts):
            t = k * tc
            which = seed % 3  # the input this event concerns
            state = _js(names, t, [0.3, 0.2], [0.1, -0.1], [0.0, 0.0])
            wrench = make_wrench('tool', t, np.array([0.5, -0.5]))
            remote = _js(rnames, max(0.0, t - 0.3), [0.4, 0.1], [0.0, 0.0], [0.0, 0.0])
            extra = None
            if kind in ('stamp_backwards', 'wrong_clock') and which != 2:
                # an extra message besides this step's own (the relay's stream is by count, so
                # extra remote messages are not injected; see docs/reliability.md)
                bad = _js(names, t, [0.3, 0.2], [0.1, -0.1]) if which == 0 else \
                    make_wrench('tool', t, np.array([0.5, -0.5]))
                when = _wrong_clock_lockstep(seed, t, tc) if kind == 'wrong_clock' else \
                    (k - 1 - seed % max(k, 1)) * tc
                if kind == 'stamp_backwards' and k == 0:
                    when = 0.0  # a duplicate of step 0, sent after it
                bad.header.stamp = to_stamp(when)
                extra = (which, bad)
            elif kind != 'valid':
                if which == 0:
                    state = _mutate_js(state, kind, seed, vals, name, 0.0, 0.0,
                                       'velocity' if seed % 2 else 'position')
                    if kind in ('stamp_backwards', 'wrong_clock'):
                        state.header.stamp = to_stamp(t)
                elif which == 1:
                    if kind == 'arbitrary':
                        f = (vals + [0.0, 0.0, 0.0])[:3]
                        wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = f
                    elif kind == 'non_finite':
                        wrench.wrench.torque.z = math.nan
                    elif kind == 'out_of_limits':
                        wrench.wrench.force.y = -1e7
                    elif combined and kind in ('joint_names', 'joint_count'):
                        # the input's layout: its wrench entries
                        wrench = 'names' if kind == 'joint_names' else 'count'
                    else:
                        kind = 'valid'  # counts/names have no meaning for a wrench
                else:
                    wb = max(0.0, t - 0.3)
                    remote = _mutate_js(remote, kind, seed, vals, name,
                                        _wrong_clock_lockstep(seed, t, tc), wb)
                    if kind == 'stamp_backwards':
                        if node.guard.last_stamp.get(node.topic_remote, 0) <= 0:
                            kind = 'valid'  # nothing accepted yet to go back from
                        else:
                            remote.header.stamp = to_stamp(node.guard.last_stamp[node.topic_remote]
                                                           * 1e-9 - tc)
            order = [(0, state), (1, wrench), (2, remote)]
            if combined:
                layout = wrench if isinstance(wrench, str) else None
                order = [(0, _combine(state, None if layout else wrench)), (2, remote)]
                if layout == 'names':
                    order[0][1].name = [*state.name, 'wrench/x', 'wrench/z', 'wrench/y']
                elif layout == 'count':
                    order[0][1].effort = [0.0] * (seed % 3)
                if extra is not None:  # an extra input, with the bad stamp
                    bad = extra[1]
                    extra = (0, _combine(bad) if extra[0] == 0 else
                             _combine(_js(names, 0.0, [0.3, 0.2], [0.1, -0.1]), bad))
                    extra[1].header.stamp = bad.header.stamp
            if kind == 'undecodable':
                extra = (0 if combined and which == 1 else which, _junk(seed))
            if extra is not None:
                order.insert(seed % (len(order) + 1), extra)
            c.add(kind, len(order))
            handlers = (node.on_input if combined else node.on_state, node.on_wrench,
                        node.on_remote)
            for w, msg in order:
                c.call(handlers[w], _wire(msg))
            assert node.next_step == k + 1, f'step {k} not answered once ({kind})'
        assert len(out) == len(evts)  # one command per step, a bad step's the safe torque
        for k, cmd in enumerate(out):
            tau = np.array(cmd.effort)
            c.output(tau.shape == (N,) and bool(np.all(np.isfinite(tau)))
                     and bool(np.all(np.abs(tau) <= LIMIT)))
            assert abs(cmd.header.stamp.sec + cmd.header.stamp.nanosec * 1e-9 - k * tc) < 1e-9
        _check_rejections(node.guard, c, 0)
    finally:
        node.destroy_node()
    _merge('controller (lock-step)', c)


def _merge(key: str, c: Counts) -> None:
    t = TOTALS.setdefault(key, Counts())
    t.messages += c.messages
    t.bad += c.bad
    t.arbitrary += c.arbitrary
    t.crashes += c.crashes
    t.outputs += c.outputs
    t.bad_outputs += c.bad_outputs
    for k, v in c.kinds.items():
        t.kinds[k] = t.kinds.get(k, 0) + v


# ---------------------------------------------------------------- controllers, real time
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(evts=events, side=st.sampled_from(['master', 'slave']))
def _fuzz_controller_realtime(evts, side):
    node = ControllerNode(side, context=_ctx, parameter_overrides=_params('realtime'))
    out: list[JointState] = []
    _capture(node.pub, out)
    c = Counts()
    names, rnames = joint_names(side, N), joint_names('master' if side == 'slave' else 'slave', N)
    topics = (node.topic_state, node.topic_wrench, node.topic_remote)
    t0 = node.get_clock().now().nanoseconds * 1e-9 - 0.05
    answers = 0
    try:
        for k, (kind, seed, vals, name) in enumerate(evts):
            now = node.get_clock().now().nanoseconds * 1e-9
            which = seed % 3
            t = t0 + k * 1e-4  # increasing, within the clock tolerance
            if which == 0:
                msg = _js(names, t, [0.3, 0.2], [0.1, -0.1], [0.0, 0.0])
            elif which == 1:
                msg = make_wrench('tool', t, np.array([0.5, -0.5]))
            else:
                msg = _js(rnames, t - 0.2, [0.4, 0.1], [0.0, 0.0], [0.0, 0.0])
            if which == 1 and kind in ('joint_count', 'joint_names'):
                kind = 'valid'
            last = node.guard.last_stamp.get(topics[which])
            if kind == 'stamp_backwards' and last is None:
                kind = 'valid'
            wrong = [0.0, now + 100.0, now - 1000.0][seed % 3]
            back = (last or 0) * 1e-9 - 1e-3
            if which == 1 and kind in ('non_finite', 'out_of_limits'):
                if kind == 'non_finite':
                    msg.wrench.force.x = math.nan
                else:
                    msg.wrench.force.x = 1e9
            elif which == 1 and kind in ('stamp_backwards', 'wrong_clock'):
                msg.header.stamp = to_stamp(back if kind == 'stamp_backwards' else wrong)
            elif which == 1 and kind == 'arbitrary':
                msg.wrench.force.x = (vals + [0.0])[0]
            elif kind == 'undecodable':
                msg = _junk(seed)  # no stamp to answer: ignored, counted
            elif kind != 'valid':
                msg = _mutate_js(msg, kind, seed, vals, name, wrong, back,
                                 'velocity' if seed % 2 else 'position')
            c.add(kind)
            c.call((node.on_state, node.on_wrench, node.on_remote)[which], _wire(msg))
            answers += which == 0 and kind != 'undecodable'
        assert len(out) == answers  # every local state answered (a bad one with the safe torque)
        for cmd in out:
            tau = np.array(cmd.effort)
            c.output(tau.shape == (N,) and bool(np.all(np.isfinite(tau)))
                     and bool(np.all(np.abs(tau) <= LIMIT)))
        _check_rejections(node.guard, c, 0)
    finally:
        node.destroy_node()
    _merge('controller (real time)', c)


# ---------------------------------------------------------------- plant_sim, lock-step
@settings(max_examples=65, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(evts=events, combined=st.booleans())
def _fuzz_plant_lockstep(evts, combined):
    node = PlantSim(context=_ctx, parameter_overrides=_params(
        'lockstep', (f'graph.lockstep_input={str(combined).lower()}',)))
    js: list[JointState] = []  # what the controllers read: each side's state once a step
    for s in ('master', 'slave'):
        _capture(node.pub_in[s] if combined else node.pub_js[s], js)
        _capture(node.pub_js[s] if combined else node.pub_w[s], [])
        if combined:
            _capture(node.pub_w[s], [])
    _capture(node.pub_clock, [])
    c = Counts()
    tc = node.tc
    try:
        node.publish_step()
        for k, (kind, seed, vals, name) in enumerate(evts):
            t = k * tc
            side = ('master', 'slave')[seed % 2]
            cmds = {s: make_joint_state(joint_names(s, N), t, effort=np.array([1.0, -1.0]))
                    for s in ('master', 'slave')}
            extra = None
            if kind == 'out_of_limits':
                cmds[side].effort = [5e3, -1e300]  # finite: clipped to the limit and counted
                kind = 'saturating'
            elif kind in ('stamp_backwards', 'wrong_clock'):
                bad = make_joint_state(joint_names(side, N), t, effort=np.array([1e6, 1e6]))
                when = (_wrong_clock_lockstep(seed, t, tc) if kind == 'wrong_clock' else
                        (k - 1 - seed % max(k, 1)) * tc if k else 0.0)
                bad.header.stamp = to_stamp(when)
                extra = (side, bad)
            elif kind == 'undecodable':
                extra = (side, _junk(seed))
            elif kind == 'joint_count':
                cmds[side].effort = [0.5] * [0, 1, 3][seed % 3]
            elif kind == 'joint_names':
                cmds[side].name = ['a', 'b']
            elif kind == 'non_finite':
                cmds[side].effort = [math.nan, 1.0] if seed % 2 else [1.0, -math.inf]
            elif kind == 'arbitrary':
                cmds[side].effort = vals
                cmds[side].name = [name] * (seed % 3)
            seq = [(s, cmds[s]) for s in (('master', 'slave') if seed % 3 else ('slave', 'master'))]
            if extra is not None:
                if kind == 'stamp_backwards' and k == 0:
                    seq.insert(1 if extra[0] == seq[0][0] else 2, extra)  # a duplicate, after it
                else:
                    seq.insert(seed % 3, extra)
            c.add(kind, len(seq))
            for s, m in seq:
                c.call(node.on_command, s, _wire(m))
            assert node.plant.k == k + 1, f'step {k} not applied once ({kind})'
        assert len(js) == 2 * (len(evts) + 1)
        for m in js:
            v = np.array([*m.position, *m.velocity, *m.effort])
            c.output(bool(np.all(np.isfinite(v))) and bool(np.all(np.abs(np.array(m.effort)) <= LIMIT)))
        _check_rejections(node.guard, c, 0)
        assert sum(node.saturations.values()) >= 2 * c.kinds.get('saturating', 0)
    finally:
        node.destroy_node()
    _merge('plant_sim (lock-step)', c)


# ---------------------------------------------------------------- plant_sim, real time
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(evts=events)
def _fuzz_plant_realtime(evts):
    node = PlantSim(context=_ctx, parameter_overrides=_params('realtime'))
    js: list[JointState] = []
    for s in ('master', 'slave'):
        _capture(node.pub_js[s], js)
        _capture(node.pub_w[s], [])
    node.last_command_wall = {s: time.monotonic() for s in ('master', 'slave')}
    c = Counts()
    t0 = node.get_clock().now().nanoseconds * 1e-9 - 0.05
    try:
        for k, (kind, seed, vals, name) in enumerate(evts):
            side = ('master', 'slave')[seed % 2]
            now = node.get_clock().now().nanoseconds * 1e-9
            t = t0 + k * 1e-4
            last = node.guard.last_stamp.get(node.topic_cmd[side])
            msg = make_joint_state(joint_names(side, N), t, effort=np.array([2.0, -2.0]))
            if kind == 'out_of_limits':
                msg.effort = [1e4, 3.0]
                kind = 'saturating'
            elif kind == 'stamp_backwards':
                if last is None:
                    kind = 'valid'
                else:
                    msg.header.stamp = to_stamp(last * 1e-9 - 1e-3)
            elif kind == 'wrong_clock':
                msg.header.stamp = to_stamp([0.0, now + 100.0, now - 1000.0][seed % 3])
            elif kind == 'joint_count':
                msg.effort = [0.5] * [0, 1, 3][seed % 3]
            elif kind == 'joint_names':
                msg.name = ['a', 'b']
            elif kind == 'non_finite':
                msg.effort = [math.nan, 1.0]
            elif kind == 'arbitrary':
                msg.effort = vals
            elif kind == 'undecodable':
                msg = _junk(seed)
            c.add(kind)
            c.call(node.on_command, side, _wire(msg))
            if seed % 4 == 0:
                c.call(node.realtime_tick)
        for m in js:
            v = np.array([*m.position, *m.velocity, *m.effort])
            c.output(bool(np.all(np.isfinite(v))) and bool(np.all(np.abs(np.array(m.effort)) <= LIMIT)))
        for tau in node.latest.values():
            c.output(bool(np.all(np.isfinite(tau))) and bool(np.all(np.abs(tau) <= LIMIT)))
        _check_rejections(node.guard, c, 0)
    finally:
        node.destroy_node()
    _merge('plant_sim (real time)', c)


# ---------------------------------------------------------------- relay, both modes
def _valid_forward(m: JointState, names: list[str]) -> bool:
    q, qd = np.array(m.position), np.array(m.velocity)
    return (list(m.name) in ([], names) and q.shape == (N,) and qd.shape == (N,)
            and np.all(np.isfinite(q)) and np.all(np.isfinite(qd)))


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(evts=events, mode=st.sampled_from(['lockstep', 'realtime']), combined=st.booleans())
def _fuzz_relay(evts, mode, combined):
    # zero delays, so that real-time samples are forwarded at once; combined: lock-step, the
    # states come in lock-step inputs (graph.lockstep_input)
    combined = combined and mode == 'lockstep'
    node = Relay(context=_ctx, parameter_overrides=_params(mode, (
        'delay.forward.kind=constant', 'delay.forward.offset_s=0', 'delay.backward.kind=constant',
        'delay.backward.offset_s=0', f'graph.lockstep_input={str(combined).lower()}')))
    fwd: dict[str, list[JointState]] = {'forward': [], 'backward': []}
    for d in fwd:
        _capture(node.pub[d], fwd[d])
        _capture(node.pub_delay[d], [])
    c = Counts()
    tc = node.tc
    src = {'forward': 'master', 'backward': 'slave'}
    steps = 0
    t0 = node.get_clock().now().nanoseconds * 1e-9 - 0.05
    try:
        for k, (kind, seed, vals, name) in enumerate(evts):
            now = node.get_clock().now().nanoseconds * 1e-9
            d_bad = ('forward', 'backward')[seed % 2]
            last = node.guard.last_stamp.get(node.topic_in[d_bad])
            if mode == 'lockstep':
                t = k * tc
                wrong, back = _wrong_clock_lockstep(seed, t, tc), (k - 1) * tc
            else:
                t = t0 + k * 1e-4
                wrong, back = [0.0, now + 100.0, now - 1000.0][seed % 3], (last or 0) * 1e-9 - 1e-3
            if kind == 'stamp_backwards' and (k == 0 or (mode == 'realtime' and last is None)):
                kind = 'valid'
            msgs = {d: _js(joint_names(src[d], N), t, [0.3, 0.2], [0.1, 0.0], [0.0, 0.0]) for d in fwd}
            extra = None
            if kind in ('stamp_backwards', 'wrong_clock') and mode == 'lockstep':
                extra = _js(joint_names(src[d_bad], N), t, [0.3, 0.2], [0.1, 0.0])
                extra.header.stamp = to_stamp(wrong if kind == 'wrong_clock' else back)
            elif kind != 'valid':
                msgs[d_bad] = _mutate_js(msgs[d_bad], kind, seed, vals, name, wrong, back,
                                         'velocity' if seed % 2 else 'position')
            if kind == 'undecodable':
                extra = _junk(seed)
            if combined:
                msgs = {d: _combine(m) for d, m in msgs.items()}
                if isinstance(extra, JointState):
                    stamp, extra = extra.header.stamp, _combine(extra)
                    extra.header.stamp = stamp
            seq = [(d, msgs[d]) for d in fwd]
            if extra is not None:
                seq.insert(seed % 3, (d_bad, extra))
            c.add(kind, len(seq))
            for d, m in seq:
                c.call(node.on_state, d, _wire(m))
            steps += 1
            if mode == 'realtime' and seed % 3 == 0:
                c.call(node.realtime_tick)
        for d, msgs_out in fwd.items():
            if mode == 'lockstep':
                assert len(msgs_out) == steps  # one per step, whatever came in
            for m in msgs_out:
                c.output(bool(_valid_forward(m, joint_names(src[d], N))))
        _check_rejections(node.guard, c, 0)
    finally:
        node.destroy_node()
    _merge(f'relay ({"lock-step" if mode == "lockstep" else "real time"})', c)


def _run_and_report(fn: Any, keys: list[str], node_type: str, request: Any) -> None:
    fn()
    total = sum(TOTALS[k].messages for k in keys)
    assert total >= MIN_MESSAGES, f'only {total} messages for {node_type}'
    for k in keys:
        t = TOTALS[k]
        record('bad_input', request.node.name, {
            'node': k, 'messages': t.messages,
            'known bad: rejected and counted, all': t.bad,
            'known bad by kind': ', '.join(f'{r} {t.kinds[r]}' for r in BAD if r in t.kinds),
            'arbitrary content': t.arbitrary,
            'saturating (clipped, counted)': t.kinds.get('saturating', 0),
            'crashes': t.crashes, 'outputs checked': t.outputs,
            'outputs non-finite or over the limits': t.bad_outputs})


def test_fuzz_controllers(request):
    """Both controllers, both modes: >= 10,000 messages."""
    _fuzz_controller_lockstep()
    _run_and_report(_fuzz_controller_realtime, ['controller (lock-step)', 'controller (real time)'],
                    'controllers', request)


def test_fuzz_plant(request):
    _fuzz_plant_lockstep()
    _run_and_report(_fuzz_plant_realtime, ['plant_sim (lock-step)', 'plant_sim (real time)'],
                    'plant_sim', request)


def test_fuzz_relay(request):
    _fuzz_relay()
    _run_and_report(lambda: None, ['relay (lock-step)', 'relay (real time)'], 'relay', request)
