"""PlatformController: one control tick of the base (ROS-free), composing the laws of this package.

It holds the few states the laws need between ticks: the virtual steering angle phi (integrated,
phi' = u_2 of (3.1)), the unwrapped polar angle, the time-based reference s(t), the speed-law filter
and the pure pursuit's closest index. Each tick takes the measured pose (x, y, theta) at sim time t
and the laser distance d, and returns the body twist and the state channels.

Motion reference per variant:
* non_time: s = gamma(x) (s = x for the sine, the unwrapped psi for polar paths), ds/dt = v0 sigma(d):
  the time-based law evaluated at t = T(x) = v^-1(gamma(x)) (2.4).
* time_based: s(t) = s_0 + integral of v0 sigma(d) dt from the first tick (s = v(t) or v(d, t)).
* pure_pursuit: s = the path parameter of the closest path point (reported, not used by the law).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from .car_model import body_twist, integrate_steering
from .curve_tracker import curve_tracker_law
from .params import PlatformControllerParams
from .paths import SinePath
from .polar_tracker import polar_tracker_law
from .pure_pursuit import PolylinePath, pure_pursuit_command
from .reference_projection import AngleUnwrapper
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


class PlatformController:
    """The base controller core. Construct with validated parameters; call :meth:`tick` per /odom."""

    def __init__(self, params: PlatformControllerParams):
        self.p = params
        self.path = params.path()
        self.curve_gains = params.curve_gains()
        self.polar_gains = params.polar_gains()
        self.pp = params.pure_pursuit()
        self.rate0 = params.nominal_rate()
        self.phi = 0.0
        self.unwrap = AngleUnwrapper()
        self.t_prev: float | None = None
        self.t0: float | None = None
        self.s_time: float | None = None
        self.s_start: float | None = None
        self.s_end: float | None = None
        self.scale = SpeedScaleFilter(params.speed_scale_time_constant_s)
        self.polyline: PolylinePath | None = None
        self.pp_index: int | None = None
        self.complete = False
        self._first = True

    def _initial_steering(self, x, y, th, s, ds) -> float:
        """phi at which the law starts without an artificial steering transient."""
        p = self.p
        lim = p.max_steering_rad
        if abs(ds) < 1e-9:
            return 0.0
        if isinstance(self.path, SinePath):
            phi = 0.0
            for _ in range(3):      # e_3 = z_3(phi) - ref = 0 with z_3 = cos(theta) tan(phi) / l
                o = curve_tracker_law((x, y, th, phi), s, ds, 0.0, self.path, self.curve_gains,
                                      p.wheelbase_m)
                if not math.isfinite(o.e[2]):
                    return 0.0
                ref = math.cos(th) * math.tan(phi) / p.wheelbase_m - o.e[2]
                c = math.cos(th) if abs(math.cos(th)) > 1e-3 else 1e-3
                phi = math.atan(p.wheelbase_m * ref / c)
            return min(max(phi, -lim), lim)
        o = polar_tracker_law((x, y, th, 0.0), s, ds, self.path, self.polar_gains, p.wheelbase_m)
        return min(max(o.g2, -lim), lim) if math.isfinite(o.g2) else 0.0

    def _projection(self, x: float, y: float) -> float:
        if isinstance(self.path, SinePath):
            return x
        return self.unwrap(self.path.project((x, y)))

    def _start(self, t: float, gamma: float) -> None:
        self.t0 = t
        if isinstance(self.path, SinePath):
            self.s_start, self.s_end = self.path.s_start, self.path.s_end
        else:
            self.s_start = gamma
            self.s_end = gamma + 2.0 * math.pi * self.path.turns
        self.s_time = self.s_start
        if self.p.variant == 'pure_pursuit':
            n = max(int(abs(self.s_end - self.s_start) * 400) + 2, 50)
            ss = np.linspace(self.s_start, self.s_end, n)
            self.polyline = PolylinePath(ss, self.path.point(ss))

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
        gamma = self._projection(x, y)
        if self.t0 is None:
            self._start(t, gamma)
            self.t_prev = t
        dt = max(t - self.t_prev, 0.0)
        self.t_prev = t
        target = (obstacle_speed_scale(obstacle_distance_m, p.speed_law_stop_distance_m,
                                       p.speed_law_slow_distance_m)
                  if p.use_laser_speed_law else 1.0)
        sigma, dsigma = self.scale.update(target, dt)
        ds, dds = self.rate0 * sigma, self.rate0 * dsigma
        ch = dict.fromkeys(STATE_CHANNELS, float('nan'))
        ch.update(obstacle_distance_m=obstacle_distance_m if math.isfinite(obstacle_distance_m)
                  else -1.0, speed_scale=sigma, cross_track_m=float(self.path.distance((x, y))[0]))
        if gamma >= self.s_end:
            self.complete = True
        if self.complete:
            ch.update(s=gamma, ds=0.0, dds=0.0, v_cmd_mps=0.0, omega_cmd_radps=0.0, u2_radps=0.0,
                      phi_rad=self.phi, path_complete=1.0, saturated=0.0,
                      virtual_time_s=(gamma - self.s_start) / self.rate0)
            return TickResult(0.0, 0.0, TickStatus.COMPLETE, ch)
        if p.variant == 'time_based':
            self.s_time = min(self.s_time + ds * dt, self.s_end)
            s = self.s_time
            if s >= self.s_end:
                ds, dds = 0.0, 0.0
            T = t - self.t0
        else:
            s = gamma
            T = (s - self.s_start) / self.rate0      # T(x) = v^-1(gamma(x)) for v(t) = s_0 + v0 t
        ch.update(s=s, ds=ds, dds=dds, virtual_time_s=T, path_complete=0.0)
        if self._first and p.initialise_steering_from_law and p.variant != 'pure_pursuit':
            self.phi = self._initial_steering(x, y, th, s, ds)
        self._first = False
        state = (x, y, th, self.phi)
        if p.variant == 'pure_pursuit':
            self.pp_index = self.polyline.closest((x, y), self.pp_index)
            s_pp = float(self.polyline.s[self.pp_index])
            v_path = ds * float(self.path.tangent_speed_factor(s_pp))   # same nominal path speed
            v, om, _ = pure_pursuit_command((x, y, th), self.polyline, self.pp_index, v_path,
                                            self.pp)
            ch['s'] = gamma                 # the same projection as the non-time controller
            foot = self.polyline.p[self.pp_index]
            ch.update(e_x_m=x - foot[0], e_y_m=y - foot[1])
            u2 = 0.0
            self.phi = math.atan(om * p.wheelbase_m / v) if abs(v) > 1e-6 else self.phi
        elif isinstance(self.path, SinePath):
            o = curve_tracker_law(state, s, ds, 0.0, self.path, self.curve_gains, p.wheelbase_m)
            v, u2 = o.u1, o.u2
            ch.update(e_x_m=o.ex, e_y_m=o.e[0], e2=o.e[1], e3=o.e[2])
        else:
            o = polar_tracker_law(state, s, ds, self.path, self.polar_gains, p.wheelbase_m)
            v, u2 = o.u1, o.u2
            ch.update(e_r_m=o.e_r, e_psi_rad=o.e_psi, e_theta_rad=o.e_theta, e_phi_rad=o.e_phi)
            pd = self.path.point(np.array([s]))[0]
            ch.update(e_x_m=x - pd[0], e_y_m=y - pd[1])
        saturated = False
        if not math.isfinite(v) or not math.isfinite(u2):
            v, u2, saturated = 0.0, 0.0, True
        if abs(v) > p.max_linear_vel_mps:
            v, saturated = math.copysign(p.max_linear_vel_mps, v), True
        v_turn = v
        if p.heading_rate_from_measured_speed and measured_speed_mps is not None \
                and math.isfinite(measured_speed_mps):
            v_turn = measured_speed_mps
        if p.variant == 'pure_pursuit':
            v_cmd, om_cmd = v, (om / v * v_turn if abs(v) > 1e-9 else 0.0)
        else:
            self.phi = integrate_steering(self.phi, u2, dt, p.max_steering_rad)
            v_cmd = v
            om_cmd = body_twist(v_turn, self.phi, p.wheelbase_m)[1]
        if abs(om_cmd) > p.max_angular_vel_radps:
            om_cmd, saturated = math.copysign(p.max_angular_vel_radps, om_cmd), True
        ch.update(v_cmd_mps=v_cmd, omega_cmd_radps=om_cmd, u2_radps=u2, phi_rad=self.phi,
                  saturated=float(saturated))
        status = TickStatus.FROZEN if (sigma == 0.0 and p.use_laser_speed_law) else \
            TickStatus.TRACKING
        return TickResult(v_cmd, om_cmd, status, ch)
