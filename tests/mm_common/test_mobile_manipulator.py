"""Unified model of Ch. 5: kinematics (5.1)–(5.3), J_x, M and h, and the linearisation ẍ = u."""
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from mm_common import puma560 as PM
from mm_common import puma560_params as P
from mm_common.errors import InvalidParameter
from mm_common.mobile_manipulator import (MobileManipulator, MobileManipulatorParams,
                                          UnifiedModelSingular, linearising_torque,
                                          matrix_from_oat, oat_from_matrix, oat_rate_matrix,
                                          tracking_error, tracking_law, unified_forward_kinematics,
                                          unified_position_jacobian, virtual_joint_angles)
from mm_sim_bridge.model import ARM_JOINTS, BASE_JOINTS, LINK3_IYY_USED, SceneParams, build_model

SCENE = SceneParams()


def _params(**kw) -> MobileManipulatorParams:
    """The unified model with the simulator's base mass and yaw inertia."""
    return MobileManipulatorParams(SCENE.base_mass_kg, SCENE.base_yaw_inertia, **kw)


def _random_p(rng):
    """A random p = (q, x_b, y_b, θ_b) inside the joint limits, away from cos A = 0."""
    lo, hi = P.joint_limits()
    while True:
        q = rng.uniform(0.8 * lo, 0.8 * hi)
        p = np.concatenate([q, rng.uniform(-2.0, 2.0, 2), [rng.uniform(-math.pi, math.pi)]])
        arm = PM.Puma560.create()
        _, R = unified_forward_kinematics(arm, q, p[6:])
        if abs(math.cos(oat_from_matrix(R)[1])) > 0.2 and min(abs(PM.singular_conditions(q))) > 0.05:
            return p


def _sim(friction_scale=0.0, tool_masses=False):
    """The simulator's scene (no cart), joint friction and damping off, optionally the tool masses."""
    kw = {} if tool_masses else dict(ft_mass_kg=0.0, gripper_mass_kg=0.0)
    m = build_model(SceneParams(cart_enabled=False, friction_scale=friction_scale, **kw))
    d = mujoco.MjData(m)
    dofs = np.array([m.joint(n).dofadr[0] for n in ARM_JOINTS + BASE_JOINTS])      # p order
    qadr = np.array([m.joint(n).qposadr[0] for n in ARM_JOINTS + BASE_JOINTS])
    return m, d, dofs, qadr


def _model_matching_sim(mm: MobileManipulator) -> MobileManipulator:
    """The unified model with link 3's Iyy as the simulator must use it (docs/errata.md#puma-inertia)."""
    L = P.LINKS[2]
    T = P.dh_transform(0.0, L['d'], L['a'], L['alpha'])
    inertia = pin.Inertia(L['mass'], np.array(L['com']),
                          np.diag([L['inertia'][0], LINK3_IYY_USED, L['inertia'][2]]))
    j3 = mm.model.getJointId('joint3')
    mm.model.inertias[j3] = pin.SE3(T[:3, :3], T[:3, 3]).act(inertia)
    mm.data = mm.model.createData()
    return mm


def _set(m, d, qadr, dofs, p, dp):
    d.qpos[qadr] = p
    d.qvel[dofs] = dp
    mujoco.mj_forward(m, d)


def test_params_are_validated():
    """Non-positive base mass or inertia, a bad mount or payload raise InvalidParameter."""
    with pytest.raises(InvalidParameter):
        MobileManipulatorParams(0.0, 1.0)
    with pytest.raises(InvalidParameter):
        MobileManipulatorParams(100.0, -1.0)
    with pytest.raises(InvalidParameter):
        _params(mount_xyz_in_base_m=(0.1, 0.0))
    with pytest.raises(InvalidParameter):
        _params(payload_mass_kg=-0.1)
    assert _params().h_b == PM.MOUNT_XYZ_IN_BASE[2] == 1.05


def test_oat_round_trip_and_rate_matrix():
    """R(O, A, T) inverts oat_from_matrix; ω = E (Ȯ, Ȧ, Ṫ) by finite differences; det E = −cos A."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        oat = np.array([rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)])
        np.testing.assert_allclose(oat_from_matrix(matrix_from_oat(oat)), oat, atol=1e-12)
        doat = rng.normal(size=3)
        eps = 1e-6
        dR = (matrix_from_oat(oat + eps * doat) - matrix_from_oat(oat - eps * doat)) / (2 * eps)
        W = dR @ matrix_from_oat(oat).T
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(oat_rate_matrix(oat) @ doat, omega, atol=1e-8)
        assert np.linalg.det(oat_rate_matrix(oat)) == pytest.approx(-math.cos(oat[1]))
    assert oat_from_matrix(np.diag([1.0, -1.0, -1.0]))[1] == 0.0     # tool down: A = 0


def test_virtual_frame_kinematics_is_the_arm_at_q_prime():
    """y = y_b' + y_m'(q') (5.1)–(5.2): with no horizontal mount offset, h(q') is the tool in Σ_b'."""
    arm = PM.Puma560.create()
    q = np.array([0.3, 0.6, -0.9, 0.4, 0.7, -0.2])
    base = (1.5, -0.4, 0.8)
    p, R = unified_forward_kinematics(arm, q, base, mount_xyz_in_base_m=(0.0, 0.0, 1.05))
    T = arm.frame_pose(virtual_joint_angles(q, base[2]), 'tool')
    np.testing.assert_allclose(p, np.array([1.5, -0.4, 1.05]) + T.translation, atol=1e-12)
    np.testing.assert_allclose(R, T.rotation, atol=1e-12)


def test_unified_fk_matches_the_simulator_with_a_moved_base():
    """The unified FK and the 9-DOF model put the tool where MuJoCo's 'tool' site is, base moved."""
    m, d, dofs, qadr = _sim(tool_masses=True)
    mm = MobileManipulator(_params())
    arm = PM.Puma560.create()
    sid = m.site('tool').id
    rng = np.random.default_rng(1)
    for _ in range(10):
        p = _random_p(rng)
        _set(m, d, qadr, dofs, p, np.zeros(9))
        pos, R = unified_forward_kinematics(arm, p[:6], p[6:])
        np.testing.assert_allclose(pos, d.site_xpos[sid], atol=1e-12)
        np.testing.assert_allclose(R, d.site_xmat[sid].reshape(3, 3), atol=1e-12)
        st = mm.state(p, np.zeros(9))
        np.testing.assert_allclose(st.tool_position, d.site_xpos[sid], atol=1e-12)


def test_jh_matches_finite_differences_and_the_9dof_jacobian():
    """J_h of (5.3) equals ∂y/∂p by central differences and the 9-DOF model's position rows."""
    arm = PM.Puma560.create()
    mm = MobileManipulator(_params())
    rng = np.random.default_rng(2)
    eps = 1e-6
    for _ in range(10):
        p = _random_p(rng)
        J_h = unified_position_jacobian(arm, p[:6], p[6:])
        fd = np.column_stack([
            (unified_forward_kinematics(arm, (p + eps * e)[:6], (p + eps * e)[6:])[0]
             - unified_forward_kinematics(arm, (p - eps * e)[:6], (p - eps * e)[6:])[0]) / (2 * eps)
            for e in np.eye(9)])
        np.testing.assert_allclose(J_h, fd, atol=1e-8)
        np.testing.assert_allclose(J_h, mm.state(p, np.zeros(9)).J_x[:3], atol=1e-12)
        # With the mount on the base centre, the θ_b column is J̄_{:,1} as the text's form has it.
        J0 = unified_position_jacobian(arm, p[:6], p[6:], mount_xyz_in_base_m=(0.0, 0.0, 1.05))
        np.testing.assert_allclose(J0[:, 8], J0[:, 0], atol=1e-15)


def test_jx_and_djx_dp_match_finite_differences():
    """J_x = ∂x/∂p and J̇_x ṗ = d/dt(J_x ṗ) along p + ṗ t, by central differences."""
    mm = MobileManipulator(_params())
    rng = np.random.default_rng(3)
    eps = 1e-6
    for _ in range(10):
        p, dp = _random_p(rng), rng.normal(size=9) * 0.6
        st = mm.state(p, dp)
        fd = np.column_stack([tracking_error(mm.state(p + eps * e, dp).x, mm.state(p - eps * e, dp).x)
                              / (2 * eps) for e in np.eye(9)])
        np.testing.assert_allclose(st.J_x, fd, atol=1e-7)
        ddx = (mm.state(p + eps * dp, dp).dx - mm.state(p - eps * dp, dp).dx) / (2 * eps)
        np.testing.assert_allclose(st.dJx_dp, ddx, atol=1e-6)


def test_mass_matrix_matches_mujoco():
    """M(p) from Pinocchio equals mj_fullM in p order (link 3 as the simulator models it); with
    the table's link 3 the difference stays within its 0.0075 kg m^2 correction."""
    m, d, dofs, qadr = _sim()
    mm_sim = _model_matching_sim(MobileManipulator(_params()))
    mm_table = MobileManipulator(_params())
    rng = np.random.default_rng(4)
    Mf = np.zeros((m.nv, m.nv))
    for _ in range(10):
        p = _random_p(rng)
        _set(m, d, qadr, dofs, p, np.zeros(9))
        mujoco.mj_fullM(m, d, Mf)
        M_mj = Mf[np.ix_(dofs, dofs)]
        # 1 g on link 1 (docs/errata.md#puma-inertia) and the 1 mg tool placeholders.
        np.testing.assert_allclose(mm_sim.state(p, np.zeros(9)).M, M_mj, atol=3e-3, rtol=0)
        np.testing.assert_allclose(mm_sim.state(p, np.zeros(9)).M[:6, :6], M_mj[:6, :6],
                                   atol=1e-5)
        assert np.abs(mm_table.state(p, np.zeros(9)).M - M_mj).max() <= 0.0075 + 3e-3


def test_bias_matches_mujoco():
    """h(p, ṗ) equals MuJoCo's qfrc_bias (Coriolis, centrifugal, gravity) in p order."""
    m, d, dofs, qadr = _sim()
    mm = _model_matching_sim(MobileManipulator(_params()))
    rng = np.random.default_rng(5)
    for _ in range(10):
        p, dp = _random_p(rng), rng.normal(size=9) * 0.5
        _set(m, d, qadr, dofs, p, dp)
        np.testing.assert_allclose(mm.state(p, dp).h, d.qfrc_bias[dofs], atol=5e-3, rtol=1e-4)


def test_linearising_torque_gives_xddot_equal_u_in_mujoco():
    """(5.1) of §5.3.1 applied in MuJoCo's forward dynamics gives ẍ = J_x p̈ + J̇_x ṗ = u.

    Joint damping and friction are off (friction_scale = 0), so MuJoCo's p̈ = M⁻¹(τ − h). With
    link 3 as the simulator models it, what is left are link 1's 1 g placeholder and the 1 mg tool
    placeholders: |ẍ − u| <= 2e-4 (measured at most 6e-5) [m/s^2, rad/s^2] for |u| up to about 4.
    With the table's link 3 (the controller's model) the 0.0075 kg m^2 difference shows, mostly
    in the A, T rows: measured at most 0.22, bounded here by 0.3.
    """
    m, d, dofs, qadr = _sim()
    mm = _model_matching_sim(MobileManipulator(_params()))
    mm_table = MobileManipulator(_params())
    rng = np.random.default_rng(6)
    worst_table = 0.0
    for _ in range(10):
        p, dp = _random_p(rng), rng.normal(size=9) * 0.5
        u = rng.normal(size=9) * np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 0.5, 0.5, 1.0])
        for model, check in ((mm, True), (mm_table, False)):
            st = model.state(p, dp)
            tau = model.linearising_torque(st, u)
            _set(m, d, qadr, dofs, p, dp)
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[dofs] = tau
            mujoco.mj_forward(m, d)
            xdd = st.J_x @ d.qacc[dofs] + st.dJx_dp
            if check:
                np.testing.assert_allclose(xdd, u, atol=2e-4, rtol=0)
            else:
                worst_table = max(worst_table, np.abs(xdd - u).max())
    assert 1e-3 < worst_table < 0.3


def test_tracking_law_and_singular_map():
    """(5.4) of §5.3.1 with wrapped angle errors; a singular J_x raises UnifiedModelSingular."""
    x = np.zeros(9)
    x[3] = math.pi - 0.1
    x_d = np.zeros(9)
    x_d[3] = -math.pi + 0.1
    x_d[0] = 0.2
    u = tracking_law(x_d, np.zeros(9), np.ones(9), x, np.full(9, 0.5), np.full(9, 10.0), np.full(9, 2.0))
    assert u[0] == pytest.approx(1.0 + 2.0 * (0.0 - 0.5) + 10.0 * 0.2)
    assert u[3] == pytest.approx(1.0 - 1.0 + 10.0 * 0.2)           # wrapped: +0.2, not −2π + 0.2
    with pytest.raises(UnifiedModelSingular):
        linearising_torque(np.eye(9), np.diag([1.0] * 8 + [0.0]), np.zeros(9), np.zeros(9), np.ones(9))
    mm = MobileManipulator(_params())
    p = np.concatenate([P.QR, [0.0, 0.0, 0.0]])                     # straight up: γ_b = 0 ... singular
    with pytest.raises(UnifiedModelSingular):
        mm.linearising_torque(mm.state(p, np.zeros(9)), np.zeros(9))


def test_task_rows_from_the_arm_pass_equal_the_9dof_state():
    """The task rows built from the fixed-base arm's pass (task_rows_from_arm) equal the 9-DOF
    model's x, ẋ, J_x and J̇_x ṗ, and the torque of linearising_torque_from_rows (block solve,
    one Newton–Euler pass) equals M J_x⁻¹(u − J̇_x ṗ) + h, to 1e-9, with a moving base."""
    from mm_arm_ctrl.arm_state import ArmKinematics
    from mm_common.mobile_manipulator import oat_rate_matrix_inverse, task_rows_from_arm
    mm = MobileManipulator(_params(payload_mass_kg=0.3, payload_com_m=0.082))
    kin = ArmKinematics(PM.DEFAULT_TOOL_OFFSET_M, True, 0.3, 0.082)
    rng = np.random.default_rng(11)
    for _ in range(20):
        p, dp = _random_p(rng), rng.normal(size=9)
        u = rng.normal(size=9)
        st = mm.state(p, dp)
        k = kin.compute(p[:6], dp[:6])
        rows = task_rows_from_arm(k.p, k.R, k.J, k.dJdq, k.twist, p[6:], dp[6:])
        np.testing.assert_allclose(rows.x, st.x[:6], atol=1e-12)
        np.testing.assert_allclose(rows.dx, st.dx[:6], atol=1e-12)
        np.testing.assert_allclose(rows.J, st.J_x[:6], atol=1e-12)
        np.testing.assert_allclose(rows.dJdp, st.dJx_dp[:6], atol=1e-11)
        np.testing.assert_allclose(rows.tool_position, st.tool_position, atol=1e-12)
        tau, ddp = mm.linearising_torque_from_rows(rows, p[:6], dp[:6], p[6:], dp[6:], u)
        np.testing.assert_allclose(tau, mm.linearising_torque(st, u), atol=1e-9)
        np.testing.assert_allclose(st.J_x @ ddp + st.dJx_dp, u, atol=1e-9)
        np.testing.assert_allclose(mm.inverse_dynamics(p, dp, ddp), st.M @ ddp + st.h, atol=1e-9)
        oat = oat_from_matrix(st.tool_rotation)
        np.testing.assert_allclose(oat_rate_matrix_inverse(oat) @ oat_rate_matrix(oat),
                                   np.eye(3), atol=1e-12)


def test_task_rows_singular_at_cos_a_zero():
    """A tool x axis vertical (cos A = 0) makes the task rows' solve raise UnifiedModelSingular."""
    from mm_common.mobile_manipulator import TaskRows
    rows = TaskRows(np.zeros(6), np.zeros(6), np.hstack([np.eye(6), np.zeros((6, 3))]), np.zeros(6),
                    np.zeros(3), np.eye(3), 0.0)
    with pytest.raises(UnifiedModelSingular):
        rows.joint_accelerations(np.zeros(9))
    rows = TaskRows(np.zeros(6), np.zeros(6), np.zeros((6, 9)), np.zeros(6), np.zeros(3),
                    np.eye(3), 1.0)
    with pytest.raises(UnifiedModelSingular):
        rows.joint_accelerations(np.ones(9))
