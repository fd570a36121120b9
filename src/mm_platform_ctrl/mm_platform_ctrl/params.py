"""PlatformControllerParams: the platform_controller's parameters (one frozen dataclass, validated).

Checked when parameters load: the curve tracker's pole set (Hurwitz, conjugate pairs, (3.10)), its
x gain by (2.38), the polar gains (> 0), the path geometry and the speed-law distances. A bad set
raises :class:`mm_common.errors.InvalidParameter`, so the node refuses to start and says why.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field

from .curve_tracker import CurveTrackerGains
from .paths import make_path
from .polar_tracker import PolarTrackerGains
from .pure_pursuit import PurePursuitParams

VARIANTS = ('non_time', 'time_based', 'pure_pursuit')
#: 'path': the Ch. 2-3 path tracking; 'unified': the base rows of the Ch. 5 unified law.
MODES = ('path', 'unified', 'force')   # 'force': Ch. 6, mm_platform_ctrl.laws.force_push
PATH_TYPES = ('sine', 'circle', 'ellipse')


@dataclass(frozen=True)
class PlatformControllerParams:
    mode: str = field('path', "'path' (Ch. 2-3: track path_type with variant) or 'unified' (Ch. 5: "
                      'realise the base rows of the unified law from /base_target, see '
                      'docs/mm_platform_ctrl.md)', read_only=True)
    base_kp_per_s2: float = float_field(4.0, 'unified: K_p of x_b, y_b in (5.4) [1/s^2] (same as '
                                        'the arm)', 0.0, 1e4)
    base_kv_per_s: float = float_field(4.0, 'unified: K_v of x_b, y_b [1/s]', 0.0, 1e3)
    base_yaw_kp_per_s2: float = float_field(4.0, 'unified: K_p of theta_b [1/s^2]', 0.0, 1e4)
    base_yaw_kv_per_s: float = float_field(4.0, 'unified: K_v of theta_b [1/s]', 0.0, 1e3)
    max_velocity_lead_mps: float = float_field(
        0.2, 'unified: the integrated velocity reference stays within this of the measured '
        'velocity per axis (anti-windup) [m/s]', 0.0, 5.0)
    max_yaw_rate_lead_radps: float = float_field(0.5, 'unified: the same for the yaw rate '
                                                 '[rad/s]', 0.0, 10.0)
    lockstep_target_period_s: float = float_field(
        0.0, "unified, lockstep: the coordinator's base target period; a tick at t uses the "
        'newest target stamped before t and not before the last multiple of the period before '
        't, waiting for it (0: the newest as it comes) [s]', 0.0, 1.0, read_only=True)
    lockstep_target_wait_s: float = float_field(0.2, 'unified, lockstep: wall time a tick waits '
                                                'for its target [s]', 1e-3, 10.0)
    base_target_timeout_s: float = float_field(0.2, 'unified: /base_target older than this (sim '
                                               'time) means brake to rest [s]', 1e-3, 10.0)
    force_kp_mps2_per_n: float = float_field(0.01, 'force: k_fp of (6.2) [(m/s^2)/N]', 0.0, 10.0)
    force_ki_mps2_per_ns: float = float_field(0.05, 'force: k_fi of (6.2) [(m/s^2)/(N s)]',
                                              0.0, 100.0)
    force_yaw_kp_per_s: float = float_field(4.0, 'force: gain of theta_b on the base target yaw '
                                            '[1/s]', 0.0, 100.0)
    force_velocity_lead_mps: float = float_field(0.1, 'force: |v_ref - v| bound (anti-windup) '
                                                 '[m/s]', 0.0, 5.0)
    force_integral_limit_ns: float = float_field(50.0, 'force: bound of the force error '
                                                 'integral [N s]', 0.0, 1e4)
    force_target_timeout_s: float = float_field(0.05, 'force: /wrench_target older than this '
                                                '(sim) means brake to rest [s]', 1e-3, 10.0)
    variant: str = field('non_time', "controller: 'non_time' (reference projection, default), "
                         "'time_based' (s = v(t) from sim time), 'pure_pursuit' (RPP-style peer)")
    path_type: str = field('sine', "'sine' (y = A sin(k x) + y0, s = x [m]), 'circle' or "
                           "'ellipse' (about the centre, s = psi [rad])")
    path_amplitude_m: float = float_field(1.0, 'sine amplitude A [m]')
    path_wavenumber_per_m: float = float_field(1.0, 'sine wavenumber k [1/m]', 0.0, 100.0)
    path_y_offset_m: float = float_field(0.0, 'sine offset y0 [m]')
    path_x_start_m: float = float_field(0.0, 'sine start x [m] (time-based s(0))')
    path_x_end_m: float = float_field(8.0, 'sine end x [m]: the path is complete at s >= it')
    path_radius_m: float = float_field(0.5, 'circle radius [m]', 0.01, 100.0)
    path_semi_axis_a_m: float = float_field(0.6, 'ellipse semi-axis along x [m]', 0.01, 100.0)
    path_semi_axis_b_m: float = float_field(0.5, 'ellipse semi-axis along y [m]', 0.01, 100.0)
    path_centre_x_m: float = float_field(0.0, 'polar path centre x in odom [m]')
    path_centre_y_m: float = float_field(0.0, 'polar path centre y in odom [m]')
    path_turns: float = float_field(1.0, 'polar path length in revolutions (complete after it)',
                                    0.01, 1000.0)
    nominal_speed_mps: float = float_field(
        0.2, 'nominal speed v0 [m/s]: sine ds/dt = v0 (along x); polar ds/dt = v0 / mean radius',
        0.001, 2.0)
    wheelbase_m: float = float_field(0.3053, 'virtual car wheelbase l [m] (3.1)', 0.01, 5.0)
    curve_poles_real: tuple = field((-3.0, -5.0, -5.0), 'real parts of the 3 poles of A (3.10) '
                                    '[1/m] (per metre of travel)')
    curve_poles_imag: tuple = field((0.0, 1.0, -1.0), 'imaginary parts of the poles of A [1/m]')
    curve_x_gain: float = float_field(-1.0, 'k_1 of (2.37)/(3.2) [1/s], < 0 by (2.38)')
    polar_k1_per_s: float = float_field(1.0, 'k1 of (3.19) [1/s] > 0')
    polar_k2_per_s: float = float_field(0.4, 'k2 of (3.22) [1/s] > 0')
    polar_k3_per_s: float = float_field(8.0, 'k3 of (3.25) [1/s] > 0')
    polar_k4_per_s: float = float_field(3.0, 'k4 of (3.27) [1/s] > 0')
    max_linear_vel_mps: float = float_field(1.0, 'saturation of the commanded forward speed [m/s]',
                                            0.01, 5.0)
    max_angular_vel_radps: float = float_field(3.0, 'saturation of the commanded yaw rate [rad/s]',
                                               0.01, 20.0)
    max_steering_rad: float = float_field(1.2, 'limit of the virtual steering angle phi [rad]',
                                          0.05, 1.5)
    heading_rate_from_measured_speed: bool = field(
        True, 'realise theta\' = u1 tan(phi) / l with the measured forward speed (odom twist) instead '
        'of the commanded one: the virtual car only turns as far as it really rolls (a blocked base '
        'does not spin in place)')
    initialise_steering_from_law: bool = field(
        True, 'start the virtual steering angle phi at the law\'s own demand (polar: g_2; curve: the '
        'phi with e_3 = 0) instead of 0; phi is the controller\'s virtual state, not a wheel')
    use_laser_speed_law: bool = field(True, 'scale ds/dt with the laser distance d (§3.3.3)')
    speed_law_stop_distance_m: float = float_field(
        0.12, 'd at and below which s is frozen [m] (from the laser)', 0.0, 20.0)
    speed_law_slow_distance_m: float = float_field(
        0.6, 'd above which the obstacle is ignored [m]; linear scale in between', 0.0, 50.0)
    speed_law_corridor_half_width_m: float = float_field(
        0.35, 'half width of the corridor ahead in which returns count [m]', 0.0, 10.0)
    speed_scale_time_constant_s: float = float_field(
        0.3, 'first-order time constant of the speed-law scale [s]', 0.001, 10.0)
    pure_pursuit_lookahead_m: float = float_field(0.3, 'pure pursuit lookahead [m]', 0.01, 10.0)
    pure_pursuit_min_radius_m: float = float_field(
        0.25, 'pure pursuit: slow down below this turning radius [m]', 0.0, 10.0)
    odom_timeout_s: float = float_field(0.5, 'wall time without /odom before a stop [s]',
                                        0.01, 60.0)
    scan_timeout_s: float = float_field(0.5, 'sim time without /scan before the speed law stops '
                                        's [s] (only with use_laser_speed_law)', 0.01, 60.0)

    def __post_init__(self):
        if self.mode not in MODES:
            raise InvalidParameter(f'mode must be one of {MODES}, got {self.mode!r}')
        if self.variant not in VARIANTS:
            raise InvalidParameter(f'variant must be one of {VARIANTS}, got {self.variant!r}')
        if self.path_type not in PATH_TYPES:
            raise InvalidParameter(f'path_type must be one of {PATH_TYPES}, got {self.path_type!r}')
        if len(self.curve_poles_real) != 3 or len(self.curve_poles_imag) != 3:
            raise InvalidParameter('curve_poles_real and curve_poles_imag need 3 entries each, got '
                                   f'{list(self.curve_poles_real)}, {list(self.curve_poles_imag)}')
        self.curve_gains()      # raises NotHurwitz with the reason
        self.polar_gains()
        self.path()
        if not self.speed_law_slow_distance_m > self.speed_law_stop_distance_m:
            raise InvalidParameter(
                f'speed_law_slow_distance_m ({self.speed_law_slow_distance_m}) must exceed '
                f'speed_law_stop_distance_m ({self.speed_law_stop_distance_m})')
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise InvalidParameter(f'{f.name} must be finite, got {v}')

    def curve_gains(self) -> CurveTrackerGains:
        poles = [complex(r, i) for r, i in zip(self.curve_poles_real, self.curve_poles_imag)]
        return CurveTrackerGains.from_poles(poles, self.curve_x_gain)

    def polar_gains(self) -> PolarTrackerGains:
        return PolarTrackerGains(self.polar_k1_per_s, self.polar_k2_per_s, self.polar_k3_per_s,
                                 self.polar_k4_per_s)

    def path(self):
        return make_path(self.path_type, amplitude_m=self.path_amplitude_m,
                         wavenumber_per_m=self.path_wavenumber_per_m,
                         y_offset_m=self.path_y_offset_m, x_start_m=self.path_x_start_m,
                         x_end_m=self.path_x_end_m, radius_m=self.path_radius_m,
                         a_m=self.path_semi_axis_a_m, b_m=self.path_semi_axis_b_m,
                         centre_x_m=self.path_centre_x_m, centre_y_m=self.path_centre_y_m,
                         turns=self.path_turns)

    def pure_pursuit(self) -> PurePursuitParams:
        return PurePursuitParams(self.pure_pursuit_lookahead_m, self.pure_pursuit_min_radius_m)

    def nominal_rate(self) -> float:
        """ds/dt at speed-law scale 1 [m/s for sine, rad/s for polar paths]."""
        if self.path_type == 'sine':
            return self.nominal_speed_mps
        return self.nominal_speed_mps / self.path().mean_radius_m

    def unified_gains(self):
        """The unified mode's gains and limits."""
        from .unified_base import UnifiedBaseGains
        return UnifiedBaseGains(self.base_kp_per_s2, self.base_kv_per_s, self.base_yaw_kp_per_s2,
                                self.base_yaw_kv_per_s, self.max_velocity_lead_mps,
                                self.max_yaw_rate_lead_radps, self.max_linear_vel_mps,
                                self.max_angular_vel_radps)

    def force_gains(self):
        """The force mode's gains and limits (mm_platform_ctrl.laws.force_push)."""
        from .laws.force_push import ForcePushGains
        return ForcePushGains(self.force_kp_mps2_per_n, self.force_ki_mps2_per_ns,
                              self.force_yaw_kp_per_s, self.force_velocity_lead_mps,
                              self.force_integral_limit_ns, self.max_linear_vel_mps,
                              self.max_angular_vel_radps)
