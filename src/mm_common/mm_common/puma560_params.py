"""PUMA 560 kinematic and dynamic parameters: the one table every package uses.

Source: P. Corke and B. Armstrong-Hélouvry, "A search for consensus among model parameters
reported for the PUMA 560 robot", ICRA 1994, as carried by Peter Corke's Robotics Toolbox
(``mdl_puma560`` / ``roboticstoolbox.models.DH.Puma560``). Standard (Denavit-Hartenberg) DH
convention, SI units. The arm frame has its origin on the shoulder: d1 (0.6718 m on the real arm)
is dropped, as the dissertation's experiment coordinates assume (docs/errata.md#arm-frame).

Per link i (1..6): ``d``, ``a``, ``alpha`` of the standard DH row; ``mass`` [kg]; ``com`` [m]
in DH frame i; ``inertia`` (Ixx, Iyy, Izz) [kg m^2] about the centre of mass, in frame i (the
products of inertia are zero in the source); ``motor_inertia`` Jm [kg m^2] and ``gear_ratio`` G,
so that the link-side reflected inertia (armature) is Jm G^2; ``viscous`` B [N m s/rad] and
``coulomb`` (Tc+, Tc-) [N m], motor side (link side: B G^2 and Tc |G|); ``qlim`` [rad].
"""
from __future__ import annotations

import math

import numpy as np

_DEG = math.pi / 180.0

#: Standard DH rows and dynamics, Corke & Armstrong-Hélouvry (Robotics Toolbox Puma560).
LINKS: tuple[dict, ...] = (
    dict(d=0.0, a=0.0, alpha=math.pi / 2, mass=0.0, com=(0.0, 0.0, 0.0),
         inertia=(0.0, 0.35, 0.0), motor_inertia=200e-6, gear_ratio=-62.6111,
         viscous=1.48e-3, coulomb=(0.395, -0.435), qlim=(-160 * _DEG, 160 * _DEG)),
    dict(d=0.0, a=0.4318, alpha=0.0, mass=17.4, com=(-0.3638, 0.006, 0.2275),
         inertia=(0.13, 0.524, 0.539), motor_inertia=200e-6, gear_ratio=107.815,
         viscous=0.817e-3, coulomb=(0.126, -0.071), qlim=(-45 * _DEG, 225 * _DEG)),
    dict(d=0.15005, a=0.0203, alpha=-math.pi / 2, mass=4.8, com=(-0.0203, -0.0141, 0.070),
         inertia=(0.066, 0.086, 0.0125), motor_inertia=200e-6, gear_ratio=-53.7063,
         viscous=1.38e-3, coulomb=(0.132, -0.105), qlim=(-225 * _DEG, 45 * _DEG)),
    dict(d=0.4318, a=0.0, alpha=math.pi / 2, mass=0.82, com=(0.0, 0.019, 0.0),
         inertia=(1.8e-3, 1.3e-3, 1.8e-3), motor_inertia=33e-6, gear_ratio=76.0364,
         viscous=71.2e-6, coulomb=(11.2e-3, -16.9e-3), qlim=(-110 * _DEG, 170 * _DEG)),
    dict(d=0.0, a=0.0, alpha=-math.pi / 2, mass=0.34, com=(0.0, 0.0, 0.0),
         inertia=(0.3e-3, 0.4e-3, 0.3e-3), motor_inertia=33e-6, gear_ratio=71.923,
         viscous=82.6e-6, coulomb=(9.26e-3, -14.5e-3), qlim=(-100 * _DEG, 100 * _DEG)),
    dict(d=0.0, a=0.0, alpha=0.0, mass=0.09, com=(0.0, 0.0, 0.032),
         inertia=(0.15e-3, 0.15e-3, 0.04e-3), motor_inertia=33e-6, gear_ratio=76.686,
         viscous=36.7e-6, coulomb=(3.96e-3, -10.5e-3), qlim=(-266 * _DEG, 266 * _DEG)),
)

N_JOINTS = 6

#: Link-side torque limits [N m] (Armstrong-Hélouvry's peak joint torques).
TORQUE_LIMITS_NM = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])

#: Shoulder height of the real PUMA above its mounting flange [m] (the dropped d1).
SHOULDER_HEIGHT_M = 0.6718

A2 = LINKS[1]['a']
A3 = LINKS[2]['a']
D3 = LINKS[2]['d']
D4 = LINKS[3]['d']

#: Named configurations [rad] (Robotics Toolbox): zero angles, ready (straight up), nominal.
QZ = np.zeros(6)
QR = np.array([0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0])
QN = np.array([0.0, math.pi / 4, math.pi, 0.0, math.pi / 4, 0.0])


def armature() -> np.ndarray:
    """Link-side reflected motor inertia Jm G^2 per joint [kg m^2], shape (6,)."""
    return np.array([l['motor_inertia'] * l['gear_ratio'] ** 2 for l in LINKS])


def viscous_friction() -> np.ndarray:
    """Link-side viscous friction B G^2 per joint [N m s/rad], shape (6,)."""
    return np.array([l['viscous'] * l['gear_ratio'] ** 2 for l in LINKS])


def coulomb_friction() -> np.ndarray:
    """Link-side Coulomb friction, mean of |Tc+| and |Tc-| times |G| [N m], shape (6,)."""
    return np.array([0.5 * (abs(l['coulomb'][0]) + abs(l['coulomb'][1])) * abs(l['gear_ratio'])
                     for l in LINKS])


def joint_limits() -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper joint limits [rad], each shape (6,)."""
    lo = np.array([l['qlim'][0] for l in LINKS])
    hi = np.array([l['qlim'][1] for l in LINKS])
    return lo, hi


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH link transform Rz(theta) Tz(d) Tx(a) Rx(alpha), shape (4, 4)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])
