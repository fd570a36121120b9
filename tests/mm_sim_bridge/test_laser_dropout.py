"""The laser_dropout / laser_restore scenario events (cart_straight's scripted 1 s dropout)."""
import numpy as np
import yaml

from mm_sim_bridge.params import SimBridgeParams
from mm_sim_bridge.simulation import Simulation


def test_laser_dropout_blanks_every_beam_until_restored():
    """Between laser_dropout and laser_restore every beam reads +inf (no return, REP 117); before
    and after, the beams that hit something read finite ranges."""
    events = [{'t': 0.01, 'action': 'laser_dropout'}, {'t': 0.02, 'action': 'laser_restore'}]
    sim = Simulation(SimBridgeParams(events=yaml.safe_dump(events), cart_enabled=True))
    before = sim.scan()
    assert np.isfinite(before).sum() > 10
    sim.step(12)
    during = sim.scan()
    assert during.shape == before.shape and np.all(during == np.inf)
    sim.step(10)
    assert np.isfinite(sim.scan()).sum() > 10
    assert [a for _, a in sim.event_log] == ['laser_dropout', 'laser_restore']
