"""The node registry: which package, executable and class implements each node of a scenario.

A scenario's ``nodes`` list names entries of :data:`NODES`. A scenario may add its own nodes
(tests use this for fake publishers) under ``custom_nodes``:

```yaml
custom_nodes:
  fake_bridge: {command: [python3, /abs/path/fake_bridge_node.py], class: "mod:Class",
                clock_source: true}      # optional: start_service (default /sim_bridge/start)
```
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from .errors import ScenarioError


@dataclass(frozen=True)
class NodeSpec:
    """How to start one node.

    Attributes:
        name: node name (also the key of its parameter file section).
        package: ament package holding the executable.
        executable: console script installed to ``<prefix>/lib/<package>/<executable>``.
        node_class: ``module:Class`` for composition (``compose``).
        command: explicit argv prefix (custom nodes); overrides package/executable.
        clock_source: the node publishes /clock and waits for a call of ``start_service``.
        use_sim_time: the node runs on /clock (everything but the clock source).
        start_service: the clock source's std_srvs/Trigger service the runner calls once the
            graph is up (the bridge's ``/sim_bridge/start``, the bag player's
            ``/bag_player/resume``).
    """

    name: str
    package: str = ''
    executable: str = ''
    node_class: str = ''
    command: tuple[str, ...] = ()
    clock_source: bool = False
    use_sim_time: bool = True
    start_service: str = '/sim_bridge/start'


NODES: dict[str, NodeSpec] = {
    'sim_bridge': NodeSpec('sim_bridge', 'mm_sim_bridge', 'sim_bridge',
                           'mm_sim_bridge.sim_bridge_node:SimBridgeNode',
                           clock_source=True, use_sim_time=False),
    'platform_controller': NodeSpec(
        'platform_controller', 'mm_platform_ctrl', 'platform_controller',
        'mm_platform_ctrl.platform_controller_node:PlatformControllerNode'),
    'arm_controller': NodeSpec('arm_controller', 'mm_arm_ctrl', 'arm_controller',
                               'mm_arm_ctrl.arm_controller_node:ArmControllerNode'),
    'coordinator': NodeSpec('coordinator', 'mm_coordinator', 'coordinator',
                            'mm_coordinator.coordinator_node:CoordinatorNode'),
    'cart_pusher': NodeSpec('cart_pusher', 'mm_cart_pushing', 'cart_pusher',
                            'mm_cart_pushing.cart_pusher_node:CartPusherNode'),
    # plays a recording (its /clock from bag time); starts paused, the runner resumes it
    'bag_player': NodeSpec('bag_player', 'mm_bag', 'bag_player',
                           'mm_bag.bag_player_node:BagPlayerNode', clock_source=True,
                           use_sim_time=False, start_service='/bag_player/resume'),
}

#: The recorder runs in every scenario, always as its own process (never composed).
RECORDER = NodeSpec('recorder', 'mm_bringup', 'recorder', 'mm_bringup.recorder_node:RecorderNode',
                    use_sim_time=False)


def node_specs(scenario: dict) -> dict[str, NodeSpec]:
    """Registry entries for the scenario's nodes, including its ``custom_nodes``.

    Raises:
        ScenarioError: a node is unknown (the message lists the known ones).
    """
    custom = {}
    for name, d in (scenario.get('custom_nodes') or {}).items():
        if not isinstance(d, dict) or not d.get('command'):
            raise ScenarioError(f'custom node {name!r} needs a "command" list')
        custom[name] = NodeSpec(name, node_class=str(d.get('class', '')),
                                command=tuple(str(c) for c in d['command']),
                                clock_source=bool(d.get('clock_source', False)),
                                use_sim_time=bool(d.get('use_sim_time',
                                                        not d.get('clock_source', False))),
                                start_service=str(d.get('start_service',
                                                        NodeSpec.start_service)))
    known = {**NODES, **custom}
    out = {}
    for name in scenario.get('nodes', []):
        if name not in known:
            raise ScenarioError(f'unknown node {name!r}; known nodes: {", ".join(sorted(known))}')
        out[name] = known[name]
    return out


def executable_path(spec: NodeSpec) -> list[str]:
    """argv prefix that starts ``spec`` (what ``ros2 run <package> <executable>`` execs).

    Raises:
        ScenarioError: the executable is not installed (the workspace is not built or sourced).
    """
    if spec.command:
        return list(spec.command)
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if not prefix:
            continue
        p = Path(prefix) / 'lib' / spec.package / spec.executable
        if p.is_file() and os.access(p, os.X_OK):
            return [str(p)]
    try:
        from ament_index_python.packages import get_package_prefix
        p = Path(get_package_prefix(spec.package)) / 'lib' / spec.package / spec.executable
        if p.is_file():
            return [str(p)]
    except Exception:  # noqa: BLE001 - fall through to the clear error below
        pass
    found = shutil.which(spec.executable)
    if found:
        return [found]
    raise ScenarioError(
        f'executable {spec.package}/{spec.executable} not found on AMENT_PREFIX_PATH; '
        'build the workspace (make build) and source scripts/env.sh')


def declared_parameters(spec: NodeSpec) -> set[str]:
    """Parameter names the node declares, from the frozen dataclass(es) in ``<package>.params``
    (the one source of truth, docs/architecture.md); empty when the package has none (placeholders)."""
    return set(declared_defaults(spec))


def declared_defaults(spec: NodeSpec) -> dict:
    """``{name: default}`` of the fields of the dataclasses in ``<package>.params``."""
    import dataclasses
    import importlib
    if not spec.package:
        return {}
    try:
        mod = importlib.import_module(f'{spec.package}.params')
    except Exception:  # noqa: BLE001 - no params module (yet): nothing known
        return {}
    out: dict = {}
    for obj in vars(mod).values():
        if (isinstance(obj, type) and dataclasses.is_dataclass(obj)
                and obj.__module__ == mod.__name__):
            for f in dataclasses.fields(obj):
                if f.default is not dataclasses.MISSING:
                    out[f.name] = f.default
                elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
                    out[f.name] = f.default_factory()  # type: ignore[misc]
                else:
                    out[f.name] = None
    return out
