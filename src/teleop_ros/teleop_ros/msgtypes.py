"""Message classes by type name, without rosidl_runtime_py."""

from __future__ import annotations

import importlib

__all__ = ['message_class']


def message_class(msgtype: str) -> type:
    """``sensor_msgs/msg/JointState`` (or ``sensor_msgs/JointState``) -> the rclpy class."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise ValueError(f'not a message type name: {msgtype!r}')
    pkg, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {msgtype!r} is not installed') from None
