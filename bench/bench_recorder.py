"""Recorder core: cost of one ``McapRecorder.write`` (what a callback pays) and the writer
thread's drain rate, for the message mix of a 1 kHz run (/clock, /joint_states, /wrist_ft)."""
import tempfile
import time
from pathlib import Path

from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from mm_bringup.mcap_recorder import McapRecorder

N_STEPS = 20_000   # 20 sim seconds at 1 kHz, three topics


def main():
    clock = serialize_message(Clock())
    js = serialize_message(JointState(name=[f'joint{i}' for i in range(1, 7)],
                                      position=[0.1] * 6, velocity=[0.2] * 6, effort=[0.3] * 6))
    ft = serialize_message(WrenchStamped())
    with tempfile.TemporaryDirectory() as d:
        rec = McapRecorder(Path(d) / 'run.mcap')
        for t, typ in (('/clock', 'rosgraph_msgs/msg/Clock'),
                       ('/joint_states', 'sensor_msgs/msg/JointState'),
                       ('/wrist_ft', 'geometry_msgs/msg/WrenchStamped')):
            rec.add_topic(t, typ)
        costs = []
        t_all = time.perf_counter()
        for k in range(N_STEPS):
            ns = k * 1_000_000
            for topic, data in (('/clock', clock), ('/joint_states', js), ('/wrist_ft', ft)):
                t0 = time.perf_counter()
                rec.write(topic, data, ns)
                costs.append(time.perf_counter() - t0)
        t_put = time.perf_counter() - t_all
        stats = rec.close()
        t_total = time.perf_counter() - t_all
        size = (Path(d) / 'run.mcap').stat().st_size
    costs.sort()
    n = len(costs)
    print(f'messages            {n} ({N_STEPS / 1000:.0f} sim s of 3 topics at 1 kHz)')
    print(f'write() p50 / p99   {1e6 * costs[n // 2]:.2f} / {1e6 * costs[int(0.99 * n)]:.2f} us')
    print(f'enqueue rate        {n / t_put:,.0f} msg/s')
    print(f'end-to-end rate     {n / t_total:,.0f} msg/s (queue drained, file finished)')
    print(f'dropped             {stats.dropped}')
    print(f'file size           {size / 1e6:.2f} MB (zstd chunks)')
    print(f'headroom vs 3 kHz   {n / t_total / 3000:.1f}x real time')


if __name__ == '__main__':
    main()
