"""The rate of the cart's motion reference s (§6.3.1, §6.4.1): a speed law, event-driven.

s itself is the estimated cart's projection onto its path (:class:`~.motion_planning.
CartPathProjector`), so it freezes when the cart is held back. Its rate s_dot, which times the
reference (:func:`~.motion_planning.reference_at`), comes from this speed law (the role of
v(d, t) of §3.3.3):

* s_dot follows the nominal rate ``nominal_rate_mps`` with the acceleration bound
  ``accel_mps2`` (s_ddot), and slows down to reach zero at the path's end
  (s_dot <= sqrt(2 a (s_end - s)));
* **breakaway** (a cart at rest that resists more than modelled: static friction above the
  model's): while the reference runs, the estimated |v1| is below ``hold_speed_mps`` (a cart
  rebounding from an obstacle is not at rest) and
  the EKF's external force resists the push by more than ``breakaway_force_n``, a force boost
  along the heading ramps up at ``breakaway_ramp_nps`` (:func:`breakaway_boost`) to
  ``breakaway_margin_n``: the desired force rises to the ceiling, the planned force plus that
  margin (bounded by ``max_force_n`` in the cart pusher). Otherwise the boost falls back at the
  same rate. A cart that breaks away before the ceiling was only sticky;
* **resistance feed-forward** (a moving cart that resists more than modelled: rolling resistance
  or mass above the model's): while the reference runs and the cart moves forward (v1 at least
  ``hold_speed_mps``), a force c along the heading follows the EKF's resistance through a
  first-order lag ``resistance_time_s`` (:func:`resistance_feedforward`), so that the planned
  push carries the resistance the model lacks and the cart runs at s_dot instead of lagging it.
  c follows at most ``hold_force_n`` either way (a cart freer than modelled gets c < 0), is
  frozen while a hold episode runs (from an impact or the boost at the ceiling on), decays
  while the cart rests, is zero when held, and the boost and c together stay within
  ``breakaway_margin_n``: the ceiling F_plan + margin is the same as without it;
* **held back** (blocked): the reference runs (s_dot at least a fifth of the nominal rate), the
  boost is at the ceiling, the EKF's external force on the cart
  (:attr:`~.cart_ekf.CartEkf.external_force`, the part of the measured push that the cart's
  motion does not show) resists it by more than ``hold_force_n`` (the boost at its ceiling, or the
  measured push already above it, as at an impact, when the episode starts; it goes on while
  the resistance lasts), and the cart does not advance
  (s, the largest projection so far, gains less than ``hold_speed_mps`` x ``hold_time_s``; a cart
  rebounding from an obstacle does not gain s) for ``hold_time_s``: the cart is held. s_dot ramps
  to zero at ``stop_decel_mps2``, the boost is dropped and the cart pusher sets the desired force
  to zero (Fig. 6.9; docs/mm_cart_pushing.md#hold-back);
* after ``retry_after_s`` held, s_dot ramps up again (the reference "starts evolving again"),
  first only to ``retry_rate_mps``: a **retry** approaches the obstacle slowly instead of
  hitting it at the nominal rate, and during it the hold needs only the resistance and no
  progress (not the fifth of the nominal rate). If the cart is still held, the hold is detected
  again; once s has gained ``retry_free_m`` the cart is free, the retry ends and s_dot ramps to
  the nominal rate: the push resumes from the same s without replanning.

Pure state machine: sim-time stamps in, no clock.
"""
from __future__ import annotations

import dataclasses
import math

from .errors import InvalidCartParameter


@dataclasses.dataclass(frozen=True)
class SpeedLawParams:
    """Parameters of :class:`CartSpeedLaw` (units in the names)."""

    nominal_rate_mps: float = 0.1
    accel_mps2: float = 0.1
    stop_decel_mps2: float = 0.5
    hold_force_n: float = 20.0
    hold_speed_mps: float = 0.01
    hold_time_s: float = 0.1
    retry_after_s: float = 1.0
    retry_rate_mps: float = 0.03
    retry_free_m: float = 0.01
    breakaway_margin_n: float = 25.0
    breakaway_ramp_nps: float = 200.0
    breakaway_force_n: float = 5.0
    resistance_time_s: float = 0.5

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidCartParameter(f'{f.name} must be a finite number > 0, got {v}')


def breakaway_boost(boost_n: float, dt: float, ramp: bool, margin_n: float,
                    ramp_nps: float) -> float:
    """The breakaway force boost along the heading [N] (§6.3.2's singular case: a cart at rest).

    b <- min(b + r dt, margin) while ``ramp`` (a resting cart resists more than modelled),
    b <- max(b - r dt, 0) otherwise; r = ``ramp_nps`` [N/s]. The desired force is the planned
    one plus b e1, so it rises at most to the ceiling F_plan + margin.
    """
    if ramp:
        return min(margin_n, boost_n + ramp_nps * dt)
    return max(0.0, boost_n - ramp_nps * dt)


def resistance_feedforward(r_n: float, dt: float, resistance_n: float, moving: bool,
                           frozen: bool, room_n: float, limit_n: float,
                           time_s: float) -> tuple[float, float]:
    """The resistance feed-forward along the heading [N] (extends §6.3.2's force planning).

    Along the heading the cart obeys m_c v1' = f1 + Q1 + d, with d the EKF's external force
    (the part of the measured push that the modelled friction and mass do not explain). The
    inverse dynamics of §6.3.2, f1 = m_c (e1 . w) - Q1, then give m_c (v1' - e1 . w) = d instead
    of v1' = e1 . w: with the reference at the projected s, w = s_ddot + k_d (s_dot - v1) along
    the path, so a steady resistance -d leaves the lag v1 = s_dot - (-d)/(m_c k_d). Planning
    f1 = m_c (e1 . w) - Q1 + c with c = -d restores v1' = e1 . w. c is that estimate, filtered
    and bounded:

        r <- r + (1 - exp(-dt / tau)) (clip(-d, -limit, limit) - r)   while ``moving`` (the
                                           reference runs, v1 >= hold_speed_mps, not held),
        r <- r                             while ``frozen`` (a hold episode runs: an impact or
                                           the boost at the ceiling, resisted),
        r <- exp(-dt / tau) r              otherwise;
        c  = min(r, room),                 room = max(b_max - b, 0),

    tau = ``time_s``, limit = ``limit_n`` (the hold test's resistance threshold). The lag
    filters the EKF's d (a fast random-walk state). b is the breakaway boost and b_max the
    breakaway margin: F^d = F_plan + (b + c) e1 stays within the ceiling F_plan + b_max. An
    obstacle is pushed no harder than before it was hit: from the impact on r is frozen, and it
    is zero once the cart is held.
    A force that assists the push (d > 0: a cart lighter or freer than modelled) gives c < 0, a
    smaller push, down to -limit. Returns (r, c).
    """
    decay = math.exp(-max(dt, 0.0) / time_s)
    if frozen:
        r = r_n
    elif moving:
        r = decay * r_n + (1.0 - decay) * min(max(resistance_n, -limit_n), limit_n)
    else:
        r = decay * r_n
    return r, min(r, max(room_n, 0.0))


class CartSpeedLaw:
    """s_dot and s_ddot of the cart's motion reference (module docstring).

    Args:
        params: the speed law; s_end: the path's end [m].
    """

    def __init__(self, params: SpeedLawParams, s_end: float):
        self.params = params
        self.s_end = float(s_end)
        self.s_dot = 0.0
        self.s_ddot = 0.0
        self.held = False
        self.retrying = False
        #: the breakaway boost along the heading [N] (:func:`breakaway_boost`)
        self.boost_n = 0.0
        #: the resistance feed-forward along the heading [N] (:func:`resistance_feedforward`)
        self.resistance_ff_n = 0.0
        self._resistance_filtered = 0.0
        self._retry_s0 = 0.0
        self._hold_since: float | None = None
        self._hold_s0 = 0.0
        self._held_at: float | None = None
        self._t: float | None = None

    def stop(self, t: float) -> tuple[float, float]:
        """The e-stop at sim time t [s]: s_dot = s_ddot = 0 and no boost at once, the hold test
        and a retry start over. The next :meth:`update` ramps s_dot up from rest again."""
        self.s_dot = self.s_ddot = 0.0
        self.boost_n = self.resistance_ff_n = self._resistance_filtered = 0.0
        self.held = self.retrying = False
        self._hold_since = self._held_at = None
        self._t = t
        return 0.0, 0.0

    def update(self, t: float, s: float, v1: float, resistance_n: float,
               push_excess_n: float = 0.0) -> tuple[float, float]:
        """One tick at sim time t [s]: s [m] (the projection, never decreasing), the estimated
        forward speed v1 [m/s] (the breakaway test; the hold's progress test uses s), the
        estimated external force resisting the push along the cart's heading (minus the EKF's
        d) [N], and the measured push along the heading minus the planned one (without the
        boost; the cart pusher takes the larger of the plan and the plan for a resting cart at
        the nominal rate, :func:`~.cart_pusher.rest_push_n`) [N]: at least
        ``breakaway_margin_n`` means the cart was pushed beyond the ceiling (an impact's push,
        before the boost got there). Returns (s_dot, s_ddot);
        :attr:`boost_n` is the breakaway boost of this tick."""
        p = self.params
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        if self.retrying and s - self._retry_s0 >= p.retry_free_m:
            self.retrying = False               # the cart advances: it was freed
        running = self.retrying or self.s_dot >= 0.2 * p.nominal_rate_mps
        at_rest = abs(v1) < p.hold_speed_mps     # not a cart rebounding from an obstacle
        ramp = (running and at_rest and resistance_n > p.breakaway_force_n
                and not self.held)
        self.boost_n = breakaway_boost(self.boost_n, dt, ramp, p.breakaway_margin_n,
                                       p.breakaway_ramp_nps)
        at_ceiling = (self.boost_n >= p.breakaway_margin_n
                      or push_excess_n >= p.breakaway_margin_n)
        # an episode starts at the ceiling and goes on while the push is resisted
        pushed = (resistance_n > p.hold_force_n and running
                  and (at_ceiling or self._hold_since is not None))
        if not self.held:
            if pushed and self._hold_since is None:
                self._hold_since, self._hold_s0 = t, s
            if not pushed:
                self._hold_since = None
            elif t - self._hold_since >= p.hold_time_s:
                if s - self._hold_s0 < p.hold_speed_mps * (t - self._hold_since):
                    self.held, self._held_at = True, t
                    self.boost_n = 0.0      # blocked: the desired force goes to zero
                else:                       # it advances: a hard push, not a hold
                    self._hold_since, self._hold_s0 = t, s
        elif t - self._held_at >= p.retry_after_s:
            self.held, self._hold_since = False, None
            self.retrying, self._retry_s0 = True, s
        moving = running and not self.held and v1 >= p.hold_speed_mps
        self._resistance_filtered, self.resistance_ff_n = resistance_feedforward(
            self._resistance_filtered, dt, resistance_n, moving, self._hold_since is not None,
            p.breakaway_margin_n - self.boost_n, p.hold_force_n, p.resistance_time_s)
        if self.held:                           # blocked: the desired force goes to zero
            self._resistance_filtered = self.resistance_ff_n = 0.0
        remaining = max(self.s_end - s, 0.0)
        rate = min(p.retry_rate_mps, p.nominal_rate_mps) if self.retrying else p.nominal_rate_mps
        target = 0.0 if self.held else min(rate, math.sqrt(2.0 * p.accel_mps2 * remaining))
        if target > self.s_dot:
            new = min(target, self.s_dot + p.accel_mps2 * dt)
        else:
            rate = p.stop_decel_mps2 if self.held else p.accel_mps2
            new = max(target, self.s_dot - max(rate, p.accel_mps2) * dt)
        self.s_ddot = (new - self.s_dot) / dt if dt > 0.0 else 0.0
        self.s_dot = new
        return self.s_dot, self.s_ddot
