#!/usr/bin/env python3
"""CPU time per tick of the arm's ``unified`` mode (mm_arm_ctrl.unified_control), offline.

Runs :class:`mm_arm_ctrl.unified_control.UnifiedArmController` of the working tree and, side by
side in the same process, the one of a git revision (``--baseline``, default HEAD; its
``mobile_manipulator``, ``unified_control`` and ``controller`` modules are loaded from git) on the
same input sequence: arm joints swinging around the mm_multi_task start, the base driving and
turning, an EE target moving in ``odom`` with its feed-forward, a base target. Implementations
alternate over ``--rounds`` so that a shared machine's load hits both alike. Prints the CPU time
(``time.process_time``) per tick of each and the largest torque difference between them.

Usage (with ``scripts/env.sh`` sourced)::

    python scripts/unified_arm_bench.py --ticks 3000 --rounds 3
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _pkg in ('mm_common', 'mm_arm_ctrl'):
    sys.path.insert(0, str(ROOT / 'src' / _pkg))

#: (package, module, path): loaded from the baseline revision, imports between them rewired.
_BASELINE = (('mm_common', 'mobile_manipulator', 'src/mm_common/mm_common/mobile_manipulator.py'),
             ('mm_arm_ctrl', 'controller', 'src/mm_arm_ctrl/mm_arm_ctrl/controller.py'),
             ('mm_arm_ctrl', 'unified_control', 'src/mm_arm_ctrl/mm_arm_ctrl/unified_control.py'))


def load_baseline(rev: str):
    """The baseline's ``unified_control`` module (its model and controller modules too)."""
    names = {}
    for pkg, mod, path in _BASELINE:
        src = subprocess.run(['git', 'show', f'{rev}:{path}'], cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout
        for p2, m2 in names:
            new = names[(p2, m2)]
            src = src.replace(f'from {p2}.{m2} import', f'from {p2}.{new} import')
            if p2 == pkg:
                src = src.replace(f'from .{m2} import', f'from .{new} import')
        full = f'{pkg}._baseline_{mod}'
        spec = importlib.util.spec_from_loader(full, loader=None)
        module = importlib.util.module_from_spec(spec)
        module.__package__ = pkg
        sys.modules[full] = module
        exec(compile(src, f'{rev}:{path}', 'exec'), module.__dict__)
        names[(pkg, mod)] = f'_baseline_{mod}'
    return sys.modules['mm_arm_ctrl._baseline_unified_control']


def inputs(n: int, dt: float = 1e-3):
    """n ticks of (t, q, dq, base pose, base twist, EE target (p, R, v, a), base target)."""
    from mm_common.frames import rot_z
    q0 = np.array([0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415])
    amp = np.array([0.3, 0.1, 0.1, 0.2, 0.1, 0.2])
    w = np.array([0.7, 0.9, 1.1, 1.3, 0.5, 0.8])
    R_d = np.diag([1.0, -1.0, -1.0])
    out = []
    for i in range(n):
        t = 0.5 + i * dt
        q = q0 + amp * np.sin(w * t)
        dq = amp * w * np.cos(w * t)
        pose = np.array([0.1 * t, 0.05 * t, 0.2 * math.sin(0.3 * t)])
        twist = np.array([0.1, 0.05, 0.06 * math.cos(0.3 * t)])
        p_d = np.array([0.7 + 0.1 * t, -0.15, 0.75])
        v_d = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
        out.append((t, q, dq, pose, twist, (p_d, rot_z(0.0) @ R_d, v_d, np.zeros(6)),
                    (pose + np.array([0.02, 0.0, 0.0]), twist)))
    return out


def run(uc_module, seq, params) -> tuple[float, np.ndarray, int]:
    """(CPU s per tick, torques (n, 6), ticks on the unified law) of one implementation."""
    from mm_arm_ctrl.controller import TaskTarget
    ctl = uc_module.UnifiedArmController(params, 160.0, 7.2)
    TT = getattr(sys.modules[uc_module.__name__], 'TaskTarget', TaskTarget)
    taus = np.zeros((len(seq), 6))
    unified = 0
    prepared = []
    for t, q, dq, pose, twist, (p_d, R_d, v_d, a_d), (bp, bt) in seq:
        prepared.append((t, q, dq, uc_module.BaseMotion(t, pose, twist),
                         TT(t - 5e-3, p_d - v_d[:3] * 5e-3, R_d, v_d, a_d),
                         uc_module.BaseTarget(t - 5e-3, bp, bt)))
    c0 = time.process_time()
    for i, (t, q, dq, base, tg, bt) in enumerate(prepared):
        taus[i] = ctl.tick(t, q, dq, base, tg, bt)
        unified += ctl.law == uc_module.LAW_UNIFIED
    return (time.process_time() - c0) / len(seq), taus, unified


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--ticks', type=int, default=3000)
    ap.add_argument('--rounds', type=int, default=3)
    ap.add_argument('--baseline', default='HEAD', help='git revision to compare with')
    a = ap.parse_args(argv)
    from mm_arm_ctrl import unified_control as current
    from mm_arm_ctrl.params import ArmControllerParams
    params = ArmControllerParams(mode='unified', base_kp_per_s2=8.0, base_kv_per_s=4.0)
    base = load_baseline(a.baseline)
    seq = inputs(a.ticks)
    res = {'baseline': [], 'current': []}
    taus = {}
    for _ in range(a.rounds):
        for name, mod in (('baseline', base), ('current', current)):
            cpu, tau, n_u = run(mod, seq, params)
            res[name].append(cpu)
            taus[name] = tau
    for name, v in res.items():
        print(f'{name:9s} ({a.baseline if name == "baseline" else "working tree"}): '
              f'{1e6 * min(v):7.1f} us/tick min, {1e6 * float(np.median(v)):7.1f} median over '
              f'{a.rounds} rounds of {a.ticks} ticks')
    d = float(np.max(np.abs(taus['baseline'] - taus['current'])))
    print(f'ticks on the unified law: {n_u} of {a.ticks}; max |tau_current - tau_baseline| = '
          f'{d:.3g} N m')
    return 0


if __name__ == '__main__':
    sys.exit(main())
