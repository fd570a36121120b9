"""Baselines selectable by the ``variant`` parameter (the hybrid is the default).

* ``dls``: u3 of (4.12) of §4.3.3 with the variable damping of (4.9)–(4.11) everywhere and
  m_s2 ≡ 0 (never joint level): the seed's "DLS only" of Fig. 4.6 and 4.8. Lives in
  :mod:`mm_arm_ctrl.controller` (same code path as the hybrid with switching disabled).
* ``task_inverse``: u2 of (4.5) of §4.1 with the plain inverse J⁻¹ (no damping).
* ``servo_scaling``: MoveIt-Servo-style velocity scaling by the condition number of J: the
  commanded task velocity (feed-forward plus position feedback on the integrated reference) is
  mapped to joint velocities with the pseudo-inverse and scaled down linearly from
  cond(J) = 17 to 0 at 30 when the motion approaches the singularity (hard stop beyond 30);
  moving away is not scaled. The integrated joint reference is tracked by u1 (4.2) of §4.1, the
  way Servo feeds a joint controller.
"""
from __future__ import annotations

import numpy as np


def plain_inverse(J: np.ndarray) -> np.ndarray:
    """J⁻¹ for ``task_inverse``; the Moore–Penrose pseudo-inverse if J is exactly singular."""
    try:
        return np.linalg.inv(J)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(J)


def condition_number(J: np.ndarray) -> float:
    """σ_max / σ_min of J (inf when singular)."""
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0.0 else float('inf')


def servo_velocity_scale(cond_now: float, cond_next: float, lower: float, hard_stop: float
                         ) -> float:
    """MoveIt Servo's singularity scaling: 1 below ``lower``; when approaching (cond grows),
    1 − (cond − lower)/(hard_stop − lower) down to 0 at ``hard_stop`` and beyond; 1 when moving
    away (Servo lets the arm leave a singularity)."""
    if cond_now < lower:
        return 1.0
    approaching = cond_next > cond_now
    if not approaching:
        return 1.0
    if cond_now >= hard_stop:
        return 0.0
    return float(1.0 - (cond_now - lower) / (hard_stop - lower))
