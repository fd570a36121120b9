"""Benchmark of the sim bridge (make bench, first part).

1. Simulation step time with all sensors (no ROS): physics with base loop, cart wheel forces and
   arm, plus the readings the node publishes at their rates (/joint_states and /wrist_ft every step,
   /odom and ground truth every 10 steps, /scan every 50): p50 / p99 per step.
2. Real-time factor of the ``sim_bridge`` executable in lockstep (``lockstep_inputs: [arm_effort,
   cmd_vel]``) against a trivial command echo in another process (``python -m
   mm_sim_bridge.command_echo``): sim seconds per wall second, and deadline misses.

Run: ``python bench/bench_sim_bridge.py [--sim-seconds 5] [--json]`` with the project environment
sourced. Uses ROS_DOMAIN_ID from the environment, else one derived from the pid (130..229).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def bench_simulation(steps: int) -> dict:
    from mm_sim_bridge.params import SimBridgeParams
    from mm_sim_bridge.simulation import Simulation
    ev = '[{t: 0.0, action: place_obstacle, name: a, x: 2.0, y: 0.5, size: [0.3, 0.3, 0.6], frame: base}]'
    sim = Simulation(SimBridgeParams(cart_enabled=True, initial_cart_pose=(-2.0, 1.0, 0.0), events=ev))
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
    return {'steps': steps, 'step_p50_us': float(np.percentile(times, 50) * 1e6),
            'step_p99_us': float(np.percentile(times, 99) * 1e6),
            'step_mean_us': float(times.mean() * 1e6),
            'sim_only_rtf': float(sim.params.timestep_s / times.mean())}


def bench_lockstep(sim_seconds: float, timeout_s: float) -> dict:
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(130 + os.getpid() % 100))
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.update({'ROS_DOMAIN_ID': env['ROS_DOMAIN_ID'],
                       'ROS_AUTOMATIC_DISCOVERY_RANGE': env['ROS_AUTOMATIC_DISCOVERY_RANGE']})
    bridge_exe = ROOT / 'ros2_ws/install/mm_sim_bridge/lib/mm_sim_bridge/sim_bridge'
    bridge_cmd = ([str(bridge_exe)] if bridge_exe.exists()
                  else [sys.executable, '-m', 'mm_sim_bridge.sim_bridge_node'])
    bridge_cmd += ['--ros-args', '-p', 'lockstep_inputs:=[arm_effort, cmd_vel]', '-p', 'autostart:=false',
                   '-p', f'max_sim_time_s:={sim_seconds}', '-p', 'lockstep_timeout_s:=0.5']
    echo = subprocess.Popen([sys.executable, '-m', 'mm_sim_bridge.command_echo', '--vx', '0.1'],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    bridge = subprocess.Popen(bridge_cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    import rclpy
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from mm_common import topics as T
    rclpy.init()
    node = rclpy.create_node('bench_sim_bridge')
    samples = []

    def on_state(msg):
        samples.append((time.perf_counter(), dict(zip(msg.name, msg.position))))
    node.create_subscription(JointState, '/sim_bridge/state', on_state, T.sensor_qos(1000))
    ex = EventsExecutor()
    ex.add_node(node)
    result = {'sim_seconds': sim_seconds}
    try:
        cli = node.create_client(Trigger, '/sim_bridge/start')
        if not cli.wait_for_service(timeout_sec=30.0):
            raise RuntimeError('bridge service /sim_bridge/start did not appear')
        # Let the echo's subscriptions match the bridge's publishers before starting.
        t0 = time.time()
        while time.time() - t0 < 30.0:
            ex.spin_once(timeout_sec=0.05)
            if (node.count_publishers(T.JOINT_STATES) >= 1 and node.count_publishers(T.ARM_EFFORT_CMD) >= 1
                    and node.count_publishers(T.CMD_VEL) >= 1):
                break
        time.sleep(1.0)
        fut = cli.call_async(Trigger.Request())
        t0 = time.time()
        while time.time() - t0 < timeout_s:
            ex.spin_once(timeout_sec=0.05)
            if samples and samples[-1][1].get('sim_time_s', 0.0) >= sim_seconds - 0.011:
                break
        if not fut.done():
            raise RuntimeError('start service did not answer')
        if len(samples) < 3:
            raise RuntimeError('no /sim_bridge/state received')
        # RTF over the run, skipping the first 10 % (warm-up).
        n0 = len(samples) // 10
        (w0, s0), (w1, s1) = samples[n0], samples[-1]
        result.update({
            'lockstep_rtf': (s1['sim_time_s'] - s0['sim_time_s']) / (w1 - w0),
            'sim_time_reached_s': s1['sim_time_s'],
            'deadline_misses': int(s1['deadline_misses']),
            'bridge_step_time_us_last': s1['step_time_us'],
        })
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for p in (bridge, echo):
            p.terminate()
        for p in (bridge, echo):
            try:
                p.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                p.kill()
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--steps', type=int, default=5000, help='simulation steps for part 1')
    ap.add_argument('--sim-seconds', type=float, default=5.0, help='lockstep run length [sim s]')
    ap.add_argument('--timeout', type=float, default=120.0, help='wall limit of part 2 [s]')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    args = ap.parse_args(argv)
    out = {'simulation': bench_simulation(args.steps),
           'lockstep': bench_lockstep(args.sim_seconds, args.timeout)}
    if args.json:
        print(json.dumps(out))
    else:
        s, l = out['simulation'], out['lockstep']
        print(f"sim step with all sensors: p50 {s['step_p50_us']:.1f} us, p99 {s['step_p99_us']:.1f} us "
              f"(mean {s['step_mean_us']:.1f} us; {s['sim_only_rtf']:.1f}x real time without ROS)")
        print(f"lockstep sim_bridge + command_echo (2 processes): RTF {l['lockstep_rtf']:.2f}, "
              f"deadline misses {l['deadline_misses']} over {l['sim_time_reached_s']:.2f} sim s")
        print(f"ratios (this run): step p99 / 1 ms period {s['step_p99_us'] / 1000.0:.2f}; "
              f"lockstep RTF / physics-only RTF {l['lockstep_rtf'] / s['sim_only_rtf']:.3f}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
