"""Checks and plots of the Ch. 5 scenarios (mobile manipulation): mm_multi_task (Fig. 5.5-5.6).

Everything judged comes from the recording's ground truth: the tool pose
/sim/ground_truth/ee_pose, the base pose /sim/ground_truth/base_pose, the joint angles
/joint_states (Γ, regions, manipulability ratio |det J_w| / max of §5.4) and the commanded torques
/arm_effort_controller/commands. The coordinator's /motion_reference and /coordinator/state are
plotted and used for "s frozen" only.

mm_multi_task, variant ``unified`` (checks):

* ``goals_reached``: every goal due within the run (its nominal arrival by the trapezoidal speed
  law, the dwells, and 25 % margin, plus ``hold_s``, before the end) is reached: the ground-truth
  tool point within ``final_error_limit_m`` of it for ``hold_s`` without interruption;
* ``omega0_after_s``: from then on every |γ_k| stays above its β_k of the arm controller (the
  hybrid never leaves Ω0);
* ``min_ratio_after_transient``: manipulability ratio above ``ratio_min`` after ``transient_s``;
* ``max_torque_ratio``: commanded torques within the PUMA limits and finite.

Variant ``arm_only`` (base held), the honest failure: ``far_goals_reached`` is 0 (no goal beyond
the reach is reached) and ``s_change_last_5s_m`` < 1 cm (s frozen at the end).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mm_common.frames import yaw_from_quat_xyzw

from ..errors import EvaluationError
from .api import Check, Evaluation, RunData

EE_GT = '/sim/ground_truth/ee_pose'
BASE_GT = '/sim/ground_truth/base_pose'
REF = '/motion_reference'
COORD_STATE = '/coordinator/state'


def _trapezoid_duration(L: float, v: float, a: float) -> float:
    if L <= 0.0:
        return 0.0
    ta = v / a
    if a * ta * ta >= L:
        return 2.0 * math.sqrt(L / a)
    return 2.0 * ta + (L - v * ta) / v


def goal_reached_time(t: np.ndarray, p: np.ndarray, goal: np.ndarray, tol: float,
                      hold_s: float) -> float:
    """First time [s] the positions p (N, 3) stay within tol of goal for hold_s (nan: never)."""
    inside = np.linalg.norm(p - goal, axis=1) < tol
    start = None
    for i, ok in enumerate(inside):
        if ok and start is None:
            start = i
        elif not ok:
            start = None
        if start is not None and t[i] - t[start] >= hold_s:
            return float(t[start])
    return math.nan


def _goals(run: RunData) -> np.ndarray:
    g = [float(v) for v in run.params['coordinator']['goals_xyz_m']]
    return np.array(g).reshape(-1, 3)


def _ratio_and_region(run: RunData):
    from mm_arm_ctrl.params import ArmControllerParams
    from mm_common.puma560 import manipulability_ratio, singular_conditions
    msgs = [(t, list(m.position)) for t, m in run.messages('/joint_states')[::10]
            if len(m.position) == 6]
    if len(msgs) < 10:
        raise EvaluationError('/joint_states has too few messages to evaluate')
    tj = np.array([m[0] for m in msgs])
    qj = np.array([m[1] for m in msgs])
    gam = np.array([singular_conditions(q) for q in qj])
    ratio = np.array([manipulability_ratio(g) for g in gam])
    arm = run.params.get('arm_controller', {})
    betas = np.array([float(arm.get(k, getattr(ArmControllerParams, k)))
                      for k in ('beta_b_m', 'beta_i_m', 'beta_w')])
    return tj, gam, ratio, betas


def evaluate_mm_multi_task(run: RunData) -> Evaluation:
    """Checks of mm_multi_task (module docstring)."""
    from mm_common import puma560_params as P
    ev = Evaluation()
    S = run.settings
    tol = float(S.get('final_error_limit_m', 0.005))
    hold = float(S.get('hold_s', 1.0))
    te, pe, _ = run.poses(EE_GT)
    tb, pb, qb = run.poses(BASE_GT)
    if te.size < 10 or tb.size < 10:
        raise EvaluationError(f'{EE_GT} or {BASE_GT} has too few messages')
    goals = _goals(run)
    coord = run.params['coordinator']
    v, a = float(coord['speed_mps']), float(coord['accel_mps2'])
    dwell = float(coord.get('goal_dwell_s', 1.5))
    pts = np.vstack([pe[0], goals])
    nominal = np.cumsum([_trapezoid_duration(float(np.linalg.norm(d)), v, a) + dwell
                         for d in np.diff(pts, axis=0)]) - dwell
    t_end = float(te[-1])
    due = [i for i, tn in enumerate(nominal) if te[0] + 1.25 * tn + hold + 1.0 <= t_end]
    reached = [goal_reached_time(te, pe, g, tol, hold) for g in goals]
    ev.metrics['goals'] = goals.tolist()
    ev.metrics['goal_nominal_arrival_s'] = nominal.tolist()
    ev.metrics['goal_reached_at_s'] = reached
    ev.metrics['goals_due'] = len(due)
    err_final = [float(np.min(np.linalg.norm(pe - g, axis=1))) for g in goals]
    ev.metrics['goal_min_error_m'] = err_final
    reach0 = float(np.linalg.norm(pe[0, :2] - pb[0, :2]))
    far = [i for i, g in enumerate(goals) if np.linalg.norm(g[:2] - pb[0, :2]) > reach0 + 0.5]
    ev.metrics['far_goals'] = far
    tj, gam, ratio, betas = _ratio_and_region(run)
    tref, ref = _motion_reference(run)
    variant = run.variant or 'unified'
    if variant == 'arm_only':
        n_far = sum(1 for i in far if not math.isnan(reached[i]))
        ev.checks['far_goals_reached'] = Check(n_far, 0, '==', 'base held: no goal beyond the '
                                               "arm's reach is reached")
        late = tref >= tref[-1] - 5.0 if tref.size else np.zeros(0, bool)
        ds = float(np.ptp(ref[late, 0])) if late.any() else math.nan
        ev.checks['s_change_last_5s_m'] = Check(ds, 0.01, '<', 's frozen at the end')
    else:
        n_ok = sum(1 for i in due if not math.isnan(reached[i]))
        ev.checks['goals_reached'] = Check(n_ok, len(due), '>=', f'goals due within the run '
                                           f'(error < {tol} m held {hold} s)')
        ev.checks['goals_due'] = Check(len(due), 1, '>=', 'the run is long enough for a goal')
        after = tj >= float(S.get('omega0_after_s', 2.0))
        margin = np.min(np.abs(gam[after]) - betas, axis=0) if after.any() else np.full(3, -1.0)
        ev.metrics['min_margin_above_beta'] = margin.tolist()
        ev.checks['omega0_after_s'] = Check(float(np.min(margin)), 0.0, '>',
                                            'min over k of |gamma_k| - beta_k after omega0_after_s')
        tr = tj >= float(S.get('transient_s', 2.0))
        ev.checks['min_ratio_after_transient'] = Check(
            float(np.min(ratio[tr])) if tr.any() else math.nan, float(S.get('ratio_min', 0.09)),
            '>', 'manipulability ratio |det J_w| / max from /joint_states')
    cmds = [list(m.data) for _, m in run.messages('/arm_effort_controller/commands')
            if len(m.data) == 6]
    tau = np.array(cmds).reshape(-1, 6)
    lim = P.TORQUE_LIMITS_NM
    tmax = float(np.max(np.abs(tau) / lim)) if tau.size and np.all(np.isfinite(tau)) else math.inf
    ev.checks['max_torque_ratio'] = Check(tmax, 1.0, '<=', 'commanded |tau| / PUMA limit')
    ev.metrics['min_ratio'] = float(np.min(ratio))
    ev.metrics['base_travel_m'] = float(np.sum(np.linalg.norm(np.diff(pb[:, :2], axis=0), axis=1)))
    ev.metrics['ee_travel_m'] = float(np.sum(np.linalg.norm(np.diff(pe, axis=0), axis=1)))
    _plots(run, te, pe, tb, pb, qb, goals, tj, ratio, tref, ref, float(S.get('ratio_min', 0.09)))
    return ev


def _motion_reference(run: RunData):
    msgs = run.messages(REF)
    if not msgs:
        return np.zeros(0), np.zeros((0, 3))
    return (np.array([m[0] for m in msgs]),
            np.array([[m[1].vector.x, m[1].vector.y, m[1].vector.z] for m in msgs]))


def ee_in_base(pe: np.ndarray, te: np.ndarray, tb: np.ndarray, pb: np.ndarray, qb: np.ndarray):
    """The tool point in base_link (N, 3) at the EE stamps (base pose at the same stamp)."""
    yaw = yaw_from_quat_xyzw(qb)
    j = np.clip(np.searchsorted(tb, te), 0, tb.size - 1)
    c, s = np.cos(yaw[j]), np.sin(yaw[j])
    d = pe - pb[j]
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)


def _plots(run, te, pe, tb, pb, qb, goals, tj, ratio, tref, ref, ratio_min) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(run.plots_dir)
    fig, ax = plt.subplots(1, 1, figsize=(6, 6))
    ax.plot(pe[:, 0], pe[:, 1], label='EE (ground truth)')
    ax.plot(pb[:, 0], pb[:, 1], '--', label='base centre')
    ax.plot(goals[:, 0], goals[:, 1], 'k*', ms=10, label='goals')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.axis('equal')
    ax.legend()
    ax.set_title('EE and base paths in the world (cf. Fig. 5.5)')
    fig.tight_layout()
    fig.savefig(out / 'paths_world.png', dpi=100)
    plt.close(fig)
    eb = ee_in_base(pe, te, tb, pb, qb)
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    for i, n in enumerate('xyz'):
        axes[i].plot(te, eb[:, i])
        axes[i].set_ylabel(f'{n} in base [m]')
    axes[-1].set_xlabel('t [s]')
    axes[0].set_title('EE in the base frame')
    fig.tight_layout()
    fig.savefig(out / 'ee_in_base.png', dpi=100)
    plt.close(fig)
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(tj, ratio)
    axes[0].axhline(ratio_min, color='r', ls='--', label='minimum')
    axes[0].set_ylabel('|det J_w| / max')
    axes[0].legend()
    axes[0].set_title('Manipulability, s and ds/dt (cf. Fig. 5.6)')
    if tref.size:
        axes[1].plot(tref, ref[:, 0])
        axes[2].plot(tref, ref[:, 1])
    axes[1].set_ylabel('s [m]')
    axes[2].set_ylabel('ds/dt [m/s]')
    axes[2].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(out / 'manipulability_s.png', dpi=100)
    plt.close(fig)
    tc, ch = run.named(COORD_STATE)
    if tc.size and 'r' in ch:
        fig, ax = plt.subplots(1, 1, figsize=(7, 2.5))
        ax.step(tc, ch['r'], where='post')
        ax.set_ylabel('r')
        ax.set_xlabel('t [s]')
        fig.tight_layout()
        fig.savefig(out / 'r.png', dpi=100)
        plt.close(fig)
