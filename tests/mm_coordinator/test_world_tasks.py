"""World tasks of Ch. 5 (mm_coordinator.world_tasks): the goal sequence with s by projection
(frozen while the EE is held, dwell at each goal, the base's chase point), its time-based
variant, teleop with the manipulability speed law, and validation."""
import math

import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_coordinator.motion_reference import MotionReferenceParams
from mm_coordinator.teleop import JoyInput, TeleopParams
from mm_coordinator.world_tasks import (GoalSequenceTask, TeleopSpeedLaw, TeleopTask,
                                        flat_goals)

DOWN = np.diag([1.0, -1.0, -1.0])
GOALS = np.array([[0.0, 0.0, 0.8], [1.0, 0.0, 0.8], [1.0, 1.0, 0.8]])
MRP = MotionReferenceParams(speed_mps=0.2, accel_mps2=0.2, arrive_tol_m=0.005)


class _Ee:
    """A point-mass EE tracking the reference with a PD loop (ÿ = ẍ_d + 20 (ẏ_d − ẏ) + 100 (y_d − y))."""

    def __init__(self, y):
        self.y, self.v = np.array(y, float), np.zeros(3)

    def step(self, smp, dt):
        a = smp.accel[:3] + 20.0 * (smp.twist[:3] - self.v) + 100.0 * (smp.p - self.y)
        self.v += a * dt
        self.y += self.v * dt


def _follow(task, ee, t0, t1, dt=0.01, held=False):
    """Tick the task from t0 to t1; the EE tracks the reference unless ``held``. Samples."""
    out = []
    t = t0
    while t < t1 - 1e-9:
        t += dt
        smp = task.update(t, ee.y)
        out.append((t, smp))
        if not held:
            ee.step(smp, dt)
    return out


def test_s_freezes_while_the_ee_is_held_and_resumes_without_replanning():
    """A held EE keeps s, ṡ and the reference constant; released, s resumes from where it was."""
    task = GoalSequenceTask(GOALS, DOWN, MRP, dwell_s=0.5, lookahead_m=0.2)
    ee = _Ee(GOALS[0])
    t = _follow(task, ee, 0.0, 3.0)[-1][0]
    ee.v[:] = 0.0
    frozen = _follow(task, ee, t, t + 2.0, held=True)
    ss = [smp.s for _, smp in frozen]
    assert 0.1 < ss[0] and max(ss) - min(ss) < 1e-12
    assert np.ptp([smp.p for _, smp in frozen], axis=0).max() < 1e-12
    resumed = _follow(task, ee, t + 2.0, t + 4.0)
    assert resumed[-1][1].s > ss[-1] + 0.1


def test_goals_are_held_for_the_dwell_then_the_next_segment_starts():
    """On arrival the reference holds the goal (zero feed-forward) for dwell_s; the base's chase
    point is lookahead_m ahead along the segment, clamped to its goal."""
    task = GoalSequenceTask(GOALS, DOWN, MRP, dwell_s=1.0, lookahead_m=0.3)
    ee = _Ee(GOALS[0])
    run = _follow(task, ee, 0.0, 12.0)
    first = next(t for t, smp in run if smp.goal == 2)       # the second segment started
    arrived = next(t for t, smp in run if np.allclose(smp.p, GOALS[1]) and smp.ds == 0.0)
    assert first - arrived >= 1.0 - 0.02
    mid = next(smp for t, smp in run if smp.goal == 1 and 0.3 < smp.s < 0.5)
    np.testing.assert_allclose(mid.chase_xy, [min(mid.s + 0.3, 1.0), 0.0], atol=1e-6)
    done = _follow(task, ee, 12.0, 25.0)[-1][1]
    assert done.done and np.linalg.norm(done.p - GOALS[-1]) < MRP.arrive_tol_m


def test_time_based_s_runs_with_time_even_when_the_ee_is_held():
    """time_based: s follows the trapezoid from t0 whatever the EE does (Ch. 3's comparison)."""
    task = GoalSequenceTask(GOALS, DOWN, MRP, 0.5, 0.2, law='time_based', t0=1.0)
    a = task.update(2.0, GOALS[0])
    b = task.update(4.0, GOALS[0])
    assert b.s > a.s + 0.2
    assert b.ds == pytest.approx(0.2)


def test_teleop_speed_law_table():
    """σ = 1 above ratio_slow, 0 at ratio_stop and below, linear between; and 0 once the
    target leads the EE by max_lead_m (1 up to half of it)."""
    law = TeleopSpeedLaw(ratio_stop=0.1, ratio_slow=0.2, max_lead_m=0.04)
    assert law.scale(0.5, 0.0) == 1.0
    assert law.scale(0.15, 0.0) == pytest.approx(0.5)
    assert law.scale(0.05, 0.0) == 0.0
    assert law.scale(0.5, 0.02) == 1.0
    assert law.scale(0.5, 0.03) == pytest.approx(0.5)
    assert law.scale(0.5, 0.05) == 0.0


def test_teleop_task_stops_s_at_minimum_manipulability():
    """With the dead-man pressed, the target moves at the scaled speed; at the manipulability
    minimum σ = 0 and the target (and s) come to rest at the deceleration bound; time_based
    keeps moving."""
    prm = TeleopParams(enable_button=0, axis_linear=(0, -1, -1), scale_linear=(0.1, 0.1, 0.1),
                       max_accel_mps2=1.0, max_decel_mps2=1.0)

    def run(law, ratio_after):
        task = TeleopTask(prm, np.zeros(3), DOWN, 0.0, TeleopSpeedLaw(), law)
        for k in range(1, 301):
            t = 0.01 * k
            ratio = 0.5 if t < 1.5 else ratio_after
            smp = task.update(t, task.target.position, ratio, JoyInput(t, [1.0], [1]))
        return task, smp

    task, smp = run('non_time', 0.05)
    assert task.sigma == 0.0 and smp.ds == pytest.approx(0.0, abs=1e-9)
    s_stop = smp.s
    assert 0.1 < s_stop < 0.17                 # 1.5 s at 0.1 m/s, then a 0.1 m/s stop at 1 m/s^2
    task_t, smp_t = run('time_based', 0.05)
    assert smp_t.s == pytest.approx(0.295, abs=0.01) and task_t.sigma == 1.0


@pytest.mark.parametrize('make, match', [
    (lambda: GoalSequenceTask(GOALS, DOWN, MRP, -1.0, 0.2), 'dwell_s'),
    (lambda: GoalSequenceTask(GOALS, DOWN, MRP, 1.0, 0.2, law='wall'), 'reference law'),
    (lambda: TeleopTask(TeleopParams(), np.zeros(3), DOWN, 0.0, law='x'), 'reference law'),
    (lambda: TeleopSpeedLaw(0.2, 0.1), 'ratio_stop'),
    (lambda: TeleopSpeedLaw(max_lead_m=0.0), 'max_lead_m'),
    (lambda: flat_goals([1.0, 2.0]), '3 finite values'),
    (lambda: flat_goals([1.0, 2.0, math.nan]), '3 finite values'),
])
def test_validation(make, match):
    """Bad parameters raise InvalidParameter saying what is valid."""
    with pytest.raises(InvalidParameter, match=match):
        make()


# mm_multi_task (config/scenarios/mm_multi_task.yaml): the goals after the measured start
MM_START = np.array([0.70, -0.15, 0.75])
MM_GOALS = flat_goals([3.0, -0.15, 0.75, 3.0, 2.2, 0.85, 0.7, 2.2, 0.75, 0.7, -0.15, 0.80])


def test_resume_goal_index_from_the_measured_tool_point():
    """A goal task (re)started at y goes on from the goal of the segment y is on; from the
    mm_multi_task start (5 cm from its last segment, the loop's close) it starts at goal 1."""
    from mm_coordinator.world_tasks import RESUME_PATH_TOL_M, resume_goal_index
    assert resume_goal_index(MM_START, MM_GOALS) == 0
    # on the way from goal 1 to goal 2, 1 cm off the segment: goal 2 next
    y = MM_GOALS[0] + 0.3 * (MM_GOALS[1] - MM_GOALS[0]) + np.array([0.01, 0.0, 0.0])
    assert resume_goal_index(y, MM_GOALS) == 1
    # at goal 2 (its dwell): the later segment, goal 3 next
    assert resume_goal_index(MM_GOALS[1] + 0.002, MM_GOALS) == 2
    # at the last goal: approach it (already there: done)
    assert resume_goal_index(MM_GOALS[-1], MM_GOALS) == len(MM_GOALS) - 1
    # on the first segment (before goal 1) or anywhere off the path: from the start
    assert resume_goal_index(0.5 * (MM_START + MM_GOALS[0]), MM_GOALS) == 0
    assert resume_goal_index([10.0, 10.0, 0.8], MM_GOALS) == 0
    # just beyond the tolerance: not on the segment
    off = np.array([0.0, 0.0, RESUME_PATH_TOL_M + 1e-3])
    assert resume_goal_index(0.5 * (MM_GOALS[2] + MM_GOALS[3]) + off, MM_GOALS,
                             RESUME_PATH_TOL_M) == 0
    assert resume_goal_index(MM_GOALS[0], MM_GOALS[:1]) == 0       # a single goal


def test_a_restarted_goal_task_goes_on_towards_the_goal_it_was_approaching():
    """Kill the task mid-way from goal 1 to goal 2 and start a new one at the tool point, as
    the restarted coordinator does (resume_task_goals): it approaches goal 2 (not goal 1 again)
    with the reference the killed task had there (s on the segment by projection, the same ṡ_d:
    not from rest while the EE moves), and reaches goal 2. time_based: from the tool point."""
    from mm_coordinator.world_tasks import resume_task_goals
    task = GoalSequenceTask(GOALS, DOWN, MRP, 0.2, 0.2)
    ee, t, dt = _Ee(GOALS[0]), 0.0, 0.01
    smp = task.update(t, ee.y)
    while not (smp.goal == 2 and np.linalg.norm(ee.y - GOALS[1]) > 0.2):
        t += dt
        ee.step(smp, dt)
        smp = task.update(t, ee.y)
    t += dt
    ee.step(smp, dt)
    pts, j = resume_task_goals(ee.y, GOALS[1:])
    assert j == 1
    np.testing.assert_array_equal(pts, GOALS[1:])
    again = GoalSequenceTask(pts, DOWN, MRP, 0.2, 0.2, t0=t)
    first, killed = again.update(t, ee.y), task.update(t, ee.y)
    assert first.goal + j == killed.goal == 2
    np.testing.assert_allclose(first.p, killed.p, atol=1e-12)
    np.testing.assert_allclose(first.twist, killed.twist, atol=1e-12)
    assert first.ds > 0.1
    smp, d0 = first, np.linalg.norm(ee.y - GOALS[2])
    for _ in range(3000):
        assert smp.goal + j == 2
        t += dt
        ee.step(smp, dt)
        smp = again.update(t, ee.y)
        if smp.done:
            break
    assert smp.done and np.linalg.norm(ee.y - GOALS[2]) < 0.005 < d0
    pts, j = resume_task_goals(ee.y, GOALS[1:], 'time_based')
    np.testing.assert_array_equal(pts[0], ee.y)
    # off every segment: the task from the tool point
    pts, j = resume_task_goals(GOALS[0], GOALS[1:])
    assert j == 0 and np.array_equal(pts, GOALS)
