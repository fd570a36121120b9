"""A recorded run a replay scenario plays from: its recording, duration and node parameters.

ROS-free. A replay scenario (``parameters_from_source: [node, ...]``, docs/mm_bringup.md
"Replaying a recording into a node") names a recorded run in its setting ``source``: a run
directory of ``mm-scenario run`` (holding ``run.mcap``) or such an ``.mcap`` file. What the run
was is read from the recording's ``mm_run`` metadata record (the resolved parameters of every
node and the duration; the file alone is enough), else from the directory's
``params/<node>.yaml`` and ``run_info.json`` the runner wrote next to it.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import yaml

from .errors import ScenarioError

#: The scenario setting that names the source run.
SOURCE_SETTING = 'source'
#: The scenario key listing the nodes whose parameters come from the source run.
KEY = 'parameters_from_source'


@dataclass(frozen=True)
class SourceRun:
    """What a replay needs to know of the run it plays.

    Attributes:
        path: the source as given, made absolute (a run directory or an ``.mcap`` file).
        mcap: the recording.
        scenario: the recorded run's scenario name ('' when not recorded).
        duration_s: its recorded duration [sim s].
        params: ``{node: {param: value}}``, the resolved parameters each node ran with.
    """

    path: Path
    mcap: Path
    scenario: str
    duration_s: float
    params: dict

    def node_params(self, node: str) -> dict:
        """The parameters ``node`` ran with.

        Raises:
            ScenarioError: the run had no such node (lists its nodes).
        """
        if node not in self.params:
            raise ScenarioError(f'source {self.path} (scenario {self.scenario or "?"}) has no '
                                f'node {node!r}; its nodes: '
                                f'{", ".join(sorted(self.params)) or "(none)"}')
        return dict(self.params[node])


def recording_of(source: Path) -> Path:
    """The ``.mcap`` file of a source (the file itself, or ``<dir>/run.mcap``).

    Raises:
        ScenarioError: the source does not exist or holds no ``run.mcap``.
    """
    if not source.exists():
        raise ScenarioError(f'source {source}: no such file or directory (a run directory of '
                            'mm-scenario run, or its run.mcap)')
    if source.is_file():
        return source
    if not (source / 'run.mcap').is_file():
        raise ScenarioError(f'source {source}: no run.mcap in this directory (a run directory '
                            'of mm-scenario run)')
    return source / 'run.mcap'


def load_source_run(source: str | Path) -> SourceRun:
    """Read a source run (see the module docstring).

    Raises:
        ScenarioError: no source given, it does not exist, its recording cannot be read, or
            neither the recording nor the directory says what ran.
    """
    if not str(source).strip():
        raise ScenarioError(f'the setting {SOURCE_SETTING} is empty; give --set '
                            f'{SOURCE_SETTING}=DIR (a run directory of mm-scenario run)')
    path = Path(source).expanduser().resolve()
    mcap = recording_of(path)
    rec = _mcap_record(mcap)
    if rec is None:
        rec = _directory_record(mcap.parent)
    if rec is None:
        raise ScenarioError(f'source {path}: {mcap.name} has no mm_run record and '
                            f'{mcap.parent} has no run_info.json (not a run of mm-scenario)')
    try:
        params = rec['params'] if isinstance(rec['params'], dict) else json.loads(rec['params'])
        duration = float(rec['duration_s'])
    except (KeyError, TypeError, ValueError) as exc:
        raise ScenarioError(f'source {path}: its run record lacks params or duration_s '
                            f'({type(exc).__name__}: {exc})') from exc
    params = {n: dict(p) for n, p in params.items()}
    for n, p in _params_files(mcap.parent).items():
        params.setdefault(n, p)
    return SourceRun(path, mcap, str(rec.get('scenario', '')), duration, params)


def _mcap_record(mcap: Path) -> dict | None:
    from .mcap_recorder import read_metadata_record
    try:
        return read_metadata_record(mcap, 'mm_run')
    except Exception as exc:  # noqa: BLE001 - the mcap reader raises its own error types
        raise ScenarioError(f'source {mcap}: not a readable MCAP file '
                            f'({type(exc).__name__}: {exc})') from exc


def _directory_record(d: Path) -> dict | None:
    info = d / 'run_info.json'
    if not info.is_file():
        return None
    try:
        return json.loads(info.read_text())
    except (OSError, ValueError) as exc:
        raise ScenarioError(f'source {info}: not readable as JSON ({exc})') from exc


def _params_files(d: Path) -> dict[str, dict]:
    """``{node: params}`` of ``<d>/params/<node>.yaml`` (the files the nodes were started with)."""
    out = {}
    for f in sorted((d / 'params').glob('*.yaml')):
        try:
            doc = yaml.safe_load(f.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ScenarioError(f'source {f}: not a parameter file ({exc})') from exc
        section = doc.get(f.stem) if isinstance(doc, dict) else None
        if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
            out[f.stem] = dict(section['ros__parameters'])
    return out
