"""Test helper: a :class:`LawInput` for a joint state and a path sample (default: the measured
pose at rest), with the controller's m_s1 and damping values."""
from __future__ import annotations

import numpy as np

from mm_arm_ctrl import switching
from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.damped_inverse import damping_factors
from mm_arm_ctrl.laws import LawInput
from mm_arm_ctrl.params import ArmControllerParams
from mm_arm_ctrl.singularity import singular_conditions

Q_OMEGA0 = np.array([0.1, 0.5, -2.5, 0.2, 0.7, -0.3])     # every |γ| beyond β
Q_OMEGA1_WRIST = np.array([0.1, 0.5, -2.5, 0.2, 0.1, -0.3])   # |γ_w| ≈ 0.10 in (α_w + δ, β_w)
Q_OMEGA2_WRIST = np.array([0.1, 0.5, -2.5, 0.2, 0.01, -0.3])  # |γ_w| ≈ 0.01 < α_w


def law_input(kin: ArmKinematics, q, dq=None, t: float = 0.0, dt: float = 1e-3, v_d=None,
              a_d=None, offset=None, params: ArmControllerParams | None = None) -> LawInput:
    """The inputs the controller would give a law at (q, dq), the path at the tool pose
    (shifted by ``offset`` [m]) with twist v_d and acceleration a_d."""
    p = params or ArmControllerParams()
    q = np.asarray(q, dtype=float)
    dq = np.zeros(6) if dq is None else np.asarray(dq, dtype=float)
    k = kin.compute(q, dq)
    gam = singular_conditions(q).tolist()
    p_d = k.p.copy() if offset is None else k.p + np.asarray(offset)
    return LawInput(t, dt, q, dq, k, gam, p_d, k.R.copy(),
                    np.zeros(6) if v_d is None else np.asarray(v_d, dtype=float),
                    np.zeros(6) if a_d is None else np.asarray(a_d, dtype=float),
                    switching.m_s1(gam, p.betas),
                    damping_factors(gam, p.betas, (p.k_b0, p.k_i0, p.k_w0)))
