"""Typed parameter schema: each parameter once, with default, unit, description and limits.

Config sections are frozen dataclasses whose fields are made with :func:`param`. The same
metadata validates scenario files, documents them, and (in the ROS packages) becomes the
``ParameterDescriptor`` of each node parameter.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from typing import Any

from .errors import ScenarioError

__all__ = ['param', 'section', 'from_dict', 'to_dict', 'describe', 'ParamInfo']


@dataclasses.dataclass(frozen=True)
class ParamInfo:
    unit: str
    description: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    min_length: int = 0
    infinite_ok: bool = False
    strings: bool = False


def param(default: Any, unit: str, description: str, *, lo: float | None = None,
          hi: float | None = None, lo_open: bool = False, choices: tuple[str, ...] | None = None,
          length: int | None = None, min_length: int = 0, infinite_ok: bool = False,
          strings: bool = False) -> Any:
    """A scalar, string, float-list or (``strings``) string-list parameter with its unit and
    limits (``infinite_ok``: +inf is a valid value too)."""
    info = ParamInfo(unit, description, lo, hi, lo_open, choices, length, min_length,
                     infinite_ok, strings)
    if isinstance(default, dict):
        return dataclasses.field(default_factory=lambda: dict(default), metadata={'info': info})
    return dataclasses.field(default=default, metadata={'info': info})


def section(factory: Any, description: str) -> Any:
    """A nested config section."""
    return dataclasses.field(default_factory=factory, metadata={'section': description})


def _expected(info: ParamInfo, kind: str) -> str:
    parts = [kind]
    if info.choices:
        return 'one of ' + ', '.join(repr(c) for c in info.choices)
    if info.lo is not None:
        parts.append(('> ' if info.lo_open else '>= ') + f'{info.lo:g}')
    if info.hi is not None:
        parts.append(f'<= {info.hi:g}')
    if info.unit:
        parts.append(f'[{info.unit}]')
    return ' '.join(parts)


def _check_number(key: str, value: Any, info: ParamInfo, integer: bool, shown: Any) -> float:
    kind = ('an integer' if integer else 'a number (or .inf)' if info.infinite_ok
            else 'a finite number')
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, shown, _expected(info, kind))
    v = float(value)
    if info.infinite_ok and v == math.inf:
        return v
    if integer and not v.is_integer():
        raise ScenarioError(key, shown, _expected(info, kind))
    if not math.isfinite(v):
        raise ScenarioError(key, shown, _expected(info, kind))
    if info.lo is not None and (v < info.lo or (info.lo_open and v == info.lo)):
        raise ScenarioError(key, shown, _expected(info, kind))
    if info.hi is not None and v > info.hi:
        raise ScenarioError(key, shown, _expected(info, kind))
    return v


def _convert(key: str, value: Any, ftype: Any, info: ParamInfo) -> Any:
    origin = typing.get_origin(ftype)
    if ftype is dict or origin is dict:
        if not isinstance(value, dict):
            raise ScenarioError(key, value, 'a mapping of keys to values')
        return dict(value)
    if ftype is bool:
        if not isinstance(value, bool):
            raise ScenarioError(key, value, 'true or false')
        return value
    if ftype is str:
        if not isinstance(value, str) or (info.choices and value not in info.choices):
            raise ScenarioError(key, value, _expected(info, 'a string'))
        return value
    if ftype is int:
        return int(_check_number(key, value, info, True, value))
    if ftype is float:
        return _check_number(key, value, info, False, value)
    if origin is tuple and info.strings:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ScenarioError(key, value, 'a list of strings')
        return tuple(value)
    if origin is tuple:
        if isinstance(value, (int, float)) and not isinstance(value, bool) and (
                info.length or info.min_length):
            value = [value] * (info.length or 1)  # a scalar applies to every joint
        if not isinstance(value, (list, tuple)):
            raise ScenarioError(key, value, _expected(info, 'a list of numbers'))
        if info.length is not None and len(value) != info.length:
            raise ScenarioError(key, value, f'a list of {info.length} numbers')
        if len(value) < info.min_length:
            raise ScenarioError(key, value, f'a list of at least {info.min_length} numbers')
        return tuple(_check_number(key, v, info, False, value) for v in value)
    raise TypeError(f'unsupported parameter type {ftype!r} for {key}')


@functools.lru_cache(maxsize=None)
def _hints(cls: type) -> dict[str, Any]:
    # once per class: evaluating the string annotations was most of a scenario's load time
    return typing.get_type_hints(cls)


def from_dict(cls: type, data: Any, path: str = '', base: Any = None) -> Any:
    """Build a config ``cls`` from a nested dict, on top of ``base`` (default: the defaults).

    Unknown keys and invalid values raise :class:`ScenarioError` naming the dotted key.
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(path or '<root>', data, 'a mapping of keys to values')
    base = base if base is not None else cls()
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    changes: dict[str, Any] = {}
    for key, value in data.items():
        full = f'{path}.{key}' if path else str(key)
        if key not in fields:
            known = ', '.join(sorted(fields))
            raise ScenarioError(full, value, f'a known key (one of: {known})')
        f = fields[key]
        if f.metadata.get('internal'):
            raise ScenarioError(full, value, 'a known key')
        if 'section' in f.metadata:
            changes[key] = from_dict(hints[key], value, full, getattr(base, key))
        else:
            changes[key] = _convert(full, value, hints[key], f.metadata['info'])
    return dataclasses.replace(base, **changes)


def to_dict(cfg: Any) -> dict[str, Any]:
    """Plain nested dict of a config (tuples as lists), suitable for YAML."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        if f.metadata.get('internal'):
            continue
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        elif isinstance(v, dict):
            out[f.name] = dict(v)
        else:
            out[f.name] = v
    return out


def describe(cls: type, path: str = '') -> list[tuple[str, Any, ParamInfo]]:
    """Flattened (dotted key, default, info) for every parameter of ``cls``."""
    rows: list[tuple[str, Any, ParamInfo]] = []
    inst = cls()
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get('internal'):
            continue
        full = f'{path}.{f.name}' if path else f.name
        if 'section' in f.metadata:
            rows.extend(describe(hints[f.name], full))
        else:
            rows.append((full, getattr(inst, f.name), f.metadata['info']))
    return rows
