"""Joystick teleoperation of the end-effector velocity (§5.4.2–§5.4.3), ROS-free and stamp-driven.

Input: a sensor_msgs/Joy-like :class:`JoyInput` (stamp, axes, buttons). Mapping as
teleop_twist_joy's ``teleop_node`` does it, with its parameter names:

* ``enable_turbo_button`` >= 0 and pressed: v = scale_linear_turbo ⊙ axes (turbo);
* else, ``require_enable_button`` false or ``enable_button`` pressed: v = scale_linear ⊙ axes;
* else: v = 0 (the dead-man is released).

``axis_linear.{x,y,z}`` pick the axis for each component (−1, or an index the message does not
have: that component is 0); a button index the message does not have counts as released. The
coordinator checks each /joy first (:func:`joy_problem`): a message with NaN, Inf or |axis| > 1,
or (unless it is empty) fewer axes or buttons than this mapping reads, is rejected. v is in
the ``frame`` parameter's frame: ``world`` (odom) or ``base`` (base_link, rotated to the world by
the measured base yaw).

The commanded EE target velocity follows v through a rate limit: it changes by at most
``max_accel_mps2`` · Δt per tick towards a non-zero v and ``max_decel_mps2`` · Δt towards rest, Δt
the difference of the caller's stamps. A joy message older than ``joy_timeout_s`` counts as v = 0.
So releasing the dead-man or losing the joystick brings the target to rest with a bounded
deceleration, not a step. :class:`TeleopTarget` integrates the target position, giving the EE
reference (x_d, ẋ_d, ẍ_d) for the tracking law (5.4) of §5.3.1.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from mm_common.errors import InvalidParameter
from mm_common.frames import rot_z
from mm_common.param_fields import check_fields, field, float_field

FRAMES = ('world', 'base')


@dataclasses.dataclass(frozen=True)
class JoyInput:
    """The fields of sensor_msgs/Joy that teleop uses.

    Attributes:
        stamp_s: header stamp [s]; axes: axis values, usually in [−1, 1]; buttons: 0/1 per button.
    """

    stamp_s: float
    axes: Sequence[float]
    buttons: Sequence[int]


@dataclasses.dataclass(frozen=True)
class TeleopParams:
    """Teleop parameters; the ROS names of the tuple fields are ``<field>.x``, ``.y``, ``.z``
    (:meth:`from_ros_names`)."""

    require_enable_button: bool = field(True, 'require the dead-man (enable) button to move')
    enable_button: int = field(0, 'joystick button enabling regular-speed motion (dead-man)')
    enable_turbo_button: int = field(-1, 'joystick button enabling turbo motion (-1: none)')
    axis_linear: tuple = field((1, 0, 4), 'joystick axis for EE velocity x, y, z (-1: none)')
    scale_linear: tuple = field((0.05, 0.05, 0.05), 'EE velocity per unit axis, regular [m/s]')
    scale_linear_turbo: tuple = field((0.15, 0.15, 0.15), 'EE velocity per unit axis, turbo [m/s]')
    frame: str = field('world', "frame of the joystick velocity: 'world' (odom) or 'base' "
                       '(base_link)')
    joy_timeout_s: float = float_field(0.5, 'a joy message older than this means stop [s]',
                                       1e-3, 60.0)
    max_accel_mps2: float = float_field(0.5, 'bound on the target acceleration [m/s^2]', 1e-4, 50.0)
    max_decel_mps2: float = float_field(0.5, 'bound on the deceleration to rest [m/s^2]', 1e-4, 50.0)

    def __post_init__(self):
        for name in ('axis_linear', 'scale_linear', 'scale_linear_turbo'):
            v = tuple(getattr(self, name))
            if len(v) != 3:
                raise InvalidParameter(f'{name} needs 3 values (x, y, z), got {v!r}')
            v = tuple(int(a) for a in v) if name == 'axis_linear' else tuple(float(a) for a in v)
            if name != 'axis_linear' and not all(math.isfinite(a) for a in v):
                raise InvalidParameter(f'{name} must be finite, got {v!r}')
            object.__setattr__(self, name, v)
        if any(a < -1 for a in self.axis_linear):
            raise InvalidParameter(f'axis_linear indices must be >= -1, got {self.axis_linear}')
        if self.enable_button < 0 and self.require_enable_button:
            raise InvalidParameter('enable_button must be >= 0 when require_enable_button is true')
        if self.enable_turbo_button < -1:
            raise InvalidParameter(f'enable_turbo_button must be >= -1, got {self.enable_turbo_button}')
        if self.frame not in FRAMES:
            raise InvalidParameter(f'frame must be one of {FRAMES}, got {self.frame!r}')
        check_fields(type(self), {f.name: getattr(self, f.name) for f in dataclasses.fields(self)})

    @classmethod
    def from_ros_names(cls, values: Mapping) -> 'TeleopParams':
        """Build from teleop_twist_joy-style names (``axis_linear.x``, ``scale_linear.z``, ...)."""
        kw: dict = {}
        vecs: dict = {}
        defaults = cls()
        for key, v in values.items():
            base, _, comp = key.partition('.')
            if comp:
                if base not in ('axis_linear', 'scale_linear', 'scale_linear_turbo') or \
                        comp not in ('x', 'y', 'z'):
                    raise InvalidParameter(f'unknown teleop parameter {key!r}')
                vecs.setdefault(base, list(getattr(defaults, base)))['xyz'.index(comp)] = v
            elif base in {f.name for f in dataclasses.fields(cls)}:
                kw[base] = v
            else:
                raise InvalidParameter(f'unknown teleop parameter {key!r}')
        kw.update({k: tuple(v) for k, v in vecs.items()})
        return cls(**kw)


#: |axis| above this is not a joystick reading (sensor_msgs/Joy axes are normalised to [−1, 1]).
MAX_JOY_AXIS = 1.0


def joy_problem(axes: Sequence[float], buttons: Sequence[int], params: TeleopParams | None = None
                ) -> str | None:
    """Reason to reject a /joy message, or None (the input check of the teleop task, §5.4.2).

    ``unreadable``: a value that is not a number; ``non_finite``: an axis is NaN or Inf; ``out_of_range``: an axis beyond ±:data:`MAX_JOY_AXIS`
    (a huge axis would ask for a huge EE velocity); ``wrong_size``: fewer axes or buttons than
    the mapping of ``params`` reads (its ``axis_linear`` indices, ``enable_button`` when
    required, ``enable_turbo_button`` when set). A rejected message is not used: the task goes
    on with the last valid one until that is older than ``joy_timeout_s`` (then v = 0).
    A message with no axes and no buttons is valid: no input yet (the bridge's scripted
    joystick before its first event, a driver before the device opened), v = 0.
    """
    try:
        ax = [float(a) for a in axes]
        bt = [int(b) for b in buttons]
    except (TypeError, ValueError, OverflowError):
        return 'unreadable'
    if not all(math.isfinite(a) for a in ax):
        return 'non_finite'
    if any(abs(a) > MAX_JOY_AXIS for a in ax):
        return 'out_of_range'
    if params is not None and (ax or bt):
        need_axes = max(params.axis_linear) + 1
        need_buttons = max([params.enable_button + 1 if params.require_enable_button else 0,
                            params.enable_turbo_button + 1])
        if len(ax) < need_axes or len(bt) < need_buttons:
            return 'wrong_size'
    return None


def _button(buttons: Sequence[int], index: int) -> bool:
    return 0 <= index < len(buttons) and bool(buttons[index])


def _axis(axes: Sequence[float], index: int) -> float:
    return float(axes[index]) if 0 <= index < len(axes) else 0.0


def joy_to_velocity(joy: JoyInput, params: TeleopParams) -> tuple[np.ndarray, bool, bool]:
    """teleop_twist_joy's mapping of one Joy message to a linear velocity.

    Returns:
        (v (3,) [m/s] in ``params.frame``, enabled, turbo).
    """
    axes = np.array([_axis(joy.axes, i) for i in params.axis_linear])
    if params.enable_turbo_button >= 0 and _button(joy.buttons, params.enable_turbo_button):
        return np.array(params.scale_linear_turbo) * axes, True, True
    if not params.require_enable_button or _button(joy.buttons, params.enable_button):
        return np.array(params.scale_linear) * axes, True, False
    return np.zeros(3), False, False


def rate_limit(v: np.ndarray, target: np.ndarray, dt: float, max_accel: float, max_decel: float
               ) -> np.ndarray:
    """Step v towards target by at most a · dt (vector norm, direction kept); a = max_decel
    when the target is rest, max_accel otherwise. Returns the new v (3,)."""
    step = np.asarray(target, float) - v
    a = max_decel if not np.any(target) else max_accel
    n = float(np.linalg.norm(step))
    lim = a * max(dt, 0.0)
    if n <= lim:
        return np.array(target, dtype=float)
    return v + step * (lim / n)


class TeleopTarget:
    """The EE target driven by the joystick: velocity rate-limited, position integrated.

    Args:
        params: teleop parameters.
        position: initial target (the measured tool point) in the world frame [m], (3,).
        stamp_s: time of ``position`` [s].
    """

    def __init__(self, params: TeleopParams, position: np.ndarray, stamp_s: float):
        self.params = params
        self.position = np.array(position, dtype=float)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)
        self.stamp_s = float(stamp_s)
        self._period_s = 0.0
        self._command = np.zeros(3)
        self.enabled = False
        self.turbo = False
        self.stale = True

    def update(self, now_s: float, joy: JoyInput | None, base_yaw_rad: float = 0.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance to ``now_s`` with the newest joy message (or None).

        Args:
            now_s: this tick's stamp [s] (ticks with a smaller stamp do not move the target).
            joy: the newest joystick message, or None if none has arrived.
            base_yaw_rad: measured base yaw θ_b, for ``frame = 'base'``.

        Returns:
            (x_d (3,) [m], ẋ_d (3,) [m/s], ẍ_d (3,) [m/s^2]) in the world frame.
        """
        prm = self.params
        dt = max(float(now_s) - self.stamp_s, 0.0)
        self.stale = joy is None or float(now_s) - joy.stamp_s > prm.joy_timeout_s
        if self.stale:
            v, self.enabled, self.turbo = np.zeros(3), False, False
        else:
            v, self.enabled, self.turbo = joy_to_velocity(joy, prm)
            if prm.frame == 'base':
                v = rot_z(base_yaw_rad) @ v
        # The past period follows the plan made at the last tick (the acceleration published
        # then); the command read now plans the coming period. ẍ_d is that plan's acceleration
        # (this command and the last period assumed), so a receiver extrapolating a sample at
        # constant acceleration reaches the next sample and never runs past rest.
        h = self._period_s
        v0 = self.velocity
        if dt > 0.0 and h > 0.0:
            if dt <= h:
                v_new = v0 + self.acceleration * dt
                self.position = self.position + 0.5 * (v0 + v_new) * dt
            else:            # a longer gap: the plan, then on towards the last command
                v1 = v0 + self.acceleration * h
                v_new = rate_limit(v1, self._command, dt - h, prm.max_accel_mps2,
                                   prm.max_decel_mps2)
                self.position = (self.position + 0.5 * (v0 + v1) * h
                                 + 0.5 * (v1 + v_new) * (dt - h))
            self.velocity = v_new
        if dt > 0.0:
            self._period_s = h = dt
        self._command = v
        self.acceleration = ((rate_limit(self.velocity, v, h, prm.max_accel_mps2,
                                         prm.max_decel_mps2) - self.velocity) / h
                             if h > 0.0 else np.zeros(3))
        self.stamp_s = max(self.stamp_s, float(now_s))
        return self.position.copy(), self.velocity.copy(), self.acceleration.copy()
