"""Checks of the control loop itself, common to every scenario with a controller in the loop.

From the recording alone:

* ``ticks_answered``: the share of the synchronous sensor messages (arm: /joint_states; base:
  /odom) the controller answered, from its first tick on, as the controller counts them itself
  on /diagnostics (``span_*``, :mod:`mm_common.ros.tick_span`): a recorder that loses samples on a
  loaded machine does not change it. 1 in lockstep by construction. ``first_tick_s``: the stamp of
  its first tick (how long the bridge ran before the controller answered). Without those keys
  (an older recording), commands per sensor message in the recording;
  ``ticks_answered_recorded`` is that ratio in any case.
* command age (arm): the arm controller's own measurement on /diagnostics
  (:mod:`mm_arm_ctrl.command_age`: the joint-state stamp a command answers to the step the bridge
  applied it, from the applied-effort echo), p50 / p99 / max over the run; 0 in lockstep, one
  step when a realtime reply makes the next step.
* the bridge's deadline misses (lockstep: late inputs; realtime: the stepping thread more than
  100 ms behind the wall clock) and the share of steps its drive watchdog held the arm for want
  of a fresh command (``arm_holding`` on /sim_bridge/state, after the first command).
* the arm controller's ``stale_states``: states it held on because they were older than its
  ``joint_state_timeout_s`` when processed;
* ``sim_bridge.torque_at_limit_share``: the share of /joint_states whose applied effort has a
  joint at its torque limit (a loop that lost its commands or diverged shows here).
* ``recording.joint_states_missing``: the bridge's /joint_states the recording lacks
  (:func:`missing_joint_states`). The bridge sends one every ``joint_states_rate_hz`` period, so a
  gap in the stamps of its consecutive samples is samples lost on the way to the recorder,
  including those a starved recorder's reader history overwrote, which DDS does not count as
  lost. :func:`mm_bringup.metrics.incomplete_recording` fails a run that lacks any.

In realtime mode (``sim_bridge.mode: realtime``) the first three are checks with the limits of
:data:`REALTIME_LIMITS` when a controller is in the loop (the bridge alone, as in ``smoke``, has
no loop to judge: its misses are reported); in lockstep they are reported as metrics. A run whose
bridge delays /joint_states (the link fault ``delay_topics``, ``publish_delay_s`` of sim time)
adds that delay to the command-age limit: the age counts from the state's stamp, so the delay is
in every command's age by construction, and the check still judges what the controller adds.
"""
from __future__ import annotations

import numpy as np

from .api import Check, RunData

#: Realtime limits: ticks answered [share], command age p99 [ms], bridge deadline misses.
REALTIME_LIMITS = {'ticks_answered': 0.95, 'command_age_p99_ms': 2.0, 'deadline_misses': 0}

#: A joint's applied torque at or beyond this share of its limit counts as "at the limit".
AT_LIMIT = 0.999

#: (command topic, sensor topic it answers) per controller.
LOOPS = {'arm_controller': ('/arm_effort_controller/commands', '/joint_states'),
         'platform_controller': ('/cmd_vel', '/odom')}
#: The bridge's rate parameter [Hz] of each controller's sensor topic, and its default.
SENSOR_RATE = {'arm_controller': ('joint_states_rate_hz', 1000.0),
               'platform_controller': ('odom_rate_hz', 100.0)}


def loop_metrics(run: RunData) -> dict[str, float]:
    """The loop's numbers (see the module docstring) for the controllers of this run."""
    from mm_common.ros.tick_span import answered_share
    m: dict[str, float] = {}
    bridge = run.params.get('sim_bridge') or {}
    for node, (cmd, sensor) in LOOPS.items():
        if node not in run.params:
            continue
        n_cmd, n_sensor = run.count(cmd), run.count(sensor)
        if n_sensor:
            m[f'{node}.ticks_answered_recorded'] = n_cmd / n_sensor
        d = run.last_diagnostics(node)
        key, default = SENSOR_RATE[node]
        share = answered_share(d.get('span_ticks', 0.0), d.get('span_first_stamp_s', -1.0),
                               d.get('span_last_stamp_s', -1.0),
                               1.0 / float(bridge.get(key, default)))
        if share is not None:
            m[f'{node}.ticks_answered'] = share
            m[f'{node}.first_tick_s'] = d['span_first_stamp_s']
        elif n_sensor:
            m[f'{node}.ticks_answered'] = n_cmd / n_sensor
    diag = run.last_diagnostics('arm_controller') if 'arm_controller' in run.params else {}
    for k in ('command_age_p50_ms', 'command_age_p99_ms', 'command_age_max_ms',
              'command_age_matched', 'command_age_unmatched', 'stale_states'):
        if k in diag:
            m[f'arm_controller.{k}'] = diag[k]
    if 'arm_controller' in run.params and '/joint_states' in run.topics:
        m['sim_bridge.torque_at_limit_share'] = _at_limit_share(run)
    if '/joint_states' in run.topics:
        recorded, missing = missing_joint_states(run)
        m['recording.joint_states'] = float(recorded)
        m['recording.joint_states_missing'] = float(missing)
    t, ch = run.named('/sim_bridge/state')
    if t.size:
        m['sim_bridge.deadline_misses'] = float(ch['deadline_misses'][-1])
        if 'arm_controller' in run.params and 'arm_holding' in ch:
            _tc, _ = run.float_arrays('/arm_effort_controller/commands')
            started = t >= (_tc[0] if _tc.size else np.inf)
            if started.any():
                m['sim_bridge.arm_held_share'] = float(np.mean(ch['arm_holding'][started] > 0.5))
        m['sim_bridge.step_time_us_p50'] = float(np.percentile(ch['step_time_us'], 50))
        m['sim_bridge.step_time_us_p99'] = float(np.percentile(ch['step_time_us'], 99))
    return m


def missing_joint_states(run: RunData) -> tuple[int, int]:
    """(the bridge's /joint_states in the recording, those of its samples the recording lacks).

    The bridge stamps its samples at multiples of its period (``timestep_s`` times the steps per
    ``joint_states_rate_hz``), one per period, from its first step on. Of its samples in the
    recording (:func:`mm_bringup.evaluation.arm.is_bridge_joint_state`: a fault scenario's
    malformed ones are not the bridge's), every period between the first and the last stamp
    should be there, less those the bridge itself did not send (its seeded link-fault drops,
    :func:`mm_sim_bridge.link_faults.dropped`). The count is independent of the recording's
    order; after a bridge reset the two timelines share their stamps, so a sample missing from
    one of them only is not counted.
    """
    from mm_sim_bridge.link_faults import dropped
    from .arm import is_bridge_joint_state
    bridge = run.params.get('sim_bridge') or {}
    dt = float(bridge.get('timestep_s', 0.001))
    per = max(1, round(1.0 / (float(bridge.get('joint_states_rate_hz', 1000.0)) * dt)))
    fraction = float(bridge.get('drop_fraction', 0.0) or 0.0)
    seed = int(bridge.get('drop_seed', 0) or 0)
    drops = fraction > 0 and 'joint_states' in tuple(bridge.get('drop_topics') or ())
    ks = [int(round(t / dt)) for t, msg in run.messages('/joint_states')
          if np.isfinite(t) and is_bridge_joint_state(msg)]
    if not ks:
        return 0, 0
    have = np.unique(np.asarray(ks, dtype=np.int64))
    holes = np.setdiff1d(np.arange(have[0], have[-1] + 1, per, dtype=np.int64), have)
    missing = sum(1 for j in holes.tolist()
                  if not (drops and dropped(seed, 'joint_states', j, fraction)))
    return len(ks), missing


def _at_limit_share(run: RunData) -> float:
    from mm_common import puma560_params as P
    from .arm import joint_states_of_bridge
    effort = joint_states_of_bridge(run)[3]    # the bridge's samples (not a fault's malformed)
    if effort.size == 0:
        return 0.0
    at = np.abs(effort) >= AT_LIMIT * np.asarray(P.TORQUE_LIMITS_NM)
    return float(np.mean(at.any(axis=1)))


def injected_joint_state_delay_ms(bridge: dict) -> float:
    """The bridge's injected /joint_states delay [ms of sim time] from its parameters (0 without
    one: ``delay_topics`` without ``joint_states`` or ``publish_delay_s`` 0)."""
    topics = bridge.get('delay_topics') or ()
    if isinstance(topics, str):
        topics = (topics,)
    if 'joint_states' not in topics:
        return 0.0
    return 1e3 * float(bridge.get('publish_delay_s') or 0.0)


def loop_checks(run: RunData, m: dict[str, float]) -> dict[str, Check]:
    """Realtime mode: the loop's checks (none in lockstep, where the metrics are reported)."""
    if run.params.get('sim_bridge', {}).get('mode') != 'realtime':
        return {}
    lim = REALTIME_LIMITS
    checks = {}
    for node in LOOPS:
        key = f'{node}.ticks_answered'
        if key in m:
            checks[f'realtime_{node}_ticks_answered'] = Check(
                m[key], lim['ticks_answered'], '>=',
                f'share of {LOOPS[node][1]} answered from the first tick on, as {node} counts '
                'them')
    age_limit, age_note = lim['command_age_p99_ms'], ''
    delay_ms = injected_joint_state_delay_ms(run.params.get('sim_bridge') or {})
    if delay_ms:
        age_limit += delay_ms
        age_note = f' ({lim["command_age_p99_ms"]:g} ms + the injected /joint_states delay)'
    if 'arm_controller.command_age_p99_ms' in m:
        checks['realtime_command_age_p99_ms'] = Check(
            m['arm_controller.command_age_p99_ms'], age_limit, '<=',
            'joint-state stamp a command answers to the step it is applied, p99 [ms]' + age_note)
    elif 'arm_controller' in run.params:
        checks['realtime_command_age_p99_ms'] = Check(
            float('inf'), age_limit, '<=',
            'no command age on /diagnostics: no command was matched to its applied echo')
    if 'sim_bridge.deadline_misses' in m and any(node in run.params for node in LOOPS):
        checks['realtime_no_deadline_misses'] = Check(
            m['sim_bridge.deadline_misses'], lim['deadline_misses'], '<=',
            'the bridge never fell 100 ms behind the wall clock')
    return checks
