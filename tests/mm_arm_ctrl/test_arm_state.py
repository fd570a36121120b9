"""ArmKinematics: J = [I −[r]×; 0 I] J_w ((4.2) of §4.2.1), J̇q̇ and J_w against finite differences."""
import numpy as np
import pinocchio as pin

from mm_arm_ctrl.arm_state import ArmKinematics, lever_transform_inverse, rotation_error, skew

Q = np.array([0.3, -0.4, -2.0, 0.7, 1.1, -0.5])
DQ = np.array([0.2, -0.3, 0.4, 0.5, -0.2, 0.3])


def test_tool_jacobian_factorisation():
    """J_tool = T J_w with T = [I −[r]×; 0 I], r = p_tool − p_wc; lever_transform_inverse is T⁻¹."""
    kin = ArmKinematics()
    k = kin.compute(Q, DQ)
    T_inv = lever_transform_inverse(k.p - k.p_wc)
    np.testing.assert_allclose(np.linalg.inv(T_inv) @ k.J_w, k.J, atol=1e-12)
    np.testing.assert_allclose(k.J_w[:3, 3:], 0.0, atol=1e-12)     # J_w is block triangular


def test_jw_linear_rows_by_finite_differences():
    """J11, J21 of J_w = ∂p_wc/∂q and the end-effector angular rows."""
    kin = ArmKinematics()
    k = kin.compute(Q, np.zeros(6))
    eps = 1e-7
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        kp = kin.compute(Q + dq, np.zeros(6))
        km = kin.compute(Q - dq, np.zeros(6))
        np.testing.assert_allclose(k.J_w[:3, i], (kp.p_wc - km.p_wc) / (2 * eps), atol=1e-6)
        np.testing.assert_allclose(k.J_w[3:, i], pin.log3(kp.R @ km.R.T) / (2 * eps), atol=1e-6)


def test_djdq_by_finite_differences():
    """J̇q̇ = d/dt (J(q(t))) q̇ at q̈ = 0, central differences along q + t q̇."""
    kin = ArmKinematics()
    k = kin.compute(Q, DQ)
    h = 1e-6
    Jp = kin.compute(Q + h * DQ, DQ).J.copy()
    Jm = kin.compute(Q - h * DQ, DQ).J.copy()
    np.testing.assert_allclose(k.dJdq, (Jp - Jm) @ DQ / (2 * h), atol=1e-5)


def test_rotation_error_and_skew():
    """log(R_d Rᵀ) is the rotation vector taking R to R_d; [v]× w = v × w."""
    R = pin.exp3(np.array([0.1, 0.2, -0.3]))
    w = np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(rotation_error(pin.exp3(w) @ R, R), w, atol=1e-12)
    v, u = np.array([1.0, 2, 3]), np.array([-1.0, 0.5, 2])
    np.testing.assert_allclose(skew(v) @ u, np.cross(v, u))
