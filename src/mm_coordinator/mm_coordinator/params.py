"""Parameters of the coordinator node (the EE path task for now; Ch. 5 coordination later)."""
from __future__ import annotations

import dataclasses
import math

from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field

TASKS = ('none', 'line', 'waypoints')


def _vec(name, v, n=3):
    t = tuple(float(x) for x in v)
    if len(t) != n or not all(math.isfinite(x) for x in t):
        raise InvalidParameter(f'{name} needs {n} finite values, got {v!r}')
    return t


@dataclasses.dataclass(frozen=True)
class CoordinatorParams:
    """Coordinator parameters. Positions in the ``arm_base`` frame (DH frame 0, shoulder)."""

    task: str = field('none', "EE task: 'none' (publish nothing), 'line' (start -> end) or "
                      "'waypoints' (start -> waypoints... -> end, stopping at each)")
    start_xyz_m: tuple = field((0.6, 0.15, 0.0), 'line start, tool point in arm_base [m]')
    end_xyz_m: tuple = field((0.7, 0.15, 0.0), 'line end, tool point in arm_base [m]')
    waypoints_xyz_m: tuple = field((0.0,), "intermediate points for task 'waypoints', flattened "
                                   'x0, y0, z0, x1, ... [m]')
    orientation_rpy_rad: tuple = field((math.pi, 0.0, 0.0), 'fixed tool orientation in arm_base, '
                                       'R = Rz(yaw) Ry(pitch) Rx(roll) [rad]')
    orientation_quat_xyzw: tuple = field((0.0,), 'fixed tool orientation as a quaternion '
                                         '(x, y, z, w); overrides rpy when 4 values are given')
    speed_mps: float = float_field(0.1, 'path cruise speed [m/s]', 1e-4, 5.0)
    accel_mps2: float = float_field(0.5, 'path acceleration of the trapezoidal time law [m/s^2]',
                                    1e-3, 50.0)
    start_delay_s: float = float_field(0.5, 'hold at the start this long before moving [s]',
                                       0.0, 1e4)
    approach_from_measured: bool = field(True, 'first move from the measured initial EE pose to '
                                         'the start (skipped when already there)')
    approach_speed_mps: float = float_field(0.05, 'speed of that approach segment [m/s]', 1e-4,
                                            1.0)
    publish_every_n: int = field(1, 'publish the target on the /joint_states whose step index '
                                 'round(stamp / joint_state_period_s) is a multiple of n (1: every '
                                 'one, 1 kHz; the arm extrapolates by stamp with the feed-forward; '
                                 "equal to the bridge's ee_target_period_steps in lockstep)",
                                 range=(1, 100))
    joint_state_period_s: float = float_field(0.001, 'period of the /joint_states stamps (the '
                                              "bridge's step) for the step index above [s]",
                                              1e-5, 1.0, read_only=True)
    tool_offset_m: float = float_field(0.17, 'tool point along flange z for the measured pose '
                                       '[m] (same as the arm controller)', 0.0, 0.5,
                                       read_only=True)
    frame_id: str = field('arm_base', 'frame of the published targets', read_only=True)

    def __post_init__(self):
        if self.task not in TASKS:
            raise InvalidParameter(f'task must be one of {TASKS}, got {self.task!r}')
        object.__setattr__(self, 'start_xyz_m', _vec('start_xyz_m', self.start_xyz_m))
        object.__setattr__(self, 'end_xyz_m', _vec('end_xyz_m', self.end_xyz_m))
        object.__setattr__(self, 'orientation_rpy_rad',
                           _vec('orientation_rpy_rad', self.orientation_rpy_rad))
        q = tuple(float(x) for x in self.orientation_quat_xyzw)
        if len(q) == 4:
            n = math.sqrt(sum(x * x for x in q))
            if not n > 1e-9 or not math.isfinite(n):
                raise InvalidParameter(f'orientation_quat_xyzw must be a non-zero quaternion, got {q}')
        elif len(q) > 1:
            raise InvalidParameter('orientation_quat_xyzw needs 4 values (x, y, z, w) or one '
                                   f'placeholder, got {q}')
        w = tuple(float(x) for x in self.waypoints_xyz_m)
        if self.task == 'waypoints' and (len(w) % 3 != 0 or len(w) < 3):
            raise InvalidParameter('waypoints_xyz_m needs 3 values per waypoint, got '
                                   f'{len(w)} values')
