#!/usr/bin/env python3
"""Hybrid against dls over variations of the arm scenarios (other speeds, other places), in the
ROS-free loop of ``arm_offline_loop.py`` (~2 s a run, two runs at a time), and the family checks.

The scenarios must also hold for other speeds and for paths through the same singularities at
other places. This runs each variation below with ``--variant dls`` and ``hybrid`` and prints,
per variation, the two numbers the comparison reads (max position error in the passage,
peak |tau - g| in the passage) and the final error, then how many variations the hybrid wins or
ties (<= dls), and the checks over the whole family (:func:`family_checks`):

* the hybrid completes every variation (path finished, final error within the scenario's limit);
* the family includes variations dls does not complete, and on each of them the hybrid's passage
  error and peak torque are lower than dls's (what the hybrid is for: Fig. 4.6 / 4.8);
* the hybrid's worst passage error and worst peak torque over the family are below dls's.

The exit status is 1 when a family check fails (with ``--only``, ``--arm`` or ``--common`` the
checks are over that subset or those settings). ``--out FILE`` writes every number and the checks
as JSON. The numbers are the offline loop's (they agree with ``mm-scenario run`` to about 1-3 %;
the family's margins are tens of times larger).

Usage (with ``scripts/env.sh`` sourced)::

    python scripts/arm_variation_sweep.py [--out sweep.json]
    python scripts/arm_variation_sweep.py --ci          # the subset make test sweeps
    python scripts/arm_variation_sweep.py --arm '{"replan_step_about": "velocity"}' --only arm_interior
    python scripts/arm_variation_sweep.py --common '{"friction_velocity_width_rps": 0.05}'
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from multiprocessing import Pool
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import arm_offline_loop  # noqa: E402 - the loop, from this directory (it also sets the path)
from mm_bringup.evaluation.api import Check  # noqa: E402
from mm_bringup.evaluation.arm import DLS_COMPARISON_TOL as TOL  # noqa: E402 - the checks' own

_WRIST_Y = -0.15005          # the wrist paths' y (the design's, arm_wrist.yaml)
_IW = (-0.100046, 0.399954)  # arm_interior_wrist's x range


def _line(x0, x1, y, z):
    return {'start_xyz_m': [x0, y, z], 'end_xyz_m': [x1, y, z]}


def _vertical(x, y):
    return {'start_xyz_m': [x, y, -0.3], 'end_xyz_m': [x, y, 0.3]}


#: (scenario, settings, duration [s] or None for the scenario's): the four scenarios as
#: configured, then variations. The interior paths at other heights keep the design's
#: orientation, so the wrist centre still runs along the line tangent to the d3 circle and
#: gamma_i crosses zero exactly (at x = -0.06). Slower or farther paths get the longer run they
#: need to finish (the evaluation's path_finished_in_run; mm-scenario run --duration).
VARIATIONS = [
    ('arm_boundary', {}, None), ('arm_interior', {}, None), ('arm_interior_wrist', {}, None),
    ('arm_wrist', {}, None),
    ('arm_boundary', {'speed_mps': 0.1}, None),
    ('arm_interior', {'speed_mps': 0.05}, 14.0), ('arm_interior', {'speed_mps': 0.15}, None),
    *[('arm_interior', _line(-0.3, 0.25, 0.0, z), 9.0 if z > 0.5 else None)
      for z in (0.39, 0.395, 0.40, 0.425, 0.475, 0.50, 0.55)],
    ('arm_interior_wrist', {'speed_mps': 0.15}, None),
    ('arm_interior_wrist', _line(*_IW, _WRIST_Y, 0.40), None),
    ('arm_wrist', {'speed_mps': 0.1}, 8.0), ('arm_wrist', {'speed_mps': 0.3}, None),
    ('arm_wrist', _vertical(0.50, _WRIST_Y), None), ('arm_wrist', _vertical(0.58, _WRIST_Y), None),
]

#: ``--ci``: the variations ``make test`` sweeps (``make paper`` sweeps all of them). The ones
#: the graph tests do not already run through mm-scenario (tests/integration/test_arm_scenarios.py:
#: the four as configured, boundary at 0.1 m/s, the wrist at x = 0.58 m, interior at z = 0.40 m),
#: with the two where dls does not complete and the hybrid's worst case (z = 0.39 m); the 14 s
#: slow interior run is left to ``make paper``.
CI_VARIATIONS = [
    ('arm_interior', {'speed_mps': 0.15}, None),
    *[('arm_interior', _line(-0.3, 0.25, 0.0, z), None) for z in (0.39, 0.395, 0.475)],
    ('arm_interior_wrist', {'speed_mps': 0.15}, None),
    ('arm_interior_wrist', _line(*_IW, _WRIST_Y, 0.40), None),
    ('arm_wrist', {'speed_mps': 0.3}, None), ('arm_wrist', _vertical(0.50, _WRIST_Y), None),
]
assert all(v in VARIATIONS for v in CI_VARIATIONS)


def _label(settings: dict) -> str:
    """Short text of a variation: 'as configured', 'speed 0.05 m/s', 'z = 0.40 m', ..."""
    if not settings:
        return 'as configured'
    if 'speed_mps' in settings:
        return f'speed {settings["speed_mps"]} m/s'
    a, b = settings['start_xyz_m'], settings['end_xyz_m']
    same = [f'{"xyz"[i]} = {a[i]:g} m' for i in range(3) if a[i] == b[i]]
    return ', '.join(same)


_ERR, _TAU = 'max_pos_err_passage_mm', 'peak_nongravity_torque_passage_nm'


def not_above(h: dict, d: dict) -> tuple[bool, bool]:
    """(passage error, peak torque): the hybrid's result ``h`` not above dls's ``d``, within
    the evaluation's DLS_COMPARISON_TOL."""
    return h[_ERR] <= d[_ERR] * TOL, h[_TAU] <= d[_TAU] * TOL


def family_checks(hybrid: list[dict], dls: list[dict]) -> dict[str, Check]:
    """The checks over the family of variations, from the offline loop's results of each
    variant (same order). See the module docstring."""
    err, tau = _ERR, _TAU
    n = len(hybrid)
    failing = [i for i, d in enumerate(dls) if not d['completes']]
    lost = [i for i in failing if not all(not_above(hybrid[i], dls[i]))]
    return {
        'hybrid_completes_every_variation': Check(
            sum(h['completes'] for h in hybrid), n, '==',
            'variations the hybrid completes (path finished, final error within the limit)'),
        'family_has_variations_dls_does_not_complete': Check(
            len(failing), 1, '>=', 'variations dls does not complete'),
        'hybrid_lower_where_dls_does_not_complete': Check(
            len(lost), 0, '==', 'of those, variations where the hybrid is not lower than dls on '
            'both the passage error and the peak torque'),
        'worst_passage_error_below_dls_worst': Check(
            max(h[err] for h in hybrid), max(d[err] for d in dls), '<',
            'largest passage error over the family [mm], hybrid (limit: dls\'s largest)'),
        'worst_peak_torque_below_dls_worst': Check(
            max(h[tau] for h in hybrid), max(d[tau] for d in dls), '<',
            'largest peak |tau - g| over the family [N m], hybrid (limit: dls\'s largest)'),
    }


def _one(job):
    name, settings, duration, variant, arm = job
    return arm_offline_loop.run(name, variant, settings, arm, duration_s=duration)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--arm', default='{}', help='arm_controller parameters of the hybrid (JSON)')
    ap.add_argument('--common', default='{}',
                    help='arm_controller parameters of both variants (JSON)')
    ap.add_argument('--only', nargs='*', help='scenario names to keep')
    ap.add_argument('--ci', action='store_true',
                    help='only the CI_VARIATIONS subset (make test; make paper runs all)')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', type=Path, help='write the numbers and the family checks as JSON')
    a = ap.parse_args(argv)
    common = json.loads(a.common)
    hyb = {**common, **json.loads(a.arm)}
    var = [v for v in (CI_VARIATIONS if a.ci else VARIATIONS) if not a.only or v[0] in a.only]
    jobs = ([(n, s, T, 'dls', common) for n, s, T in var]
            + [(n, s, T, 'hybrid', hyb) for n, s, T in var])
    t0 = time.monotonic()
    with Pool(a.jobs) as pool:
        res = pool.map(_one, jobs)
    dls, hy = res[:len(var)], res[len(var):]
    print(f'{"scenario":18s} {"variation":26s} {"pass. err hyb/dls [mm]":>24s} '
          f'{"peak |tau-g| hyb/dls [N m]":>27s} {"final hyb/dls [mm]":>19s}')
    won = {'err': 0, 'tau': 0, 'both': 0, 'completes': 0, 'dls_completes': 0}
    for (n, s, _), h, d in zip(var, hy, dls):
        e, t = not_above(h, d)
        won['err'] += e
        won['tau'] += t
        won['both'] += e and t
        won['completes'] += h['completes']
        won['dls_completes'] += d['completes']
        print(f'{n:18s} {_label(s):26s} '
              f'{h["max_pos_err_passage_mm"]:10.4f} / {d["max_pos_err_passage_mm"]:9.4f}'
              f'{"" if e else " *":2s} {h["peak_nongravity_torque_passage_nm"]:9.2f} / '
              f'{d["peak_nongravity_torque_passage_nm"]:7.2f}{"" if t else " *":2s}'
              f'{h["final_pos_err_mm"]:9.3f} / {d["final_pos_err_mm"]:.3f}')
    k = len(var)
    print(f'hybrid <= dls: error {won["err"]}/{k}, torque {won["tau"]}/{k}, both {won["both"]}/{k}'
          f'; completes (path finished, final error within the scenario\'s limit): '
          f'hybrid {won["completes"]}/{k}, dls {won["dls_completes"]}/{k}   '
          f'(* = hybrid above dls; {time.monotonic() - t0:.0f} s)')
    checks = family_checks(hy, dls)
    for name, c in checks.items():
        print(f'  {"ok  " if c.ok else "FAIL"} {name}: {c.value:g} {c.op} {c.limit:g}  ({c.note})')
    ok = all(c.ok for c in checks.values())
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps({
            'ok': ok, 'checks': {k: c.to_json() for k, c in checks.items()},
            'arm_params': {'common': common, 'hybrid': hyb},
            'variations': [{'scenario': n, 'variation': _label(s), 'settings': s,
                            'duration_s': T, 'hybrid': h, 'dls': d}
                           for (n, s, T), h, d in zip(var, hy, dls)]}, indent=1))
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
