"""One source of truth for node parameters: a frozen dataclass per node.

The dataclass carries defaults, units (in field names and ``metadata['description']``) and its own
checks in ``__post_init__`` (raising :class:`mm_common.errors.InvalidParameter`). A node declares
every field once with :func:`declare_parameters`, gets the validated snapshot, and may accept
dynamic updates with :class:`ParameterSnapshot`, which validates a whole new dataclass before
anything changes (rejecting with the reason) and swaps the snapshot atomically after.

Field metadata keys: ``description`` (str, with the unit), ``read_only`` (bool, structural
parameters), ``range`` ((lo, hi) for numbers, inclusive; per element for lists).

Every value is checked the same way at start-up (parameter file, ``-p name:=value``, the scenario
runner's ``--set``) and on a dynamic update: its type, finiteness and ``range``
(:func:`mm_common.param_fields.field_error`), then the dataclass's own checks. At start-up an
invalid value raises :class:`mm_common.errors.InvalidParameter` with one line naming the node,
the parameter, its value and what would be valid, also for the values rclpy rejects itself (a
``ParameterException``); :mod:`mm_common.ros.node_main` prints it and exits with status 2. An
invalid update is rejected with that reason and changes nothing. See docs/architecture.md
"Parameters and shutdown".
"""
from __future__ import annotations

import dataclasses
import re
from typing import Any, Generic, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..errors import InvalidParameter
from ..param_fields import field, field_error, float_field, show_value  # noqa: F401 (re-exported)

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
        InvalidParameter: a value given to the node (its overrides) is invalid: the wrong type,
            not finite, out of the field's range, refused by rclpy, or failing the dataclass's
            checks. The message is one line, ``<node>: parameter <name> = <value>: <reason>``
            (the node must refuse to start).
    """
    who = node.get_name()
    overrides = getattr(node, '_parameter_overrides', {})   # rclpy's own, from the arguments
    values = {}
    for f in dataclasses.fields(cls):
        default = _default(f)
        if f.name in overrides:
            given = overrides[f.name].value
            why = field_error(f, given)
            if why is not None:
                raise InvalidParameter(f'{who}: parameter {f.name} = {show_value(given)}: {why}')
        try:
            node.declare_parameter(f.name, _to_ros_value(default), _descriptor(f))
        except ParameterException as exc:
            given = overrides[f.name].value if f.name in overrides else default
            raise InvalidParameter(f'{who}: parameter {f.name} = {show_value(given)}: '
                                   f'{one_line(exc)}') from exc
        value = node.get_parameter(f.name).value
        why = field_error(f, value)
        if why is not None:
            raise InvalidParameter(f'{who}: parameter {f.name} = {show_value(value)}: {why}')
        values[f.name] = _from_ros_value(value, default)
    try:
        return cls(**values)
    except (InvalidParameter, TypeError, ValueError) as exc:
        given = {n: overrides[n].value for n in values if n in overrides}
        raise InvalidParameter(f'{who}: {_culprits(exc, given)}{one_line(exc)}') from exc


def one_line(exc: BaseException) -> str:
    """``str(exc)`` on one line, without rcl's ``, at <file>:<line>`` locations."""
    text = ' '.join(str(exc).split())
    return re.sub(r',? at /\S+:\d+', '', text) or type(exc).__name__


def _culprits(exc: BaseException, given: dict) -> str:
    """``parameter a = 1.0: `` for the given parameters a dataclass check names (all of the given
    ones when it names none of them)."""
    text = str(exc)
    named = {n: v for n, v in given.items() if re.search(rf'\b{re.escape(n)}\b', text)} or given
    if not named:
        return ''
    listed = ', '.join(f'{n} = {show_value(v)}' for n, v in named.items())
    return f'parameter{"s" if len(named) > 1 else ""} {listed}: '


class ParameterSnapshot(Generic[T]):
    """Holds the node's current parameter dataclass; validates and applies dynamic updates.

    The control loop reads :attr:`value` once per tick (one consistent snapshot).
    """

    def __init__(self, node: Node, cls: type[T], on_change=None):
        self._cls = cls
        self._node = node
        self._on_change = on_change
        self.value: T = declare_parameters(node, cls)
        self._pending: T | None = None
        self._fields = {f.name: f for f in dataclasses.fields(cls)}
        self._defaults = {f.name: _default(f) for f in dataclasses.fields(cls)}
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        """Accept ``params`` only when every value passes its field's checks and the new
        dataclass its own; otherwise reject with the reason (nothing changes)."""
        self._pending = None
        changes = {}
        for p in params:
            f = self._fields.get(p.name)
            if f is None:
                continue
            why = field_error(f, p.value)
            if why is not None:
                return self._reject(f'parameter {p.name} = {show_value(p.value)}: {why}')
            changes[p.name] = _from_ros_value(p.value, self._defaults[p.name])
        if not changes:
            return SetParametersResult(successful=True)
        try:
            self._pending = dataclasses.replace(self.value, **changes)
        except (InvalidParameter, TypeError, ValueError) as exc:
            given = {p.name: p.value for p in params if p.name in changes}
            return self._reject(f'{_culprits(exc, given)}{one_line(exc)}')
        return SetParametersResult(successful=True)

    def _reject(self, reason: str) -> SetParametersResult:
        self._node.get_logger().warn(f'parameter update rejected: {reason}')
        return SetParametersResult(successful=False, reason=reason)

    def _apply(self, params: list[Parameter]) -> None:
        if self._pending is not None:
            self.value = self._pending
            self._pending = None
            if self._on_change is not None:
                self._on_change(self.value)
