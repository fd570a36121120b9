"""Checks and plots of the base scenarios (Ch. 3): base_sine, base_sine_block, base_circle,
base_ellipse, base_ellipse_obstacle.

Every number comes from the recording: the cross-track error is the geometric distance of
/sim/ground_truth/base_pose to the true path (built from the controller's resolved parameters);
speeds are differentiated from the ground truth; s and ds/dt come from /motion_reference; commanded
speeds from /cmd_vel; the laser distance d and the speed-law scale from /platform_controller/state.
"""
from __future__ import annotations

import math

import numpy as np

from mm_common.frames import yaw_from_quat_xyzw

from ..errors import EvaluationError
from .api import Check, Evaluation, RunData

GT = '/sim/ground_truth/base_pose'
STATE = '/platform_controller/state'
REF = '/motion_reference'
CMD = '/cmd_vel'


# ----------------------------------------------------------------------------- data access
def controller_params(run: RunData):
    """The run's PlatformControllerParams (:meth:`RunData.node_params`)."""
    from mm_platform_ctrl.params import PlatformControllerParams
    return run.node_params('platform_controller', PlatformControllerParams)


def ground_truth(run: RunData):
    """(t, x, y, yaw, forward speed [m/s]) from the ground-truth base pose."""
    t, p, q = run.poses(GT)
    if t.size < 5:
        raise EvaluationError(f'{GT} has {t.size} messages: nothing to evaluate')
    yaw = yaw_from_quat_xyzw(q)
    x, y = p[:, 0], p[:, 1]
    dx, dy, dt = np.gradient(x), np.gradient(y), np.gradient(t)
    dt = np.where(dt > 0, dt, np.nan)
    v = (dx * np.cos(yaw) + dy * np.sin(yaw)) / dt
    k = 5                                                  # 50 ms moving average
    v = np.convolve(np.nan_to_num(v), np.ones(k) / k, mode='same')
    return t, x, y, yaw, v


def motion_reference(run: RunData):
    msgs = run.messages(REF)
    t = np.array([m[0] for m in msgs])
    s = np.array([m[1].vector.x for m in msgs])
    ds = np.array([m[1].vector.y for m in msgs])
    return t, s, ds


def _interp(t_to, t_from, v):
    if len(t_from) == 0:
        return np.full(len(t_to), np.nan)
    return np.interp(t_to, t_from, v)


def _window(t, lo, hi):
    return (t >= lo) & (t <= hi)


def _max(v, default=float('nan')):
    v = np.asarray(v)
    v = v[np.isfinite(v)]
    return float(np.max(v)) if v.size else default


def _unwrap_angle(x, y, centre):
    return np.unwrap(np.arctan2(y - centre[1], x - centre[0]))


# ----------------------------------------------------------------------------- plots
def _plot(run: RunData, path, gt, ref, title: str, marks=(), name='base'):
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t, x, y, yaw, v = gt
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    s_lo, s_hi = (path.s_start, path.s_end) if hasattr(path, 's_start') else (-math.pi, math.pi)
    ss = np.linspace(s_lo, s_hi, 2000)
    pts = path.point(ss)
    ax[0, 0].plot(pts[:, 0], pts[:, 1], 'k--', lw=1, label='desired')
    ax[0, 0].plot(x, y, 'b', lw=1.2, label=f'actual ({run.variant})')
    ax[0, 0].set_aspect('equal'); ax[0, 0].set_xlabel('x [m]'); ax[0, 0].set_ylabel('y [m]')
    ax[0, 0].legend(); ax[0, 0].set_title(title)
    ct = path.distance(np.stack([x, y], 1))
    ax[0, 1].semilogy(t, np.maximum(ct, 1e-6), 'r', lw=1)
    ax[0, 1].set_xlabel('t [s]'); ax[0, 1].set_ylabel('cross-track error [m]')
    tr, s, ds = ref
    ax[1, 0].plot(tr, s, 'g', lw=1.2, label='s (/motion_reference)')
    ax[1, 0].set_xlabel('t [s]'); ax[1, 0].set_ylabel('s'); ax[1, 0].legend()
    ax[1, 1].plot(t, v, 'b', lw=1, label='forward speed (ground truth)')
    tc, tw = run.twists(CMD)
    if tc.size:
        ax[1, 1].plot(tc, tw[:, 0], 'm', lw=0.8, alpha=0.7, label='commanded v (/cmd_vel)')
    ax[1, 1].set_xlabel('t [s]'); ax[1, 1].set_ylabel('speed [m/s]'); ax[1, 1].legend()
    for a in (ax[0, 1], ax[1, 0], ax[1, 1]):
        for m in marks:
            a.axvline(m, color='k', ls=':', lw=0.8)
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(run.plots_dir / f'{name}_{run.variant or "run"}.png', dpi=90)
    plt.close(fig)


# ----------------------------------------------------------------------------- base_sine
def evaluate_base_sine(run: RunData) -> Evaluation:
    """base_sine (Fig. 3.2): cross-track error below the limit once the base has advanced
    ``settle_travel_m`` in x (the stated transient), and the base advances along the path."""
    p = controller_params(run)
    path = p.path()
    st = run.settings
    gt = ground_truth(run)
    t, x, y, yaw, v = gt
    ct = path.distance(np.stack([x, y], 1))
    settle = float(st.get('settle_travel_m', 3.0))
    limit = float(st.get('cross_track_limit_m', 0.01))
    m = (x >= x[0] + settle) & (x <= path.s_end)
    ct_after = _max(ct[m])
    idx = np.where(ct >= limit)[0]
    t_settled = float(t[idx[-1] + 1]) if idx.size and idx[-1] + 1 < t.size else float(t[0])
    expected = min(p.nominal_speed_mps * (t[-1] - t[0]), path.s_end - x[0])
    ev = Evaluation()
    ev.checks['cross_track_after_transient_max_m'] = Check(
        ct_after, limit, '<', note=f'after the base advanced {settle} m in x')
    ev.checks['advance_ratio'] = Check(float((x[-1] - x[0]) / expected), 0.8, '>=',
                                       note='x advance / nominal advance')
    ev.metrics.update(initial_cross_track_m=float(ct[0]), cross_track_rms_after_transient_m=float(
        np.sqrt(np.mean(ct[m] ** 2))) if np.any(m) else float('nan'),
        time_to_stay_below_limit_s=t_settled - float(t[0]), samples_after_transient=int(np.sum(m)))
    _plot(run, path, gt, motion_reference(run), f'base_sine ({run.variant})', name='base_sine')
    return ev


# ----------------------------------------------------------------------------- base_sine_block
def evaluate_base_sine_block(run: RunData) -> Evaluation:
    """base_sine_block (Fig. 3.3).

    non_time / pure_pursuit: s changes < 1 mm while blocked; after release the forward speed,
    normalised by the nominal path speed v0 sqrt(1 + y'(x)^2) at the same point, never exceeds 1.2x
    its pre-block median; the path is completed. time_based: the reference error |p - x_d(s)| grows
    while blocked and after release the commanded speed reaches >= 2x the nominal (or saturates).
    """
    p = controller_params(run)
    path = p.path()
    st = run.settings
    v0 = p.nominal_speed_mps
    tb0, tb1 = float(st['block_start_s']), float(st['block_end_s'])
    gt = ground_truth(run)
    t, x, y, yaw, v = gt
    tr, s, ds = motion_reference(run)
    nominal = v0 * path.tangent_speed_factor(x)
    ratio = v / nominal
    # contact: the base's speed first falls below 20 % of nominal after the block appears
    after = np.where((t >= tb0) & (ratio < 0.2))[0]
    t_contact = float(t[after[0]]) if after.size else float('nan')
    ev = Evaluation()
    settle = float(st.get('impact_settle_s', 0.5))     # the impact rebound is not "blocked"
    blocked = (_window(tr, t_contact + settle, tb1) if math.isfinite(t_contact)
               else np.zeros(len(tr), bool))
    s_change = float(np.ptp(s[blocked])) if np.any(blocked) else float('nan')
    # reference error |p_gt - x_d(s)|
    s_at_gt = _interp(t, tr, s)
    ref_err = np.hypot(*(np.stack([x, y], 1) - path.point(s_at_gt)).T)
    e0 = float(_interp([t_contact], t, ref_err)[0]) if math.isfinite(t_contact) else float('nan')
    e1 = float(_interp([tb1], t, ref_err)[0])
    tc, tw = run.twists(CMD)
    sched = _interp(tc, tr, s)
    demand = tw[:, 0] / (v0 * path.tangent_speed_factor(sched)) if tc.size else np.zeros(0)
    post_cmd = demand[tc >= tb1] if tc.size else np.zeros(0)
    saturated = bool(tc.size and np.any(np.abs(tw[tc >= tb1, 0]) >= 0.99 * p.max_linear_vel_mps))
    complete_x = path.s_end - 0.02
    done = np.where(x >= complete_x)[0]
    t_done = float(t[done[0]]) if done.size else float('nan')
    pre = np.median(ratio[_window(t, tb0 - 5.0, tb0 - 0.1)])
    post_mask = (t >= tb1) & ((t < t_done) if math.isfinite(t_done) else True)
    post_speed_ratio = _max(ratio[post_mask]) / pre if np.any(post_mask) else float('nan')
    needed = (path.s_end - x[0]) / v0 + (tb1 - tb0) + 3.0
    ev.metrics.update(
        variant=run.variant, t_contact_s=t_contact, s_change_while_blocked_m=s_change,
        reference_error_at_contact_m=e0, reference_error_at_release_m=e1,
        reference_error_growth_m=e1 - e0, pre_block_speed_ratio_median=float(pre),
        post_release_speed_ratio=post_speed_ratio,
        post_release_max_forward_speed_mps=_max(v[t >= tb1]),
        post_release_max_commanded_speed_mps=_max(tw[tc >= tb1, 0]) if tc.size else float('nan'),
        post_release_demand_ratio=_max(post_cmd), post_release_saturated=saturated,
        path_completed_t_s=t_done,
        cross_track_max_m=_max(path.distance(np.stack([x, y], 1))[(x <= path.s_end)]),
        max_base_yaw_change_while_blocked_rad=float(np.ptp(np.unwrap(yaw[_window(t, t_contact, tb1)])))
        if math.isfinite(t_contact) else float('nan'))
    ev.checks['blocked'] = Check(0.0 if math.isnan(t_contact) else 1.0, 1.0, '==',
                                 note='the block stopped the base (speed < 20 % of nominal)')
    if run.variant == 'time_based':
        ev.checks['reference_error_growth_m'] = Check(
            e1 - e0, 0.5 * v0 * (tb1 - tb0), '>=', note='error grows while blocked')
        ev.checks['post_release_demand_ratio'] = Check(
            _max(post_cmd), 2.0, '>=', note='commanded / nominal path speed after release'
            + (' (saturated at max_linear_vel_mps)' if saturated else ''))
    else:
        ev.checks['s_change_while_blocked_m'] = Check(
            s_change, 0.001, '<', note=f'from {settle} s after contact (impact rebound) to release')
        ev.checks['post_release_speed_ratio'] = Check(
            post_speed_ratio, 1.2, '<=', note='max after release / median before, of the forward '
            'speed normalised by v0 sqrt(1 + y\'^2)')
        if t[-1] >= needed:
            ev.checks['path_completed'] = Check(1.0 if math.isfinite(t_done) else 0.0, 1.0, '==')
        else:
            ev.metrics['path_completed_note'] = (f'run ends at {t[-1]:.1f} s; completion needs about '
                                                 f'{needed:.1f} s: not checked')
    _plot(run, path, gt, (tr, s, ds), f'base_sine_block ({run.variant})', marks=(tb0, tb1),
          name='base_sine_block')
    return ev


# ----------------------------------------------------------------------------- circle / ellipse
def _polar_progress(path, x, y):
    ang = _unwrap_angle(x, y, path.centre)
    return ang - ang[0]


def evaluate_base_polar(run: RunData) -> Evaluation:
    """base_circle (Fig. 3.4-3.5, limit 1 mm) and base_ellipse (Fig. 3.6-3.7, limit 5 mm): static
    cross-track error after ``settle_turns`` of a turn, until the path is complete."""
    p = controller_params(run)
    path = p.path()
    st = run.settings
    gt = ground_truth(run)
    t, x, y, yaw, v = gt
    ct = path.distance(np.stack([x, y], 1))
    prog = _polar_progress(path, x, y)
    settle = 2 * math.pi * float(st.get('settle_turns', 0.25))
    total = 2 * math.pi * p.path_turns
    m = (prog >= settle) & (prog <= total)
    limit = float(st.get('cross_track_limit_m', 0.001 if p.path_type == 'circle' else 0.005))
    ev = Evaluation()
    static = Check(_max(ct[m]), limit, '<=' if p.path_type == 'ellipse' else '<',
                   note=f'after {st.get("settle_turns", 0.25)} turn')
    if run.variant == 'pure_pursuit':
        # The peer is measured, not held to the dissertation's claim for its own controller:
        # its static error is reported side by side (metrics.json "variants") with the limit.
        ev.metrics['static_cross_track_max_m'] = static.to_json()
    else:
        ev.checks['static_cross_track_max_m'] = static
    needed = total * path.mean_radius_m / p.nominal_speed_mps + 2.0
    if t[-1] - t[0] >= needed:
        ev.checks['turns_completed'] = Check(float(prog[-1] / (2 * math.pi)), 0.98 * p.path_turns, '>=')
    ev.metrics.update(initial_cross_track_m=float(ct[0]), static_cross_track_rms_m=float(
        np.sqrt(np.mean(ct[m] ** 2))) if np.any(m) else float('nan'),
        turns_done=float(prog[-1] / (2 * math.pi)), mean_forward_speed_mps=float(np.mean(v[m]))
        if np.any(m) else float('nan'), samples_checked=int(np.sum(m)))
    _plot(run, path, gt, motion_reference(run), f'{p.path_type} ({run.variant})',
          name=f'base_{p.path_type}')
    return ev


def evaluate_base_ellipse_obstacle(run: RunData) -> Evaluation:
    """base_ellipse_obstacle (Fig. 3.8): the speed falls as the laser distance d falls, is near zero
    (< 10 % of nominal) while the obstacle is close (d within 10 % of the slow band above the stop
    distance), and after the removal the base resumes (> 70 % of nominal) and completes the turns."""
    p = controller_params(run)
    path = p.path()
    st = run.settings
    gt = ground_truth(run)
    t, x, y, yaw, v = gt
    ts, ch = run.named(STATE)
    t_obs, t_rem = float(st['obstacle_t_s']), float(st['obstacle_removed_t_s'])
    d = ch['obstacle_distance_m'] if ch else np.zeros(0)
    d = np.where(d < 0, np.inf, d)
    v_s = _interp(ts, t, v)
    w = _window(ts, t_obs, t_rem)
    stop, slow = p.speed_law_stop_distance_m, p.speed_law_slow_distance_m
    close = w & (d <= stop + 0.1 * (slow - stop))
    band = w & np.isfinite(d) & (d < slow)
    corr = float(np.corrcoef(d[band], v_s[band])[0, 1]) if np.sum(band) > 10 and np.std(
        v_s[band]) > 0 else float('nan')
    v_close = float(np.median(np.abs(v_s[close]))) if np.any(close) else float('nan')
    v_after = _max(v[t >= t_rem + 0.5])
    prog = _polar_progress(path, x, y)
    ev = Evaluation()
    ev.checks['obstacle_seen'] = Check(float(np.sum(band)), 10.0, '>=',
                                       note='samples with d inside the slow band')
    ev.checks['speed_vs_distance_correlation'] = Check(corr, 0.5, '>=',
                                                       note='speed falls as d falls')
    ev.checks['speed_while_close_mps'] = Check(v_close, 0.1 * p.nominal_speed_mps, '<=')
    ev.checks['resumed_speed_mps'] = Check(v_after, 0.7 * p.nominal_speed_mps, '>=')
    ct = path.distance(np.stack([x, y], 1))
    total = 2 * math.pi * p.path_turns
    ev.checks['turns_completed'] = Check(float(prog[-1] / (2 * math.pi)), 0.98 * p.path_turns, '>=')
    ev.metrics.update(min_obstacle_distance_m=float(np.min(d[w])) if np.any(w) else float('nan'),
                      cross_track_max_m=_max(ct[(prog >= 0.5 * math.pi) & (prog <= total)]),
                      s_change_while_close=float(np.ptp(ch['s'][close])) if np.any(close) else
                      float('nan'), close_samples=int(np.sum(close)))
    _plot(run, path, gt, motion_reference(run), f'ellipse with obstacle ({run.variant})',
          marks=(t_obs, t_rem), name='base_ellipse_obstacle')
    return ev
