"""EE path task: trapezoidal time law and pose segments."""
import numpy as np
import pytest

from mm_common.errors import MMError
from mm_coordinator.path_task import (PathTask, PathTaskError, TrapezoidLaw, line_task,
                                      rpy_to_matrix)


def test_trapezoid_reaches_length_with_limits():
    """s(T) = L, |ṡ| <= v, |s̈| <= a, ṡ = ds/dt numerically; a short segment is a triangle."""
    for L, v, a in ((0.2, 0.05, 0.5), (0.01, 0.2, 0.5)):
        law = TrapezoidLaw(L, v, a)
        ts = np.linspace(0, law.duration, 2001)
        s = np.array([law.sample(t) for t in ts])
        assert s[-1, 0] == pytest.approx(L)
        assert np.all(s[:, 1] <= v + 1e-12) and np.all(np.abs(s[:, 2]) <= a + 1e-12)
        np.testing.assert_allclose(np.gradient(s[:, 0], ts)[5:-5], s[5:-5, 1], atol=2e-3 * v + 1e-4)
    assert TrapezoidLaw(0.6, 0.2, 2.0).duration == pytest.approx(3.1)


def test_line_task_samples():
    """Holds the start during the delay, moves along the line at fixed R, ends done at the end."""
    R = rpy_to_matrix(np.pi, 0.0, 0.3)
    task = line_task([0.7, 0.15, -0.3], [0.9, 0.15, -0.3], R, 0.05, 0.5, start_delay_s=0.3)
    s0 = task.sample(0.1)
    np.testing.assert_allclose(s0.p, [0.7, 0.15, -0.3])
    assert not s0.done and not s0.twist.any()
    mid = task.sample(0.3 + task.segments[0].duration / 2)
    np.testing.assert_allclose(mid.p, [0.8, 0.15, -0.3], atol=1e-12)
    np.testing.assert_allclose(mid.R, R)
    assert mid.twist[0] == pytest.approx(0.05)
    end = task.sample(task.duration + 1)
    assert end.done
    np.testing.assert_allclose(end.p, [0.9, 0.15, -0.3])


def test_approach_segment_from_measured_pose():
    """A measured pose away from the start adds a first segment that ends at the start."""
    R = np.eye(3)
    R0 = rpy_to_matrix(0.1, 0.0, 0.0)
    task = line_task([0.5, 0, 0], [0.6, 0, 0], R, 0.1, 0.5, approach_from=(np.array([0.45, 0, 0]), R0))
    assert len(task.segments) == 2
    first_end = task.sample(task.segments[0].duration + 1e-9)
    np.testing.assert_allclose(first_end.p, [0.5, 0, 0], atol=1e-6)
    np.testing.assert_allclose(first_end.R, R, atol=1e-6)
    same = line_task([0.5, 0, 0], [0.6, 0, 0], R, 0.1, 0.5, approach_from=(np.array([0.5, 0, 0]), R))
    assert len(same.segments) == 1


def test_rotation_segment_twist_matches_motion():
    """The angular feed-forward integrates to the orientation change."""
    R1 = rpy_to_matrix(0.0, 0.0, 0.5)
    task = PathTask([(np.zeros(3), np.eye(3)), (np.zeros(3), R1)], 0.1, 0.5)
    ts = np.linspace(0, task.duration, 4001)
    wz = np.array([task.sample(t).twist[5] for t in ts])
    assert np.trapezoid(wz, ts) == pytest.approx(0.5, rel=1e-3)


def test_bad_tasks_are_refused():
    """Fewer than two poses or non-positive speeds raise PathTaskError (MMError, ValueError)."""
    with pytest.raises(PathTaskError):
        PathTask([(np.zeros(3), np.eye(3))], 0.1, 0.5)
    with pytest.raises(PathTaskError):
        TrapezoidLaw(1.0, 0.0, 1.0)
    assert issubclass(PathTaskError, MMError) and issubclass(PathTaskError, ValueError)
