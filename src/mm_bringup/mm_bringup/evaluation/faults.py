"""Checks of the fault-injection scenarios from ``DIR/faults.json`` (:mod:`mm_bringup.faults`).

* :func:`evaluate_kill`: after the SIGKILL of a node, every controller of the run names a stale
  input in /diagnostics and stops commanding within its timeout (plus ``detection_slack_s`` of
  wall time for the watchdog period and the loaded machine), every command stayed finite and
  within the limits, and every other node exited 0 on the teardown's SIGINT (it was alive to
  the end: nothing crash-looped or died).
* :func:`evaluate_arm_malformed`: the arm scenario's own checks
  (:func:`mm_bringup.evaluation.arm.evaluate_arm`) plus: malformed messages were published on
  every listed topic, the arm controller counted rejections, no node counted a clock reset (an
  injected sample is stamped behind the bridge's: only a valid one may start a new epoch), the
  bridge missed no deadline (an injected /joint_states displacing the due sample of a lockstep
  reader would leave that step unanswered), every command was finite and within the limits,
  every node exited 0. :func:`evaluate_platform_malformed`: the same for the platform's inputs.
  :func:`evaluate_cart_malformed` (cart_straight's checks; /wrist_ft, /scan, /wrench_target) and
  :func:`evaluate_teleop_malformed` (mm_teleop's checks; /joy): the same with a rejection count
  per malformed topic from the node that reads it (:data:`REJECTED_BY`).

* :func:`evaluate_estop`: /estop true (a scenario event), a re-arm while it is still true, /estop
  false, a re-arm after it (``rearm`` faults): each node reports the e-stop, refuses the early
  re-arm and accepts the later one; the platform's /cmd_vel is zero from
  ``estop_command_slack_s`` after the event; the base comes to rest within v/a_max +
  ``stop_slack_s`` and stays there through the false until the re-arm; the held arm's joint
  speeds stay below ``hold_speed_radps`` from ``hold_settle_s`` after the event; the base
  moves again after the re-arm, no faster than ``resume_speed_factor`` times its speed peak
  before the e-stop (when set: the coordinator resumes from the measured state, it does not
  catch up a target that moved on);
  the coordinator (when it runs) reports the e-stop and its re-arm like the others; commands
  finite and within limits; every node exits 0.

* :func:`evaluate_reset`: the bridge reset (a ``reset`` fault) was accepted and the sim clock
  went back once; after it every node's /diagnostics counts the jump (``clock_resets``, the
  bridge's ``resets``), the bridge missed no deadline, and the second pass's /odom repeats the
  first pass's at every stamp both have (``repeat_tol_m``, ``repeat_tol_mps``): the controllers
  started over from their initial state, not from the old timeline's; commands finite and within
  limits; every node exits 0.

* :func:`evaluate_restart`: a node SIGKILLed and started again (``kill`` with
  ``restart_after_s``): the scenario's own evaluation (``restart_evaluate`` setting, e.g.
  mm_multi_task's goals) passes on the run; the node was restarted; its first /ee_target after
  the restart is within ``restart_jump_tol_m`` of the measured tool point (ground truth) at that
  stamp, i.e. the restarted task starts from the measured state, not from a stale s; the arm
  missed no /joint_states while the coordinator was down (the bridge's arm deadline misses: 0);
  with a goal task (``goals_xyz_m`` setting) the restarted coordinator goes on towards the goal
  the killed one was approaching (``goal`` of /coordinator/state the same before and after, the
  EE ends closer to it than at the kill); commands finite and within limits; every node, the
  restarted one too, exits 0.

* :func:`evaluate_cart_drop`: cart_straight's checks (:func:`mm_bringup.evaluation.cart.
  evaluate_cart_straight`) with a share of /scan and /wrist_ft dropped at the bridge (its
  ``drop_topics``, ``drop_fraction``): each topic's missing share in the recording (from 0.5 s
  to the end) within ``drop_share_tol`` of ``drop_fraction``; the bridge missed no lockstep
  deadline after the first 0.05 s (cart_straight's first step has one).

* :func:`evaluate_cart_delay`: cart_straight's checks in realtime mode with /joint_states
  published ``publish_delay_s`` (sim time) late by the bridge (``delay_topics``), plus: the delay
  took place (the bridge's /diagnostics ``delayed_published`` covers the run's /joint_states and
  ``delay_s`` is the setting). The realtime loop checks (:mod:`.loop`) add the delay to the
  command-age limit.

Settings read: ``detection_slack_s`` (default 0.5); the e-stop ones above.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .api import Check, Evaluation, RunData

#: node -> (parameter, default [s], the watchdog's period [s]) of its input timeout on wall time.
WALL_TIMEOUTS = {'arm_controller': (('joint_state_timeout_s', 0.05), 0.2, 0.5),
                 'platform_controller': (('odom_timeout_s', 0.5), 0.1, 0.0)}


def load_record(run: RunData) -> dict:
    path = Path(run.mcap_path).parent / 'faults.json'
    return json.loads(path.read_text())


def _exit_checks(ev: Evaluation, rec: dict) -> None:
    for name, code in sorted(rec['exit_codes'].items()):
        if (name in rec['killed'] and name not in rec.get('restarted', {})) or \
                name == 'recorder':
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


def _malformed_checks(ev: Evaluation, rec: dict, node: str, short: str) -> dict:
    """Every malformed topic was published at least once and ``node`` rejected some (its last
    /diagnostics: ``<short>_rejected_total``, metrics ``<short>_rejections``); returns that
    node's last diagnostics."""
    _published_checks(ev, rec)
    diag = rec['diagnostics_last'].get(node, {})
    ev.checks[f'{short}_rejected_total'] = Check(int(diag.get('rejected_total', 0)), 1, '>=',
                                                 note=f'the last /diagnostics of {node}')
    ev.metrics[f'{short}_rejections'] = {k: int(v) for k, v in diag.items()
                                         if k.startswith('rejected.')}
    return diag


def _no_clock_reset_checks(ev: Evaluation, rec: dict) -> None:
    """No node took a malformed sample for a jump back of the sim clock: the ``clock_resets``
    of every node's last /diagnostics are 0 (the injector stamps its messages with the sim
    time it has seen, behind the bridge's; only samples that pass a node's checks count)."""
    diag = rec['diagnostics_last']
    resets = {n: int(d['clock_resets']) for n, d in diag.items() if 'clock_resets' in d}
    ev.checks['clock_resets'] = Check(sum(resets.values()), 0, '==',
                                      note='sum over ' + (', '.join(sorted(resets)) or 'no node'))
    ev.metrics['clock_resets_by_node'] = resets


def _deadline_miss_check(ev: Evaluation, rec: dict, note: str) -> None:
    bridge = rec['diagnostics_last'].get('sim_bridge', {})
    misses = sum(int(v) for k, v in bridge.items() if k.startswith('deadline_misses'))
    ev.checks['deadline_misses'] = Check(misses, 0, '==', note=note)


def evaluate_arm_malformed(run: RunData) -> Evaluation:
    """Malformed messages on the arm's four inputs during arm_wrist: arm_wrist's own checks,
    published on every listed topic, counted by the arm controller, no node reset its clock,
    no bridge deadline miss (an injected /joint_states displacing the bridge's due sample in a
    lockstep reader would leave that step unanswered), commands finite and within limits,
    every node exits 0."""
    from .arm import evaluate_arm
    ev = evaluate_arm(run)
    rec = load_record(run)
    _malformed_checks(ev, rec, 'arm_controller', 'arm')
    _no_clock_reset_checks(ev, rec)
    _deadline_miss_check(ev, rec, 'the bridge: every lockstep step answered')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev



#: malformed topic -> (node, InputHealth input) whose count the cart and teleop scenarios
#: check (``rejected.<input>.*`` in the node's last /diagnostics): the cart pusher for its
#: inputs (the arm and the platform count their /joint_states and /odom too, in
#: fault_arm_malformed and fault_platform_malformed), the platform's force mode for
#: /wrench_target, the coordinator for /joy.
REJECTED_BY = {'/wrist_ft': ('cart_pusher', 'wrist_ft'), '/scan': ('cart_pusher', 'scan'),
               '/odom': ('cart_pusher', 'odom'), '/joint_states': ('cart_pusher', 'joint_states'),
               '/wrench_target': ('platform_controller', 'force_inputs'),
               '/joy': ('coordinator', 'joy')}


def _published_checks(ev: Evaluation, rec: dict) -> list[str]:
    """Every malformed topic of the run was published at least once; returns the topics."""
    topics = sorted({t for f in rec['faults'] for t in f['malformed']})
    for t in topics:
        ev.checks[f'malformed_published{t.replace("/", "_")}'] = Check(
            rec['malformed_published'].get(t, 0), 1, '>=')
    return topics


def _rejected_per_topic(ev: Evaluation, rec: dict, topics) -> None:
    """For each malformed topic, the node reading it (:data:`REJECTED_BY`) counted rejections
    of that input (``rejected<topic>``: the sum of ``rejected.<input>.*`` of its last
    /diagnostics; metrics ``rejections_by_node``)."""
    diag = rec['diagnostics_last']
    by_node: dict[str, dict] = {}
    unknown = [t for t in topics if t not in REJECTED_BY]
    if unknown:
        from ..errors import EvaluationError
        raise EvaluationError(f'no reader known for the malformed topics {unknown} '
                              f'(evaluation.faults.REJECTED_BY: {sorted(REJECTED_BY)})')
    for t in topics:
        node, inp = REJECTED_BY[t]
        d = diag.get(node, {})
        counts = {k: int(v) for k, v in d.items() if k.startswith(f'rejected.{inp}.')}
        by_node.setdefault(node, {}).update(counts)
        ev.checks[f'rejected{t.replace("/", "_")}'] = Check(
            sum(counts.values()), 1, '>=', note=f'rejected.{inp}.* in the last /diagnostics '
            f'of {node}')
    ev.metrics['rejections_by_node'] = by_node


def _bridge_misses_after(ev: Evaluation, run: RunData, t_from: float) -> None:
    """``bridge_deadline_misses``: the bridge's lockstep misses from ``t_from`` [s] to the end
    (/sim_bridge/state; cart_straight's first step has one: cart_pusher's first tick waits for
    the first /odom, which the bridge publishes only after that step)."""
    t_b, ch_b = run.named('/sim_bridge/state')
    if t_b.size:
        start = ch_b['deadline_misses'][np.searchsorted(t_b, t_from)]
        misses = float(ch_b['deadline_misses'][-1] - start)
        ev.metrics[f'bridge_deadline_misses_before_{t_from}s'] = float(start)
    else:
        misses = math.nan
    ev.checks['bridge_deadline_misses'] = Check(
        misses, 0, '==', note=f'/sim_bridge/state: misses from {t_from} s to the end of the run')


def evaluate_cart_malformed(run: RunData) -> Evaluation:
    """fault_cart_malformed: cart_straight's own checks (:func:`mm_bringup.evaluation.cart.
    evaluate_cart_straight`, which reads none of the injected topics) with malformed messages
    on the cart pusher's inputs and /wrench_target, plus: published on every listed topic, each
    counted by its reader (:data:`REJECTED_BY`), no node reset its clock, no bridge deadline miss
    after the first 0.05 s, commands finite and within limits, every node exits 0."""
    from .cart import evaluate_cart_straight
    ev = evaluate_cart_straight(run)
    rec = load_record(run)
    _rejected_per_topic(ev, rec, _published_checks(ev, rec))
    _no_clock_reset_checks(ev, rec)
    _bridge_misses_after(ev, run, 0.05)
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def evaluate_teleop_malformed(run: RunData) -> Evaluation:
    """fault_teleop_malformed: mm_teleop's own checks (:func:`mm_bringup.evaluation.mm.
    evaluate_mm_teleop`, from the /joy the coordinator accepts) with malformed /joy, plus:
    published, counted by the coordinator (``rejected.joy.*``), no node reset its clock, no
    bridge deadline miss, commands finite and within limits, every node exits 0."""
    from .mm import evaluate_mm_teleop
    ev = evaluate_mm_teleop(run)
    rec = load_record(run)
    _rejected_per_topic(ev, rec, _published_checks(ev, rec))
    _no_clock_reset_checks(ev, rec)
    _deadline_miss_check(ev, rec, 'the bridge: every lockstep step answered')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def evaluate_platform_malformed(run: RunData) -> Evaluation:
    """Malformed /odom, /base_target, /base_target/twist during a unified run: published on
    every listed topic, counted by the platform controller, no node reset its clock, no bridge
    deadline miss (a reply to
    a rejected /odom would be taken for the step's /cmd_vel), commands finite and within
    limits, every node exits 0."""
    ev = Evaluation()
    rec = load_record(run)
    _malformed_checks(ev, rec, 'platform_controller', 'platform')
    _no_clock_reset_checks(ev, rec)
    _deadline_miss_check(ev, rec, 'the bridge')
    _t, v = _base_speed(run)
    v = v[np.isfinite(v) & (v < 10.0)]      # the bridge's /odom, not the injected samples
    ev.checks['base_moves_mps'] = Check(float(np.max(v)) if v.size else 0.0, 0.05, '>=',
                                        note='the task goes on: max base speed (valid /odom)')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


#: The e-stop nodes of a run and their command topic.
ESTOP_NODES = ('arm_controller', 'platform_controller', 'sim_bridge', 'coordinator')


def _estop_events(run: RunData) -> tuple[float, float]:
    """(sim time of /estop true, of the /estop false after it) from the scenario's events."""
    on = off = None
    for e in run.scenario.get('events', []):
        if e.get('topic') != '/estop':
            continue
        if e['data'].get('data') and on is None:
            on = float(e['t_s'])
        elif not e['data'].get('data') and on is not None and off is None:
            off = float(e['t_s'])
    if on is None or off is None:
        from ..errors import EvaluationError
        raise EvaluationError('the scenario has no /estop true event followed by a false')
    return on, off


def _estop_diagnostics(run: RunData) -> dict[str, list[tuple[float, bool]]]:
    """node -> [(log time, its /diagnostics 'estop')] from the recording."""
    out: dict[str, list] = {}
    for ts, m in run.messages('/diagnostics'):
        for st in m.status:
            for kv in st.values:
                if kv.key == 'estop':
                    out.setdefault(st.name.lstrip('/'), []).append((ts, kv.value == 'True'))
    return out


def _base_speed(run: RunData) -> tuple[np.ndarray, np.ndarray]:
    """(stamp, |(v_x, v_y)|) of the bridge's /odom."""
    t, v = [], []
    for ts, m in run.messages('/odom'):
        tw = m.twist.twist.linear
        t.append(ts)
        v.append(math.hypot(tw.x, tw.y))
    return np.array(t), np.array(v)


def first_rest(t: np.ndarray, v: np.ndarray, t_from: float, t_to: float, rest: float) -> float:
    """First time in [t_from, t_to] from which |v| stays below ``rest`` until t_to (inf: never)."""
    w = (t >= t_from) & (t <= t_to)
    tw, vw = t[w], v[w]
    moving = np.nonzero(vw >= rest)[0]
    if tw.size == 0 or (moving.size and moving[-1] == tw.size - 1):
        return math.inf
    return float(tw[moving[-1] + 1]) if moving.size else float(tw[0])


def evaluate_estop(run: RunData) -> Evaluation:
    from ..errors import EvaluationError
    ev = Evaluation()
    rec = load_record(run)
    S = run.settings
    t_on, t_off = _estop_events(run)
    got = [ts for ts, m in run.messages('/estop') if m.data]
    if got:                      # the recorder's receipt of the runner's /estop (sim)
        t_on = got[0]
    nodes = [n for n in ESTOP_NODES if n in rec['exit_codes']]
    # --- every node: reported, refused the early re-arm, accepted the later one, released
    t_rearm = math.inf
    for n in nodes:
        calls = rec.get('rearms', {}).get(n, [])
        early = [c for c in calls if c['call_sim_s'] < t_off]
        late = [c for c in calls if c['call_sim_s'] >= t_off]
        ev.checks[f'{n}_refuses_rearm_while_true'] = Check(
            1.0 if early and early[0]['success'] is False else 0.0, 1.0, '==',
            note=early[0]['message'] if early else 'no re-arm before the false')
        ok = bool(late) and late[0]['success'] is True
        ev.checks[f'{n}_rearmed_after_false'] = Check(
            1.0 if ok else 0.0, 1.0, '==', note=late[0]['message'] if late else 'no re-arm')
        if late:
            t_rearm = min(t_rearm, late[0]['call_sim_s'])
    if not math.isfinite(t_rearm):
        raise EvaluationError('no re-arm after the /estop false was called')
    diag = _estop_diagnostics(run)
    for n in nodes:
        seen = diag.get(n, [])
        engaged = [t for t, v in seen if v and t >= t_on]
        released = [t for t, v in seen if not v and t >= t_rearm]
        ev.checks[f'{n}_reports_estop'] = Check(
            1.0 if engaged and engaged[0] < t_off else 0.0, 1.0, '==',
            note="/diagnostics 'estop' True after /estop true, before the false")
        if engaged:
            ev.metrics[f'{n}_estop_reported_after_s'] = engaged[0] - t_on
        ev.checks[f'{n}_reports_release'] = Check(
            1.0 if released else 0.0, 1.0, '==', note="/diagnostics 'estop' False after the re-arm")
    ev.metrics.update(estop_on_s=t_on, estop_off_s=t_off, rearm_s=t_rearm)
    # --- the platform's commands: zero from the slack after the event until the re-arm (the
    # runner calls it when it sees that sim time; the nodes may act on it at the same stamps)
    slack = float(S.get('estop_command_slack_s', 0.05))
    t_end = t_rearm - slack
    nonzero = [ts for ts, m in run.messages('/cmd_vel') if t_on <= ts <= t_end and
               max(abs(m.linear.x), abs(m.linear.y), abs(m.angular.z)) > 0.0]
    if 'platform_controller' in nodes:
        n_cmd = sum(1 for ts, _ in run.messages('/cmd_vel') if t_on <= ts <= t_end)
        ev.checks['platform_commands_while_stopped'] = Check(
            n_cmd, 1, '>=', note='/cmd_vel between /estop true and the re-arm (zero twists)')
        ev.checks['platform_zero_twist_after_s'] = Check(
            (max(nonzero) - t_on) if nonzero else 0.0, slack, '<=',
            note='last nonzero /cmd_vel after /estop true (sim)')
    # --- the base: at rest within v/a_max + slack, and until the re-arm
    t, v = _base_speed(run)
    if t.size < 10:
        raise EvaluationError('/odom has too few messages to evaluate')
    from mm_sim_bridge.params import SimBridgeParams
    a_max = run.node_params('sim_bridge', SimBridgeParams).base_max_lin_acc_mps2
    v_on = float(v[np.searchsorted(t, t_on)])
    rest = float(S.get('rest_speed_mps', 0.002))
    t_rest = first_rest(t, v, t_on, t_end, rest)
    ev.metrics['base_speed_at_estop_mps'] = v_on
    ev.checks['base_at_rest_s'] = Check(
        t_rest - t_on, v_on / a_max + float(S.get('stop_slack_s', 0.5)), '<=',
        note=f'|v| < {rest} m/s from then until the re-arm (through the false at {t_off} s)')
    after = t > t_rearm
    ev.checks['base_moves_after_rearm_mps'] = Check(
        float(np.max(v[after])) if after.any() else 0.0,
        float(S.get('resume_speed_mps', 0.02)), '>=', note='max |v| after the re-arm')
    before = t < t_on
    if 'resume_speed_factor' in S and before.any():
        v_before = float(np.max(v[before]))
        ev.metrics['base_speed_max_before_estop_mps'] = v_before
        ev.checks['base_speed_after_rearm_max_mps'] = Check(
            float(np.max(v[after])) if after.any() else 0.0,
            float(S['resume_speed_factor']) * v_before, '<=',
            note='resume_speed_factor x the base speed peak before the e-stop: the task resumes '
            'from the measured state, it does not catch up a target that moved on')
    # --- the held arm
    from .arm import joint_states_of_bridge
    tj, _q, dq, _e, _ = joint_states_of_bridge(run)
    w = (tj >= t_on + float(S.get('hold_settle_s', 1.0))) & (tj <= t_end)
    ev.checks['arm_held_max_speed_radps'] = Check(
        float(np.max(np.abs(dq[w]))) if w.any() else math.inf,
        float(S.get('hold_speed_radps', 0.01)), '<=',
        note='max |dq| while the e-stop holds the arm (after hold_settle_s)')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def recorded_in_order(run: RunData, topic: str) -> list:
    """The messages of ``topic`` in the order the recorder received them (the MCAP's order, not
    sorted by log time: after a clock jump the log times of two timelines interleave)."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from ..recorder_node import message_class
    out, cls = [], None
    with open(run.mcap_path, 'rb') as f:
        for schema, _ch, msg in make_reader(f).iter_messages(topics=[topic],
                                                             log_time_order=False):
            cls = cls or message_class(schema.name)
            out.append(deserialize_message(msg.data, cls))
    return out


def _odom_passes(msgs) -> list[dict[int, tuple]]:
    """/odom split where its stamps go back: per pass, stamp [ns] -> (x, y, yaw z/w, vx, vy, wz)."""
    passes, last = [{}], None
    for m in msgs:
        t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        if last is not None and t < last:
            passes.append({})
        last = t
        p, o, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        passes[-1][t] = (p.x, p.y, o.z, o.w, tw.linear.x, tw.linear.y, tw.angular.z)
    return passes


def evaluate_reset(run: RunData) -> Evaluation:
    from ..errors import EvaluationError
    ev = Evaluation()
    rec = load_record(run)
    S = run.settings
    calls = [c for cs in rec.get('resets', {}).values() for c in cs]
    ev.checks['reset_accepted'] = Check(
        1.0 if calls and calls[0]['success'] else 0.0, 1.0, '==',
        note=calls[0]['message'] if calls else 'no reset call')
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for m in recorded_in_order(run, '/clock')]
    back = [i for i in range(1, len(clock)) if clock[i] < clock[i - 1]]
    ev.checks['clock_jumped_back_once'] = Check(len(back), 1, '==',
                                                note='/clock decreasing in the recording')
    if back:
        ev.metrics['clock_before_jump_s'] = clock[back[0] - 1]
        ev.metrics['clock_after_jump_s'] = clock[back[0]]
        ev.metrics['clock_last_s'] = clock[-1]
    passes = _odom_passes(recorded_in_order(run, '/odom'))
    if len(passes) != 2:
        raise EvaluationError(f'/odom has {len(passes)} passes, expected 2 (one reset)')
    first, second = passes
    common = sorted(set(first) & set(second))
    ev.metrics['odom_common_stamps'] = len(common)
    ev.checks['second_pass_overlaps_first'] = Check(
        len(common), 0.9 * len(first), '>=', note='/odom stamps of the first pass seen again')
    a = np.array([first[k] for k in common]).reshape(-1, 7)
    b = np.array([second[k] for k in common]).reshape(-1, 7)
    ev.checks['second_pass_repeats_pose_m'] = Check(
        float(np.max(np.abs(a[:, :2] - b[:, :2]))) if common else math.inf,
        float(S.get('repeat_tol_m', 1e-6)), '<=',
        note='max |x, y| difference at the same stamp (the controller started over)')
    ev.checks['second_pass_repeats_twist_mps'] = Check(
        float(np.max(np.abs(a[:, 4:] - b[:, 4:]))) if common else math.inf,
        float(S.get('repeat_tol_mps', 1e-6)), '<=', note='max |v_x, v_y, w_z| difference')
    ev.checks['second_pass_runs_on_s'] = Check(
        max(second) / 1e9 if second else 0.0, max(first) / 1e9, '>',
        note='the second pass goes on beyond the time of the reset')
    diag = rec['diagnostics_last']
    for node, key in (('sim_bridge', 'resets'), ('platform_controller', 'clock_resets'),
                      ('arm_controller', 'clock_resets'), ('coordinator', 'clock_resets'),
                      ('cart_pusher', 'clock_resets')):
        if node in rec['exit_codes']:
            ev.checks[f'{node}_counts_reset'] = Check(
                int(diag.get(node, {}).get(key, 0)), 1, '==', note=f"/diagnostics '{key}'")
    bridge = diag.get('sim_bridge', {})
    misses = sum(int(v) for k, v in bridge.items() if k.startswith('deadline_misses'))
    ev.checks['deadline_misses'] = Check(misses, 0, '==', note='the bridge, after the reset too')
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def _restart_goal_checks(ev: Evaluation, run: RunData, t_kill: float, goals) -> None:
    """A goal task's coordinator killed at ``t_kill`` and restarted goes on towards the goal
    the killed one was approaching (recovered from the measured tool point, the non-time
    property), not back to the first: the ``goal`` of the first /coordinator/state after the
    kill equals the last one before it, and the measured EE ends closer to that goal than it
    was at the kill."""
    ts, ch = run.named('/coordinator/state')
    before, after = np.nonzero(ts <= t_kill)[0], np.nonzero(ts > t_kill)[0]
    if not (before.size and after.size):
        ev.checks['restart_goal_kept'] = Check(math.nan, 0, '==',
                                               note='no /coordinator/state before or after the kill')
        return
    g0, g1 = int(ch['goal'][before[-1]]), int(ch['goal'][after[0]])
    ev.metrics['restart_goal_before_after'] = [g0, g1]
    ev.checks['restart_goal_kept'] = Check(g1 - g0, 0, '==', note=f'goal {g0} before the kill, '
                                           f'{g1} after the restart (1-based, goals_xyz_m)')
    te, pe, _ = run.poses('/sim/ground_truth/ee_pose')
    if not (1 <= g0 <= len(goals)) or te.size == 0:
        return
    g = goals[g0 - 1]
    k = int(np.argmin(np.abs(te - t_kill)))
    d_kill, d_end = float(np.linalg.norm(pe[k] - g)), float(np.linalg.norm(pe[-1] - g))
    ev.metrics['restart_goal_distance_kill_end_m'] = [d_kill, d_end]
    ev.checks['restart_approaches_that_goal_m'] = Check(
        d_end - d_kill, 0.0, '<', note=f'distance of the EE to goal {g0} at the end minus at '
        'the kill (ground truth)')


def evaluate_restart(run: RunData) -> Evaluation:
    from importlib import import_module
    rec = load_record(run)
    S = run.settings
    mod, _, fn = str(S['restart_evaluate']).partition(':')
    ev = getattr(import_module(mod), fn)(run)
    restarted = rec.get('restarted', {})
    ev.checks['node_restarted'] = Check(len(restarted), 1, '>=', note=str(list(restarted)))
    if 'coordinator' in restarted:
        t_back = min(c['sim_s'] for c in rec['killed'].values())
        tt, pt, _ = run.poses('/ee_target')
        te, pe, _ = run.poses('/sim/ground_truth/ee_pose')
        later = np.nonzero(tt > t_back)[0]
        if later.size and te.size:
            k = later[0]
            j = int(np.argmin(np.abs(te - tt[k])))
            jump = float(np.linalg.norm(pt[k] - pe[j]))
            ev.metrics['first_target_after_restart_s'] = float(tt[k])
        else:
            jump = math.inf
        ev.checks['restart_target_from_measured_m'] = Check(
            jump, float(S.get('restart_jump_tol_m', 0.02)), '<=',
            note='first /ee_target after the kill vs the measured tool point (odom)')
        if 'goals_xyz_m' in S:
            _restart_goal_checks(ev, run, t_back, np.asarray(S['goals_xyz_m'], float).reshape(-1, 3))
    bridge = rec['diagnostics_last'].get('sim_bridge', {})
    ev.checks['arm_deadline_misses'] = Check(
        int(bridge.get('deadline_misses_arm', -1)), 0, '==',
        note='the arm answered every /joint_states while the coordinator was down')
    ev.metrics['ee_target_deadline_misses'] = int(bridge.get('deadline_misses_ee_target', -1))
    _command_checks(ev, rec)
    _exit_checks(ev, rec)
    return ev


def dropped_share(stamps_s, period_s: float, t_from: float, t_to: float) -> tuple[int, int]:
    """(missing, expected) samples of a stream of period ``period_s`` [s] on [t_from, t_to]:
    the expected stamps are the multiples of the period there, the missing ones those the
    recording lacks."""
    n = np.round(np.asarray(stamps_s, float) / period_s).astype(np.int64)
    k0, k1 = int(math.ceil(t_from / period_s - 1e-9)), int(math.floor(t_to / period_s + 1e-9))
    expected = max(k1 - k0 + 1, 0)
    have = np.unique(n[(n >= k0) & (n <= k1)]).size
    return expected - have, expected


def evaluate_cart_drop(run: RunData) -> Evaluation:
    """fault_cart_drop: cart_straight's own checks with ``drop_fraction`` of the /scan and
    /wrist_ft publications dropped at the bridge, plus: each topic's missing share within
    ``drop_share_tol`` of ``drop_fraction`` (the fault took place), the bridge missed no
    lockstep deadline."""
    from .cart import evaluate_cart_straight
    ev = evaluate_cart_straight(run)
    s = run.settings
    frac, tol = float(s['drop_fraction']), float(s['drop_share_tol'])
    bridge = run.params.get('sim_bridge', {})
    periods = {'/scan': 1.0 / float(bridge.get('scan_rate_hz', 20.0)),
               '/wrist_ft': 1.0 / float(bridge.get('wrist_ft_rate_hz', 1000.0))}
    t_b, ch_b = run.named('/sim_bridge/state')
    t_end = float(t_b[-1]) if t_b.size else 0.0
    for topic, period in periods.items():
        stamps = [t for t, _ in run.messages(topic)]
        missing, expected = dropped_share(stamps, period, 0.5, t_end - 0.1)
        share = missing / expected if expected else math.nan
        ev.checks[f'dropped_share{topic.replace("/", "_")}'] = Check(
            abs(share - frac), tol, '<=',
            note=f'{missing} of {expected} missing in the recording; share {share:.4f}')
        ev.metrics[f'dropped_share{topic.replace("/", "_")}'] = share
    _bridge_misses_after(ev, run, 0.05)
    diag = run.last_diagnostics('cart_pusher')
    if 'waits_expired' in diag:
        ev.metrics['cart_pusher_waits_expired'] = int(diag['waits_expired'])
    return ev


def evaluate_cart_delay(run: RunData) -> Evaluation:
    """fault_cart_delay: cart_straight's own checks (:func:`mm_bringup.evaluation.cart.
    evaluate_cart_straight`) in realtime with /joint_states late by ``delay_s`` (setting, sim
    time), plus: the bridge delayed at least ``delayed_share`` of the /joint_states it
    published (its last /diagnostics ``delayed_published`` against the recorded ones; a few
    are still held when the run ends) and reports ``delay_s``."""
    from .cart import evaluate_cart_straight
    ev = evaluate_cart_straight(run)
    s = run.settings
    diag = run.last_diagnostics('sim_bridge')
    published = run.count('/joint_states')
    delayed = diag.get('delayed_published', 0.0)
    ev.checks['delayed_joint_states'] = Check(
        delayed / published if published else 0.0, float(s.get('delayed_share', 0.99)), '>=',
        note=f'{delayed:.0f} delayed by the bridge of {published} /joint_states recorded')
    ev.checks['delay_s'] = Check(diag.get('delay_s', math.nan), float(s['delay_s']), '==',
                                 note="the bridge's /diagnostics delay_s (sim time)")
    for key in ('delay_lateness_p50_us', 'delay_lateness_p99_us'):
        if key in diag:
            ev.metrics[f'sim_bridge_{key}'] = diag[key]
    return ev
