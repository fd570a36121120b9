"""The Ch. 5 scenario events of the simulation: block_base / release_base (a weld of the base to
the world) and the scripted joystick (joy), with their validation."""
import numpy as np
import pytest
import yaml

from mm_sim_bridge.params import InvalidEvent, SimBridgeParams, parse_events
from mm_sim_bridge.simulation import Simulation

Q0 = (0.0001, 0.5678, -3.0851, 0.0, -0.6243, -3.1415)


def _run(sim, seconds, vx=0.3):
    for _ in range(int(round(seconds / sim.params.timestep_s))):
        sim.set_cmd_vel(vx, 0.0, 0.0)
        sim.step()


def test_blocked_base_holds_its_pose_and_moves_again_when_released():
    """Driven at 0.3 m/s, the base stops at block_base (it moves < 1 mm while blocked, the drive
    still commanded) and moves again after release_base."""
    events = [{'t': 1.0, 'action': 'block_base'}, {'t': 2.0, 'action': 'release_base'}]
    sim = Simulation(SimBridgeParams(events=yaml.safe_dump(events), initial_arm_q=Q0))
    _run(sim, 1.0)
    moving = sim.base_pose()[0]
    assert moving > 0.05
    _run(sim, 0.05)
    x_block = sim.base_pose().copy()
    _run(sim, 0.9)
    assert np.linalg.norm(sim.base_pose()[:2] - x_block[:2]) < 1e-3
    assert abs(sim.base_pose()[2] - x_block[2]) < 1e-3
    _run(sim, 1.0)
    assert sim.base_pose()[0] > x_block[0] + 0.05
    assert [a for _, a in sim.event_log if 'base' in a][:2] == ['block_base', 'release_base']


def test_joy_events_set_the_scripted_joystick_at_their_times():
    """joy events replace the scripted joystick's axes and buttons at their sim time; a run
    without joy events has no script."""
    events = [{'t': 0.01, 'action': 'joy', 'axes': [0.0, 1.0], 'buttons': [1]},
              {'t': 0.02, 'action': 'joy', 'axes': [0.0, 0.0], 'buttons': [0]}]
    sim = Simulation(SimBridgeParams(events=yaml.safe_dump(events), base_fixed=True, initial_arm_q=Q0))
    assert sim.has_joy_script and sim.joy is None
    sim.step(10)
    assert sim.joy == ([0.0, 1.0], [1])
    sim.step(10)
    assert sim.joy == ([0.0, 0.0], [0])
    assert not Simulation(SimBridgeParams(base_fixed=True, initial_arm_q=Q0)).has_joy_script


@pytest.mark.parametrize('ev', [
    {'t': 0.0, 'action': 'joy', 'axes': [1.5], 'buttons': []},
    {'t': 0.0, 'action': 'joy', 'axes': [0.1], 'buttons': [2]},
    {'t': 0.0, 'action': 'joy', 'axes': [True], 'buttons': []},
    {'t': 0.0, 'action': 'joy', 'axes': 'up', 'buttons': []},
])
def test_bad_joy_events_are_refused(ev):
    """Axes outside [-1, 1] or not numbers, buttons not 0/1: InvalidEvent naming the event."""
    with pytest.raises(InvalidEvent, match='joy'):
        parse_events(yaml.safe_dump([ev]))


def test_blocking_a_fixed_base_is_refused():
    """block_base / release_base need a moving base: refused at parameter time."""
    with pytest.raises(InvalidEvent, match='moving base'):
        SimBridgeParams(base_fixed=True, events=yaml.safe_dump([{'t': 1.0, 'action': 'block_base'}]))
