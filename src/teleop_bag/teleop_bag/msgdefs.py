"""Complete message definitions (rosbag2's ``ros2msg`` layout) and RIHS01 type hashes, read
from the .msg and .json files that every ROS 2 install ships under share/<pkg>/msg/."""

from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from .errors import BagError

__all__ = ['full_definition', 'type_hash', 'share_dirs']

_PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
               'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}
SEPARATOR = '=' * 80


def share_dirs() -> list[Path]:
    """Where message packages may live: the ament prefixes, this Python's prefix (PyPI
    wheels), and a system ROS 2 Jazzy."""
    dirs = [Path(p) / 'share' for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    dirs += [Path(sys.prefix) / 'share', Path('/opt/ros/jazzy/share')]
    return [d for d in dict.fromkeys(dirs) if d.is_dir()]


def _find(pkg: str, name: str, ext: str) -> Path:
    for d in share_dirs():
        p = d / pkg / 'msg' / f'{name}.{ext}'
        if p.is_file():
            return p
    raise BagError(f'{pkg}/msg/{name}.{ext}', 'message definition not found in '
                   + ', '.join(str(d) for d in share_dirs()))


def _split(msgtype: str) -> tuple[str, str]:
    parts = msgtype.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(msgtype, 'not a message type name (pkg/msg/Type)')


def _dependencies(pkg: str, text: str) -> list[str]:
    deps = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        words = line.split()
        ftype = words[0]
        if len(words) > 1 and '=' in words[1]:
            continue  # a constant: NAME=value
        base = re.sub(r'\[.*\]$', '', ftype)
        base = re.sub(r'<=\d+$', '', base)
        if base in _PRIMITIVES:
            continue
        if base == 'Header':
            base = 'std_msgs/Header'
        if '/' not in base:
            base = f'{pkg}/{base}'
        deps.append(base)
    return deps


@lru_cache(maxsize=None)
def full_definition(msgtype: str) -> str:
    """The top-level .msg text, then every dependency once, each after 80 '=' and
    ``MSG: pkg/Type`` (rosbag2's layout)."""
    pkg, name = _split(msgtype)
    top = _find(pkg, name, 'msg').read_text()
    seen: dict[str, str] = {}
    stack = _dependencies(pkg, top)
    while stack:
        dep = stack.pop(0)
        if dep in seen:
            continue
        dpkg, dname = _split(dep)
        text = _find(dpkg, dname, 'msg').read_text()
        seen[dep] = text
        stack.extend(_dependencies(dpkg, text))
    parts = [top.rstrip('\n')]
    for dep, text in seen.items():
        parts.append(f'{SEPARATOR}\nMSG: {dep}\n{text.rstrip(chr(10))}')
    return '\n'.join(parts) + '\n'


@lru_cache(maxsize=None)
def type_hash(msgtype: str) -> str:
    """``RIHS01_...`` of the type, from its type-description JSON."""
    pkg, name = _split(msgtype)
    data = json.loads(_find(pkg, name, 'json').read_text())
    for entry in data.get('type_hashes', []):
        if entry.get('type_name') == f'{pkg}/msg/{name}':
            return str(entry['hash_string'])
    raise BagError(f'{pkg}/msg/{name}.json', 'no type hash for the type itself')
