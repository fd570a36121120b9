"""Unified model of the mobile manipulator (Ch. 5, §5.2–§5.3.1): kinematics, dynamics, linearisation.

One model for the arm node and the platform node. Numpy and Pinocchio only.

Frames (metres, radians; docs/mm_coordinator.md#frames):

* Σ (``odom``): the world frame, z up.
* Σ_b (``base_link``): on the base, origin on the floor under the base centre, rotated by θ_b.
  The planar base joints are x_b, y_b (along the world x, y) and θ_b (about z), as the
  simulator's ``base_x``, ``base_y``, ``base_yaw``.
* Σ_b': the virtual moving frame of §5.2.1, parallel to Σ, origin y_b' = (x_b, y_b, h_b) with
  h_b = 1.05 m, the shoulder's height above the floor (the z of
  :data:`mm_common.puma560.MOUNT_XYZ_IN_BASE`). The text gives neither h_b nor the mount.
* ``arm_base``: DH frame 0 of the PUMA (shoulder), at the mount (0.10, 0, 1.05) m in Σ_b, yaw
  ψ_m = :data:`mm_common.puma560.MOUNT_YAW_IN_BASE` (0). The simulator builds its scene from the
  same two constants (docs/errata.md#mount).

Kinematics (5.1)–(5.3) of §5.2.1. Joint 1 turns about z of ``arm_base``, so a base yaw adds to q1:
with q' = (q1 + θ_b + ψ_m, q2, ..., q6) the arm's tool pose in Σ_b' is h(q') translated by the
mount's horizontal offset m = R_z(θ_b) (m_x, m_y, 0):

    y = y_b' + y_m'(q'),   y_m'(q') = h(q') + m                                   (5.1)–(5.2)

where h is the fixed-base PUMA's forward kinematics (:mod:`mm_common.puma560`). The position rows
of the unified Jacobian, with p = (q1..q6, x_b, y_b, θ_b), are

    J_h = [J̄ | e_x, e_y, J̄_{:,1} + e_z × m]                                       (5.3)

J̄ being the arm's position Jacobian at q' in Σ_b'. The text omits J_h and has no mount offset,
for which the last column is J̄_{:,1} (docs/errata.md#eq-5-3).

Dynamics (5.4)–(5.8) of §5.2.2: M(p) p̈ + h(p, ṗ) = τ with M and h = Coriolis, centrifugal and
gravity terms of a 9-DOF Pinocchio model: the planar base joints (base mass and yaw inertia) carry
the PUMA of :func:`mm_common.puma560.build_model` (the one parameter table, the simulator's
masses and inertias, armature, an optional tool payload). The text's N1, N2, M2, c2 are the blocks
of this M and h. τ = (τ_1, τ_2): six joint torques [N m], then the base's generalized forces
(f_x, f_y in the world frame [N], τ_θ [N m]).

Output x = (p_x, p_y, p_z, O, A, T, x_b, y_b, θ_b) of §5.3.1: the tool point in Σ, its orientation
as the angles O, A, T, and the base pose. ẋ = J_x ṗ with the square 9 × 9 J_x, ẍ = J_x p̈ + J̇_x ṗ.

O, A, T. The text uses the PUMA controller's (VAL's) orientation angles without defining them.
Here R = R_z(O) R_y(A) R_x(T): O about the world z, A (altitude) about the new y, T (tool) about
the newest x. The angular velocity is ω = E(O, A) (Ȯ, Ȧ, Ṫ) with
E = [e_z, R_z(O) e_y, R_z(O) R_y(A) e_x] and det E = −cos A, so the angles (and J_x) are singular at
cos A = 0, a singularity of the representation and not of the arm (the c_A = 0 singularity of Ψ in
(4.2) of §4.2.1, docs/errata.md#eq-4-2). A tool pointing down (R = R_x(π)) has A = 0, far from it.
J_x is also singular where the arm is (det J_x = −det J̄_6 / cos A, J̄_6 the arm's 6 × 6 geometric
Jacobian of the tool): there (5.1) of §5.3.1 has no solution and :class:`UnifiedModelSingular` is
raised.

Linearising, decoupling feedback, (5.1) of §5.3.1 (the section restarts its numbers):

    τ = M J_x⁻¹ (u − J̇_x ṗ) + h   ⇒   ẍ = u                                      (5.1), (5.2)–(5.3)

and the tracking law (5.4) of §5.3.1: u = ẍ_d + K_v (ẋ_d − ẋ) + K_p (x_d − x), the angle errors
(O, A, T, θ_b) wrapped to [−π, π).
"""
from __future__ import annotations

import dataclasses
import math

import eigenpy
import numpy as np
import pinocchio as pin

from . import puma560 as PM
from . import puma560_params as P
from .errors import InvalidParameter, MMError
from .frames import rot_z, wrap_angle

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: Index of each part of p = (q1..q6, x_b, y_b, θ_b) and of x = (p, OAT, x_b, y_b, θ_b).
ARM = slice(0, 6)
BASE = slice(6, 9)
#: Indices of x whose errors are angles (wrapped): O, A, T, θ_b.
ANGLE_ROWS = (3, 4, 5, 8)
#: Pinocchio's v order is (x_b, y_b, θ_b, q1..q6); p = v[_P_FROM_V], v = p[_V_FROM_P].
_P_FROM_V = np.array([3, 4, 5, 6, 7, 8, 0, 1, 2])
_V_FROM_P = np.array([6, 7, 8, 0, 1, 2, 3, 4, 5])


class UnifiedModelSingular(MMError):
    """J_x is singular (arm singular or cos A = 0): (5.1) of §5.3.1 cannot be applied."""


@dataclasses.dataclass(frozen=True)
class MobileManipulatorParams:
    """What the unified model needs beyond the PUMA table.

    Attributes:
        base_mass_kg: base mass including the pedestal [kg] (the simulator's ``base_mass_kg``).
        base_yaw_inertia_kgm2: base inertia about its vertical axis through the base centre
            [kg m^2] (the simulator's ``SceneParams.base_yaw_inertia``).
        tool_offset_m: tool point along the flange z axis [m].
        payload_mass_kg: tool payload (gripper + F/T sensor) as a point mass on link 6 [kg].
        payload_com_m: its position along the flange z axis [m].
        with_armature: include the reflected motor inertias of the arm joints.
        mount_xyz_in_base_m: shoulder (DH frame 0) in Σ_b [m]; its z is h_b.
        mount_yaw_in_base_rad: yaw ψ_m of the arm frame in Σ_b [rad].
        max_condition_number: J_x with a larger condition number is treated as singular.
    """

    base_mass_kg: float
    base_yaw_inertia_kgm2: float
    tool_offset_m: float = PM.DEFAULT_TOOL_OFFSET_M
    payload_mass_kg: float = 0.0
    payload_com_m: float = 0.0
    with_armature: bool = True
    mount_xyz_in_base_m: tuple = PM.MOUNT_XYZ_IN_BASE
    mount_yaw_in_base_rad: float = PM.MOUNT_YAW_IN_BASE
    max_condition_number: float = 1e8

    def __post_init__(self):
        if not (math.isfinite(self.base_mass_kg) and self.base_mass_kg > 0.0):
            raise InvalidParameter(f'base_mass_kg must be > 0, got {self.base_mass_kg}')
        if not (math.isfinite(self.base_yaw_inertia_kgm2) and self.base_yaw_inertia_kgm2 > 0.0):
            raise InvalidParameter('base_yaw_inertia_kgm2 must be > 0, got '
                                   f'{self.base_yaw_inertia_kgm2}')
        if not 0.0 <= self.tool_offset_m <= 1.0:
            raise InvalidParameter(f'tool_offset_m must be in [0, 1] m, got {self.tool_offset_m}')
        if not self.payload_mass_kg >= 0.0:
            raise InvalidParameter(f'payload_mass_kg must be >= 0, got {self.payload_mass_kg}')
        mount = tuple(float(v) for v in self.mount_xyz_in_base_m)
        if len(mount) != 3 or not all(math.isfinite(v) for v in mount):
            raise InvalidParameter(f'mount_xyz_in_base_m needs 3 finite values, got {mount}')
        object.__setattr__(self, 'mount_xyz_in_base_m', mount)
        if not math.isfinite(self.mount_yaw_in_base_rad):
            raise InvalidParameter('mount_yaw_in_base_rad must be finite')
        if not self.max_condition_number > 1.0:
            raise InvalidParameter('max_condition_number must be > 1, got '
                                   f'{self.max_condition_number}')

    @property
    def h_b(self) -> float:
        """Height of Σ_b' (the shoulder) above the floor [m], h_b of y_b' in §5.2.1."""
        return self.mount_xyz_in_base_m[2]


# ---------------------------------------------------------------------------------------------
# Orientation angles O, A, T
# ---------------------------------------------------------------------------------------------

def matrix_from_oat(oat) -> np.ndarray:
    """R = R_z(O) R_y(A) R_x(T), shape (3, 3) (docs/mm_coordinator.md#oat)."""
    o, a, t = (float(v) for v in oat)
    co, so, ca, sa, ct, st = math.cos(o), math.sin(o), math.cos(a), math.sin(a), math.cos(t), math.sin(t)
    return np.array([[co * ca, co * sa * st - so * ct, co * sa * ct + so * st],
                     [so * ca, so * sa * st + co * ct, so * sa * ct - co * st],
                     [-sa, ca * st, ca * ct]])


def oat_from_matrix(R: np.ndarray) -> np.ndarray:
    """(O, A, T) [rad] of R = R_z(O) R_y(A) R_x(T), A in [−π/2, π/2], shape (3,)."""
    return np.array([math.atan2(R[1, 0], R[0, 0]),
                     math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0])),
                     math.atan2(R[2, 1], R[2, 2])])


def oat_rate_matrix(oat) -> np.ndarray:
    """E(O, A) with ω = E (Ȯ, Ȧ, Ṫ), ω in the world frame; det E = −cos A; shape (3, 3)."""
    o, a = float(oat[0]), float(oat[1])
    co, so, ca, sa = math.cos(o), math.sin(o), math.cos(a), math.sin(a)
    return np.array([[0.0, -so, co * ca], [0.0, co, so * ca], [1.0, 0.0, -sa]])


def oat_rate_matrix_inverse(oat) -> np.ndarray:
    """E⁻¹(O, A), (Ȯ, Ȧ, Ṫ) = E⁻¹ ω, in closed form; shape (3, 3).

    From ω_x = −s_O Ȧ + c_O c_A Ṫ, ω_y = c_O Ȧ + s_O c_A Ṫ, ω_z = Ȯ − s_A Ṫ. Undefined at
    cos A = 0 (the caller checks).
    """
    o, a = float(oat[0]), float(oat[1])
    co, so, ca, sa = math.cos(o), math.sin(o), math.cos(a), math.sin(a)
    return np.array([[sa * co / ca, sa * so / ca, 1.0], [-so, co, 0.0], [co / ca, so / ca, 0.0]])


def oat_rate_matrix_derivative(oat, doat) -> np.ndarray:
    """Ė = Ȯ ∂E/∂O + Ȧ ∂E/∂A, shape (3, 3)."""
    o, a = float(oat[0]), float(oat[1])
    do, da = float(doat[0]), float(doat[1])
    co, so, ca, sa = math.cos(o), math.sin(o), math.cos(a), math.sin(a)
    dE_do = np.array([[0.0, -co, -so * ca], [0.0, -so, co * ca], [0.0, 0.0, 0.0]])
    dE_da = np.array([[0.0, 0.0, -co * sa], [0.0, 0.0, -so * sa], [0.0, 0.0, -ca]])
    return do * dE_do + da * dE_da


# ---------------------------------------------------------------------------------------------
# Kinematics (5.1)-(5.3) of §5.2.1 in the text's form, on the fixed-base PUMA model
# ---------------------------------------------------------------------------------------------

def virtual_joint_angles(q: np.ndarray, theta_b: float, mount_yaw_rad: float = PM.MOUNT_YAW_IN_BASE
                         ) -> np.ndarray:
    """q' = (q1 + θ_b + ψ_m, q2, ..., q6) of §5.2.1 [rad], shape (6,)."""
    qv = np.array(q, dtype=float)
    qv[0] += theta_b + mount_yaw_rad
    return qv


def mount_offset_in_world(theta_b: float, mount_xyz_in_base_m=PM.MOUNT_XYZ_IN_BASE) -> np.ndarray:
    """m = R_z(θ_b) (m_x, m_y, 0): the shoulder's horizontal offset from the base centre [m], (3,)."""
    return rot_z(theta_b) @ np.array([mount_xyz_in_base_m[0], mount_xyz_in_base_m[1], 0.0])


def unified_forward_kinematics(arm: PM.Puma560, q: np.ndarray, base_pose,
                               mount_xyz_in_base_m=PM.MOUNT_XYZ_IN_BASE,
                               mount_yaw_rad: float = PM.MOUNT_YAW_IN_BASE,
                               frame: str = 'tool') -> tuple[np.ndarray, np.ndarray]:
    """y = y_b' + y_m'(q'), (5.1)–(5.2) of §5.2.1: the tool pose in the world frame.

    Args:
        arm: the fixed-base PUMA (its ``arm_base`` is Σ_b' once q' is used).
        q: arm joint angles [rad], shape (6,).
        base_pose: (x_b [m], y_b [m], θ_b [rad]).
        mount_xyz_in_base_m: shoulder in Σ_b [m]; its z is h_b.
        mount_yaw_rad: ψ_m [rad].
        frame: the arm frame whose pose is returned.

    Returns:
        (position (3,) [m], rotation (3, 3)) in Σ.
    """
    x_b, y_b, theta_b = (float(v) for v in base_pose)
    T = arm.frame_pose(virtual_joint_angles(q, theta_b, mount_yaw_rad), frame)   # y_m'(q') - m
    y_b_prime = np.array([x_b, y_b, mount_xyz_in_base_m[2]])
    p = y_b_prime + mount_offset_in_world(theta_b, mount_xyz_in_base_m) + T.translation
    return p, T.rotation.copy()


def unified_position_jacobian(arm: PM.Puma560, q: np.ndarray, base_pose,
                              mount_xyz_in_base_m=PM.MOUNT_XYZ_IN_BASE,
                              mount_yaw_rad: float = PM.MOUNT_YAW_IN_BASE,
                              frame: str = 'tool') -> np.ndarray:
    """J_h = [J̄ | e_x, e_y, J̄_{:,1} + e_z × m], (5.3) of §5.2.1, for p = (q, x_b, y_b, θ_b).

    Returns:
        ∂y_{1:3}/∂p, shape (3, 9) [m/rad, -, m/rad].
    """
    theta_b = float(base_pose[2])
    J_bar = arm.frame_jacobian(virtual_joint_angles(q, theta_b, mount_yaw_rad), frame)[:3]
    m = mount_offset_in_world(theta_b, mount_xyz_in_base_m)
    J_h = np.zeros((3, 9))
    J_h[:, ARM] = J_bar
    J_h[0, 6] = 1.0
    J_h[1, 7] = 1.0
    J_h[:, 8] = J_bar[:, 0] + np.array([-m[1], m[0], 0.0])
    return J_h


# ---------------------------------------------------------------------------------------------
# The 9-DOF model: M, h, J_x, J̇_x ṗ
# ---------------------------------------------------------------------------------------------

def build_model(params: MobileManipulatorParams) -> pin.Model:
    """The 9-DOF Pinocchio model: planar joints base_x, base_y, base_yaw carrying the PUMA.

    The base body is a point mass on the vertical axis through the base centre with yaw inertia
    ``base_yaw_inertia_kgm2`` (its height does no work in planar motion). The arm is
    :func:`mm_common.puma560.build_model`, appended at the mount. Pinocchio's q and v order is
    (x_b, y_b, θ_b, q1..q6); :class:`MobileManipulator` reorders to the text's p.
    """
    base = pin.Model()
    base.name = 'mobile_base'
    jx = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), 'base_x')
    jy = base.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), 'base_y')
    jt = base.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), 'base_yaw')
    Izz = params.base_yaw_inertia_kgm2
    base.appendBodyToJoint(jt, pin.Inertia(params.base_mass_kg, np.zeros(3),
                                           np.diag([0.5 * Izz, 0.5 * Izz, Izz])), pin.SE3.Identity())
    fb = base.addFrame(pin.Frame('base_link', jt, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    arm = PM.build_model(params.tool_offset_m, params.with_armature, params.payload_mass_kg,
                         params.payload_com_m)
    mount = pin.SE3(rot_z(params.mount_yaw_in_base_rad), np.array(params.mount_xyz_in_base_m))
    model = pin.appendModel(base, arm, fb, mount)
    model.name = 'mobile_manipulator'
    armature = np.zeros(9)
    if params.with_armature:
        armature[3:] = P.armature()
    model.armature = armature
    model.gravity = arm.gravity
    return model


@dataclasses.dataclass(frozen=True)
class UnifiedState:
    """One pass of the unified model at (p, ṗ); arrays are read-only.

    Attributes:
        x: output (p_x, p_y, p_z, O, A, T, x_b, y_b, θ_b) [m, rad], shape (9,).
        dx: ẋ = J_x ṗ, shape (9,).
        J_x: ∂ẋ/∂ṗ, shape (9, 9).
        dJx_dp: J̇_x ṗ (ẍ at p̈ = 0), shape (9,).
        M: inertia matrix in p order [kg, kg m, kg m^2], shape (9, 9).
        h: Coriolis, centrifugal and gravity terms in p order [N m; N; N m], shape (9,).
        tool_position: tool point in Σ [m], shape (3,).
        tool_rotation: tool orientation in Σ, shape (3, 3).
        gammas: (γ_b, γ_i, γ_w) of (5.5) of §5.3.2 at q, shape (3,).
    """

    x: np.ndarray
    dx: np.ndarray
    J_x: np.ndarray
    dJx_dp: np.ndarray
    M: np.ndarray
    h: np.ndarray
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    gammas: np.ndarray


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class MobileManipulator:
    """The 9-DOF model with its data, one Pinocchio pass per tick (not thread-safe).

    Args:
        params: the model's parameters.
    """

    def __init__(self, params: MobileManipulatorParams):
        self.params = params
        self.model = build_model(params)
        self.data = self.model.createData()
        self.tool_id = self.model.getFrameId('tool')

    @staticmethod
    def to_pinocchio(p: np.ndarray) -> np.ndarray:
        """p = (q, x_b, y_b, θ_b) -> Pinocchio's (x_b, y_b, θ_b, q), shape (9,)."""
        return np.asarray(p, dtype=float)[_V_FROM_P]

    @staticmethod
    def from_pinocchio(v: np.ndarray) -> np.ndarray:
        """Pinocchio's (x_b, y_b, θ_b, q) -> p = (q, x_b, y_b, θ_b), shape (9,)."""
        return np.asarray(v, dtype=float)[_P_FROM_V]

    def state(self, p: np.ndarray, dp: np.ndarray) -> UnifiedState:
        """x, ẋ, J_x, J̇_x ṗ, M and h at (p, ṗ), p = (q1..q6 [rad], x_b, y_b [m], θ_b [rad]).

        Args:
            p: joint variables of the mobile manipulator (§5.1), shape (9,).
            dp: their rates, shape (9,).
        """
        model, data = self.model, self.data
        qv, vv = self.to_pinocchio(p), self.to_pinocchio(dp)
        pin.computeJointJacobians(model, data, qv)
        pin.forwardKinematics(model, data, qv, vv, np.zeros(9))
        pin.updateFramePlacements(model, data)
        J6 = pin.getFrameJacobian(model, data, self.tool_id, _LWA)[:, _P_FROM_V]     # (6, 9)
        acc = pin.getFrameClassicalAcceleration(model, data, self.tool_id, _LWA)     # q̈ = 0
        M = pin.crba(model, data, qv)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, qv, vv)
        oMf = data.oMf[self.tool_id]
        R = oMf.rotation
        oat = oat_from_matrix(R)
        E = oat_rate_matrix(oat)
        J_x = np.zeros((9, 9))
        J_x[:3] = J6[:3]
        J_x[3:6] = np.linalg.solve(E, J6[3:])
        J_x[6:, BASE] = np.eye(3)
        dp = np.asarray(dp, dtype=float)
        doat = J_x[3:6] @ dp
        dJ = np.zeros(9)
        dJ[:3] = acc.linear
        dJ[3:6] = np.linalg.solve(E, acc.angular - oat_rate_matrix_derivative(oat, doat) @ doat)
        return UnifiedState(
            x=_frozen(np.concatenate([oMf.translation, oat, np.asarray(p, float)[BASE]])),
            dx=_frozen(J_x @ dp), J_x=_frozen(J_x), dJx_dp=_frozen(dJ),
            M=_frozen(M[np.ix_(_P_FROM_V, _P_FROM_V)]), h=_frozen(h[_P_FROM_V]),
            tool_position=_frozen(oMf.translation), tool_rotation=_frozen(R),
            gammas=_frozen(PM.singular_conditions(np.asarray(p, float)[ARM])))

    def linearising_torque(self, st: UnifiedState, u: np.ndarray) -> np.ndarray:
        """τ = M J_x⁻¹ (u − J̇_x ṗ) + h, (5.1) of §5.3.1, for the state ``st``; see
        :func:`linearising_torque`."""
        return linearising_torque(st.M, st.J_x, st.dJx_dp, st.h, u,
                                  self.params.max_condition_number)

    def inverse_dynamics(self, p: np.ndarray, dp: np.ndarray, ddp: np.ndarray) -> np.ndarray:
        """M(p) p̈ + h(p, ṗ) by one recursive Newton–Euler pass, in p order (9,).

        The same τ as ``st.M @ ddp + st.h`` of :meth:`state` without forming M and h
        (τ_1 (6,) [N m], then f_x, f_y [N] in Σ and τ_θ [N m]).
        """
        v = pin.rnea(self.model, self.data, np.asarray(p, float)[_V_FROM_P],
                     np.asarray(dp, float)[_V_FROM_P], np.asarray(ddp, float)[_V_FROM_P])
        return v[_P_FROM_V]

    def linearising_torque_from_rows(self, rows: 'TaskRows', q: np.ndarray, dq: np.ndarray,
                                     base_pose, base_twist, u: np.ndarray
                                     ) -> tuple[np.ndarray, np.ndarray]:
        """τ = M J_x⁻¹ (u − J̇_x ṗ) + h, (5.1) of §5.3.1, from :func:`task_rows_from_arm`.

        J_x's base rows are [0 I_3] and their J̇_x ṗ is 0, so p̈_b = u_b and the arm rows solve
        the 6 × 6 block: p̈_arm = J_A⁻¹ (u_task − J̇ṗ_task − J_B u_b) (J_A, J_B the arm and base
        columns of the task rows). M p̈ + h is then one Newton–Euler pass
        (:meth:`inverse_dynamics`); the result equals :meth:`linearising_torque` of
        :meth:`state` (tests/mm_common/test_mobile_manipulator.py).

        Returns:
            (τ (9,) in p order, p̈ (9,)).

        Raises:
            UnifiedModelSingular: |cos A| < 1 / ``max_condition_number`` (the angles' rate
                matrix E is singular) or the arm block has no finite solution (arm singular).
                The caller applies this only in Ω0, where |det J_A| = a2 |γ_b γ_i γ_w| / |cos A|
                is bounded away from 0 by the β thresholds.
        """
        ddp = rows.joint_accelerations(u, 1.0 / self.params.max_condition_number)
        pv = np.concatenate([np.asarray(base_pose, float), q])
        vv = np.concatenate([np.asarray(base_twist, float), dq])
        av = np.concatenate([ddp[BASE], ddp[ARM]])
        tau = pin.rnea(self.model, self.data, pv, vv, av)
        return tau[_P_FROM_V], ddp


def linearising_torque(M: np.ndarray, J_x: np.ndarray, dJx_dp: np.ndarray, h: np.ndarray,
                       u: np.ndarray, max_condition_number: float = 1e8) -> np.ndarray:
    """τ = M J_x⁻¹ (u − J̇_x ṗ) + h, (5.1) of §5.3.1, so that ẍ = u ((5.2)–(5.3) of §5.3.1).

    Args:
        M: (9, 9) inertia matrix in p order; J_x: (9, 9); dJx_dp: J̇_x ṗ (9,); h: (9,).
        u: the linear control ẍ wanted, (9,) [m/s^2, rad/s^2].
        max_condition_number: above it J_x counts as singular.

    Returns:
        τ = (τ_1 (6,) [N m], f_x, f_y [N] in Σ, τ_θ [N m]), shape (9,).

    Raises:
        UnifiedModelSingular: J_x is singular (arm singular or cos A = 0).
    """
    cond = np.linalg.cond(J_x)
    if not cond < max_condition_number:
        raise UnifiedModelSingular(f'J_x condition number {cond:.3g} >= {max_condition_number:.3g}: '
                                   'the arm is singular or cos A = 0')
    ddp = np.linalg.solve(J_x, np.asarray(u, dtype=float) - dJx_dp)
    return M @ ddp + h


def tracking_error(x_d: np.ndarray, x: np.ndarray) -> np.ndarray:
    """x_d − x with the angle rows (O, A, T, θ_b) wrapped to [−π, π), shape (9,)."""
    e = np.asarray(x_d, dtype=float) - np.asarray(x, dtype=float)
    for i in ANGLE_ROWS:
        e[i] = wrap_angle(e[i])
    return e


def tracking_law(x_d: np.ndarray, dx_d: np.ndarray, ddx_d: np.ndarray, x: np.ndarray,
                 dx: np.ndarray, kp: np.ndarray, kv: np.ndarray) -> np.ndarray:
    """u = ẍ_d + K_v (ẋ_d − ẋ) + K_p (x_d − x), (5.4) of §5.3.1.

    Args:
        x_d, dx_d, ddx_d: desired x, ẋ, ẍ, each (9,).
        x, dx: measured x, ẋ, each (9,).
        kp [1/s^2], kv [1/s]: diagonal gains, each (9,) (K_p, K_v > 0 make ë + K_v ė + K_p e = 0
            stable, the closed loop with (5.1) of §5.3.1).

    Returns:
        u, shape (9,).
    """
    return (np.asarray(ddx_d, float) + np.asarray(kv, float) * (np.asarray(dx_d, float) - dx)
            + np.asarray(kp, float) * tracking_error(x_d, x))


# ---------------------------------------------------------------------------------------------
# The task rows of x from the fixed-base arm's kinematics (one arm pass serves both laws)
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TaskRows:
    """The six task rows of x, ẋ, J_x and J̇_x ṗ (the base rows are x_b, ṗ_b, [0 I_3], 0).

    Attributes:
        x (6,): (p_x, p_y, p_z, O, A, T) [m, rad]; dx (6,): their rates.
        J (6, 9): ∂(task rows)/∂p, p = (q1..q6, x_b, y_b, θ_b); dJdp (6,): J̇_x ṗ task rows.
        tool_position (3,) [m], tool_rotation (3, 3): in Σ; cos_a: cos A (det E = −cos A).
    """

    x: np.ndarray
    dx: np.ndarray
    J: np.ndarray
    dJdp: np.ndarray
    tool_position: np.ndarray
    tool_rotation: np.ndarray
    cos_a: float

    def joint_accelerations(self, u: np.ndarray, min_cos_a: float = 1e-8) -> np.ndarray:
        """p̈ = J_x⁻¹ (u − J̇_x ṗ) (9,) for u (9,); see
        :meth:`MobileManipulator.linearising_torque_from_rows`."""
        return self.solve(np.asarray(u, float)[:6] - self.dJdp, np.asarray(u, float)[6:],
                          min_cos_a)

    def solve(self, task: np.ndarray, base: np.ndarray, min_cos_a: float = 1e-8) -> np.ndarray:
        """ṗ (or p̈) with task rows J ṗ = ``task`` and base rows ṗ_b = ``base``.

        ``task`` (6,) and ``base`` (3,) give (9,); (6, k) and (3, k) give (9, k) from one
        factorisation.

        Raises:
            UnifiedModelSingular: |cos A| < ``min_cos_a`` or no finite solution.
        """
        if not abs(self.cos_a) >= min_cos_a:
            raise UnifiedModelSingular(f'cos A = {self.cos_a:.3g}: the O, A, T rates are singular')
        base = np.asarray(base, float)
        rhs = np.asarray(task, float) - self.J[:, BASE] @ base
        arm = eigenpy.PartialPivLU(self.J[:, ARM]).solve(rhs)
        if not math.isfinite(float(arm.sum())):
            raise UnifiedModelSingular('the arm block of J_x is singular')
        return np.concatenate([arm, base])


def task_rows_from_arm(p_arm: np.ndarray, R_arm: np.ndarray, J_arm: np.ndarray,
                       dJdq_arm: np.ndarray, twist_arm: np.ndarray, base_pose, base_twist,
                       mount_xyz_in_base_m=PM.MOUNT_XYZ_IN_BASE,
                       mount_yaw_rad: float = PM.MOUNT_YAW_IN_BASE) -> TaskRows:
    """The task rows of the unified model from one pass of the fixed-base arm.

    With the arm's tool pose (p, R) in ``arm_base``, its Jacobian J (6, 6) and classical
    acceleration J̇q̇ (6,) (both LOCAL_WORLD_ALIGNED in ``arm_base``) and twist J q̇ (6,), and the
    base pose (x_b, y_b, θ_b) and world twist (ẋ_b, ẏ_b, ω) (ω along z), with
    R_ab = R_z(θ_b + ψ_m), o_ab = (x_b, y_b, 0) + R_z(θ_b) mount and r = p_w − (x_b, y_b, ·):

        p_w = o_ab + R_ab p                                          (5.1)–(5.2) of §5.2.1
        v_w = (ẋ_b, ẏ_b, 0) + ω e_z × r + R_ab v,   ω_w = ω e_z + R_ab ω_arm
        a_w = R_ab a + 2 ω e_z × R_ab v + ω e_z × (ω e_z × r),   α_w = R_ab α + ω e_z × R_ab ω_arm

    (a_w, α_w: the tool's classical acceleration at p̈ = 0). The arm columns of J_x are R_ab J,
    the base columns (e_x, 0), (e_y, 0), (e_z × r, e_z): J_h of (5.3) of §5.2.1 for the position
    rows, E⁻¹ applied to the angular rows (docs/mm_coordinator.md#oat). Equal to the 9-DOF
    model's :meth:`MobileManipulator.state` (tests/mm_common/test_mobile_manipulator.py).
    """
    # (scalar arithmetic on floats: numpy's per-call cost dominates on 3-vectors)
    x_b, y_b, th = float(base_pose[0]), float(base_pose[1]), float(base_pose[2])
    vx, vy, w = float(base_twist[0]), float(base_twist[1]), float(base_twist[2])
    c, s = math.cos(th), math.sin(th)
    mx, my, mz = mount_xyz_in_base_m
    ca_, sa_ = math.cos(th + mount_yaw_rad), math.sin(th + mount_yaw_rad)
    R_ab = np.array([[ca_, -sa_, 0.0], [sa_, ca_, 0.0], [0.0, 0.0, 1.0]])
    # one product rotates p, v, ω, a, α of the arm into Σ (rows)
    (px, py, pz), (v0, v1, v2), (w0, w1, w2), (a0, a1, a2), (l0, l1, l2) = (
        np.concatenate([p_arm, twist_arm, dJdq_arm]).reshape(5, 3) @ R_ab.T).tolist()
    px += x_b + c * mx - s * my
    py += y_b + s * mx + c * my
    pz += mz
    rx, ry = px - x_b, py - y_b
    R = R_ab @ R_arm
    J = np.zeros((6, 9))
    J[:, ARM] = (R_ab @ J_arm.reshape(2, 3, 6)).reshape(6, 6)
    J[0, 6] = J[1, 7] = J[5, 8] = 1.0
    J[0, 8], J[1, 8] = -ry, rx
    vw = (v0 + vx - w * ry, v1 + vy + w * rx, v2)
    om = (w0, w1, w2 + w)
    aw = (a0 - w * w * rx - 2.0 * w * v1, a1 - w * w * ry + 2.0 * w * v0, a2)
    al = (l0 - w * w1, l1 + w * w0, l2)
    (r00, r01, _), (r10, r11, _), (r20, r21, r22) = R.tolist()
    o, a = math.atan2(r10, r00), math.atan2(-r20, math.hypot(r00, r10))
    t_ = math.atan2(r21, r22)
    co, so, ca, sa = math.cos(o), math.sin(o), math.cos(a), math.sin(a)
    if abs(ca) > 0.0:
        E_inv = np.array([[sa * co / ca, sa * so / ca, 1.0], [-so, co, 0.0],
                          [co / ca, so / ca, 0.0]])
    else:
        E_inv = np.full((3, 3), math.nan)
    J[3:] = E_inv @ J[3:]
    (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = E_inv.tolist()
    do = e00 * om[0] + e01 * om[1] + e02 * om[2]
    da = e10 * om[0] + e11 * om[1] + e12 * om[2]
    dt = e20 * om[0] + e21 * om[1] + e22 * om[2]
    # α − Ė (Ȯ, Ȧ, Ṫ), Ė = Ȯ ∂E/∂O + Ȧ ∂E/∂A (oat_rate_matrix_derivative)
    b0 = al[0] - (do * (-co * da - so * ca * dt) - da * co * sa * dt)
    b1 = al[1] - (do * (-so * da + co * ca * dt) - da * so * sa * dt)
    b2 = al[2] + da * ca * dt
    p = np.array([px, py, pz])
    return TaskRows(
        x=np.array([px, py, pz, o, a, t_]), dx=np.array([*vw, do, da, dt]), J=J,
        dJdp=np.array([*aw, e00 * b0 + e01 * b1 + e02 * b2, e10 * b0 + e11 * b1 + e12 * b2,
                       e20 * b0 + e21 * b1 + e22 * b2]),
        tool_position=p, tool_rotation=R, cos_a=ca)
