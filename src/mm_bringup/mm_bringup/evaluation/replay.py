"""Checks of the replay scenarios: a node fed a recorded run's inputs reproduces its outputs.

Three scenarios (docs/mm_bringup.md "Replaying a recording into a node"): ``replay_platform``
(below), ``replay_cart_estimator`` (:func:`evaluate_replay_cart_estimator`: cart_pusher on a
cart run's sensor topics, /cart/estimate compared) and ``replay_teleop``
(:func:`evaluate_replay_teleop`: the Ch. 5 teleop graph and the bridge driven by a recorded /joy,
the EE path compared).

``replay_platform``: the bag player plays the source run's /odom and /scan (and /clock from bag
time) into a ``platform_controller`` started with the parameters it had in that run
(``parameters_from_source``). Both runs' ``/platform_controller/state`` (one message per /odom,
stamped with it) are matched at equal stamps; every number comes from the two recordings.

Settings read:

* ``source``: the source run (resolved to an absolute path by the scenario resolution);
* ``min_reproduced_share``: the share of the source's stamps (up to the replay's duration) the
  replay must have published (default 0.95);
* ``tolerance``: ``{channel: max abs difference}`` for the compared channels (units of the
  channel: m/s, rad/s, m, rad).

Checks: ``reproduced_share`` and ``max_abs_diff_<channel>`` for each channel of ``tolerance``.
Metrics: the counts, the stamps the replay missed or added, per channel the max and p99 abs
difference and the stamp of the max, the source's smallest speed-law scale (below 1: the laser
speed law acted, so /scan took part). Plot ``replay_v_omega.png``: recorded and replayed v and ω.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import EvaluationError
from ..source_run import recording_of
from .api import Check, Evaluation, RunData

STATE = '/platform_controller/state'
#: Compared channels and their default tolerance (exact reproduction gives 0; see
#: docs/mm_bringup.md "Replaying a recording into a node").
DEFAULT_TOLERANCE = {'v_cmd_mps': 1e-9, 'omega_cmd_radps': 1e-9, 's': 1e-9,
                     'cross_track_m': 1e-9}


def by_stamp(t: np.ndarray, ch: dict[str, np.ndarray], names) -> dict[int, np.ndarray]:
    """``{stamp [ns]: values of names}``; a stamp published twice keeps its first message."""
    out: dict[int, np.ndarray] = {}
    cols = np.column_stack([ch[n] for n in names]) if len(t) else np.zeros((0, len(names)))
    for k, row in zip(np.round(np.asarray(t) * 1e9).astype(np.int64), cols):
        out.setdefault(int(k), row)
    return out


def compare(source: dict[int, np.ndarray], replay: dict[int, np.ndarray], names,
            until_ns: int) -> dict:
    """Match two ``{stamp: values}`` maps at equal stamps (the source's up to ``until_ns``).

    Returns:
        ``share`` (matched / source stamps), ``n_source``, ``n_replay``, ``n_matched``,
        ``missed`` and ``extra`` (sorted stamps [ns]), ``t`` (matched stamps [s], (M,)),
        ``source`` and ``replay`` (M, len(names)) and per channel ``max``, ``p99``,
        ``t_max`` of the abs differences.
    """
    src = {k: v for k, v in source.items() if k <= until_ns}
    rep = {k: v for k, v in replay.items() if k <= until_ns}
    common = sorted(set(src) & set(rep))
    a = np.array([src[k] for k in common]).reshape(-1, len(names))
    b = np.array([rep[k] for k in common]).reshape(-1, len(names))
    t = np.array(common, dtype=float) * 1e-9
    diff = np.abs(a - b)
    per = {}
    for i, n in enumerate(names):
        d = diff[:, i]
        finite = np.isfinite(d)
        both_nan = np.isnan(a[:, i]) & np.isnan(b[:, i])
        d = np.where(both_nan, 0.0, np.where(finite, d, np.inf))
        j = int(np.argmax(d)) if d.size else 0
        per[n] = {'max': float(d.max()) if d.size else float('nan'),
                  'p99': float(np.percentile(d, 99)) if d.size else float('nan'),
                  't_max': float(t[j]) if d.size else None}
    return {'share': len(common) / len(src) if src else float('nan'), 'n_source': len(src),
            'n_replay': len(rep), 'n_matched': len(common),
            'missed': sorted(set(src) - set(rep)), 'extra': sorted(set(rep) - set(src)),
            't': t, 'source': a, 'replay': b, 'channels': per}


def evaluate_replay_platform(run: RunData) -> Evaluation:
    """The replayed platform_controller's state against the source run's at equal stamps."""
    ev = Evaluation()
    s = run.settings
    tol = {**DEFAULT_TOLERANCE, **(s.get('tolerance') or {})}
    names = list(tol)
    t_src, ch_src = _source_data(run).named(STATE)
    t_rep, ch_rep = run.named(STATE)
    for where, ch in (('source', ch_src), ('replay', ch_rep)):
        missing = [n for n in names if ch and n not in ch]
        if missing:
            raise EvaluationError(f'{where} {STATE} has no channel {", ".join(missing)}; '
                                  f'channels: {", ".join(ch)}')
    res = _match(run, ev, STATE, (t_src, ch_src), (t_rep, ch_rep if ch_rep else {}), tol)
    ev.metrics.update({
        'topics_played': _played(run),
        # below 1: the source's laser speed law acted, so /scan mattered in this replay
        'source_speed_scale_min': _min(ch_src.get('speed_scale'))})
    _plot(run, res, names)
    return ev


CART_EST = '/cart/estimate'
#: Channels of /cart/estimate (nav_msgs/Odometry, docs/mm_cart_pushing.md#node): the EKF's
#: axle-midpoint pose, its twist (v1 along the cart, omega) and the pose variances.
CART_DEFAULT_TOLERANCE = {'x_m': 1e-9, 'y_m': 1e-9, 'theta_rad': 1e-9, 'v1_mps': 1e-9,
                          'omega_radps': 1e-9, 'var_x_m2': 1e-12, 'var_y_m2': 1e-12,
                          'var_theta_rad2': 1e-12}
EE_GT = '/sim/ground_truth/ee_pose'
TELEOP_DEFAULT_TOLERANCE = {'ee_x_m': 1e-3, 'ee_y_m': 1e-3, 'ee_z_m': 1e-3}


def cart_estimate_channels(run: RunData) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """/cart/estimate as (stamps [s], {channel: values}) (channels of
    :data:`CART_DEFAULT_TOLERANCE`); yaw from the quaternion (z, w only: a planar estimate)."""
    msgs = run.messages(CART_EST)
    t = np.array([m[0] for m in msgs], dtype=float)
    rows = []
    for _, m in msgs:
        q, p, tw, c = m.pose.pose.orientation, m.pose.pose.position, m.twist.twist, \
            m.pose.covariance
        rows.append([p.x, p.y, 2.0 * np.arctan2(q.z, q.w), tw.linear.x, tw.angular.z,
                     c[0], c[7], c[35]])
    a = np.array(rows, dtype=float).reshape(-1, len(CART_DEFAULT_TOLERANCE))
    return t, {n: a[:, i] for i, n in enumerate(CART_DEFAULT_TOLERANCE)}


def ee_path_channels(run: RunData) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The bridge's ground-truth tool point (/sim/ground_truth/ee_pose, odom) as (stamps [s],
    {ee_x_m, ee_y_m, ee_z_m})."""
    t, p, _ = run.poses(EE_GT)
    return np.asarray(t, dtype=float), {n: p[:, i] for i, n in enumerate(TELEOP_DEFAULT_TOLERANCE)}


def _source_data(run: RunData) -> RunData:
    return RunData(recording_of(Path(run.settings['source'])), {}, {}, None, run.plots_dir)


def _match(run: RunData, ev: Evaluation, topic: str, src, rep, tol: dict) -> dict:
    """Match the replay's ``topic`` channels with the source's at equal stamps up to the run's
    duration; adds the checks ``reproduced_share`` and ``max_abs_diff_<channel>`` and the
    common metrics; returns :func:`compare`'s result."""
    s = run.settings
    names = list(tol)
    (t_src, ch_src), (t_rep, ch_rep) = src, rep
    if len(t_src) == 0:
        raise EvaluationError(f'the source {s["source"]} has no {topic}: nothing to compare')
    duration = float(run.scenario.get('duration_s', 0.0))
    res = compare(by_stamp(t_src, ch_src, names), by_stamp(t_rep, ch_rep, names)
                  if len(t_rep) else {}, names, int(round(duration * 1e9)))
    ev.checks['reproduced_share'] = Check(
        res['share'], float(s.get('min_reproduced_share', 0.95)), '>=',
        note=f'source {topic} stamps up to {duration:g} s that the replay published')
    for n in names:
        ev.checks[f'max_abs_diff_{n}'] = Check(res['channels'][n]['max'], float(tol[n]), '<=',
                                               note='at equal stamps')
    ev.metrics.update({
        'source': s['source'], 'compared_topic': topic, 'n_source': res['n_source'],
        'n_replay': res['n_replay'], 'n_matched': res['n_matched'],
        'missed_stamps_s': [k * 1e-9 for k in res['missed']][:50],
        'n_missed': len(res['missed']), 'n_extra': len(res['extra']),
        'channels': res['channels']})
    return res


def evaluate_replay_cart_estimator(run: RunData) -> Evaluation:
    """The replayed cart_pusher's /cart/estimate against the source run's at equal stamps.

    Settings: ``source``, ``min_reproduced_share`` and ``tolerance`` as for replay_platform
    (channels of :data:`CART_DEFAULT_TOLERANCE`). Metrics besides the match: the topics played,
    the source's scan updates (/cart_pusher/state ``scan_used`` = 1: the laser took part) and
    ticks, and the replay's; the estimate's travel over the compared stamps.
    """
    ev = Evaluation()
    tol = {**CART_DEFAULT_TOLERANCE, **(run.settings.get('tolerance') or {})}
    src = _source_data(run)
    res = _match(run, ev, CART_EST, cart_estimate_channels(src), cart_estimate_channels(run),
                 tol)
    until = float(run.scenario.get('duration_s', 0.0))
    ev.metrics['topics_played'] = {t: run.count(t) for t in
                                   ('/joint_states', '/wrist_ft', '/odom', '/scan', '/clock')}
    for where, r in (('source', src), ('replay', run)):
        t, ch = r.named('/cart_pusher/state')
        keep = t <= until + 1e-9
        ev.metrics[f'{where}_scan_updates'] = int(np.sum(np.asarray(
            ch.get('scan_used', np.zeros(len(t))))[keep] > 0.5)) if len(t) else 0
    xy = res['source'][:, :2]
    ev.metrics['source_travel_m'] = float(np.linalg.norm(xy[-1] - xy[0])) if len(xy) else 0.0
    _plot_channels(run, res, list(tol), ('x_m', 'y_m', 'theta_rad'),
                   ('x [m]', 'y [m]', 'θ [rad]'), 'replay_cart_estimate.png')
    return ev


def evaluate_replay_teleop(run: RunData) -> Evaluation:
    """The EE path of the teleop graph driven by the recorded /joy against the source run's
    (/sim/ground_truth/ee_pose at equal stamps).

    Settings: ``source``, ``min_reproduced_share``, ``tolerance`` (channels of
    :data:`TELEOP_DEFAULT_TOLERANCE`) and ``min_joy_share`` (the source's /joy stamps up to the
    duration the replay recorded, default 1.0). Metrics besides the match: both EE path lengths
    up to the duration, the /joy counts, the largest base pose difference (/odom) at equal
    stamps.
    """
    ev = Evaluation()
    s = run.settings
    tol = {**TELEOP_DEFAULT_TOLERANCE, **(s.get('tolerance') or {})}
    src = _source_data(run)
    res = _match(run, ev, EE_GT, ee_path_channels(src), ee_path_channels(run), tol)
    until_ns = int(round(float(run.scenario.get('duration_s', 0.0)) * 1e9))
    # The player sends the first follow_clock_lead_s of /joy at once, before the bridge's first
    # step; on a loaded machine the recorder can match the player's publisher after that burst,
    # so the check counts the stamps played on the followed clock and the burst is a metric.
    lead_ns = int(round(float((run.params.get('bag_player') or {})
                              .get('follow_clock_lead_s', 0.0)) * 1e9))
    joy = [set(k for k in (int(round(t * 1e9)) for t, _ in r.messages('/joy')) if k <= until_ns)
           for r in (src, run)]
    followed = {k for k in joy[0] if k > lead_ns}
    burst = joy[0] - followed
    ev.checks['joy_share'] = Check(len(followed & joy[1]) / len(followed) if followed
                                   else float('nan'),
                                   float(s.get('min_joy_share', 1.0)), '>=',
                                   note='source /joy stamps after the first lead the replay played '
                                        '(and recorded)')
    ev.metrics['joy_burst_recorded'] = {'source': len(burst), 'replay': len(burst & joy[1])}
    for where, key in (('source', 'source'), ('replay', 'replay')):
        p = res[key]
        ev.metrics[f'{where}_ee_path_m'] = float(np.sum(np.linalg.norm(np.diff(p, axis=0),
                                                                       axis=1))) if len(p) > 1 else 0.0
    ev.metrics['n_joy'] = {'source': len(joy[0]), 'replay': len(joy[1])}
    names = ['x', 'y', 'z']
    odo = [by_stamp(*_odom(r), names) for r in (src, run)]
    base = compare(*odo, names, until_ns)
    ev.metrics['base_max_abs_diff_m'] = {n: base['channels'][n]['max'] for n in names[:2]}
    _plot_channels(run, res, list(tol), ('ee_x_m', 'ee_y_m', 'ee_z_m'),
                   ('EE x [m]', 'EE y [m]', 'EE z [m]'), 'replay_ee_path.png')
    return ev


def _odom(run: RunData):
    t, p, _ = run.poses('/odom')
    return np.asarray(t, dtype=float), {n: p[:, i] for i, n in enumerate('xyz')}


def _plot_channels(run: RunData, res: dict, names, shown, labels, file: str) -> None:
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = res['t']
    fig, axes = plt.subplots(len(shown), 1, figsize=(8, 2.2 * len(shown) + 1), sharex=True)
    for ax, name, label in zip(np.atleast_1d(axes), shown, labels):
        i = names.index(name)
        ax.plot(t, res['source'][:, i], lw=2.5, alpha=0.5, label='recorded (source run)')
        ax.plot(t, res['replay'][:, i], lw=1.0, ls='--', label='replayed')
        ax.set_ylabel(label)
        ax.set_title(f'{name}: max |difference| {res["channels"][name]["max"]:.3g}', fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel('stamp [s, sim]')
    fig.suptitle(f'replay: {res["n_matched"]} of {res["n_source"]} source stamps reproduced',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(run.plots_dir / file, dpi=100)
    plt.close(fig)


def _min(v) -> float | None:
    v = np.asarray(v if v is not None else [], dtype=float)
    v = v[np.isfinite(v)]
    return float(v.min()) if v.size else None


def _played(run: RunData) -> dict[str, int]:
    return {t: run.count(t) for t in ('/odom', '/scan', '/clock')}


def _plot(run: RunData, res: dict, names) -> None:
    if not getattr(run, 'draw_plots', True):   # mm-scenario run --no-plots
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = res['t']
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, name, label in zip(axes, ('v_cmd_mps', 'omega_cmd_radps'),
                               ('v [m/s]', 'ω [rad/s]')):
        if name not in names:
            continue
        i = names.index(name)
        ax.plot(t, res['source'][:, i], lw=2.5, alpha=0.5, label='recorded (source run)')
        ax.plot(t, res['replay'][:, i], lw=1.0, ls='--', label='replayed')
        ax.set_ylabel(label)
        d = res['channels'][name]['max']
        ax.set_title(f'{name}: max |difference| {d:.3g}', fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel('stamp [s, sim]')
    fig.suptitle(f'replay: {res["n_matched"]} of {res["n_source"]} source stamps reproduced',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(run.plots_dir / 'replay_v_omega.png', dpi=100)
    plt.close(fig)
