"""One source of truth for node parameters: a frozen dataclass per node.

The dataclass carries defaults, units (in field names and ``metadata['description']``) and its own
checks in ``__post_init__`` (raising :class:`mm_common.errors.InvalidParameter`). A node declares
every field once with :func:`declare_parameters`, gets the validated snapshot, and may accept
dynamic updates with :class:`ParameterSnapshot`, which validates a whole new dataclass before
anything changes (rejecting with the reason) and swaps the snapshot atomically after.

Field metadata keys: ``description`` (str, with the unit), ``read_only`` (bool, structural
parameters), ``range`` ((lo, hi) for numbers).
"""
from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any, Generic, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..errors import InvalidParameter
from ..param_fields import field, float_field  # noqa: F401  (re-exported)

T = TypeVar('T')


def _to_ros_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return list(value)
    return value


def _from_ros_value(value: Any, default: Any) -> Any:
    if isinstance(default, tuple):
        return tuple(float(v) if isinstance(d, float) else v
                     for v, d in zip(value, list(default) + [0.0] * len(value))) \
            if default and isinstance(default[0], float) else tuple(value)
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _descriptor(f: dataclasses.Field) -> ParameterDescriptor:
    md = f.metadata or {}
    d = ParameterDescriptor(description=md.get('description', f.name),
                            read_only=bool(md.get('read_only', False)))
    rng = md.get('range')
    if rng is not None:
        lo, hi = rng
        if isinstance(f.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                         step=0.0)]
        elif isinstance(f.default, int) and not isinstance(f.default, bool):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    if isinstance(f.default, tuple):
        d.dynamic_typing = True  # YAML may give [1, 2] for a float list
    return d


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    raise InvalidParameter(f'parameter {f.name} has no default')


def declare_parameters(node: Node, cls: type[T]) -> T:
    """Declare every field of ``cls`` on ``node`` and return the validated snapshot.

    Raises:
        InvalidParameter: a value fails the dataclass's checks (the node must refuse to start).
    """
    values = {}
    for f in dataclasses.fields(cls):
        default = _default(f)
        node.declare_parameter(f.name, _to_ros_value(default), _descriptor(f))
        values[f.name] = _from_ros_value(node.get_parameter(f.name).value, default)
    for name, v in values.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise InvalidParameter(f'parameter {name} must be finite, got {v}')
    return cls(**values)


class ParameterSnapshot(Generic[T]):
    """Holds the node's current parameter dataclass; validates and applies dynamic updates.

    The control loop reads :attr:`value` once per tick (one consistent snapshot).
    """

    def __init__(self, node: Node, cls: type[T], on_change=None):
        self._cls = cls
        self._on_change = on_change
        self.value: T = declare_parameters(node, cls)
        self._pending: T | None = None
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)
        self._defaults = {f.name: _default(f) for f in dataclasses.fields(cls)}

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        changes = {}
        names = {f.name for f in dataclasses.fields(self._cls)}
        for p in params:
            if p.name not in names:
                continue
            changes[p.name] = _from_ros_value(p.value, self._defaults[p.name])
        try:
            self._pending = dataclasses.replace(self.value, **changes) if changes else None
        except (InvalidParameter, TypeError, ValueError) as exc:
            self._pending = None
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        if self._pending is not None:
            self.value = self._pending
            self._pending = None
            if self._on_change is not None:
                self._on_change(self.value)
