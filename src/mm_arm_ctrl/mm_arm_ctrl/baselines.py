"""The baselines' pure functions: the plain inverse, cond(J) and MoveIt Servo's scaling.

The baselines themselves, selectable by the ``variant`` parameter next to the default hybrid,
are law classes of :mod:`mm_arm_ctrl.laws`:

* ``dls`` (:class:`~mm_arm_ctrl.laws.DlsLaw`): u3 of (4.12) of §4.3.3 with the variable damping
  of (4.9)–(4.11) everywhere and m_s2 ≡ 0 (never joint level): the seed's "DLS only" of
  Fig. 4.6 and 4.8.
* ``task_inverse`` (:class:`~mm_arm_ctrl.laws.TaskInverseLaw`): u2 of (4.5) of §4.1 with
  :func:`plain_inverse`.
* ``servo_scaling`` (:class:`~mm_arm_ctrl.laws.ServoScalingLaw`): the commanded joint velocity
  scaled by :func:`servo_velocity_scale` of :func:`condition_number`, integrated and tracked by
  u1 (4.2) of §4.1.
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
