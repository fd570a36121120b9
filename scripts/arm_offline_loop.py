#!/usr/bin/env python3
"""The arm scenarios' loop without ROS, for exploring controller changes quickly (~2 s a run).

The same ``mm_sim_bridge.simulation.Simulation`` (MuJoCo), ``mm_arm_ctrl.controller.ArmController``
and ``mm_coordinator.path_task.line_task`` as ``mm-scenario run arm_*``, stepped in one Python
loop with the lockstep's target timing (a target every 5 ms, stamped with its joint state and
used from the next tick on, as in the recorded runs). It prints the numbers the arm evaluation
checks, computed here in a simpler way:

* task error: FK of the simulated joint states against the path sampled at the same sim time
  (the evaluation uses the ground-truth pose and the recorded /ee_target);
* peak |tau - g(q)| and the passage window (first |gamma| < alpha + delta to 0.3 s after the last).

They agree with the recorded evaluation to about 1-3 % (13 Dec: arm_interior hybrid 0.984 mm /
35.50 N m here against 0.984 / 35.49 recorded; dls 0.899 / 26.85 against 0.902 / 26.87). This is
an exploration aid, not a result: report numbers from ``mm-scenario run``.

Usage (with ``scripts/env.sh`` sourced)::

    python scripts/arm_offline_loop.py arm_interior --variant dls
    python scripts/arm_offline_loop.py arm_wrist --arm '{"replan_step_about": "velocity"}' \\
        --set '{"speed_mps": 0.1}'
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _pkg in ('mm_common', 'mm_sim_bridge', 'mm_arm_ctrl', 'mm_coordinator', 'mm_bringup'):
    sys.path.insert(0, str(ROOT / 'src' / _pkg))

from mm_bringup.evaluation.arm import (PASSAGE_TAIL_S, TARGETS,  # noqa: E402 - the evaluation's
                                       final_error_limit_m)

TARGET_PERIOD_STEPS = 5     # the arm scenarios' ee_target_period_steps / publish_every_n


def run(name: str, variant: str = 'hybrid', settings: dict | None = None,
        arm_params: dict | None = None, config_dir: Path = ROOT / 'config',
        duration_s: float | None = None) -> dict:
    """Run scenario ``name`` (an arm_* scenario file) and return its metrics; ``duration_s``
    replaces the scenario's duration (as ``mm-scenario run --duration``)."""
    import pinocchio as pin
    import yaml
    from mm_arm_ctrl.arm_state import ArmKinematics
    from mm_arm_ctrl.controller import ArmController, TaskTarget
    from mm_arm_ctrl.params import ArmControllerParams
    from mm_arm_ctrl.singularity import singular_conditions
    from mm_common.puma560 import build_model
    from mm_coordinator.path_task import line_task, rpy_to_matrix
    from mm_sim_bridge.params import SimBridgeParams
    from mm_sim_bridge.simulation import Simulation

    sc = yaml.safe_load((config_dir / 'scenarios' / f'{name}.yaml').read_text())
    S = dict(sc['settings'])
    S.update(settings or {})
    sim = Simulation(SimBridgeParams(base_fixed=True, initial_arm_q=tuple(S['initial_arm_q']),
                                     wrist_ft_rate_hz=100.0))
    prm = ArmControllerParams(**{'variant': variant, **(arm_params or {})})
    ctl = ArmController(prm)
    kin = ArmKinematics(prm.tool_offset_m)
    q0 = sim.joint_state()[0]
    p0, R0, _ = kin.tool_pose_and_jacobian(np.array(q0))
    task = line_task(np.array(S['start_xyz_m']), np.array(S['end_xyz_m']),
                     rpy_to_matrix(*S['orientation_rpy_rad']), S['speed_mps'], S['accel_mps2'],
                     S['start_delay_s'], approach_from=(p0, R0), approach_speed_mps=0.05)
    model = build_model(prm.tool_offset_m, True, prm.payload_mass_kg, prm.payload_com_m)
    data = model.createData()
    conds = TARGETS[S['target_singularity']]
    n = int(round((duration_s or sc['duration_s']) / 1e-3))
    t0 = sim.time
    target = None
    T, E, DYN, G, M = [], [], [], [], []
    for i in range(n + 1):
        q, dq, _ = sim.joint_state()
        t = sim.time - t0
        tau = ctl.tick(t, q, dq, target)
        if i % TARGET_PERIOD_STEPS == 0:     # the coordinator's reply, used from the next tick
            s = task.sample(t)
            target = TaskTarget(t, np.array(s.p), np.array(s.R), np.array(s.twist),
                                np.array(s.accel))
        p, _, _ = kin.tool_pose_and_jacobian(q)
        T.append(t)
        E.append(float(np.linalg.norm(p - task.sample(t).p)))
        DYN.append(tau - pin.computeGeneralizedGravity(model, data, q))
        G.append(singular_conditions(q))
        M.append((ctl.m7, ctl.m8))
        sim.set_arm_effort(tau)
        sim.step()
    T, E, DYN, G, M = map(np.asarray, (T, E, DYN, G, M))
    near = np.any([np.abs(G[:, c]) < prm.alphas[c] + prm.delta for c in conds], axis=0)
    w = ((T[near][0], min(T[near][-1] + PASSAGE_TAIL_S, T[-1])) if near.any()
         else (T[0], T[-1]))
    ip = (T >= w[0]) & (T <= w[1])
    finished = bool(T[-1] >= task.duration)
    return {
        'scenario': name, 'variant': variant,
        'max_pos_err_passage_mm': 1e3 * float(E[ip].max()),
        'peak_nongravity_torque_passage_nm': float(np.abs(DYN[ip]).max()),
        'final_pos_err_mm': 1e3 * float(E[-1]),
        'min_abs_gamma': [float(np.abs(G[:, c]).min()) for c in conds],
        'switches': int(np.sum(np.diff(M, axis=0) != 0)),
        'passage_window_s': [float(w[0]), float(w[1])],
        'path_finished': finished,
        # the evaluation's completes_path, on a path that has ended
        'completes': finished and bool(E[-1] <= final_error_limit_m(S)),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('scenario', help='an arm_* scenario name')
    ap.add_argument('--variant', default='hybrid')
    ap.add_argument('--arm', default='{}', help='arm_controller parameters as JSON')
    ap.add_argument('--set', default='{}', help='scenario settings as JSON')
    ap.add_argument('--duration', type=float, help='sim time [s] (default: the scenario\'s)')
    a = ap.parse_args(argv)
    t = time.monotonic()
    out = run(a.scenario, a.variant, json.loads(a.set), json.loads(a.arm),
              duration_s=a.duration)
    print(json.dumps(out))
    print(f'{time.monotonic() - t:.1f} s wall', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
