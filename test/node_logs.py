"""Reading the nodes' own logs: rclpy log lines carry the node's wall clock, which the tests
trust more than a lagging recorder's log time."""

from __future__ import annotations

from pathlib import Path


def log_time(line: str) -> float:
    """The wall time of an rclpy log line: '[WARN] [1797156491.608578088] [node]: ...'."""
    return float(line.split('] [', 1)[1].split(']', 1)[0])


def mode_log(path: Path) -> list[tuple[float, str]]:
    """(wall time, 'safe' or 'normal') of each mode switch a controller logged."""
    out = []
    for line in path.read_text().splitlines():
        if 'safe mode: no data' in line:
            out.append((log_time(line), 'safe'))
        elif 'normal mode' in line:
            out.append((log_time(line), 'normal'))
    return out
