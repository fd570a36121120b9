"""Numerical inverse kinematics of the tool pose (damped Newton), for initial configurations
and scenario design; not used in the 1 kHz loop."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .arm_state import ArmKinematics
from .errors import ArmControlError


class NoIKSolution(ArmControlError):
    """Inverse kinematics did not converge; carries the residual."""


def solve_ik(kin: ArmKinematics, p: np.ndarray, R: np.ndarray, q_seed: np.ndarray,
             tol: float = 1e-9, max_iter: int = 500, damping: float = 1e-6) -> np.ndarray:
    """Joint angles [rad] (6,) whose tool pose is (p [m], R), starting from ``q_seed``.

    Raises:
        NoIKSolution: no convergence (unreachable pose, or a seed in the wrong branch).
    """
    q = np.array(q_seed, dtype=float)
    err = np.inf
    for _ in range(max_iter):
        pc, Rc, J = kin.tool_pose_and_jacobian(q)
        e = np.concatenate([p - pc, pin.log3(R @ Rc.T)])
        err = float(np.linalg.norm(e))
        if err < tol:
            return q
        A = J.T @ J + damping * np.eye(6)
        dq = np.linalg.solve(A, J.T @ e)
        n = np.linalg.norm(dq)
        if n > 0.2:
            dq *= 0.2 / n
        q = q + dq
    raise NoIKSolution(f'IK did not converge: residual {err:.3g} at q={np.round(q, 4).tolist()}')
