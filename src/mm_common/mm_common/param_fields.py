"""Dataclass fields for node parameters, ROS-free.

A parameter dataclass (``<package>/params.py``) declares each field with :func:`float_field` or
:func:`field`: the default, a description with the unit, and optionally a range and
``read_only``. :mod:`mm_common.ros.params` turns this metadata into ROS parameter descriptors;
the dataclasses themselves import no rclpy, so the cores, tests and benches use them directly.
:func:`field_error` and :func:`check_fields` check a value against its field (type, finiteness,
``range``), the checks every node applies to its parameters at start-up and on each update.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any


def float_field(default: float, description: str, lo: float | None = None,
                hi: float | None = None, read_only: bool = False):
    """A float field with a ROS descriptor (description with unit, optional range)."""
    md: dict = {'description': description, 'read_only': read_only}
    if lo is not None and hi is not None:
        md['range'] = (lo, hi)
    return dataclasses.field(default=float(default), metadata=md)


def field(default: Any, description: str, read_only: bool = False, **extra):
    """Any field with a ROS descriptor; tuples become ROS arrays."""
    md: dict = {'description': description, 'read_only': read_only, **extra}
    return dataclasses.field(default=default, metadata=md)


def _kind(default: Any) -> str:
    if isinstance(default, bool):
        return 'bool'
    if isinstance(default, int):
        return 'integer'
    if isinstance(default, float):
        return 'double'
    if isinstance(default, str):
        return 'string'
    return 'list'


_ARTICLE = {'bool': 'a bool (true or false)', 'integer': 'an integer', 'double': 'a double',
            'string': 'a string', 'list': 'a list'}


def _kind_of_value(value: Any) -> str:
    if isinstance(value, (list, tuple)) or type(value).__name__ == 'array':
        return 'list'
    return _kind(value) if isinstance(value, (bool, int, float, str)) else type(value).__name__


def _scalar_error(kind: str, value: Any, rng) -> str | None:
    got = _kind_of_value(value)
    if got != kind:
        hint = f' (write {float(value)!r})' if kind == 'double' and got == 'integer' else ''
        return f'expected {_ARTICLE[kind]}, got {_ARTICLE.get(got, got)}{hint}'
    if kind == 'double' and not math.isfinite(value):
        return 'must be finite' + (f', valid [{rng[0]}, {rng[1]}]' if rng else '')
    if rng is not None and kind in ('integer', 'double') and not rng[0] <= value <= rng[1]:
        return f'out of range, valid [{rng[0]}, {rng[1]}]'
    return None


def field_error(f: dataclasses.Field, value: Any) -> str | None:
    """Why ``value`` is not valid for field ``f`` (None when it is): the type of the field's
    default (a list for a tuple default, its elements of the default's element type; an integer
    element is a valid double), finiteness of doubles, and the metadata ``range`` (inclusive,
    per element for lists). Cross-field rules stay in the dataclass's ``__post_init__``."""
    default = f.default if f.default is not dataclasses.MISSING else (
        f.default_factory() if f.default_factory is not dataclasses.MISSING else None)  # type: ignore[misc]
    if default is None:
        return None
    rng = (f.metadata or {}).get('range')
    kind = _kind(default)
    if kind != 'list':
        return _scalar_error(kind, value, rng)
    if _kind_of_value(value) != 'list':
        return f'expected a list, got {_ARTICLE.get(_kind_of_value(value), type(value).__name__)}'
    if not default:
        return None
    element = _kind(default[0])
    for i, v in enumerate(value):
        if element == 'double' and _kind_of_value(v) == 'integer':
            v = float(v)
        why = _scalar_error(element, v, rng)
        if why is not None:
            return f'element {i} ({v!r}): {why}'
    return None


def check_fields(cls: type, values: dict) -> None:
    """Check each of ``values`` (``{field name: value}``) against its field of dataclass ``cls``
    with :func:`field_error`, ROS-free.

    Raises:
        InvalidParameter: ``<name> = <value>: <reason>`` for the first invalid value.
    """
    from .errors import InvalidParameter
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name, value in values.items():
        why = field_error(fields[name], value) if name in fields else None
        if why is not None:
            raise InvalidParameter(f'parameter {name} = {show_value(value)}: {why}')


def show_value(value: Any) -> str:
    """A parameter value as a user writes it: ``5.0``, ``'abc'``, ``[1.0, 2.0]``."""
    if type(value).__name__ == 'array' or isinstance(value, tuple):
        value = list(value)
    return repr(value)
