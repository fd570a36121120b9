"""``mm-bag info``: what a bag holds, laid out like ``ros2 bag info`` plus the run's record."""
from __future__ import annotations

import json
from datetime import datetime, timezone

from .bag import Bag, human_size

#: Values of the ``mm_run`` record longer than this are cut in the text output (``--json`` has all).
MAX_VALUE_CHARS = 160


def format_time(ns: int | None) -> str:
    """``<seconds> (<ISO 8601 UTC>)``; seconds with nanosecond digits (sim time in our runs)."""
    if ns is None:
        return '-'
    iso = datetime.fromtimestamp(ns // 1_000_000_000, tz=timezone.utc).strftime(
        '%Y-%m-%dT%H:%M:%S')
    return f'{ns / 1e9:.9f} ({iso}.{ns % 1_000_000_000:09d}Z)'


def qos_summary(profiles: list[dict] | None) -> str:
    """``reliable, transient_local, keep_last 1`` per distinct offered profile."""
    if not profiles:
        return 'not stored'
    from .player import policy_name
    out = []
    for p in profiles:
        hist = policy_name(p.get('history', '?'), 'history')
        depth = p.get('depth')
        text = (f"{policy_name(p.get('reliability', '?'), 'reliability')}, "
                f"{policy_name(p.get('durability', '?'), 'durability')}, "
                f"{hist}{f' {depth}' if hist == 'keep_last' else ''}")
        if text not in out:
            out.append(text)
    return '; '.join(out)


def run_record(bag: Bag) -> dict:
    """The ``mm_run`` metadata record with JSON strings decoded."""
    rec = bag.metadata.get('mm_run')
    if not rec:
        return {}
    out = {}
    for k, v in rec.items():
        try:
            out[k] = json.loads(v)
        except (TypeError, ValueError):
            out[k] = v
    return out


def info_dict(bag: Bag) -> dict:
    """Everything ``mm-bag info`` prints, as plain data (``--json``)."""
    start, end = bag.start_ns, bag.end_ns
    bi = bag.bag_info or {}
    return {
        'files': [str(f) for f in bag.files],
        'size': bag.size,
        'storage_id': 'mcap',
        'ros_distro': bi.get('ros_distro', ''),
        'profile': sorted({fi.profile for fi in bag.file_info if fi.profile}),
        'library': sorted({fi.library for fi in bag.file_info if fi.library}),
        'indexed': all(fi.indexed for fi in bag.file_info),
        'compression': sorted(set().union(*(fi.compression for fi in bag.file_info))),
        'chunks': sum(fi.chunks for fi in bag.file_info),
        'bag_compression': {'format': bi.get('compression_format', ''),
                            'mode': bi.get('compression_mode', '')},
        'duration_ns': (end - start) if start is not None else 0,
        'start_ns': start,
        'end_ns': end,
        'message_count': bag.message_count,
        'topics': [{'topic': t.topic, 'type': t.type, 'count': t.count,
                    'serialization_format': t.message_encoding, 'qos': t.qos,
                    'first_ns': t.first_ns, 'last_ns': t.last_ns}
                   for t in sorted(bag.topics.values(), key=lambda t: t.topic)],
        'custom_data': bi.get('custom_data') or {},
        'run': run_record(bag),
        'metadata_records': sorted(bag.metadata),
        'attachments': bag.attachments,
        'problems': [{'file': p.file, 'offset': p.offset, 'what': p.what} for p in bag.problems],
    }


def _cut(value) -> str:
    text = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
    if len(text) > MAX_VALUE_CHARS:
        return f'{text[:MAX_VALUE_CHARS]}... ({len(text)} chars; --json prints all)'
    return text


def format_info(d: dict) -> str:
    """The text of ``mm-bag info``."""
    w = 19
    lines = []

    def row(label, value=''):
        lines.append(f'{label + ":":<{w}}{value}')

    row('Files', d['files'][0])
    for f in d['files'][1:]:
        lines.append(' ' * w + f)
    row('Bag size', human_size(d['size']))
    row('Storage id', 'mcap' + (f" (profile {', '.join(d['profile'])})" if d['profile'] else ''))
    if d['ros_distro']:
        row('ROS Distro', d['ros_distro'])
    comp = ', '.join(d['compression']) or 'none'
    bc = d['bag_compression']
    row('Compression', f"chunks {comp} ({d['chunks']} chunks)"
        + (f"; bag {bc['format']} {bc['mode']}" if bc['format'] else ''))
    row('Indexed', 'yes' if d['indexed'] else 'no (no summary: read record by record)')
    row('Duration', f"{d['duration_ns'] / 1e9:.9f}s")
    row('Start', format_time(d['start_ns']))
    row('End', format_time(d['end_ns']))
    row('Messages', d['message_count'])
    first = True
    for t in d['topics']:
        text = (f"Topic: {t['topic']} | Type: {t['type'] or '(no schema)'} | Count: {t['count']} "
                f"| Serialization Format: {t['serialization_format']}")
        if first:
            row('Topic information', text)
            first = False
        else:
            lines.append(' ' * w + text)
        lines.append(' ' * w + f"    QoS: {qos_summary(t['qos'])}")
    if first:
        row('Topic information', '(none)')
    for k, v in d['custom_data'].items():
        row(f'Custom {k}', v)
    run = d['run']
    if run:
        row('Run', '')
        params = run.get('params')
        for k, v in run.items():
            if k == 'params':
                continue
            lines.append(f'  {k + ":":<{w - 2}}{_cut(v)}')
        if isinstance(params, dict):
            lines.append('  parameters:')
            for node, values in sorted(params.items()):
                if isinstance(values, dict):
                    lines.append(f'    {node}:')
                    for pk, pv in sorted(values.items()):
                        lines.append(f'      {pk}: {_cut(pv)}')
                else:
                    lines.append(f'    {node}: {_cut(values)}')
        elif params is not None:
            lines.append(f"  {'params:':<{w - 2}}{_cut(params)}")
    others = [m for m in d['metadata_records'] if m not in ('mm_run',)]
    if others:
        row('Metadata records', ', '.join(others))
    if d['attachments']:
        row('Attachments', '')
        for a in d['attachments']:
            lines.append(f"  {a['name']} ({a['media_type'] or 'no media type'}, "
                         f"{human_size(a['size'])})")
    if d['problems']:
        row('Problems', '')
        for p in d['problems']:
            lines.append(f"  {p['file']}: {p['what']} (at byte offset {p['offset']})")
    return '\n'.join(lines)
