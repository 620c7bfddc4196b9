"""Node parameters from the core's scenario schema.

Every node of the graph declares the whole scenario as parameters, named by the scenario's
dotted keys (``controller.proposed.damping``, ``delay.forward.offset_s``, ...), each with a
descriptor carrying its description, unit and constraints. ``scenario`` (a built-in name or a
YAML path) gives the defaults, and a params file (``--ros-args --params-file``) or ``-p``
overrides them. One params YAML therefore configures the whole graph, and every node builds the
same core objects. An invalid value stops the node before it publishes anything, with an error
naming the parameter.
"""

from __future__ import annotations

import math
import re

from typing import Any

import yaml
import sys

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                             ParameterType)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from teleop_core.errors import ScenarioError
from teleop_core.scenario import Scenario, load_scenario, scenario_dict, validate
from teleop_core.schema import ParamInfo, describe, from_dict

__all__ = ['declare_scenario', 'scenario_params', 'ParameterError', 'write_params_file',
           'node_help', 'format_parameter_help']


class ParameterError(ScenarioError):
    """An invalid node parameter (a ScenarioError whose key is the parameter name)."""


_DICT_VALUED = ('controller.master', 'controller.slave')


def _flatten(d: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f'{prefix}.{k}' if prefix else k
        if isinstance(v, dict) and key not in _DICT_VALUED:
            out.update(_flatten(v, key))
        else:
            out[key] = v
    return out


def scenario_params(scn: Scenario) -> dict[str, Any]:
    """The scenario as flat {parameter name: value} (per-side gain overrides as YAML text)."""
    flat = _flatten(scenario_dict(scn))
    for side in ('master', 'slave'):
        flat[f'controller.{side}'] = yaml.safe_dump(flat[f'controller.{side}'],
                                                    default_flow_style=True).strip()
    return flat


def _ptype(value: Any, info: ParamInfo) -> int:
    if isinstance(value, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(value, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(value, float):
        return ParameterType.PARAMETER_DOUBLE
    if isinstance(value, (list, tuple)):
        return (ParameterType.PARAMETER_STRING_ARRAY if info.strings
                else ParameterType.PARAMETER_DOUBLE_ARRAY)
    return ParameterType.PARAMETER_STRING


def _constraints(info: ParamInfo) -> str:
    parts = []
    if info.choices:
        parts.append('one of ' + ', '.join(info.choices))
    if info.lo is not None:
        parts.append(('> ' if info.lo_open else '>= ') + f'{info.lo:g}')
    if info.hi is not None:
        parts.append(f'<= {info.hi:g}')
    if info.length is not None:
        parts.append(f'{info.length} values')
    return ', '.join(parts)


def _add_range(desc: ParameterDescriptor, default: Any, info: ParamInfo) -> None:
    """ROS ranges for scalar numbers with a lower bound (inclusive there; strict bounds and
    per-element list limits are the schema's, checked on every value)."""
    if info.lo is None or isinstance(default, (bool, list, tuple)):
        return
    if isinstance(default, int):
        desc.integer_range = [IntegerRange(from_value=int(info.lo),
                                           to_value=int(info.hi) if info.hi is not None else 2**62,
                                           step=0)]
    elif isinstance(default, float):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(info.lo),
            to_value=float(info.hi) if info.hi is not None else (
                math.inf if info.infinite_ok else sys.float_info.max), step=0.0)]


def declare_scenario(node: Node) -> Scenario:
    """Declare every scenario parameter on ``node`` and return the validated scenario."""
    node.declare_parameter('scenario', 'paper', ParameterDescriptor(
        description='built-in scenario name or YAML path; the other parameters override it',
        type=ParameterType.PARAMETER_STRING))
    base = load_scenario(str(node.get_parameter('scenario').value))
    defaults = scenario_params(base)
    infos = {key: info for key, _, info in describe(Scenario)}
    nested: dict[str, Any] = {}
    for key, default in defaults.items():
        info = infos[key]
        unit = f' [{info.unit}]' if info.unit else ''
        desc = ParameterDescriptor(description=info.description + unit,
                                   type=_ptype(default, info),
                                   additional_constraints=_constraints(info),
                                   dynamic_typing=True)
        _add_range(desc, default, info)
        try:
            if isinstance(default, (list, tuple)) and not default:
                # an empty list has no type of its own: declare it typed, without a value
                desc.dynamic_typing = False
                ptype = (Parameter.Type.STRING_ARRAY if info.strings
                         else Parameter.Type.DOUBLE_ARRAY)
                value = node.declare_parameter(key, ptype, desc).value
                value = [] if value is None else value
            else:
                value = node.declare_parameter(key, default, desc).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise ParameterError(key, _rejected_value(exc), f'{_constraints(info) or "a valid value"}'
                                 f'{unit}') from None
        if key in ('controller.master', 'controller.slave'):
            try:
                value = yaml.safe_load(value) if isinstance(value, str) else value
            except yaml.YAMLError:
                raise ParameterError(key, value, 'a YAML mapping, e.g. "{damping: [5, 5]}"') from None
            value = value or {}
        if isinstance(value, (list, tuple)):
            value = list(value)
        cur = nested
        parts = key.split('.')
        for p in parts[:-1]:
            cur = cur.setdefault(p, {})
        cur[parts[-1]] = value
    try:
        scn = from_dict(Scenario, nested, base=base)
        validate(scn)
    except ScenarioError as exc:
        raise ParameterError(exc.key, exc.value, exc.expected) from None
    return scn


def _rejected_value(exc: Exception) -> Any:
    """The value rclpy refused, as its message gives it."""
    m = re.search(r"Invalid parameter value \((.*?)\) for parameter|to '(.*?)' of type", str(exc))
    if not m:
        return '?'
    text = m.group(1) if m.group(1) is not None else m.group(2)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def write_params_file(scn: Scenario, path: str, nodes: str = '/**') -> None:
    """A params YAML that configures every node of the graph for ``scn``."""
    params = scenario_params(scn)
    doc = {nodes: {'ros__parameters': params}}
    with open(path, 'w') as fh:
        fh.write(f'# Parameters of the teleoperation graph for scenario {scn.name!r}.\n'
                 '# Every node reads all of them; see teleop-sim --list-parameters for units.\n')
        yaml.safe_dump(doc, fh, sort_keys=False)


def format_parameter_help(executable: str, rows: list[tuple[str, Any, str]],
                          summary: str = '') -> str:
    """``--help`` text: usage, then one line a parameter (name, default, description)."""
    lines = [f'usage: {executable} [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] '
             '[-r FROM:=TO ...]]', '']
    if summary:
        lines += [summary, '']
    lines.append('parameters (name, default, description [unit], constraints):')
    width = max((len(r[0]) for r in rows), default=4)
    for key, default, text in rows:
        shown = yaml.safe_dump(default, default_flow_style=True).strip()
        shown = shown.removesuffix('...').strip()
        lines.append(f'  {key:<{width}}  {shown}  {text}')
    return '\n'.join(lines)


def node_help(executable: str, summary: str = '') -> str:
    """The parameters every graph node declares: the scenario's, from the schema."""
    defaults = scenario_params(load_scenario('paper'))
    infos = {key: info for key, _, info in describe(Scenario)}
    rows: list[tuple[str, Any, str]] = [
        ('scenario', 'paper', 'built-in scenario name or YAML path; the other parameters '
         'override it')]
    for key, default in defaults.items():
        info = infos[key]
        unit = f' [{info.unit}]' if info.unit else ''
        cons = _constraints(info)
        rows.append((key, default, info.description + unit + (f'; {cons}' if cons else '')))
    return format_parameter_help(executable, rows, summary or
                                 'A node of the teleoperation graph; every node reads the '
                                 'whole scenario (teleop-params writes the params file).')
