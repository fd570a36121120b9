"""Parameters of the coordinator node: the Ch. 4 EE path tasks (``line``, ``waypoints`` in
``arm_base``, timed) and the Ch. 5 world tasks (``goals``, ``teleop`` in ``odom``, with the motion
reference s and the base references (5.6) of §5.3.2)."""
from __future__ import annotations

import dataclasses
import math

from mm_common.errors import InvalidParameter
from mm_common.param_fields import field, float_field

from .coordination import CoordinationParams
from .teleop import TeleopParams
from .world_tasks import TeleopSpeedLaw, flat_goals

TASKS = ('none', 'line', 'waypoints', 'goals', 'teleop')
#: The Ch. 5 tasks (world frame, motion reference, base references).
WORLD_TASKS = ('goals', 'teleop')


def _vec(name, v, n=3):
    t = tuple(float(x) for x in v)
    if len(t) != n or not all(math.isfinite(x) for x in t):
        raise InvalidParameter(f'{name} needs {n} finite values, got {v!r}')
    return t


@dataclasses.dataclass(frozen=True)
class _OwnFields:
    """The coordinator's own parameters (the shared ones are inserted after ``use_base``)."""

    task: str = field('none', "EE task: 'none' (publish nothing), 'line' (start -> end) or "
                      "'waypoints' (start -> waypoints... -> end, stopping at each) in arm_base; "
                      "'goals' (measured EE -> goals_xyz_m..., in odom) or 'teleop' (/joy) with "
                      "the motion reference and base references of Ch. 5")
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
    joint_states_poll_period_s: float = float_field(
        0.0, "path tasks ('line', 'waypoints'): 0 ticks on every /joint_states (lockstep: the "
        'due steps are answered exactly); > 0 (realtime) reads /joint_states by polling at this '
        'steady-clock period and ticks on the newest sample, so the node is not woken 1000 '
        'times a second (mm-scenario sets publish_every_n x joint_state_period_s in realtime) [s]',
        0.0, 1.0, read_only=True)
    tool_offset_m: float = float_field(0.17, 'tool point along flange z for the measured pose '
                                       '[m] (same as the arm controller)', 0.0, 0.5,
                                       read_only=True)
    frame_id: str = field('arm_base', "frame of the published targets of 'line' and 'waypoints' "
                          "(the world tasks publish in odom)", read_only=True)
    # --- Ch. 5 world tasks --------------------------------------------------------------------
    goals_xyz_m: tuple = field((3.0, 0.0, 0.75), "task 'goals': EE goals in odom after the "
                               'measured start, flattened x0, y0, z0, x1, ... [m]')
    goal_dwell_s: float = float_field(1.5, "task 'goals': hold each reached goal this long [s]",
                                      0.0, 1e3)
    arrive_tol_m: float = float_field(0.005, "task 'goals': distance that counts as reaching a "
                                      'goal [m]', 1e-5, 0.5)
    base_lookahead_m: float = float_field(0.2, "task 'goals': the base chases the point this far "
                                          'ahead of s along the segment [m]', 0.0, 5.0)
    reference_law: str = field('non_time', "'non_time' (s from the measured EE: projection for "
                               "goals, the manipulability speed law for teleop) or 'time_based' "
                               '(s from sim time)')
    use_base: bool = field(True, 'let the base help (r rule); false: r = 0, the base target is '
                           'the measured base pose')
    # here: the r rule's, the joystick mapping's and the teleop speed law's fields (_shared)
    # lockstep inputs of the world tasks
    lockstep_odom_period_s: float = float_field(
        0.0, 'lockstep: /odom is published every this period of sim time; a tick at t uses the '
        'newest /odom stamped at or before t and not before the last multiple of the period, '
        'waiting for it (0: realtime, the newest as it comes) [s]', 0.0, 1.0, read_only=True)
    lockstep_joy_period_s: float = float_field(
        0.0, 'lockstep: the same for /joy (a scripted joystick published every period) [s]',
        0.0, 1.0, read_only=True)
    lockstep_input_wait_s: float = float_field(
        0.5, 'lockstep: wall time a tick waits for its /odom or /joy before going on with the '
        'newest it has (counted in /diagnostics) [s]', 1e-3, 10.0)
    odom_timeout_s: float = float_field(0.1, 'world tasks: /odom older than this (sim time) '
                                        'means hold: no target is published [s]', 1e-3, 10.0)

def _shared(cls: type, rename: dict | None = None, prefix: str = '') -> list:
    """``(name, type, field)`` for :func:`dataclasses.make_dataclass`: the fields of dataclass
    ``cls`` with their defaults, ranges and descriptions (``prefix`` + description), names mapped
    through ``rename``. One definition: a parameter shared with a core class is declared there."""
    rename = rename or {}
    out = []
    for f in dataclasses.fields(cls):
        md = dict(f.metadata)
        md['description'] = prefix + md['description']
        out.append((rename.get(f.name, f.name), f.type,
                    dataclasses.field(default=f.default, metadata=md)))
    return out


#: TeleopParams name -> CoordinatorParams name (the ROS names are teleop_twist_joy's; ``frame`` is
#: not one of them). axis_linear, scale_linear, scale_linear_turbo are its .x, .y, .z as one list.
_TELEOP_RENAME = {'frame': 'teleop_frame'}
_SHARED = (_shared(CoordinationParams)
           + _shared(TeleopParams, _TELEOP_RENAME, 'teleop: ')
           + _shared(TeleopSpeedLaw, prefix='teleop non_time: '))


def _fields() -> list:
    own = [(f.name, f.type, f) for f in dataclasses.fields(_OwnFields)]
    k = next(i for i, (n, _, _) in enumerate(own) if n == 'use_base') + 1
    return own[:k] + _SHARED + own[k:]


class _Methods:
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
        if self.reference_law not in ('non_time', 'time_based'):
            raise InvalidParameter("reference_law must be 'non_time' or 'time_based', got "
                                   f'{self.reference_law!r}')
        if self.task in WORLD_TASKS:
            self.coordination()
            if self.task == 'teleop':
                self.teleop()
                self.teleop_speed_law()
            else:
                flat_goals(self.goals_xyz_m)
        w = tuple(float(x) for x in self.waypoints_xyz_m)
        if self.task == 'waypoints' and (len(w) % 3 != 0 or len(w) < 3):
            raise InvalidParameter('waypoints_xyz_m needs 3 values per waypoint, got '
                                   f'{len(w)} values')

    def coordination(self) -> CoordinationParams:
        """The r rule's parameters (raises InvalidParameter with the reason)."""
        return _build(self, CoordinationParams)

    def teleop(self) -> TeleopParams:
        """The joystick mapping's parameters."""
        return _build(self, TeleopParams, _TELEOP_RENAME)

    def teleop_speed_law(self) -> TeleopSpeedLaw:
        """The teleop non_time speed law's parameters."""
        return _build(self, TeleopSpeedLaw)


def _build(p, cls: type, rename: dict | None = None):
    """``cls`` from the fields of ``p`` named as ``cls``'s (``rename``: cls name -> p name)."""
    rename = rename or {}
    return cls(**{f.name: getattr(p, rename.get(f.name, f.name)) for f in dataclasses.fields(cls)})


CoordinatorParams = dataclasses.make_dataclass(
    'CoordinatorParams', _fields(), bases=(_Methods,), frozen=True,
    namespace={'__doc__': """Coordinator parameters. ``line`` / ``waypoints`` positions are in
    ``arm_base`` (DH frame 0, shoulder); ``goals`` and the teleop target are in ``odom``. The
    fields of the r rule (:class:`CoordinationParams`), the joystick mapping (:class:`TeleopParams`,
    ``frame`` as ``teleop_frame``) and the teleop speed law (:class:`TeleopSpeedLaw`) are built
    from those classes: each is defined once."""})
CoordinatorParams.__module__ = __name__
