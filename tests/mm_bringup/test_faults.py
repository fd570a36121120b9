"""The ``faults:`` block: parsing with reasons, and the malformed messages it publishes."""
import math

import pytest

from mm_bringup.errors import ScenarioError
from mm_bringup.faults import DEFECTS, TOPIC_TYPES, malformed_message, parse_faults
from mm_common.ros import validation as V
from mm_common.topics import ARM_JOINT_NAMES
from mm_coordinator.teleop import TeleopParams, joy_problem


def test_parse_kill_and_malformed():
    f = parse_faults([{'t': 1.5, 'kill': 'sim_bridge', 'observe_s': 4},
                      {'t': 0.1, 'malformed': '/joint_states', 'rate_hz': 100, 'until': 2}],
                     nodes=('sim_bridge', 'arm_controller'))
    assert f[0].kill == 'sim_bridge' and f[0].observe_s == 4.0
    assert f[1].malformed == ('/joint_states',) and f[1].until_s == 2.0
    assert parse_faults(None) == ()


def test_parse_kill_with_restart_and_reset():
    f = parse_faults([{'t': 4.0, 'kill': 'coordinator', 'restart_after_s': 1.0},
                      {'t': 2.0, 'reset': 'sim_bridge'}], nodes=('sim_bridge', 'coordinator'))
    assert f[0].kill == 'coordinator' and f[0].restart_after_s == 1.0
    assert f[1].reset == 'sim_bridge' and not f[1].kill and not f[1].rearm
    with pytest.raises(ScenarioError, match='restart_after_s'):
        parse_faults([{'t': 1, 'kill': 'coordinator', 'restart_after_s': -1}],
                     nodes=('coordinator',))
    with pytest.raises(ScenarioError, match='not a node of the run'):
        parse_faults([{'t': 1, 'reset': 'nobody'}], nodes=('sim_bridge',))


def test_parse_rearm():
    f = parse_faults([{'t': 4.0, 'rearm': ['arm_controller', 'sim_bridge']},
                      {'t': 5.0, 'rearm': 'sim_bridge'}], nodes=('sim_bridge', 'arm_controller'))
    assert f[0].rearm == ('arm_controller', 'sim_bridge') and f[0].t_s == 4.0
    assert f[1].rearm == ('sim_bridge',) and not f[1].kill and not f[1].malformed


def test_first_rest_is_where_the_speed_stays_below_rest():
    import numpy as np
    from mm_bringup.evaluation.faults import first_rest
    t = np.arange(10) * 0.1
    v = np.array([0.3, 0.2, 0.1, 0.0, 0.05, 0.0, 0.0, 0.0, 0.3, 0.3])
    assert first_rest(t, v, 0.0, 0.75, 0.01) == 0.5      # the bump at 0.4 s restarts it
    assert first_rest(t, v, 0.0, 0.95, 0.01) == float('inf')   # moving again before t_to
    assert first_rest(t, np.zeros(10), 0.25, 0.75, 0.01) == t[3]


@pytest.mark.parametrize('entry,match', [
    ({'t': 1}, 'exactly one of'),
    ({'t': 1, 'rearm': []}, 'rearm must name'),
    ({'t': 1, 'rearm': ['nobody']}, 'not nodes of the run'),
    ({'t': 1, 'rearm': ['sim_bridge'], 'rate_hz': 3}, 'unknown keys'),
    ({'t': 1, 'kill': 'x', 'malformed': ['/odom']}, 'exactly one of'),
    ({'t': 1, 'kill': 'nobody'}, 'not a node of the run'),
    ({'t': -1, 'kill': 'sim_bridge'}, 't must be >= 0'),
    ({'t': 1, 'kill': 'sim_bridge', 'rate_hz': 3}, 'unknown keys'),
    ({'t': 1, 'malformed': ['/nope']}, 'must be among'),
    ({'t': 1, 'malformed': ['/odom'], 'rate_hz': 0}, 'rate_hz'),
])
def test_invalid_entries_are_refused_with_the_reason(entry, match):
    with pytest.raises(ScenarioError, match=match):
        parse_faults([entry], nodes=('sim_bridge',))


def test_every_defect_is_rejected_by_the_input_checks():
    """Each malformed message the player can send is one the nodes' checks reject."""
    from builtin_interfaces.msg import Time
    for topic, typ in TOPIC_TYPES.items():
        for defect in DEFECTS[typ]:
            m = malformed_message(typ, defect, Time(sec=1), 'arm_base')
            if typ.endswith('JointState'):
                why = V.joint_state_problem(m.name, m.position, m.velocity, ARM_JOINT_NAMES)
            elif typ.endswith('PoseStamped'):
                why = V.pose_problem(V.xyz(m.pose.position), V.xyzw(m.pose.orientation),
                                     m.header.frame_id, 'arm_base', 2.0)
            elif typ.endswith('TwistStamped'):
                why = V.twist_problem(V.xyz(m.twist.linear), V.xyz(m.twist.angular),
                                      m.header.frame_id, 'arm_base')
            elif typ.endswith('AccelStamped'):
                why = V.accel_problem(V.xyz(m.accel.linear), V.xyz(m.accel.angular),
                                      m.header.frame_id, 'arm_base')
            elif typ.endswith('WrenchStamped'):
                why = V.wrench_problem(V.xyz(m.wrench.force), V.xyz(m.wrench.torque),
                                       m.header.frame_id, 'arm_base')
            elif typ.endswith('LaserScan'):
                why = V.scan_problem(m.angle_min, m.angle_max, m.angle_increment, m.range_min,
                                     m.range_max, m.ranges, m.intensities, m.header.frame_id,
                                     'arm_base')
            elif typ.endswith('Joy'):
                why = joy_problem(m.axes, m.buttons, TeleopParams())
            else:
                p = m.pose.pose
                why = V.pose_problem(V.xyz(p.position), V.xyzw(p.orientation),
                                     m.header.frame_id, 'odom')
            assert why is not None, (topic, defect)
            assert why == {'nan': 'non_finite', 'inf': 'non_finite', 'huge': why}.get(
                defect, why)
    assert math.isnan(malformed_message(TOPIC_TYPES['/joint_states'], 'nan',
                                        Time()).position[0])


def test_the_defects_differ_from_a_valid_message_only_in_the_defect():
    """The scan, wrench and joystick builders: with the defect taken away the message passes
    the checks (the rest is plausible), so each defect alone is what gets it rejected."""
    from builtin_interfaces.msg import Time
    scan = malformed_message('sensor_msgs/msg/LaserScan', 'wrong_frame', Time(sec=1), 'laser')
    assert scan.header.frame_id == 'map' and len(scan.ranges) == 360
    assert V.scan_problem(scan.angle_min, scan.angle_max, scan.angle_increment, scan.range_min,
                          scan.range_max, scan.ranges, scan.intensities, 'laser',
                          'laser') is None
    assert V.scan_problem(scan.angle_min, scan.angle_max, scan.angle_increment, scan.range_min,
                          scan.range_max, [math.inf, -math.inf] * 180, [], 'laser',
                          'laser') is None          # REP 117 no return / too close: readings
    half = malformed_message('sensor_msgs/msg/LaserScan', 'wrong_size', Time(), 'laser')
    assert len(half.ranges) == 180
    w = malformed_message('geometry_msgs/msg/WrenchStamped', 'wrong_frame', Time(), 'ft_sensor')
    assert V.wrench_problem(V.xyz(w.wrench.force), V.xyz(w.wrench.torque), 'ft_sensor',
                            'ft_sensor') is None
    for defect, reason in (('nan', 'non_finite'), ('inf', 'non_finite'),
                           ('beyond_one', 'out_of_range'), ('huge', 'out_of_range'),
                           ('few_axes', 'wrong_size'), ('few_buttons', 'wrong_size')):
        j = malformed_message('sensor_msgs/msg/Joy', defect, Time(), 'joy')
        assert joy_problem(j.axes, j.buttons, TeleopParams()) == reason, defect
    j = malformed_message('sensor_msgs/msg/Joy', 'beyond_one', Time(), 'joy')
    assert list(j.buttons) == [1] and len(j.axes) == 5      # the dead-man pressed
    j.axes[1] = 1.0
    assert joy_problem(j.axes, j.buttons, TeleopParams()) is None


def test_parse_faults_knows_the_new_topics():
    f = parse_faults([{'t': 0.1, 'malformed': ['/wrist_ft', '/scan', '/wrench_target', '/joy'],
                       'frame': 'laser'}], nodes=('sim_bridge',))
    assert f[0].malformed == ('/wrist_ft', '/scan', '/wrench_target', '/joy')
    assert {TOPIC_TYPES[t] for t in f[0].malformed} <= set(DEFECTS)


def test_dropped_share_counts_the_missing_multiples_of_the_period():
    from mm_bringup.evaluation.faults import dropped_share
    stamps = [k * 0.05 for k in range(0, 41) if k not in (12, 13, 30)]   # 0 .. 2 s, 3 missing
    assert dropped_share(stamps, 0.05, 0.5, 2.0) == (3, 31)
    # duplicates and samples outside the window do not count
    assert dropped_share(stamps + [0.55, 5.0], 0.05, 0.5, 2.0) == (3, 31)
    assert dropped_share([], 0.05, 0.5, 1.0) == (11, 11)


def test_cart_dropout_checks_fail_with_a_note_on_an_empty_window():
    """cart_straight's laser-dropout checks (evaluation.cart.dropout_checks): with no estimate
    and no cart_pusher state inside the window (a realtime run where cart_pusher ticked 3
    times), every check fails with a note, nothing raises; with a full window they are judged."""
    import numpy as np
    from mm_bringup.evaluation.cart import dropout_checks
    te = np.array([0.0, 0.01, 0.02])                 # three estimates, all before the window
    e = np.zeros((3, 3))
    cov = np.tile(np.eye(3) * 1e-4, (3, 1, 1))
    checks, metrics = dropout_checks(te, e, cov, te, np.ones(3), 2.0, 3.0, 0.05)
    assert set(checks) == {'dropout_scan_updates', 'dropout_estimates_fraction',
                           'dropout_position_error_max_m'}
    assert not any(c.ok for c in checks.values())
    assert all(c.note for c in checks.values())
    assert 'no /cart/estimate inside the dropout' in checks['dropout_estimates_fraction'].note
    assert math.isnan(metrics['dropout_position_std_end_m'])
    # a single estimate: no rate to expect from, still no exception
    checks, _ = dropout_checks(te[:1], e[:1], cov[:1], te[:1], np.ones(1), 2.0, 3.0, 0.05)
    assert not checks['dropout_estimates_fraction'].ok
    # the nominal case: estimates at 100 Hz through the window, no scan used inside it
    te = np.arange(0, 400) * 0.01
    e = np.zeros((te.size, 3))
    e[:, 0] = 0.01
    cov = np.tile(np.eye(3) * 1e-4, (te.size, 1, 1))
    used = ((te < 2.0) | (te >= 3.0)).astype(float)
    checks, metrics = dropout_checks(te, e, cov, te, used, 2.0, 3.0, 0.05)
    assert all(c.ok for c in checks.values()), checks
    assert checks['dropout_position_error_max_m'].value == pytest.approx(0.01)
    assert metrics['dropout_position_std_end_m'] == pytest.approx(math.sqrt(2e-4))


def test_rejections_are_checked_per_malformed_topic_at_its_reader():
    """evaluation.faults: one check per malformed topic, from the rejected.<input>.* of the
    node that reads it; a topic whose reader counted nothing fails."""
    from mm_bringup.evaluation.api import Evaluation
    from mm_bringup.evaluation.faults import _published_checks, _rejected_per_topic
    rec = {'faults': [{'malformed': ['/wrist_ft', '/scan']}, {'malformed': ['/wrench_target']}],
           'malformed_published': {'/wrist_ft': 590, '/scan': 590, '/wrench_target': 590},
           'diagnostics_last': {
               'cart_pusher': {'rejected.wrist_ft.non_finite': '295',
                               'rejected.wrist_ft.wrong_frame': '148', 'rejected.odom.x': '9',
                               'rejected_total': '452'},
               'platform_controller': {'rejected.force_inputs.wrench.out_of_range': '147'}}}
    ev = Evaluation()
    topics = _published_checks(ev, rec)
    _rejected_per_topic(ev, rec, topics)
    assert topics == ['/scan', '/wrench_target', '/wrist_ft']
    assert ev.checks['rejected_wrist_ft'].value == 443 and ev.checks['rejected_wrist_ft'].ok
    assert ev.checks['rejected_wrench_target'].value == 147
    assert not ev.checks['rejected_scan'].ok           # the reader counted no /scan
    assert all(ev.checks[f'malformed_published_{t}'].ok for t in ('scan', 'wrist_ft'))
    assert ev.metrics['rejections_by_node']['platform_controller'] == {
        'rejected.force_inputs.wrench.out_of_range': 147}
    from mm_bringup.errors import EvaluationError
    with pytest.raises(EvaluationError, match='no reader known'):
        _rejected_per_topic(Evaluation(), rec, ['/ee_target'])
