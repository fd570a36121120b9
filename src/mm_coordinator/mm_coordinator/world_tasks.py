"""EE tasks of Ch. 5 in the world frame ``odom`` (ROS-free): a goal sequence and joystick teleop.

Each task turns the measured tool point y (world frame, through y = y_b' + y_m'(q') of (5.2) of
§5.2.1) into the EE reference y_d (position, orientation, twist and acceleration feed-forward
for (5.4) of §5.3.1), the motion reference (s, ṡ, s̈) and the point p^d the base is asked to
help towards in (5.6) of §5.3.2. One class per task behind :class:`WorldTask`:

* :class:`GoalSequenceTask`: the goals of :class:`~mm_coordinator.motion_reference.MotionReference`
  (s by projection (2.2), so s freezes while the EE is held back). On reaching a goal (within
  ``arrive_tol_m``) the reference holds that goal for ``dwell_s`` before the next segment starts.
  The base chases the point ``lookahead_m`` further along the current segment (clamped to its
  goal), so the base leads the arm towards where the EE is going. ``time_based`` swaps the
  projection for s = the trapezoidal time law from the first tick (the Ch. 3 comparison).
* :class:`TeleopTask`: :class:`~mm_coordinator.teleop.TeleopTarget` driven by the joystick, its
  axes scaled by the manipulability speed law σ (``non_time``): σ = 1 above ``ratio_slow``,
  falling linearly to 0 at ``ratio_stop``, and also to 0 as the target leads the measured EE by
  ``max_lead_m``. So s (the target's arc length) stops when manipulability reaches its minimum
  or the EE is held back, and resumes by itself. ``time_based``: σ = 1 (s runs with time).
  The base chases the target itself.
"""
from __future__ import annotations

import abc
import dataclasses
import math

import numpy as np

from mm_common.errors import InvalidParameter
from mm_common.param_fields import check_fields, float_field

from .motion_reference import MotionReference, MotionReferenceParams
from .path_task import PathTask
from .teleop import JoyInput, TeleopParams, TeleopTarget

REFERENCE_LAWS = ('non_time', 'time_based')


@dataclasses.dataclass(frozen=True)
class TaskSample:
    """One tick of a world task.

    Attributes:
        p (3,) [m], R (3, 3), twist (6,) [m/s, rad/s], accel (6,): the EE reference in ``odom``.
        s [m], ds [m/s], dds [m/s^2]: the motion reference.
        chase_xy (2,) [m]: p^d of (5.6) of §5.3.2, the point the base helps towards.
        goal: index of the goal being approached (teleop: -1); done: the task is complete.
        sigma: the speed-law scale (1 when not used).
    """

    p: np.ndarray
    R: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    s: float
    ds: float
    dds: float
    chase_xy: np.ndarray
    goal: int = -1
    done: bool = False
    sigma: float = 1.0


class WorldTask(abc.ABC):
    """An EE task in the world frame, updated once per coordinator tick."""

    @abc.abstractmethod
    def update(self, t: float, ee_position: np.ndarray, manipulability_ratio: float,
               joy: JoyInput | None, base_yaw_rad: float) -> TaskSample:
        """The reference at sim time t [s] for the measured tool point (3,) [m] in ``odom``."""


class GoalSequenceTask(WorldTask):
    """EE goals in ``odom`` (see the module docstring).

    Args:
        goals: (N, 3) [m], the first being the start (the measured EE), N >= 2.
        R: the tool orientation kept along the task (3, 3).
        params: speed law and arrival tolerance (``stop_at_goals`` is forced on).
        dwell_s: hold each reached goal this long [s].
        lookahead_m: the base chases this far ahead along the segment [m].
        law: ``non_time`` (projection) or ``time_based`` (s from time).
        t0: sim time of the start [s] (for ``time_based``).
    """

    def __init__(self, goals, R, params: MotionReferenceParams, dwell_s: float,
                 lookahead_m: float, law: str = 'non_time', t0: float = 0.0):
        if law not in REFERENCE_LAWS:
            raise InvalidParameter(f'reference law must be one of {REFERENCE_LAWS}, got {law!r}')
        if not (dwell_s >= 0.0 and lookahead_m >= 0.0):
            raise InvalidParameter('dwell_s and lookahead_m must be >= 0')
        params = dataclasses.replace(params, stop_at_goals=True)
        self.ref = MotionReference(goals, np.asarray(R, float), params)
        self.R = np.asarray(R, float)
        self.dwell_s = float(dwell_s)
        self.lookahead_m = float(lookahead_m)
        self.law = law
        self.t0 = float(t0)
        self._dwell_until: float | None = None
        self._held = None            # (segment, sigma) of the goal being held
        self._segment = 0
        if law == 'time_based':
            poses = [(g, self.R) for g in self.ref.goals]
            self._timed = PathTask(poses, params.speed_mps, params.accel_mps2)
            # the dwell of each goal is inserted into the time law: segment k starts at
            # t_k = sum(duration of the previous segments) + k dwell
            self._starts = np.concatenate([[0.0], np.cumsum(
                [sg.duration + self.dwell_s for sg in self._timed.segments])])

    @property
    def goals(self) -> np.ndarray:
        return self.ref.goals

    def _chase(self, k: int, sigma: float) -> np.ndarray:
        L = float(self.ref.lengths[k])
        ahead = min(sigma + self.lookahead_m, L)
        return (self.ref.goals[k] + self.ref.tangents[k] * ahead)[:2]

    def _hold_sample(self, k: int, sigma: float, goal: int, done: bool) -> TaskSample:
        smp = self.ref.sample(k, sigma)
        return TaskSample(smp.p, smp.R, np.zeros(6), np.zeros(6), smp.s, 0.0, 0.0,
                          smp.p[:2].copy(), goal, done)

    def update(self, t, ee_position, manipulability_ratio=1.0, joy=None, base_yaw_rad=0.0):
        if self.law == 'time_based':
            return self._timed_update(t)
        y = np.asarray(ee_position, float)
        last = len(self.ref.lengths) - 1
        if self._dwell_until is not None:
            k, sigma = self._held
            if t < self._dwell_until:
                return self._hold_sample(k, sigma, k + 1, False)
            self._dwell_until = None
        smp = self.ref.update(y)
        if smp.segment > self._segment:
            # arrived at goal `segment` (the end of the previous segment): hold it
            k = self._segment
            self._segment = smp.segment
            self._held = (k, float(self.ref.lengths[k]))
            self._dwell_until = t + self.dwell_s
            return self._hold_sample(k, self._held[1], k + 1, False)
        k = smp.segment
        done = k == last and np.linalg.norm(y - self.ref.goals[-1]) <= self.ref.params.arrive_tol_m
        return TaskSample(smp.p, smp.R, smp.twist, smp.accel, smp.s, smp.ds, smp.dds,
                          self._chase(k, smp.sigma), k + 1, done)

    def _timed_update(self, t: float) -> TaskSample:
        tt = t - self.t0
        k = int(np.searchsorted(self._starts, tt, side='right') - 1)
        k = min(max(k, 0), len(self._timed.segments) - 1)
        seg = self._timed.segments[k]
        local = tt - self._starts[k]
        smp = seg.sample(min(local, seg.duration))
        L = float(self.ref.lengths[k])
        sigma = float(np.dot(smp.p - self.ref.goals[k], self.ref.tangents[k]))
        s = float(self.ref.offsets[k]) + sigma
        moving = local < seg.duration
        tw = smp.twist if moving else np.zeros(6)
        ac = smp.accel if moving else np.zeros(6)
        ds = float(np.linalg.norm(tw[:3]))
        done = k == len(self._timed.segments) - 1 and not moving
        chase = self._chase(k, min(max(sigma, 0.0), L))
        return TaskSample(smp.p, smp.R, tw, ac, s, ds, float(np.dot(ac[:3], self.ref.tangents[k])),
                          chase, k + 1, done)


@dataclasses.dataclass(frozen=True)
class TeleopSpeedLaw:
    """The manipulability speed law of :class:`TeleopTask` (module docstring).

    Attributes:
        ratio_stop: σ = 0 at and below this manipulability ratio [-].
        ratio_slow: σ = 1 at and above it [-].
        max_lead_m: σ = 0 once the target leads the measured EE by this much [m] (half of it: 1).
    """

    ratio_stop: float = float_field(0.09, 's stops at this manipulability ratio [-]', 0.0, 1.0)
    ratio_slow: float = float_field(0.15, 'full speed above this ratio [-]', 0.0, 1.0)
    max_lead_m: float = float_field(0.05, 's stops when the target leads the measured EE by this '
                                    'much [m]', 1e-4, 1.0)

    def __post_init__(self):
        check_fields(type(self), {f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        if not 0.0 <= self.ratio_stop < self.ratio_slow <= 1.0:
            raise InvalidParameter('need 0 <= ratio_stop < ratio_slow <= 1, got '
                                   f'{self.ratio_stop}, {self.ratio_slow}')

    def scale(self, ratio: float, lead_m: float) -> float:
        """σ ∈ [0, 1] for the measured manipulability ratio and the target's lead [m]."""
        s_m = (ratio - self.ratio_stop) / (self.ratio_slow - self.ratio_stop)
        s_l = (self.max_lead_m - lead_m) / (0.5 * self.max_lead_m)
        return float(min(max(min(s_m, s_l), 0.0), 1.0))


class TeleopTask(WorldTask):
    """Joystick teleop of the EE position with a fixed orientation (module docstring).

    Args:
        params: the joystick mapping and rate limits.
        start: the measured tool point at the start [m] (3,); R: the orientation kept (3, 3).
        t0: its stamp [s]; speed_law: σ (``non_time``); law: ``non_time`` or ``time_based``.
    """

    def __init__(self, params: TeleopParams, start, R, t0: float,
                 speed_law: TeleopSpeedLaw = TeleopSpeedLaw(), law: str = 'non_time'):
        if law not in REFERENCE_LAWS:
            raise InvalidParameter(f'reference law must be one of {REFERENCE_LAWS}, got {law!r}')
        self.target = TeleopTarget(params, np.asarray(start, float), t0)
        self.R = np.asarray(R, float)
        self.speed_law = speed_law
        self.law = law
        self.s = 0.0
        self._speed = 0.0
        self._t = float(t0)
        self.sigma = 1.0

    def update(self, t, ee_position, manipulability_ratio=1.0, joy=None, base_yaw_rad=0.0):
        y = np.asarray(ee_position, float)
        if self.law == 'non_time':
            lead = float(np.linalg.norm(self.target.position - y))
            self.sigma = self.speed_law.scale(manipulability_ratio, lead)
        if joy is not None and self.sigma < 1.0:
            joy = JoyInput(joy.stamp_s, [float(a) * self.sigma for a in joy.axes], joy.buttons)
        dt = max(float(t) - self._t, 0.0)
        p, v, a = self.target.update(t, joy, base_yaw_rad)
        speed = float(np.linalg.norm(v))
        self.s += 0.5 * (speed + self._speed) * dt
        dds = (speed - self._speed) / dt if dt > 0.0 else 0.0
        self._speed = speed
        self._t = max(self._t, float(t))
        return TaskSample(p, self.R, np.concatenate([v, np.zeros(3)]),
                          np.concatenate([a, np.zeros(3)]), self.s, speed, dds, p[:2].copy(),
                          -1, False, self.sigma)


#: A measured tool point this close to the segment between two goals is on the task's path
#: there (:func:`resume_goal_index`) [m]: a held or tracking EE is within millimetres of its
#: path; the mm_multi_task start is 5 cm from the last segment (its goals close the loop 5 cm
#: above the start).
RESUME_PATH_TOL_M = 0.02


def resume_goal_index(ee_position, goals, tol_m: float = RESUME_PATH_TOL_M) -> int:
    """The goal a goal task started at the measured tool point approaches first: the index j
    into ``goals`` (N, 3), the goals after the start, so the task is y → goals[j] → ... .

    The non-time property (s is the projection of the measured output on the path, (2.2)):
    the task's progress is a function of the measured state alone, so a coordinator started
    again in the middle of the task (killed and restarted) recovers it from the tool point y.
    y is on the segment from goals[i] to goals[i + 1] when its distance to that segment is at
    most ``tol_m``; goals[i] has then been reached (a goal task moves on only after reaching
    it) and j = i + 1, the nearest such segment (ties: the later one, so a restart during the
    dwell at a goal goes on to the next). y on no segment: j = 0 (the task from its start).

    The rule cannot tell a start that happens to lie on a later segment from a restart there:
    such a goal set starts at that segment's goal.
    """
    y = np.asarray(ee_position, float)
    g = np.asarray(goals, float)
    best, j = math.inf, 0
    for i in range(len(g) - 1):
        d = g[i + 1] - g[i]
        L2 = float(d @ d)
        u = 0.0 if L2 == 0.0 else min(max(float((y - g[i]) @ d) / L2, 0.0), 1.0)
        dist = float(np.linalg.norm(y - (g[i] + u * d)))
        if dist <= tol_m and dist <= best + 1e-12:
            best, j = dist, i + 1
    return j


def resume_task_goals(ee_position, goals, law: str = 'non_time',
                      tol_m: float = RESUME_PATH_TOL_M) -> tuple[np.ndarray, int]:
    """The points of a goal task (its start, then its goals) started at the measured tool point
    y, and the number j of ``goals`` it skips (its goal 1 is ``goals[j]``).

    On no segment (:func:`resume_goal_index` 0): y, goals... (the task from its start). On the
    segment from goals[j − 1] to goals[j] with the ``non_time`` law: goals[j − 1], goals[j], ...,
    the task's own path, so the projection of y gives the progress σ on that segment and the
    speed law (2.3)–(2.4) the ṡ_d of that σ: the reference goes on at the speed the killed
    coordinator's had there, not from rest while the EE moves. ``time_based``: y, goals[j], ...
    (s from time cannot be recovered; that reference starts from rest at y).
    """
    y = np.asarray(ee_position, float)
    g = np.asarray(goals, float)
    j = resume_goal_index(y, g, tol_m)
    if j >= 1 and law == 'non_time':
        return g[j - 1:].copy(), j
    return np.vstack([y, g[j:]]), j


def flat_goals(values, where: str = 'goals_xyz_m') -> np.ndarray:
    """(N, 3) goals from a flattened list x0, y0, z0, x1, ... [m]."""
    v = [float(x) for x in values]
    if len(v) < 3 or len(v) % 3 or not all(math.isfinite(x) for x in v):
        raise InvalidParameter(f'{where} needs 3 finite values per goal, got {len(v)} values')
    return np.array(v).reshape(-1, 3)
