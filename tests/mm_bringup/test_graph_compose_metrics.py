"""Node registry, compose's command line, event message filling, smoke rates (no ROS graph)."""
import numpy as np
import pytest

from mm_bringup.compose import load_class, parse_args
from mm_bringup.errors import RunFailed, ScenarioError
from mm_bringup.evaluation.smoke import measured_rate_hz
from mm_bringup.graph import NODES, declared_parameters, node_specs
from mm_bringup.runner import choose_domain_id, fill_message


def test_registry_matches_the_design():
    """Every node of the package table (docs/architecture.md) maps to its package, executable and class."""
    assert NODES['sim_bridge'].node_class == 'mm_sim_bridge.sim_bridge_node:SimBridgeNode'
    assert NODES['cart_pusher'].package == 'mm_cart_pushing'
    assert NODES['sim_bridge'].clock_source and not NODES['sim_bridge'].use_sim_time
    for spec in NODES.values():
        assert load_class(spec.node_class).__name__ == spec.node_class.split(':')[1]


def test_custom_nodes_and_unknown():
    """Scenario custom nodes join the registry; unknown names list the known ones."""
    sc = {'nodes': ['fake'], 'custom_nodes': {'fake': {'command': ['python3', 'f.py'],
                                                       'clock_source': True}}}
    spec = node_specs(sc)['fake']
    assert spec.command == ('python3', 'f.py') and not spec.use_sim_time
    with pytest.raises(ScenarioError, match='known nodes: .*sim_bridge'):
        node_specs({'nodes': ['nope']})


def test_declared_parameters_from_dataclass():
    """Parameter names come from the package's params dataclass (empty for placeholders)."""
    names = declared_parameters(NODES['sim_bridge'])
    assert {'mode', 'lockstep_inputs', 'autostart'} <= names
    from mm_bringup.graph import NodeSpec
    assert declared_parameters(NodeSpec('x', package='mm_bringup')) == set()   # no params.py


def test_compose_args():
    """compose takes NAME=PARAMS_FILE for registry nodes and module:Class=FILE for others."""
    assert parse_args(['sim_bridge=a.yaml', 'pkg.mod:Node=b.yaml']) == [
        ('sim_bridge', NODES['sim_bridge'].node_class, 'a.yaml'), ('Node', 'pkg.mod:Node',
                                                                    'b.yaml')]
    with pytest.raises(ValueError, match='unknown node'):
        parse_args(['warp=a.yaml'])
    with pytest.raises(ValueError, match='NAME=PARAMS_FILE'):
        parse_args(['sim_bridge'])


def test_fill_message():
    """Event data fill nested fields with the right types; bad fields are named."""
    from sensor_msgs.msg import Joy
    from std_msgs.msg import Bool
    joy = fill_message(Joy(), {'axes': [1, 0.5], 'buttons': [1, 0],
                               'header': {'frame_id': 'joy'}})
    assert list(joy.axes) == [1.0, 0.5] and list(joy.buttons) == [1, 0]
    assert joy.header.frame_id == 'joy'
    assert fill_message(Bool(), {'data': True}).data is True
    with pytest.raises(RunFailed, match='no field'):
        fill_message(Bool(), {'value': True})


def test_domain_choice():
    """The user's ROS_DOMAIN_ID wins; else a random one in [1, 101]."""
    assert choose_domain_id({'ROS_DOMAIN_ID': '44'}) == 44
    assert all(1 <= choose_domain_id({}) <= 101 for _ in range(20))
    with pytest.raises(RunFailed):
        choose_domain_id({'ROS_DOMAIN_ID': 'x'})


@pytest.mark.parametrize('times, rate', [
    (np.arange(0, 1.0001, 0.001), 1000.0),
    (np.arange(0, 2.0001, 0.05), 20.0),
])
def test_measured_rate(times, rate):
    """The rate of evenly spaced samples is 1/spacing."""
    assert measured_rate_hz(times) == pytest.approx(rate, rel=1e-6)


def test_measured_rate_degenerate():
    """Fewer than two samples give nan (a failing check, not a crash)."""
    assert np.isnan(measured_rate_hz(np.array([1.0])))
