"""Checks for smoke scenarios: the simulation advanced and the topics arrived at their rates.

Settings read (all optional):

* ``expected_rates_hz``: ``{topic: rate}`` sim-time rates to check, e.g.
  ``{/clock: 1000, /joint_states: 1000, /odom: 100}``;
* ``rate_tolerance``: accepted relative shortfall of a measured rate (default 0.05);
* ``min_sim_fraction``: the last /clock must reach this fraction of the duration (0.95).

Rates are measured from the recording: (count - 1) / (last - first) of the messages' times
(header stamp, else the recorder's sim log time).
"""
from __future__ import annotations

import numpy as np

from mm_common.ros.conversions import stamp_to_s

from .api import Check, Evaluation, RunData


def measured_rate_hz(times: np.ndarray) -> float:
    """Mean rate [Hz] of a sequence of sim times [s] (nan with fewer than two samples)."""
    times = np.asarray(times, dtype=float)
    if times.size < 2 or times[-1] <= times[0]:
        return float('nan')
    return (times.size - 1) / (times[-1] - times[0])


def evaluate_smoke(run: RunData) -> Evaluation:
    """Sim time advanced to the duration; every expected topic at its rate; plots of rates."""
    ev = Evaluation()
    duration = float(run.scenario.get('duration_s', 0.0))
    frac = float(run.settings.get('min_sim_fraction', 0.95))
    tol = float(run.settings.get('rate_tolerance', 0.05))
    clock = run.messages('/clock')
    last = max((stamp_to_s(m.clock) for _, m in clock), default=0.0)
    ev.checks['sim_time_reached_s'] = Check(last, frac * duration, '>=',
                                            note='last /clock in the recording')
    rates = {}
    for topic, rate in (run.settings.get('expected_rates_hz') or {}).items():
        times = np.array([t for t, _ in run.messages(topic)])
        if topic == '/clock':
            times = np.array([stamp_to_s(m.clock) for _, m in clock])
        r = measured_rate_hz(times)
        rates[topic] = r
        ev.checks[f'rate_hz{topic.replace("/", "_")}'] = Check(
            r, (1.0 - tol) * float(rate), '>=', note=f'expected {rate} Hz')
    ev.metrics['topic_rates_hz'] = {k: (None if np.isnan(v) else round(float(v), 3))
                                    for k, v in rates.items()}
    ev.metrics['topics_recorded'] = len(run.topics)
    if rates and getattr(run, 'draw_plots', True):
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        names = list(rates)
        expected = [float(run.settings['expected_rates_hz'][n]) for n in names]
        x = np.arange(len(names))
        ax.bar(x - 0.2, expected, 0.4, label='expected')
        ax.bar(x + 0.2, [0 if np.isnan(rates[n]) else rates[n] for n in names], 0.4,
               label='measured')
        ax.set_xticks(x, names, rotation=20, ha='right')
        ax.set_ylabel('rate [Hz, sim time]')
        ax.set_yscale('log')
        ax.legend()
        ax.set_title(f'{run.scenario.get("scenario", "smoke")}: topic rates')
        fig.tight_layout()
        fig.savefig(run.plots_dir / 'topic_rates.png', dpi=110)
        plt.close(fig)
    return ev
