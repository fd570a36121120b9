"""Parameters of the arm controller: one frozen dataclass with the §4.5 defaults.

All gains and thresholds are those of the dissertation's §4.5 experiments unless stated:
β_i = β_w = 0.15, β_b = 0.25, δ = 0.04, α_i = α_b = 0.08, α_w = 0.03, k_i0 = k_w0 = 0.2, k_b0 = 1,
w1 = w2 = 1, K_Px, K_Vx, K_Pq, K_Vq as printed (K_Pq's missing sixth value taken as 1100,
docs/errata.md#kpq), period 1 ms. γ_b, γ_i are lengths [m]; γ_w = -s5 is dimensionless.
"""
from __future__ import annotations

import dataclasses
import math

from mm_common.puma560 import DEFAULT_TOOL_OFFSET_M
from mm_common.param_fields import field, float_field

from .errors import InvalidArmParameter

#: Controller variants: the hybrid of Ch. 4 and the baselines of the issue.
VARIANTS = ('hybrid', 'dls', 'task_inverse', 'servo_scaling')
#: Modes: the Ch. 4 arm on a fixed base (targets in arm_base) or the Ch. 5 unified model.
MODES = ('arm_base', 'unified')


def _six(name: str, v) -> tuple[float, ...]:
    t = tuple(float(x) for x in v)
    if len(t) != 6:
        raise InvalidArmParameter(f'{name} needs 6 values (one per joint/task axis), got {len(t)}')
    if not all(math.isfinite(x) for x in t):
        raise InvalidArmParameter(f'{name} must be finite, got {t}')
    return t


@dataclasses.dataclass(frozen=True)
class ArmControllerParams:
    """Arm controller parameters (§4.5 defaults). Units in the names and descriptions."""

    variant: str = field('hybrid', 'controller variant: hybrid | dls | task_inverse | servo_scaling')
    mode: str = field('arm_base', "'arm_base' (Ch. 4: targets in arm_base, base ignored) or "
                      "'unified' (Ch. 5: targets in odom, torques from the unified model with the "
                      "measured base (/odom) and /base_target; the hybrid is the net near "
                      "singularities)", read_only=True)
    base_mass_kg: float = float_field(160.0, "unified: base mass incl. pedestal of the 9-DOF "
                                      "model [kg] (the simulator's base_mass_kg)", 1.0, 2000.0,
                                      read_only=True)
    base_yaw_inertia_kgm2: float = float_field(7.2, 'unified: base yaw inertia about its centre '
                                               "[kg m^2] (the simulator's 0.5 m r^2)", 1e-3,
                                               1e4, read_only=True)
    base_kp_per_s2: float = float_field(4.0, 'unified: K_p of the base rows x_b, y_b of (5.4) '
                                        '[1/s^2] (same as the platform)', 0.0, 1e4)
    base_kv_per_s: float = float_field(4.0, 'unified: K_v of the base rows x_b, y_b [1/s]',
                                       0.0, 1e3)
    base_yaw_kp_per_s2: float = float_field(4.0, 'unified: K_p of the base row theta_b '
                                            '[1/s^2]', 0.0, 1e4)
    base_yaw_kv_per_s: float = float_field(4.0, 'unified: K_v of the base row theta_b [1/s]',
                                           0.0, 1e3)
    lockstep_odom_period_s: float = float_field(
        0.0, 'unified, lockstep: /odom period of sim time; a tick at t uses the newest /odom '
        'stamped before t and not before the last multiple of the period before t, waiting for '
        'it (0: the newest as it comes) [s]', 0.0, 1.0, read_only=True)
    odom_timeout_s: float = float_field(0.1, 'unified: /odom older than this (sim time) means '
                                        'hold position [s]', 1e-3, 10.0)
    use_measured_base_accel: bool = field(
        True, 'unified: the arm torques take the base acceleration measured from successive '
        '/odom twists (true: the EE tracks whatever the base does, e.g. blocked) or the base rows '
        'of u as (5.1) of §5.3.1 prints them (false: exact only if the base realises u_b)')
    base_accel_limit_mps2: float = float_field(
        2.0, 'unified: the measured base acceleration is clipped to this per axis (an impact, '
        'e.g. the base blocked, is seen one /odom period late) [m/s^2]', 0.0, 100.0)
    base_yaw_accel_limit_radps2: float = float_field(
        4.0, 'unified: the same for the measured base yaw acceleration [rad/s^2]', 0.0, 100.0)
    tool_offset_m: float = float_field(DEFAULT_TOOL_OFFSET_M,
                                       'tool point offset along the flange z axis [m]', 0.0, 0.5,
                                       read_only=True)
    payload_mass_kg: float = float_field(0.3, 'tool payload (gripper + F/T sensor) in the model '
                                         '[kg]', 0.0, 20.0, read_only=True)
    payload_com_m: float = float_field(0.082, 'payload centre of mass along the flange z axis '
                                       '[m]', 0.0, 0.5, read_only=True)
    # Regions (4.6)/(4.7) of §4.2.4.
    alpha_b_m: float = float_field(0.08, 'Omega2 threshold alpha_b on |gamma_b| [m]', 0.0, 1.0)
    alpha_i_m: float = float_field(0.08, 'Omega2 threshold alpha_i on |gamma_i| [m]', 0.0, 1.0)
    alpha_w: float = float_field(0.03, 'Omega2 threshold alpha_w on |gamma_w| = |s5| [-]', 0.0, 1.0)
    beta_b_m: float = float_field(0.25, 'Omega1 threshold beta_b on |gamma_b| [m]', 0.0, 1.0)
    beta_i_m: float = float_field(0.15, 'Omega1 threshold beta_i on |gamma_i| [m]', 0.0, 1.0)
    beta_w: float = float_field(0.15, 'Omega1 threshold beta_w on |gamma_w| [-]', 0.0, 1.0)
    delta: float = float_field(0.04, 'dwell band width delta (4.7), same units as each gamma',
                               0.0, 1.0)
    # Damping (4.9) of §4.3.3.
    k_b0: float = float_field(1.0, 'boundary damping k_b0 of (4.9) [m^2]', 0.0, 10.0)
    k_i0: float = float_field(0.2, 'interior damping k_i0 of (4.9) [m^2]', 0.0, 10.0)
    k_w0: float = float_field(0.2, 'wrist damping k_w0 of (4.9) [-]', 0.0, 10.0)
    # Gains (4.2) of §4.1 and (4.12) of §4.3.3.
    kp_task: tuple = field((4800.0, 6000.0, 4800.0, 200.0, 200.0, 280.0),
                           'K_Px: task stiffness (x, y, z [1/s^2]; rotation vector [1/s^2])')
    kv_task: tuple = field((80.0, 88.1, 88.2, 22.0, 24.0, 25.6), 'K_Vx: task damping [1/s]')
    kp_joint: tuple = field((2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0),
                            'K_Pq: joint stiffness [1/s^2]')
    kv_joint: tuple = field((50.2, 50.5, 50.1, 36.0, 36.0, 36.0), 'K_Vq: joint damping [1/s]')
    # Joint-space replanning in Omega2 (§4.3.3 "Path planning for switching").
    w1: float = float_field(1.0, 'replanning weight w1 on the task residual [-]', 1e-9, 1e6)
    w2: float = float_field(1.0, 'replanning weight w2 on the joint step [-]', 1e-9, 1e6)
    max_joint_vel_rps: tuple = field((2.0, 2.0, 2.0, 4.0, 4.0, 4.0),
                                     'replanned joint velocity limits [rad/s]')
    max_joint_acc_rps2: tuple = field((6.0, 6.0, 6.0, 12.0, 12.0, 12.0),
                                      'replanned joint acceleration limits [rad/s^2]')
    replan_residual_gain_per_s: float = float_field(
        30.0, 'replanning: fraction of the task residual x^d - x(q_r) taken per second (the text '
        'takes all of it each step; with acceleration limits that becomes bang-bang) [1/s]',
        0.1, 1000.0)
    replan_task_scale: float = float_field(
        30.0, 'replanning: scale of the task rows (J and dx) in the weighted least squares, so '
        'that w1 = w2 = 1 damp only singular values below 1/scale [m/rad] (1: SI units) [1/m]',
        1e-3, 1e6)
    replan_step_about: str = field(
        'rest', "replanning: the joint-step penalty w2 ||dq - dq0||^2 is taken about "
        "'velocity' (dq0 = the reference's velocity x dt: joints the task cannot determine keep "
        "their velocity) or 'rest' (dq0 = 0, the text's minimum-norm step)")
    switch_out_blend_rate_per_s: float = float_field(
        8.0, 'rate of the critically damped blend of the task reference after each switch '
        '(starts at the measured pose and twist, keeps velocities continuous) [1/s]', 0.1, 1000.0)
    # Baseline servo_scaling (MoveIt Servo): slow down from, stop at these condition numbers.
    servo_lower_condition: float = float_field(17.0, 'servo_scaling: start slowing at cond(J) [-]',
                                               1.0, 1e6)
    servo_hard_stop_condition: float = float_field(30.0, 'servo_scaling: stop at cond(J) [-]',
                                                   1.0, 1e6)
    servo_position_gain_per_s: float = float_field(20.0, 'servo_scaling: task position feedback '
                                                   'on the integrated reference [1/s]', 0.0, 1e4)
    # Friction and limits.
    use_friction_compensation: bool = field(True, 'add the nominal viscous + Coulomb friction '
                                            'of the parameter table to the torque')
    friction_sign_from: str = field('desired', "velocity whose sign the Coulomb compensation "
                                    "follows: 'measured' or 'desired' (the controller's joint "
                                    "velocity reference)")
    friction_velocity_width_rps: float = float_field(0.02, 'Coulomb term tanh(dq/width) width '
                                                     '[rad/s]', 1e-6, 10.0)
    torque_limit_scale: float = float_field(1.0, 'fraction of the PUMA peak torques used as the '
                                            'clamp [-]', 0.01, 1.0)
    # Inputs.
    joint_state_timeout_s: float = float_field(0.05, 'stale /joint_states after this [s]',
                                               1e-4, 10.0)
    max_command_age_s: float = float_field(
        0.01, 'realtime: when the last command was applied more than this after the state it '
        'answered (measured from the applied-effort echo), the loop is late: safe hold '
        '(gravity + damping) until it keeps up again [s]', 1e-4, 10.0)
    hold_damping_nms_per_rad: float = float_field(
        5.0, 'joint damping of the safe hold [N m s/rad]', 0.0, 1e3)
    target_timeout_s: float = float_field(0.1, 'stale /ee_target after this [s] (sim time)',
                                          1e-4, 100.0)
    lockstep_target_period_s: float = float_field(
        0.0, 'lockstep: the coordinator publishes a target at every multiple of this period of '
        'sim time (the bridge waits for it); each tick uses the newest target stamped strictly '
        'before its /joint_states, waiting for it if it has not arrived, so runs are '
        'deterministic. 0: realtime, targets used as they come [s]', 0.0, 1.0, read_only=True)
    lockstep_target_wait_s: float = float_field(
        0.2, 'lockstep: wall time a tick waits for its target before going on with the latest '
        'one it has (counted in /diagnostics as target_waits_expired) [s]', 1e-3, 10.0)
    state_publish_every: int = field(1, 'publish /arm_controller/state every N ticks', range=(1, 1000))

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise InvalidArmParameter(f'variant must be one of {VARIANTS}, got {self.variant!r}')
        if self.mode not in MODES:
            raise InvalidArmParameter(f'mode must be one of {MODES}, got {self.mode!r}')
        if self.mode == 'unified' and self.variant != 'hybrid':
            raise InvalidArmParameter("mode 'unified' uses the hybrid as its net near "
                                      f"singularities: variant must be 'hybrid', got {self.variant!r}")
        for name in ('kp_task', 'kv_task', 'kp_joint', 'kv_joint', 'max_joint_vel_rps',
                     'max_joint_acc_rps2'):
            vals = _six(name, getattr(self, name))
            if min(vals) <= 0.0:
                raise InvalidArmParameter(f'{name} must be positive, got {vals}')
            object.__setattr__(self, name, vals)
        for a, b in (('alpha_b_m', 'beta_b_m'), ('alpha_i_m', 'beta_i_m'), ('alpha_w', 'beta_w')):
            va, vb = getattr(self, a), getattr(self, b)
            if not 0.0 < va < vb:
                raise InvalidArmParameter(f'need 0 < {a} < {b}, got {a}={va}, {b}={vb}')
        if self.delta <= 0.0:
            raise InvalidArmParameter(f'delta must be > 0, got {self.delta}')
        for a, b in (('alpha_b_m', 'beta_b_m'), ('alpha_i_m', 'beta_i_m'), ('alpha_w', 'beta_w')):
            if getattr(self, a) + self.delta > getattr(self, b):
                raise InvalidArmParameter(
                    f'the dwell band must lie in Omega1: need {a} + delta <= {b}, got '
                    f'{getattr(self, a)} + {self.delta} > {getattr(self, b)}')
        if not self.servo_lower_condition < self.servo_hard_stop_condition:
            raise InvalidArmParameter('need servo_lower_condition < servo_hard_stop_condition, '
                                      f'got {self.servo_lower_condition} >= '
                                      f'{self.servo_hard_stop_condition}')
        from .joint_replanner import STEP_ABOUT
        if self.replan_step_about not in STEP_ABOUT:
            raise InvalidArmParameter(f'replan_step_about must be one of {STEP_ABOUT}, got '
                                      f'{self.replan_step_about!r}')
        if self.friction_sign_from not in ('measured', 'desired'):
            raise InvalidArmParameter("friction_sign_from must be 'measured' or 'desired', got "
                                      f'{self.friction_sign_from!r}')
        for name in ('k_b0', 'k_i0', 'k_w0'):
            if getattr(self, name) < 0.0:
                raise InvalidArmParameter(f'{name} must be >= 0')

    @property
    def alphas(self) -> tuple[float, float, float]:
        """(α_b, α_i, α_w)."""
        return (self.alpha_b_m, self.alpha_i_m, self.alpha_w)

    @property
    def betas(self) -> tuple[float, float, float]:
        """(β_b, β_i, β_w)."""
        return (self.beta_b_m, self.beta_i_m, self.beta_w)
