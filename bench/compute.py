"""ROS-free compute measurements of the bench (``bench/run.py``): no node graph, no DDS.

* :func:`arm_compute`: ``ArmController.tick`` per tick [µs] for the arm variants, over joint
  states replayed along the arm_boundary and arm_wrist paths (IK of the path at 1 kHz, so Ω0, Ω1
  and Ω2 ticks are all included), split by the region the tick ran in;
* :func:`sim_step`: one bridge step with every sensor read at its rate (``Simulation``, no ROS);
* :func:`recorder_write`: ``McapRecorder.write`` per message (what a recorder callback pays) and
  the writer thread's drain rate, for the 1 kHz message mix (/clock, /joint_states, /wrist_ft).

Each returns plain dicts of numbers; timing is only reported, never judged.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

#: the arm paths replayed: the arm_boundary and arm_wrist scenarios' paths
PATHS = ('boundary', 'wrist')


def stats_us(x_us: np.ndarray) -> dict:
    """n, p50, p99, max of a sample of durations [µs]."""
    x = np.asarray(x_us, float)
    if not x.size:
        return {'n': 0}
    return {'n': int(x.size), 'p50_us': float(np.percentile(x, 50)),
            'p99_us': float(np.percentile(x, 99)), 'max_us': float(np.max(x))}


def replay_states(name: str, n: int):
    """(t, q, dq, target) along the arm_boundary or arm_wrist path, IK at ``n`` points."""
    from mm_arm_ctrl import scenario_design as sd
    from mm_arm_ctrl.arm_state import ArmKinematics
    from mm_arm_ctrl.controller import TaskTarget
    from mm_arm_ctrl.ik import solve_ik
    from mm_coordinator.path_task import line_task
    kin = ArmKinematics()
    if name == 'boundary':
        s, e, R = sd.boundary_design()
        seed = [0.4288, 0.4889, -2.9037, -0.0611, -0.4530, 1.7205]
        speed = 0.05
    else:
        s, e, R, seed = sd.wrist_design(kin)
        speed = 0.2
    task = line_task(s, e, R, speed, 2.0, 0.0)
    q = sd.wrap_into_limits(solve_ik(kin, s, R, seed))
    ts = np.linspace(0.0, task.duration, n)
    out = []
    q_prev = q.copy()
    for t in ts:
        smp = task.sample(t)
        try:
            q = solve_ik(kin, smp.p, smp.R, q, tol=1e-7, max_iter=50)
        except Exception:  # noqa: BLE001 - at the exact singularity keep the last solution
            pass
        dq = (q - q_prev) / max(ts[1] - ts[0], 1e-9)
        q_prev = q.copy()
        out.append((t, q.copy(), dq, TaskTarget(t, smp.p, smp.R, smp.twist, smp.accel)))
    return out


def arm_compute(variants=('hybrid', 'dls'), ticks: int = 3000) -> dict:
    """``{variant: {'all'|'omega0'|'omega1'|'omega2': stats, 'paths': {path: {...}}}}``: tick
    times [µs] pooled over both paths, and per path."""
    from mm_arm_ctrl.controller import STATE_CHANNELS, ArmController
    from mm_arm_ctrl.params import ArmControllerParams
    i_region = STATE_CHANNELS.index('region')
    states = {p: replay_states(p, ticks) for p in PATHS}
    res: dict[str, dict] = {}
    for v in variants:
        pooled_dt, pooled_reg = [], []
        per_path = {}
        for path, sts in states.items():
            ctl = ArmController(ArmControllerParams(variant=v))
            for t, q, dq, tg in sts[:50]:          # warm-up (first-call allocations)
                ctl.tick(t, q, dq, tg)
            ctl = ArmController(ArmControllerParams(variant=v))
            dts, regions = np.empty(len(sts)), np.empty(len(sts), int)
            for i, (t, q, dq, tg) in enumerate(sts):
                t0 = time.perf_counter()
                ctl.tick(t, q, dq, tg)
                dts[i] = time.perf_counter() - t0
                regions[i] = int(ctl.state[i_region])
            dts *= 1e6
            per_path[path] = _by_region(dts, regions)
            pooled_dt.append(dts)
            pooled_reg.append(regions)
        entry = _by_region(np.concatenate(pooled_dt), np.concatenate(pooled_reg))
        entry['paths'] = per_path
        res[v] = entry
    return res


def _by_region(dts: np.ndarray, regions: np.ndarray) -> dict:
    out = {'all': stats_us(dts)}
    for r in (0, 1, 2):
        out[f'omega{r}'] = stats_us(dts[regions == r])
    return out


def sim_step(steps: int = 5000) -> dict:
    """One bridge step with every sensor at its rate: /joint_states and /wrist_ft every step,
    /odom and ground truth every 10, /scan every 50; base loop, cart and arm in the physics."""
    from mm_sim_bridge.params import SimBridgeParams
    from mm_sim_bridge.simulation import Simulation
    ev = ('[{t: 0.0, action: place_obstacle, name: a, x: 2.0, y: 0.5, size: [0.3, 0.3, 0.6], '
          'frame: base}]')
    sim = Simulation(SimBridgeParams(cart_enabled=True, initial_cart_pose=(-2.0, 1.0, 0.0),
                                     events=ev))
    times = np.empty(steps)
    q0 = np.array(sim.params.initial_arm_q)
    for k in range(steps):
        t0 = time.perf_counter()
        q, dq, _ = sim.joint_state()
        sim.wrist_ft()
        if k % 10 == 0:
            sim.base_pose(), sim.base_twist(), sim.ee_pose(), sim.cart_pose()
            sim.set_cmd_vel(0.2, 0.0, 0.1)
        if k % 50 == 0:
            sim.scan()
        sim.set_arm_effort(20.0 * (q0 - q) - 2.0 * dq)
        sim.step()
        times[k] = time.perf_counter() - t0
    out = stats_us(times * 1e6)
    out['mean_us'] = float(times.mean() * 1e6)
    out['physics_only_rtf'] = float(sim.params.timestep_s / times.mean())
    return out


def recorder_write(steps: int = 20_000) -> dict:
    """``McapRecorder.write`` cost per message [µs] and the end-to-end rate [msg/s] (queue
    drained, file finished) for ``steps`` sim milliseconds of /clock, /joint_states and
    /wrist_ft."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from mm_bringup.mcap_recorder import McapRecorder
    msgs = (('/clock', 'rosgraph_msgs/msg/Clock', serialize_message(Clock())),
            ('/joint_states', 'sensor_msgs/msg/JointState', serialize_message(JointState(
                name=[f'joint{i}' for i in range(1, 7)], position=[0.1] * 6, velocity=[0.2] * 6,
                effort=[0.3] * 6))),
            ('/wrist_ft', 'geometry_msgs/msg/WrenchStamped', serialize_message(WrenchStamped())))
    costs = np.empty(steps * len(msgs))
    with tempfile.TemporaryDirectory() as d:
        rec = McapRecorder(Path(d) / 'run.mcap')
        for topic, typ, _ in msgs:
            rec.add_topic(topic, typ)
        i = 0
        t_all = time.perf_counter()
        for k in range(steps):
            ns = k * 1_000_000
            for topic, _, data in msgs:
                t0 = time.perf_counter()
                rec.write(topic, data, ns)
                costs[i] = time.perf_counter() - t0
                i += 1
        stats = rec.close()
        t_total = time.perf_counter() - t_all
        size = (Path(d) / 'run.mcap').stat().st_size
    out = stats_us(costs * 1e6)
    out.update(messages=int(costs.size), rate_msg_s=float(costs.size / t_total),
               dropped=int(stats.dropped), file_mb=size / 1e6,
               headroom_vs_3khz=float(costs.size / t_total / 3000.0))
    return out
