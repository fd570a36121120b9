"""PUMA 560 rigid-body model on Pinocchio, built from :mod:`mm_common.puma560_params`.

Frames (all right-handed, metres):

* ``arm_base``: DH frame 0, origin on the shoulder (d1 dropped), z up along joint 1.
  On the mobile manipulator it is mounted on the base (see :data:`MOUNT_XYZ_IN_BASE`).
* ``wrist_center``: DH frame 4's origin, where the three wrist axes meet; J_w of (4.2) of §4.2.1 is
  the geometric Jacobian of this frame in LOCAL_WORLD_ALIGNED (linear rows first).
* ``flange``: DH frame 6 (on the wrist centre, z along joint 6).
* ``tool``: ``flange`` translated by a tool offset along its z axis (default
  :data:`DEFAULT_TOOL_OFFSET_M`, gripper plus F/T sensor), the frame that scenarios control.

Joint angles follow the standard-DH convention of Corke's Robotics Toolbox; the Pinocchio model
rotates joint i about z of DH frame i-1, exactly as the DH product ``prod_i Rz(q_i) Tz Tx Rx``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import puma560_params as P

#: Gripper plus wrist F/T sensor along the flange z axis [m] (docs/errata.md#tool: one tool of about
#: 0.17 m serves the boundary and interior experiments).
DEFAULT_TOOL_OFFSET_M = 0.17

#: Where DH frame 0 (the shoulder) sits in the mobile base frame [m]: 0.10 m ahead of the base
#: centre, shoulder 1.05 m above the floor (base deck 0.38 m plus the PUMA pedestal/d1 0.6718 m).
#: An assumption of this project: the dissertation does not give h_b or the mount offset.
MOUNT_XYZ_IN_BASE = (0.10, 0.0, 1.05)
#: Yaw of the arm frame in the base frame [rad].
MOUNT_YAW_IN_BASE = 0.0


def build_model(tool_offset_m: float = DEFAULT_TOOL_OFFSET_M,
                with_armature: bool = True, payload_mass_kg: float = 0.0,
                payload_com_m: float = 0.0) -> pin.Model:
    """Build the 6-DOF PUMA 560 Pinocchio model.

    Args:
        tool_offset_m: tool frame offset along flange z [m].
        with_armature: add the reflected motor inertia Jm G^2 (``model.armature``).
        payload_mass_kg: tool payload (gripper, F/T sensor) rigidly on link 6 [kg], a point
            mass at ``payload_com_m`` along the flange z axis [m] (0: none, the default).

    Returns:
        The model with frames ``arm_base``, ``link1``..``link6``, ``wrist_center``, ``flange``,
        ``tool``.
    """
    model = pin.Model()
    model.name = 'puma560'
    parent = 0
    placement = pin.SE3.Identity()
    model.addFrame(pin.Frame('arm_base', 0, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    for i, link in enumerate(P.LINKS):
        lo, hi = link['qlim']
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f'joint{i + 1}',
                             np.array([200.0]), np.array([20.0]), np.array([lo]), np.array([hi]))
        # DH frame i relative to the joint frame: Tz(d) Tx(a) Rx(alpha).
        m_link = pin.SE3(np.eye(3), np.zeros(3))
        fixed = P.dh_transform(0.0, link['d'], link['a'], link['alpha'])
        m_link = pin.SE3(fixed[:3, :3], fixed[:3, 3])
        inertia_frame_i = pin.Inertia(link['mass'], np.array(link['com']),
                                      np.diag(link['inertia']))
        model.appendBodyToJoint(jid, m_link.act(inertia_frame_i), pin.SE3.Identity())
        model.addFrame(pin.Frame(f'link{i + 1}', jid, 0, m_link, pin.FrameType.BODY))
        parent = jid
        placement = m_link
    # DH frame 4's origin is the wrist centre: frame 4 = joint-4 frame * Tz(d4) (a4 = 0).
    j4 = model.getJointId('joint4')
    j6 = model.getJointId('joint6')
    m4 = model.frames[model.getFrameId('link4')].placement
    model.addFrame(pin.Frame('wrist_center', j4, 0, m4, pin.FrameType.OP_FRAME))
    m6 = model.frames[model.getFrameId('link6')].placement
    model.addFrame(pin.Frame('flange', j6, 0, m6, pin.FrameType.OP_FRAME))
    tool = m6 * pin.SE3(np.eye(3), np.array([0.0, 0.0, tool_offset_m]))
    model.addFrame(pin.Frame('tool', j6, 0, tool, pin.FrameType.OP_FRAME))
    if payload_mass_kg > 0.0:
        com = m6.act(pin.SE3(np.eye(3), np.array([0.0, 0.0, payload_com_m]))).translation
        model.appendBodyToJoint(j6, pin.Inertia(payload_mass_kg, com, np.zeros((3, 3))),
                                pin.SE3.Identity())
    if with_armature:
        model.armature = P.armature()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    return model


@dataclass
class Puma560:
    """A PUMA 560 model with its data, for code that needs kinematics and dynamics together.

    Attributes:
        model: the Pinocchio model.
        data: its data (not thread-safe: one instance per thread).
    """

    model: pin.Model
    data: pin.Data

    @classmethod
    def create(cls, tool_offset_m: float = DEFAULT_TOOL_OFFSET_M,
               with_armature: bool = True) -> 'Puma560':
        model = build_model(tool_offset_m, with_armature)
        return cls(model, model.createData())

    def frame_id(self, name: str) -> int:
        """Frame index by name; raises KeyError listing the frames that exist."""
        if not self.model.existFrame(name):
            names = [f.name for f in self.model.frames]
            raise KeyError(f'no frame {name!r}; frames are {names}')
        return self.model.getFrameId(name)

    def frame_pose(self, q: np.ndarray, frame: str = 'tool') -> pin.SE3:
        """Pose of ``frame`` in ``arm_base`` at joint angles ``q`` [rad], shape (6,)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame_id(frame)].copy()

    def frame_jacobian(self, q: np.ndarray, frame: str = 'tool') -> np.ndarray:
        """Geometric Jacobian (linear; angular) of ``frame`` in LOCAL_WORLD_ALIGNED, shape (6, 6)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame_id(frame),
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia D(q) [kg m^2], shape (6, 6), armature included if built with it."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q) [N m], shape (6,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques c(q, dq) + g(q) [N m], shape (6,)."""
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()


# Singular conditions Γ of §4.2.1, shared by the arm controller (Ch. 4) and the coordinator
# (Ch. 5). Standard-DH convention of :mod:`mm_common.puma560_params`, not the Fu–Gonzalez–Lee
# convention the text prints (docs/errata.md#puma-convention):
#   γ_b = d4 c3 + a3 s3             boundary, (4.3) of §4.2.1
#   γ_i = a2 c2 + a3 c23 − d4 s23   interior, (4.4) of §4.2.1
#   γ_w = −s5                       wrist, (4.5) of §4.2.1
# with |det J11| = a2 |γ_b γ_i| and |det J_w| = a2 |γ_b γ_i γ_w|.


def singular_conditions(q: np.ndarray) -> np.ndarray:
    """Γ = (γ_b, γ_i, γ_w), (4.3)–(4.5) of §4.2.1 re-derived for standard DH.

    Args:
        q: joint angles [rad], shape (6,).

    Returns:
        (γ_b [m], γ_i [m], γ_w [-]), shape (3,).
    """
    c2, c3, s3 = math.cos(q[1]), math.cos(q[2]), math.sin(q[2])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    return np.array([P.D4 * c3 + P.A3 * s3, P.A2 * c2 + P.A3 * c23 - P.D4 * s23, -math.sin(q[4])])


def singular_condition_gradients(q: np.ndarray) -> np.ndarray:
    """∂Γ/∂q of Γ = (γ_b, γ_i, γ_w) of :func:`singular_conditions` [m/rad; 1/rad], shape (3, 6).

    Γ̇ = (∂Γ/∂q) q̇ is the measured rate of the conditions, which the coordination rule of (5.6) of
    §5.3.2 uses as its trend (docs/mm_coordinator.md).
    """
    s2, c3, s3 = math.sin(q[1]), math.cos(q[2]), math.sin(q[2])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    G = np.zeros((3, 6))
    G[0, 2] = -P.D4 * s3 + P.A3 * c3
    G[1, 2] = -P.A3 * s23 - P.D4 * c23
    G[1, 1] = -P.A2 * s2 + G[1, 2]
    G[2, 4] = -math.cos(q[4])
    return G


def _det_jw_max() -> float:
    """max over q of a2 |γ_b γ_i| (|γ_w| <= 1): a grid search refined twice [m^2] (about 0.124)."""
    c2, c3, span = 0.0, 0.0, math.pi
    best = 0.0
    for _ in range(4):
        g2 = np.linspace(c2 - span, c2 + span, 241)
        g3 = np.linspace(c3 - span, c3 + span, 241)
        Q2, Q3 = np.meshgrid(g2, g3, indexing='ij')
        v = np.abs((P.D4 * np.cos(Q3) + P.A3 * np.sin(Q3))
                   * (P.A2 * np.cos(Q2) + P.A3 * np.cos(Q2 + Q3) - P.D4 * np.sin(Q2 + Q3)))
        i, j = np.unravel_index(int(np.argmax(v)), v.shape)
        best, c2, c3 = float(v[i, j]), float(g2[i]), float(g3[j])
        span *= 0.05
    return P.A2 * best


#: max |det J_w| = max a2 |γ_b γ_i γ_w| [m^2] (Yoshikawa's measure for J_w, docs/errata.md#manipulability).
DET_JW_MAX = _det_jw_max()


def manipulability(gammas: np.ndarray) -> float:
    """Yoshikawa's measure of J_w, |det J_w| = a2 |γ_b γ_i γ_w| [m^2] (§4.2.1, docs/errata.md#manipulability)."""
    return P.A2 * abs(gammas[0] * gammas[1] * gammas[2])


def manipulability_ratio(gammas: np.ndarray) -> float:
    """|det J_w| / max |det J_w| in [0, 1]."""
    return manipulability(gammas) / DET_JW_MAX
