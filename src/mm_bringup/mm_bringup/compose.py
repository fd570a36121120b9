"""The ``compose`` executable: several node classes in one process, on one EventsExecutor.

Usage::

    compose NAME=PARAMS_FILE [NAME=PARAMS_FILE ...]
    compose sim_bridge=run/params/sim_bridge.yaml platform_controller=run/params/platform_controller.yaml

``NAME`` is a node of the registry (:mod:`mm_bringup.graph`) or ``module:Class``; each node is
constructed as ``Class(cli_args=['--ros-args', '--params-file', PARAMS_FILE])`` (node classes
accept ``**kwargs`` for ``rclpy.node.Node``). In-process messages avoid the DDS round trip
(about 45 us instead of 220 us, docs/mm_bringup.md). Exit status 0 after SIGINT/SIGTERM, 2 when a node
refuses to start (its reason is printed), 1 on a bad command line.
"""
from __future__ import annotations

import importlib
import sys

from .errors import ScenarioError
from .graph import NODES


def load_class(ref: str):
    """``module:Class`` -> the class (raises :class:`ScenarioError` with the reason)."""
    mod, sep, cls = ref.partition(':')
    if not sep:
        raise ScenarioError(f'{ref!r} is not "module:Class"')
    try:
        return getattr(importlib.import_module(mod), cls)
    except (ImportError, AttributeError) as exc:
        raise ScenarioError(f'cannot load {ref}: {exc}') from exc


def parse_args(argv: list[str]) -> list[tuple[str, str, str]]:
    """``["name=file", ...]`` -> ``[(name, module:Class, file), ...]``."""
    out = []
    for item in argv:
        name, sep, path = item.partition('=')
        if not sep or not name:
            raise ScenarioError(f'expected NAME=PARAMS_FILE, got {item!r}')
        if name in NODES:
            ref = NODES[name].node_class
        elif ':' in name:
            ref, name = name, name.rpartition(':')[2]
        else:
            raise ScenarioError(f'unknown node {name!r}; known: {", ".join(sorted(NODES))} '
                             'or module:Class')
        out.append((name, ref, path))
    return out


def main(args=None) -> None:
    from mm_common.ros_env import apply_ros_env_defaults
    apply_ros_env_defaults()
    argv = list(sys.argv[1:] if args is None else args)
    ros_args = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    if not argv or argv[0] in ('-h', '--help'):
        print(__doc__)
        sys.exit(0 if argv else 1)
    try:
        specs = parse_args(argv)
        classes = [(name, load_class(ref), path) for name, ref, path in specs]
    except ScenarioError as exc:
        print(f'compose: {exc}', file=sys.stderr)
        sys.exit(1)

    from mm_common.ros.node_main import run_nodes

    factories = [(lambda cls=cls, path=path: cls(cli_args=['--ros-args', '--params-file', path]))
                 for _, cls, path in classes]
    sys.exit(run_nodes(factories, ros_args or None,
                       started_message='[compose] running '
                       f'{", ".join(n for n, _, _ in classes)} in one process'))
