"""Checks and plots of the cart scenarios (Ch. 6): cart_straight (Fig. 6.7, 6.8),
cart_straight_blocked (Fig. 6.9), cart_corner (Fig. 6.10), cart_sine (Fig. 6.11).

Every number comes from the recording: the true cart from /sim/ground_truth/cart_pose (axle
midpoint, heading), the estimate and its covariance from /cart/estimate, s, the desired and the
measured handle force (both ``odom``) and the laser window from /cart_pusher/state. The path is
rebuilt from cart_pusher's resolved parameters.

NEES: the true state has no velocity in the recording, so the consistency check uses the pose
part (x_c, y_c, theta_c) and its 3 x 3 covariance: the 95 % chi^2 bound for 3 degrees of freedom.
"""
from __future__ import annotations

import math

import numpy as np

from mm_common.frames import yaw_from_quat_xyzw

from ..errors import EvaluationError
from .api import Check, Evaluation, RunData

GT = '/sim/ground_truth/cart_pose'
EST = '/cart/estimate'
STATE = '/cart_pusher/state'


def pusher_params(run: RunData):
    """The run's CartPusherParams (:meth:`RunData.node_params`)."""
    from mm_cart_pushing.params import CartPusherParams
    return run.node_params('cart_pusher', CartPusherParams)


def _truth(run: RunData):
    t, p, q = run.poses(GT)
    if t.size < 10:
        raise EvaluationError(f'{GT} has {t.size} messages: nothing to evaluate')
    return t, p[:, 0], p[:, 1], np.unwrap(yaw_from_quat_xyzw(q))


def _estimate(run: RunData):
    msgs = run.messages(EST)
    if not msgs:
        raise EvaluationError(f'{EST} has no messages')
    t = np.array([m[0] for m in msgs])
    x = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                   2.0 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w)]
                  for _, m in msgs])
    cov = np.array([np.asarray(m.pose.covariance).reshape(6, 6)[np.ix_((0, 1, 5), (0, 1, 5))]
                    for _, m in msgs])
    x[:, 2] = np.unwrap(x[:, 2])
    return t, x, cov


def _interp(t_to, t, y):
    return np.interp(t_to, t, y)


def _plots(run, tt, xt, yt, tht, te, xe, st, ch, path):
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    d = run.plots_dir
    ss = np.linspace(path.s_start, path.s_end, 200)
    ref = np.array([path.sample(s).p for s in ss])
    fig, ax = plt.subplots(figsize=(5, 6))
    ax.plot(ref[:, 0], ref[:, 1], 'k--', label='planned path')
    ax.plot(xt, yt, label='cart (ground truth)')
    ax.plot(xe[:, 0], xe[:, 1], ':', label='cart (EKF)')
    ax.plot(ch['handle_x'], ch['handle_y'], alpha=0.6, label='handle (EE, kinematics)')
    ax.set_xlabel('x [m]'), ax.set_ylabel('y [m]'), ax.axis('equal'), ax.legend(fontsize=7)
    ax.set_title('cart path (Fig. 6.8c)')
    fig.tight_layout(), fig.savefig(d / 'cart_path.png', dpi=110), plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(tt, np.degrees(tht), label='ground truth')
    ax.plot(te, np.degrees(xe[:, 2]), ':', label='EKF')
    ax.plot(st, np.degrees(ch['thetad_c']), 'k--', label='reference')
    ax.set_xlabel('t [s]'), ax.set_ylabel('theta_c [deg]'), ax.legend(fontsize=7)
    ax.set_title('cart heading (Fig. 6.8d)')
    fig.tight_layout(), fig.savefig(d / 'cart_heading.png', dpi=110), plt.close(fig)
    fig, axs = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for ax, k in zip(axs[:2], ('x', 'y')):
        ax.plot(st, ch[f'f_{k}'], label=f'measured f_{k}')
        ax.plot(st, ch[f'fd_{k}'], label=f'desired f_{k}^d')
        ax.set_ylabel('[N]'), ax.legend(fontsize=7)
    axs[2].plot(st, np.hypot(ch['fd_x'] - ch['f_x'], ch['fd_y'] - ch['f_y']))
    axs[2].set_ylabel('|f^d - f| [N]'), axs[2].set_xlabel('t [s]')
    axs[0].set_title('handle force in odom (Fig. 6.8a, b)')
    fig.tight_layout(), fig.savefig(d / 'cart_force.png', dpi=110), plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3))
    ok = ch['scan_used'] > 0
    ax.plot(st[ok], np.degrees(ch['window_lo'][ok]), label='window alpha_1')
    ax.plot(st[ok], np.degrees(ch['window_hi'][ok]), label='window alpha_2')
    ax2 = ax.twinx()
    ax2.plot(st[ok], ch['beams'][ok], 'k.', ms=2, label='beams used')
    ax.set_xlabel('t [s]'), ax.set_ylabel('laser angle [deg]'), ax2.set_ylabel('beams')
    ax.legend(fontsize=7, loc='upper left'), ax.set_title('sliding laser window (Fig. 6.7)')
    fig.tight_layout(), fig.savefig(d / 'cart_laser_window.png', dpi=110), plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(st, ch['s'], label='s')
    ax.plot(st, ch['s_dot'] * 10.0, label='ds/dt x 10')
    ax.plot(st, ch['held'], label='held')
    ax.set_xlabel('t [s]'), ax.legend(fontsize=7), ax.set_title('motion reference s (Fig. 6.9)')
    fig.tight_layout(), fig.savefig(d / 'cart_motion_reference.png', dpi=110), plt.close(fig)


def _load(run: RunData):
    """(params, path, truth (t, x, y, theta), estimate (t, x, cov), state (t, channels))."""
    p = pusher_params(run)
    tt, xt, yt, tht = _truth(run)
    te, xe, cov = _estimate(run)
    st, ch = run.named(STATE)
    if st.size < 10:
        raise EvaluationError(f'{STATE} has {st.size} messages')
    return p, p.path(), (tt, xt, yt, tht), (te, xe, cov), (st, ch)


def _cross_track(path, x, y):
    """Distance of each (x, y) from the path [m] (dense sampling of the path)."""
    ss = np.linspace(path.s_start, path.s_end, 2000)
    ref = np.array([path.sample(s).p for s in ss])
    d = np.hypot(x[:, None] - ref[None, :, 0], y[:, None] - ref[None, :, 1])
    return d.min(axis=1)


def _estimate_errors(truth, est):
    tt, xt, yt, tht = truth
    te, xe, _ = est
    xi, yi, thi = np.interp(te, tt, xt), np.interp(te, tt, yt), np.interp(te, tt, tht)
    return np.stack([xi - xe[:, 0], yi - xe[:, 1],
                     np.remainder(thi - xe[:, 2] + math.pi, 2 * math.pi) - math.pi], axis=1)


def dropout_checks(te, e, cov, st, scan_used, t0d: float, t1d: float, error_limit_m: float
                   ) -> tuple[dict[str, Check], dict[str, float]]:
    """The laser-dropout checks of cart_straight over [t0d, t1d): no scan update in it (from
    0.06 s after its start: the scan in flight), /cart/estimate kept coming (>= 95 % of its
    median rate) and the estimate's position error stayed below ``error_limit_m``.

    ``te``, ``e`` (N, 3), ``cov`` (N, 3, 3): the estimate's stamps, errors against the ground
    truth and pose covariances; ``st``, ``scan_used``: /cart_pusher/state's stamps and its
    ``scan_used`` channel. A window with no estimate or no state in it (a cart_pusher that
    hardly ticked) gives failing checks with a note saying so, not an exception.
    """
    checks: dict[str, Check] = {}
    te, st, scan_used = np.asarray(te, float), np.asarray(st, float), np.asarray(scan_used)
    in_state = (st >= t0d + 0.06) & (st < t1d)
    if in_state.any():
        checks['dropout_scan_updates'] = Check(float(np.sum(scan_used[in_state] > 0)), 0.0,
                                               '<=', 'scan updates during the laser dropout')
    else:
        checks['dropout_scan_updates'] = Check(
            math.nan, 0.0, '<=', f'no /cart_pusher/state inside the dropout [{t0d:g}, {t1d:g}) s '
            f'({st.size} in the run): not evaluated')
    inside = (te >= t0d) & (te < t1d)
    n_in = int(inside.sum())
    dt = np.diff(te)
    rate = 1.0 / float(np.median(dt)) if dt.size and np.median(dt) > 0.0 else math.nan
    n_exp = (t1d - t0d) * rate
    checks['dropout_estimates_fraction'] = Check(
        float(n_in / n_exp) if n_exp > 0.0 else 0.0, 0.95, '>=',
        '/cart/estimate messages during the dropout' if n_in else
        f'no /cart/estimate inside the dropout [{t0d:g}, {t1d:g}) s ({te.size} in the run)')
    if n_in == 0:
        checks['dropout_position_error_max_m'] = Check(
            math.nan, error_limit_m, '<', 'no /cart/estimate inside the dropout: not evaluated')
        return checks, {'dropout_position_std_end_m': math.nan}
    e, cov = np.asarray(e, float), np.asarray(cov, float)
    checks['dropout_position_error_max_m'] = Check(
        float(np.hypot(e[inside, 0], e[inside, 1]).max()), error_limit_m, '<')
    sd = np.sqrt(cov[inside][:, 0, 0] + cov[inside][:, 1, 1])
    return checks, {'dropout_position_std_end_m': float(sd[-1])}


def evaluate_cart_straight(run: RunData) -> Evaluation:
    """cart_straight: lateral error, breakaway, force tracking, the EKF against ground truth."""
    s = run.settings
    p = pusher_params(run)
    path = p.path()
    tt, xt, yt, tht = _truth(run)
    te, xe, cov = _estimate(run)
    st, ch = run.named(STATE)
    if st.size < 10:
        raise EvaluationError(f'{STATE} has {st.size} messages')
    ev = Evaluation()
    x0, y0 = (float(v) for v in p.path_start_xy_m)
    lateral = np.abs(xt - x0)
    ev.checks['lateral_error_max_m'] = Check(float(lateral.max()), s['lateral_error_limit_m'], '<')
    moved = np.flatnonzero(yt - yt[0] > 0.005)
    t_break = float(tt[moved[0]] - tt[0]) if moved.size else math.inf
    ev.checks['static_friction_broken_s'] = Check(t_break, s['breakaway_limit_s'], '<=')
    after = st > min(t_break + 0.5, st[-1])
    err = np.hypot(ch['fd_x'] - ch['f_x'], ch['fd_y'] - ch['f_y'])[after]
    rms_f = float(np.sqrt(np.mean(err ** 2))) if err.size else math.nan
    ev.checks['push_force_rms_error_n'] = Check(rms_f, s['force_rms_limit_n'], '<=',
                                                'RMS of |f^d - f| (odom) after the breakaway')
    xi, yi = _interp(te, tt, xt), _interp(te, tt, yt)
    thi = _interp(te, tt, tht)
    e = np.stack([xi - xe[:, 0], yi - xe[:, 1],
                  np.remainder(thi - xe[:, 2] + math.pi, 2 * math.pi) - math.pi], axis=1)
    ev.checks['ekf_position_rms_m'] = Check(float(np.sqrt(np.mean(e[:, 0] ** 2 + e[:, 1] ** 2))),
                                            s['ekf_position_rms_limit_m'], '<')
    ev.checks['ekf_heading_rms_rad'] = Check(float(np.sqrt(np.mean(e[:, 2] ** 2))),
                                             s['ekf_heading_rms_limit_rad'], '<')
    from scipy.stats import chi2
    bound = float(chi2.ppf(0.95, 3))
    nees = np.array([ei @ np.linalg.solve(c, ei) for ei, c in zip(e, cov)])
    ev.checks['ekf_pose_nees_inside_95_fraction'] = Check(float(np.mean(nees <= bound)),
                                                          s['nees_inside_fraction'], '>=',
                                                          f'pose NEES <= {bound:.2f} (chi^2, 3 dof)')
    if 'dropout_start_s' in s and te[-1] > s['dropout_end_s']:
        checks, metrics = dropout_checks(te, e, cov, st, ch['scan_used'],
                                         float(s['dropout_start_s']), float(s['dropout_end_s']),
                                         s['dropout_error_limit_m'])
        ev.checks.update(checks)
        ev.metrics.update(metrics)
    y_end = float(path.sample(path.s_end).p[1])
    ev.metrics.update({'final_cart_y_m': float(yt[-1]), 'path_end_y_m': y_end,
                       'final_s_m': float(ch['s'][-1]), 'breakaway_s': t_break,
                       'push_force_rms_error_n': rms_f, 'nees_mean': float(np.mean(nees)),
                       'sim_duration_s': float(tt[-1] - tt[0])})
    if tt[-1] - tt[0] >= 12.0:         # full length: the push completes
        ev.checks['reaches_path_end_m'] = Check(float(abs(yt[-1] - y_end)), 0.02, '<=')
    _plots(run, tt, xt, yt, tht, te, xe, st, ch, path)
    return ev


def _rms_checks(ev, settings, truth, est):
    e = _estimate_errors(truth, est)
    ev.metrics['ekf_position_rms_m'] = float(np.sqrt(np.mean(e[:, 0] ** 2 + e[:, 1] ** 2)))
    ev.metrics['ekf_heading_rms_rad'] = float(np.sqrt(np.mean(e[:, 2] ** 2)))
    return e


def evaluate_cart_straight_blocked(run: RunData) -> Evaluation:
    """cart_straight_blocked (Fig. 6.9): s freezes, F^d -> 0, the cart stops; after the release
    it resumes and completes without a force spike."""
    s = run.settings
    p, path, truth, est, (st, ch) = _load(run)
    tt, xt, yt, tht = truth
    ev = Evaluation()
    t_b, t_f = float(s['block_start_s']), float(s['block_end_s'])
    v = np.abs(np.gradient(yt, tt))
    stop = np.flatnonzero((tt > t_b) & (tt < t_f) & (v < s['stop_speed_mps']))
    t_stop = float(tt[stop[0]]) if stop.size else math.inf
    ev.metrics['cart_stopped_at_s'] = t_stop
    fd = np.hypot(ch['fd_x'], ch['fd_y'])
    low = np.flatnonzero((st >= t_stop) & (st < t_f) & (fd < s['force_zero_n']))
    t_zero = float(st[low[0]] - t_stop) if low.size else math.inf
    ev.checks['desired_force_to_zero_s'] = Check(t_zero, s['force_to_zero_limit_s'], '<=',
                                                 f'|F^d| < {s["force_zero_n"]} N after the stop')
    blk = (st >= t_stop + 0.5) & (st < t_f)
    spread = float(np.ptp(ch['s'][blk])) if blk.any() else math.inf
    ev.checks['s_frozen_while_blocked_m'] = Check(spread, s['s_frozen_tolerance_m'], '<=')
    tb = (tt >= t_stop) & (tt < t_f)
    moved = float(np.hypot(np.ptp(xt[tb]), np.ptp(yt[tb]))) if tb.any() else math.inf
    ev.checks['cart_stopped_while_blocked_m'] = Check(moved, s['cart_stopped_tolerance_m'], '<=')
    ev.metrics['desired_force_max_while_blocked_n'] = float(fd[blk].max()) if blk.any() else 0.0
    ev.metrics['desired_force_median_while_blocked_n'] = (float(np.median(fd[blk]))
                                                          if blk.any() else 0.0)
    after = st >= t_f
    if after.any():
        ev.checks['force_after_release_max_n'] = Check(float(fd[after].max()),
                                                       s['resume_force_limit_n'], '<=',
                                                       '|F^d| after the obstacle is removed')
        fm = np.hypot(ch['f_x'], ch['f_y'])
        ev.metrics['measured_force_after_release_max_n'] = float(fm[after].max())
        resumed = np.flatnonzero((tt > t_f) & (yt > yt[tb][-1] + 0.01)) if tb.any() else []
        ev.metrics['resumed_after_s'] = (float(tt[resumed[0]] - t_f) if len(resumed)
                                         else math.inf)
    y_end = float(path.sample(path.s_end).p[1])
    if run.scenario.get('duration_s', 0) <= tt[-1] - tt[0] + 0.5:
        ev.checks['reaches_path_end_m'] = Check(float(abs(yt[-1] - y_end)), s['end_tolerance_m'],
                                                '<=')
    ev.metrics.update({'final_cart_y_m': float(yt[-1]), 'final_s_m': float(ch['s'][-1]),
                       'lateral_error_max_m': float(np.abs(xt - float(p.path_start_xy_m[0])).max())})
    _rms_checks(ev, s, truth, est)
    _plots(run, tt, xt, yt, tht, est[0], est[1], st, ch, path)
    return ev


def evaluate_cart_corner(run: RunData) -> Evaluation:
    """cart_corner (Fig. 6.10): final position and heading against the path's end."""
    s = run.settings
    p, path, truth, est, (st, ch) = _load(run)
    tt, xt, yt, tht = truth
    ev = Evaluation()
    end = path.sample(path.s_end)
    ev.checks['final_position_error_m'] = Check(float(math.hypot(xt[-1] - end.p[0],
                                                                 yt[-1] - end.p[1])),
                                                s['final_position_limit_m'], '<')
    ev.checks['final_heading_error_rad'] = Check(
        abs(math.remainder(float(tht[-1]) - end.theta, 2 * math.pi)),
        s['final_heading_limit_rad'], '<')
    ev.metrics['cross_track_max_m'] = float(_cross_track(path, xt, yt).max())
    ev.metrics['final_s_m'] = float(ch['s'][-1])
    ev.metrics['s_end_m'] = float(path.s_end)
    ev.metrics['pivot_ticks'] = int(np.sum(ch['pivot'] > 0))
    _rms_checks(ev, s, truth, est)
    _plots(run, tt, xt, yt, tht, est[0], est[1], st, ch, path)
    return ev


def evaluate_cart_sine(run: RunData) -> Evaluation:
    """cart_sine (Fig. 6.11): RMS lateral error; the error after the slip recovers within 2 s."""
    s = run.settings
    p, path, truth, est, (st, ch) = _load(run)
    tt, xt, yt, tht = truth
    ev = Evaluation()
    xs = np.array([path.sample(y).p[0] for y in yt])      # s = y_c: the path's x at the cart's y
    lat = np.abs(xt - xs)
    ev.checks['lateral_error_rms_m'] = Check(float(np.sqrt(np.mean(lat ** 2))),
                                             s['lateral_rms_limit_m'], '<')
    ev.metrics['lateral_error_max_m'] = float(lat.max())
    y0, y1 = float(s['slip_y_m']), float(s['slip_y_end_m'])
    on = np.flatnonzero((yt >= y0) & (yt <= y1))
    if on.size:
        t_in, t_out = float(tt[on[0]]), float(tt[on[-1]])
        before = lat[(tt >= t_in - 2.0) & (tt < t_in)]
        level = max(float(before.max()) if before.size else 0.0, 0.005)
        peak_i = on[0] + int(np.argmax(lat[on[0]:]))
        after = np.flatnonzero((tt > t_out) & (lat <= level))
        t_rec = float(tt[after[0]] - t_out) if after.size else math.inf
        ev.metrics.update({'slip_entered_s': t_in, 'slip_left_s': t_out,
                           'lateral_before_slip_max_m': level,
                           'lateral_peak_after_slip_m': float(lat[on[0]:].max()),
                           'lateral_peak_at_s': float(tt[peak_i])})
        ev.checks['slip_recovery_s'] = Check(t_rec, s['recovery_limit_s'], '<=',
                                             'lateral error back to its pre-slip level after the '
                                             'wheels grip again')
    else:
        ev.checks['slip_recovery_s'] = Check(math.inf, s['recovery_limit_s'], '<=',
                                             'the cart never reached the slip patch')
    ev.metrics['final_cart_y_m'] = float(yt[-1])
    _rms_checks(ev, s, truth, est)
    _plots(run, tt, xt, yt, tht, est[0], est[1], st, ch, path)
    return ev
