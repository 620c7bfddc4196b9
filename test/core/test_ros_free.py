"""teleop_core stays free of ROS: no module imports rclpy or any *_msgs package."""

from __future__ import annotations

import ast
from pathlib import Path

import teleop_core

FORBIDDEN_EXACT = {'rclpy', 'rosidl_runtime_py', 'rosbag2_py', 'launch', 'launch_ros'}


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


def test_core_imports_no_ros():
    """Every module of the installed teleop_core package imports neither rclpy nor *_msgs."""
    root = Path(teleop_core.__file__).parent
    files = sorted(root.rglob('*.py'))
    assert len(files) > 10
    bad = []
    for f in files:
        for name in _imports(f):
            top = name.split('.')[0]
            if top in FORBIDDEN_EXACT or top.endswith('_msgs'):
                bad.append(f'{f.relative_to(root)}: {name}')
    assert not bad, bad


def test_checker_catches_a_ros_import(tmp_path):
    """The walker itself sees both import forms (so the test above can fail)."""
    p = tmp_path / 'm.py'
    p.write_text('import rclpy.node\nfrom sensor_msgs.msg import JointState\n')
    assert _imports(p) == ['rclpy.node', 'sensor_msgs.msg']
