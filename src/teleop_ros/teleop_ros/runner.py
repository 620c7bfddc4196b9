"""The ``main`` of every node: init, build, spin until done, shut down cleanly.

An invalid parameter ends the process with status 2 and one line naming it; Ctrl-C and an
external shutdown end it with status 0; a node that finishes its job (plant_sim at the end of
the run) returns its own ``exit_code``.

Executor: rclpy's EventsExecutor (experimental in Jazzy), about ten times faster than the
SingleThreadedExecutor for our message rates; ``TELEOP_EXECUTOR=single`` selects the latter.
"""

from __future__ import annotations

import os
import sys
from typing import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from teleop_core.errors import TeleopError

from .params import ParameterError

__all__ = ['run_node', 'make_executor']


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


def make_executor(context: Context | None = None) -> Executor:
    """The executor every runner uses (see the module docstring)."""
    if os.environ.get('TELEOP_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    try:
        rclpy.init(args=args)
    except _rclpy.RCLError as exc:  # a bad --ros-args (an unreadable or malformed params file, ...)
        reason = str(exc).split(', at ')[0].replace('failed to initialize rcl: ', '')
        print(f'[{name}] cannot start: {reason}', file=sys.stderr)
        return 2
    try:
        node = factory()
    except ParameterError as exc:
        print(f'[{name}] invalid parameter {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except TeleopError as exc:  # e.g. a scenario file named by the 'scenario' parameter
        print(f'[{name}] {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not getattr(node, 'done', False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        code = int(getattr(node, 'exit_code', 0))
        node.destroy_node()
        rclpy.try_shutdown()
    return code
