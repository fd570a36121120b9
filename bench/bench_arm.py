"""Benchmark of the arm controller (make bench).

1. Controller compute per tick (ROS-free ``ArmController.tick``), p50 / p99 / max [µs], for the
   hybrid and dls variants (and the other baselines with --all), over joint states replayed along
   the arm_boundary and arm_wrist paths (IK of the path at 1 kHz), so Ω0, Ω1 and Ω2 ticks are all
   included; split by region. Target: p99 under 200 µs (a fifth of the 1 ms period).
2. The arm loop against the bridge in lockstep: ``mm-scenario run arm_wrist`` for a short sim
   duration with separate processes and with ``--compose``; prints the real-time factor and the
   bridge's deadline misses from the run's metrics.json, and the node's own tick times.
   With at least 2 CPUs, interleaved with those (unpinned, pinned, unpinned, pinned, ...;
   ``--repeats`` of each), the same runs with ``--cpu-affinity``: separate processes with the
   bridge and the arm controller on CPU 0, coordinator, recorder and runner on CPU 1; composed
   with the compose process on CPU 0, recorder and runner on CPU 1; and, where SCHED_FIFO is
   permitted, with ``--thread-priority`` 20 for the loop's processes (bridge, arm controller,
   coordinator; composed: the compose process). Prints every RTF, the medians and each
   configuration / unpinned.

Run: ``python bench/bench_arm.py [--ticks N] [--sim-seconds S] [--repeats N] [--skip-lockstep]
[--all]`` with the project environment sourced. Uses ROS_DOMAIN_ID from the environment, else one
from the pid.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def replay_states(name: str, n: int):
    """(t, q, dq, target) along a scenario path from IK at 1 kHz (kinematic replay)."""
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


def bench_compute(variants, ticks: int) -> dict:
    from mm_arm_ctrl.controller import STATE_CHANNELS, ArmController
    from mm_arm_ctrl.params import ArmControllerParams
    i_region = STATE_CHANNELS.index('region')
    res = {}
    for path in ('boundary', 'wrist'):
        states = replay_states(path, ticks)
        for v in variants:
            ctl = ArmController(ArmControllerParams(variant=v))
            for t, q, dq, tg in states[:50]:          # warm-up
                ctl.tick(t, q, dq, tg)
            ctl = ArmController(ArmControllerParams(variant=v))
            dts, regions = [], []
            for t, q, dq, tg in states:
                t0 = time.perf_counter()
                ctl.tick(t, q, dq, tg)
                dts.append(time.perf_counter() - t0)
                regions.append(int(ctl.state[i_region]))
            dts = np.array(dts) * 1e6
            regions = np.array(regions)
            entry = {'all': _stats(dts)}
            for r in (0, 1, 2):
                if (regions == r).any():
                    entry[f'omega{r}'] = _stats(dts[regions == r])
            res[f'{path}/{v}'] = entry
    return res


def _stats(x: np.ndarray) -> dict:
    return {'n': int(x.size), 'p50_us': float(np.percentile(x, 50)),
            'p99_us': float(np.percentile(x, 99)), 'max_us': float(np.max(x))}


#: --cpu-affinity of the pinned lockstep runs (measured best splits on a 2-vCPU VM: the bridge and
#: the arm alternate in lockstep, on one CPU their wake-ups need no cross-CPU interrupt)
PINNED = {False: {'sim_bridge': '0', 'arm_controller': '0', 'coordinator': '1', 'recorder': '1',
                  'runner': '1'},
          True: {'compose': '0', 'recorder': '1', 'runner': '1'}}
#: --thread-priority of the real-time runs: the processes of the lockstep loop under SCHED_FIFO
#: (the recorder and the runner stay SCHED_OTHER: they only read)
FIFO_PRIORITY = 20
FIFO = {False: {'sim_bridge': FIFO_PRIORITY, 'arm_controller': FIFO_PRIORITY,
                'coordinator': FIFO_PRIORITY},
        True: {'compose': FIFO_PRIORITY}}


def bench_lockstep(sim_seconds: float, compose: bool, affinity: dict | None = None,
                   priority: dict | None = None) -> dict:
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(130 + os.getpid() % 100))
    with tempfile.TemporaryDirectory(prefix='bench_arm_') as d:
        exe = shutil.which('mm-scenario') or 'mm-scenario'
        cmd = [exe, 'run', 'arm_wrist', '--out', d, '--duration', str(sim_seconds),
               '--no-progress']
        if compose:
            cmd.append('--compose')
        for name, cpus in (affinity or {}).items():
            cmd += ['--cpu-affinity', f'{name}={cpus}']
        for name, prio in (priority or {}).items():
            cmd += ['--thread-priority', f'{name}={prio}']
        t0 = time.monotonic()
        r = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True,
                           timeout=120 + 40 * sim_seconds)
        wall = time.monotonic() - t0
        mpath = Path(d) / 'metrics.json'
        if not mpath.is_file():
            return {'error': f'no metrics.json (exit {r.returncode}): {r.stderr[-400:]}'}
        m = json.loads(mpath.read_text())
        from mm_bringup.metrics import missing_messages
        lost, dropped = missing_messages(m.get('recording') or {})
        return {'real_time_factor': m.get('real_time_factor'),
                'deadline_misses': m.get('deadline_misses'),
                'sim_time_s': m.get('sim_time_s'), 'run_wall_s': round(wall, 1),
                'node_tick_us': m.get('metrics', {}).get('node_tick_us'),
                'recording_lost': sum(lost.values()) + dropped,
                # a run shorter than the path (5.5 s) fails path_finished_in_run by design:
                # list what failed instead of one flag that is always false
                'failed_checks': m.get('failed_checks', [])}


def _median(xs):
    xs = [x for x in xs if isinstance(x, (int, float))]
    return float(np.median(xs)) if xs else None


def _fmt(xs) -> str:
    return '[' + ', '.join(f'{x:.2f}' if isinstance(x, (int, float)) else 'n/a' for x in xs) + ']'


def bench_lockstep_all(a, out: dict) -> None:
    """Unpinned, pinned and SCHED_FIFO lockstep runs, interleaved, separate processes then
    composed."""
    ncpu = len(os.sched_getaffinity(0))
    configs = {'unpinned': ({}, {})}
    if ncpu >= 2:
        configs['pinned'] = (PINNED, {})
    else:
        print(f'pinned lockstep runs skipped: this process may use {ncpu} CPU (needs 2)')
    from mm_common.thread_priority import refusal as fifo_refusal
    refusal = fifo_refusal(FIFO_PRIORITY)
    if refusal is None:
        configs['fifo'] = ({}, FIFO)
    else:
        print(f'SCHED_FIFO lockstep runs skipped: {refusal}')
    print(f'lockstep: mm-scenario run arm_wrist --duration {a.sim_seconds:g}, {a.repeats} runs '
          f'of each of {", ".join(configs)} interleaved; load average before {_loadavg()}')
    for name, (aff, prio) in configs.items():
        if aff or prio:
            for compose in (False, True):
                flags = ' '.join(
                    [f'--cpu-affinity {n}={c}' for n, c in aff.get(compose, {}).items()] +
                    [f'--thread-priority {n}={p}' for n, p in prio.get(compose, {}).items()])
                print(f'  {name} {"composed" if compose else "separate"}: {flags}')
    medians = {}
    for compose in (False, True):
        key = 'lockstep_compose' if compose else 'lockstep_processes'
        runs = {name: [] for name in configs}
        for _ in range(a.repeats):
            for name, (aff, prio) in configs.items():
                runs[name].append(bench_lockstep(a.sim_seconds, compose, aff.get(compose),
                                                 prio.get(compose)))
        out[key] = runs['unpinned'][0]                  # the line this benchmark always had
        print(f'{key}: {out[key]}')
        out[key + '_runs'] = runs
        rtf = {k: [r.get('real_time_factor') for r in v] for k, v in runs.items()}
        misses = {k: [r.get('deadline_misses') for r in v] for k, v in runs.items()}
        medians[compose] = {k: _median(v) for k, v in rtf.items()}
        lost = {k: [r.get('recording_lost') for r in v] for k, v in runs.items()}
        print(f'{key} RTF ' + ' | '.join(
            f'{k} {_fmt(rtf[k])} median {_fmt([medians[compose][k]])[1:-1]} (misses {misses[k]}, '
            f'recording lost {lost[k]})' for k in configs))
    rp, rc = medians[False]['unpinned'], medians[True]['unpinned']
    if rp and rc:
        print(f'ratio: lockstep RTF separate processes / composed {rp / rc:.2f}')
    for name in configs:
        if name == 'unpinned':
            continue
        parts = []
        for compose, label in ((False, 'separate'), (True, 'composed')):
            u, p = medians[compose]['unpinned'], medians[compose][name]
            parts.append(f'{label} {p / u:.2f}' if u and p else f'{label} n/a')
        print(f'ratio: lockstep RTF {name} / unpinned (medians) ' + '   '.join(parts))
    print(f'load average after {_loadavg()}')


def _loadavg() -> str:
    try:
        return ' '.join(f'{x:.2f}' for x in os.getloadavg())
    except OSError:
        return 'n/a'


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--ticks', type=int, default=3000, help='replayed ticks per path')
    ap.add_argument('--sim-seconds', type=float, default=3.0, help='lockstep run length [s]')
    ap.add_argument('--repeats', type=int, default=3,
                    help='lockstep runs of each configuration (unpinned, pinned, fifo interleaved)')
    ap.add_argument('--skip-lockstep', action='store_true')
    ap.add_argument('--all', action='store_true', help='also task_inverse and servo_scaling')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    variants = ['hybrid', 'dls'] + (['task_inverse', 'servo_scaling'] if a.all else [])
    out = {'compute': bench_compute(variants, a.ticks)}
    print('controller compute per tick [us] (ArmController.tick, no ROS), target p99 < 200:')
    for k, e in out['compute'].items():
        line = '  '.join(f'{r}: p50 {s["p50_us"]:.0f} p99 {s["p99_us"]:.0f} max {s["max_us"]:.0f} '
                         f'(n {s["n"]})' for r, s in e.items())
        print(f'  {k:22s} {line}')
    print('ratios, measured side by side in this run (hybrid / dls; p99 / the 1 ms period):')
    for path in sorted({k.split('/')[0] for k in out['compute']}):
        h, d = out['compute'].get(f'{path}/hybrid'), out['compute'].get(f'{path}/dls')
        if h and d:
            print(f'  {path:10s} hybrid/dls p50 {h["all"]["p50_us"] / d["all"]["p50_us"]:.2f}  '
                  f'p99 {h["all"]["p99_us"] / d["all"]["p99_us"]:.2f}   hybrid p99/period '
                  f'{h["all"]["p99_us"] / 1000.0:.2f}')
    if not a.skip_lockstep:
        bench_lockstep_all(a, out)
    if a.json:
        print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
