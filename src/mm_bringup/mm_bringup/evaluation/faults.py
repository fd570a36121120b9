"""Checks of the fault-injection scenarios from ``DIR/faults.json`` (:mod:`mm_bringup.faults`).

* :func:`evaluate_kill`: after the SIGKILL of a node, every controller of the run names a stale
  input in /diagnostics and stops commanding within its timeout (plus ``detection_slack_s`` of
  wall time for the watchdog period and the loaded machine), every command stayed finite and
  within the limits, and every other node exited 0 on the teardown's SIGINT (it was alive to
  the end: nothing crash-looped or died).
* :func:`evaluate_arm_malformed`: the arm scenario's own checks
  (:func:`mm_bringup.evaluation.arm.evaluate_arm`) plus: malformed messages were published on
  every listed topic, the arm controller counted rejections, every command was finite and within
  the limits, every node exited 0.

Settings read: ``detection_slack_s`` (default 0.5).
"""
from __future__ import annotations

import json
from pathlib import Path

from .api import Check, Evaluation, RunData

#: node -> (parameter, default [s], the watchdog's period [s]) of its input timeout on wall time.
WALL_TIMEOUTS = {'arm_controller': (('joint_state_timeout_s', 0.05), 0.2, 0.5),
                 'platform_controller': (('odom_timeout_s', 0.5), 0.1, 0.0)}


def load_record(run: RunData) -> dict:
    path = Path(run.mcap_path).parent / 'faults.json'
    return json.loads(path.read_text())


def _exit_checks(ev: Evaluation, rec: dict) -> None:
    for name, code in sorted(rec['exit_codes'].items()):
        if name in rec['killed'] or name == 'recorder':
            continue
        ev.checks[f'{name}_exit_status'] = Check(code if code is not None else -999, 0, '==',
                                                 note='after the SIGINT of the teardown')


def _command_checks(ev: Evaluation, rec: dict) -> None:
    bad = sum(c['bad'] for c in rec['commands'].values())
    ev.checks['commands_finite_within_limits'] = Check(
        bad, 0, '==', note='commands seen by the runner that were not finite or beyond limits')
    for topic, c in rec['commands'].items():
        ev.metrics[f'commands{topic.replace("/", "_")}'] = c['count']
        ev.metrics[f'max_abs_over_limit{topic.replace("/", "_")}'] = c['max_abs_over_limit']


def evaluate_kill(run: RunData) -> Evaluation:
    ev = Evaluation()
    rec = load_record(run)
    slack = float(run.settings.get('detection_slack_s', 0.5))
    ev.checks['node_killed'] = Check(len(rec['killed']), 1, '>=', note=str(list(rec['killed'])))
    cmd_topic = {'arm_controller': '/arm_effort_controller/commands',
                 'platform_controller': '/cmd_vel'}
    for node, ((param, default), period, floor) in WALL_TIMEOUTS.items():
        if node not in rec['exit_codes'] or node in rec['killed']:
            continue
        timeout = max(float(run.params.get(node, {}).get(param, default)), floor)
        limit = timeout + period + slack
        first = rec['stale_after_ref_s'].get(node, {})
        t_stale = min(first.values()) if first else float('inf')
        ev.checks[f'{node}_reports_stale_s'] = Check(
            t_stale, limit, '<=', note=f'first stale.* after the kill: {sorted(first)}')
        last = rec['commands'][cmd_topic[node]]['last_after_ref_s']
        ev.checks[f'{node}_stops_commanding_s'] = Check(
            last if last is not None else 0.0, limit, '<=',
            note=f'last {cmd_topic[node]} after the kill')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def evaluate_arm_malformed(run: RunData) -> Evaluation:
    from .arm import evaluate_arm
    ev = evaluate_arm(run)
    rec = load_record(run)
    topics = sorted({t for f in rec['faults'] for t in f['malformed']})
    for t in topics:
        ev.checks[f'malformed_published{t.replace("/", "_")}'] = Check(
            rec['malformed_published'].get(t, 0), 1, '>=')
    arm = rec['diagnostics_last'].get('arm_controller', {})
    ev.checks['arm_rejected_total'] = Check(int(arm.get('rejected_total', 0)), 1, '>=',
                                            note='the last /diagnostics of arm_controller')
    ev.metrics['arm_rejections'] = {k: int(v) for k, v in arm.items()
                                    if k.startswith('rejected.')}
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev
