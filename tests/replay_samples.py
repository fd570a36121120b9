"""Source runs for the replay scenarios' resolution tests: a run directory whose run.mcap holds
only the ``mm_run`` metadata record of a resolved scenario (what a replay reads of its source;
the bag player, which needs the messages, is not started by these tests)."""
from pathlib import Path


def write_source_run(d: Path, run, mcap: bool = True) -> Path:
    """``d/run.mcap`` with the ``mm_run`` record of ``run`` (a ResolvedRun); with ``mcap``
    False, a run.mcap without it and ``d/run_info.json`` and ``d/params/<node>.yaml``
    instead. Returns ``d``."""
    import json

    from mcap.writer import Writer

    from mm_bringup.scenario import params_file_text, run_record
    d.mkdir(parents=True, exist_ok=True)
    with open(d / 'run.mcap', 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2', library='tests')
        if mcap:
            w.add_metadata('mm_run', run_record(run))
        w.finish()
    if mcap:
        return d
    (d / 'run_info.json').write_text(json.dumps(run_record(run)))
    (d / 'params').mkdir(exist_ok=True)
    for n in run.nodes:
        (d / 'params' / f'{n}.yaml').write_text(params_file_text(n, run.params[n]))
    return d


#: The scenario a replay scenario's test source is a run of (default base_circle).
SOURCE_SCENARIO = {'replay_cart_estimator': 'cart_straight', 'replay_teleop': 'mm_teleop'}


def replay_sets(sc: dict, tmp: Path) -> list:
    """``--set source=DIR`` for a replay scenario (a run of :data:`SOURCE_SCENARIO`'s scenario,
    of the replay's full duration, as its source), none for any other."""
    if 'parameters_from_source' not in sc:
        return []
    from mm_bringup.scenario import load_scenario, resolve
    base = resolve(load_scenario(SOURCE_SCENARIO.get(sc['name'], 'base_circle')),
                   duration_s=float(sc['duration_s']))
    return [('source', str(write_source_run(tmp / f'source_{sc["name"]}', base)))]
