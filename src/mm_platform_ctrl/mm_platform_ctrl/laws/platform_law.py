"""The interface of the base's control laws, one class per variant, and the pieces they share.

:class:`mm_platform_ctrl.platform_controller.PlatformController` does what every variant shares
(the path's projection gamma(x), the start and end of s, the speed law's rate, completion, the
speed and turn-rate limits, the state channels) and composes one :class:`PlatformLaw` for the
rest: the motion reference s and the command. A law owns the state it keeps between ticks (the
time-based s(t), the virtual steering angle phi, the pure pursuit's closest vertex). Ch. 5's
base-reference following and Ch. 6's force mode are further subclasses.

The car-like laws (non_time, time_based) realise the virtual car (3.1) on the holonomic base
through :class:`VirtualSteering`: the controller integrates phi' = u_2 and commands the body
twist (u_1, u_1 tan(phi) / l).
"""
from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar, Protocol

from ..car_model import body_twist, integrate_steering


@dataclass(frozen=True, slots=True)
class MotionReference:
    """s [m or rad], ds/dt, d2s/dt2 and the (virtual) time T [s] the law is evaluated at."""

    s: float
    ds: float
    dds: float
    virtual_time_s: float


class PathTracker(Protocol):
    """A path family's tracking law (:class:`~mm_platform_ctrl.curve_tracker.CurveTracker`,
    :class:`~mm_platform_ctrl.polar_tracker.PolarTracker`)."""

    path: object

    def project(self, x: float, y: float) -> float: ...

    def s_range(self, gamma: float) -> tuple[float, float]: ...

    def steering_demand(self, pose, s: float, ds: float) -> float: ...

    def command(self, state, s: float, ds: float) -> tuple[float, float, dict]: ...


def projection_virtual_time(s: float, s_start: float, rate0: float) -> float:
    """T(x) = v^-1(gamma(x)) [s] for the nominal speed law v(t) = s_0 + v0 t, (2.4) of §2.2."""
    return (s - s_start) / rate0


class PlatformLaw(abc.ABC):
    """One control variant of the base. Subclasses name their ``variant`` (the parameter value).

    Per tick the controller calls :meth:`reference`, then :meth:`command`, limits the speed, and
    asks :meth:`turn_rate` for the yaw-rate command that realises it.
    """

    variant: ClassVar[str]

    @property
    @abc.abstractmethod
    def phi(self) -> float:
        """The (virtual) steering angle [rad] reported on the state channels."""

    @abc.abstractmethod
    def start(self, t0: float, s_start: float, s_end: float) -> None:
        """The first tick: sim time t0 [s] and the path's s interval."""

    @abc.abstractmethod
    def reference(self, t: float, dt: float, gamma: float, ds: float, dds: float
                  ) -> MotionReference:
        """The motion reference at sim time t [s], dt [s] after the previous tick, given the
        projection gamma and the speed law's rate ds/dt, d2s/dt2."""

    @abc.abstractmethod
    def command(self, pose, ref: MotionReference) -> tuple[float, float, dict]:
        """(forward speed [m/s], steering rate u_2 [rad/s], the law's state channels) at pose
        (x [m], y [m], theta [rad])."""

    @abc.abstractmethod
    def turn_rate(self, v: float, u2: float, v_turn: float, dt: float) -> float:
        """Yaw-rate command [rad/s] for the limited speed v [m/s] and u_2, turning as the
        speed v_turn [m/s] really rolls (commanded or measured)."""


class VirtualSteering:
    """The virtual car's steering angle phi of (3.1) in front of a path tracker.

    The first command starts phi at the tracker's own demand (``initialise``), so the law starts
    without an artificial steering transient; :meth:`turn_rate` integrates phi' = u_2, clipped to
    ±``max_steering_rad``, and returns the body yaw rate v_turn tan(phi) / l.
    """

    def __init__(self, tracker: PathTracker, wheelbase_m: float, max_steering_rad: float,
                 initialise: bool):
        self.tracker = tracker
        self.wheelbase_m = wheelbase_m
        self.max_steering_rad = max_steering_rad
        self.initialise = initialise
        self.phi = 0.0
        self._first = True

    def command(self, pose, s: float, ds: float) -> tuple[float, float, dict]:
        """The tracker's (u_1, u_2, channels) at (x, y, theta, phi)."""
        if self._first and self.initialise:
            self.phi = self._initial(pose, s, ds)
        self._first = False
        x, y, th = pose
        return self.tracker.command((x, y, th, self.phi), s, ds)

    def _initial(self, pose, s: float, ds: float) -> float:
        if abs(ds) < 1e-9:
            return 0.0
        lim = self.max_steering_rad
        return min(max(self.tracker.steering_demand(pose, s, ds), -lim), lim)

    def turn_rate(self, u2: float, v_turn: float, dt: float) -> float:
        self.phi = integrate_steering(self.phi, u2, dt, self.max_steering_rad)
        return body_twist(v_turn, self.phi, self.wheelbase_m)[1]


class CarLaw(PlatformLaw):
    """The car-like tracking law on the path's tracker; subclasses give the motion reference."""

    def __init__(self, tracker: PathTracker, params):
        self.rate0 = params.nominal_rate()
        self.steering = VirtualSteering(tracker, params.wheelbase_m, params.max_steering_rad,
                                        params.initialise_steering_from_law)

    @property
    def phi(self) -> float:
        return self.steering.phi

    def command(self, pose, ref: MotionReference) -> tuple[float, float, dict]:
        return self.steering.command(pose, ref.s, ref.ds)

    def turn_rate(self, v: float, u2: float, v_turn: float, dt: float) -> float:
        return self.steering.turn_rate(u2, v_turn, dt)
