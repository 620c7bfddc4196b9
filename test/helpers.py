"""What many test modules need, written once: where an installed command is, waiting for a
condition or a log line, an rclpy context for a module, and the series a bag holds.

Test modules import it as they import ``node_logs`` (test/ is on ``sys.path`` beside
test/conftest.py): ``from helpers import exe``. test/core/test_architecture.py fails if a test
module defines its own copy of a name in ``__all__``.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ament_index_python.packages import get_package_prefix

if TYPE_CHECKING:
    from rclpy.context import Context

__all__ = ['exe', 'on_path', 'wait_until', 'wait_for_text', 'localhost_context', 'spinning',
           'bag_series', 'mode_events']


def exe(pkg: str, name: str) -> str:
    """``<prefix>/lib/<pkg>/<name>``, the executable ``ros2 run <pkg> <name>`` starts, resolved
    through the ament index; asserted to be an installed executable."""
    path = Path(get_package_prefix(pkg)) / 'lib' / pkg / name
    assert os.access(path, os.X_OK), path
    return str(path)


def on_path(pkg: str, name: str) -> str:
    """``<prefix>/bin/<name>``: the command as a user without ros2cli runs it, from PATH."""
    return str(Path(get_package_prefix(pkg)) / 'bin' / name)


def wait_until(cond: Callable[[], object], timeout: float, poll: float = 0.05) -> bool:
    """Call ``cond`` every ``poll`` seconds until it is true or ``timeout`` seconds [s] have
    passed: whether it came true (the caller asserts, or goes on regardless)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(poll)
    return False


def wait_for_text(path: Path, text: str, timeout: float, poll: float = 0.05) -> float:
    """Wait until the file ``path`` (a node's log) contains ``text``: the monotonic time [s]
    it was seen. Raises AssertionError, with the end of the file, after ``timeout`` [s]."""
    if not wait_until(lambda: path.exists() and text in path.read_text(), timeout, poll):
        raise AssertionError(f'{text!r} never appeared in {path}:\n' +
                             (path.read_text()[-2000:] if path.exists() else '(no log)'))
    return time.monotonic()


@contextlib.contextmanager
def spinning(ctx: Context, *nodes: Any, shutdown: bool = False) -> Iterator[Any]:
    """Spin ``nodes`` in a thread of their own while the block runs (a player's play() blocks
    the test's thread); yields the executor. Then stop the thread and destroy the nodes, last
    first, and with ``shutdown`` shut ``ctx`` down."""
    import threading

    import rclpy
    from teleop_ros.runner import make_executor
    ex = make_executor(ctx)
    for n in nodes:
        ex.add_node(n)
    stop = threading.Event()
    th = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05)
                                          for _ in iter(stop.is_set, True)])
    th.start()
    try:
        yield ex
    finally:
        stop.set()
        th.join()
        for n in reversed(nodes):
            n.destroy_node()
        if shutdown:
            rclpy.try_shutdown(context=ctx)


@contextlib.contextmanager
def localhost_context(domain_id: int) -> Iterator[Context]:
    """An rclpy context in ``domain_id``, discovery kept on localhost, for a module whose nodes
    are never spun (their participants still announce themselves): take a domain no other test
    takes (conftest hands out 100..232). The environment is restored after."""
    import rclpy
    from rclpy.context import Context

    saved = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
        if saved is None:
            os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)
        else:
            os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = saved


def bag_series(reader: Any, topic: str) -> list[tuple[float, Any]]:
    """(log time [s], message) of each message of ``topic`` in a ``teleop_bag`` BagReader's
    bag; the log time is when the recorder took it."""
    return [(raw.log_time_ns * 1e-9, msg) for raw, msg in reader.decoded(topics=[topic])]


def mode_events(msgs: list[Any]) -> list[tuple[float, str, dict[str, str]]]:
    """(stamp [s] on the controller's clock, 'safe' or 'normal', values) of each
    DiagnosticArray a controller published on its ``mode_events`` topic."""
    return [(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.status[0].message,
             {kv.key: kv.value for kv in m.status[0].values}) for m in msgs]
