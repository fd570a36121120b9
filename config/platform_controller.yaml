# Defaults of the platform_controller node (mm_platform_ctrl.params.PlatformControllerParams).
platform_controller:
  ros__parameters:
    variant: non_time
    path_type: sine
    path_amplitude_m: 1.0
    path_wavenumber_per_m: 1.0
    path_y_offset_m: 0.0
    path_x_start_m: 0.0
    path_x_end_m: 8.0
    path_radius_m: 0.5
    path_semi_axis_a_m: 0.6
    path_semi_axis_b_m: 0.5
    path_centre_x_m: 0.0
    path_centre_y_m: 0.0
    path_turns: 1.0
    nominal_speed_mps: 0.2
    wheelbase_m: 0.3053
    curve_poles_real: [-3.0, -5.0, -5.0]
    curve_poles_imag: [0.0, 1.0, -1.0]
    curve_x_gain: -1.0
    polar_k1_per_s: 1.0
    polar_k2_per_s: 0.4
    polar_k3_per_s: 8.0
    polar_k4_per_s: 3.0
    max_linear_vel_mps: 1.0
    max_angular_vel_radps: 3.0
    max_steering_rad: 1.2
    heading_rate_from_measured_speed: true
    initialise_steering_from_law: true
    use_laser_speed_law: true
    speed_law_stop_distance_m: 0.12
    speed_law_slow_distance_m: 0.6
    speed_law_corridor_half_width_m: 0.35
    speed_scale_time_constant_s: 0.3
    pure_pursuit_lookahead_m: 0.3
    pure_pursuit_min_radius_m: 0.25
    odom_timeout_s: 0.5
    scan_timeout_s: 0.5
    mode: "path"    # 'path' (Ch. 2-3: track path_type with variant) or 'unified' (Ch. 5: realise the base rows of the unified law from /base_target, see docs/mm_platform_ctrl.md)
    base_kp_per_s2: 4.0    # unified: K_p of x_b, y_b in (5.4) [1/s^2] (same as the arm)
    base_kv_per_s: 4.0    # unified: K_v of x_b, y_b [1/s]
    base_yaw_kp_per_s2: 4.0    # unified: K_p of theta_b [1/s^2]
    base_yaw_kv_per_s: 4.0    # unified: K_v of theta_b [1/s]
    max_velocity_lead_mps: 0.2    # unified: the integrated velocity reference stays within this of the measured velocity per axis (anti-windup) [m/s]
    max_yaw_rate_lead_radps: 0.5    # unified: the same for the yaw rate [rad/s]
    lockstep_target_period_s: 0.0    # unified, lockstep: the coordinator's base target period; a tick at t uses the newest target stamped before t and not before the last multiple of the period before t, waiting for it (0: the newest as it comes) [s]
    lockstep_target_wait_s: 0.2    # unified, lockstep: wall time a tick waits for its target [s]
    base_target_timeout_s: 0.2    # unified: /base_target older than this (sim time) means brake to rest [s]
