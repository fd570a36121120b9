"""Where the arm scenarios' singular points come from (arm_base = DH frame 0, tool 0.17 m).

Run ``python -m mm_arm_ctrl.scenario_design`` to print each scenario's path (start, end, tool
orientation as roll/pitch/yaw) and the IK start configuration, as put into
``config/scenarios/arm_*.yaml``; the tests re-check that those numbers are singular.

* arm_boundary (Fig. 4.6–4.7): the seed's end point (0.9, 0.15, −0.297) with the wrist centre on
  the full-extension sphere |wc − shoulder|_plane = a2 + sqrt(d4² + a3²): the tool axis lies in
  the arm plane, 65° from the straight arm, pointing down and out (the intersection of the
  reach circle with the 0.17 m circle around the tool point). The path x 0.7 → 0.9 at fixed
  orientation ends exactly at γ_b = 0 and stays there.
* arm_interior (Fig. 4.8–4.9): γ_i = 0 means the wrist centre is at distance d3 from the
  shoulder axis (q1 = 0: on the line y = −d3). The tool (y = 0) therefore points across it:
  a = (−0.06, d3, +sqrt(L² − 0.06² − d3²)) / L, so that the crossing is exactly at the seed's
  (−0.06, 0, 0.45) (a horizontal approach would need L = 0.1616 m; with L = 0.17 the axis tilts
  18° up, which keeps q5 inside its ±100° limit along the whole path). Moving along x is the arm plane's radial direction, so γ_i changes sign.
* arm_wrist (Fig. 4.11): q* = (0, q2, q3, 0, 0, 0) puts the tool at (0.55, −0.15, 0) with the
  tool axis along the forearm (q5 = 0); the path z −0.3 → 0.3 at that fixed orientation.
* arm_interior_wrist (Fig. 4.10): q* with γ_i = 0 and q5 = 0 together; the path runs along x
  through FK(q*) at its orientation, so both conditions cross zero at the same instant.
"""
from __future__ import annotations

import math

import numpy as np

from mm_common import puma560_params as P

from .arm_state import ArmKinematics
from .ik import solve_ik
from .singularity import singular_conditions

L_TOOL = 0.17


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """R = Rz(yaw) Ry(pitch) Rx(roll) -> (roll, pitch, yaw) [rad]."""
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def frame_from_axis(a: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """Rotation whose z axis is ``a`` and x axis the part of ``x_hint`` normal to it."""
    z = a / np.linalg.norm(a)
    x = x_hint - (x_hint @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def boundary_design():
    rho = P.A2 + math.hypot(P.D4, P.A3)
    r_t = math.sqrt(0.9 ** 2 + 0.15 ** 2 - P.D3 ** 2)
    ct = np.array([r_t, -0.297])
    d = np.linalg.norm(ct)
    a_ = (rho ** 2 - L_TOOL ** 2 + d ** 2) / (2 * d)
    h = math.sqrt(rho ** 2 - a_ ** 2)
    u = ct / d
    n = np.array([-u[1], u[0]])
    w = a_ * u + h * n                          # wrist centre in the arm plane (r, z)
    adir = (ct - w) / L_TOOL
    q1 = math.atan2(0.15, 0.9) + math.atan2(P.D3, r_t)
    c, s = math.cos(q1), math.sin(q1)
    a3d = np.array([c * adir[0], s * adir[0], adir[1]])
    lateral = np.array([-s, c, 0.0])
    R = frame_from_axis(a3d, lateral)
    return np.array([0.7, 0.15, -0.297]), np.array([0.9, 0.15, -0.297]), R


def interior_design():
    ax = -0.06 / L_TOOL
    ay = P.D3 / L_TOOL
    az = math.sqrt(max(0.0, 1.0 - ax * ax - ay * ay))
    R = frame_from_axis(np.array([ax, ay, az]), np.array([0.0, 0.0, -1.0]))
    return np.array([-0.3, 0.0, 0.45]), np.array([0.25, 0.0, 0.45]), R


def _solve_q2q3(target_fn, q0):
    q = np.array(q0, dtype=float)
    for _ in range(100):
        f = target_fn(q)
        if np.linalg.norm(f) < 1e-12:
            break
        Jn = np.zeros((2, 2))
        for j, idx in enumerate((1, 2)):
            dqv = np.zeros(6)
            dqv[idx] = 1e-7
            Jn[:, j] = (target_fn(q + dqv) - f) / 1e-7
        q[[1, 2]] -= np.linalg.solve(Jn, f)
    return wrap_into_limits(q)


def wrap_into_limits(q: np.ndarray) -> np.ndarray:
    """Angles wrapped to (−π, π], then shifted by ±2π where that brings them inside the limits."""
    lo, hi = P.joint_limits()
    q = (np.asarray(q, dtype=float) + math.pi) % (2 * math.pi) - math.pi
    for i in range(6):
        for k in (-2 * math.pi, 2 * math.pi):
            if not lo[i] < q[i] < hi[i] and lo[i] < q[i] + k < hi[i]:
                q[i] += k
    return q


def wrist_design(kin: ArmKinematics):
    def f(q):
        p, _ = kin.tool_pose(q)
        return np.array([p[0] - 0.55, p[2] - 0.0])
    q = _solve_q2q3(f, [0.0, -0.3, -2.6, 0.0, 0.0, 0.0])
    p, R = kin.tool_pose(q)
    return p + np.array([0, 0, -0.3]), p + np.array([0, 0, 0.3]), R, q


def interior_wrist_design(kin: ArmKinematics):
    def f(q):
        g = singular_conditions(q)
        p, _ = kin.tool_pose(q)
        return np.array([g[1], p[2] - 0.45])
    q = _solve_q2q3(f, [0.0, 1.2, -2.2, 0.0, 0.0, 0.0])
    p, R = kin.tool_pose(q)
    return p + np.array([-0.25, 0, 0]), p + np.array([0.25, 0, 0]), R, q


def _report(name, kin, start, end, R, seed):
    q0 = wrap_into_limits(solve_ik(kin, start, R, seed))
    n = 41
    gs = []
    q = q0
    lo, hi = P.joint_limits()
    inside = True
    for s in np.linspace(0, 1, n):
        q = solve_ik(kin, start + s * (end - start), R, q, tol=1e-6, max_iter=2000)
        gs.append(singular_conditions(q))
        inside = inside and bool(np.all(q > lo) and np.all(q < hi))
    gs = np.array(gs)
    print(f'{name}: start {np.round(start, 4).tolist()} end {np.round(end, 4).tolist()} '
          f'rpy {np.round(matrix_to_rpy(R), 5).tolist()}')
    print(f'  q_start {np.round(q0, 5).tolist()} within limits: '
          f'{bool(np.all(q0 > lo) and np.all(q0 < hi))}, whole path: {inside}')
    print(f'  min|gamma_b| {np.abs(gs[:, 0]).min():.4f} min|gamma_i| {np.abs(gs[:, 1]).min():.4f} '
          f'min|gamma_w| {np.abs(gs[:, 2]).min():.4f}; gamma at start {np.round(gs[0], 3)} '
          f'end {np.round(gs[-1], 3)}')
    return q0


def main():
    kin = ArmKinematics(L_TOOL)
    s, e, R = boundary_design()
    _report('arm_boundary', kin, s, e, R, [0.3, -0.2, -1.9, 0.0, -1.0, 0.0])
    s, e, R = interior_design()
    _report('arm_interior', kin, s, e, R, [0.0, 1.11, 0.484, 1.225, -1.218, 1.717])
    s, e, R, q = wrist_design(kin)
    _report('arm_wrist', kin, s, e, R, q)
    s, e, R, q = interior_wrist_design(kin)
    _report('arm_interior_wrist', kin, s, e, R, q)


if __name__ == '__main__':
    main()
