"""evaluation.loop.missing_joint_states: the bridge's /joint_states a recording lacks, and the
failure metrics.incomplete_recording makes of them."""
from types import SimpleNamespace

from mm_bringup.evaluation.loop import missing_joint_states
from mm_bringup.metrics import incomplete_recording
from mm_common.topics import ARM_JOINT_NAMES
from mm_sim_bridge.link_faults import dropped


def _js(position=0.1, names=ARM_JOINT_NAMES):
    n = len(names)
    return SimpleNamespace(name=list(names), position=[position] * n, velocity=[0.0] * n,
                           effort=[0.0] * n)


class _Run:
    """The two things missing_joint_states reads of a RunData: params and messages."""

    def __init__(self, steps, bridge=None, extra=()):
        self.params = {'sim_bridge': dict(bridge or {})}
        dt = float(self.params['sim_bridge'].get('timestep_s', 0.001))
        self._msgs = [(k * dt, _js()) for k in steps]
        for at, msg in extra:
            self._msgs.insert(at, (self._msgs[at][0], msg))

    def messages(self, topic):
        assert topic == '/joint_states'
        return list(self._msgs)


def test_a_complete_stream_misses_nothing():
    assert missing_joint_states(_Run(range(500))) == (500, 0)


def test_gaps_are_counted():
    steps = [k for k in range(500) if not 100 <= k < 140 and k != 321]
    assert missing_joint_states(_Run(steps)) == (459, 41)


def test_a_lower_rate_counts_periods_not_steps():
    bridge = {'joint_states_rate_hz': 100.0}
    assert missing_joint_states(_Run(range(0, 1000, 10), bridge)) == (100, 0)
    assert missing_joint_states(_Run([k for k in range(0, 1000, 10) if k != 500], bridge)) == \
        (99, 1)


def test_malformed_samples_of_other_publishers_are_not_the_bridges():
    bad = [(10, _js(float('nan'))), (20, _js(names=[f'fake{i}' for i in range(6)])),
           (30, _js(1e9))]
    assert missing_joint_states(_Run(range(100), extra=bad)) == (100, 0)


def test_a_reset_and_a_repeat_are_no_gap_in_any_order():
    steps = list(range(200)) + [199] + list(range(150))
    assert missing_joint_states(_Run(steps)) == (351, 0)
    # after a reset the recording interleaves the two timelines by stamp, and the first sample
    # of the new one can be logged late (at the newest sim time seen)
    old, new = list(range(400)), list(range(1, 201))
    inter = sorted(old + new) + [0]
    inter.insert(401, inter.pop())
    assert missing_joint_states(_Run(inter)) == (601, 0)
    assert missing_joint_states(_Run([k for k in inter if k != 300])) == (600, 1)


def test_the_bridges_own_link_fault_drops_are_not_missing():
    bridge = {'drop_topics': ['joint_states', 'scan'], 'drop_fraction': 0.1, 'drop_seed': 7}
    sent = [k for k in range(2000) if not dropped(7, 'joint_states', k, 0.1)]
    assert len(sent) < 1950                              # the fault drops some
    assert missing_joint_states(_Run(sent, bridge)) == (len(sent), 0)
    assert missing_joint_states(_Run(sent[:500] + sent[501:], bridge)) == (len(sent) - 1, 1)
    # the same samples without the fault configured are gaps
    assert missing_joint_states(_Run(sent))[1] == 2000 - len(sent)


def test_missing_joint_states_fail_the_run():
    assert incomplete_recording({'lost': {}, 'dropped': 0},
                                {'recording.joint_states_missing': 0.0}) is None
    msg = incomplete_recording({'lost': {}, 'dropped': 0},
                               {'recording.joint_states_missing': 12.0})
    assert msg.startswith('the recording is incomplete: 0 messages lost in DDS (none), 0 '
                          "dropped by the recorder and 12 of the bridge's /joint_states missing")
