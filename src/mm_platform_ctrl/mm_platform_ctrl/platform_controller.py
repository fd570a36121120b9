"""PlatformController: one control tick of the base (ROS-free), composing the laws of this package.

Each tick takes the measured pose (x, y, theta) at sim time t and the laser distance d, and returns
the body twist and the state channels. The controller does what every variant shares: the path's
tracker (:class:`~mm_platform_ctrl.curve_tracker.CurveTracker` for curves,
:class:`~mm_platform_ctrl.polar_tracker.PolarTracker` for circles and ellipses) gives the
projection gamma(x) and the s interval; the speed-law filter gives ds/dt = v0 sigma(d); the path
is complete once gamma passes its end; the speed and yaw-rate limits. One law object per variant
(:mod:`mm_platform_ctrl.laws`) gives the motion reference and the command and owns its state:

* non_time: s = gamma(x), the time-based law evaluated at t = T(x) = v^-1(gamma(x)) (2.4).
* time_based: s(t) = s_0 + integral of v0 sigma(d) dt from the first tick (s = v(t) or v(d, t)).
* pure_pursuit: s = gamma(x) (reported, not used by the law).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from mm_common.measured_period import MeasuredPeriod

from .curve_tracker import CurveTracker
from .laws import PathTracker, PlatformLaw, make_platform_law, projection_virtual_time
from .params import PlatformControllerParams
from .polar_tracker import PolarTracker
from .speed_law import SpeedScaleFilter, obstacle_speed_scale

STATE_CHANNELS = (
    's', 'ds', 'dds', 'virtual_time_s', 'cross_track_m', 'e_x_m', 'e_y_m', 'e2', 'e3', 'e_r_m',
    'e_psi_rad', 'e_theta_rad', 'e_phi_rad', 'v_cmd_mps', 'omega_cmd_radps', 'u2_radps',
    'phi_rad', 'obstacle_distance_m', 'speed_scale', 'path_complete', 'saturated')


class TickStatus(enum.Enum):
    TRACKING = 'tracking'
    FROZEN = 's frozen by the speed law (obstacle near)'
    COMPLETE = 'path complete'


@dataclass
class TickResult:
    v_mps: float
    omega_radps: float
    status: TickStatus
    channels: dict


def make_path_tracker(p: PlatformControllerParams) -> PathTracker:
    """The tracker of the path family: the curve law for ``sine``, the polar law otherwise."""
    if p.path_type == 'sine':
        return CurveTracker(p.path(), p.curve_gains(), p.wheelbase_m)
    return PolarTracker(p.path(), p.polar_gains(), p.wheelbase_m)


class PlatformController:
    """The base controller core: construct with validated parameters, call :meth:`tick` per
    /odom.

    The speed-law filter, the time-based s(t) and the virtual steering angle integrate over the
    measured period, the difference of successive pose stamps t − t_prev
    (:class:`~mm_common.measured_period.MeasuredPeriod`: stamps rounded to integer ns, so
    lockstep's 10 ms steps give exactly ``period_s``); a non-positive gap falls back to
    ``period_s``, other gaps are bounded to [0.1, 10] × ``period_s``. The first tick starts
    these integrals (s(t0) = s_0, phi(t0) = phi_0) and so integrates over nothing.

    Args:
        params: validated :class:`PlatformControllerParams`.
        period_s: nominal /odom period [s].
    """

    def __init__(self, params: PlatformControllerParams, period_s: float = 0.01):
        self.p = params
        self.period = MeasuredPeriod(period_s)
        self.tracker = make_path_tracker(params)
        self.path = self.tracker.path
        self.law: PlatformLaw = make_platform_law(params, self.tracker)
        self.rate0 = params.nominal_rate()
        self.scale = SpeedScaleFilter(params.speed_scale_time_constant_s)
        self.t0: float | None = None
        self.s_start: float | None = None
        self.s_end: float | None = None
        self.complete = False

    @property
    def phi(self) -> float:
        """The law's (virtual) steering angle [rad]."""
        return self.law.phi

    def tick(self, t: float, pose, obstacle_distance_m: float = math.inf,
             measured_speed_mps: float | None = None) -> TickResult:
        """One control step.

        Args:
            t: sim time [s] of the pose.
            pose: (x [m], y [m], theta [rad]) of the base frame origin in odom (finite).
            obstacle_distance_m: the laser's d [m] (inf: nothing ahead; NaN: unknown -> freeze).
            measured_speed_mps: the base's measured forward speed [m/s] (odom twist); with
                ``heading_rate_from_measured_speed`` the heading rate is v_meas tan(phi) / l
                (resp. v_meas kappa), as for a real car whose rear wheels set the turning.
        """
        p = self.p
        x, y, th = (float(v) for v in pose)
        gamma = self.tracker.project(x, y)
        dt = self._elapsed(t, gamma)
        sigma, ds, dds = self._speed(obstacle_distance_m, dt)
        ch = dict.fromkeys(STATE_CHANNELS, float('nan'))
        ch.update(obstacle_distance_m=obstacle_distance_m if math.isfinite(obstacle_distance_m)
                  else -1.0, speed_scale=sigma, cross_track_m=float(self.path.distance((x, y))[0]))
        if gamma >= self.s_end:
            self.complete = True
        if self.complete:
            return self._completed(gamma, ch)
        ref = self.law.reference(t, dt, gamma, ds, dds)
        ch.update(s=ref.s, ds=ref.ds, dds=ref.dds, virtual_time_s=ref.virtual_time_s,
                  path_complete=0.0)
        v, u2, law_channels = self.law.command((x, y, th), ref)
        ch.update(law_channels)
        v, u2, saturated = self._limit_speed(v, u2)
        om = self.law.turn_rate(v, u2, self._turning_speed(v, measured_speed_mps), dt)
        if abs(om) > p.max_angular_vel_radps:
            om, saturated = math.copysign(p.max_angular_vel_radps, om), True
        ch.update(v_cmd_mps=v, omega_cmd_radps=om, u2_radps=u2, phi_rad=self.law.phi,
                  saturated=float(saturated))
        status = TickStatus.FROZEN if (sigma == 0.0 and p.use_laser_speed_law) else \
            TickStatus.TRACKING
        return TickResult(v, om, status, ch)

    def _elapsed(self, t: float, gamma: float) -> float:
        """The measured period ending at t [s]; 0 on the first tick, which starts the path and
        the law."""
        dt = self.period.update(t)
        if self.t0 is not None:
            return dt
        self.t0 = t
        self.s_start, self.s_end = self.tracker.s_range(gamma)
        self.law.start(t, self.s_start, self.s_end)
        return 0.0

    def _speed(self, obstacle_distance_m: float, dt: float) -> tuple[float, float, float]:
        """(sigma, ds/dt, d2s/dt2): the speed law's filtered scale and the nominal rate times it."""
        p = self.p
        target = (obstacle_speed_scale(obstacle_distance_m, p.speed_law_stop_distance_m,
                                       p.speed_law_slow_distance_m)
                  if p.use_laser_speed_law else 1.0)
        sigma, dsigma = self.scale.update(target, dt)
        return sigma, self.rate0 * sigma, self.rate0 * dsigma

    def _completed(self, gamma: float, ch: dict) -> TickResult:
        ch.update(s=gamma, ds=0.0, dds=0.0, v_cmd_mps=0.0, omega_cmd_radps=0.0, u2_radps=0.0,
                  phi_rad=self.law.phi, path_complete=1.0, saturated=0.0,
                  virtual_time_s=projection_virtual_time(gamma, self.s_start, self.rate0))
        return TickResult(0.0, 0.0, TickStatus.COMPLETE, ch)

    def _limit_speed(self, v: float, u2: float) -> tuple[float, float, bool]:
        """Non-finite commands become 0; |v| is clipped to max_linear_vel_mps."""
        saturated = False
        if not math.isfinite(v) or not math.isfinite(u2):
            v, u2, saturated = 0.0, 0.0, True
        if abs(v) > self.p.max_linear_vel_mps:
            v, saturated = math.copysign(self.p.max_linear_vel_mps, v), True
        return v, u2, saturated

    def _turning_speed(self, v: float, measured_speed_mps: float | None) -> float:
        """The speed the heading rate follows: the measured one when configured and known."""
        if (self.p.heading_rate_from_measured_speed and measured_speed_mps is not None
                and math.isfinite(measured_speed_mps)):
            return measured_speed_mps
        return v
