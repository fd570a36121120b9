"""The MJCF model against the Pinocchio model of the same PUMA 560 parameters."""
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from mm_common import puma560 as PM
from mm_common import puma560_params as P
from mm_common.puma560 import Puma560
from mm_sim_bridge.model import LINK3_IYY_USED, SceneParams, build_mjcf, build_model

MOUNT = np.array(PM.MOUNT_XYZ_IN_BASE)


def _arm_only():
    """Fixed base, no cart, massless tool: the arm exactly as the parameter table gives it."""
    m = build_model(SceneParams(fixed_base=True, cart_enabled=False, ft_mass_kg=0.0,
                                gripper_mass_kg=0.0))
    return m, mujoco.MjData(m)


def _pinocchio_with_model_link3():
    """mm_common's Pinocchio model with link 3's Iyy as the MJCF must use it (triangle inequality)."""
    robot = Puma560.create()
    L = P.LINKS[2]
    T = P.dh_transform(0.0, L['d'], L['a'], L['alpha'])
    inertia = pin.Inertia(L['mass'], np.array(L['com']),
                          np.diag([L['inertia'][0], LINK3_IYY_USED, L['inertia'][2]]))
    robot.model.inertias[3] = pin.SE3(T[:3, :3], T[:3, 3]).act(inertia)
    robot.data = robot.model.createData()
    return robot


def _random_q(rng):
    lo, hi = P.joint_limits()
    return rng.uniform(lo, hi)


def test_mass_matrix_matches_pinocchio_at_random_configurations():
    """MuJoCo's arm mass matrix (armature included) equals Pinocchio's for the same parameters."""
    m, d = _arm_only()
    robot = _pinocchio_with_model_link3()
    rng = np.random.default_rng(1)
    M = np.zeros((6, 6))
    for _ in range(20):
        q = _random_q(rng)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_allclose(M, robot.mass_matrix(q), atol=1e-5, rtol=1e-6)


def test_link3_correction_is_the_only_mass_difference_to_the_table():
    """Against the unmodified table the difference is bounded by link 3's 0.0075 kg m^2 correction."""
    m, d = _arm_only()
    robot = Puma560.create()
    rng = np.random.default_rng(2)
    M = np.zeros((6, 6))
    delta = P.LINKS[2]['inertia'][1] - LINK3_IYY_USED
    assert delta == pytest.approx(0.0075)
    for _ in range(10):
        q = _random_q(rng)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        diff = np.abs(M - robot.mass_matrix(q)).max()
        assert diff <= delta + 1e-5


def test_gravity_torques_match_pinocchio_at_random_configurations():
    """MuJoCo's bias force at zero velocity equals Pinocchio's gravity torques g(q)."""
    m, d = _arm_only()
    robot = Puma560.create()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = _random_q(rng)
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.qfrc_bias, robot.gravity(q), atol=1e-4)


def test_coriolis_matches_pinocchio():
    """MuJoCo's bias force at nonzero velocity equals Pinocchio's nonlinear effects."""
    m, d = _arm_only()
    robot = _pinocchio_with_model_link3()
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, dq = _random_q(rng), rng.uniform(-2, 2, 6)
        d.qpos[:], d.qvel[:] = q, dq
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.qfrc_bias, robot.nonlinear_effects(q, dq), atol=1e-4)


def test_tool_site_is_the_pinocchio_tool_frame_on_the_mount():
    """The ground-truth EE site equals mm_common's 'tool' frame placed at the base mount."""
    m, d = _arm_only()
    robot = Puma560.create()
    rng = np.random.default_rng(5)
    sid = m.site('tool').id
    wc = m.body('link4').id
    for _ in range(10):
        q = _random_q(rng)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        T = robot.frame_pose(q, 'tool')
        np.testing.assert_allclose(d.site_xpos[sid], MOUNT + T.translation, atol=1e-12)
        np.testing.assert_allclose(d.site_xmat[sid].reshape(3, 3), T.rotation, atol=1e-12)
        np.testing.assert_allclose(d.xpos[wc], MOUNT + robot.frame_pose(q, 'wrist_center').translation,
                                   atol=1e-12)


def test_limits_friction_and_armature_come_from_the_table():
    """Joint ranges, torque limits, armature, damping and Coulomb friction equal the table's values."""
    m = build_model(SceneParams(fixed_base=True, cart_enabled=False, friction_scale=0.5))
    lo, hi = P.joint_limits()
    for i in range(6):
        j = m.joint(f'joint{i + 1}')
        assert j.range[0] == pytest.approx(lo[i]) and j.range[1] == pytest.approx(hi[i])
        a = m.actuator(f'joint{i + 1}')
        assert a.ctrlrange[1] == pytest.approx(P.TORQUE_LIMITS_NM[i])
        assert m.dof_armature[j.dofadr[0]] == pytest.approx(P.armature()[i])
        assert m.dof_damping[j.dofadr[0]] == pytest.approx(0.5 * P.viscous_friction()[i])
        assert m.dof_frictionloss[j.dofadr[0]] == pytest.approx(0.5 * P.coulomb_friction()[i])
    np.testing.assert_allclose(P.TORQUE_LIMITS_NM, [97.6, 186.4, 89.4, 24.2, 20.1, 21.3])


def test_scene_compiles_with_cart_and_obstacles():
    """The full scene (base, arm, cart, obstacle pool) compiles with the documented dimensions."""
    p = SceneParams()
    m = build_model(p)
    assert m.body('cart').mass[0] == pytest.approx(45.0)
    handle = m.site('cart_handle').pos
    assert handle[0] == pytest.approx(-0.89)
    base = m.geom('base_body')
    assert 2 * base.size[0] == pytest.approx(0.6)
    assert sum(1 for i in range(m.nbody) if m.body(i).name.startswith('obstacle')) == p.n_obstacles
    assert 'mocap="true"' in build_mjcf(p)


def test_link1_placeholder_inertia_does_not_change_joint1_inertia():
    """Link 1's added Ixx/Izz and 1 g sit on its rotation axis and cannot change D(q)[0, 0]."""
    m, d = _arm_only()
    robot = _pinocchio_with_model_link3()
    q = np.array([0.3, 0.2, -1.0, 0.4, 0.5, 0.1])
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, M)
    assert M[0, 0] == pytest.approx(robot.mass_matrix(q)[0, 0], abs=1e-5)  # 1e-6 kg tool placeholders
    assert math.isfinite(M[0, 0])
