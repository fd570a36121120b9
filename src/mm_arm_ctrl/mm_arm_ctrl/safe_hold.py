"""The arm's safe hold when the loop cannot keep up: gravity compensation with joint damping.

When the controller acts on states that are tens of milliseconds old (a machine that cannot keep
the 1 kHz loop in realtime mode), the tracking law's stiff gains (K_Px up to 6000, K_Pq 2400 of
§4.5) no longer see the arm they act on and drive it to the torque limits. The hold keeps no
position stiffness at all, so delay cannot destabilise it:

    tau = g(q) - K_d dq,   clipped to the torque limits

with g(q) the model's gravity and K_d a light damping (``hold_damping_nms_per_rad``).
"""
from __future__ import annotations

import numpy as np

from .hybrid_control import clamp_torque


def gravity_damping_torque(g: np.ndarray, dq: np.ndarray, damping: float,
                           limits: np.ndarray) -> tuple[np.ndarray, bool]:
    """tau = g - damping * dq, clamped; (tau (6,) [N m], saturated)."""
    return clamp_torque(np.asarray(g, dtype=float) - float(damping) * np.asarray(dq, dtype=float),
                        limits)
