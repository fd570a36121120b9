#!/usr/bin/env python3
"""Regenerate the README's parameter tables from the nodes' parameter dataclasses.

Each table sits between ``<!-- params:NODE -->`` and ``<!-- /params:NODE -->``. Run after changing
a parameter: ``python scripts/gen_readme_params.py``; ``--check`` exits 1 when the README is stale
(tests/test_readme.py runs that).
"""
from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in (ROOT / 'src').iterdir():
    sys.path.insert(0, str(pkg))

NODES = {
    'sim_bridge': ('mm_sim_bridge.params', 'SimBridgeParams'),
    'platform_controller': ('mm_platform_ctrl.params', 'PlatformControllerParams'),
    'arm_controller': ('mm_arm_ctrl.params', 'ArmControllerParams'),
    'coordinator': ('mm_coordinator.params', 'CoordinatorParams'),
    'cart_pusher': ('mm_cart_pushing.params', 'CartPusherParams'),
}


def _default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    return f.default_factory()  # type: ignore[misc]


def _fmt(v) -> str:
    if isinstance(v, tuple):
        v = list(v)
    if isinstance(v, float):
        return f'{v:g}'
    s = str(v)
    return s if len(s) <= 60 else s[:57] + '...'


def table(node: str) -> str:
    import importlib
    mod, cls = NODES[node]
    params = getattr(importlib.import_module(mod), cls)
    rows = ['| parameter | default | meaning [unit] |', '|---|---|---|']
    for f in dataclasses.fields(params):
        desc = (f.metadata or {}).get('description', '').replace('|', '\\|').replace('\n', ' ')
        ro = ' (read-only)' if (f.metadata or {}).get('read_only') else ''
        rows.append(f'| `{f.name}` | `{_fmt(_default(f))}` | {desc}{ro} |')
    return '\n'.join(rows)


def render(text: str) -> str:
    for node in NODES:
        pat = re.compile(rf'(<!-- params:{node} -->\n).*?(<!-- /params:{node} -->)', re.S)
        if not pat.search(text):
            raise SystemExit(f'README has no <!-- params:{node} --> block')
        text = pat.sub(lambda m: m.group(1) + table(node) + '\n' + m.group(2), text)
    return text


def main() -> int:
    readme = ROOT / 'README.md'
    old = readme.read_text()
    new = render(old)
    if '--check' in sys.argv:
        if new != old:
            print('README.md parameter tables are stale: run python scripts/gen_readme_params.py')
            return 1
        return 0
    readme.write_text(new)
    return 0


if __name__ == '__main__':
    sys.exit(main())
