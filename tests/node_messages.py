"""Messages the in-process node tests feed their nodes."""
from sensor_msgs.msg import JointState

from mm_common import topics


def joint_state(t_ns: int, q, names=topics.ARM_JOINT_NAMES) -> JointState:
    """A /joint_states sample stamped ``t_ns`` [ns] at positions ``q`` [rad], at rest (zero
    velocities and efforts)."""
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    m.name = list(names)
    m.position = [float(v) for v in q]
    m.velocity = [0.0] * len(q)
    m.effort = [0.0] * len(q)
    return m
