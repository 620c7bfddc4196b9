"""A Foxglove layout for a bag (``teleop-bag layout BAG -o layout.json``).

The layout JSON of Foxglove (``configById``: one config per panel id ``<Type>!<id>``;
``layout``: the mosaic tree of panel ids, ``direction`` row or column, ``splitPercentage``):

* a 3D panel following ``world``, with a URDF layer per robot description the bag has (both
  arms, and each side's ghost of the delayed remote arm: ``teleop-bag annotate``);
* plots of q_m against q_s per joint [rad], the torques [N m], the requested and applied
  delays of both directions [s] (the relay's records), and, where the law sends them, the
  channel's scalars (TDPA's port energies [J], wave's step).

Only topics and fields the bag holds are named (tested against the bag's own messages).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .errors import BagError
from .reader import BagReader

__all__ = ['bag_layout', 'write_layout', 'plot_paths']


def _plot(title: str, paths: list[tuple[str, str]]) -> dict[str, Any]:
    return {'title': title,
            'paths': [{'value': value, 'label': label, 'enabled': True,
                       'timestampMethod': 'headerStamp'} for value, label in paths],
            'showXAxisLabels': True, 'showYAxisLabels': True, 'showLegend': True,
            'legendDisplay': 'floating', 'isSynced': True, 'xAxisVal': 'timestamp'}


def _split(direction: str, first: Any, second: Any, percent: float = 50.0) -> dict[str, Any]:
    return {'direction': direction, 'first': first, 'second': second,
            'splitPercentage': percent}


def _first(reader: BagReader, topic: str) -> Any:
    for _, msg in reader.decoded(topics=[topic]):
        return msg
    return None


def bag_layout(bag: str | Path) -> dict[str, Any]:
    """The layout of ``bag`` as a dict (see the module docstring)."""
    reader = BagReader(bag)
    topics = reader.topics()
    js = _first(reader, '/master/joint_states')
    if js is None or '/slave/joint_states' not in topics:
        raise BagError(bag, 'no /master/joint_states and /slave/joint_states to lay out')
    n = len(js.position)
    config: dict[str, Any] = {}
    layers = {}
    for i, topic in enumerate(t for t in ('/master/robot_description', '/slave/robot_description',
                                          '/master/remote/robot_description',
                                          '/slave/remote/robot_description') if t in topics):
        layers[f'urdf-{i}'] = {'layerId': 'foxglove.Urdf', 'instanceId': f'urdf-{i}',
                               'label': topic.strip('/').replace('/robot_description', ''),
                               'sourceType': 'topic', 'topic': topic, 'displayMode': 'auto',
                               'order': i + 1}
    config['3D!arms'] = {'followTf': 'world', 'layers': layers,
                         'topics': {'/tf': {'visible': True}} if '/tf' in topics else {}}
    plots = []
    for j in range(n):
        pid = f'Plot!q{j + 1}'
        config[pid] = _plot(f'joint {j + 1}: q_m and q_s [rad]', [
            (f'/master/joint_states.position[{j}]', f'q_m{j + 1}'),
            (f'/slave/joint_states.position[{j}]', f'q_s{j + 1}')])
        plots.append(pid)
    if '/master/effort_command' in topics and '/slave/effort_command' in topics:
        config['Plot!tau'] = _plot('torques [N m]', [
            (f'/{s}/effort_command.effort[{j}]', f'tau_{s[0]}{j + 1}')
            for s in ('master', 'slave') for j in range(n)])
        plots.append('Plot!tau')
    if '/channel/delays/to_slave' in topics and '/channel/delays/to_master' in topics:
        config['Plot!delays'] = _plot('delays [s]', [
            ('/channel/delays/to_slave.vector.x', 'd_m requested'),
            ('/channel/delays/to_slave.vector.y', 'd_m applied'),
            ('/channel/delays/to_master.vector.x', 'd_s requested'),
            ('/channel/delays/to_master.vector.y', 'd_s applied')])
        plots.append('Plot!delays')
    for side in ('master', 'slave'):
        topic = f'/channel/from_{side}'
        msg = _first(reader, topic) if topic in topics else None
        if msg is None:
            continue
        extra = [(k, name) for k, name in enumerate(msg.name) if name.startswith('channel/')]
        if extra:
            pid = f'Plot!channel_{side}'
            config[pid] = _plot(f'{side} channel scalars', [
                (f'{topic}.position[{k}]', name.split('/', 1)[1]) for k, name in extra])
            plots.append(pid)
    tree: Any = plots[-1]
    for pid in reversed(plots[:-1]):
        tree = _split('column', pid, tree, 100.0 / (1 + _count(tree)))
    return {'configById': config, 'globalVariables': {}, 'userNodes': {},
            'linkedGlobalVariables': [], 'playbackConfig': {'speed': 1.0},
            'layout': _split('row', '3D!arms', tree, 50.0)}


def _count(tree: Any) -> int:
    return 1 if isinstance(tree, str) else _count(tree['first']) + _count(tree['second'])


def plot_paths(layout: dict[str, Any]) -> list[str]:
    """Every message path the layout's plots name."""
    return [p['value'] for cfg in layout['configById'].values() for p in cfg.get('paths', [])]


def write_layout(bag: str | Path, out: str | Path) -> Path:
    out = Path(out)
    out.write_text(json.dumps(bag_layout(bag), indent=2) + '\n')
    return out
