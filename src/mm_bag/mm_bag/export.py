"""``mm-bag export``: one CSV file per topic, message fields flattened.

Columns: ``log_time`` (the record's log time [s], nanosecond digits), ``stamp`` (header stamp [s],
for messages with a ``header``), then every field: nested fields dotted (``pose.position.x``),
array elements indexed (``position.0``). A topic whose arrays change length gets the union of the
columns; a cell a message does not have stays empty. Messages are decoded from the schema stored
in the file (mcap_ros2), so a type this installation does not have still exports; without a stored
schema the installed Python message class is used.
"""
from __future__ import annotations

import array
import csv
import importlib
from pathlib import Path

from .bag import Bag, BagMessage, TopicInfo


class DecodeError(Exception):
    """A topic's messages cannot be decoded (no schema and no installed type)."""


def message_class(type_name: str):
    """``pkg/msg/Type`` -> the installed Python message class (ImportError/AttributeError/
    ValueError when there is none)."""
    pkg, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def decoder_for(t: TopicInfo):
    """A function CDR bytes -> message object for the topic."""
    if t.message_encoding != 'cdr':
        raise DecodeError(f'{t.topic}: message encoding {t.message_encoding!r} (only cdr)')
    if t.schema_data and t.schema_encoding == 'ros2msg':
        from mcap.records import Schema
        from mcap_ros2.decoder import DecoderFactory
        dec = DecoderFactory().decoder_for('cdr', Schema(id=1, name=t.type, encoding='ros2msg',
                                                          data=t.schema_data))
        if dec is not None:
            return dec
    try:
        cls = message_class(t.type)
    except (ImportError, AttributeError, ValueError) as exc:
        raise DecodeError(f'{t.topic}: type {t.type or "(none)"} has no stored schema and is not '
                          f'installed ({exc})') from exc
    from rclpy.serialization import deserialize_message
    return lambda data: deserialize_message(data, cls)


def _fields(msg) -> list[str] | None:
    get = getattr(msg, 'get_fields_and_field_types', None)
    if get is not None:
        return list(get())
    slots = getattr(type(msg), '__slots__', None)
    if slots and not isinstance(msg, (str, bytes)):
        return [s for s in slots if not s.startswith('_')]
    return None


def flatten(msg, prefix: str = '', out: dict | None = None) -> dict:
    """``{'header.stamp.sec': 1, 'position.0': 0.5, ...}`` for a (nested) message."""
    out = {} if out is None else out
    names = _fields(msg)
    if names is not None:
        for n in names:
            flatten(getattr(msg, n), f'{prefix}{n}.', out)
        return out
    key = prefix[:-1]
    if isinstance(msg, (list, tuple, array.array, bytes, bytearray)) or (
            hasattr(msg, 'tolist') and hasattr(msg, 'shape')):
        for i, v in enumerate(msg):
            flatten(v, f'{prefix}{i}.', out)
        return out
    if hasattr(msg, 'item') and hasattr(msg, 'dtype'):        # numpy scalar
        msg = msg.item()
    out[key] = msg
    return out


def seconds(ns: int) -> str:
    """Nanoseconds as exact decimal seconds."""
    sign = '-' if ns < 0 else ''
    ns = abs(int(ns))
    return f'{sign}{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}'


def csv_name(topic: str) -> str:
    """``/sim/ground_truth/base_pose`` -> ``sim__ground_truth__base_pose.csv`` ('__' cannot occur
    in a ROS name, so the mapping is unambiguous)."""
    return topic.strip('/').replace('/', '__') + '.csv'


def topic_rows(t: TopicInfo, messages: list[BagMessage]) -> tuple[list[str], list[dict]]:
    """Column names and rows of one topic."""
    dec = decoder_for(t)
    rows = []
    columns: dict[str, None] = {'log_time': None}
    for m in messages:
        msg = dec(m.data)
        row = {'log_time': seconds(m.log_time)}
        header = getattr(msg, 'header', None)
        stamp = getattr(header, 'stamp', None)
        if stamp is not None and hasattr(stamp, 'sec'):
            row['stamp'] = seconds(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))
            columns.setdefault('stamp', None)
        for k, v in flatten(msg).items():
            row[k] = v
            columns.setdefault(k, None)
        rows.append(row)
    return list(columns), rows


def export_csv(bag: Bag, out_dir: Path, topics: list[str] | None = None,
               log=print) -> dict[str, Path]:
    """Write ``<out_dir>/<topic>.csv`` for each topic (all when ``topics`` is None); returns
    topic -> file. A topic that cannot be decoded is reported through ``log`` and skipped."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    wanted = sorted(bag.topics) if topics is None else list(topics)
    by_topic: dict[str, list[BagMessage]] = {t: [] for t in wanted}
    for m in bag.messages:
        if m.topic in by_topic:
            by_topic[m.topic].append(m)
    written = {}
    for topic in wanted:
        t = bag.topics.get(topic)
        if t is None:
            log(f'{topic}: not in the bag; skipped')
            continue
        try:
            columns, rows = topic_rows(t, by_topic[topic])
        except DecodeError as exc:
            log(f'{exc}; skipped')
            continue
        except Exception as exc:  # noqa: BLE001 - a message that does not match its schema
            log(f'{topic}: a message does not decode with type {t.type} ({exc}); skipped')
            continue
        path = out_dir / csv_name(topic)
        with open(path, 'w', newline='') as f:
            w = csv.DictWriter(f, fieldnames=columns, restval='', extrasaction='ignore')
            w.writeheader()
            w.writerows(rows)
        written[topic] = path
    return written
