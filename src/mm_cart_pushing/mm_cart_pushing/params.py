"""``CartPusherParams``: the cart_pusher node's parameters (cart assumptions: docs/errata.md#cart-model).

One flat dataclass: the cart numbers, the path, the speed law of s, the force planner's gains
(:class:`~.force_planning.ForcePlannerParams`), the EKF's noise and window
(:class:`~.cart_ekf.CartEkfParams`), the kinematics and the input timeouts. ``__post_init__``
builds the core's parameter objects, so a bad value refuses the start with their reason.

The cart defaults match the simulated cart (docs/mm_sim_bridge.md, docs/mm_cart_pushing.md#cart-numbers):
its frame is the fixed-wheel axle midpoint, the centre of mass 0.445 m behind it, the yaw inertia
5.03 kg m^2 about the centre of mass, so 13.94 kg m^2 about the axle midpoint (the I_c of
theta_c'' = L f2 / I_c, :attr:`CartPusherParams.cart_yaw_inertia_axle_kgm2`).
"""
from __future__ import annotations

import dataclasses
import math

from mm_common import puma560
from mm_common.errors import InvalidParameter
from mm_common.param_fields import check_fields, field, float_field

from .cart_ekf import CartEkfParams
from .cart_model import CartModelParams
from .force_planning import ForcePlannerParams
from .motion_reference import SpeedLawParams

_f = float_field
_CART = CartModelParams()
_FP = ForcePlannerParams()
_EK = CartEkfParams()
_SL = SpeedLawParams()
PATH_TYPES = ('straight', 'corner', 'sine')


@dataclasses.dataclass(frozen=True)
class CartPusherParams:
    # --- the cart (assumptions; the text gives 45 kg and 0.89 m) ------------------------------
    cart_mass_kg: float = _f(_CART.mass_kg, 'cart mass m_c (the text\'s 45 kg) [kg]', 1.0, 1000.0)
    handle_to_axle_m: float = _f(_CART.handle_to_axle_m,
                                 'L: distance from the handle to the fixed-wheel axle midpoint [m]',
                                 0.1, 5.0)
    cart_width_m: float = _f(_CART.width_m, 'cart deck width (the laser sees its box) [m]',
                             0.05, 5.0)
    cart_com_behind_axle_m: float = _f(_CART.com_behind_axle_m,
                                       'd: centre of mass behind the axle midpoint [m]', 0.0, 5.0)
    cart_yaw_inertia_com_kgm2: float = _f(_CART.yaw_inertia_com_kgm2,
                                          'cart yaw inertia about its centre of mass [kg m^2] '
                                          '(about the axle midpoint: this + m d^2)', 1e-3, 1e4)
    # --- the path (§6.3.1), timed by s ----------------------------------------------------------
    path_type: str = field('straight', "'straight' (s = arc length), 'corner' (line, pivot, line; "
                           "s = arc length, L per radian on the pivot) or 'sine' (x_c = A sin(k y_c) "
                           '+ x0, s = y_c)', read_only=True)
    path_start_xy_m: tuple = field((0.15, 1.675), 'axle midpoint at s = 0 in odom [m] (sine: '
                                   'x0 and the first y_c)', read_only=True)
    path_heading_rad: float = _f(math.pi / 2, 'straight / corner: heading of the first line [rad]',
                                 -10.0, 10.0, read_only=True)
    path_length_m: float = _f(1.0, 'straight: length; corner: the first line; sine: the y_c '
                              'extent [m]', 0.01, 100.0, read_only=True)
    corner_turn_rad: float = _f(-math.pi / 2, 'corner: signed turn of the pivot [rad]', -6.3, 6.3,
                                read_only=True)
    corner_second_length_m: float = _f(0.4, 'corner: the second line [m]', 0.01, 100.0,
                                       read_only=True)
    sine_amplitude_m: float = _f(0.2, 'sine: A [m]', 0.0, 10.0, read_only=True)
    sine_wavenumber_per_m: float = _f(1.8, 'sine: k [1/m]', 0.0, 100.0, read_only=True)
    # --- the speed law of s (mm_cart_pushing.motion_reference) ---------------------------------
    nominal_rate_mps: float = _f(_SL.nominal_rate_mps, 'nominal ds/dt [m/s]', 1e-3, 1.0)
    accel_mps2: float = _f(_SL.accel_mps2, 'd2s/dt2 bound (start, end) [m/s^2]', 1e-3, 10.0)
    stop_decel_mps2: float = _f(_SL.stop_decel_mps2, 'ds/dt ramp-down when held [m/s^2]',
                                1e-3, 10.0)
    hold_force_n: float = _f(_SL.hold_force_n, "held back: the EKF's external force resists "
                             'the push by more than this [N] ...',
                             0.1, 1000.0)
    hold_speed_mps: float = _f(_SL.hold_speed_mps, '... and s gains less than this x '
                               'hold_time_s [m/s] ...',
                               1e-4, 1.0)
    hold_time_s: float = _f(_SL.hold_time_s, '... for this long [s]', 1e-3, 10.0)
    retry_after_s: float = _f(_SL.retry_after_s, 'held: ds/dt ramps up again after this [s]',
                              1e-3, 100.0)
    retry_rate_mps: float = _f(_SL.retry_rate_mps, 'a retry runs ds/dt up to this only, until s '
                               'has gained retry_free_m [m/s]', 1e-4, 10.0)
    retry_free_m: float = _f(_SL.retry_free_m, 'a retry ends (the cart is free) when s has '
                             'gained this [m]', 1e-4, 1.0)
    breakaway_margin_n: float = _f(_SL.breakaway_margin_n, 'breakaway: a cart at rest that resists '
                                   'more than modelled is pushed with up to the planned force '
                                   'plus this (the ceiling, bounded by max_force_n); blocked = '
                                   'held at the ceiling for hold_time_s [N]', 1e-3, 1000.0)
    breakaway_ramp_nps: float = _f(_SL.breakaway_ramp_nps, 'breakaway: the boost ramps up (and '
                                   'back down once the cart moves) at this rate [N/s]',
                                   1e-3, 1e5)
    breakaway_force_n: float = _f(_SL.breakaway_force_n, "breakaway: the boost ramps while the "
                                  "EKF's external force resists a resting cart by more than "
                                  'this [N]', 1e-3, 1000.0)
    resistance_time_s: float = _f(_SL.resistance_time_s, "resistance feed-forward: a moving "
                                  "cart's push carries the EKF's resistance beyond the model "
                                  "through a first-order lag of this time constant (with the "
                                  'boost within breakaway_margin_n) [s]', 1e-3, 100.0)
    # --- force planning (§6.3.2) -----------------------------------------------------------------
    kp_per_s2: float = _f(_FP.kp_per_s2, 'PD on (x_c, y_c): k_p [1/s^2]', 1e-6, 1e4)
    kd_per_s: float = _f(_FP.kd_per_s, 'PD on (x_c, y_c): k_d [1/s]', 1e-6, 1e3)
    k_theta_per_s: float = _f(_FP.k_theta_per_s, 'k_theta of the backstepping (6.9) [1/s]',
                              1e-6, 1e3)
    v1_regularisation_mps: float = _f(_FP.v1_regularisation_mps,
                                      'eps of the damped inverse at low speed [m/s]', 1e-6, 1.0)
    pivot_kp_per_s2: float = _f(_FP.pivot_kp_per_s2, 'heading PD on a pivot: k_p [1/s^2]',
                                1e-6, 1e4)
    pivot_kd_per_s: float = _f(_FP.pivot_kd_per_s, 'heading PD on a pivot: k_d [1/s]', 1e-6, 1e3)
    use_friction_feedforward: bool = field(_FP.use_friction_feedforward,
                                           'cancel the modelled rolling/static resistance')
    friction_lookahead_s: float = _f(_FP.friction_lookahead_s,
                                     'friction feed-forward direction lookahead [s]', 1e-6, 10.0)
    max_yaw_rate_radps: float = _f(_FP.max_yaw_rate_radps, 'phi_max, bound of the virtual yaw '
                                   'rate [rad/s]', 1e-3, 10.0)
    max_force_n: float = _f(_FP.max_force_n, 'bound on |F^d| [N]', 0.1, 1000.0)
    max_curvature_per_m: float = _f(_FP.max_curvature_per_m, 'kappa_max: phi bounded by '
                                    'kappa_max |v1| at low speed [1/m]', 1e-3, 1e3)
    hold_damping_per_s: float = _f(_FP.hold_damping_per_s, 'held back: F^d = -m_c k_h v1 e1, '
                                   'the reference at rest at the cart [1/s]', 1e-6, 1e3)
    # --- the EKF (§6.3.3) ------------------------------------------------------------------------
    laser_xy_in_base_m: tuple = field(_EK.laser_xy_in_base_m, 'laser origin in base_link [m]',
                                      read_only=True)
    beam_range_std_m: float = _f(_EK.beam_range_std_m, 'sigma_r per beam [m]', 1e-4, 1.0)
    handle_position_std_m: float = _f(_EK.handle_position_std_m,
                                      'sigma of the kinematic handle position [m]', 1e-5, 1.0)
    accel_noise_density: float = _f(_EK.accel_noise_density, 'q of v1\' [m^2/s^3]', 1e-9, 100.0)
    yaw_accel_noise_density: float = _f(_EK.yaw_accel_noise_density, 'q of omega\' [rad^2/s^3]',
                                        1e-9, 100.0)
    lateral_slip_density: float = _f(_EK.lateral_slip_density,
                                     'q of the lateral random walk [m^2/s]', 0.0, 1.0)
    window_sigma: float = _f(_EK.window_sigma, 'window margin [standard deviations]', 0.1, 100.0)
    innovation_gate_sigma: float = _f(_EK.innovation_gate_sigma, 'beam gate [innovation sigmas]',
                                      0.1, 100.0)
    max_beams: int = field(_EK.max_beams, 'beams per scan update at most', range=(1, 360))
    min_beams: int = field(_EK.min_beams, 'fewer selected beams skip the scan update',
                           range=(1, 360))
    edge_margin_m: float = _f(_EK.edge_margin_m, 'beams this close to a corner are dropped [m]',
                              0.0, 1.0)
    min_incidence_cos: float = _f(_EK.min_incidence_cos, 'grazing beams are dropped [-]',
                                  0.0, 0.99)
    max_substep_s: float = _f(_EK.max_substep_s, 'Euler sub-step of the prediction [s]',
                              1e-5, 0.1)
    laser_heading_bias_std_rad: float = _f(_EK.laser_heading_bias_std_rad,
                                           "stationary sigma of the laser's face-orientation "
                                           'error b (quantisation pattern) [rad]', 1e-5, 1.0)
    laser_heading_bias_time_s: float = _f(_EK.laser_heading_bias_time_s,
                                          'correlation time of b [s]', 1e-3, 1e4)
    initial_pose_std: tuple = field((0.05, 0.05, 0.01, 0.02, 0.02), 'P0 standard deviations of '
                                    '(x_c, y_c, theta_c, v1, omega) [m, m, rad, m/s, rad/s]; the '
                                    'mean comes from the grasped handle and the tool axis (the '
                                    'grasp aligns it with the heading: theta_c 0.01 rad, so the '
                                    "first scan's face-orientation error goes to the laser's "
                                    'bias b, not to theta_c)',
                                    read_only=True)
    external_force_density: float = _f(_EK.external_force_density, 'q of the random walk of '
                                       "the external force along the cart's heading while the "
                                       'handle innovations show a disturbance [N^2/s]',
                                       1e-6, 1e8)
    external_torque_density: float = _f(_EK.external_torque_density, 'q of the random walk of '
                                        'the external yaw torque about the axle while the handle '
                                        'innovations show a disturbance [N^2 m^2/s]',
                                        1e-6, 1e8)
    external_force_quiet_density: float = _f(
        _EK.external_force_quiet_density, 'q of the external force while the handle innovations '
        'are white (no disturbance) [N^2/s]', 1e-6, 1e8)
    external_torque_quiet_density: float = _f(
        _EK.external_torque_quiet_density, 'q of the external yaw torque while the handle '
        'innovations are white [N^2 m^2/s]', 1e-6, 1e8)
    disturbance_time_s: float = _f(_EK.disturbance_time_s, 'time constant of the mean normalised '
                                   'handle innovation that switches the external states [s]',
                                   1e-3, 10.0)
    disturbance_threshold_sigma: float = _f(
        _EK.disturbance_threshold_sigma, 'the external states take their high densities while '
        "that mean exceeds this many of its standard deviations", 0.5, 100.0)
    rear_face_std_m: float = _f(_EK.rear_face_std_m, "prior sigma of o_r, the deck's rear face "
                                'behind the grasped handle (a filter state; prior mean: the '
                                'cart numbers, 0.05 m) [m]', 1e-4, 1.0)
    rear_face_density: float = _f(_EK.rear_face_density, "q of o_r's random walk [m^2/s]",
                                  0.0, 1.0)
    # --- kinematics --------------------------------------------------------------------------------
    tool_offset_m: float = _f(puma560.DEFAULT_TOOL_OFFSET_M, 'tool point (the grasped handle) '
                              'along the flange z [m]', 0.0, 1.0, read_only=True)
    ft_sensor_offset_m: float = _f(0.05, 'F/T measuring plane along the flange z [m]', 0.0, 1.0,
                                   read_only=True)
    # --- timing and inputs --------------------------------------------------------------------------
    publish_every_n: int = field(5, 'tick on the /joint_states whose step index is a multiple of '
                                 'n (5: 200 Hz; the /ee_target period of the lockstep)',
                                 read_only=True, range=(1, 1000))
    joint_state_period_s: float = _f(0.001, '/joint_states period (step index = stamp / it) [s]',
                                     1e-5, 1.0, read_only=True)
    use_lockstep_inputs: bool = field(True, 'lockstep: a tick at t waits for the /wrist_ft '
                                      'stamped t, the /odom and /scan of the last multiple of their '
                                      'periods (arrival order then cannot change a run)',
                                      read_only=True)
    joint_states_poll_period_s: float = _f(
        0.0, '0 ticks on the /joint_states of the due steps as they come (lockstep); > 0 '
        '(realtime, use_lockstep_inputs false) reads /joint_states by polling at this '
        'steady-clock period and ticks on the newest sample of a step period not yet ticked '
        'on, so the node is not woken 1000 times a second (mm-scenario sets publish_every_n x '
        'joint_state_period_s in realtime) [s]', 0.0, 1.0, read_only=True)
    odom_period_s: float = _f(0.01, 'lockstep: /odom period [s]', 1e-4, 10.0, read_only=True)
    scan_period_s: float = _f(0.05, 'lockstep: /scan period [s]', 1e-4, 10.0, read_only=True)
    lockstep_wait_s: float = _f(0.5, 'lockstep: wall time a tick waits for its inputs [s]',
                                1e-3, 60.0)
    laser_timeout_s: float = _f(1.5, 'stale /scan after this long (sim) [s]: F^d = 0 (a shorter '
                                'dropout is bridged by kinematics and the F/T)', 1e-3, 60.0)
    wrist_ft_timeout_s: float = _f(0.05, 'stale /wrist_ft after this long (sim) [s]', 1e-3, 60.0)
    odom_timeout_s: float = _f(0.05, 'stale /odom after this long (sim) [s]', 1e-3, 60.0)
    output_every_n: int = field(2, '/cart/estimate, /motion_reference, /wrench_target, the '
                                'base targets and /cart_pusher/state on every n-th tick (the one '
                                'before each multiple of n; 2: the tick before each /odom stamp, '
                                "the platform's force tick); /ee_target every tick",
                                read_only=True, range=(1, 1000))
    ft_poll_wait_s: float = _f(0.005, 'lockstep: wall time a tick polls for its /wrist_ft sample '
                               'before it waits for other inputs [s]', 0.0, 1.0)

    def __post_init__(self):
        check_fields(type(self), {f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise InvalidParameter(f'{f.name} must be finite, got {v}')
        if self.joint_states_poll_period_s > 0.0 and self.use_lockstep_inputs:
            raise InvalidParameter(
                f'joint_states_poll_period_s {self.joint_states_poll_period_s} needs '
                f'use_lockstep_inputs false: a polled tick takes the newest samples and cannot '
                f'wait for those of its stamp')
        if self.path_type not in PATH_TYPES:
            raise InvalidParameter(f'path_type must be one of {PATH_TYPES}, got {self.path_type!r}')
        if len(self.path_start_xy_m) != 2:
            raise InvalidParameter(f'path_start_xy_m needs 2 entries, got {self.path_start_xy_m}')
        if len(self.initial_pose_std) != 5 or not all(v > 0 for v in self.initial_pose_std):
            raise InvalidParameter(f'initial_pose_std needs 5 entries > 0, got '
                                   f'{self.initial_pose_std}')
        if self.cart_com_behind_axle_m > self.handle_to_axle_m:
            raise InvalidParameter(
                f'cart_com_behind_axle_m ({self.cart_com_behind_axle_m}) must not exceed '
                f'handle_to_axle_m ({self.handle_to_axle_m}): the centre of mass lies between '
                f'the axle and the handle')
        self.cart_model_params()
        self.planner_params()
        self.ekf_params()
        self.speed_law_params()
        self.path()

    @property
    def cart_yaw_inertia_axle_kgm2(self) -> float:
        """I_c about the axle midpoint, I_com + m d^2 [kg m^2]."""
        return self.cart_yaw_inertia_com_kgm2 + self.cart_mass_kg * self.cart_com_behind_axle_m ** 2

    def cart_model_params(self, **overrides) -> CartModelParams:
        """The cart numbers for :mod:`mm_cart_pushing.cart_model` (friction: its defaults)."""
        kw = dict(mass_kg=self.cart_mass_kg, handle_to_axle_m=self.handle_to_axle_m,
                  width_m=self.cart_width_m, com_behind_axle_m=self.cart_com_behind_axle_m,
                  yaw_inertia_com_kgm2=self.cart_yaw_inertia_com_kgm2)
        kw.update(overrides)
        return CartModelParams(**kw)

    def planner_params(self) -> ForcePlannerParams:
        return ForcePlannerParams(**{f.name: getattr(self, f.name)
                                     for f in dataclasses.fields(ForcePlannerParams)})

    def ekf_params(self) -> CartEkfParams:
        kw = {f.name: getattr(self, f.name) for f in dataclasses.fields(CartEkfParams)}
        kw['laser_xy_in_base_m'] = tuple(float(v) for v in self.laser_xy_in_base_m)
        return CartEkfParams(**kw)

    def speed_law_params(self) -> SpeedLawParams:
        return SpeedLawParams(**{f.name: getattr(self, f.name)
                                 for f in dataclasses.fields(SpeedLawParams)})

    def path(self):
        """The cart path of ``path_type`` (mm_cart_pushing.motion_planning)."""
        from . import motion_planning as mp
        x0, y0 = (float(v) for v in self.path_start_xy_m)
        h = self.path_heading_rad
        if self.path_type == 'straight':
            L = self.path_length_m
            return mp.straight_path((x0, y0), (x0 + L * math.cos(h), y0 + L * math.sin(h)))
        if self.path_type == 'corner':
            return mp.corner_path((x0, y0), h, self.path_length_m, self.corner_turn_rad,
                                  self.corner_second_length_m, self.handle_to_axle_m)
        return mp.SinePath(self.sine_amplitude_m, self.sine_wavenumber_per_m, x0, y0,
                           y0 + self.path_length_m)
