"""``mm-scenario``: list and run the scenarios (the README's scenario table; usage in docs/mm_bringup.md).

    mm-scenario list
    mm-scenario run NAME --out DIR [--variant V|all] [--set key=value ...] [--duration S]
                    [--ci] [--compose] [--seed N] [--no-progress] [--cpu-affinity NAME=CPUS ...]
                    [--thread-priority NAME=PRIO ...]
    mm-scenario run --from DIR/run.mcap --out DIR2     # repeat a run from its recording
    mm-scenario paper [--out runs/paper] [--only NAME ...] [--compose] [--cpu-affinity ...]
                      [--thread-priority ...]

Exit status: 0 when the run completed and every check passed; 1 when a check failed or the run
failed (both are named on stderr); 2 on a usage or scenario error.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import BringupError, ScenarioError
from .scenario import (AFFINITY_PROCESSES, PROCESS_SETTINGS, ResolvedRun, config_dir,
                       differences, load_scenario, parse_event, parse_set, resolve,
                       scenario_names, validate_scenario)

if TYPE_CHECKING:
    from .evaluation.api import Baseline

_AFFINITY_HELP = ('pin process NAME (a node of the scenario, compose, recorder or runner) to '
                  'CPUS ("0", "0,1", "0-3"); repeatable; overrides the scenario\'s cpu_affinity')
_PRIORITY_HELP = ('run process NAME (as for --cpu-affinity) under SCHED_FIFO at PRIO (1-99; 0: '
                  'none); needs CAP_SYS_NICE or an rtprio limit; repeatable; overrides the '
                  'scenario\'s thread_priority')


def _add_process_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument('--cpu-affinity', action='append', default=[], metavar='NAME=CPUS',
                   help=_AFFINITY_HELP)
    p.add_argument('--thread-priority', action='append', default=[], metavar='NAME=PRIO',
                   help=_PRIORITY_HELP)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='mm-scenario', description=__doc__.split('\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest='cmd', required=True)
    sub.add_parser('list', help='list the scenarios')
    r = sub.add_parser('run', help='run one scenario')
    r.add_argument('name', nargs='?', help='scenario name (see "list")')
    r.add_argument('--out', required=True, type=Path, help='run directory')
    r.add_argument('--variant', help='variant name, or "all" for compare_variants')
    r.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='node.param=value or setting=value (YAML values); repeatable')
    r.add_argument('--duration', type=float, help='sim duration [s] (default: duration_s)')
    r.add_argument('--ci', action='store_true', help='use the scenario\'s ci_duration_s')
    r.add_argument('--compose', action='store_true',
                   help='all nodes in one process on one EventsExecutor')
    r.add_argument('--seed', type=int, help='random seed for the simulation')
    r.add_argument('--no-progress', action='store_true', help='no progress output')
    r.add_argument('--no-plots', action='store_true',
                   help='checks and metrics only, no plots/ (the tests\' runs)')
    r.add_argument('--from', dest='from_file', type=Path,
                   help='repeat the run recorded in this run.mcap (or run directory)')
    _add_process_flags(r)
    pp = sub.add_parser('paper', help='run every scenario for its full duration')
    pp.add_argument('--out', type=Path, default=Path('runs/paper'))
    pp.add_argument('--only', nargs='*', help='only these scenarios')
    pp.add_argument('--compose', action='store_true')
    pp.add_argument('--no-progress', action='store_true')
    _add_process_flags(pp)
    return p


def cmd_list() -> int:
    cfg = config_dir()
    names = scenario_names(cfg)
    if not names:
        print(f'no scenarios in {cfg / "scenarios"}')
        return 0
    for n in names:
        try:
            sc = load_scenario(n, cfg)
        except ScenarioError as exc:
            print(f'{n:24s} INVALID: {exc}')
            continue
        variants = ', '.join(sc.get('variants') or {}) or '-'
        print(f'{n:24s} {sc.get("figure", ""):14s} {float(sc["duration_s"]):6.1f} s  '
              f'nodes: {", ".join(sc["nodes"])}  variants: {variants}')
        if sc.get('description'):
            print(f'{"":24s} {sc["description"]}')
    return 0


def _run_record(path: Path) -> tuple[Path, dict]:
    from .mcap_recorder import read_metadata_record
    if path.is_dir():
        path = path / 'run.mcap'
    rec = read_metadata_record(path, 'mm_run')
    if rec is None or 'resolved' not in rec:
        raise ScenarioError(f'{path} has no "mm_run" metadata record; was it written by '
                            'mm-scenario?')
    return path, rec


def recorded_process_settings(path: Path) -> dict[str, dict]:
    """The ``cpu_affinity`` and ``thread_priority`` a recorded run applied, by key (``{}``:
    none, or a recording older than the key)."""
    _, rec = _run_record(path)
    return {k: dict(json.loads(rec.get(k) or '{}')) for k in PROCESS_SETTINGS}


def resolved_from_file(path: Path) -> ResolvedRun:
    """Rebuild a run from the ``mm_run`` metadata record of a recording."""
    from .scenario import ResolvedRun
    path, rec = _run_record(path)
    d = json.loads(rec['resolved'])
    validate_scenario(d['definition'], f'{path} (mm_run definition)')
    return ResolvedRun(scenario=d['scenario'], variant=d['variant'],
                       duration_s=float(d['duration_s']), seed=int(d['seed']),
                       settings=d['settings'], params=d['params'], nodes=tuple(d['nodes']),
                       events=tuple(parse_event({'t': e['t_s'], 'topic': e['topic'],
                                                 'type': e['msg_type'], 'data': e['data'],
                                                 'rate_hz': e['rate_hz'],
                                                 'until': float(e['until_s']),
                                                 'latched': e['latched']})
                                    for e in d['events']),
                       evaluate=d['evaluate'], smoke=bool(d['smoke']),
                       wall_timeout_s=float(d['wall_timeout_s']), definition=d['definition'],
                       stall_timeout_s=float(d.get('stall_timeout_s', 30.0)))


def run_one(run: ResolvedRun, out: Path, compose: bool, progress: bool,
            plan: dict | None = None, baseline: Baseline | None = None) -> dict:
    """Run, evaluate, write metrics.json; return the metrics. ``plan``: the
    :func:`_process_plan` (``{'cpu_affinity': {...}, 'thread_priority': {...}}``);
    ``baseline``: the run the evaluation compares against (:func:`run_variants`)."""
    from . import metrics, runner
    plan = plan or {}
    result = runner.run(run, out, compose=compose, progress=progress,
                        cpu_affinity=plan.get('cpu_affinity'),
                        thread_priority=plan.get('thread_priority'))
    m = metrics.write_metrics(run, result, baseline, plots=_DRAW_PLOTS)
    _report(m, out)
    return m


def _report(m: dict, out: Path) -> None:
    tag = f'{m["scenario"]}' + (f' [{m["variant"]}]' if m.get('variant') else '')
    print(f'[mm-scenario] {tag}: sim {m["sim_time_s"]:.2f} s, wall {m["wall_time_s"]:.1f} s, '
          f'RTF {m["real_time_factor"]}, deadline misses {m["deadline_misses"]}')
    for name, c in m['checks'].items():
        print(f'  {"PASS" if c["ok"] else "FAIL"} {name}: {c["value"]} {c.get("op", "<=")} '
              f'{c["limit"]}')
    for name, c in (m.get('reported') or {}).items():
        print(f'  INFO {name}: {c["value"]} {c.get("op", "<=")} {c["limit"]} '
              f'({"holds" if c["ok"] else "does not hold"}; reported, not a check)')
    from .metrics import incomplete_recording
    fifo = [n for n in (m.get('thread_priority') or {}) if n != 'recorder']
    if fifo and incomplete_recording(m.get('recording') or {}, (m.get('metrics') or {}).get('loop')):
        print('[mm-scenario] note: ' + ', '.join(fifo) + ' ran under SCHED_FIFO: the recorder '
              'gets only the CPU time they leave, and a lockstep bridge that does not wait for a '
              'reply every step takes a whole CPU', file=sys.stderr)
    for f in m['failures']:
        print(f'[mm-scenario] FAILURE: {f}', file=sys.stderr)
    if m['failed_checks']:
        print(f'[mm-scenario] {tag}: failed checks: {", ".join(m["failed_checks"])}',
              file=sys.stderr)
    print(f'[mm-scenario] wrote {out / "run.mcap"}, {out / "metrics.json"}, {out / "plots"}')


def _process_overrides(a) -> dict[str, dict]:
    """``--cpu-affinity`` / ``--thread-priority`` items, by scenario key."""
    return {k: kind.parse_args(getattr(a, k)) for k, kind in PROCESS_SETTINGS.items()}


def _scenario_maps(sc: dict) -> dict[str, dict | None]:
    return {k: sc.get(k) for k in PROCESS_SETTINGS}


#: SCHED_FIFO priorities of the realtime loop's processes when a realtime run sets none for them
#: itself (docs/mm_bringup.md "Thread priority"): the bridge (the drives) above the controllers,
#: the 1 kHz arm controller above the 100 Hz platform controller, and the target sources the
#: controllers track (coordinator, cart pusher) below them: a starved target source leaves the
#: task unfinished even when the loop keeps its rate. ros2_control's controller_manager runs its
#: loop at 50 likewise. ``--thread-priority NAME=0`` opts a process out.
REALTIME_LOOP_PRIORITY = {'sim_bridge': 50, 'arm_controller': 49, 'platform_controller': 48,
                          'coordinator': 47, 'cart_pusher': 46}
#: The recorder's SCHED_FIFO priority in those runs (below the lowest loop process under
#: SCHED_FIFO, and none when the loop is at SCHED_OTHER): below the whole loop, above everything at
#: SCHED_OTHER, so it takes what the loop leaves rather than a share of it with every other
#: process of the machine (at SCHED_OTHER on a loaded machine its recordings of a realtime
#: cart_straight lost thousands of samples). The runner only follows /clock and stays at
#: SCHED_OTHER.
REALTIME_RECORDER_PRIORITY = 10
#: Controllers that make a loop with the bridge (the bridge alone has no loop to protect).
_LOOP_CONTROLLERS = ('arm_controller', 'platform_controller')


def realtime_loop_priorities(nodes, compose: bool, realtime: bool, scenario_maps: dict,
                             overrides: dict) -> tuple[dict, str | None]:
    """The scenario maps with :data:`REALTIME_LOOP_PRIORITY` added below them for a realtime
    run of separate processes with a controller in the loop, for each loop process neither the
    scenario (or the recorded run) nor ``--thread-priority`` sets; and the note to print
    (None: nothing added). Where this machine does not permit SCHED_FIFO the maps are returned
    as they are and the note says so: the run goes on at SCHED_OTHER (an explicit
    ``--thread-priority`` that is not permitted is refused instead)."""
    if not realtime or compose or not any(n in nodes for n in _LOOP_CONTROLLERS):
        return scenario_maps, None
    given = {**(scenario_maps.get('thread_priority') or {}),
             **(overrides.get('thread_priority') or {})}
    add = {n: p for n, p in REALTIME_LOOP_PRIORITY.items() if n in nodes and n not in given}
    loop = [int(p) for n, p in {**given, **add}.items()
            if n in REALTIME_LOOP_PRIORITY and int(p) > 0]
    if 'recorder' not in given and loop and min(loop) > 1:
        add['recorder'] = min(REALTIME_RECORDER_PRIORITY, min(loop) - 1)
    if not add:
        return scenario_maps, None
    from mm_common.thread_priority import refusal
    why = refusal(max(add.values()))
    if why is not None:
        return scenario_maps, ('realtime loop at SCHED_OTHER (the default SCHED_FIFO '
                               f'priorities are not permitted here: {why.splitlines()[0]})')
    maps = dict(scenario_maps)
    maps['thread_priority'] = {**add, **(scenario_maps.get('thread_priority') or {})}
    return maps, ('realtime loop under SCHED_FIFO: ' + '  '.join(f'{n}={p}' for n, p in add.items())
                  + ' (--thread-priority NAME=0 opts out)')


def _is_realtime(run: ResolvedRun) -> bool:
    return (run.params.get('sim_bridge') or {}).get('mode') == 'realtime'


def _process_plan(nodes, compose: bool, scenario_maps: dict, overrides: dict,
                  quiet: bool = False, realtime: bool = False) -> dict[str, dict]:
    """:meth:`ProcessSetting.resolve` of each per-process setting, with its notes printed
    (checks everything, so a bad value stops the run before anything starts); ``realtime``:
    the run's bridge is in realtime mode (:func:`realtime_loop_priorities`)."""
    scenario_maps, note = realtime_loop_priorities(nodes, compose, realtime, scenario_maps,
                                                   overrides)
    if note and not quiet:
        print(f'[mm-scenario] note: {note}', flush=True)
    plan = {}
    for key, kind in PROCESS_SETTINGS.items():
        plan[key], notes = kind.resolve(nodes, compose, scenario_maps.get(key),
                                        overrides.get(key))
        for n in notes if not quiet else ():
            print(f'[mm-scenario] note: {n}', flush=True)
    return plan


#: False with ``run --no-plots``: evaluations compute their checks and metrics and draw nothing.
_DRAW_PLOTS = True


def cmd_run(a) -> int:
    global _DRAW_PLOTS
    _DRAW_PLOTS = not a.no_plots
    overrides = _process_overrides(a)
    if a.from_file is not None:
        run = resolved_from_file(a.from_file)
        if a.set or a.variant or a.duration or a.seed is not None:
            raise ScenarioError('--from repeats a run as recorded; it takes no --set, '
                                '--variant, --duration or --seed')
        # the recorded run's applied cpu affinity and thread priority, each entry
        # overridable by --cpu-affinity / --thread-priority
        plan = _process_plan(run.nodes, a.compose, recorded_process_settings(a.from_file),
                             overrides, realtime=_is_realtime(run))
        return 0 if run_one(run, a.out, a.compose, not a.no_progress, plan)['ok'] else 1
    if not a.name:
        raise ScenarioError('run needs a scenario NAME (or --from FILE)')
    sc = load_scenario(a.name)
    sets = parse_set(a.set)
    duration = a.duration
    if a.ci and duration is None:
        duration = float(sc.get('ci_duration_s', sc['duration_s']))
    if a.variant == 'all':
        return run_variants(sc, a.out, sets, duration, a.seed, a.compose, not a.no_progress,
                            overrides)
    run = resolve(sc, a.variant, sets, duration, a.seed)
    plan = _process_plan(run.nodes, a.compose, _scenario_maps(sc), overrides,
                         realtime=_is_realtime(run))
    return 0 if run_one(run, a.out, a.compose, not a.no_progress, plan)['ok'] else 1


def run_variants(sc: dict, out: Path, sets, duration, seed, compose, progress,
                 process_overrides: dict | None = None) -> int:
    """Each of compare_variants into DIR/<variant>/; DIR/metrics.json holds them all.

    The scenario's ``baseline_variant`` runs first; every other variant's evaluation gets its
    metrics (:class:`~.evaluation.api.Baseline`), after the runs were checked to differ in
    nothing but what their variants set (before any process starts).
    """
    from .evaluation.api import Baseline
    variants = sc.get('compare_variants') or list(sc.get('variants') or {})
    if not variants:
        raise ScenarioError(f'scenario {sc["name"]} has no variants to compare')
    base = sc.get('baseline_variant')
    order = [base] + [v for v in variants if v != base] if base else variants
    runs = {v: resolve(sc, v, sets, duration, seed) for v in order}   # validate all first
    if base:
        _check_comparable(runs, base)
    plan = _process_plan(runs[order[0]].nodes, compose, _scenario_maps(sc),
                         process_overrides or {}, realtime=_is_realtime(runs[order[0]]))
    allm: dict[str, dict] = {}
    baseline = None
    for v, run in runs.items():
        allm[v] = run_one(run, out / v, compose, progress, plan, baseline)
        if v == base:
            baseline = Baseline(v, allm[v])
    return _write_variants(sc, out, {v: allm[v] for v in variants})


def _check_comparable(runs: dict[str, ResolvedRun], base: str) -> None:
    """Every run is the baseline's scenario with its settings (:func:`.scenario.differences`).

    Raises:
        ScenarioError: naming what differs.
    """
    for v, run in runs.items():
        diff = differences(runs[base], run)
        if diff:
            raise ScenarioError(f'variant {v} cannot be compared with the baseline {base}: '
                                f'they differ in {"; ".join(diff)}')


def _write_variants(sc: dict, out: Path, allm: dict[str, dict]) -> int:
    """DIR/metrics.json: the default variant's fields plus ``variants``; the exit status."""
    default = sc.get('default_variant') or next(iter(allm))
    top = dict(allm.get(default) or next(iter(allm.values())))
    top['variants'] = allm
    top['ok'] = all(m['ok'] for m in allm.values())
    out.mkdir(parents=True, exist_ok=True)
    (out / 'metrics.json').write_text(json.dumps(top, indent=2, default=str))
    bad = [v for v, m in allm.items() if not m['ok']]
    if bad:
        print(f'[mm-scenario] variants with failures: {", ".join(bad)}', file=sys.stderr)
    return 0 if not bad else 1


def cmd_paper(a) -> int:
    names = a.only or scenario_names()
    overrides = _process_overrides(a)
    scs = {n: sc for n, sc in ((n, load_scenario(n)) for n in names) if not sc.get('smoke')}
    # --cpu-affinity / --thread-priority: each name must be a process of at least one of these
    # scenarios; each scenario takes the entries for its own processes. Everything is checked
    # before any run.
    known = {node for sc in scs.values() for node in sc['nodes']} | set(AFFINITY_PROCESSES)
    for key, given in overrides.items():
        unknown = sorted(set(given) - known)
        if unknown:
            raise ScenarioError(f'{PROCESS_SETTINGS[key].flag}: no process {", ".join(unknown)} '
                                f'in these scenarios; valid names: {", ".join(sorted(known))}')
    own = {n: {key: {k: v for k, v in given.items()
                     if k in sc['nodes'] or k in AFFINITY_PROCESSES}
               for key, given in overrides.items()}
           for n, sc in scs.items()}
    for n, sc in scs.items():
        _process_plan(sc['nodes'], a.compose, _scenario_maps(sc), own[n], quiet=True)
    failed = []
    for n, sc in scs.items():
        out = a.out / n
        if sc.get('compare_variants'):
            rc = run_variants(sc, out, [], None, None, a.compose, not a.no_progress,
                              own[n])
        else:
            run = resolve(sc)
            plan = _process_plan(run.nodes, a.compose, _scenario_maps(sc), own[n],
                                 realtime=_is_realtime(run))
            rc = 0 if run_one(run, out, a.compose, not a.no_progress, plan)['ok'] else 1
        if rc:
            failed.append(n)
    if failed:
        print(f'[mm-scenario] paper: failed scenarios: {", ".join(failed)}', file=sys.stderr)
    return 1 if failed else 0


def main(argv=None) -> None:
    try:
        sys.stdout.reconfigure(line_buffering=True)   # keep stdout and stderr in order
    except (AttributeError, ValueError):
        pass
    a = _parser().parse_args(argv)
    try:
        if a.cmd == 'list':
            rc = cmd_list()
        elif a.cmd == 'run':
            rc = cmd_run(a)
        else:
            rc = cmd_paper(a)
    except ScenarioError as exc:
        print(f'mm-scenario: {exc}', file=sys.stderr)
        rc = 2
    except BringupError as exc:
        print(f'mm-scenario: {exc}', file=sys.stderr)
        rc = 1
    except KeyboardInterrupt:
        print('mm-scenario: interrupted', file=sys.stderr)
        rc = 130
    sys.exit(rc)
