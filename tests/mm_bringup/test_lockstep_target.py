"""The lockstep target period: set once per scenario, derived for three nodes, checked to agree."""
import pytest

from mm_bringup.errors import ScenarioError
from mm_bringup.lockstep_target import check_agreement, derive, period_steps
from mm_bringup.scenario import load_scenario, parse_set, resolve

DERIVED = (('sim_bridge', 'ee_target_period_steps'), ('coordinator', 'publish_every_n'),
           ('arm_controller', 'lockstep_target_period_s'))


def _periods(run):
    return tuple(run.params[n][p] for n, p in DERIVED)


def _arm(*items):
    return resolve(load_scenario('arm_wrist'), 'hybrid', parse_set(list(items)))


def test_arm_scenarios_derive_the_three_parameters():
    """target_period_steps: 5 gives the bridge 5 steps, the coordinator every 5th joint state
    and the arm controller 5 ms, with the types the nodes declare."""
    for name in ('arm_boundary', 'arm_interior', 'arm_interior_wrist', 'arm_wrist'):
        r = resolve(load_scenario(name))
        assert _periods(r) == (5, 5, 0.005), name
        assert [type(v) for v in _periods(r)] == [int, int, float], name


def test_set_target_period_steps_moves_all_three():
    """--set target_period_steps=10 reaches every node."""
    assert _periods(_arm('target_period_steps=10')) == (10, 10, 0.01)


def test_set_of_one_node_parameter_that_disagrees_is_refused():
    """--set coordinator.publish_every_n=10 alone: refused, naming each value and its period."""
    with pytest.raises(ScenarioError) as exc:
        _arm('coordinator.publish_every_n=10')
    msg = str(exc.value)
    for part in ('sim_bridge.ee_target_period_steps=5 (5 ms)',
                 'coordinator.publish_every_n=10 (10 ms)',
                 'arm_controller.lockstep_target_period_s=0.005 (5 ms)',
                 '--set target_period_steps=N'):
        assert part in msg, msg


def test_node_parameters_set_consistently_are_accepted():
    """The three node parameters set by hand to one period: the run resolves as given."""
    r = _arm('sim_bridge.ee_target_period_steps=10', 'coordinator.publish_every_n=10',
             'arm_controller.lockstep_target_period_s=0.01')
    assert _periods(r) == (10, 10, 0.01)


def test_a_run_that_does_not_pace_targets_is_not_checked():
    """Bridge in realtime and the arm taking targets as they come: publish_every_n is free."""
    r = _arm('sim_bridge.mode=realtime', 'arm_controller.lockstep_target_period_s=0',
             'coordinator.publish_every_n=1')
    assert _periods(r) == (5, 1, 0.0)


@pytest.mark.parametrize('value', [0, -1, 2.5, True, 'five'])
def test_target_period_steps_must_be_a_positive_integer(value):
    """N is a whole number of bridge steps, at least 1."""
    with pytest.raises(ScenarioError, match='positive integer'):
        period_steps(value)


def test_period_not_a_whole_number_of_joint_state_periods():
    """5 steps of 1 ms over a 2 ms /joint_states period is refused, with both numbers."""
    with pytest.raises(ScenarioError, match="whole number of the coordinator's "
                                            r"joint_state_period_s \(0.002 s\)"):
        _arm('coordinator.joint_state_period_s=0.002')


def test_the_key_sets_the_nodes_the_run_has():
    """In a base scenario (the bridge, no coordinator or arm) the key sets the bridge's period;
    a run with none of the three nodes refuses it."""
    r = resolve(load_scenario('base_circle'), sets=parse_set(['target_period_steps=10']))
    assert r.params['sim_bridge']['ee_target_period_steps'] == 10
    with pytest.raises(ScenarioError, match='none of sim_bridge, coordinator, cart_pusher, arm_controller'):
        derive(5, {'platform_controller': {}}, {}, set())


def test_check_agreement_uses_declared_defaults():
    """A parameter the run does not set is taken from the node's defaults."""
    defaults = {'sim_bridge': {'timestep_s': 0.001, 'ee_target_period_steps': 5,
                               'mode': 'lockstep'},
                'arm_controller': {'lockstep_target_period_s': 0.0}}
    params = {'sim_bridge': {'lockstep_inputs': ['arm_effort', 'ee_target']},
              'arm_controller': {'lockstep_target_period_s': 0.005}}
    check_agreement(params, defaults)
    params['arm_controller']['lockstep_target_period_s'] = 0.004
    with pytest.raises(ScenarioError, match='disagrees'):
        check_agreement(params, defaults)


def test_realtime_mode_does_not_pace_the_arm_controller():
    """sim_bridge.mode=realtime: the arm controller acts on the newest target (period 0), the
    coordinator keeps its target rate, and the run is not refused."""
    assert _periods(_arm('sim_bridge.mode=realtime')) == (5, 5, 0.0)


def test_realtime_coordinator_polls_joint_states_at_the_target_period():
    """Realtime: the coordinator reads /joint_states by polling every 5 ms (the target period)
    instead of waking on each 1 kHz sample; lockstep keeps 0 (event-driven, exact due steps)."""
    assert _arm('sim_bridge.mode=realtime').params['coordinator'][
        'joint_states_poll_period_s'] == pytest.approx(0.005)
    assert _arm().params['coordinator'].get('joint_states_poll_period_s', 0.0) == 0.0


def _cart(*items):
    return resolve(load_scenario('cart_straight'), sets=parse_set(list(items)))


def test_cart_scenarios_derive_the_cart_pushers_period():
    """In a cart scenario the cart pusher publishes /ee_target: its publish_every_n is derived
    and checked like the coordinator's; lockstep keeps its waiting inputs."""
    r = _cart()
    assert r.params['cart_pusher']['publish_every_n'] == 5
    assert r.params['cart_pusher'].get('use_lockstep_inputs', True) is True
    assert r.params['cart_pusher'].get('joint_states_poll_period_s', 0.0) == 0.0
    assert r.params['platform_controller']['lockstep_target_period_s'] == pytest.approx(0.005)
    with pytest.raises(ScenarioError, match='cart_pusher.publish_every_n'):
        _cart('cart_pusher.publish_every_n=10')


def test_realtime_cart_scenario_takes_the_newest_inputs():
    """sim_bridge.mode=realtime: nothing waits. The cart pusher takes the newest samples and
    polls /joint_states at its 5 ms tick, the platform and the arm act on the newest targets;
    a --set of any of them still wins."""
    r = _cart('sim_bridge.mode=realtime')
    cp, pc = r.params['cart_pusher'], r.params['platform_controller']
    assert cp['use_lockstep_inputs'] is False
    assert cp['joint_states_poll_period_s'] == pytest.approx(0.005)
    assert pc['lockstep_target_period_s'] == 0.0
    assert r.params['arm_controller']['lockstep_target_period_s'] == 0.0
    r = _cart('sim_bridge.mode=realtime', 'cart_pusher.joint_states_poll_period_s=0')
    assert r.params['cart_pusher']['joint_states_poll_period_s'] == 0.0
    r = _cart('sim_bridge.mode=realtime', 'cart_pusher.use_lockstep_inputs=true')
    assert r.params['cart_pusher']['use_lockstep_inputs'] is True
    assert r.params['cart_pusher'].get('joint_states_poll_period_s', 0.0) == 0.0
