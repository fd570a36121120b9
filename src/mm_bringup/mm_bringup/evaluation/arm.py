"""Checks and plots of the arm scenarios (Ch. 4): arm_boundary, arm_interior, arm_interior_wrist,
arm_wrist.

Every number comes from the recording:

* singular conditions γ_b, γ_i, γ_w from the recorded /joint_states (computed from q here, not
  taken from the controller);
* switches (m7, m8 and the γ at each switch) from /arm_controller/state;
* task error: /sim/ground_truth/ee_pose (world) brought into arm_base with
  /sim/ground_truth/base_pose and the arm mount, against the commanded path /ee_target at the
  same sim stamp;
* torques from /arm_effort_controller/commands; the gravity part g(q) from the model at the
  matching joint state.

"During the passage" means from the first time the recorded configuration comes within α + δ of
the targeted singularity (Ω2 and its dwell band, where the hybrid and dls differ; in Ω1 they run
the same law) to 0.3 s after it last leaves it (or the end of the run). A hybrid run of a
``--variant all`` invocation gets the dls run of that invocation from the runner
(``run.baseline``; the arm scenarios' ``baseline_variant: dls``) and with it the side-by-side
numbers, and the checks that it is lower than dls where dls does not complete the path
(:func:`_compare_with_dls`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import EvaluationError
from .api import Check, Evaluation, RunData

GT_EE = '/sim/ground_truth/ee_pose'
GT_BASE = '/sim/ground_truth/base_pose'
TARGET = '/ee_target'
STATE = '/arm_controller/state'
CMD = '/arm_effort_controller/commands'
COORD_STATE = '/coordinator/state'

#: Which conditions each scenario targets (indices into Γ = (γ_b, γ_i, γ_w)).
TARGETS = {'boundary': (0,), 'interior': (1,), 'wrist': (2,), 'interior_wrist': (1, 2)}
COND_NAMES = ('gamma_b', 'gamma_i', 'gamma_w')
PASSAGE_TAIL_S = 0.3
#: "Completes the path": position error at the end [m], unless the scenario sets
#: final_error_limit_m (:func:`final_error_limit_m`).
DEFAULT_FINAL_ERROR_LIMIT_M = 0.005
#: The comparisons with dls accept the hybrid up to this factor (1e-6 relative): where both
#: maxima fall before the switch (where the two run the same law) they are equal by construction.
DLS_COMPARISON_TOL = 1.0 + 1e-6
#: The variant the hybrid is compared against (the arm scenarios' baseline_variant).
BASELINE_VARIANT = 'dls'


def final_error_limit_m(settings: dict) -> float:
    """The scenario's final_error_limit_m [m], else :data:`DEFAULT_FINAL_ERROR_LIMIT_M`."""
    return float(settings.get('final_error_limit_m', DEFAULT_FINAL_ERROR_LIMIT_M))


def _arm_params(run: RunData):
    from mm_arm_ctrl.params import ArmControllerParams
    return run.node_params('arm_controller', ArmControllerParams)


def _quat_angle(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    d = np.abs(np.sum(qa * qb, axis=1)) / (np.linalg.norm(qa, axis=1) * np.linalg.norm(qb, axis=1))
    return 2.0 * np.arccos(np.clip(d, -1.0, 1.0))


def _nearest(t_src: np.ndarray, t_query: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t_src, t_query), 1, max(len(t_src) - 1, 1))
    left = t_src[i - 1]
    right = t_src[np.minimum(i, len(t_src) - 1)]
    return np.where(np.abs(t_query - left) <= np.abs(right - t_query), i - 1, i)


def ee_in_arm_base(run: RunData):
    """(t, p (N, 3), quat xyzw (N, 4)) of the ground-truth tool point in arm_base."""
    from mm_common.frames import (matrix_from_quat_xyzw, quat_xyzw_from_matrix, rot_z,
                                  yaw_from_quat_xyzw)
    from mm_common.puma560 import MOUNT_XYZ_IN_BASE, MOUNT_YAW_IN_BASE
    t, p, q = run.poses(GT_EE)
    if t.size < 3:
        raise EvaluationError(f'{GT_EE} has {t.size} messages: nothing to evaluate')
    tb, pb, qb = run.poses(GT_BASE)
    if tb.size:
        j = _nearest(tb, t)
        bx, by, byaw = pb[j, 0], pb[j, 1], yaw_from_quat_xyzw(qb[j])
    else:
        bx = by = byaw = np.zeros(t.size)
    mount = np.array(MOUNT_XYZ_IN_BASE)
    out_p = np.zeros_like(p)
    out_q = np.zeros_like(q)
    for k in range(t.size):
        R_wa = rot_z(byaw[k]) @ rot_z(MOUNT_YAW_IN_BASE)
        o_wa = np.array([bx[k], by[k], 0.0]) + rot_z(byaw[k]) @ mount
        out_p[k] = R_wa.T @ (p[k] - o_wa)
        out_q[k] = quat_xyzw_from_matrix(R_wa.T @ matrix_from_quat_xyzw(q[k]))
    return t, out_p, out_q


def is_bridge_joint_state(m) -> bool:
    """Whether a sensor_msgs/JointState is one the bridge could have sent: joint1..joint6 in
    that order, six finite positions and velocities within the bounds of
    :func:`mm_common.ros.validation.joint_state_problem`, no effort or six finite ones."""
    from mm_common.ros.validation import joint_state_problem
    from mm_common.topics import ARM_JOINT_NAMES
    return (tuple(m.name) == ARM_JOINT_NAMES and len(m.effort) in (0, 6)
            and not joint_state_problem(m.name, m.position, m.velocity, ARM_JOINT_NAMES)
            and all(math.isfinite(v) for v in m.effort))


def joint_states_of_bridge(run: RunData) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   np.ndarray, int]:
    """(t, q, dq, effort, skipped) of the valid /joint_states samples only.

    A recording can hold samples of other publishers (a fault scenario's malformed messages:
    NaN, Inf, wrong sizes or names, huge values); the samples the bridge publishes are joint1..
    joint6 in that order, six finite positions, velocities and efforts within the bounds of
    :func:`mm_common.ros.validation.joint_state_problem`. The others are skipped and counted,
    and of two valid samples with one stamp the first is kept.
    """
    t, q, dq, e, seen = [], [], [], [], set()
    msgs = run.messages('/joint_states')
    for ts, m in msgs:
        if ts in seen or not is_bridge_joint_state(m):
            continue
        seen.add(ts)
        t.append(ts)
        q.append(list(m.position))
        dq.append(list(m.velocity))
        e.append(list(m.effort))
    skipped = len(msgs) - len(t)
    return (np.array(t), np.array(q).reshape(-1, 6), np.array(dq).reshape(-1, 6),
            np.array(e) if all(len(x) == 6 for x in e) and e else np.zeros((0,)), skipped)


def valid_targets(run: RunData, topic: str = TARGET):
    """(t, xyz (N, 3), quat xyzw (N, 4), skipped) of the valid /ee_target poses (arm_base,
    finite, unit-able quaternion, within reach: the arm controller's own check), the others
    (a fault scenario's malformed messages) skipped and counted."""
    from mm_common.ros.validation import ARM_TARGET_REACH_M, pose_problem, xyz, xyzw
    t, p, q = [], [], []
    msgs = run.messages(topic)
    for ts, m in msgs:
        if pose_problem(xyz(m.pose.position), xyzw(m.pose.orientation), m.header.frame_id,
                        'arm_base', ARM_TARGET_REACH_M) is None:
            t.append(ts)
            p.append(xyz(m.pose.position))
            q.append(xyzw(m.pose.orientation))
    return (np.array(t), np.array(p).reshape(-1, 3), np.array(q).reshape(-1, 4),
            len(msgs) - len(t))


def valid_target_twists(run: RunData, topic: str = TARGET + '/twist'):
    """(t, (N, 6), skipped) of the valid /ee_target/twist feed-forwards (arm_base, finite,
    within the bounds of :func:`mm_common.ros.validation.twist_problem`)."""
    from mm_common.ros.validation import twist_problem, xyz
    t, out = [], []
    msgs = run.messages(topic)
    for ts, m in msgs:
        lin, ang = xyz(m.twist.linear), xyz(m.twist.angular)
        if twist_problem(lin, ang, m.header.frame_id, 'arm_base') is None:
            t.append(ts)
            out.append(list(lin) + list(ang))
    return np.array(t), np.array(out).reshape(-1, 6), len(msgs) - len(t)


def _applied_torques(tj: np.ndarray, qj: np.ndarray, ej: np.ndarray, tc: np.ndarray,
                     tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, q, τ): each torque the bridge applied with the joint state it was computed from.

    /joint_states' effort at step k (the torque applied over the step that led to it) goes with
    the state at k − 1. Without efforts in /joint_states (another bridge), the commands are
    paired with the nearest state by the recorder's log time instead (±1 step).
    """
    if ej.ndim == 2 and ej.shape == qj.shape and ej.shape[0] >= 2:
        return tj[:-1], qj[:-1], ej[1:]
    jc = _nearest(tj, tc)
    return tc, qj[jc], tau


def switch_events(t: np.ndarray, ch: dict, name: str) -> list[dict]:
    """Transitions of the switching variable ``name`` (m7 or m8) with the γ's at that tick."""
    m = ch.get(name)
    if m is None or m.size < 2:
        return []
    idx = np.nonzero(np.diff(m) != 0)[0] + 1
    return [{'t_s': float(t[i]), 'to': int(round(m[i])), 'var': name,
             **{c: float(ch[c][i]) for c in COND_NAMES}} for i in idx]


def evaluate_arm(run: RunData) -> Evaluation:
    """Checks of one arm run, hybrid or a baseline (docs/mm_arm_ctrl.md, Evaluation)."""
    from mm_arm_ctrl.singularity import singular_conditions
    from mm_common import puma560_params as P
    from mm_common.puma560 import build_model
    import pinocchio as pin

    ev = Evaluation()
    S = run.settings
    target = str(S.get('target_singularity', 'boundary'))
    conds = TARGETS[target]
    prm = _arm_params(run)
    alphas, betas, delta = prm.alphas, prm.betas, prm.delta
    variant = run.variant or prm.variant

    # --- configuration from the recorded joint states
    tj, qj, _, ej, skipped = joint_states_of_bridge(run)
    if skipped:
        ev.metrics['joint_states_skipped'] = skipped
    if tj.size < 10:
        raise EvaluationError('/joint_states has too few messages to evaluate')
    gam = np.array([singular_conditions(q) for q in qj])               # (N, 3)
    for c in conds:
        mn = float(np.min(np.abs(gam[:, c])))
        ev.checks[f'enters_region_{COND_NAMES[c]}'] = Check(
            mn, alphas[c], '<', f'min |{COND_NAMES[c]}| from /joint_states below alpha')
        ev.metrics[f'min_abs_{COND_NAMES[c]}'] = mn
    # The passage: while a targeted |γ| is inside α + δ (Ω2 and its dwell band), until the end
    # of the run when the path ends there, plus PASSAGE_TAIL_S after leaving (switch-out transient).
    near = np.any([np.abs(gam[:, c]) < alphas[c] + delta for c in conds], axis=0)
    if near.any():
        t_pass = (float(tj[near][0]), min(float(tj[near][-1]) + PASSAGE_TAIL_S, float(tj[-1])))
    else:
        t_pass = (float(tj[0]), float(tj[-1]))
    ev.metrics['passage_window_s'] = list(t_pass)

    # --- task error: ground truth vs commanded path
    te, pe, qe = ee_in_arm_base(run)
    tt, pt, qt, skipped = valid_targets(run)
    if skipped:
        ev.metrics['ee_target_skipped'] = skipped
    if tt.size < 2:
        raise EvaluationError(f'{TARGET} has {tt.size} messages: no commanded path')
    j = np.clip(np.searchsorted(tt, te, side='right') - 1, 0, tt.size - 1)
    pd = pt[j].copy()
    tw_t, tw, skipped = valid_target_twists(run)
    if skipped:
        ev.metrics['ee_target_twist_skipped'] = skipped
    if tw_t.size:            # the commanded path at the ground-truth stamp (targets may be decimated)
        k = _nearest(tw_t, tt[j])
        same = np.abs(tw_t[k] - tt[j]) < 1e-6
        pd += np.where(same[:, None], tw[k, :3] * (te - tt[j])[:, None], 0.0)
    valid = te >= tt[0]
    err = np.linalg.norm(pe - pd, axis=1)
    rerr = _quat_angle(qe, qt[j])
    in_pass = valid & (te >= t_pass[0]) & (te <= t_pass[1])
    if not in_pass.any():
        in_pass = valid
    ev.metrics['max_pos_err_m'] = float(np.max(err[valid]))
    ev.metrics['max_pos_err_passage_m'] = float(np.max(err[in_pass]))
    ev.metrics['max_rot_err_rad'] = float(np.max(rerr[valid]))
    ev.metrics['max_rot_err_passage_rad'] = float(np.max(rerr[in_pass]))
    ev.metrics['final_pos_err_m'] = float(err[-1])
    ev.metrics['final_rot_err_rad'] = float(rerr[-1])
    ev.metrics['rms_pos_err_m'] = float(np.sqrt(np.mean(err[valid] ** 2)))
    # While holding the end point (from the coordinator's first done = 1 to the end of the run):
    # the boundary path ends at the singularity and stays there (Fig. 4.6/4.7 compare this part).
    # Reported (and side by side with dls), not a check.
    tcs, cch = run.named(COORD_STATE)
    reports_done = bool(tcs.size) and 'done' in cch
    done = reports_done and bool((cch['done'] > 0.5).any())
    if reports_done:
        # a run shorter than its path (a slower --set speed, a farther --set start) proves
        # neither the crossing's end nor "completes the path": say so instead of passing on it
        ev.checks['path_finished_in_run'] = Check(
            1.0 if done else 0.0, 1.0, '==', 'the coordinator reported the end of the path '
            'before the run ended (a slower or longer path needs a longer --duration)')
    if done:
        t_done = float(tcs[np.argmax(cch['done'] > 0.5)])
        hold = valid & (te >= t_done)
        if hold.any():
            ev.metrics['holding_end_window_s'] = [t_done, float(te[-1])]
            ev.metrics['max_pos_err_holding_end_m'] = float(np.max(err[hold]))
            ev.metrics['max_rot_err_holding_end_rad'] = float(np.max(rerr[hold]))

    # --- torques
    tc, tau = run.float_arrays(CMD)
    lim = P.TORQUE_LIMITS_NM * prm.torque_limit_scale
    if tau.size == 0:
        raise EvaluationError(f'{CMD} has no messages')
    finite = bool(np.all(np.isfinite(tau)))
    ratio = float(np.max(np.abs(np.nan_to_num(tau, nan=np.inf)) / lim))
    ev.checks['torques_finite'] = Check(1.0 if finite else 0.0, 1.0, '==', 'every command finite')
    ev.checks['torques_within_limits'] = Check(ratio, 1.0 + 1e-9, '<=',
                                               'max |tau_i| / limit_i over the run')
    ev.metrics['peak_torque_nm'] = np.round(np.max(np.abs(tau), axis=0), 3).tolist()
    ev.metrics['peak_torque_ratio'] = ratio
    # The passage torques from /joint_states: its effort at step k is the torque applied over
    # the step before, the command computed from the state at k - 1, so each is paired with
    # that state's q and time. Both are stamped, so the pairing is exact and the numbers repeat
    # to the bit; the command topic has no header, and its log time (the recorder's /clock at
    # receipt) lands on t_{k-1} or t_k depending on which message the recorder saw first.
    ta, qa, taua = _applied_torques(tj, qj, ej, tc, tau)
    model = build_model(prm.tool_offset_m, True, prm.payload_mass_kg, prm.payload_com_m)
    data = model.createData()
    g = np.array([pin.computeGeneralizedGravity(model, data, q) for q in qa])
    dyn = taua - g
    cp = (ta >= t_pass[0]) & (ta <= t_pass[1])
    if not cp.any():
        cp = np.ones(ta.size, bool)
    ev.metrics['peak_torque_passage_nm'] = float(np.max(np.abs(taua[cp])))
    ev.metrics['peak_nongravity_torque_passage_nm'] = float(np.max(np.abs(dyn[cp])))
    ev.metrics['rms_nongravity_torque_passage_nm'] = float(np.sqrt(np.mean(dyn[cp] ** 2)))

    # --- switching (controller state)
    ts, ch = run.named(STATE)
    switches = switch_events(ts, ch, 'm7') + switch_events(ts, ch, 'm8') if ts.size else []
    switches.sort(key=lambda e: e['t_s'])
    ev.metrics['switches'] = switches
    if ts.size and 'tick_us' in ch:
        tick = ch['tick_us'][ch['tick_us'] > 0]
        if tick.size:
            ev.metrics['node_tick_us'] = {'p50': float(np.percentile(tick, 50)),
                                          'p99': float(np.percentile(tick, 99)),
                                          'max': float(np.max(tick))}
    if variant == 'hybrid':
        ins = [e for e in switches if e['to'] == 1]
        outs = [e for e in switches if e['to'] == 0]
        ev.checks['switches_to_joint_level'] = Check(len(ins), 1, '>=',
                                                     'at least one switch into joint level')
        if ins:
            margin_in = max(min(abs(e[COND_NAMES[c]]) / alphas[c] for c in range(3)) for e in ins)
            ev.checks['switch_in_inside_alpha'] = Check(
                margin_in, 1.0, '<', 'max over switch-ins of min_c |gamma_c|/alpha_c (< 1: in Omega2)')
        if outs:
            margin_out = min(_out_margin(e, alphas, delta) for e in outs)
            ev.checks['switch_out_beyond_dwell_band'] = Check(
                margin_out, -1e-9, '>=', 'min over switch-outs of |gamma| - (alpha + delta) of the '
                'released condition(s) (>= 0: hysteresis of the dwell band)')
        per_var = {}
        for e in switches:
            per_var.setdefault(e['var'], []).append(e['t_s'])
        most = max((len(v) for v in per_var.values()), default=0)
        ev.checks['at_most_two_switches_per_passage'] = Check(most, 2, '<=',
                                                              'transitions of m7 and of m8')
        gaps = [b - a for v in per_var.values() for a, b in zip(v[:-1], v[1:])]
        ev.checks['no_chattering'] = Check(min(gaps) if gaps else math.inf, 0.05, '>=',
                                           'shortest time between two switches of one variable [s]')
        limit = final_error_limit_m(S)
        ev.checks['completes_path'] = Check(float(err[-1]), limit, '<=',
                                            'position error at the end of the run [m]')
        _compare_with_dls(run, ev, limit)
    _plots(run, tj, gam, te, pe, tt, pt, pd, ts, ch, tc, tau, lim, alphas, betas, delta, variant)
    return ev


def _out_margin(e: dict, alphas, delta) -> float:
    if e['var'] == 'm7':
        return min(abs(e['gamma_b']) - (alphas[0] + delta), abs(e['gamma_i']) - (alphas[1] + delta))
    return abs(e['gamma_w']) - (alphas[2] + delta)


def dls_completes(dls_metrics: dict, limit_m: float) -> bool:
    """Whether a dls run completed its path: it finished the path within the run and ended
    within the scenario's final error limit (the hybrid's completes_path and
    path_finished_in_run, applied to dls's metrics.json)."""
    m = dls_metrics.get('metrics', {})
    finished = dls_metrics.get('checks', {}).get('path_finished_in_run', {}).get('ok', True)
    err = m.get('final_pos_err_m')
    return bool(finished) and err is not None and float(err) <= limit_m


def _compare_with_dls(run: RunData, ev: Evaluation, limit_m: float) -> None:
    """Side by side with the dls run of the same invocation (``run.baseline``, handed over by
    the runner; none in a single-variant run).

    The hybrid must beat dls where dls cannot do the job: if dls does not complete the path
    (the seed's Fig. 4.6 and 4.8), the hybrid's passage error and peak torque must be lower
    (checks ``lower_passage_error_than_dls``, ``lower_peak_torque_than_dls``). Where dls
    completes too, the same two comparisons are in ``ev.reported`` (metrics.json's
    ``reported``), not checks: on the crossings dls can follow, both peaks are set by joint 1's
    Coulomb friction (26 N m) and which law is lower flips with the friction compensation's
    settings, for dls as much as for the hybrid (docs/mm_arm_ctrl.md, "The comparison with
    dls"). The hybrid's advantage is checked over the family of paths instead
    (``scripts/arm_variation_sweep.py``: it completes every variation and its worst case is
    below dls's).
    """
    base = run.baseline
    if base is None or base.variant != BASELINE_VARIANT:
        ev.metrics['comparison_with_dls'] = ('no dls run in this invocation '
                                             '(mm-scenario run --variant all)')
        return
    dls = base.metrics
    m = dls.get('metrics', {})
    h = ev.metrics
    side = {}
    for k in ('max_pos_err_passage_m', 'max_rot_err_passage_rad', 'max_pos_err_holding_end_m',
              'max_rot_err_holding_end_rad', 'final_pos_err_m',
              'peak_torque_passage_nm', 'peak_nongravity_torque_passage_nm',
              'rms_nongravity_torque_passage_nm'):
        if k in m:
            side[k] = {'hybrid': h.get(k), 'dls': m[k]}
    tol = DLS_COMPARISON_TOL
    completes = dls_completes(dls, limit_m)
    side['dls_completes_path'] = completes
    lower = {}
    if 'max_pos_err_passage_m' in m:
        lower['lower_passage_error_than_dls'] = Check(
            h['max_pos_err_passage_m'], float(m['max_pos_err_passage_m']) * tol, '<=',
            'max task position error during the passage [m], hybrid vs dls (limit = dls)')
    if 'peak_nongravity_torque_passage_nm' in m:
        lower['lower_peak_torque_than_dls'] = Check(
            h['peak_nongravity_torque_passage_nm'],
            float(m['peak_nongravity_torque_passage_nm']) * tol, '<=',
            'peak |tau - g(q)| during the passage [N m], hybrid vs dls (limit = dls; the gravity '
            'part depends only on where each arm is)')
    ev.metrics['comparison_with_dls'] = side
    if completes:
        ev.reported.update(lower)
    else:
        ev.checks.update(lower)


def _plots(run, tj, gam, te, pe, tt, pt, pd, ts, ch, tc, tau, lim, alphas, betas, delta,
           variant) -> None:
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(run.plots_dir)
    joint = None
    if ts.size and 'm_s2' in ch:
        joint = ch['m_s2'] > 0.5

    def shade(ax):
        if joint is None or not joint.any():
            return
        edges = np.diff(np.concatenate([[0], joint.astype(int), [0]]))
        for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
            ax.axvspan(ts[a], ts[min(b, len(ts) - 1)], color='orange', alpha=0.15, lw=0)

    # Fig. 4.6–4.11 style: desired (dashed) and actual (solid) x, y, z.
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    for i, lab in enumerate('xyz'):
        ax = axes[i]
        ax.plot(tt, pt[:, i], 'k--', lw=1, label='desired')
        ax.plot(te, pe[:, i], 'b-', lw=1, label='actual')
        ax.set_ylabel(f'{lab} [m]')
        shade(ax)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc='best', fontsize=8)
    axes[3].plot(te, 1000 * np.linalg.norm(pe - pd, axis=1), 'r-', lw=1)
    axes[3].set_ylabel('|error| [mm]')
    axes[3].set_xlabel('t [s]')
    shade(axes[3])
    axes[3].grid(True, alpha=0.3)
    fig.suptitle(f'{run.scenario.get("scenario", "arm")} [{variant}]: tool point in arm_base '
                 '(shaded: joint level)', fontsize=10)
    fig.tight_layout()
    fig.savefig(out / 'ee_path.png', dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    for c in range(3):
        ax = axes[c]
        ax.plot(tj, gam[:, c], 'b-', lw=1)
        for v, st in ((alphas[c], 'r--'), (alphas[c] + delta, 'm:'), (betas[c], 'g-.')):
            ax.axhline(v, color=st[0], ls=st[1:], lw=0.8)
            ax.axhline(-v, color=st[0], ls=st[1:], lw=0.8)
        ax.set_ylabel(COND_NAMES[c] + (' [m]' if c < 2 else ''))
        shade(ax)
        ax.grid(True, alpha=0.3)
    if ts.size:
        axes[3].plot(ts, ch.get('m7', np.zeros(ts.size)), 'r-', label='m7')
        axes[3].plot(ts, ch.get('m8', np.zeros(ts.size)) * 0.9, 'b-', label='m8 (x0.9)')
        axes[3].plot(ts, ch.get('m_s1', np.zeros(ts.size)) * 0.8, 'g-', label='m_s1 (x0.8)')
        axes[3].legend(loc='best', fontsize=8)
    axes[3].set_ylabel('switching')
    axes[3].set_xlabel('t [s]')
    fig.suptitle('singular conditions from /joint_states (alpha red, alpha+delta magenta, '
                 'beta green)', fontsize=9)
    fig.tight_layout()
    fig.savefig(out / 'singular_conditions.png', dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(1, 1, figsize=(7, 3.5))
    for i in range(6):
        ax.plot(tc, tau[:, i] / lim[i], lw=0.8, label=f'joint{i + 1}')
    ax.axhline(1, color='k', lw=0.6)
    ax.axhline(-1, color='k', lw=0.6)
    ax.set_ylabel('tau / limit')
    ax.set_xlabel('t [s]')
    ax.legend(ncol=6, fontsize=7, loc='lower center')
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / 'torques.png', dpi=100)
    plt.close(fig)
