"""mm_common.ros.params and mm_common.param_fields: every invalid value is refused with one line
naming the node, the parameter, its value and what would be valid; an invalid dynamic update is
rejected with the reason and changes nothing."""
import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mm_common.errors import InvalidParameter
from mm_common.param_fields import check_fields, field, field_error, float_field

rclpy = pytest.importorskip('rclpy')
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from mm_common.ros.params import ParameterSnapshot, declare_parameters  # noqa: E402

pytestmark = pytest.mark.node


@dataclasses.dataclass(frozen=True)
class ToyParams:
    """One field of each kind the nodes use, and a cross-field rule."""

    gain: float = float_field(1.0, 'a gain [1/s]', 0.0, 10.0)
    limit: float = float_field(2.0, 'a limit without a range [m]')
    every: int = field(5, 'every N ticks', range=(1, 100))
    mode: str = field('a', 'a | b')
    use_x: bool = field(True, 'a switch')
    weights: tuple = field((1.0, 2.0, 3.0), 'three weights [-]', range=(0.0, 5.0))
    names: tuple = field(('j1', 'j2'), 'joint names')
    frozen_m: float = float_field(0.1, 'a structural length [m]', 0.0, 1.0, read_only=True)

    def __post_init__(self):
        if self.mode not in ('a', 'b'):
            raise InvalidParameter(f"mode must be 'a' or 'b', got {self.mode!r}")
        if not self.gain < self.limit:
            raise InvalidParameter(f'need gain < limit, got gain={self.gain}, limit={self.limit}')
        object.__setattr__(self, 'weights', tuple(float(w) for w in self.weights))


def _node(ctx, overrides: dict | None = None) -> Node:
    return Node('toy', context=ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in (overrides or {}).items()])


@pytest.mark.parametrize('overrides, says', [
    ({'gain': 50.0}, 'toy: parameter gain = 50.0: out of range, valid [0.0, 10.0]'),
    ({'gain': 'abc'}, "toy: parameter gain = 'abc': expected a double, got a string"),
    ({'gain': 2}, 'toy: parameter gain = 2: expected a double, got an integer (write 2.0)'),
    ({'gain': math.nan}, 'toy: parameter gain = nan: must be finite, valid [0.0, 10.0]'),
    ({'limit': math.inf}, 'toy: parameter limit = inf: must be finite'),
    ({'every': 0}, 'toy: parameter every = 0: out of range, valid [1, 100]'),
    ({'every': 2.5}, 'toy: parameter every = 2.5: expected an integer, got a double'),
    ({'use_x': 1}, 'toy: parameter use_x = 1: expected a bool (true or false), got an integer'),
    ({'mode': 3}, 'toy: parameter mode = 3: expected a string, got an integer'),
    ({'mode': 'c'}, "toy: parameter mode = 'c': mode must be 'a' or 'b', got 'c'"),
    ({'weights': [1.0, 9.0, 1.0]},
     'toy: parameter weights = [1.0, 9.0, 1.0]: element 1 (9.0): out of range, valid [0.0, 5.0]'),
    ({'weights': [1.0, math.nan, 1.0]}, 'element 1 (nan): must be finite'),
    ({'weights': 'abc'}, "toy: parameter weights = 'abc': expected a list, got a string"),
    ({'names': [1, 2]}, 'element 0 (1): expected a string, got an integer'),
    ({'gain': 3.0, 'limit': 2.5},
     'toy: parameters gain = 3.0, limit = 2.5: need gain < limit, got gain=3.0, limit=2.5'),
])
def test_invalid_start_up_value_is_one_line_naming_node_parameter_value_and_range(
        ctx, overrides, says):
    """Types, finiteness, metadata ranges (also for integers and list elements) and the
    dataclass's own checks all raise InvalidParameter with one line."""
    node = _node(ctx, overrides)
    try:
        with pytest.raises(InvalidParameter) as err:
            declare_parameters(node, ToyParams)
    finally:
        node.destroy_node()
    text = str(err.value)
    assert says in text and '\n' not in text, text


def test_valid_overrides_give_the_snapshot(ctx):
    """Integers in a list of doubles are accepted (YAML writes [1, 2, 3]) and become floats."""
    node = _node(ctx, {'gain': 0.5, 'weights': [1, 2, 3], 'names': ['a', 'b', 'c']})
    p = declare_parameters(node, ToyParams)
    node.destroy_node()
    assert p.gain == 0.5 and p.weights == (1.0, 2.0, 3.0) and p.names == ('a', 'b', 'c')


def test_a_value_rclpy_rejects_itself_is_reported_in_one_line(ctx):
    """A ParameterException rclpy raises while declaring (here: the name is taken) becomes
    InvalidParameter naming the node, the parameter and its value."""
    @dataclasses.dataclass(frozen=True)
    class Odd:
        x: float = float_field(0.5, 'x [-]', 0.0, 1.0)

    node = _node(ctx)
    node.declare_parameter('x', 0.5)       # already declared: rclpy raises
    try:
        with pytest.raises(InvalidParameter, match=r"^toy: parameter x = 0.5: Parameter\(s\) "
                                                   r"already declared: \['x'\]$"):
            declare_parameters(node, Odd)
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, says', [
    ('gain', 50.0, 'out of range'),                        # rclpy's descriptor check
    ('limit', math.nan, 'parameter limit = nan: must be finite'),
    ('limit', 0.5, 'parameter limit = 0.5: need gain < limit'),
    ('weights', [1.0, 2.0, 7.0], 'element 2 (7.0): out of range, valid [0.0, 5.0]'),
    ('weights', ['x', 'y', 'z'], "element 0 ('x'): expected a double, got a string"),
    ('every', 1000, 'out of range'),
    ('mode', 'z', "mode must be 'a' or 'b'"),
    ('gain', 'abc', 'Wrong parameter type'),               # rclpy's type check
    ('frozen_m', 0.2, 'read-only'),
])
def test_invalid_update_is_rejected_with_the_reason_and_changes_nothing(ctx, name, value, says):
    """set_parameters answers unsuccessful with the reason; the snapshot, the ROS parameter and
    the on_change callback stay untouched."""
    node = _node(ctx)
    changes = []
    snap = ParameterSnapshot(node, ToyParams, on_change=changes.append)
    before = snap.value
    ros_before = node.get_parameter(name).value
    try:
        [result] = node.set_parameters([Parameter(name, value=value)])
        assert not result.successful and says in result.reason, result.reason
        assert snap.value is before and changes == []
        assert node.get_parameter(name).value == ros_before
    finally:
        node.destroy_node()


def test_valid_update_is_applied_once(ctx):
    """A valid update swaps the snapshot and calls on_change with it."""
    node = _node(ctx)
    changes = []
    snap = ParameterSnapshot(node, ToyParams, on_change=changes.append)
    [result] = node.set_parameters([Parameter('weights', value=[0, 1, 2])])
    node.destroy_node()
    assert result.successful
    assert snap.value.weights == (0.0, 1.0, 2.0) and changes == [snap.value]


# ROS-free: the field checks alone, by property.
FIELDS = {f.name: f for f in dataclasses.fields(ToyParams)}


@settings(max_examples=60, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_a_ranged_double_is_valid_exactly_when_finite_and_in_range(x):
    """field_error(gain, x) is None iff 0 <= x <= 10; otherwise the reason names the range."""
    why = field_error(FIELDS['gain'], x)
    assert (why is None) == (math.isfinite(x) and 0.0 <= x <= 10.0)
    if why is not None:
        assert 'valid [0.0, 10.0]' in why


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=True), st.integers(-10, 10), st.text(max_size=2)),
                max_size=5))
def test_a_ranged_list_is_valid_exactly_when_every_element_is(values):
    """A list field accepts numbers (integers included) that are finite and in range, element by
    element; check_fields raises InvalidParameter naming the field and the first bad element."""
    ok = all(not isinstance(v, str) and math.isfinite(v) and 0.0 <= v <= 5.0 for v in values)
    assert (field_error(FIELDS['weights'], values) is None) == ok
    if not ok:
        with pytest.raises(InvalidParameter, match=r'^parameter weights = .*: element \d+ '):
            check_fields(ToyParams, {'weights': values})
