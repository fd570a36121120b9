# Defaults of the arm_controller node (mm_arm_ctrl.params.ArmControllerParams holds the same
# defaults and the checks; docs/mm_arm_ctrl.md has the table). Gains and thresholds: §4.5.
arm_controller:
  ros__parameters:
    variant: "hybrid"    # controller variant: hybrid | dls | task_inverse | servo_scaling
    tool_offset_m: 0.17    # tool point offset along the flange z axis [m]
    payload_mass_kg: 0.3    # tool payload (gripper + F/T sensor) in the model [kg]
    payload_com_m: 0.082    # payload centre of mass along the flange z axis [m]
    alpha_b_m: 0.08    # Omega2 threshold alpha_b on |gamma_b| [m]
    alpha_i_m: 0.08    # Omega2 threshold alpha_i on |gamma_i| [m]
    alpha_w: 0.03    # Omega2 threshold alpha_w on |gamma_w| = |s5| [-]
    beta_b_m: 0.25    # Omega1 threshold beta_b on |gamma_b| [m]
    beta_i_m: 0.15    # Omega1 threshold beta_i on |gamma_i| [m]
    beta_w: 0.15    # Omega1 threshold beta_w on |gamma_w| [-]
    delta: 0.04    # dwell band width delta (4.7), same units as each gamma
    k_b0: 1.0    # boundary damping k_b0 of (4.9) [m^2]
    k_i0: 0.2    # interior damping k_i0 of (4.9) [m^2]
    k_w0: 0.2    # wrist damping k_w0 of (4.9) [-]
    kp_task: [4800.0, 6000.0, 4800.0, 200.0, 200.0, 280.0]    # K_Px: task stiffness (x, y, z [1/s^2]; rotation vector [1/s^2])
    kv_task: [80.0, 88.1, 88.2, 22.0, 24.0, 25.6]    # K_Vx: task damping [1/s]
    kp_joint: [2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0]    # K_Pq: joint stiffness [1/s^2]
    kv_joint: [50.2, 50.5, 50.1, 36.0, 36.0, 36.0]    # K_Vq: joint damping [1/s]
    w1: 1.0    # replanning weight w1 on the task residual [-]
    w2: 1.0    # replanning weight w2 on the joint step [-]
    max_joint_vel_rps: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]    # replanned joint velocity limits [rad/s]
    max_joint_acc_rps2: [6.0, 6.0, 6.0, 12.0, 12.0, 12.0]    # replanned joint acceleration limits [rad/s^2]
    replan_residual_gain_per_s: 30.0    # replanning: fraction of the task residual x^d - x(q_r) taken per second (the text takes all of it each step; with acceleration limits that becomes bang-bang) [1/s]
    replan_task_scale: 30.0    # replanning: scale of the task rows (J and dx) in the weighted least squares, so that w1 = w2 = 1 damp only singular values below 1/scale [m/rad] (1: SI units) [1/m]
    replan_step_about: "rest"    # replanning: the joint-step penalty w2 ||dq - dq0||^2 is taken about 'velocity' (dq0 = the reference's velocity x dt: joints the task cannot determine keep their velocity) or 'rest' (dq0 = 0, the text's minimum-norm step)
    switch_out_blend_rate_per_s: 8.0    # rate of the critically damped blend of the task reference after each switch (starts at the measured pose and twist, keeps velocities continuous) [1/s]
    servo_lower_condition: 17.0    # servo_scaling: start slowing at cond(J) [-]
    servo_hard_stop_condition: 30.0    # servo_scaling: stop at cond(J) [-]
    servo_position_gain_per_s: 20.0    # servo_scaling: task position feedback on the integrated reference [1/s]
    use_friction_compensation: true    # add the nominal viscous + Coulomb friction of the parameter table to the torque
    friction_sign_from: "desired"    # velocity whose sign the Coulomb compensation follows: 'measured' or 'desired' (the controller's joint velocity reference)
    friction_velocity_width_rps: 0.02    # Coulomb term tanh(dq/width) width [rad/s]
    torque_limit_scale: 1.0    # fraction of the PUMA peak torques used as the clamp [-]
    joint_state_timeout_s: 0.05    # stale /joint_states after this [s]
    target_timeout_s: 0.1    # stale /ee_target after this [s] (sim time)
    lockstep_target_period_s: 0.0    # lockstep: the coordinator's target period; each tick uses the newest target stamped strictly before its /joint_states, waiting for it (0: realtime, targets as they come) [s]
    lockstep_target_wait_s: 0.2    # lockstep: wall time a tick waits for its target before going on with the latest it has [s]
    state_publish_every: 1    # publish /arm_controller/state every N ticks
    mode: "arm_base"    # 'arm_base' (Ch. 4: targets in arm_base, base ignored) or 'unified' (Ch. 5: targets in odom, torques from the unified model with the measured base (/odom) and /base_target; the hybrid is the net near singularities)
    base_mass_kg: 160.0    # unified: base mass incl. pedestal of the 9-DOF model [kg] (the simulator's base_mass_kg)
    base_yaw_inertia_kgm2: 7.2    # unified: base yaw inertia about its centre [kg m^2] (the simulator's 0.5 m r^2)
    base_kp_per_s2: 4.0    # unified: K_p of the base rows x_b, y_b of (5.4) [1/s^2] (same as the platform)
    base_kv_per_s: 4.0    # unified: K_v of the base rows x_b, y_b [1/s]
    base_yaw_kp_per_s2: 4.0    # unified: K_p of the base row theta_b [1/s^2]
    base_yaw_kv_per_s: 4.0    # unified: K_v of the base row theta_b [1/s]
    lockstep_odom_period_s: 0.0    # unified, lockstep: /odom period of sim time; a tick at t uses the newest /odom stamped before t and not before the last multiple of the period before t, waiting for it (0: the newest as it comes) [s]
    odom_timeout_s: 0.1    # unified: /odom older than this (sim time) means hold position [s]
    max_command_age_s: 0.01    # realtime: when the last command was applied more than this after the state it answered (measured from the applied-effort echo), the loop is late: safe hold (gravity + damping) until it keeps up again [s]
    hold_damping_nms_per_rad: 5.0    # joint damping of the safe hold [N m s/rad]
    use_measured_base_accel: true    # unified: the arm torques take the base acceleration measured from successive /odom twists (true: the EE tracks whatever the base does, e.g. blocked) or the base rows of u as (5.1) of §5.3.1 prints them (false: exact only if the base realises u_b)
    base_accel_limit_mps2: 2.0    # unified: the measured base acceleration is clipped to this per axis (an impact, e.g. the base blocked, is seen one /odom period late) [m/s^2]
    base_yaw_accel_limit_radps2: 4.0    # unified: the same for the measured base yaw acceleration [rad/s^2]
