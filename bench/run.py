#!/usr/bin/env python3
"""``make bench``: the project's timing and quality figures, measured side by side in one run.

Usage: ``python bench/run.py [-k SUBSTRING] [--out runs/bench] [--ticks N] [--timeout S]
[--no-profile] [--variations [--repeats N]]`` with the project environment sourced;
``python bench/run.py --table runs/bench/bench.json`` prints the table of an earlier run.

Parts (``-k`` runs those whose name contains SUBSTRING):

* ``compute``: ROS-free (``bench/compute.py``): ``ArmController.tick`` per tick for hybrid and
  dls, per region; one bridge step with every sensor; the recorder's write per message;
* ``bridge_alone``: ``mm-scenario run smoke`` (the bridge alone, paced at real time) and the
  same free-running (``--set sim_bridge.mode=lockstep``, no lockstep inputs);
* ``lockstep_processes``, ``lockstep_compose``: ``mm-scenario run arm_wrist --variant all``
  (dls and hybrid) as separate processes and with ``--compose``;
* ``realtime_arm``: arm_wrist with ``--set sim_bridge.mode=realtime``, during which py-spy
  samples the arm controller's process for 4 s (the profile of the hottest node);
* ``realtime_arm_other``: the same with the loop opted out of mm-scenario's realtime SCHED_FIFO
  default (``--thread-priority sim_bridge=0 ...``), side by side with it;
* ``realtime_base``: base_circle in realtime;
* ``quality_base``: ``mm-scenario run base_sine_block --variant all`` (non_time, time_based,
  pure_pursuit);
* ``variations`` (only with ``--variations``): arm_wrist hybrid in lockstep unpinned, pinned
  (``--cpu-affinity``) and, where permitted, under SCHED_FIFO (``--thread-priority``),
  interleaved, ``--repeats`` runs of each, separate and composed.

Every run uses its scenario's ``--ci`` duration and goes to ``OUT/<part>/``; each run's
``metrics.json`` has its numbers (real-time factor, checks, ``metrics.loop``, ``processes``).
Prints one table (section, what, value, unit, note) with the machine it ran on, and writes it
and everything measured to ``OUT/bench.json``. Timing is reported, never judged: the exit status
is 1 only when a run crashed (no metrics.json, a node died, a timeout, an exception), not for
slow runs or failed checks.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import compute  # noqa: E402  (bench/compute.py, next to this file)

PARTS = ('compute', 'bridge_alone', 'lockstep_processes', 'lockstep_compose', 'realtime_arm',
         'realtime_arm_other',
         'realtime_base', 'quality_base', 'variations')
#: the scenarios the runs use (their --ci durations are printed)
SCENARIOS = ('smoke', 'arm_wrist', 'base_circle', 'base_sine_block')
PROFILE_NODE = 'arm_controller'
PROFILE_S, PROFILE_HZ = 4, 250
#: --cpu-affinity / --thread-priority of the variations (bench_arm's measured best splits on a
#: 2-vCPU VM: bridge and arm alternate in lockstep, on one CPU their wake-ups need no IPI)
PINNED = {False: {'sim_bridge': '0', 'arm_controller': '0', 'coordinator': '1', 'recorder': '1',
                  'runner': '1'},
          True: {'compose': '0', 'recorder': '1', 'runner': '1'}}
FIFO_PRIORITY = 20
FIFO = {False: {'sim_bridge': FIFO_PRIORITY, 'arm_controller': FIFO_PRIORITY,
                'coordinator': FIFO_PRIORITY},
        True: {'compose': FIFO_PRIORITY}}


# ------------------------------------------------------------------------------ machine
def _loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _git(*args) -> str:
    try:
        return subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''


def machine_info() -> dict:
    model = ''
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    status = [ln for ln in _git('status', '--porcelain', '--untracked-files=no').splitlines() if ln]
    return {'cpu_model': model or platform.processor() or 'unknown',
            'nproc': os.cpu_count(), 'usable_cpus': len(os.sched_getaffinity(0)),
            'kernel': platform.release(), 'python': platform.python_version(),
            'git_commit': _git('rev-parse', 'HEAD'), 'git_modified_files': len(status),
            'date': datetime.datetime.now().astimezone().isoformat(timespec='seconds'),
            'loadavg_before': _loadavg()}


def ci_durations() -> dict[str, float]:
    cfg = Path(os.environ.get('MM_CONFIG_DIR', ROOT / 'config')) / 'scenarios'
    out = {}
    for name in SCENARIOS:
        try:
            sc = yaml.safe_load((cfg / f'{name}.yaml').read_text()) or {}
            out[name] = float(sc.get('ci_duration_s', sc.get('duration_s')))
        except (OSError, TypeError, ValueError):
            out[name] = None
    return out


# ------------------------------------------------------------------------------ runs
def crash_reason(rc: int | None, metrics: dict | None, timed_out: bool) -> str | None:
    """Why a run counts as crashed, or None. Failed checks and a recording the recorder could
    not keep complete (machine load) are results, not crashes."""
    if timed_out:
        return 'the bench timeout expired'
    if metrics is None:
        return f'no metrics.json (exit status {rc})'
    if rc not in (0, 1):
        return f'exit status {rc}'
    for m in (metrics.get('variants') or {}).values() or [metrics]:
        for f in m.get('failures') or []:
            if 'recording is incomplete' not in f:
                return f.splitlines()[0][:240]
    return None


def run_scenario(tag: str, out_root: Path, scenario: str, extra: list[str], timeout_s: float,
                 on_line=None) -> dict:
    """``mm-scenario run SCENARIO --ci --out OUT/<tag> EXTRA``; its log in ``OUT/<tag>.log``."""
    out = out_root / tag
    if out.exists():
        shutil.rmtree(out)
    exe = shutil.which('mm-scenario') or 'mm-scenario'
    cmd = [exe, 'run', scenario, '--ci', '--out', str(out)] + list(extra)
    shown = ' '.join(['mm-scenario'] + cmd[1:])
    print(f'[bench] {tag}: {shown}', flush=True)
    load0, t0 = _loadavg(), time.monotonic()
    timed_out = False
    rc = None
    with open(out_root / f'{tag}.log', 'w') as log:
        try:
            p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, bufsize=1)
        except OSError as exc:
            return {'tag': tag, 'cmd': shown, 'rc': None, 'crash': f'cannot start: {exc}',
                    'metrics': None}

        def stop():          # the runner tears its processes down on SIGINT / SIGTERM
            nonlocal timed_out
            timed_out = True
            for sig, wait in ((signal.SIGINT, 40), (signal.SIGTERM, 20), (signal.SIGKILL, 0)):
                if p.poll() is not None:
                    return
                p.send_signal(sig)
                try:
                    p.wait(wait)
                except subprocess.TimeoutExpired:
                    pass
        timer = threading.Timer(timeout_s, stop)
        timer.daemon = True
        timer.start()
        for line in p.stdout:
            log.write(line)
            if on_line is not None:
                on_line(line)
        rc = p.wait()
        timer.cancel()
    wall = time.monotonic() - t0
    mpath = out / 'metrics.json'
    metrics = None
    if mpath.is_file():
        try:
            metrics = json.loads(mpath.read_text())
        except ValueError:
            metrics = None
    crash = crash_reason(rc, metrics, timed_out)
    print(f'[bench] {tag}: exit {rc} in {wall:.0f} s' + (f'  CRASHED: {crash}' if crash else ''),
          flush=True)
    return {'tag': tag, 'cmd': shown, 'rc': rc, 'wall_s': round(wall, 1), 'out': str(out),
            'load_before': load0, 'crash': crash, 'metrics': metrics}


def variant_metrics(run: dict | None, variant: str | None = None) -> dict:
    """The metrics of one variant of a run (the run's own for a single-variant run)."""
    m = (run or {}).get('metrics') or {}
    if variant is not None and 'variants' in m:
        return m['variants'].get(variant) or {}
    return m


# ------------------------------------------------------------------------------ profile
class Profiler:
    """py-spy on the arm controller of a run, started when the run prints its first progress
    line (the simulation is running)."""

    def __init__(self, run_dir: Path, out_file: Path, node: str = PROFILE_NODE):
        self.run_dir, self.out_file, self.node = run_dir, out_file, node
        self.thread: threading.Thread | None = None
        self.error: str | None = None
        self.pid: int | None = None
        self.cmd: list[str] = []

    def on_line(self, line: str) -> None:
        if self.thread is None and re.match(r'\s*sim [\d.]+/[\d.]+ s', line):
            self.thread = threading.Thread(target=self._record, daemon=True)
            self.thread.start()

    def _record(self) -> None:
        spy = shutil.which('py-spy') or str(Path(sys.executable).parent / 'py-spy')
        try:
            pids = json.loads((self.run_dir / 'processes.json').read_text())
            self.pid = int(pids[self.node])
            cmdline = Path(f'/proc/{self.pid}/cmdline').read_bytes().replace(b'\0', b' ')
            if self.node.encode() not in cmdline:
                self.error = f'pid {self.pid} is not the {self.node} process'
                return
        except (OSError, KeyError, ValueError) as exc:
            self.error = f'no {self.node} pid in the run: {exc}'
            return
        # --nonblocking: the process is not paused per sample, so the realtime figures of the
        # run are not disturbed by the sampling itself (py-spy still takes CPU)
        self.cmd = [spy, 'record', '-p', str(self.pid), '-d', str(PROFILE_S), '-r',
                    str(PROFILE_HZ), '-f', 'raw', '--nonblocking', '-o', str(self.out_file)]
        try:
            r = subprocess.run(self.cmd, capture_output=True, text=True,
                               timeout=PROFILE_S + 60)
        except (OSError, subprocess.SubprocessError) as exc:
            self.error = f'py-spy did not run: {exc}'
            return
        if r.returncode != 0 or not self.out_file.is_file():
            msg = (r.stderr or r.stdout).strip().splitlines()
            self.error = f'py-spy exit {r.returncode}: ' + (msg[0] if msg else 'no output')

    def result(self) -> dict:
        if self.thread is None:
            return {'error': self.error or 'the run never reported progress: nothing sampled'}
        self.thread.join(PROFILE_S + 90)
        out = {'pid': self.pid, 'cmd': ' '.join(self.cmd), 'file': str(self.out_file)}
        if self.error:
            out['error'] = self.error
            return out
        out.update(parse_raw_profile(self.out_file.read_text()))
        return out


_FRAME = re.compile(r'^(?P<fn>.*?) \((?P<file>[^()]*?)(?::\d+)?\)$')


def _frame_key(frame: str) -> str:
    """``func (path/file.py:123)`` -> ``func (path/file.py)``."""
    m = _FRAME.match(frame.strip())
    return f'{m["fn"]} ({m["file"]})' if m else frame.strip()


def parse_raw_profile(text: str, top: int = 10) -> dict:
    """py-spy ``-f raw`` (one ``frame;frame;... count`` line per stack, outermost first):
    samples, the frames on every sample (the entry chain: ``always``), and the ``top`` other
    functions by inclusive share (on the stack) and all by self share (innermost frame), as
    shares of all samples."""
    incl, self_, total = Counter(), Counter(), 0
    order: dict[str, None] = {}       # frames in stack order (outermost first) as first seen
    for line in text.splitlines():
        stack, _, n = line.rpartition(' ')
        if not stack or not n.isdigit():
            continue
        n = int(n)
        keys = [_frame_key(f) for f in stack.split(';') if f]
        if not keys:
            continue
        total += n
        order.update(dict.fromkeys(keys))
        for k in set(keys):
            incl[k] += n
        self_[keys[-1]] += n
    always = [k for k in order if incl[k] == total]
    for k in always:
        del incl[k]

    def share(c):
        return [[k, round(v / total, 4)] for k, v in c.most_common(top)] if total else []
    return {'samples': total, 'expected_samples': PROFILE_S * PROFILE_HZ, 'always': always,
            'inclusive': share(incl), 'self': share(self_)}


# ------------------------------------------------------------------------------ parts
def part_compute(a, res: dict) -> None:
    print(f'[bench] compute: ArmController.tick over {a.ticks} replayed ticks per path, '
          'one bridge step, the recorder write (no ROS graph)', flush=True)
    res['compute'] = {'arm_tick': compute.arm_compute(('hybrid', 'dls'), a.ticks),
                      'sim_step': compute.sim_step(5000),
                      'recorder_write': compute.recorder_write(20_000)}


def part_bridge_alone(a, res: dict) -> None:
    res['runs']['bridge_realtime'] = run_scenario('bridge_realtime', a.out, 'smoke', [],
                                                  a.timeout)
    res['runs']['bridge_free'] = run_scenario('bridge_free', a.out, 'smoke',
                                              ['--set', 'sim_bridge.mode=lockstep'], a.timeout)


def part_lockstep_processes(a, res: dict) -> None:
    res['runs']['lockstep_processes'] = run_scenario('lockstep_processes', a.out, 'arm_wrist',
                                                     ['--variant', 'all'], a.timeout)


def part_lockstep_compose(a, res: dict) -> None:
    res['runs']['lockstep_compose'] = run_scenario('lockstep_compose', a.out, 'arm_wrist',
                                                   ['--variant', 'all', '--compose'], a.timeout)


def part_realtime_arm(a, res: dict) -> None:
    prof = None if a.no_profile else Profiler(a.out / 'realtime_arm', a.out / 'profile.raw.txt')
    res['runs']['realtime_arm'] = run_scenario(
        'realtime_arm', a.out, 'arm_wrist', ['--set', 'sim_bridge.mode=realtime'], a.timeout,
        on_line=prof.on_line if prof else None)
    if prof is not None:
        res['profile'] = prof.result()


#: --thread-priority items that opt the realtime arm loop out of mm-scenario's SCHED_FIFO default
SCHED_OTHER_LOOP = [x for n in ('sim_bridge', 'arm_controller', 'coordinator')
                    for x in ('--thread-priority', f'{n}=0')]


def part_realtime_arm_other(a, res: dict) -> None:
    res['runs']['realtime_arm_other'] = run_scenario(
        'realtime_arm_other', a.out, 'arm_wrist',
        ['--set', 'sim_bridge.mode=realtime', *SCHED_OTHER_LOOP], a.timeout)


def part_realtime_base(a, res: dict) -> None:
    res['runs']['realtime_base'] = run_scenario('realtime_base', a.out, 'base_circle',
                                                ['--set', 'sim_bridge.mode=realtime'], a.timeout)


def part_quality_base(a, res: dict) -> None:
    res['runs']['quality_base'] = run_scenario('quality_base', a.out, 'base_sine_block',
                                               ['--variant', 'all'], a.timeout)


def part_variations(a, res: dict) -> None:
    configs = {'unpinned': ({}, {})}
    ncpu = len(os.sched_getaffinity(0))
    notes = []
    if ncpu >= 2:
        configs['pinned'] = (PINNED, {})
    else:
        notes.append(f'pinned runs skipped: this process may use {ncpu} CPU (needs 2)')
    from mm_common.thread_priority import refusal
    why = refusal(FIFO_PRIORITY)
    if why is None:
        configs['fifo'] = ({}, FIFO)
    else:
        notes.append(f'SCHED_FIFO runs skipped: {why.splitlines()[0]}')
    out = {'notes': notes, 'runs': {}}
    for compose in (False, True):
        mode = 'compose' if compose else 'processes'
        for i in range(a.repeats):
            for name, (aff, prio) in configs.items():
                extra = ['--variant', 'hybrid'] + (['--compose'] if compose else [])
                extra += [x for n, c in aff.get(compose, {}).items()
                          for x in ('--cpu-affinity', f'{n}={c}')]
                extra += [x for n, p in prio.get(compose, {}).items()
                          for x in ('--thread-priority', f'{n}={p}')]
                tag = f'variation_{mode}_{name}_{i}'
                r = run_scenario(tag, a.out, 'arm_wrist', extra, a.timeout)
                res['runs'][tag] = r
                out['runs'].setdefault(f'{mode}/{name}', []).append(tag)
    res['variations'] = out


PART_FUNCS = {n: globals()[f'part_{n}'] for n in PARTS}


# ------------------------------------------------------------------------------ table
#: Lockstep real-time factor targets of arm_wrist (README "Real time and timing").
LOCKSTEP_TARGETS = {'separate': 1.5, 'composed': 3.0}


def critical_path_cpu(m: dict, key: str) -> tuple[float | None, str]:
    """(CPU seconds per sim second of the work a lockstep step waits for, its parts) of a run's
    metrics. Separate processes: the bridge and the arm controller alternate every step (the
    bridge publishes, the arm answers, the bridge steps), so their CPU time adds up along the
    step; the coordinator and the recorder overlap with it on the other CPU. Composed: one
    process (one GIL) does all of it in turn. The CPU share of a process over the run divided by
    the run's real-time factor is its CPU time per sim second."""
    procs, rtf = m.get('processes') or {}, m.get('real_time_factor')
    names = ('sim_bridge', 'arm_controller') if key == 'separate' else ('compose',)
    if not isinstance(rtf, (int, float)) or rtf <= 0 or not all(n in procs for n in names):
        return None, ''
    per = {n: float(procs[n].get('cpu_share') or 0.0) / rtf for n in names}
    return sum(per.values()), ' + '.join(f'{n} {v:.2f}' for n, v in per.items())


def _f(x, fmt='{:.3g}') -> str:
    if x is None:
        return 'n/a'
    if isinstance(x, bool):
        return 'yes' if x else 'no'
    if isinstance(x, (int, float)):
        if x != x:
            return 'nan'
        return fmt.format(x)
    return str(x)


def _triple(s: dict, keys=('p50_us', 'p99_us', 'max_us'), fmt='{:.0f}') -> str:
    return ' / '.join(_f(s.get(k), fmt) for k in keys) if s and s.get('n', 1) else 'n/a'


def _checks_text(m: dict) -> tuple[str, str]:
    if not m:
        return 'n/a', 'no metrics'
    failed = m.get('failed_checks') or []
    n = len(m.get('checks') or {})
    if failed:
        return 'FAILED', f'{len(failed)} of {n}: ' + ', '.join(failed)
    return 'ok', f'{n} checks passed'


def _median(xs):
    xs = sorted(x for x in xs if isinstance(x, (int, float)))
    if not xs:
        return None
    k = len(xs) // 2
    return xs[k] if len(xs) % 2 else 0.5 * (xs[k - 1] + xs[k])


def build_table(res: dict) -> list[list[str]]:
    rows: list[list[str]] = []

    def sec(title):
        rows.append([f'[{title}]', '', '', ''])

    def row(what, value, unit='', note=''):
        rows.append([what, value, unit, note])

    mach, runs = res['machine'], res['runs']
    sec('machine')
    row('CPU', mach['cpu_model'], '', f"nproc {mach['nproc']} (usable {mach['usable_cpus']}), "
        f"Linux {mach['kernel']}, Python {mach['python']}")
    la0, la1 = mach.get('loadavg_before'), mach.get('loadavg_after')
    row('load average 1/5/15 min', f"{' '.join(map(str, la0 or []))} -> "
        f"{' '.join(map(str, la1 or []))}", '', 'before -> after the bench')
    row('git commit', mach['git_commit'][:12], '',
        f"{mach['git_modified_files']} tracked files modified in the working tree"
        if mach['git_modified_files'] else 'clean working tree')
    row('date', mach['date'])
    d = res['durations']
    row('sim durations', ', '.join(f'{k} {_f(v, "{:g}")}' for k, v in d.items()), 'sim s',
        "each scenario's --ci duration")
    row('bench wall time', _f(res.get('wall_s'), '{:.0f}'), 's')

    c = res.get('compute')
    if c:
        sec('arm compute per tick, ROS-free (ArmController.tick, boundary + wrist paths)')
        at = c['arm_tick']
        for v in ('hybrid', 'dls'):
            for r in ('all', 'omega0', 'omega1', 'omega2'):
                s = at.get(v, {}).get(r) or {}
                label = 'all ticks' if r == 'all' else f'Ω{r[-1]} ticks'
                row(f'{v}, {label}: p50 / p99 / max', _triple(s), 'µs', f"n {s.get('n', 0)}")
        h, dl = at.get('hybrid', {}).get('all', {}), at.get('dls', {}).get('all', {})
        if h.get('p50_us') and dl.get('p50_us'):
            row('hybrid / dls', f"p50 {h['p50_us'] / dl['p50_us']:.2f}, "
                f"p99 {h['p99_us'] / dl['p99_us']:.2f}", '×',
                f"hybrid p99 / 1 ms period {h['p99_us'] / 1000:.2f}")
        sec('bridge and recorder, ROS-free')
        s = c['sim_step']
        row('sim step, all sensors: p50 / p99 / max', _triple(s, fmt='{:.0f}'), 'µs',
            f"physics alone {s['physics_only_rtf']:.1f}× real time (mean {s['mean_us']:.0f} µs)")
        s = c['recorder_write']
        row('recorder write per message: p50 / p99', _triple(s, ('p50_us', 'p99_us'), '{:.1f}'),
            'µs', f"{s['rate_msg_s']:,.0f} msg/s end to end = {s['headroom_vs_3khz']:.1f}× the "
            f"3 kHz of a 1 kHz run; dropped {s['dropped']}")

    lp, lc = runs.get('lockstep_processes'), runs.get('lockstep_compose')
    br, bf = runs.get('bridge_realtime'), runs.get('bridge_free')
    rtf_br = variant_metrics(br).get('real_time_factor')
    rtf_bf = variant_metrics(bf).get('real_time_factor')
    if lp or lc or br or bf:
        sec('lockstep real-time factor (sim s / wall s), arm_wrist vs the bridge alone')
        if br:
            ok, note = _checks_text(variant_metrics(br))
            row('bridge alone, realtime (smoke)', _f(rtf_br, '{:.2f}'), '×',
                f'paced at realtime_factor 1: 1.0 = it keeps real time; checks {ok} {note}')
        if bf:
            row('bridge alone, free-running (smoke, mode lockstep, no inputs)',
                _f(rtf_bf, '{:.2f}'), '×', 'its ceiling with the recorder reading')
        for run, label in ((lp, 'separate processes'), (lc, 'composed')):
            for v in ('hybrid', 'dls'):
                m = variant_metrics(run, v)
                if not run:
                    continue
                rtf = m.get('real_time_factor')
                ratios = []
                for ref, name in ((rtf_bf, 'free-running'), (rtf_br, 'realtime')):
                    if isinstance(rtf, (int, float)) and ref:
                        ratios.append(f'{rtf / ref:.2f} of the bridge alone {name}')
                row(f'arm_wrist {v}, {label}', _f(rtf, '{:.2f}'), '×',
                    f"deadline misses {_f(m.get('deadline_misses'))}; " + ', '.join(ratios))
        rp = variant_metrics(lp, 'hybrid').get('real_time_factor')
        rc = variant_metrics(lc, 'hybrid').get('real_time_factor')
        if isinstance(rp, (int, float)) and isinstance(rc, (int, float)) and rc:
            row('separate / composed (hybrid)', f'{rp / rc:.2f}', '×')
    if lp or lc:
        sec('lockstep targets (README "Real time and timing"), arm_wrist hybrid with the '
            'recorder, unpinned, SCHED_OTHER: what bounds each')
        for run, key, label in ((lp, 'separate', 'separate processes'), (lc, 'composed',
                                                                           'composed')):
            m = variant_metrics(run, 'hybrid')
            if not run or not isinstance(m.get('real_time_factor'), (int, float)):
                continue
            target, rtf = LOCKSTEP_TARGETS[key], m['real_time_factor']
            verdict = 'met' if rtf >= target else f'missed: {rtf / target:.2f} of the target'
            chain, parts = critical_path_cpu(m, key)
            note = verdict
            if chain:
                note += (f'; CPU time per sim second on the step\'s critical path {chain:.2f} s '
                         f'({parts}), so at most {1 / chain:.2f} without any waiting')
            row(f'{label}: target >= {target:g}', _f(rtf, '{:.2f}'), '×', note)
    var = res.get('variations')
    if var:
        sec('lockstep variations: arm_wrist hybrid, interleaved runs (medians)')
        for n in var['notes']:
            row('note', '', '', n)
        med = {}
        for key, tags in var['runs'].items():
            xs = [variant_metrics(runs.get(t)).get('real_time_factor') for t in tags]
            med[key] = _median(xs)
        for key, tags in var['runs'].items():
            mode, name = key.split('/')
            xs = [variant_metrics(runs.get(t)).get('real_time_factor') for t in tags]
            base = med.get(f'{mode}/unpinned')
            note = 'runs ' + ', '.join(_f(x, '{:.2f}') for x in xs)
            if name != 'unpinned' and base and med[key]:
                note += f'; / unpinned {med[key] / base:.2f}'
            row(f'{mode}, {name}', _f(med[key], '{:.2f}'), '×', note)

    step_rows = [('bridge_realtime', None, 'bridge alone, realtime'),
                 ('bridge_free', None, 'bridge alone, free-running'),
                 ('lockstep_processes', 'hybrid', 'arm_wrist lockstep, separate'),
                 ('lockstep_compose', 'hybrid', 'arm_wrist lockstep, composed'),
                 ('realtime_arm', None, 'arm_wrist realtime'),
                 ('realtime_base', None, 'base_circle realtime')]
    if any(runs.get(t) for t, _, _ in step_rows):
        sec('bridge step time (the node, /sim_bridge/state): lockstep = publish + wait for the '
            'inputs + physics; realtime = publish + physics')
        for tag, v, label in step_rows:
            if runs.get(tag):
                lm = (variant_metrics(runs[tag], v).get('metrics') or {}).get('loop') or {}
                row(f'{label}: p50 / p99', ' / '.join(
                    _f(lm.get(f'sim_bridge.step_time_us_{k}'), '{:.0f}') for k in ('p50', 'p99')),
                    'µs')

    ra, rb = runs.get('realtime_arm'), runs.get('realtime_base')
    if ra or rb or runs.get('realtime_arm_other'):
        sec('realtime (sim_bridge.mode=realtime)')
    for tag, label in (('realtime_arm', 'arm_wrist, default scheduling'),
                       ('realtime_arm_other', 'arm_wrist, loop at SCHED_OTHER')):
        if not runs.get(tag):
            continue
        m = variant_metrics(runs[tag])
        lm = (m.get('metrics') or {}).get('loop') or {}
        row(f'{label}: real-time factor', _f(m.get('real_time_factor'), '{:.3f}'), '×',
            'thread priority ' + (' '.join(f'{n}={p}' for n, p in
                                           (m.get('thread_priority') or {}).items()) or 'none'))
        row(f'{label}: command age p50 / p99 / max', ' / '.join(
            _f(lm.get(f'arm_controller.command_age_{k}_ms'), '{:.2f}')
            for k in ('p50', 'p99', 'max')), 'ms',
            'joint-state stamp a command answers to the step it is applied')
        row(f'{label}: ticks answered', _f(lm.get('arm_controller.ticks_answered'), '{:.3f}'),
            'share', '/joint_states answered from the first tick, as the controller counts them')
        row(f'{label}: bridge deadline misses', _f(lm.get('sim_bridge.deadline_misses'), '{:g}'))
        row(f'{label}: arm held by the watchdog', _f(lm.get('sim_bridge.arm_held_share'),
                                                      '{:.4f}'), 'share', 'of the steps')
        row(f'{label}: stale states', _f(lm.get('arm_controller.stale_states'), '{:g}'))
        ok, note = _checks_text(m)
        row(f'{label}: checks', ok, '', note)
    if rb:
        m = variant_metrics(rb)
        lm = (m.get('metrics') or {}).get('loop') or {}
        row('base_circle: real-time factor', _f(m.get('real_time_factor'), '{:.3f}'), '×')
        row('base_circle: ticks answered', _f(lm.get('platform_controller.ticks_answered'),
                                              '{:.3f}'), 'share', '/cmd_vel per /odom')
        row('base_circle: bridge deadline misses', _f(lm.get('sim_bridge.deadline_misses'),
                                                       '{:g}'))
        ok, note = _checks_text(m)
        row('base_circle: checks', ok, '', note)

    res_rows = [('bridge_realtime', None, 'bridge alone, realtime'),
                ('bridge_free', None, 'bridge alone, free-running'),
                ('lockstep_processes', 'hybrid', 'arm_wrist lockstep separate, hybrid'),
                ('lockstep_compose', 'hybrid', 'arm_wrist lockstep composed, hybrid'),
                ('realtime_arm', None, 'arm_wrist realtime'),
                ('realtime_arm_other', None, 'arm_wrist realtime, SCHED_OTHER'),
                ('realtime_base', None, 'base_circle realtime'),
                ('quality_base', 'non_time', 'base_sine_block lockstep, non_time')]
    if any(runs.get(t) for t, _, _ in res_rows):
        sec('resources: graph peak RSS (sum of VmHWM) [MB]; note: per process, CPU share over '
            'the run (1 = one CPU) / peak RSS [MB]')
        for tag, v, label in res_rows:
            if not runs.get(tag):
                continue
            m = variant_metrics(runs[tag], v)
            procs = m.get('processes') or {}
            note = ', '.join(f"{n} {_f(p.get('cpu_share'), '{:.2f}')}/"
                             f"{_f(p.get('max_rss_mb'), '{:.0f}')}" for n, p in procs.items())
            row(label, _f(m.get('graph_peak_rss_mb'), '{:.0f}'), 'MB', note)

    if lp:
        sec('controller quality, arm_wrist lockstep (the separate-process runs): hybrid / dls')
        h, dl = variant_metrics(lp, 'hybrid'), variant_metrics(lp, 'dls')
        hm, dm = h.get('metrics') or {}, dl.get('metrics') or {}
        hc = variant_metrics(lc, 'hybrid').get('metrics') or {}
        for key, label, unit in (('max_pos_err_passage_m', 'max position error, passage', 'm'),
                                 ('max_rot_err_passage_rad', 'max rotation error, passage', 'rad'),
                                 ('peak_nongravity_torque_passage_nm',
                                  'peak non-gravity torque, passage', 'N m'),
                                 ('final_pos_err_m', 'final position error', 'm')):
            note = ''
            if lc and key in hc:
                note = ('composed hybrid: the same' if hc[key] == hm.get(key)
                        else f'composed hybrid: {_f(hc[key])}')
            row(label, f'{_f(hm.get(key))} / {_f(dm.get(key))}', unit, note)
        cp = [(variant_metrics(lp, v).get('checks') or {}).get('completes_path') or {}
              for v in ('hybrid', 'dls')]
        # dls has no such check; the hybrid's comparison says whether it completed
        dls_done = cp[1].get('ok', (hm.get('comparison_with_dls') or {}).get('dls_completes_path')
                             if isinstance(hm.get('comparison_with_dls'), dict) else None)
        row('completes the path', f"{_f(cp[0].get('ok'))} / {_f(dls_done)}", '',
            'final error <= ' + _f(cp[0].get('limit')) + ' m')
        reported = h.get('reported') or {}
        if reported:
            row('hybrid better than dls (reported)', ' / '.join(
                _f(c.get('ok')) for c in reported.values()), '', ', '.join(reported))
        for v, m in (('hybrid', h), ('dls', dl)):
            ok, note = _checks_text(m)
            row(f'checks, {v}', ok, '', note)
    qb = runs.get('quality_base')
    if qb:
        vs = ('non_time', 'time_based', 'pure_pursuit')
        sec('controller quality, base_sine_block lockstep: ' + ' / '.join(vs))
        ms = [variant_metrics(qb, v).get('metrics') or {} for v in vs]
        for key, label, unit in (
                ('s_change_while_blocked_m', 's change while blocked', 'm'),
                ('reference_error_growth_m', 'reference error growth while blocked', 'm'),
                ('post_release_speed_ratio', 'post-release speed / pre-block', '×'),
                ('post_release_demand_ratio', 'post-release commanded / nominal speed', '×'),
                ('post_release_saturated', 'post-release command saturated', ''),
                ('cross_track_max_m', 'max cross-track error', 'm')):
            row(label, ' / '.join(_f(m.get(key)) for m in ms), unit)
        for v in vs:
            ok, note = _checks_text(variant_metrics(qb, v))
            row(f'checks, {v}', ok, '', note)

    prof = res.get('profile')
    if prof is not None:
        sec(f'profile: {PROFILE_NODE} during the realtime arm_wrist run (py-spy {PROFILE_S} s '
            f'at {PROFILE_HZ} Hz, idle not sampled)')
        if prof.get('error'):
            row('py-spy', 'failed', '', prof['error'])
        else:
            row('samples', str(prof['samples']), '',
                f"of {prof['expected_samples']} at {PROFILE_HZ} Hz: the rest idle (waiting); "
                "a Python frame's self time includes the native code it calls (executor, DDS)")
            row('on every sample', '100', '%', ' > '.join(
                k.split(' (')[0] for k in prof.get('always') or []))
            for kind in ('inclusive', 'self'):
                for i, (fn, share) in enumerate(prof[kind], 1):
                    row(f'{kind} #{i}', f'{100 * share:.1f}', '%', fn)
    crashes = res.get('crashes') or []
    if crashes:
        sec('crashed')
        for c in crashes:
            row(c['part'], 'CRASHED', '', c['reason'])
    return rows


def format_table(rows: list[list[str]], note_width: int = 130) -> str:
    head = ['what', 'value', 'unit', 'note']
    w = [max(len(r[i]) for r in rows + [head]) for i in range(3)]
    w = [min(x, 64) for x in w]
    lines = [' | '.join(h.ljust(w[i]) if i < 3 else h for i, h in enumerate(head)),
             '-+-'.join('-' * x for x in w) + '-+-' + '-' * 20]
    for r in rows:
        if r[0].startswith('[') and not any(r[1:]):
            lines.append(r[0])
            continue
        note = r[3] if len(r[3]) <= note_width else r[3][:note_width - 1] + '…'
        lines.append(' | '.join([r[0].ljust(w[0]), r[1].ljust(w[1]), r[2].ljust(w[2]), note])
                     .rstrip())
    return '\n'.join(lines)


# ------------------------------------------------------------------------------ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('-k', default='', help='run only the parts whose name contains this: '
                    + ', '.join(PARTS))
    ap.add_argument('--out', type=Path, default=ROOT / 'runs' / 'bench')
    ap.add_argument('--ticks', type=int, default=3000, help='replayed arm ticks per path')
    ap.add_argument('--timeout', type=float, default=600.0, help='per run [wall s]')
    ap.add_argument('--no-profile', action='store_true', help='no py-spy on the realtime run')
    ap.add_argument('--variations', action='store_true',
                    help='also the pinned / SCHED_FIFO lockstep runs (several minutes more)')
    ap.add_argument('--repeats', type=int, default=2, help='runs of each variation')
    ap.add_argument('--table', type=Path, metavar='BENCH_JSON',
                    help='print the table of a bench.json written before, run nothing')
    a = ap.parse_args(argv)
    if a.table:
        print(format_table(build_table(json.loads(a.table.read_text()))))
        return 0
    a.out = a.out.resolve()
    a.out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    parts = [p for p in PARTS
             if a.k in p and (p != 'variations' or a.variations or a.k == p)]
    if not parts:
        print(f'no bench part matches {a.k!r}: {", ".join(PARTS)}')
        return 0
    res = {'machine': machine_info(), 'durations': ci_durations(), 'parts': parts, 'runs': {},
           'crashes': []}
    print(f"[bench] {res['machine']['cpu_model']}, nproc {res['machine']['nproc']}, load "
          f"{res['machine']['loadavg_before']}; sim durations (--ci): "
          + ', '.join(f'{k} {v:g} s' for k, v in res['durations'].items() if v), flush=True)
    t0 = time.monotonic()
    for name in parts:
        try:
            PART_FUNCS[name](a, res)
        except Exception as exc:  # noqa: BLE001 - one part's crash does not stop the others
            res['crashes'].append({'part': name, 'reason': f'{type(exc).__name__}: {exc}'})
            print(f'[bench] {name}: CRASHED {type(exc).__name__}: {exc}', flush=True)
    for tag, r in res['runs'].items():
        if r.get('crash'):
            res['crashes'].append({'part': tag, 'reason': r['crash']})
    res['wall_s'] = round(time.monotonic() - t0, 1)
    res['machine']['loadavg_after'] = _loadavg()
    rows = build_table(res)
    res['table'] = [dict(zip(('what', 'value', 'unit', 'note'), r)) for r in rows]
    print()
    print(format_table(rows))
    path = a.out / 'bench.json'
    path.write_text(json.dumps(res, indent=1, default=str))
    print(f'\n[bench] wrote {path}' + (f'; crashed: {", ".join(c["part"] for c in res["crashes"])}'
                                       if res['crashes'] else ''))
    return 1 if res['crashes'] else 0


if __name__ == '__main__':
    sys.exit(main())
