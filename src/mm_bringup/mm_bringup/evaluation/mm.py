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
* ``max_torque_ratio``: commanded torques within the PUMA limits and finite;
* ``min_joint_limit_margin_rad``: every joint stays more than ``joint_margin_min_rad`` from its
  limit over the whole run (the arm never reaches a stop; every Ch. 5 scenario).

Variant ``arm_only`` (base held), the honest failure: ``far_goals_reached`` is 0 (no goal beyond
the reach is reached) and ``s_change_last_5s_m`` < 1 cm (s frozen at the end).

mm_teleop (Fig. 5.7-5.8), the joystick as recorded on /joy and mapped as the coordinator maps it
(:func:`mm_coordinator.teleop.joy_to_velocity`, its parameters from the run):

* ``ee_distance_m``: the ground-truth tool point's path length in the world >= ``ee_distance_min_m``;
* ``velocity_rms_error_mps``: RMS of |v_EE − v_commanded| over the pressed intervals, each from
  ``settle_s`` after its command change (v_EE by differences of the ground truth);
* ``rest_speed_after_release_mps``: after each release, from ``rest_after_s`` on until the next
  press (or the end), the EE speed stays below ``rest_speed_mps``;
* ``still_after_release_s``: after each release the EE speed stays below ``still_speed_mps``
  (5 mm/s) from at most ``still_within_s`` on (docs/mm_coordinator.md gives the reasons for both
  speed thresholds);
* ``motion_after_release_m``: the EE moves less than ``release_motion_limit_m`` from where it was
  at the release over that interval;
* ``min_ratio_after_transient`` and ``max_torque_ratio`` as for mm_multi_task.

mm_teleop_blocked (Fig. 5.9), the base blocked over [``block_start_s``, ``block_end_s``) and
from ``reblock_s`` on (the bridge's weld; the times from the settings):

* variant ``non_time``: ``s_change_end_of_block_m`` and ``s_change_end_of_reblock_m`` (s over the
  last ``frozen_window_s`` of each blocked interval, from /motion_reference) below
  ``s_frozen_limit_m``: s stopped once manipulability reached its minimum; ``min_ratio_blocked``
  above ``ratio_floor`` (the arm never singular); ``ratio_recovery_s``: after the release the ratio
  is back above the coordinator's ``ratio_slow`` within ``recover_limit_s``; ``s_resumed_m``: s
  advances by ``s_resume_min_m`` or more between the release and the re-block;
* variant ``time_based`` (s = time, recorded beside it): ``s_change_while_blocked_m`` > 0.1 m
  (s runs on while the base is held);
* both: ``max_torque_ratio`` (finite and within the PUMA limits).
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


def _torque_ratios(run: RunData) -> np.ndarray:
    """|τ| / PUMA limit of /arm_effort_controller/commands, (N, 6)."""
    from mm_common import puma560_params as P
    cmds = [list(m.data) for _, m in run.messages('/arm_effort_controller/commands')
            if len(m.data) == 6]
    return np.abs(np.array(cmds).reshape(-1, 6)) / P.TORQUE_LIMITS_NM


def _max_torque_ratio(run: RunData) -> float:
    """max |τ| / PUMA limit of /arm_effort_controller/commands (inf if any is not finite)."""
    tau = _torque_ratios(run)
    if not tau.size or not np.all(np.isfinite(tau)):
        return math.inf
    return float(np.max(tau))


def _torque_at_clamp_share(run: RunData) -> float:
    """Share of the commands with some joint at its torque limit (the clamp), reported: the
    commands are clamped, so max_torque_ratio alone cannot show saturation."""
    tau = _torque_ratios(run)
    return float(np.mean(np.any(tau >= 0.999, axis=1))) if tau.size else math.nan


def _joint_limit_margin(run: RunData) -> tuple[float, int]:
    """(min over the run and the joints of the distance of q to its limit [rad], that joint 1..6)
    from /joint_states (the PUMA's joint limits, mm_common.puma560_params)."""
    from mm_common import puma560_params as P
    _, q = run.joint_states()[:2]
    lo, hi = P.joint_limits()
    m = np.min(np.minimum(q - lo, hi - q), axis=0)
    return float(np.min(m)), int(np.argmin(m)) + 1


def _arm_limit_checks(ev: Evaluation, run: RunData) -> None:
    ev.metrics['torque_at_clamp_share'] = _torque_at_clamp_share(run)
    margin, joint = _joint_limit_margin(run)
    ev.metrics['joint_limit_margin_joint'] = joint
    ev.checks['min_joint_limit_margin_rad'] = Check(
        margin, float(run.settings.get('joint_margin_min_rad', 0.05)), '>',
        'min distance of any joint to its limit over the run (the arm never at a stop)')


def evaluate_mm_multi_task(run: RunData) -> Evaluation:
    """Checks of mm_multi_task (module docstring)."""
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
    ev.checks['max_torque_ratio'] = Check(_max_torque_ratio(run), 1.0, '<=',
                                          'commanded |tau| / PUMA limit')
    _arm_limit_checks(ev, run)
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
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(run.plots_dir)
    fig, ax = plt.subplots(1, 1, figsize=(6, 6))
    ax.plot(pe[:, 0], pe[:, 1], label='EE (ground truth)')
    ax.plot(pb[:, 0], pb[:, 1], '--', label='base centre')
    if goals.size:
        ax.plot(goals[:, 0], goals[:, 1], 'k*', ms=10, label='goals')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.axis('equal')
    ax.legend()
    ax.set_title(f'EE and base paths in the world (cf. {run.scenario.get("figure", "Ch. 5")})')
    fig.tight_layout()
    fig.savefig(out / 'paths_world.png', dpi=100)
    plt.close(fig)
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)      # plots (a), (b)
    for i, n in enumerate('xy'):
        axes[i].plot(te, pe[:, i], label='EE')
        axes[i].plot(tb, pb[:, i], '--', label='base')
        axes[i].set_ylabel(f'{n} in odom [m]')
    axes[0].legend()
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(out / 'positions_world.png', dpi=100)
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


# ---------------------------------------------------------------------------------------------
# mm_teleop (Fig. 5.7-5.8)
# ---------------------------------------------------------------------------------------------

def _teleop_params(run: RunData):
    from mm_coordinator.params import CoordinatorParams
    return run.node_params('coordinator', CoordinatorParams).teleop()


def joystick_commands(run: RunData):
    """(change times [s], commanded EE velocities (N, 3) [m/s] in odom, enabled (N,)): the /joy
    messages where the mapping's output changes, mapped as the coordinator maps them. Only the
    messages the coordinator accepts count (:func:`mm_coordinator.teleop.joy_problem`: a fault
    scenario's malformed /joy is recorded too, and rejected by the node)."""
    from mm_coordinator.teleop import JoyInput, joy_problem, joy_to_velocity
    prm = _teleop_params(run)
    if prm.frame != 'world':
        raise EvaluationError('the teleop evaluation compares velocities in the world frame '
                              f'(teleop_frame: world), got {prm.frame!r}')
    msgs = run.messages('/joy')
    if not msgs:
        raise EvaluationError('/joy was not recorded')
    t, v, en = [], [], []
    for tm, m in msgs:
        if joy_problem(m.axes, m.buttons, prm) is not None:
            continue
        vel, enabled, _ = joy_to_velocity(JoyInput(tm, list(m.axes), list(m.buttons)), prm)
        if not t or enabled != en[-1] or not np.array_equal(vel, v[-1]):
            t.append(float(tm))
            v.append(np.asarray(vel, float))
            en.append(bool(enabled))
    return np.array(t), np.array(v).reshape(-1, 3), np.array(en, bool)


def _ee_velocity(te: np.ndarray, pe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(midpoint times, velocities (N-1, 3)) of the ground-truth tool point by differences."""
    dt = np.diff(te)
    ok = dt > 0
    return (0.5 * (te[1:] + te[:-1]))[ok], (np.diff(pe, axis=0)[ok] / dt[ok, None])


def evaluate_mm_teleop(run: RunData) -> Evaluation:
    """Checks of mm_teleop (module docstring)."""
    ev = Evaluation()
    S = run.settings
    te, pe, _ = run.poses(EE_GT)
    tb, pb, qb = run.poses(BASE_GT)
    if te.size < 10 or tb.size < 10:
        raise EvaluationError(f'{EE_GT} or {BASE_GT} has too few messages')
    tc, vc, en = joystick_commands(run)
    tv, ve = _ee_velocity(te, pe)
    ends = np.append(tc[1:], te[-1])
    settle = float(S.get('settle_s', 0.5))
    err, windows = [], []
    for t0, t1, v, on in zip(tc, ends, vc, en):
        if not on:
            continue
        w = (tv >= t0 + settle) & (tv < t1)
        if w.any():
            err.append(np.linalg.norm(ve[w] - v, axis=1))
            windows.append([float(t0), float(t1), v.tolist()])
    e = np.concatenate(err) if err else np.zeros(0)
    ev.metrics['pressed_windows'] = windows
    ev.metrics['velocity_max_error_mps'] = float(np.max(e)) if e.size else math.nan
    ev.checks['velocity_rms_error_mps'] = Check(
        float(np.sqrt(np.mean(e ** 2))) if e.size else math.nan,
        float(S.get('velocity_error_limit_mps', 0.02)), '<=',
        'RMS |v_EE - v_commanded| while pressed, from settle_s after each change')
    rest_after = float(S.get('rest_after_s', 0.1))
    still = float(S.get('still_speed_mps', 0.005))
    speeds, moves, releases, settle_5mm = [], [], [], []
    for i in range(1, len(tc)):
        if en[i - 1] and not en[i]:
            tr = tc[i]
            t_next = next((tc[j] for j in range(i + 1, len(tc)) if en[j]), te[-1])
            w = (tv >= tr + rest_after) & (tv < t_next)
            p_r = pe[min(int(np.searchsorted(te, tr)), te.size - 1)]
            wp = (te >= tr) & (te < t_next)
            speeds.append(float(np.max(np.linalg.norm(ve[w], axis=1))) if w.any() else math.nan)
            moves.append(float(np.max(np.linalg.norm(pe[wp] - p_r, axis=1))) if wp.any() else 0.0)
            releases.append(float(tr))
            # from when on the EE stays below still_speed_mps until the next press
            wr = (tv >= tr) & (tv < t_next)
            fast = np.nonzero(np.linalg.norm(ve[wr], axis=1) >= still)[0]
            settle_5mm.append(float(tv[wr][fast[-1]] - tr) if fast.size else 0.0)
    ev.metrics['releases_s'] = releases
    ev.metrics['rest_speed_per_release_mps'] = speeds
    ev.metrics['motion_per_release_m'] = moves
    ev.metrics['below_still_speed_after_release_s'] = settle_5mm
    ev.checks['releases'] = Check(len(releases), 1, '>=', 'dead-man releases within the run')
    ev.checks['rest_speed_after_release_mps'] = Check(
        max(speeds) if speeds else math.nan, float(S.get('rest_speed_mps', 0.02)), '<',
        'max EE speed from rest_after_s after each release to the next press')
    ev.checks['still_after_release_s'] = Check(
        max(settle_5mm) if settle_5mm else math.nan, float(S.get('still_within_s', 0.25)), '<=',
        'time after each release from which the EE speed stays below still_speed_mps')
    ev.checks['motion_after_release_m'] = Check(
        max(moves) if moves else math.nan, float(S.get('release_motion_limit_m', 0.01)), '<',
        'max EE displacement from its position at each release until the next press')
    dist = float(np.sum(np.linalg.norm(np.diff(pe, axis=0), axis=1)))
    ev.checks['ee_distance_m'] = Check(dist, float(S.get('ee_distance_min_m', 2.0)), '>=',
                                       'ground-truth EE path length in odom')
    tj, gam, ratio, betas = _ratio_and_region(run)
    tr_ = tj >= float(S.get('transient_s', 2.0))
    ev.checks['min_ratio_after_transient'] = Check(
        float(np.min(ratio[tr_])) if tr_.any() else math.nan, float(S.get('ratio_min', 0.09)),
        '>', 'manipulability ratio |det J_w| / max from /joint_states')
    ev.checks['max_torque_ratio'] = Check(_max_torque_ratio(run), 1.0, '<=',
                                          'commanded |tau| / PUMA limit')
    _arm_limit_checks(ev, run)
    ev.metrics['base_travel_m'] = float(np.sum(np.linalg.norm(np.diff(pb[:, :2], axis=0), axis=1)))
    tref, ref = _motion_reference(run)
    _plots(run, te, pe, tb, pb, qb, np.zeros((0, 3)), tj, ratio, tref, ref,
           float(S.get('ratio_min', 0.09)))
    _velocity_plot(run, tv, ve, tc, vc, en)
    return ev


def _velocity_plot(run, tv, ve, tc, vc, en) -> None:
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    tt = np.append(tc, tv[-1] if tv.size else tc[-1])
    for i, n in enumerate('xyz'):
        axes[i].plot(tv, ve[:, i], label='EE (ground truth)')
        axes[i].step(tt, np.append(vc[:, i], vc[-1, i]), where='post', ls='--',
                     label='joystick command')
        axes[i].set_ylabel(f'v_{n} [m/s]')
        for t0, on in zip(tc, en):
            if not on:
                axes[i].axvline(t0, color='grey', lw=0.5)
    axes[0].legend()
    axes[0].set_title('EE velocity and the joystick command (grey: dead-man released)')
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(Path(run.plots_dir) / 'ee_velocity.png', dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# mm_teleop_blocked (Fig. 5.9)
# ---------------------------------------------------------------------------------------------

def _change(t: np.ndarray, v: np.ndarray, t0: float, t1: float) -> float:
    """max − min of v over [t0, t1] (nan when no sample)."""
    w = (t >= t0) & (t <= t1)
    return float(np.ptp(v[w])) if w.any() else math.nan


def evaluate_mm_teleop_blocked(run: RunData) -> Evaluation:
    """Checks of mm_teleop_blocked (module docstring)."""
    ev = Evaluation()
    S = run.settings
    t_b, t_r, t_rb = (float(S[k]) for k in ('block_start_s', 'block_end_s', 'reblock_s'))
    te, pe, _ = run.poses(EE_GT)
    tb, pb, qb = run.poses(BASE_GT)
    if te.size < 10 or tb.size < 10:
        raise EvaluationError(f'{EE_GT} or {BASE_GT} has too few messages')
    t_end = float(te[-1])
    if not t_b < t_r < t_rb < t_end:
        raise EvaluationError(f'need block_start_s < block_end_s < reblock_s < the run end '
                              f'({t_b}, {t_r}, {t_rb}, {t_end:.2f})')
    tref, ref = _motion_reference(run)
    if tref.size < 10:
        raise EvaluationError(f'{REF} has too few messages')
    s_ = ref[:, 0]
    tj, gam, ratio, _ = _ratio_and_region(run)
    win = float(S.get('frozen_window_s', 1.0))
    blocked = ((tj >= t_b) & (tj < t_r)) | (tj >= t_rb)
    ev.metrics['s_at_block_release_reblock_end'] = [
        float(np.interp(x, tref, s_)) for x in (t_b, t_r, t_rb, t_end)]
    ev.metrics['min_ratio'] = float(np.min(ratio))
    ev.metrics['min_ratio_blocked'] = float(np.min(ratio[blocked])) if blocked.any() else math.nan
    base_moved = [float(np.ptp(pb[(tb >= a + 0.2) & (tb < b), k])) for a, b in
                  ((t_b, t_r), (t_rb, t_end)) for k in (0, 1)]
    ev.metrics['base_motion_while_blocked_m'] = max(base_moved)
    if (run.variant or 'non_time') == 'time_based':
        ev.checks['s_change_while_blocked_m'] = Check(
            _change(tref, s_, t_b, t_r), 0.1, '>', 's = time runs on while the base is held')
    else:
        lim = float(S.get('s_frozen_limit_m', 0.005))
        ev.checks['s_change_end_of_block_m'] = Check(
            _change(tref, s_, t_r - win, t_r), lim, '<',
            'max - min of s over the last frozen_window_s before the release')
        ev.checks['s_change_end_of_reblock_m'] = Check(
            _change(tref, s_, t_end - win, t_end), lim, '<',
            'max - min of s over the last frozen_window_s of the run (blocked again)')
        ev.checks['min_ratio_blocked'] = Check(
            ev.metrics['min_ratio_blocked'], float(S.get('ratio_floor', 0.03)), '>',
            'manipulability ratio while the base is blocked')
        slow = float(run.params.get('coordinator', {}).get('ratio_slow', 0.15))
        after = (tj >= t_r) & (tj < t_rb) & (ratio >= slow)
        rec = float(tj[after][0] - t_r) if after.any() else math.inf
        ev.checks['ratio_recovery_s'] = Check(rec, float(S.get('recover_limit_s', 6.0)), '<=',
                                              f'time after the release until the ratio >= {slow}')
        ev.checks['s_resumed_m'] = Check(
            float(np.interp(t_rb, tref, s_) - np.interp(t_r, tref, s_)),
            float(S.get('s_resume_min_m', 0.05)), '>=', 's advance between release and re-block')
    ev.checks['max_torque_ratio'] = Check(_max_torque_ratio(run), 1.0, '<=',
                                          'commanded |tau| / PUMA limit')
    _arm_limit_checks(ev, run)
    _plots(run, te, pe, tb, pb, qb, np.zeros((0, 3)), tj, ratio, tref, ref,
           float(run.params.get('coordinator', {}).get('ratio_stop', 0.09)))
    _blocked_plot(run, te, pe, tb, pb, tj, ratio, tref, s_, (t_b, t_r, t_rb))
    return ev


def _blocked_plot(run, te, pe, tb, pb, tj, ratio, tref, s_, times) -> None:
    """Fig. 5.9's layout: EE x, y; base x_b, y_b; manipulability; s, with the event times."""
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    axes[0].plot(te, pe[:, 0], label='EE x')
    axes[0].plot(te, pe[:, 1], label='EE y')
    axes[1].plot(tb, pb[:, 0], '--', label='x_b')
    axes[1].plot(tb, pb[:, 1], '--', label='y_b')
    axes[2].plot(tj, ratio)
    axes[3].plot(tref, s_)
    for a, lab in zip(axes, ('EE in odom [m]', 'base [m]', '|det J_w| / max', 's [m]')):
        a.set_ylabel(lab)
        for t in times:
            a.axvline(t, color='grey', lw=0.7, ls=':')
    axes[0].legend()
    axes[1].legend()
    axes[0].set_title('Teleoperation with the base blocked (cf. Fig. 5.9): t1, t2, t3 dotted')
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(Path(run.plots_dir) / 'blocked.png', dpi=100)
    plt.close(fig)
