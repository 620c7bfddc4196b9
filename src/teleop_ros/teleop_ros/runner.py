"""The ``main`` of every node: init, build, spin until done, shut down cleanly.

An invalid parameter ends the process with status 2 and one line naming it; SIGINT (Ctrl-C)
and SIGTERM end it with status 0; a node that finishes its job (plant_sim at the end of the
run) returns its own ``exit_code``. ``--help`` (before ``--ros-args``) prints the node's
parameters and exits 0.

Signals: rclpy's own handlers are not installed. They shut the context down at once, while a
callback may still be publishing (``publisher's context is invalid``), and the
KeyboardInterrupt they raise lands inside whatever callback is running (a traceback, or an
exit status 1 from the executor). Here SIGINT and SIGTERM only set a :class:`StopFlag`; the
spin loop sees it between callbacks (within 0.1 s), and the node is destroyed and the context
shut down after the last callback has returned.

Stop deadline: a graph node that has not finished its shutdown ``STOP_DEADLINE_S`` after the
first signal prints the stacks of all its threads and a warning to stderr, and exits 0: it
was asked to stop, and it has stopped working; what hung is the middleware's teardown (seen
once in many hundred stops, a relay in lock-step after SIGTERM, never reproduced). The
countdown runs in a thread woken through ``signal.set_wakeup_fd``, so it starts even when the
main thread is blocked inside the middleware and no Python handler can run. A teardown that
hangs while holding the interpreter lock stops that thread too (seen once, a controller in a
busy real-time graph after SIGTERM, and a plant_sim after SIGINT): for that, faulthandler's
own thread, which needs no lock, prints every stack ``HARD_STOP_MARGIN_S`` later, and timers
of the C library (:class:`CTimers`: ``timer_create`` with ``SIGEV_THREAD``, each calling one
libc function in a thread of its own) print the same warning and end the process with status
0, as the countdown would have. Where those timers are missing (not glibc), faulthandler ends
the process itself, with status 1. The recorder has no deadline: it may be writing a large
bag's index.

Executor: rclpy's EventsExecutor (experimental in Jazzy), about ten times faster than the
SingleThreadedExecutor for our message rates; ``TELEOP_EXECUTOR=single`` selects the latter.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import faulthandler
import os
import signal
import sys
import threading
import time
from types import FrameType
from typing import Callable, Iterable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.signals import SignalHandlerOptions

from teleop_core.errors import TeleopError

from .params import ParameterError

__all__ = ['run_node', 'make_executor', 'StopFlag', 'realtime_priority', 'wants_help',
           'give_way_to_the_clock', 'init_quietly', 'STOP_DEADLINE_S']

#: seconds from the first SIGINT or SIGTERM to a forced exit of a hung shutdown
STOP_DEADLINE_S = 10.0
#: after the stop deadline, how long a teardown that holds the interpreter lock gets before
#: faulthandler ends the process (status 1, every thread's stack on stderr) [s]
HARD_STOP_MARGIN_S = 5.0


class _SigEvent(ctypes.Structure):
    """``struct sigevent`` of Linux (64 bytes): the value, signal, notification and, for
    ``SIGEV_THREAD``, the function called with the value in a new thread."""
    _fields_ = [('value', ctypes.c_void_p), ('signo', ctypes.c_int), ('notify', ctypes.c_int),
                ('function', ctypes.c_void_p), ('attribute', ctypes.c_void_p),
                ('_pad', ctypes.c_int * 8)]


class _ITimerSpec(ctypes.Structure):
    _fields_ = [('interval_s', ctypes.c_long), ('interval_ns', ctypes.c_long),
                ('value_s', ctypes.c_long), ('value_ns', ctypes.c_long)]


class CTimers:
    """One-shot timers that call a C library function of one argument, in a thread the C
    library starts, with no Python and no interpreter lock involved: what still runs when a
    thread stuck in C holds the interpreter lock. ``CTimers.available()`` says whether this
    C library has them (glibc's ``timer_create`` with ``SIGEV_THREAD``)."""

    SIGEV_THREAD = 2
    CLOCK_MONOTONIC = 1

    def __init__(self) -> None:
        self._libc = ctypes.CDLL(None, use_errno=True)
        if not hasattr(self._libc, 'timer_create'):  # glibc before 2.34 keeps it in librt
            self._libc = ctypes.CDLL(ctypes.util.find_library('rt'), use_errno=True)
        self._libc.timer_create.argtypes = [ctypes.c_int, ctypes.POINTER(_SigEvent),
                                            ctypes.POINTER(ctypes.c_void_p)]
        self._libc.timer_settime.argtypes = [ctypes.c_void_p, ctypes.c_int,
                                             ctypes.POINTER(_ITimerSpec), ctypes.c_void_p]
        self._libc.timer_delete.argtypes = [ctypes.c_void_p]
        self._timers: list[ctypes.c_void_p] = []
        self._kept: list[object] = []  # arguments the timers' calls point at

    @classmethod
    def make(cls) -> 'CTimers | None':
        """The timers, or None where this C library has none."""
        if not sys.platform.startswith('linux') or ctypes.sizeof(_SigEvent) != 64:
            return None
        try:
            return cls()
        except (OSError, AttributeError, TypeError):
            return None

    @staticmethod
    def available() -> bool:
        return CTimers.make() is not None

    def call_later(self, delay_s: float, function: str, argument: int | bytes | None) -> None:
        """Call libc's ``function`` with ``argument`` (an int, a string or NULL) in
        ``delay_s`` seconds."""
        if isinstance(argument, bytes):
            buf = ctypes.create_string_buffer(argument)
            self._kept.append(buf)
            value = ctypes.addressof(buf)
        else:
            value = argument or None
        ev = _SigEvent(value=value, notify=self.SIGEV_THREAD,
                       function=ctypes.cast(getattr(self._libc, function), ctypes.c_void_p))
        timer = ctypes.c_void_p()
        if self._libc.timer_create(self.CLOCK_MONOTONIC, ctypes.byref(ev), ctypes.byref(timer)):
            raise OSError(ctypes.get_errno(), f'timer_create for {function}')
        self._timers.append(timer)
        whole = int(delay_s)
        spec = _ITimerSpec(value_s=whole, value_ns=int((delay_s - whole) * 1e9) or 1)
        if self._libc.timer_settime(timer, 0, ctypes.byref(spec), None):
            raise OSError(ctypes.get_errno(), f'timer_settime for {function}')

    def cancel(self) -> None:
        for timer in self._timers:
            self._libc.timer_delete(timer)
        self._timers.clear()
        self._kept.clear()


class StopDeadline:
    """Forces the exit of a process whose shutdown hangs (see the module docstring)."""

    def __init__(self, name: str, deadline_s: float) -> None:
        self.name, self.deadline_s = name, deadline_s
        self.finished = threading.Event()
        self.hard_armed = False
        self._timers: CTimers | None = None
        self._old_fd: int | None = None
        r, w = os.pipe()
        os.set_blocking(w, False)
        self._r, self._w = r, w

    def install(self) -> 'StopDeadline':
        self._old_fd = signal.set_wakeup_fd(self._w, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, name='stop-deadline', daemon=True).start()
        return self

    def _watch(self) -> None:
        try:
            os.read(self._r, 1)  # a signal arrived (written at C level by the interpreter)
        except OSError:
            return
        if self.finished.wait(self.deadline_s):
            return
        sys.stderr.write(f'[{self.name}] shutdown still not finished {self.deadline_s:g} s '
                         'after the stop signal; the threads were at:\n')
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        sys.stderr.write(f'[{self.name}] exiting anyway (status 0: the node had stopped)\n')
        sys.stderr.flush()
        os._exit(0)

    def arm_hard_stop(self) -> None:
        """The last resort, armed before the teardown that follows a stop signal: should the
        teardown hang while holding the interpreter lock (the countdown thread then cannot
        run either), ``HARD_STOP_MARGIN_S`` after the countdown would have ended it,
        faulthandler's own thread prints every thread's stack, and C library timers print
        the countdown's warning and exit with status 0 (status 1, from faulthandler, where
        the C library has no such timers)."""
        at = self.deadline_s + HARD_STOP_MARGIN_S
        timers = CTimers.make()
        if timers is not None:
            warning = (f'[{self.name}] shutdown still not finished {at:g} s after the stop '
                       'signal, the interpreter lock held (every stack on stderr); exiting '
                       'anyway (status 0: the node had stopped)')
            try:
                timers.call_later(at + 0.05, 'puts', warning.encode())
                timers.call_later(at + 0.10, 'fflush', None)  # every stream, before _exit
                timers.call_later(at + 0.20, '_exit', 0)
            except OSError:  # no timer to be had: faulthandler ends the process instead
                timers.cancel()
                timers = None
        faulthandler.dump_traceback_later(at, exit=timers is None, file=sys.stderr)
        self._timers = timers
        self.hard_armed = True

    def done(self) -> None:
        if self.hard_armed:
            faulthandler.cancel_dump_traceback_later()
            if self._timers is not None:
                self._timers.cancel()
            self.hard_armed = False
        self.finished.set()
        if self._old_fd is not None:
            signal.set_wakeup_fd(self._old_fd)
            self._old_fd = None


class StopFlag:
    """SIGINT and SIGTERM set this flag and raise nothing, so no callback is interrupted.

    ``with StopFlag() as stop:`` installs the handlers and restores the previous ones on exit.
    """

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signum: int | None = None
        self._old: dict[int, object] = {}

    def install(self) -> 'StopFlag':
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._on_signal)
        return self

    def restore(self) -> None:
        """The handlers there were before :meth:`install`."""
        for sig, old in self._old.items():
            signal.signal(sig, old)  # type: ignore[arg-type]
        self._old.clear()

    def __enter__(self) -> 'StopFlag':
        return self.install()

    def __exit__(self, *exc: object) -> None:
        self.restore()

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.signum = signum
        self.event.set()

    def __bool__(self) -> bool:
        return self.event.is_set()

    def set(self) -> None:
        self.event.set()


#: Fast DDS defaults of every node (the file says why): applied unless the user names a file
DDS_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fastdds_profile.xml')


def dds_defaults() -> None:
    """Point Fast DDS at the testbed's profile (a 50 ms heartbeat), unless the environment
    names a profile file already. Call before the first ``rclpy.init`` of the process."""
    if not (os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE')
            or os.environ.get('FASTDDS_DEFAULT_PROFILES_FILE')):
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = DDS_PROFILE


def init_quietly(args: list[str] | None = None, context: Context | None = None,
                 domain_id: int | None = None) -> None:
    """``rclpy.init`` without rclpy's signal handlers (see the module docstring), with the
    testbed's Fast DDS defaults (:func:`dds_defaults`)."""
    dds_defaults()
    rclpy.init(args=args, context=context, domain_id=domain_id,
               signal_handler_options=SignalHandlerOptions.NO)


def realtime_priority(node: Node, priority: int) -> None:
    """Run this process under SCHED_FIFO at ``priority`` (real-time mode); a warning, not a
    failure, where the privilege is missing."""
    if priority <= 0:
        return
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        node.get_logger().info(f'SCHED_FIFO priority {priority}')
    except (PermissionError, OSError) as exc:
        node.get_logger().warn(f'cannot set SCHED_FIFO priority {priority}: {exc}')


def give_way_to_the_clock(node: Node) -> Node:
    """Real time under normal scheduling: add ``graph.nice`` to this process's niceness
    (raising it needs no privilege), so that when the cores are contended the kernel runs
    the plant's tick first. For the ``main`` of a process that hosts no plant (the relay, a
    controller); a process under another policy than SCHED_OTHER (SCHED_FIFO from
    ``graph.realtime_priority``, or one its user chose) is left as it is. Returns the node."""
    graph = node.scenario.graph  # type: ignore[attr-defined]
    if graph.mode != 'realtime' or graph.nice <= 0 or os.sched_getscheduler(0) != os.SCHED_OTHER:
        return node
    now = os.nice(graph.nice)
    node.get_logger().info(f'niceness {now} (graph.nice): the plant\'s tick goes first')
    return node


def make_executor(context: Context | None = None) -> Executor:
    """The executor every runner uses (see the module docstring)."""
    if os.environ.get('TELEOP_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


def wants_help(args: Sequence[str] | None) -> bool:
    """``-h`` or ``--help`` among the arguments before ``--ros-args``."""
    argv = list(sys.argv[1:] if args is None else args)
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    return '-h' in argv or '--help' in argv


def run_node(factory: Callable[[], Node | Sequence[Node]], name: str,
             args: list[str] | None = None, help_text: Callable[[], str] | None = None,
             stop_deadline_s: float | None = STOP_DEADLINE_S) -> int:
    """Run the node ``factory`` builds (see the module docstring); or the nodes, in one
    executor, when it builds several: the first owns the run (its ``done`` ends it), and the
    status is the nodes' ``exit_code`` farthest from 0."""
    if wants_help(args):
        from .params import node_help
        exe = os.path.basename(sys.argv[0]) if args is None else name
        print(help_text() if help_text is not None else node_help(exe))
        return 0
    deadline = StopDeadline(name, stop_deadline_s).install() if stop_deadline_s else None
    try:
        return _run(factory, name, args, deadline)
    finally:
        if deadline is not None:
            deadline.done()


#: how often the spin loop asks whether the context is still up [s] (``rclpy.ok`` costs a
#: few us; a node handles several events a control period)
OK_CHECK_S = 0.01


def spin(executor: Executor, node: Node, stop: 'StopFlag') -> None:
    """Handle events until a signal (``stop``), the node is done (its ``done`` attribute), or
    the context is shut down (checked every :data:`OK_CHECK_S`)."""
    next_check = 0.0
    while not stop and not getattr(node, 'done', False):
        now = time.monotonic()
        if now >= next_check:
            if not rclpy.ok():
                return
            next_check = now + OK_CHECK_S
        executor.spin_once(timeout_sec=0.1)


#: how long a process whose run is over waits for its nodes' last messages to be
#: acknowledged by every reader [s]
DELIVERY_WAIT_S = 5.0


def delivered(publishers: Iterable[Publisher], timeout_s: float = DELIVERY_WAIT_S) -> bool:
    """Wait until every reader has acknowledged what the publishers sent (reliable ones;
    best-effort publishers wait for nothing), at most ``timeout_s`` in all, before a process
    whose run is over goes away: a reader still behind (a recorder) would lose what they
    sent last. True if all were."""
    from rclpy.duration import Duration
    end = time.monotonic() + timeout_s
    ok = True
    for pub in publishers:
        left = max(0.0, end - time.monotonic())
        ok = pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and ok
    return ok


def _run(factory: Callable[[], Node | Sequence[Node]], name: str, args: list[str] | None,
         deadline: 'StopDeadline | None' = None) -> int:
    with StopFlag() as stop:
        try:
            init_quietly(args=args)
        except _rclpy.RCLError as exc:  # a bad --ros-args (an unreadable or malformed params file)
            reason = str(exc).split(', at ')[0].replace('failed to initialize rcl: ', '')
            print(f'[{name}] cannot start: {reason}', file=sys.stderr)
            return 2
        try:
            built = factory()
        except ParameterError as exc:
            print(f'[{name}] invalid parameter {exc}', file=sys.stderr)
            rclpy.try_shutdown()
            return 2
        except TeleopError as exc:  # e.g. a scenario file named by the 'scenario' parameter
            print(f'[{name}] {exc}', file=sys.stderr)
            rclpy.try_shutdown()
            return 2
        nodes = [built] if isinstance(built, Node) else list(built)
        if stop:  # a signal while the node was being built (compiled code loading, ...)
            for node in reversed(nodes):
                node.destroy_node()
            rclpy.try_shutdown()
            return 0
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        try:
            spin(executor, nodes[0], stop)
            if not stop:  # the others go with the owner: what they sent must be in first
                delivered(pub for node in nodes[1:] for pub in node.publishers)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if stop and deadline is not None:
                deadline.arm_hard_stop()
            code = max((int(getattr(node, 'exit_code', 0)) for node in nodes), key=abs)
            for node in reversed(nodes):
                executor.remove_node(node)
                node.destroy_node()
            rclpy.try_shutdown()
    return code
