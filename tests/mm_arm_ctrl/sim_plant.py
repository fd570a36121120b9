"""A small rigid-body plant for closed-loop tests without the MuJoCo bridge: Pinocchio ABA with
the reflected motor inertia and the table's viscous + Coulomb friction, semi-implicit Euler at
1 kHz (as MuJoCo's default integrator). Test helper only; the bridge is the real simulator."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from mm_common import puma560_params as P
from mm_common.puma560 import build_model


class ArmPlant:
    def __init__(self, q0, dt: float = 1e-3, friction: bool = True):
        self.model = build_model(with_armature=True, payload_mass_kg=0.3, payload_com_m=0.082)
        self.data = self.model.createData()
        self.q = np.array(q0, dtype=float)
        self.dq = np.zeros(6)
        self.dt = dt
        self.t = 0.0
        self.B = P.viscous_friction() if friction else np.zeros(6)
        self.Tc = P.coulomb_friction() if friction else np.zeros(6)

    def step(self, tau) -> None:
        tau_f = self.B * self.dq + self.Tc * np.tanh(self.dq / 1e-3)
        ddq = pin.aba(self.model, self.data, self.q, self.dq, np.asarray(tau) - tau_f)
        self.dq = self.dq + ddq * self.dt
        self.q = self.q + self.dq * self.dt
        self.t += self.dt
