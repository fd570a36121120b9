"""Scenario definitions: loading, validation, merging of parameters, ``--set`` and templating.

ROS-free. A scenario file ``config/scenarios/<name>.yaml`` (format in docs/architecture.md) is
resolved into a :class:`ResolvedRun`: every node's parameters, merged in this order (later wins)

1. ``config/<node>.yaml`` (``<node>: ros__parameters: ...``), the node's defaults;
2. the scenario's ``parameters[<node>]``;
3. the chosen variant's ``variants[<variant>][<node>]``;
4. ``--set <node>.<param>=<value>`` from the command line;

then ``${setting}`` references are replaced by the scenario settings (after ``--set
<setting>=<value>``), and the scenario's ``target_period_steps`` (after ``--set
target_period_steps=N``) gives the three node parameters of the lockstep target period
(:mod:`.lockstep_target`; a ``--set`` of one of them wins, and a run whose three disagree is
refused). The config directory is ``$MM_CONFIG_DIR``, else the repository's ``config/``.

A replay scenario's ``parameters_from_source: [node, ...]`` replaces step 1 for those nodes by the
parameters they ran with in the recorded run its setting ``source`` names
(:mod:`.source_run`), and refuses a duration longer than the source's.
"""
from __future__ import annotations

import copy
import json
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from . import lockstep_target, source_run
from .errors import ScenarioError
from .graph import declared_defaults, declared_parameters, node_specs

#: Keys a scenario file may have.
SCENARIO_KEYS = {
    'name', 'figure', 'description', 'duration_s', 'ci_duration_s', 'nodes', 'default_variant',
    'compare_variants', 'settings', 'variants', 'parameters', 'evaluate', 'events', 'seed',
    'custom_nodes', 'smoke', 'wall_timeout_s', 'stall_timeout_s', 'cpu_affinity',
    'thread_priority', lockstep_target.KEY, 'baseline_variant', source_run.KEY, 'faults',
}
#: ``cpu_affinity`` / ``thread_priority`` names besides the scenario's nodes: the composition
#: process of --compose, the recorder and the mm-scenario process itself.
AFFINITY_PROCESSES = ('compose', 'recorder', 'runner')
#: Top-level run settings reachable with ``--set name=value`` besides the scenario's settings.
RUN_KEYS = ('duration_s', 'seed', 'wall_timeout_s', 'stall_timeout_s',
            lockstep_target.KEY)

_REF = re.compile(r'\$\{([A-Za-z_][A-Za-z0-9_]*)\}')


def config_dir() -> Path:
    """``$MM_CONFIG_DIR``, else the ``config/`` directory of the repository this file lives in."""
    env = os.environ.get('MM_CONFIG_DIR')
    if env:
        return Path(env)
    for parent in Path(__file__).resolve().parents:
        if (parent / 'config' / 'scenarios').is_dir():
            return parent / 'config'
    return Path.cwd() / 'config'


def scenario_names(cfg: Path | None = None) -> list[str]:
    """Names of all scenarios in ``<cfg>/scenarios``, sorted."""
    d = (cfg or config_dir()) / 'scenarios'
    return sorted(p.stem for p in d.glob('*.yaml'))


def load_scenario(name: str, cfg: Path | None = None) -> dict:
    """Read and validate one scenario file.

    Raises:
        ScenarioError: unknown name (lists the existing ones) or an invalid file.
    """
    cfg = cfg or config_dir()
    path = cfg / 'scenarios' / f'{name}.yaml'
    if not path.is_file():
        names = scenario_names(cfg)
        raise ScenarioError(f'no scenario {name!r} in {cfg / "scenarios"}; '
                            f'available: {", ".join(names) or "(none)"}')
    try:
        sc = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path}: not valid YAML: {exc}') from exc
    validate_scenario(sc, str(path))
    sc.setdefault('name', name)
    return sc


def validate_scenario(sc: Any, where: str = 'scenario') -> None:
    """Structural checks of a scenario dict; raises :class:`ScenarioError` naming the problem."""
    if not isinstance(sc, dict):
        raise ScenarioError(f'{where}: a scenario is a mapping, got {type(sc).__name__}')
    unknown = set(sc) - SCENARIO_KEYS
    if unknown:
        raise ScenarioError(f'{where}: unknown keys {sorted(unknown)}; valid keys: '
                            f'{", ".join(sorted(SCENARIO_KEYS))}')
    for key in ('duration_s', 'nodes'):
        if key not in sc:
            raise ScenarioError(f'{where}: missing required key {key!r}')
    if not isinstance(sc['nodes'], list) or not sc['nodes']:
        raise ScenarioError(f'{where}: "nodes" must be a non-empty list')
    specs = node_specs(sc)
    _positive(sc['duration_s'], f'{where}: duration_s')
    if 'ci_duration_s' in sc:
        _positive(sc['ci_duration_s'], f'{where}: ci_duration_s')
    for key in ('settings', 'variants', 'parameters'):
        if not isinstance(sc.get(key) or {}, dict):
            raise ScenarioError(f'{where}: {key!r} must be a mapping')
    variants = sc.get('variants') or {}
    for vname, v in variants.items():
        for node in (v or {}):
            if node not in specs:
                raise ScenarioError(f'{where}: variant {vname!r} sets node {node!r}, not in nodes '
                                    f'{list(specs)}')
    for node in (sc.get('parameters') or {}):
        if node not in specs:
            raise ScenarioError(f'{where}: parameters for {node!r}, not in nodes {list(specs)}')
    _check_variant_keys(sc, variants, where)
    _check_source_key(sc, specs, where)
    if lockstep_target.KEY in sc:
        lockstep_target.period_steps(sc[lockstep_target.KEY], f'{where}: {lockstep_target.KEY}')
    for kind in PROCESS_SETTINGS.values():
        m = sc.get(kind.key)
        if m is not None:
            if not isinstance(m, dict):
                raise ScenarioError(f'{where}: {kind.key} must be a mapping process -> '
                                    f'{kind.value_help}')
            kind.check_map(m, list(specs), f'{where}: {kind.key}')
    ev = sc.get('evaluate')
    if ev is not None and (not isinstance(ev, str) or ev.count(':') != 1):
        raise ScenarioError(f'{where}: evaluate must be "module:function", got {ev!r}')
    for i, e in enumerate(sc.get('events') or []):
        parse_event(e, f'{where}: events[{i}]')
    from .faults import parse_faults
    parse_faults(sc.get('faults'), f'{where}: faults', tuple(specs))


def _check_variant_keys(sc: dict, variants: dict, where: str) -> None:
    """``default_variant`` and ``compare_variants`` name variants; ``baseline_variant`` is one
    of the compared ones."""
    dv = sc.get('default_variant')
    if dv is not None and dv not in variants:
        raise ScenarioError(f'{where}: default_variant {dv!r} is not among variants '
                            f'{sorted(variants)}')
    for v in sc.get('compare_variants') or []:
        if v not in variants:
            raise ScenarioError(f'{where}: compare_variants lists {v!r}; variants: '
                                f'{sorted(variants)}')
    base = sc.get('baseline_variant')
    compared = sc.get('compare_variants') or list(variants)
    if base is not None and base not in compared:
        raise ScenarioError(f'{where}: baseline_variant {base!r} is not among the compared '
                            f'variants {compared}')


def _check_source_key(sc: dict, specs: dict, where: str) -> None:
    """``parameters_from_source`` lists nodes of the scenario, and the scenario has the setting
    ``source`` that names the recorded run."""
    nodes = sc.get(source_run.KEY)
    if nodes is None:
        return
    if not isinstance(nodes, list) or not nodes:
        raise ScenarioError(f'{where}: {source_run.KEY} must be a non-empty list of nodes')
    unknown = [n for n in nodes if n not in specs]
    if unknown:
        raise ScenarioError(f'{where}: {source_run.KEY} names {unknown}, not in nodes '
                            f'{list(specs)}')
    if source_run.SOURCE_SETTING not in (sc.get('settings') or {}):
        raise ScenarioError(f'{where}: {source_run.KEY} needs the setting '
                            f'{source_run.SOURCE_SETTING!r} (the recorded run)')


@dataclass(frozen=True)
class ProcessSetting:
    """A per-process setting the runner hands each child in an environment variable
    (:mod:`.runner`): the scenario key, the CLI flag, how a value is parsed and checked against
    this machine."""

    key: str               # scenario key and run-record field, e.g. 'cpu_affinity'
    flag: str              # e.g. '--cpu-affinity'
    label: str             # e.g. 'cpu affinity' (messages)
    value_help: str        # what a value looks like (messages)
    example: str           # NAME=VALUE examples for the flag's error message
    parse: Callable[[Any, str], Any]          # (value, where) -> parsed, raises InvalidParameter
    check_machine: Callable[[dict], None]     # {name: parsed} -> raises InvalidParameter

    def check_map(self, mapping: dict, nodes: list[str], where: str) -> dict:
        """Process names and values of a mapping (scenario key or the flag's items) ->
        ``{name: parsed}``; does not look at this machine.

        Raises:
            ScenarioError: a name that is neither a node of the scenario nor compose, recorder
                or runner (lists the valid ones), or a value :attr:`parse` refuses.
        """
        from mm_common.errors import InvalidParameter
        valid = list(nodes) + list(AFFINITY_PROCESSES)
        out = {}
        for name, value in mapping.items():
            if name not in valid:
                raise ScenarioError(f'{where}: no process {name!r}; valid names: '
                                    f'{", ".join(valid)}')
            try:
                out[name] = self.parse(value, f'{where} {name}')
            except InvalidParameter as exc:
                raise ScenarioError(str(exc)) from exc
        return out

    def parse_args(self, items: list[str] | None) -> dict[str, str]:
        """``["sim_bridge=0", ...]`` (the flag's items) -> ``{"sim_bridge": "0", ...}`` (later
        items win; names and values are checked by :meth:`resolve`).

        Raises:
            ScenarioError: an item without ``=`` or with an empty name or value.
        """
        out = {}
        for item in items or []:
            name, sep, value = item.partition('=')
            if not sep or not name.strip() or not value.strip():
                raise ScenarioError(f'{self.flag} expects NAME=VALUE (e.g. {self.example}), '
                                    f'got {item!r}')
            out[name.strip()] = value.strip()
        return out

    def resolve(self, nodes: list[str] | tuple[str, ...], compose: bool,
                scenario_map: dict | None = None, overrides: dict | None = None,
                ) -> tuple[dict, list[str]]:
        """The setting of each process of one run: the scenario's (or a recorded run's)
        entries, each overridden by the flag's.

        With ``compose``, entries for single nodes (they run inside the ``compose`` process)
        are dropped with a note; without it, a ``compose`` entry is dropped with a note.

        Returns:
            ``({name: parsed} of the processes to set, notes to print)``.

        Raises:
            ScenarioError: unknown names, bad values, values this machine does not allow.
        """
        from mm_common.errors import InvalidParameter
        merged = dict(self.check_map(dict(scenario_map or {}), list(nodes), self.key))
        merged.update(self.check_map(dict(overrides or {}), list(nodes), self.flag))
        if not merged:
            return {}, []
        try:
            self.check_machine(merged)
        except InvalidParameter as exc:
            raise ScenarioError(str(exc)) from exc
        notes = []
        if compose:
            dropped = [n for n in merged if n in nodes]
            if dropped:
                notes.append(f'--compose: {self.label} of {", ".join(dropped)} ignored (those '
                             f'nodes run in the compose process; set it with compose=VALUE)')
        else:
            dropped = [n for n in merged if n == 'compose']
            if dropped:
                notes.append(f'{self.label} of compose ignored (no --compose)')
        return {n: c for n, c in merged.items() if n not in dropped}, notes


def _check_cpus_allowed(merged: dict, allowed: frozenset[int] | None = None) -> None:
    from mm_common.cpu_affinity import allowed_cpus, check_allowed
    allowed = allowed if allowed is not None else allowed_cpus()
    for name, cpus in merged.items():
        check_allowed(cpus, f'cpu affinity of {name}', allowed)


def _check_priorities_permitted(merged: dict) -> None:
    from mm_common.thread_priority import check_permitted
    for name, prio in merged.items():
        check_permitted(prio, f'thread priority of {name}')


def _cpu_setting() -> ProcessSetting:
    from mm_common.cpu_affinity import cpu_set
    return ProcessSetting('cpu_affinity', '--cpu-affinity', 'cpu affinity',
                          'CPUs ("0-1,3", 2 or [0, 1])', 'sim_bridge=0 or recorder=1-3',
                          cpu_set, _check_cpus_allowed)


def _priority_setting() -> ProcessSetting:
    from mm_common.thread_priority import parse_priority
    return ProcessSetting('thread_priority', '--thread-priority', 'thread priority',
                          'SCHED_FIFO priority (1-99, 0: none)', 'sim_bridge=20',
                          parse_priority, _check_priorities_permitted)


#: The per-process settings, by scenario key.
PROCESS_SETTINGS: dict[str, ProcessSetting] = {
    'cpu_affinity': _cpu_setting(), 'thread_priority': _priority_setting()}


def parse_cpu_affinity_args(items: list[str] | None) -> dict[str, str]:
    """``--cpu-affinity`` items -> ``{name: CPUS}`` (:meth:`ProcessSetting.parse_args`)."""
    return PROCESS_SETTINGS['cpu_affinity'].parse_args(items)


def resolve_cpu_affinity(nodes: list[str] | tuple[str, ...], compose: bool,
                         scenario_map: dict | None = None, overrides: dict | None = None,
                         allowed: frozenset[int] | None = None,
                         ) -> tuple[dict[str, frozenset], list[str]]:
    """The CPU affinity of each process of one run (:meth:`ProcessSetting.resolve` of
    ``cpu_affinity``); ``allowed``: the CPUs this machine allows (default:
    ``os.sched_getaffinity(0)``)."""
    kind = PROCESS_SETTINGS['cpu_affinity']
    if allowed is not None:
        kind = replace(kind, check_machine=lambda m: _check_cpus_allowed(m, allowed))
    return kind.resolve(nodes, compose, scenario_map, overrides)


def _positive(v: Any, what: str) -> None:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
        raise ScenarioError(f'{what} must be a positive number, got {v!r}')


@dataclass(frozen=True)
class TimedEvent:
    """A message the runner publishes once sim time passes ``t_s`` (optionally repeated).

    Attributes:
        t_s: sim time of the first publication [s].
        topic: topic name.
        msg_type: ``pkg/msg/Type``.
        data: field values (nested mappings for nested messages).
        rate_hz: repeat at this sim-time rate until ``until_s`` (0: once).
        until_s: last sim time of a repeated event [s].
        latched: publish transient-local (for /estop).
    """

    t_s: float
    topic: str
    msg_type: str
    data: dict = field(default_factory=dict)
    rate_hz: float = 0.0
    until_s: float = float('inf')
    latched: bool = False


def parse_event(e: Any, where: str = 'event') -> TimedEvent:
    """Validate one ``events`` entry ``{t, topic, type, data, [rate_hz, until, latched]}``."""
    if not isinstance(e, dict):
        raise ScenarioError(f'{where}: an event is a mapping {{t, topic, type, data}}')
    allowed = {'t', 'topic', 'type', 'data', 'rate_hz', 'until', 'latched'}
    if set(e) - allowed:
        raise ScenarioError(f'{where}: unknown keys {sorted(set(e) - allowed)}; valid: '
                            f'{sorted(allowed)}')
    for k in ('t', 'topic', 'type'):
        if k not in e:
            raise ScenarioError(f'{where}: missing {k!r}')
    if not isinstance(e['t'], (int, float)) or e['t'] < 0:
        raise ScenarioError(f'{where}: t must be a sim time >= 0 [s], got {e["t"]!r}')
    if not re.fullmatch(r'[A-Za-z0-9_]+/msg/[A-Za-z0-9_]+', str(e['type'])):
        raise ScenarioError(f'{where}: type must look like "std_msgs/msg/Bool", got {e["type"]!r}')
    if not str(e['topic']).startswith('/'):
        raise ScenarioError(f'{where}: topic must be absolute, got {e["topic"]!r}')
    return TimedEvent(float(e['t']), str(e['topic']), str(e['type']), dict(e.get('data') or {}),
                      float(e.get('rate_hz', 0.0)), float(e.get('until', float('inf'))),
                      bool(e.get('latched', False)))


def parse_set(items: list[str] | None) -> list[tuple[str, Any]]:
    """``["a.b=1", "x=[1, 2]"]`` -> ``[("a.b", 1), ("x", [1, 2])]``; values parsed as YAML.

    Raises:
        ScenarioError: an item has no ``=`` or an empty key.
    """
    out = []
    for item in items or []:
        key, sep, raw = item.partition('=')
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f'--set expects key=value, got {item!r}')
        try:
            value = yaml.safe_load(raw) if raw.strip() else ''
        except yaml.YAMLError as exc:
            raise ScenarioError(f'--set {key}: value {raw!r} is not valid YAML: {exc}') from exc
        out.append((key, value))
    return out


def node_defaults(node: str, cfg: Path | None = None) -> dict | None:
    """``config/<node>.yaml``'s ``<node>.ros__parameters`` (None when the file does not exist)."""
    path = (cfg or config_dir()) / f'{node}.yaml'
    if not path.is_file():
        return None
    doc = yaml.safe_load(path.read_text()) or {}
    section = doc.get(node) or doc.get(f'/{node}') or doc.get('/**') or {}
    return dict(section.get('ros__parameters') or {})


def substitute(value: Any, settings: dict, where: str = '') -> Any:
    """Replace ``${name}`` by ``settings[name]`` in ``value`` (recursively in lists and dicts).

    A string that is exactly one reference takes the setting's value and type; references inside
    longer strings are formatted in.

    Raises:
        ScenarioError: a reference names no setting (lists the settings).
    """
    if isinstance(value, dict):
        return {k: substitute(v, settings, f'{where}.{k}' if where else str(k))
                for k, v in value.items()}
    if isinstance(value, list):
        return [substitute(v, settings, f'{where}[{i}]') for i, v in enumerate(value)]
    if not isinstance(value, str) or '${' not in value:
        return value

    def lookup(name: str) -> Any:
        if name not in settings:
            raise ScenarioError(f'{where or "value"}: ${{{name}}} names no setting; settings: '
                                f'{", ".join(sorted(settings)) or "(none)"}')
        return settings[name]

    m = _REF.fullmatch(value)
    if m:
        return lookup(m.group(1))
    return _REF.sub(lambda mm: str(lookup(mm.group(1))), value)


@dataclass(frozen=True)
class ResolvedRun:
    """Everything one run needs, fully resolved (what the MCAP's ``mm_run`` record stores)."""

    scenario: str
    variant: str | None
    duration_s: float
    seed: int
    settings: dict
    params: dict            # {node: {param: value}} as written to the parameter files
    nodes: tuple[str, ...]
    events: tuple[TimedEvent, ...]
    evaluate: str | None
    smoke: bool
    wall_timeout_s: float
    definition: dict        # the scenario file as loaded
    stall_timeout_s: float = 30.0   # wall [s] without a new /clock before the run fails
    faults: tuple = ()              # mm_bringup.faults.Fault entries of the ``faults:`` block

    def to_json(self) -> dict:
        return {'scenario': self.scenario, 'variant': self.variant,
                'duration_s': self.duration_s, 'seed': self.seed, 'settings': self.settings,
                'params': self.params, 'nodes': list(self.nodes), 'evaluate': self.evaluate,
                'events': [e.__dict__ for e in self.events], 'smoke': self.smoke,
                'wall_timeout_s': self.wall_timeout_s, 'stall_timeout_s': self.stall_timeout_s,
                'faults': [dict(f.__dict__, malformed=list(f.malformed)) for f in self.faults],
                'definition': self.definition}


def resolve(sc: dict, variant: str | None = None, sets: list[tuple[str, Any]] | None = None,
            duration_s: float | None = None, seed: int | None = None,
            cfg: Path | None = None, strict_params: bool = True) -> ResolvedRun:
    """Merge defaults, scenario, variant and ``--set`` into one :class:`ResolvedRun`.

    Args:
        sc: a validated scenario (:func:`load_scenario`).
        variant: variant name (default: the scenario's ``default_variant``).
        sets: parsed ``--set`` items (:func:`parse_set`).
        duration_s: overrides the scenario's duration [sim s].
        seed: random seed given to the bridge (default: the scenario's ``seed``, else 0).
        strict_params: reject a parameter the node does not declare (its parameter dataclass,
            or for ``--set`` also its defaults file), when that is known.

    Raises:
        ScenarioError: unknown variant, node, parameter or setting (the message lists valid
            ones), nodes that disagree on the lockstep target period
            (:func:`mm_bringup.lockstep_target.check_agreement`), or for a replay scenario a
            source run that is missing, lacks one of its ``parameters_from_source`` nodes, or
            is shorter than the duration.
    """
    sc = copy.deepcopy(sc)
    specs = node_specs(sc)
    variant = _chosen_variant(sc, variant)
    settings = dict(sc.get('settings') or {})
    source = _source(sc, settings, sets or [])
    run_values = {'duration_s': float(sc['duration_s']), 'seed': int(sc.get('seed', 0)),
                  'wall_timeout_s': float(sc.get('wall_timeout_s', 0.0)),
                  'stall_timeout_s': float(sc.get('stall_timeout_s', 30.0)),
                  lockstep_target.KEY: sc.get(lockstep_target.KEY)}
    defaults = {n: node_defaults(n, cfg) for n in specs}
    if source is not None:
        defaults.update({n: source.node_params(n) for n in sc[source_run.KEY]})
    params = _merged_params(sc, specs, defaults, variant)
    explicit = _apply_sets(sc, sets or [], specs, defaults, params, settings, run_values,
                           strict_params)
    if duration_s is not None:
        run_values['duration_s'] = duration_s
    if seed is not None:
        run_values['seed'] = seed
    _positive(run_values['duration_s'], 'duration_s')
    if source is not None:
        settings[source_run.SOURCE_SETTING] = str(source.path)
        _check_source_duration(sc['name'], float(run_values['duration_s']), source)
    settings = substitute(settings, settings, 'settings')   # settings may refer to each other
    params = {n: substitute(p, settings, n) for n, p in params.items()}
    if strict_params:
        _check_declared(sc['name'], specs, params)
    typed = {n: {**declared_defaults(spec), **(defaults[n] or {})} for n, spec in specs.items()}
    _lockstep_target(sc['name'], run_values[lockstep_target.KEY], params, typed, explicit)
    _runner_params(specs, params, run_values, explicit)
    params = {n: {k: ros_param_value(coerce_like(v, typed[n].get(k)), f'{n}.{k}')
                  for k, v in p.items()} for n, p in params.items()}
    from .faults import parse_faults
    events = tuple(parse_event(substitute(e, settings, f'events[{i}]'), f'events[{i}]')
                   for i, e in enumerate(sc.get('events') or []))
    duration = float(run_values['duration_s'])
    wall_timeout = float(run_values['wall_timeout_s']) or max(60.0, 30.0 * duration)
    return ResolvedRun(scenario=sc['name'], variant=variant, duration_s=duration,
                       seed=int(run_values['seed']), settings=settings, params=params,
                       nodes=tuple(specs), events=events, evaluate=sc.get('evaluate'),
                       smoke=bool(sc.get('smoke', False)), wall_timeout_s=wall_timeout,
                       definition=sc, stall_timeout_s=float(run_values['stall_timeout_s']),
                       faults=parse_faults(sc.get('faults'), 'faults', tuple(specs)))


def _source(sc: dict, settings: dict, sets: list[tuple[str, Any]]
            ) -> source_run.SourceRun | None:
    """The recorded run of a replay scenario (None for any other): the setting ``source``
    after ``--set source=...``."""
    if source_run.KEY not in sc:
        return None
    value = settings.get(source_run.SOURCE_SETTING)
    for key, v in sets:
        if key == source_run.SOURCE_SETTING:
            value = v
    return source_run.load_source_run('' if value is None else str(value))


def _check_source_duration(name: str, duration_s: float, source: source_run.SourceRun) -> None:
    """A replay cannot run longer than its recording: the bag time, hence /clock, stops at the
    source's last message."""
    if duration_s > source.duration_s + 1e-9:
        raise ScenarioError(f'{name}: duration {duration_s:g} s exceeds the source run\'s '
                            f'recorded {source.duration_s:g} s ({source.path}); give --duration '
                            f'{source.duration_s:g} or less')


def _chosen_variant(sc: dict, variant: str | None) -> str | None:
    variants = sc.get('variants') or {}
    if variant is None:
        variant = sc.get('default_variant')
    if variant is not None and variant not in variants:
        raise ScenarioError(f'scenario {sc["name"]!r} has no variant {variant!r}; variants: '
                            f'{", ".join(sorted(variants)) or "(none)"}')
    return variant


def _merged_params(sc: dict, specs: dict, defaults: dict, variant: str | None) -> dict:
    """``config/<node>.yaml`` < the scenario's ``parameters`` < the variant's."""
    params: dict[str, dict] = {n: dict(defaults[n] or {}) for n in specs}
    for n, p in (sc.get('parameters') or {}).items():
        params[n].update(p or {})
    if variant is not None:
        for n, p in ((sc.get('variants') or {})[variant] or {}).items():
            params[n].update(p or {})
    return params


def _apply_sets(sc: dict, sets: list[tuple[str, Any]], specs: dict, defaults: dict,
                params: dict, settings: dict, run_values: dict, strict: bool) -> set[str]:
    """Apply ``--set`` items to ``params``, ``settings`` or ``run_values`` (in place); return
    the ``node.param`` keys given."""
    explicit: set[str] = set()
    for key, value in sets:
        node, dot, pname = key.partition('.')
        if dot:
            if node not in specs:
                raise ScenarioError(f'--set {key}: no node {node!r} in this scenario; nodes: '
                                    f'{", ".join(specs)}')
            declared = declared_parameters(specs[node]) if strict else set()
            known = set(defaults[node] or {}) | set(params[node]) | declared | {'use_sim_time'}
            if strict and (defaults[node] is not None or declared) and pname not in known:
                raise ScenarioError(f'--set {key}: {node} has no parameter {pname!r}; '
                                    f'parameters: {", ".join(sorted(known))}')
            params[node][pname] = value
            explicit.add(key)
        elif key in run_values:
            run_values[key] = value
        elif key in settings:
            settings[key] = value
        else:
            raise ScenarioError(f'--set {key}: not a setting of {sc["name"]!r}; settings: '
                                f'{", ".join(sorted(settings)) or "(none)"}; run keys: '
                                f'{", ".join(RUN_KEYS)}; node parameters: <node>.<param>')
    return explicit


def _check_declared(name: str, specs: dict, params: dict) -> None:
    for n, p in params.items():
        declared = declared_parameters(specs[n])
        unknown = sorted(set(p) - declared - {'use_sim_time'}) if declared else []
        if unknown:
            raise ScenarioError(
                f'{name}: {n} declares no parameter {", ".join(unknown)} (from '
                f'config/{n}.yaml, the scenario or its variant); parameters: '
                f'{", ".join(sorted(declared))}')


def _lockstep_target(name: str, steps: Any, params: dict, typed: dict,
                     explicit: set[str]) -> None:
    """The scenario's ``target_period_steps`` (when set) written into the three node
    parameters it gives, then their agreement checked (:mod:`.lockstep_target`)."""
    if steps is not None:
        lockstep_target.derive(lockstep_target.period_steps(steps), params, typed, explicit)
    lockstep_target.check_agreement(params, typed, name)


def _runner_params(specs: dict, params: dict, run_values: dict, explicit: set[str]) -> None:
    """What the runner sets itself: ``use_sim_time``; the clock source's ``autostart``,
    ``seed`` and ``max_sim_time_s`` (unless given with ``--set``), each only where the node
    declares it or declares nothing the registry knows (a custom node); the bag player has none
    of them (it starts paused, the runner resumes it)."""
    for n, spec in specs.items():
        params[n]['use_sim_time'] = bool(spec.use_sim_time)
        if not spec.clock_source:
            continue
        declared = declared_parameters(spec)
        if not declared or 'autostart' in declared:
            params[n]['autostart'] = False
        if f'{n}.seed' not in explicit and (not declared or 'seed' in declared):
            params[n]['seed'] = int(run_values['seed'])
        if f'{n}.max_sim_time_s' not in explicit and (
                'max_sim_time_s' in params[n] or
                'max_sim_time_s' in declared_parameters(spec)):
            # the bridge stops stepping exactly at the duration, the runner then tears down
            params[n]['max_sim_time_s'] = float(run_values['duration_s'])


def variant_keys(definition: dict) -> set[tuple[str, str]]:
    """``(node, param)`` of every parameter some variant of the scenario sets."""
    return {(n, k) for v in (definition.get('variants') or {}).values()
            for n, p in (v or {}).items() for k in (p or {})}


def differences(base: ResolvedRun, run: ResolvedRun) -> list[str]:
    """What differs between two resolved runs besides what their variants set: empty when
    they are the same scenario with the same settings, duration, seed, events and parameters
    (what a comparison of their results needs)."""
    out = [f'{f}: {getattr(base, f)!r} vs {getattr(run, f)!r}'
           for f in ('scenario', 'duration_s', 'seed', 'nodes', 'events')
           if getattr(base, f) != getattr(run, f)]
    out += _mapping_differences('settings', base.settings, run.settings, set())
    skip = variant_keys(base.definition) | variant_keys(run.definition)
    for n in sorted(set(base.params) | set(run.params)):
        out += _mapping_differences(n, base.params.get(n, {}), run.params.get(n, {}),
                                    {k for m, k in skip if m == n})
    return out


def _mapping_differences(name: str, a: dict, b: dict, skip: set[str]) -> list[str]:
    return [f'{name}.{k}: {a.get(k)!r} vs {b.get(k)!r}' for k in sorted(set(a) | set(b))
            if k not in skip and a.get(k) != b.get(k)]


def coerce_like(value: Any, default: Any) -> Any:
    """``value`` with ints turned into floats where the node's default is a float (or a list
    of floats): ROS refuses an INTEGER for a DOUBLE parameter (``--set x.gain=20``)."""
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(default, (list, tuple)) and default and isinstance(default[0], float) and \
            isinstance(value, (list, tuple)):
        return [float(x) if isinstance(x, int) and not isinstance(x, bool) else x
                for x in value]
    return value


def ros_param_value(v: Any, where: str) -> Any:
    """A value a ROS 2 parameter file can hold.

    Lists of mappings (e.g. the bridge's ``events``) become YAML strings, the form the nodes
    parse; lists must be homogeneous (ints mixed with floats become floats).

    Raises:
        ScenarioError: a value no ROS parameter type can carry.
    """
    if isinstance(v, (bool, int, float, str)):
        return v
    if v is None:
        raise ScenarioError(f'{where}: null is not a ROS parameter value')
    if isinstance(v, dict):
        return yaml.safe_dump(v, default_flow_style=True).strip()
    if isinstance(v, (list, tuple)):
        v = list(v)
        if not v:
            raise ScenarioError(f'{where}: an empty list has no ROS type; give at least one item')
        if any(isinstance(x, (dict, list)) for x in v):
            return yaml.safe_dump(v, default_flow_style=True).strip()
        kinds = {type(x) for x in v}
        if kinds <= {int, float} and float in kinds:
            return [float(x) for x in v]
        if len(kinds) != 1:
            raise ScenarioError(f'{where}: a ROS list parameter must be homogeneous, got {v!r}')
        return v
    raise ScenarioError(f'{where}: {type(v).__name__} is not a ROS parameter value')


def params_file_text(node: str, params: dict) -> str:
    """The ROS 2 parameter file for one node: ``<node>: ros__parameters: ...``."""
    return yaml.safe_dump({node: {'ros__parameters': params}}, sort_keys=True)


def run_record(run: ResolvedRun, extra: dict | None = None) -> dict[str, str]:
    """The MCAP metadata record ``mm_run``: JSON strings of everything needed to repeat a run."""
    rec = {'scenario': run.scenario, 'variant': json.dumps(run.variant),
           'seed': str(run.seed), 'duration_s': repr(run.duration_s),
           'settings': json.dumps(run.settings, sort_keys=True),
           'params': json.dumps(run.params, sort_keys=True),
           'resolved': json.dumps(run.to_json(), sort_keys=True, default=str)}
    for k, v in (extra or {}).items():
        rec[k] = v if isinstance(v, str) else json.dumps(v, default=str)
    return rec
