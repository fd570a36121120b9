"""After a run: evaluation, ``DIR/metrics.json`` and ``DIR/plots/``.

``metrics.json`` fields:

* ``scenario``, ``variant``, ``seed``, ``duration_s``, ``compose``, ``cpu_affinity`` (process
  -> CPUs, empty when unpinned), ``thread_priority`` (process -> SCHED_FIFO priority, empty
  when none), ``domain_id``;
* ``sim_time_s`` (last /clock the runner saw), ``wall_time_s`` (from the start call to the
  stop), ``real_time_factor`` = sim / wall;
* ``deadline_misses``: the bridge's counter, read from the recording (the last value of a
  ``deadline_misses`` key of the bridge's /diagnostics status, else the channel of that name on
  ``/sim_bridge/state``); null when the bridge does not publish one;
* ``checks``: ``{name: {value, limit, op, ok}}`` from the scenario's evaluation function;
  ``reported``: comparisons of the same form it reports without judging them (they never fail
  the run); ``metrics``: its extra numbers; ``failed_checks``; ``failures`` (run errors); ``ok``;
* ``recording``: message count, topics, per-topic counts, messages dropped by the recorder and
  lost in DDS; a recording that misses any is a failure (the checks read it);
* ``processes``: ``{name: {cpu_s, cpu_share, cpu_total_s, max_rss_mb}}`` of every process the
  runner started and of the runner itself, read from /proc just before teardown (``cpu_s`` and
  ``cpu_share`` from the start call to then, ``cpu_total_s`` since the process started;
  children included); ``graph_peak_rss_mb``: the sum of ``max_rss_mb`` over the started
  processes (the runner not included).

Every number comes from the run (the runner's measurements or the recording), none is
hard-coded.
"""
from __future__ import annotations

import importlib
import json
import math
import traceback
from pathlib import Path
from typing import Any

import yaml

from .evaluation.api import Baseline, Evaluation, Recording, RunData, _jsonable
from .runner import RunResult
from .scenario import ResolvedRun

DEADLINE_KEYS = ('deadline_misses', 'lockstep_deadline_misses')
BRIDGE_STATE = '/sim_bridge/state'


def load_function(ref: str):
    """``module:function`` -> the callable (ImportError/AttributeError with the reason)."""
    mod, _, fn = ref.partition(':')
    return getattr(importlib.import_module(mod), fn)


def bridge_deadline_misses(recording: Recording) -> int | None:
    """The bridge's deadline-miss counter at the end of the recording (None when absent)."""
    last = None
    try:
        for _t, msg in recording.decoded(BRIDGE_STATE):
            for k in DEADLINE_KEYS:
                if k in msg.name:
                    last = msg.position[list(msg.name).index(k)]
        if last is None:
            for _t, msg in recording.decoded('/diagnostics'):
                for st in msg.status:
                    if 'sim_bridge' not in st.name and 'bridge' not in st.hardware_id:
                        continue
                    for kv in st.values:
                        if kv.key in DEADLINE_KEYS:
                            try:
                                last = float(kv.value)
                            except ValueError:
                                pass
    except Exception:  # noqa: BLE001 - a damaged file is reported by the checks
        return None
    return None if last is None else int(last)


def clock_trace(recording: Recording) -> tuple[list[float], list[float]]:
    """(wall receive time [s] from the first message, sim time [s]) of every recorded /clock."""
    from .recorder_node import clock_ns_from_cdr
    wall, sim = [], []
    for _log, publish_ns, data in recording.raw('/clock'):
        t = clock_ns_from_cdr(data)
        if t is not None:
            wall.append(publish_ns * 1e-9)
            sim.append(t * 1e-9)
    if wall:
        w0 = wall[0]
        wall = [w - w0 for w in wall]
    return wall, sim


def plot_clock(recording: Recording, plots_dir: Path) -> Path | None:
    """``plots/clock.png``: sim time over wall time (the slope is the real-time factor)."""
    wall, sim = clock_trace(recording)
    if len(wall) < 2:
        return None
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.5))
    step = max(1, len(wall) // 5000)
    ax.plot(wall[::step], sim[::step], lw=1.2, label='sim time')
    ax.plot([0, wall[-1]], [0 + sim[0], sim[0] + wall[-1]], 'k--', lw=0.8, label='real time')
    ax.set_xlabel('wall time [s]')
    ax.set_ylabel('sim time [s]')
    rtf = (sim[-1] - sim[0]) / wall[-1] if wall[-1] > 0 else float('nan')
    ax.set_title(f'simulation progress (RTF {rtf:.2f})')
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(plots_dir) / 'clock.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def recording_summary(out_dir: Path) -> dict:
    """Counts from the bag's metadata.yaml (written by the recorder when it closes)."""
    meta = Path(out_dir) / 'metadata.yaml'
    if not meta.is_file():
        return {}
    info = (yaml.safe_load(meta.read_text()) or {}).get('rosbag2_bagfile_information', {})
    topics = {t['topic_metadata']['name']: t['message_count']
              for t in info.get('topics_with_message_count', [])}
    custom = info.get('custom_data') or {}
    try:
        lost = json.loads(custom.get('mm_lost') or '{}')
    except ValueError:
        lost = {}
    return {'message_count': info.get('message_count', 0), 'topics': len(topics),
            'per_topic': topics, 'dropped': int(custom.get('mm_dropped', 0) or 0),
            'lost': lost}


def missing_messages(recording: dict) -> tuple[dict[str, int], int]:
    """({topic: messages lost in DDS}, messages dropped by the recorder) of a ``recording``
    summary; topics that lost none are left out."""
    lost = {t: int(n) for t, n in (recording.get('lost') or {}).items() if int(n)}
    return lost, int(recording.get('dropped') or 0)


def incomplete_recording(recording: dict, loop: dict | None = None) -> str | None:
    """The failure for a recording that misses messages, or None: the checks read the
    recording, so they would be computed from part of the run. Missing are messages lost in
    DDS, dropped by the recorder, and (``loop``: ``metrics['loop']``) the bridge's
    /joint_states absent from it (``recording.joint_states_missing``,
    :func:`mm_bringup.evaluation.loop.missing_joint_states`: a starved recorder's reader history
    overwritten, which DDS does not report)."""
    lost, dropped = missing_messages(recording)
    gaps = int((loop or {}).get('recording.joint_states_missing', 0) or 0)
    if not lost and not dropped and not gaps:
        return None
    return (f'the recording is incomplete: {sum(lost.values())} messages lost in DDS '
            f'({", ".join(f"{t}: {n}" for t, n in sorted(lost.items())) or "none"}), '
            f'{dropped} dropped by the recorder and {gaps} of the bridge\'s /joint_states '
            'missing, so the checks were computed from part of the run; the recorder could not '
            'keep up (machine overloaded, or processes under SCHED_FIFO starving it: '
            'docs/mm_bringup.md "Thread priority")')


def evaluate(run: ResolvedRun, result: RunResult, baseline: Baseline | None = None,
             recording: Recording | None = None,
             plots: bool = True) -> tuple[Evaluation, list[str]]:
    """Run the scenario's evaluation on the recording (``baseline``: the run it compares
    against, from the same invocation; ``plots``: draw them); (evaluation, errors)."""
    errors: list[str] = []
    mcap_path = result.out_dir / 'run.mcap'
    draw, plots_dir = plots, result.out_dir / 'plots'
    plots_dir.mkdir(parents=True, exist_ok=True)
    if recording is None:
        try:
            recording = Recording(mcap_path)
        except FileNotFoundError:
            return Evaluation(), [f'no recording at {mcap_path}']
        except Exception as exc:  # noqa: BLE001 - a damaged file is the run's failure
            return Evaluation(), [f'cannot read {mcap_path}: {type(exc).__name__}: {exc}']
    try:
        if draw:
            plot_clock(recording, plots_dir)
    except Exception as exc:  # noqa: BLE001 - a plot must not hide the checks
        errors.append(f'clock plot: {type(exc).__name__}: {exc}')
    if not run.evaluate:
        if run.smoke:
            return Evaluation(), errors
        return Evaluation(), errors + [f'scenario {run.scenario} has no "evaluate" function']
    try:
        fn = load_function(run.evaluate)
    except (ImportError, AttributeError) as exc:
        return Evaluation(), errors + [f'cannot load evaluate {run.evaluate}: {exc}']
    try:
        data = RunData(mcap_path, run.settings, run.params, run.variant or '', plots_dir,
                       scenario=run.to_json(), baseline=baseline, recording=recording,
                       draw_plots=draw)
        ev = fn(data)
        if not isinstance(ev, Evaluation):
            raise TypeError(f'{run.evaluate} returned {type(ev).__name__}, not Evaluation')
        add_loop_evaluation(data, ev)
    except Exception as exc:  # noqa: BLE001 - report the evaluation's failure, keep metrics
        tb = traceback.format_exc(limit=4)
        return Evaluation(), errors + [f'evaluation {run.evaluate} failed: '
                                       f'{type(exc).__name__}: {exc}\n{tb}']
    return ev, errors


def add_loop_evaluation(data: RunData, ev: Evaluation) -> None:
    """The control loop's own numbers (``metrics['loop']``) and, in realtime mode, its checks
    (:mod:`mm_bringup.evaluation.loop`), for every scenario with a controller in the loop."""
    from .evaluation.loop import loop_checks, loop_metrics
    lm = loop_metrics(data)
    if lm:
        ev.metrics['loop'] = lm
        ev.checks.update(loop_checks(data, lm))


def build_metrics(run: ResolvedRun, result: RunResult, ev: Evaluation,
                  eval_errors: list[str], bag: Recording | None = None) -> dict[str, Any]:
    """The ``metrics.json`` mapping (see the module docstring)."""
    rtf = result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else float('nan')
    failures = list(result.failures) + list(eval_errors)
    recording = recording_summary(result.out_dir)
    missing = incomplete_recording(recording, ev.metrics.get('loop'))
    if missing:
        failures.append(missing)
    checks = {n: c.to_json() for n, c in ev.checks.items()}
    failed = ev.failed()
    return {
        'scenario': run.scenario,
        'variant': run.variant,
        'seed': run.seed,
        'duration_s': run.duration_s,
        'compose': result.compose,
        'cpu_affinity': dict(result.cpu_affinity),
        'thread_priority': dict(result.thread_priority),
        'domain_id': result.domain_id,
        'sim_time_s': round(result.sim_time_s, 6),
        'wall_time_s': round(result.wall_time_s, 3),
        'startup_s': round(result.startup_s, 3),
        'real_time_factor': _jsonable(round(rtf, 4) if math.isfinite(rtf) else rtf),
        'deadline_misses': bridge_deadline_misses(bag) if bag is not None else None,
        'checks': checks,
        'reported': {n: c.to_json() for n, c in ev.reported.items()},
        'metrics': {k: _jsonable(v) for k, v in ev.metrics.items()},
        'failed_checks': failed,
        'failures': failures,
        'ok': not failures and not failed,
        'exit_codes': result.exit_codes,
        'events_published': result.events_published,
        'shm_files_removed': result.shm_removed,
        'recording': recording,
        'processes': result.processes,
        'graph_peak_rss_mb': result.graph_peak_rss_mb,
    }


def write_metrics(run: ResolvedRun, result: RunResult, baseline: Baseline | None = None,
                  plots: bool = True) -> dict[str, Any]:
    """Evaluate (against ``baseline`` when given; with plots unless ``plots`` is False) and
    write ``DIR/metrics.json``; return the metrics. The recording is read once for all of it
    (:class:`Recording`)."""
    recording = None
    try:
        recording = Recording(result.out_dir / 'run.mcap')
    except Exception:  # noqa: BLE001 - evaluate() reports a missing or damaged file
        pass
    if result.failures and result.sim_time_s <= 0.0:
        ev, errors = Evaluation(), ['not evaluated: the simulation never started']
        (result.out_dir / 'plots').mkdir(parents=True, exist_ok=True)
    else:
        ev, errors = evaluate(run, result, baseline, recording, plots)
    metrics = build_metrics(run, result, ev, errors, recording)
    (result.out_dir / 'metrics.json').write_text(json.dumps(metrics, indent=2, default=str))
    return metrics
