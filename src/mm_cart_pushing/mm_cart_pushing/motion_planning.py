"""Cart motion planning (§6.3.1), event-based: paths parameterised by the motion reference s.

A path gives the cart reference (x_c, y_c, theta_c) and its derivatives with respect to s, never
with respect to time. Time enters only through the rate of s (ds/dt from the speed law or the
coordinator, :func:`reference_at`), and s itself comes from the estimated cart state projected onto
the path (:class:`CartPathProjector`): when the cart is held back its projection stops, so s
freezes and the reference waits for it (the behaviour of Fig. 6.9).

Paths (docs/mm_cart_pushing.md#motion-planning):

* :class:`SegmentPath` of :class:`LineSegment` (s = arc length of the axle midpoint, theta_c the
  segment's direction) and :class:`PivotSegment` (the axle midpoint stays, theta_c turns; s = the
  handle's arc length L |d theta|, so ds is a length on every segment).
  :func:`straight_path` and :func:`corner_path` (0.4 m along y, pivot, 0.4 m along x: Fig. 6.10)
  are built from them.
* :class:`SinePath`: x_c = A sin(k y_c) + x0 with s = y_c (the text's motion reference for
  Fig. 6.11, x_c = 0.2 sin(1.8 y_c)).

Each path satisfies the nonholonomic constraint (6.6): the heading is the direction of the axle
midpoint's motion wherever it moves.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import InvalidCartPath


@dataclasses.dataclass(frozen=True)
class PathSample:
    """The cart reference at one s: position, heading and their s-derivatives.

    Attributes:
        s: the motion reference [m].
        p, dp, ddp, dddp: (x_c, y_c) and d/ds, d^2/ds^2, d^3/ds^3, each (2,).
        theta, dtheta, ddtheta: theta_c [rad] and its s-derivatives.
        pivot: True on a pivot segment (the axle midpoint does not move: det of the
            linearisation is zero there, docs/mm_cart_pushing.md#singular-linearisation).
    """

    s: float
    p: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray
    dddp: np.ndarray
    theta: float
    dtheta: float
    ddtheta: float
    pivot: bool = False


@dataclasses.dataclass(frozen=True)
class CartReference:
    """The cart reference in time: (x_c^d, y_c^d) with 3 derivatives, theta_c^d with 2.

    Attributes:
        s, s_dot: the motion reference and its rate.
        p, v, a, j: position, velocity, acceleration, jerk (2,) each.
        theta, omega, alpha: heading [rad], rate [rad/s], acceleration [rad/s^2].
        pivot: the sample's pivot flag.
    """

    s: float
    s_dot: float
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    theta: float
    omega: float
    alpha: float
    pivot: bool = False


def reference_at(path, s: float, s_dot: float, s_ddot: float = 0.0) -> CartReference:
    """Time derivatives from s-derivatives: x' = x_s s', x'' = x_ss s'^2 + x_s s'',
    x''' = x_sss s'^3 + 3 x_ss s' s'' (s''' = 0).

    Args:
        path: any path of this module.
        s: the motion reference [m]; s_dot [m/s], s_ddot [m/s^2] its rates.
    """
    q = path.sample(s)
    return CartReference(
        s=q.s, s_dot=s_dot, p=q.p, v=q.dp * s_dot, a=q.ddp * s_dot ** 2 + q.dp * s_ddot,
        j=q.dddp * s_dot ** 3 + 3.0 * q.ddp * s_dot * s_ddot, theta=q.theta,
        omega=q.dtheta * s_dot, alpha=q.ddtheta * s_dot ** 2 + q.dtheta * s_ddot, pivot=q.pivot)


def wrap_angle(a: float) -> float:
    """a wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------- segments
@dataclasses.dataclass(frozen=True)
class LineSegment:
    """Axle midpoint from ``start`` to ``end`` [m], heading along the segment."""

    start: tuple
    end: tuple

    def __post_init__(self):
        if math.dist(self.start, self.end) <= 1e-9:
            raise InvalidCartPath(f'line segment from {self.start} to {self.end} has no length')

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def heading(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    def sample(self, u: float, s: float) -> PathSample:
        """At arc length u in [0, length] from the start."""
        d = (np.asarray(self.end, float) - np.asarray(self.start, float)) / self.length
        z = np.zeros(2)
        return PathSample(s, np.asarray(self.start, float) + u * d, d, z, z, self.heading,
                          0.0, 0.0, False)

    def project(self, pose) -> float:
        """Arc length of the foot point of the axle midpoint, clamped to the segment [m]."""
        d = (np.asarray(self.end, float) - np.asarray(self.start, float)) / self.length
        u = float(np.dot(np.asarray(pose[:2], float) - np.asarray(self.start, float), d))
        return min(max(u, 0.0), self.length)


@dataclasses.dataclass(frozen=True)
class PivotSegment:
    """The cart turns in place about its axle midpoint ``point`` from ``theta_start`` to
    ``theta_end`` [rad]; s advances by ``length_scale_m`` per radian (the handle's arc length
    when the scale is L)."""

    point: tuple
    theta_start: float
    theta_end: float
    length_scale_m: float

    def __post_init__(self):
        if abs(self.theta_end - self.theta_start) <= 1e-9:
            raise InvalidCartPath('pivot segment turns by zero')
        if not self.length_scale_m > 0.0:
            raise InvalidCartPath(f'pivot length_scale_m must be > 0, got {self.length_scale_m}')

    @property
    def length(self) -> float:
        return self.length_scale_m * abs(self.theta_end - self.theta_start)

    @property
    def _direction(self) -> float:
        return math.copysign(1.0, self.theta_end - self.theta_start)

    def sample(self, u: float, s: float) -> PathSample:
        z = np.zeros(2)
        th = self.theta_start + self._direction * u / self.length_scale_m
        return PathSample(s, np.asarray(self.point, float), z, z, z, th,
                          self._direction / self.length_scale_m, 0.0, True)

    def project(self, pose) -> float:
        """Progress from the heading: L times the turned angle, clamped to the segment [m]."""
        turned = self._direction * wrap_angle(float(pose[2]) - self.theta_start)
        return min(max(turned * self.length_scale_m, 0.0), self.length)


class SegmentPath:
    """A sequence of line and pivot segments; s runs from 0 to the sum of their lengths.

    Args:
        segments: consecutive :class:`LineSegment` / :class:`PivotSegment`; each must start where
            the previous ends (position and heading).
    """

    def __init__(self, segments):
        self.segments = tuple(segments)
        if not self.segments:
            raise InvalidCartPath('a segment path needs at least one segment')
        for a, b in zip(self.segments, self.segments[1:]):
            ea, eb = a.sample(a.length, 0.0), b.sample(0.0, 0.0)
            if np.linalg.norm(ea.p - eb.p) > 1e-6 or abs(wrap_angle(ea.theta - eb.theta)) > 1e-6:
                raise InvalidCartPath(f'segment {b} does not start where {a} ends')
        self.starts = np.concatenate([[0.0], np.cumsum([g.length for g in self.segments])])

    @property
    def s_start(self) -> float:
        return 0.0

    @property
    def s_end(self) -> float:
        return float(self.starts[-1])

    def segment_index(self, s: float) -> int:
        """Index of the segment that holds s (the later one at a junction)."""
        i = int(np.searchsorted(self.starts, s, side='right')) - 1
        return min(max(i, 0), len(self.segments) - 1)

    def sample(self, s: float) -> PathSample:
        """The reference at s (clamped to [0, s_end])."""
        s = min(max(float(s), 0.0), self.s_end)
        i = self.segment_index(s)
        return self.segments[i].sample(s - self.starts[i], s)

    def project(self, pose, s_prev: float) -> float:
        """s of the estimated pose, searching from the segment of ``s_prev`` forward.

        Within a segment: the foot point (line) or the turned angle (pivot). A segment completed
        by the projection hands over to the next one, so s moves past a junction only when the
        cart has; it never jumps to a later segment the cart has not reached.
        """
        i = self.segment_index(s_prev)
        while True:
            g = self.segments[i]
            u = g.project(pose)
            if u < g.length - 1e-9 or i == len(self.segments) - 1:
                return float(self.starts[i] + u)
            i += 1


def straight_path(start_xy, end_xy) -> SegmentPath:
    """A straight push from ``start_xy`` to ``end_xy`` (Fig. 6.8: y from 1.675 to 2.675 m)."""
    return SegmentPath([LineSegment(tuple(start_xy), tuple(end_xy))])


def corner_path(start_xy, first_heading_rad: float = math.pi / 2, first_length_m: float = 0.4,
                turn_rad: float = -math.pi / 2, second_length_m: float = 0.4,
                pivot_length_scale_m: float = 0.89) -> SegmentPath:
    """Line, pivot about the axle midpoint, line (Fig. 6.10: 0.4 m along y, turn, 0.4 m along x).

    Args:
        start_xy: axle midpoint at s = 0 [m].
        first_heading_rad: heading of the first line (pi/2: along +y).
        turn_rad: signed turn of the pivot (-pi/2: clockwise, from +y to +x).
        pivot_length_scale_m: s per radian of the pivot (default L: the handle's arc length).
    """
    p0 = np.asarray(start_xy, float)
    h1 = first_heading_rad
    p1 = p0 + first_length_m * np.array([math.cos(h1), math.sin(h1)])
    h2 = h1 + turn_rad
    p2 = p1 + second_length_m * np.array([math.cos(h2), math.sin(h2)])
    return SegmentPath([LineSegment(tuple(p0), tuple(p1)),
                        PivotSegment(tuple(p1), h1, h2, pivot_length_scale_m),
                        LineSegment(tuple(p1), tuple(p2))])


# ---------------------------------------------------------------------------- the sine
@dataclasses.dataclass(frozen=True)
class SinePath:
    """x_c = A sin(k y_c) + x0, pushed towards +y, s = y_c (Fig. 6.11: A = 0.2 m, k = 1.8 /m).

    theta_c = atan2(1, x_c'(y)) is the direction of motion, so (6.6) holds along the path.
    """

    amplitude_m: float = 0.2
    wavenumber_per_m: float = 1.8
    x_offset_m: float = 0.0
    y_start_m: float = 0.0
    y_end_m: float = 3.0

    def __post_init__(self):
        if not self.y_end_m > self.y_start_m:
            raise InvalidCartPath(f'y_end_m ({self.y_end_m}) must exceed y_start_m ({self.y_start_m})')

    @property
    def s_start(self) -> float:
        return self.y_start_m

    @property
    def s_end(self) -> float:
        return self.y_end_m

    def sample(self, s: float) -> PathSample:
        y = min(max(float(s), self.y_start_m), self.y_end_m)
        A, k = self.amplitude_m, self.wavenumber_per_m
        sn, cs = math.sin(k * y), math.cos(k * y)
        a, da, dda = A * k * cs, -A * k * k * sn, -A * k ** 3 * cs   # x'(y) and its derivatives
        q = 1.0 + a * a
        dth = -da / q                                                 # d/dy atan2(1, a)
        ddth = -(dda * q - 2.0 * a * da * da) / (q * q)
        return PathSample(y, np.array([A * sn + self.x_offset_m, y]), np.array([a, 1.0]),
                          np.array([da, 0.0]), np.array([dda, 0.0]), math.atan2(1.0, a),
                          dth, ddth, False)

    def project(self, pose, s_prev: float = 0.0) -> float:
        """s = y_c, clamped to the path (the text's motion reference)."""
        return min(max(float(pose[1]), self.y_start_m), self.y_end_m)


# ---------------------------------------------------------------------------- projection
class CartPathProjector:
    """s from the estimated cart state: the projection onto the path, never decreasing.

    s = max(s_prev, project(pose)): a cart held back (or pushed back) keeps s where it is, so the
    reference freezes with it (§6.4.1, Fig. 6.9), and resumes from there without replanning.

    Args:
        path: any path of this module.
        s_initial: s before the first update (default: the path's start).
    """

    def __init__(self, path, s_initial: float | None = None):
        self.path = path
        self.s = float(path.s_start if s_initial is None else s_initial)

    def update(self, pose) -> float:
        """Project the estimated pose (x_c, y_c, theta_c) and return the new s."""
        self.s = max(self.s, self.path.project(pose, self.s))
        return self.s

    def done(self, tol: float = 1e-6) -> bool:
        """s has reached the path's end."""
        return self.s >= self.path.s_end - tol
