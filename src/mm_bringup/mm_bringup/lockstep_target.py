"""The lockstep target period: one scenario setting, three node parameters that must agree.

ROS-free. In lockstep the coordinator's /ee_target (in the cart scenarios the cart pusher's) is
a lockstep input of the bridge (``lockstep_inputs`` lists ``ee_target``), and three nodes
describe its one period:

* ``sim_bridge.ee_target_period_steps``: the bridge waits for a target every N physics steps;
* ``coordinator.publish_every_n`` (``cart_pusher.publish_every_n``): the target's publisher
  replies to the /joint_states whose step index round(stamp / ``joint_state_period_s``) is a
  multiple of n;
* ``arm_controller.lockstep_target_period_s``: each tick uses the newest target stamped before
  it, one due every P seconds.

A scenario sets the period once, as ``target_period_steps: N`` (bridge steps; ``--set
target_period_steps=N``), and :func:`derive` writes the three: N, N × ``timestep_s`` /
``joint_state_period_s`` and N × ``timestep_s``. A ``--set`` of one of the node parameters
still wins, and :func:`check_agreement` then refuses the run unless the three periods are equal.
In realtime mode (``sim_bridge.mode: realtime``) nothing waits: the arm controller and the
platform controller act on the newest target as it comes, so :func:`derive` gives both
``lockstep_target_period_s`` 0; the cart pusher takes the newest samples of its inputs
(``use_lockstep_inputs`` false); and the target's publisher reads /joint_states by polling at
the period (``joint_states_poll_period_s``) instead of being woken by each 1 kHz sample.
"""
from __future__ import annotations

from typing import Any

from .errors import ScenarioError

#: The scenario key (and ``--set`` run key) holding N.
KEY = 'target_period_steps'
BRIDGE, COORDINATOR, ARM = 'sim_bridge', 'coordinator', 'arm_controller'
CART, PLATFORM = 'cart_pusher', 'platform_controller'
#: The nodes that publish /ee_target at the period (each has ``publish_every_n`` and
#: ``joint_state_period_s``).
TARGET_SOURCES = (COORDINATOR, CART)
#: The derived period parameters, as ``node.param``, besides each target source's
#: ``publish_every_n``: the bridge's and the arm controller's.
BRIDGE_PERIOD = f'{BRIDGE}.ee_target_period_steps'
ARM_PERIOD = f'{ARM}.lockstep_target_period_s'
#: Realtime only: the target's publisher polls /joint_states at the target period instead of
#: waking on every sample (``joint_states_poll_period_s``).
POLL = 'joint_states_poll_period_s'
#: The bridge's physics step when the run has no bridge to say it [s].
DEFAULT_TIMESTEP_S = 0.001
_TOL_S = 1e-9


def _value(params: dict, defaults: dict, node: str, name: str) -> Any:
    return params.get(node, {}).get(name, defaults.get(node, {}).get(name))


def _timestep_s(params: dict, defaults: dict) -> float:
    return float(_value(params, defaults, BRIDGE, 'timestep_s') or DEFAULT_TIMESTEP_S)


def period_steps(value: Any, where: str = KEY) -> int:
    """``value`` as N (a positive integer).

    Raises:
        ScenarioError: anything else.
    """
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ScenarioError(f'{where} must be a positive integer (bridge steps of the '
                            f'/ee_target period), got {value!r}')
    return value


def derive(steps: int, params: dict[str, dict], defaults: dict[str, dict],
           explicit: set[str]) -> None:
    """Write the three node parameters of a period of ``steps`` bridge steps into ``params``
    (``{node: {param: value}}``, changed in place), for the nodes the run has, except those in
    ``explicit`` (``node.param`` given with ``--set``). ``defaults``: each node's declared and
    configured defaults (for ``timestep_s`` and ``joint_state_period_s``).

    Raises:
        ScenarioError: the run has none of the three nodes, or the period is not a whole
            number of the coordinator's /joint_states periods.
    """
    if not {BRIDGE, ARM, *TARGET_SOURCES} & set(params):
        raise ScenarioError(f'{KEY}: the run has none of {BRIDGE}, {COORDINATOR}, {CART}, '
                            f'{ARM}')
    dt = _timestep_s(params, defaults)
    realtime = _value(params, defaults, BRIDGE, 'mode') == 'realtime'
    values = {BRIDGE_PERIOD: steps, ARM_PERIOD: 0.0 if realtime else round(steps * dt, 12)}
    cart_lockstep = f'{CART}.use_lockstep_inputs'
    if realtime:
        values[f'{PLATFORM}.lockstep_target_period_s'] = 0.0
        values[cart_lockstep] = False
    for src in TARGET_SOURCES:
        if src not in params:
            continue
        js = float(_value(params, defaults, src, 'joint_state_period_s'))
        n = steps * dt / js
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ScenarioError(f'{KEY}={steps}: {steps} x {dt:g} s is not a whole number of '
                                f'the {src}\'s joint_state_period_s ({js:g} s)')
        values[f'{src}.publish_every_n'] = int(round(n))
        if realtime and not (src == CART and cart_lockstep in explicit
                             and params[CART].get('use_lockstep_inputs')):
            # nothing waits for the targets: poll the newest state at their rate
            values[f'{src}.{POLL}'] = round(steps * dt, 12)
    for key, v in values.items():
        node, _, name = key.partition('.')
        if node in params and key not in explicit:
            params[node][name] = v


def periods_s(params: dict[str, dict], defaults: dict[str, dict]) -> dict[str, float]:
    """``{node.param: the period it gives [s]}`` for the nodes the run has."""
    out = {}
    if BRIDGE in params:
        dt = _timestep_s(params, defaults)
        out[BRIDGE_PERIOD] = int(_value(params, defaults, BRIDGE, 'ee_target_period_steps')) * dt
    for src in TARGET_SOURCES:
        if src in params:
            js = float(_value(params, defaults, src, 'joint_state_period_s'))
            out[f'{src}.publish_every_n'] = int(_value(params, defaults, src,
                                                       'publish_every_n')) * js
    if ARM in params:
        out[ARM_PERIOD] = float(_value(params, defaults, ARM, 'lockstep_target_period_s'))
    return out


def in_use(params: dict[str, dict], defaults: dict[str, dict]) -> bool:
    """Whether the run paces targets: the bridge waits for /ee_target in lockstep, or the arm
    controller expects lockstep targets."""
    inputs = _value(params, defaults, BRIDGE, 'lockstep_inputs') or ()
    bridge = BRIDGE in params and 'ee_target' in inputs and \
        _value(params, defaults, BRIDGE, 'mode') != 'realtime'
    arm = ARM in params and float(_value(params, defaults, ARM,
                                         'lockstep_target_period_s') or 0.0) > 0.0
    return bridge or arm


def check_agreement(params: dict[str, dict], defaults: dict[str, dict],
                    where: str = 'run') -> None:
    """Refuse a run whose nodes disagree on the lockstep target period.

    Only a run that paces targets (:func:`in_use`) is checked; its bridge, coordinator and arm
    controller (those it has) must give the same period.

    Raises:
        ScenarioError: naming each parameter, its value and the period it gives.
    """
    if not in_use(params, defaults):
        return
    got = periods_s(params, defaults)
    if max(got.values()) - min(got.values()) <= _TOL_S:
        return
    listed = ', '.join(f'{k}={_value(params, defaults, *k.split("."))} ({v * 1e3:g} ms)'
                       for k, v in got.items())
    raise ScenarioError(f'{where}: the lockstep target period disagrees: {listed}; set it once '
                        f'with --set {KEY}=N (bridge steps) instead of the node parameters')
