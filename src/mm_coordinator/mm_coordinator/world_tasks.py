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


def flat_goals(values, where: str = 'goals_xyz_m') -> np.ndarray:
    """(N, 3) goals from a flattened list x0, y0, z0, x1, ... [m]."""
    v = [float(x) for x in values]
    if len(v) < 3 or len(v) % 3 or not all(math.isfinite(x) for x in v):
        raise InvalidParameter(f'{where} needs 3 finite values per goal, got {len(v)} values')
    return np.array(v).reshape(-1, 3)
