"""Joint-space replanning of the task path in Ω2 (§4.3.3, "Path planning for switching").

Each tick the reference (q_r, q̇_r) takes the weighted least-squares step

    dq = (w1 JᵀJ + w2 I)⁻¹ (w1 Jᵀ dx + w2 dq₀),   dx = ẋ^d dt + K dt (x^d(t) ⊖ x(q_r(t)))

the minimiser of w1 ||dx − J dq||² + w2 ||dq − dq₀||². The text's criterion
min w1 ||dx − J dq||² + w2 ||q^d − q||² gives dq₀ = 0, dq = w1 (w1 JᵀJ + w2 I)⁻¹ Jᵀ dx (the
default, ``step_about='rest'``). With ``step_about='velocity'`` the joint-step penalty is taken
about the step the reference would make at its current velocity, dq₀ = q̇_r dt (a
minimum-acceleration regularisation): the joints the task cannot determine near the singularity
keep their velocity instead of taking the minimum-norm step. Near the interior singularity (a
bifurcation of the inverse kinematics) the minimum-norm step sends q1 towards the other branch
and back (arm_interior: q1 0.007 → 0.041 → 0.002 rad where the exact solution keeps q1 = 0);
about the velocity the reference stays on its branch (q1 0.0071 → 0.0008), and the peak torque
drops from 35.5 to 26.2 N m. It is not the default: the passage error grows from 1.02 to
1.51 mm, because joint 1's Coulomb compensation follows the path-implied velocity, which
still swings while the reference does not; following the reference's velocity instead gives
0.71 mm but 34.2 N m (docs/mm_arm_ctrl.md, Results). Here J is the tool Jacobian at q_r and dx the
path increment ẋ^d dt plus a share K dt of the residual x^d(t) ⊖ x(q_r(t)) (position
difference; rotation vector log(R^d R(q_r)ᵀ)), both at this tick: the residual to the target of
the next tick would count the path increment twice and keep the reference one period ahead of
the path. At K dt = 1, dx is the text's whole residual x^d(t + dt) ⊖ x(q_r(t)) each step, which
under acceleration limits becomes a bang-bang limit cycle. The task rows are scaled by
``task_scale`` (default 30 /m) for this step, so w1 = w2 = 1 of §4.5 damp only singular values
below about 1/30 m/rad (≈ 3 cm/rad): in SI units (scale 1) they damp everything below 1 m/rad and
the boundary path stalls at γ_b ≈ −0.06; in mm (scale 1000) the interior crossing makes q1 twitch
at the acceleration limit. The velocity and acceleration limits then slow the path down near the
singularity. All six joints
come from this minimisation: the joints that inverse kinematics can give converge to their IK
values because dx is the full residual each tick, and the joints it cannot give (q4, q6 at the
wrist singularity; q2, q3 at the boundary; q1, q2 at the interior) move only as far as the
residual asks. Then q̇ = dq/dt is limited in acceleration and velocity per joint, which slows
the path down where it would need large joint rates ("the end effector is slowed down").
Velocity continuity: on entry the reference starts at the measured (q, q̇).
"""
from __future__ import annotations

import eigenpy
import numpy as np
import pinocchio as pin

from .errors import InvalidArmParameter


STEP_ABOUT = ('velocity', 'rest')


def weighted_least_squares_step(J: np.ndarray, dx: np.ndarray, w1: float, w2: float,
                                dq0: np.ndarray | None = None) -> np.ndarray:
    """Minimiser of w1 ||dx − J dq||² + w2 ||dq − dq₀||²: dq = (w1 JᵀJ + w2 I)⁻¹ (w1 Jᵀ dx + w2 dq₀).

    With dq₀ = 0 (default) this is the text's dq = w1 (w1 JᵀJ + w2 I)⁻¹ Jᵀ dx (§4.3.3).
    J (6, 6), dx (6,), dq₀ (6,) -> dq [rad] (6,)."""
    A = J.T @ J
    if w1 != 1.0:
        A *= w1
    A.flat[::A.shape[0] + 1] += w2          # + w2 I
    b = (w1 * dx) @ J                       # w1 Jᵀ dx
    if dq0 is not None:
        b += w2 * dq0
    return eigenpy.LLT(A).solve(b)          # A is symmetric positive definite (w2 > 0)


def limit_velocity(dq_prev: np.ndarray, dq_raw: np.ndarray, v_max: np.ndarray,
                   a_max: np.ndarray, dt: float) -> np.ndarray:
    """Limit a new joint velocity [rad/s]: first |q̇| <= v_max, then |Δq̇| <= a_max dt, each by
    one common factor for all joints (keeps the direction of the least-squares step, so the
    task-space direction is kept and only the speed along the path drops)."""
    s_v = (v_max / np.maximum(np.abs(dq_raw), 1e-12)).min()
    v = dq_raw * s_v if s_v < 1.0 else dq_raw
    dv = v - dq_prev
    s_a = (a_max * dt / np.maximum(np.abs(dv), 1e-12)).min()
    return dq_prev + (dv * s_a if s_a < 1.0 else dv)


class JointReplanner:
    """Holds the joint reference while joint-level control is active.

    Args:
        kin: an object with ``tool_pose_and_jacobian(q) -> (p, R, J)``.
        w1, w2: weights; v_max, a_max: limits [rad/s], [rad/s²] (6,).
    """

    def __init__(self, kin, w1: float, w2: float, v_max, a_max, residual_gain_per_s: float = 30.0,
                 task_scale: float = 30.0, step_about: str = 'rest'):
        if step_about not in STEP_ABOUT:
            raise InvalidArmParameter(f'step_about must be one of {STEP_ABOUT}, got {step_about!r}')
        self.step_about = step_about
        self._kin = kin
        self.task_scale = task_scale
        self.residual_gain_per_s = residual_gain_per_s
        self.w1, self.w2 = w1, w2
        self.v_max = np.asarray(v_max, dtype=float)
        self.a_max = np.asarray(a_max, dtype=float)
        self.active = False
        self.q = np.zeros(6)
        self.dq = np.zeros(6)
        self.ddq = np.zeros(6)
        self._warm_up()

    def _warm_up(self) -> None:
        """One step at q = 0, then back to rest: the first step in a process pays for first calls
        into numpy, eigenpy and Pinocchio (measured ~1 ms once), which would otherwise land on
        the switch-in tick."""
        q0 = np.zeros(6)
        p, R, _ = self._kin.tool_pose_and_jacobian(q0)
        self.start(q0, q0)
        self.step(p, R, np.zeros(6), 1e-3)
        self.stop()
        self.q, self.dq, self.ddq = np.zeros(6), np.zeros(6), np.zeros(6)

    def start(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Begin at the measured state (velocity continuity on switching in)."""
        self.q = np.array(q, dtype=float)
        self.dq = np.array(dq, dtype=float)
        self.ddq = np.zeros(6)
        self.active = True

    def stop(self) -> None:
        self.active = False

    def step(self, p_d: np.ndarray, R_d: np.ndarray, twist_d: np.ndarray, dt: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance one period along the task path, given its pose (p_d [m], R_d) and twist
        [m/s; rad/s] at this tick t.

        dx = ẋ^d dt + min(1, K dt) (x^d(t) ⊖ x(q_r(t))): the path increment plus a share K [1/s]
        of the residual at this tick (K dt = 1 gives the text's full residual
        x^d(t + dt) ⊖ x(q_r(t)) per step, to first order; on the path the residual is zero and
        dx the path increment); the joint step is penalised about q̇_r dt
        (``step_about='velocity'``) or about zero (``'rest'``, as printed).

        Returns:
            the reference *at this tick* and its acceleration over the period:
            (q_r(t) [rad], q̇_r(t) [rad/s], q̈_r [rad/s²]), each (6,); the state then holds
            q_r(t + dt), q̇_r(t + dt). u1 (4.2) compares q_r(t) with the joint state measured at
            t: comparing q_r(t + dt) would add q̇ dt to the position error, a phantom lead of
            one period (arm_wrist: 0.57 mrad on q5, a 10 µm bump in the task error after the
            switch-in). On the first step after :meth:`start` the reference is the measured
            state, so the feedback terms of u1 start at zero.
        """
        q_t, dq_t = self.q, self.dq
        p, R, J = self._kin.tool_pose_and_jacobian(self.q)
        residual = np.concatenate([p_d - p, pin.log3(R_d @ R.T)])
        dx = twist_d * dt + min(1.0, self.residual_gain_per_s * dt) * residual
        c = self.task_scale
        dq0 = self.dq * dt if self.step_about == 'velocity' else None
        dq_step = weighted_least_squares_step(c * J, c * dx, self.w1, self.w2, dq0)
        v = limit_velocity(self.dq, dq_step / dt, self.v_max, self.a_max, dt)
        self.ddq = (v - self.dq) / dt
        self.q = self.q + 0.5 * (self.dq + v) * dt
        self.dq = v
        return q_t, dq_t, self.ddq
