"""Per-tick kinematic and dynamic state of the PUMA 560 (one Pinocchio pass per tick).

:class:`ArmKinematics` holds the model and its data (like mink/pink's ``Configuration``) and,
for one (q, dq), computes: tool pose (p, R) in ``arm_base``, the tool Jacobian J (6, 6)
(linear; angular, LOCAL_WORLD_ALIGNED), the decoupled wrist-centre Jacobian J_w of (4.2) of
§4.2.1, the lever r = p_tool − p_wc (so J = [I −[r]×; 0 I] J_w), J̇q̇ of the tool point
(classical acceleration at q̈ = 0), D(q) and c(q, dq) + g(q).

Task coordinates: position of the tool point [m] and orientation as a rotation matrix; errors in
orientation are rotation vectors (log map) in ``arm_base``, so Ψ of (4.2) is the identity and the
c_A = 0 singularity of Paul's O, A, T angles does not exist here.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from mm_common.puma560 import DEFAULT_TOOL_OFFSET_M, build_model

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_EYE6 = np.eye(6)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]× such that [v]× w = v × w, shape (3, 3)."""
    x, y, z = v.tolist() if isinstance(v, np.ndarray) else v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_error(R_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Orientation error as a rotation vector in the base frame, log(R_d Rᵀ) [rad], shape (3,)."""
    return pin.log3(R_desired @ R.T)


@dataclass
class ArmTick:
    """What one kinematics/dynamics pass gives (arrays owned by the caller after the pass)."""

    p: np.ndarray = field(default_factory=lambda: np.zeros(3))        # tool position [m]
    R: np.ndarray = field(default_factory=lambda: np.eye(3))          # tool rotation
    p_wc: np.ndarray = field(default_factory=lambda: np.zeros(3))     # wrist centre [m]
    J: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))   # tool Jacobian
    J_w: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))  # wrist-centre Jacobian
    dJdq: np.ndarray = field(default_factory=lambda: np.zeros(6))     # J̇ q̇ of the tool [m/s^2; rad/s^2]
    D: np.ndarray = field(default_factory=lambda: np.eye(6))          # inertia [kg m^2]
    h: np.ndarray = field(default_factory=lambda: np.zeros(6))        # c + g [N m]
    twist: np.ndarray = field(default_factory=lambda: np.zeros(6))    # J q̇ [m/s; rad/s]
    z1: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))  # joint-2 axis


class ArmKinematics:
    """PUMA 560 kinematics and dynamics on Pinocchio for the controller.

    Args:
        tool_offset_m: tool point along flange z [m].
        with_armature: include the reflected motor inertia in D (the simulator has it).
        payload_mass_kg, payload_com_m: tool payload point mass on link 6 at this distance
            along the flange z axis (identified, as on hardware).
    """

    def __init__(self, tool_offset_m: float = DEFAULT_TOOL_OFFSET_M, with_armature: bool = True,
                 payload_mass_kg: float = 0.0, payload_com_m: float = 0.0):
        self.model = build_model(tool_offset_m, with_armature, payload_mass_kg, payload_com_m)
        self.data = self.model.createData()
        self.tool_id = self.model.getFrameId('tool')
        self.wc_id = self.model.getFrameId('wrist_center')
        self._zero = np.zeros(self.model.nv)
        self.tool_offset_m = tool_offset_m
        # Views into the data's placements (they follow every pass; indexing oMf costs more
        # than the copy): tool position and rotation, wrist centre, joint-2 axis.
        Mt = self.data.oMf[self.tool_id]
        self._p_tool, self._R_tool = Mt.translation, Mt.rotation
        self._p_wc = self.data.oMf[self.wc_id].translation
        self._z1 = self.data.oMi[2].rotation[:, 2]

    def compute(self, q: np.ndarray, dq: np.ndarray, out: ArmTick | None = None) -> ArmTick:
        """One pass at (q [rad], dq [rad/s]), each shape (6,)."""
        m, d = self.model, self.data
        out = out if out is not None else ArmTick()
        pin.forwardKinematics(m, d, q, dq, self._zero)
        pin.computeJointJacobians(m, d)          # from the placements just computed
        pin.updateFramePlacements(m, d)
        out.p = self._p_tool.copy()
        out.R = self._R_tool.copy()
        out.p_wc = self._p_wc.copy()
        out.z1 = self._z1.copy()
        out.J = J = pin.getFrameJacobian(m, d, self.tool_id, _LWA)
        # J_w: wrist-centre linear velocity rows, end-effector angular velocity rows.
        out.J_w = J.copy()
        out.J_w[:3] = pin.getFrameJacobian(m, d, self.wc_id, _LWA)[:3]
        out.dJdq = pin.getFrameClassicalAcceleration(m, d, self.tool_id, _LWA).vector.copy()
        out.D = pin.crba(m, d, q).copy()   # the binding returns D symmetric (both triangles)
        out.h = pin.nonLinearEffects(m, d, q, dq).copy()
        out.twist = J @ dq
        return out

    def tool_pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p [m], R, J (6, 6)) of the tool at q, for the replanner (a second, kinematic pass)."""
        # computeFrameJacobian runs the kinematics along the tool's chain and updates oMf[tool]
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tool_id, _LWA)
        return self._p_tool.copy(), self._R_tool.copy(), J

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) [N m], shape (6,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p [m], R) of the tool at q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        Mt = self.data.oMf[self.tool_id]
        return Mt.translation.copy(), Mt.rotation.copy()


def lever_transform_inverse(r: np.ndarray) -> np.ndarray:
    """[I W; 0 I]⁻¹ of (4.2)/(4.7) of §4.2.1/§4.3.3 with W = −[r]×: maps a tool twist to the
    wrist-centre twist, v_wc = v − ω × r, shape (6, 6). r = p_tool − p_wc [m]."""
    T = _EYE6.copy()
    T[:3, 3:] = skew(r)
    return T
