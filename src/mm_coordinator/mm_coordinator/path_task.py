"""End-effector path tasks for the arm (ROS-free): pose paths in ``arm_base`` with a time law.

A task is a sequence of straight segments between poses (a line is one segment; a waypoint
sequence several, stopping at each waypoint). Each segment moves its position along the straight
line and its orientation along the geodesic (rotation vector scaled by the same progress), with a
trapezoidal time law of the path length: accelerate at ``accel_mps2`` to ``speed_mps``, cruise,
decelerate (a triangle when the segment is short). Rotation-only segments use
``angular_speed_rps`` / ``angular_accel_rps2``.

This is the "task" part of the coordinator (Fig. 5.2); the event-based motion reference s of
Ch. 5 can later drive :meth:`PathTask.sample_at_progress` instead of time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mm_common.errors import InvalidParameter


class PathTaskError(InvalidParameter):
    """A path task is malformed (too few points, non-positive speed, ...); a ValueError too."""


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (ROS convention), shape (3, 3)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _log3(R: np.ndarray) -> np.ndarray:
    c = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    th = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-9:
        return 0.5 * w
    if math.pi - th < 1e-6:
        # axis from the symmetric part
        A = 0.5 * (R + np.eye(3))
        k = int(np.argmax(np.diag(A)))
        axis = A[:, k] / math.sqrt(max(A[k, k], 1e-12))
        return th * axis / np.linalg.norm(axis)
    return th / (2.0 * math.sin(th)) * w


def _exp3(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3)
    k = w / th
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K)


@dataclass(frozen=True)
class TrapezoidLaw:
    """Trapezoidal time law for a distance L [m or rad] with speed v and acceleration a."""

    length: float
    speed: float
    accel: float

    def __post_init__(self):
        if self.speed <= 0.0 or self.accel <= 0.0:
            raise PathTaskError(f'speed and acceleration must be positive, got {self.speed}, '
                                f'{self.accel}')

    @property
    def _ta_vp(self) -> tuple[float, float]:
        ta = self.speed / self.accel
        if self.accel * ta * ta >= self.length:   # triangle
            ta = math.sqrt(self.length / self.accel)
        return ta, self.accel * ta

    @property
    def duration(self) -> float:
        if self.length <= 0.0:
            return 0.0
        ta, vp = self._ta_vp
        return 2.0 * ta + (self.length - vp * ta) / vp

    def sample(self, t: float) -> tuple[float, float, float]:
        """(s [m], ds/dt [m/s], d²s/dt² [m/s²]) at t [s] from the segment start."""
        if self.length <= 0.0:
            return 0.0, 0.0, 0.0
        ta, vp = self._ta_vp
        T = self.duration
        a = self.accel
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return self.length, 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t <= T - ta:
            return 0.5 * a * ta * ta + vp * (t - ta), vp, 0.0
        r = T - t
        return self.length - 0.5 * a * r * r, a * r, -a


@dataclass(frozen=True)
class EESample:
    """Desired EE state: p (3,) [m], R (3, 3), twist (6,) [m/s; rad/s], accel (6,)."""

    p: np.ndarray
    R: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    done: bool


class PoseSegment:
    """Straight line in position and geodesic in orientation from pose A to pose B."""

    def __init__(self, p0, R0, p1, R1, speed_mps: float, accel_mps2: float,
                 angular_speed_rps: float = 0.5, angular_accel_rps2: float = 1.0):
        self.p0 = np.asarray(p0, dtype=float)
        self.p1 = np.asarray(p1, dtype=float)
        self.R0 = np.asarray(R0, dtype=float)
        self.w = _log3(np.asarray(R1, dtype=float) @ self.R0.T)   # rotation A -> B (base frame)
        L = float(np.linalg.norm(self.p1 - self.p0))
        ang = float(np.linalg.norm(self.w))
        # Progress law on the dominant quantity, so both finish together.
        t_lin = TrapezoidLaw(L, speed_mps, accel_mps2).duration if L > 0 else 0.0
        t_ang = TrapezoidLaw(ang, angular_speed_rps, angular_accel_rps2).duration if ang > 0 else 0.0
        if t_lin >= t_ang and L > 0:
            self.law = TrapezoidLaw(L, speed_mps, accel_mps2)
            self.length = L
        elif ang > 0:
            self.law = TrapezoidLaw(ang, angular_speed_rps, angular_accel_rps2)
            self.length = ang
        else:
            self.law = TrapezoidLaw(0.0, 1.0, 1.0)
            self.length = 0.0
        self.duration = self.law.duration

    def sample(self, t: float) -> EESample:
        s, ds, dds = self.law.sample(t)
        f = s / self.length if self.length > 0 else 1.0
        df = ds / self.length if self.length > 0 else 0.0
        ddf = dds / self.length if self.length > 0 else 0.0
        dp = self.p1 - self.p0
        p = self.p0 + f * dp
        R = _exp3(f * self.w) @ self.R0
        twist = np.concatenate([df * dp, df * self.w])
        accel = np.concatenate([ddf * dp, ddf * self.w])
        return EESample(p, R, twist, accel, t >= self.duration)


class PathTask:
    """A timed sequence of pose segments, starting after ``start_delay_s``.

    Args:
        poses: list of (p (3,), R (3, 3)), at least two.
        speed_mps, accel_mps2: linear time law; angular_speed_rps, angular_accel_rps2: for
            rotation-dominated segments.
        start_delay_s: hold at the first pose this long [s].
    """

    def __init__(self, poses, speed_mps: float, accel_mps2: float, start_delay_s: float = 0.0,
                 angular_speed_rps: float = 0.5, angular_accel_rps2: float = 1.0):
        if len(poses) < 2:
            raise PathTaskError('a path task needs at least two poses')
        if start_delay_s < 0.0:
            raise PathTaskError(f'start_delay_s must be >= 0, got {start_delay_s}')
        self.segments = [PoseSegment(a[0], a[1], b[0], b[1], speed_mps, accel_mps2,
                                     angular_speed_rps, angular_accel_rps2)
                         for a, b in zip(poses[:-1], poses[1:])]
        self.start_delay_s = start_delay_s
        self.duration = start_delay_s + sum(s.duration for s in self.segments)

    def sample(self, t: float) -> EESample:
        """Desired EE state at t [s] from the task start."""
        t = t - self.start_delay_s
        if t <= 0.0:
            s = self.segments[0].sample(0.0)
            return EESample(s.p, s.R, np.zeros(6), np.zeros(6), False)
        for seg in self.segments:
            if t < seg.duration:
                return seg.sample(t)
            t -= seg.duration
        s = self.segments[-1].sample(self.segments[-1].duration)
        return EESample(s.p, s.R, np.zeros(6), np.zeros(6), True)


def line_task(start, end, R, speed_mps: float, accel_mps2: float, start_delay_s: float = 0.0,
              approach_from=None, approach_speed_mps: float = 0.1) -> PathTask:
    """A line from ``start`` to ``end`` [m] at fixed orientation R, optionally preceded by an
    approach segment from the pose ``approach_from`` = (p, R) (e.g. the measured initial pose)."""
    poses = [(np.asarray(start, float), R), (np.asarray(end, float), R)]
    if approach_from is not None:
        p0, R0 = approach_from
        if np.linalg.norm(np.asarray(p0) - poses[0][0]) > 1e-4 or \
                np.linalg.norm(_log3(np.asarray(R0) @ R.T)) > 1e-3:
            first = PoseSegment(p0, R0, poses[0][0], R, approach_speed_mps, accel_mps2)
            task = PathTask(poses, speed_mps, accel_mps2, 0.0)
            task.segments.insert(0, first)
            task.start_delay_s = start_delay_s
            task.duration = start_delay_s + sum(s.duration for s in task.segments)
            return task
    return PathTask(poses, speed_mps, accel_mps2, start_delay_s)
