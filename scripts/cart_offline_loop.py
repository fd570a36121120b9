#!/usr/bin/env python3
"""The cart scenarios' control loop without ROS: the same cores, stepped in one Python loop.

``mm_sim_bridge.simulation.Simulation`` (MuJoCo), ``mm_arm_ctrl.controller.ArmController``
(1 kHz, the constant handle pose in ``arm_base``), ``mm_cart_pushing.cart_pusher.CartPusher``
(200 Hz) and ``mm_platform_ctrl.laws.force_push.ForcePushController`` (100 Hz) with the lockstep's
timing: each output is used from the step after the one it answers. For tuning and quick checks;
the scenarios (``mm-scenario run cart_straight``) run the nodes.

    python scripts/cart_offline_loop.py --seconds 12 [--path straight|corner|sine]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for pkg in (ROOT / 'src').iterdir():
    sys.path.insert(0, str(pkg))

BASE_POSE = (0.0, -0.081, math.pi / 2)
CART_POSE = (0.15, 1.675, math.pi / 2)


def make_path(kind: str):
    from mm_cart_pushing import motion_planning as mp
    if kind == 'straight':
        return mp.straight_path(CART_POSE[:2], (CART_POSE[0], CART_POSE[1] + 1.0))
    if kind == 'corner':
        return mp.corner_path(CART_POSE[:2])
    return mp.SinePath(0.2, 1.8, CART_POSE[0], CART_POSE[1], CART_POSE[1] + 1.5)


def run(seconds: float = 12.0, kind: str = 'straight', sim_overrides=None, events='[]',
        force_gains=None, speed=None, ekf=None):
    from mm_arm_ctrl.controller import ArmController, TaskTarget
    from mm_arm_ctrl.params import ArmControllerParams
    from mm_cart_pushing.cart_ekf import CartEkfParams
    from mm_cart_pushing.cart_model import CartModelParams
    from mm_cart_pushing.cart_pusher import CartPusher
    from mm_cart_pushing.force_planning import ForcePlannerParams
    from mm_cart_pushing.motion_reference import SpeedLawParams
    from mm_platform_ctrl.laws.force_push import ForcePushController, ForcePushGains
    from mm_sim_bridge.params import SimBridgeParams
    from mm_sim_bridge.simulation import Simulation

    sp = SimBridgeParams(**{'cart_enabled': True, 'grasp_at_start': True, 'base_fixed': False,
                            'initial_base_pose': BASE_POSE, 'initial_cart_pose': CART_POSE,
                            'events': events, **(sim_overrides or {})})
    sim = Simulation(sp)
    arm = ArmController(ArmControllerParams())
    path = make_path(kind)
    pusher = CartPusher(path, CartModelParams(), ForcePlannerParams(), CartEkfParams(**(ekf or {})),
                        SpeedLawParams(**(speed or {})),
                        timeouts_s={'ft': 0.05, 'scan': 1.5, 'odom': 0.05, 'joint_states': 0.05})
    base = ForcePushController(ForcePushGains(**(force_gains or {})))
    n = int(round(seconds / sp.timestep_s))
    target = None
    base_in = None
    tau = np.zeros(6)
    cmd = np.zeros(3)
    scan_new = None
    log = []
    for k in range(n):
        t = k * sp.timestep_s
        q, dq, _ = sim.joint_state()
        pusher.add_wrist_ft(sim.wrist_ft())
        if k % 50 == 0:
            scan_new = (sim.scan(), sim.scan_angles)
        tau = arm.tick(t, q, dq, target)
        if k % 10 == 0:
            pose = sim.base_pose()
            tw = sim.base_twist()
            cmd, ch = base.tick(t, pose, (tw[0], tw[1], tw[2]), base_in)
        if k % 5 == 0:
            out = pusher.tick(t, q, sim.base_pose(), {}, scan_new)
            scan_new = None
            p, R = out.ee_target
            target = TaskTarget(t, p, R, np.zeros(6), np.zeros(6))
            base_in = {'force_desired': out.force_desired, 'force_measured': out.force_measured,
                       'accel_ff': out.base_accel[:2], 'yaw': out.base_target[2],
                       'yaw_rate': out.base_twist[2], 'velocity_target': out.base_twist[:2]}
            if k % 50 == 0:
                gt = sim.cart_pose()
                log.append([t, *gt, *out.x[:3], out.s, out.s_dot, *out.force_desired,
                            *out.force_measured, int(out.status)])
        sim.set_arm_effort(tau)
        sim.set_cmd_vel(*cmd)
        sim.step()
    return np.array(log)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--seconds', type=float, default=12.0)
    ap.add_argument('--path', default='straight')
    ap.add_argument('--events', default='[]')
    ap.add_argument('--gains', default='{}')
    a = ap.parse_args()
    log = run(a.seconds, a.path, events=a.events, force_gains=json.loads(a.gains))
    np.set_printoptions(precision=3, suppress=True, linewidth=160)
    print(' t  xc yc thc | xe ye the | s sd | fdx fdy | fx fy | st')
    for row in log[::2]:
        print(row)


if __name__ == '__main__':
    main()
