"""Properties (hypothesis) of the coordinator's input checks.

/joy (teleop.joy_problem): a message with a NaN or Inf axis, an axis beyond ±1 or (unless it is
empty: no input yet, v = 0) fewer axes or buttons than the mapping reads is rejected with that
reason; every accepted message maps to a
finite EE velocity within the mapping's scales (teleop_twist_joy's mapping, §5.4.2), so no
accepted /joy can ask for more than the configured speed.
/joint_states (coordinator_node.joint_state_needs_check): a sample that could start a new epoch
or a new target period is always checked.
"""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mm_coordinator.coordinator_node import joint_state_needs_check
from mm_coordinator.teleop import MAX_JOY_AXIS, JoyInput, TeleopParams, joy_problem, \
    joy_to_velocity

FAST = settings(max_examples=60, deadline=None)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
AXIS = st.floats(-MAX_JOY_AXIS, MAX_JOY_AXIS)
PARAMS = st.builds(
    TeleopParams,
    require_enable_button=st.booleans(),
    enable_button=st.integers(0, 5),
    enable_turbo_button=st.integers(-1, 5),
    axis_linear=st.tuples(st.integers(-1, 7), st.integers(-1, 7), st.integers(-1, 7)),
)


def _needs(p: TeleopParams) -> tuple[int, int]:
    axes = max(p.axis_linear) + 1
    buttons = max(p.enable_button + 1 if p.require_enable_button else 0,
                  p.enable_turbo_button + 1)
    return axes, buttons


@st.composite
def valid_joys(draw, p: TeleopParams):
    na, nb = _needs(p)
    axes = draw(st.lists(AXIS, min_size=na, max_size=na + 3))
    buttons = draw(st.lists(st.integers(0, 1), min_size=nb, max_size=nb + 3))
    return axes, buttons


@FAST
@given(st.data(), PARAMS)
def test_an_accepted_joy_maps_to_a_finite_bounded_velocity(data, p):
    axes, buttons = data.draw(valid_joys(p))
    assert joy_problem(axes, buttons, p) is None
    v, _, turbo = joy_to_velocity(JoyInput(0.0, axes, buttons), p)
    scale = np.abs(p.scale_linear_turbo if turbo else p.scale_linear)
    assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= scale + 1e-15)


@FAST
@given(st.data(), PARAMS, NON_FINITE)
def test_a_non_finite_axis_is_rejected(data, p, bad):
    axes, buttons = data.draw(valid_joys(p))
    axes = axes + [0.0] if not axes else axes
    axes[data.draw(st.integers(0, len(axes) - 1))] = bad
    assert joy_problem(axes, buttons, p) == 'non_finite'


@FAST
@given(st.data(), PARAMS, st.floats(MAX_JOY_AXIS, 1e300, exclude_min=True), st.booleans())
def test_an_axis_beyond_one_is_rejected(data, p, big, negative):
    axes, buttons = data.draw(valid_joys(p))
    axes = axes + [0.0] if not axes else axes
    axes[data.draw(st.integers(0, len(axes) - 1))] = -big if negative else big
    assert joy_problem(axes, buttons, p) == 'out_of_range'


@FAST
@given(st.data(), PARAMS)
def test_too_few_axes_or_buttons_is_wrong_size(data, p):
    na, nb = _needs(p)
    axes, buttons = data.draw(valid_joys(p))
    short_axes = data.draw(st.booleans()) and na > 0
    if short_axes or nb == 0:
        if na == 0:
            return                    # the mapping reads nothing: any size is enough
        axes = axes[:data.draw(st.integers(0, na - 1))]
    else:
        buttons = buttons[:data.draw(st.integers(0, nb - 1))]
    if not axes and not buttons:      # no input yet: valid, v = 0
        assert joy_problem(axes, buttons, p) is None
        assert not np.any(joy_to_velocity(JoyInput(0.0, axes, buttons), p)[0])
    else:
        assert joy_problem(axes, buttons, p) == 'wrong_size'


@FAST
@given(st.integers(0, 10**12), st.integers(-1, 10**12), st.integers(-1, 10**6),
       st.integers(-1, 10**6))
def test_a_sample_that_could_reset_or_tick_is_always_checked(stamp, last_valid, period, last):
    """Skipped unread only when it is neither behind the last valid sample (a possible jump
    back) nor of a new target period (a possible tick)."""
    skipped = not joint_state_needs_check(stamp, last_valid, period, last)
    assert skipped == (stamp >= last_valid and period <= last)
