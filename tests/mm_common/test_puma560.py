"""PUMA 560 model (mm_common.puma560): forward kinematics, gravity and Jacobians checked against
references computed here independently from the DH table (no Pinocchio in the references)."""
import numpy as np
import pinocchio as pin
import pytest

from mm_common import puma560_params as P
from mm_common.puma560 import DEFAULT_TOOL_OFFSET_M, Puma560, build_model

G = 9.81


def dh_chain(q):
    """Frames 0..6 from the standard DH rows: list of 4x4 transforms T_0i."""
    T = np.eye(4)
    out = [T]
    for i, link in enumerate(P.LINKS):
        T = T @ P.dh_transform(q[i], link['d'], link['a'], link['alpha'])
        out.append(T)
    return out


def potential_energy(q, payload_mass=0.0, payload_com=0.0):
    """Σ m_i g z_com,i from the DH frames [J]."""
    Ts = dh_chain(q)
    U = 0.0
    for i, link in enumerate(P.LINKS):
        com = Ts[i + 1] @ np.r_[link['com'], 1.0]
        U += link['mass'] * G * com[2]
    if payload_mass:
        U += payload_mass * G * (Ts[6] @ np.array([0, 0, payload_com, 1.0]))[2]
    return U


@pytest.fixture(scope='module')
def arm():
    return Puma560.create()


QS = [P.QZ, P.QR, P.QN, np.array([0.3, -0.4, -2.0, 0.7, 1.1, -0.5]),
      np.array([-1.2, 1.9, 0.3, -2.1, -0.6, 2.4])]


@pytest.mark.parametrize('q', QS)
def test_forward_kinematics_matches_the_dh_product(arm, q):
    """Tool pose = T_06 · Tz(tool offset), wrist centre = origin of T_04, from the DH table."""
    Ts = dh_chain(q)
    T_tool = Ts[6] @ np.block([[np.eye(3), np.array([[0], [0], [DEFAULT_TOOL_OFFSET_M]])],
                               [np.zeros((1, 3)), np.ones((1, 1))]])
    M = arm.frame_pose(q, 'tool')
    np.testing.assert_allclose(M.translation, T_tool[:3, 3], atol=1e-12)
    np.testing.assert_allclose(M.rotation, T_tool[:3, :3], atol=1e-12)
    np.testing.assert_allclose(arm.frame_pose(q, 'wrist_center').translation, Ts[4][:3, 3],
                               atol=1e-12)


def test_known_positions(arm):
    """Wrist centre at q = 0: (a2 + a3, −d3, d4) — the Robotics Toolbox zero pose, shoulder origin."""
    np.testing.assert_allclose(arm.frame_pose(P.QZ, 'wrist_center').translation,
                               [P.A2 + P.A3, -P.D3, P.D4], atol=1e-12)


@pytest.mark.parametrize('q', QS)
def test_gravity_is_the_gradient_of_the_potential(arm, q):
    """g(q) = ∂U/∂q with U from the DH table (central differences), also with a payload."""
    eps = 1e-6
    ref = np.array([(potential_energy(q + eps * e) - potential_energy(q - eps * e)) / (2 * eps)
                    for e in np.eye(6)])
    np.testing.assert_allclose(arm.gravity(q), ref, atol=1e-6)
    m = build_model(payload_mass_kg=0.3, payload_com_m=0.08)
    d = m.createData()
    ref = np.array([(potential_energy(q + eps * e, 0.3, 0.08)
                     - potential_energy(q - eps * e, 0.3, 0.08)) / (2 * eps) for e in np.eye(6)])
    np.testing.assert_allclose(pin.computeGeneralizedGravity(m, d, q), ref, atol=1e-6)


def test_gravity_reference_values_at_qn(arm):
    """At the nominal pose q_n the shoulder and elbow carry gravity; joints 1, 4, 6 do not."""
    g = arm.gravity(P.QN)
    assert abs(g[0]) < 1e-9 and abs(g[3]) < 1e-9 and abs(g[5]) < 1e-9
    assert abs(g[1]) > 1.0


@pytest.mark.parametrize('frame', ['tool', 'wrist_center', 'flange'])
@pytest.mark.parametrize('q', QS[3:])
def test_jacobians_against_finite_differences(arm, q, frame):
    """Linear rows = ∂p/∂q, angular rows from R(q + ε e_i) R(q)ᵀ (LOCAL_WORLD_ALIGNED)."""
    J = arm.frame_jacobian(q, frame)
    eps = 1e-7
    M0 = arm.frame_pose(q, frame)
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        Mp = arm.frame_pose(q + dq, frame)
        Mm = arm.frame_pose(q - dq, frame)
        np.testing.assert_allclose(J[:3, i], (Mp.translation - Mm.translation) / (2 * eps),
                                   atol=1e-6)
        w = pin.log3(Mp.rotation @ M0.rotation.T) / eps
        np.testing.assert_allclose(J[3:, i], w, atol=1e-5)


def test_mass_matrix_symmetric_positive(arm):
    """D(q) symmetric positive definite, armature on the diagonal."""
    D = arm.mass_matrix(QS[3])
    np.testing.assert_allclose(D, D.T)
    assert np.all(np.linalg.eigvalsh(D) > 0)
    D0 = Puma560.create(with_armature=False).mass_matrix(QS[3])
    np.testing.assert_allclose(np.diag(D - D0), P.armature(), atol=1e-9)
