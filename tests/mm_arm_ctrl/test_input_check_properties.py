"""Properties (hypothesis) of ArmController's input checks: a joint state that is not finite or
not six joints gives INVALID_STATE and the last gravity torque; a target with any non-finite
entry gives INVALID_TARGET and the hold; the torque is finite and within the limits either way."""
import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.controller import ArmController, ControllerStatus, TaskTarget
from mm_arm_ctrl.params import ArmControllerParams

FAST = settings(max_examples=30, deadline=None)
CTL = ArmController(ArmControllerParams())
KIN = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082)
Q0 = np.array([0.0, 0.6, -2.9, 0.0, 0.6, 0.0])
P0, R0 = KIN.tool_pose(Q0)
CLOCK = itertools.count(1)

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
FINITE_Q = st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6).map(np.array)


def _now() -> float:
    return next(CLOCK) * 1e-3


def _safe(tau) -> bool:
    return tau.shape == (6,) and bool(np.all(np.isfinite(tau))) and bool(
        np.all(np.abs(tau) <= CTL.limits + 1e-9))


def _good_target(t: float) -> TaskTarget:
    return TaskTarget(t, P0.copy(), R0.copy(), np.zeros(6), np.zeros(6))


@st.composite
def bad_states(draw):
    """(q, dq) with a non-finite entry somewhere, or of a size other than 6."""
    if draw(st.booleans()):
        q, dq = np.array(Q0), np.zeros(6)
        which = draw(st.sampled_from(['q', 'dq']))
        arr = q if which == 'q' else dq
        arr[draw(st.integers(0, 5))] = draw(NON_FINITE)
        return q, dq
    n = draw(st.integers(0, 9).filter(lambda k: k != 6))
    return np.zeros(n), (np.zeros(n) if draw(st.booleans()) else np.zeros(6))


@FAST
@given(bad_states())
def test_a_bad_joint_state_gives_invalid_state_and_the_last_gravity_torque(state):
    """INVALID_STATE; the torque is gravity at the last good q (clamped), finite, within limits."""
    t = _now()
    CTL.tick(t, Q0, np.zeros(6), _good_target(t))          # the last good state is Q0
    tau = CTL.tick(_now(), *state, _good_target(t))
    assert CTL.status is ControllerStatus.INVALID_STATE and _safe(tau)
    np.testing.assert_allclose(tau, np.clip(KIN.gravity(Q0), -CTL.limits, CTL.limits), atol=1e-6)


@FAST
@given(FINITE_Q, st.sampled_from(['p', 'R', 'v', 'a']), st.integers(0, 8), NON_FINITE)
def test_a_non_finite_target_gives_invalid_target_and_a_safe_torque(q, field, i, bad):
    """Any non-finite entry in the target's pose, twist or acceleration: INVALID_TARGET and a
    finite torque within the limits, at any finite joint state."""
    t = _now()
    tg = _good_target(t)
    arr = getattr(tg, field)
    arr.flat[i % arr.size] = bad
    tau = CTL.tick(t, q, np.zeros(6), tg)
    assert CTL.status is ControllerStatus.INVALID_TARGET and _safe(tau)


@FAST
@given(FINITE_Q, st.lists(st.floats(-50.0, 50.0), min_size=6, max_size=6).map(np.array))
def test_any_finite_state_gives_a_finite_torque_within_limits(q, dq):
    """Finite joint states anywhere (singular ones included) with a finite target: the torque is
    finite and within the limits."""
    t = _now()
    tau = CTL.tick(t, q, dq, _good_target(t))
    assert _safe(tau) and CTL.status is not ControllerStatus.INVALID_STATE
