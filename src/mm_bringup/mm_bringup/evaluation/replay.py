"""Checks of the replay scenarios: a node fed a recorded run's inputs reproduces its outputs.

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
    src_run = RunData(recording_of(Path(s['source'])), {}, {}, None, run.plots_dir)
    t_src, ch_src = src_run.named(STATE)
    t_rep, ch_rep = run.named(STATE)
    if len(t_src) == 0:
        raise EvaluationError(f'the source {s["source"]} has no {STATE}: nothing to compare')
    for where, ch in (('source', ch_src), ('replay', ch_rep)):
        missing = [n for n in names if ch and n not in ch]
        if missing:
            raise EvaluationError(f'{where} {STATE} has no channel {", ".join(missing)}; '
                                  f'channels: {", ".join(ch)}')
    duration = float(run.scenario.get('duration_s', 0.0))
    res = compare(by_stamp(t_src, ch_src, names), by_stamp(t_rep, ch_rep, names) if ch_rep
                  else {}, names, int(round(duration * 1e9)))
    ev.checks['reproduced_share'] = Check(
        res['share'], float(s.get('min_reproduced_share', 0.95)), '>=',
        note=f'source {STATE} stamps up to {duration:g} s that the replay published')
    for n in names:
        ev.checks[f'max_abs_diff_{n}'] = Check(res['channels'][n]['max'], float(tol[n]), '<=',
                                               note='at equal stamps')
    ev.metrics.update({
        'source': s['source'], 'n_source': res['n_source'], 'n_replay': res['n_replay'],
        'n_matched': res['n_matched'], 'missed_stamps_s': [k * 1e-9 for k in res['missed']][:50],
        'n_missed': len(res['missed']), 'n_extra': len(res['extra']),
        'channels': res['channels'], 'topics_played': _played(run),
        # below 1: the source's laser speed law acted, so /scan mattered in this replay
        'source_speed_scale_min': _min(ch_src.get('speed_scale'))})
    _plot(run, res, names)
    return ev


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
