"""Reading a recorded bag: one MCAP file, a run directory (``run.mcap``) or a rosbag2 directory
(``metadata.yaml`` naming its files). ROS-free.

The files are read record by record from the start (the MCAP data section), not through the
summary, so a file whose writer died (no summary, a cut last chunk) still gives every complete
record before the cut. Each problem is kept as a :class:`Problem` (file, byte offset, what is wrong)
and reading goes on where it can:

* a chunk whose data does not decompress or whose CRC does not match is skipped; the records after
  it are still read (the record framing tells where the next one starts);
* a record whose framing is broken (unknown opcode, a length beyond the end of the file) ends the
  linear read, unless the file still has its summary: then reading resumes at the next chunk the
  summary's chunk index names;
* a file cut short reports how many bytes the last record misses.

What the project's recorder stores (src/mm_bringup/mm_bringup/mcap_recorder.py): one ``ros2msg``
schema per type, one ``cdr`` channel per topic with ``offered_qos_profiles`` (rosbag2 YAML) in its
metadata, the metadata records ``mm_run`` (scenario, settings, parameters as JSON strings) and
``rosbag2`` (``serialized_metadata``), and ``metadata.yaml`` next to the file.
"""
from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import yaml

MAGIC = b'\x89MCAP0\r\n'

# MCAP record opcodes (MCAP specification)
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, \
    0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 0x07, 0x08, 0x09, 0x0A
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = \
    0x0B, 0x0C, 0x0D, 0x0E, 0x0F
OP_NAMES = {OP_HEADER: 'Header', OP_FOOTER: 'Footer', OP_SCHEMA: 'Schema', OP_CHANNEL: 'Channel',
            OP_MESSAGE: 'Message', OP_CHUNK: 'Chunk', OP_MESSAGE_INDEX: 'MessageIndex',
            OP_CHUNK_INDEX: 'ChunkIndex', OP_ATTACHMENT: 'Attachment',
            OP_ATTACHMENT_INDEX: 'AttachmentIndex', OP_STATISTICS: 'Statistics',
            OP_METADATA: 'Metadata', OP_METADATA_INDEX: 'MetadataIndex',
            OP_SUMMARY_OFFSET: 'SummaryOffset', OP_DATA_END: 'DataEnd'}
#: Record header: opcode (1 byte) and content length (uint64).
RECORD_HEADER = 9
#: Footer record plus the closing magic.
FOOTER_SIZE = RECORD_HEADER + 20 + len(MAGIC)


class BagError(Exception):
    """The bag cannot be read at all (missing, not an MCAP file, no file in the directory)."""


@dataclass(frozen=True)
class Problem:
    """Something wrong in a file; what could be read around it is still used."""

    file: str
    offset: int
    what: str

    def __str__(self) -> str:
        return f'{self.file}: {self.what} (at byte offset {self.offset})'


@dataclass
class TopicInfo:
    """One topic of the bag (channels of the same topic in several files are merged)."""

    topic: str
    type: str
    message_encoding: str = 'cdr'
    schema_encoding: str = ''
    schema_data: bytes = b''
    qos: list[dict] | None = None
    type_hash: str = ''
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None


@dataclass(slots=True)
class BagMessage:
    """One recorded message: serialized bytes and its times [ns]."""

    log_time: int
    topic: str
    data: bytes
    publish_time: int = 0
    sequence: int = 0


@dataclass
class FileInfo:
    path: Path
    size: int
    profile: str = ''
    library: str = ''
    indexed: bool = False          # the summary (footer, chunk index, statistics) is present
    compression: set[str] = field(default_factory=set)
    chunks: int = 0


def resolve_files(path: Path) -> tuple[list[Path], dict | None]:
    """The MCAP files of ``path`` and its rosbag2 bag information (``metadata.yaml``) if any."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    if path.is_file():
        meta = path.parent / 'metadata.yaml'
        info = _bag_metadata(meta) if meta.is_file() else None
        if info is not None and path.name not in _relative_paths(info):
            info = None            # a metadata.yaml of other files
        return [path], info
    meta = path / 'metadata.yaml'
    if meta.is_file():
        info = _bag_metadata(meta)
        if info is not None:
            storage = info.get('storage_identifier', 'mcap')
            if storage != 'mcap':
                raise BagError(f'{meta}: storage {storage!r} is not supported (only mcap)')
            files = [path / p for p in _relative_paths(info)]
            missing = [str(f) for f in files if not f.is_file()]
            if missing:
                raise BagError(f'{meta}: names files that do not exist: {", ".join(missing)}')
            if files:
                return files, info
    if (path / 'run.mcap').is_file():
        return [path / 'run.mcap'], None
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagError(f'{path}: no run.mcap, metadata.yaml or .mcap file in this directory')
    return files, None


def _relative_paths(info: dict) -> list[str]:
    return [str(p) for p in (info.get('relative_file_paths') or [])]


def _bag_metadata(meta: Path) -> dict | None:
    try:
        doc = yaml.safe_load(meta.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f'{meta}: not readable as YAML ({exc})') from exc
    if not isinstance(doc, dict) or not isinstance(doc.get('rosbag2_bagfile_information'), dict):
        return None
    return doc['rosbag2_bagfile_information']


def parse_qos(value) -> list[dict] | None:
    """Offered QoS profiles from a channel's ``offered_qos_profiles`` (a YAML string) or from
    metadata.yaml (a list in version 9, a YAML string before)."""
    if value is None or value == '':
        return None
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            return None
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list):
        return None
    return [p for p in value if isinstance(p, dict)] or None


class _Stream:
    """Little-endian reads from bytes (the MCAP primitive types)."""

    __slots__ = ('buf', 'pos')

    def __init__(self, buf, pos: int = 0):
        self.buf = buf
        self.pos = pos

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > len(self.buf):
            raise ValueError(f'field of {n} bytes runs past the record end')
        out = bytes(self.buf[self.pos:self.pos + n])
        self.pos += n
        return out

    def u16(self) -> int:
        return struct.unpack('<H', self.take(2))[0]

    def u32(self) -> int:
        return struct.unpack('<I', self.take(4))[0]

    def u64(self) -> int:
        return struct.unpack('<Q', self.take(8))[0]

    def string(self) -> str:
        return self.take(self.u32()).decode('utf-8')

    def str_map(self) -> dict[str, str]:
        end = self.u32() + self.pos
        out = {}
        while self.pos < end:
            k = self.string()
            out[k] = self.string()
        return out


class Bag:
    """A bag read into memory: topics, metadata records, attachments, messages, problems.

    Args:
        path: an MCAP file, a run directory or a rosbag2 directory.
        topics: keep the bytes of these topics only: a collection of names or a predicate
            ``f(topic) -> bool`` (all when None); counts cover every topic.
        with_data: keep message bytes at all (``info`` does not need them).

    Raises:
        BagError: nothing can be read (see :func:`resolve_files`; a file without the MCAP magic).
    """

    def __init__(self, path, topics=None, with_data: bool = True):
        self.path = Path(path)
        self.files, self.bag_info = resolve_files(self.path)
        self.topics: dict[str, TopicInfo] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.attachments: list[dict] = []
        self.messages: list[BagMessage] = []
        self.problems: list[Problem] = []
        self.file_info: list[FileInfo] = []
        self._keep = (topics if topics is None or callable(topics)
                      else set(topics).__contains__)
        self._with_data = with_data
        for i, f in enumerate(self.files):
            self._read_file(i, f)
        self.messages.sort(key=lambda m: m.log_time)     # stable: recorded order within a time
        self._qos_from_bag_info()

    # --- summary ---------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def start_ns(self) -> int | None:
        firsts = [t.first_ns for t in self.topics.values() if t.first_ns is not None]
        return min(firsts) if firsts else None

    @property
    def end_ns(self) -> int | None:
        lasts = [t.last_ns for t in self.topics.values() if t.last_ns is not None]
        return max(lasts) if lasts else None

    @property
    def size(self) -> int:
        return sum(fi.size for fi in self.file_info)

    def _qos_from_bag_info(self) -> None:
        if not self.bag_info:
            return
        for entry in self.bag_info.get('topics_with_message_count') or []:
            meta = (entry or {}).get('topic_metadata') or {}
            t = self.topics.get(meta.get('name'))
            if t is not None and t.qos is None:
                t.qos = parse_qos(meta.get('offered_qos_profiles'))

    # --- reading ---------------------------------------------------------------------------
    def _problem(self, f: Path, offset: int, what: str) -> None:
        self.problems.append(Problem(str(f), int(offset), what))

    def _read_file(self, index: int, f: Path) -> None:
        try:
            size = f.stat().st_size
            fh = open(f, 'rb')
        except OSError as exc:
            raise BagError(f'{f}: {exc.strerror or exc}') from exc
        with fh:
            if size == 0:
                raise BagError(f'{f}: empty file (not an MCAP file)')
            buf = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
            try:
                self._scan(index, f, buf, size)
            finally:
                buf.close()

    def _scan(self, index: int, f: Path, buf, n: int) -> None:
        fi = FileInfo(f, n)
        self.file_info.append(fi)
        if n < len(MAGIC) or buf[:len(MAGIC)] != MAGIC:
            raise BagError(f'{f}: not an MCAP file (no MCAP magic at byte offset 0)')
        self._schemas: dict[int, tuple[str, str, bytes]] = {}
        self._channels: dict[int, str] = {}
        summary = self._summary(f, buf, n)
        fi.indexed = summary is not None
        resume = sorted(summary['chunk_offsets']) if summary else []
        self._orphans: dict[int, int] = {}
        if summary:
            self._schemas.update(summary['schemas'])
            for cid, channel in summary['channels'].items():
                self._channel(index, cid, *channel)
        pos = len(MAGIC)
        while pos < n:
            if n - pos < RECORD_HEADER:
                self._problem(f, pos, f'truncated: {n - pos} byte(s) left where a record starts')
                break
            op = buf[pos]
            length = struct.unpack_from('<Q', buf, pos + 1)[0]
            start, end = pos + RECORD_HEADER, pos + RECORD_HEADER + length
            name = OP_NAMES.get(op)
            broken = None
            if name is None:
                broken = f'corrupted: unknown record opcode 0x{op:02x}'
            elif end > n:
                kind = 'truncated' if (length < (1 << 40) and op != OP_FOOTER) else 'corrupted'
                broken = (f'{kind}: {name} record declares {length} bytes, the file has '
                          f'{n - start} after its header')
            if broken:
                nxt = next((o for o in resume if o > pos), None)
                if nxt is not None:
                    self._problem(f, pos, broken + f'; resuming at the next chunk (byte {nxt}, '
                                  'from the summary\'s chunk index)')
                    pos = nxt
                    continue
                self._problem(f, pos, broken + '; records after it are not read')
                break
            try:
                self._record(index, f, fi, op, buf, start, end, pos)
            except (ValueError, UnicodeDecodeError, struct.error) as exc:
                self._problem(f, pos, f'corrupted {name} record: {exc}; skipped')
            if op == OP_FOOTER:
                break
            pos = end
        if summary:
            for m in summary['metadata']:
                self.metadata.setdefault(m[0], m[1])
        for cid, count in sorted(self._orphans.items()):
            self._problem(f, 0, f'{count} message(s) on channel {cid}, which no readable Channel '
                          'record declares; not read')

    def _summary(self, f: Path, buf, n: int) -> dict | None:
        """Schemas, channels, chunk offsets and metadata of the summary section, or None when
        the file has no (valid) footer."""
        if n < len(MAGIC) + FOOTER_SIZE or buf[n - len(MAGIC):n] != MAGIC:
            return None
        fpos = n - FOOTER_SIZE
        if buf[fpos] != OP_FOOTER or struct.unpack_from('<Q', buf, fpos + 1)[0] != 20:
            return None
        summary_start = struct.unpack_from('<Q', buf, fpos + RECORD_HEADER)[0]
        if not summary_start:
            return {'schemas': {}, 'channels': {}, 'chunk_offsets': [], 'metadata': []}
        if summary_start >= fpos:
            return None
        out = {'schemas': {}, 'channels': {}, 'chunk_offsets': [], 'metadata': []}
        pos = summary_start
        try:
            while pos < fpos:
                op = buf[pos]
                length = struct.unpack_from('<Q', buf, pos + 1)[0]
                s = _Stream(buf[pos + RECORD_HEADER:pos + RECORD_HEADER + length])
                if pos + RECORD_HEADER + length > fpos:
                    return None
                if op == OP_SCHEMA:
                    sid, name, enc = s.u16(), s.string(), s.string()
                    out['schemas'][sid] = (name, enc, s.take(s.u32()))
                elif op == OP_CHANNEL:
                    cid, sid = s.u16(), s.u16()
                    topic, menc = s.string(), s.string()
                    out['channels'][cid] = (sid, topic, menc, s.str_map())
                elif op == OP_CHUNK_INDEX:
                    s.u64(), s.u64()
                    out['chunk_offsets'].append(s.u64())
                elif op == OP_METADATA_INDEX:
                    off = s.u64()
                    mlen = s.u64()
                    ms = _Stream(buf[off + RECORD_HEADER:off + mlen + RECORD_HEADER])
                    try:
                        out['metadata'].append((ms.string(), ms.str_map()))
                    except ValueError:
                        pass
                pos += RECORD_HEADER + length
        except (ValueError, struct.error, UnicodeDecodeError, IndexError):
            return None
        return out

    def _channel(self, index: int, cid: int, sid: int, topic: str, menc: str,
                 meta: dict[str, str]) -> None:
        self._channels[cid] = topic
        name, senc, sdata = self._schemas.get(sid, ('', '', b''))
        t = self.topics.get(topic)
        if t is None:
            t = self.topics[topic] = TopicInfo(topic, name, menc, senc, sdata)
        if t.qos is None:
            t.qos = parse_qos(meta.get('offered_qos_profiles'))
        if not t.type_hash:
            t.type_hash = meta.get('topic_type_hash', '')
        if not t.type and name:
            t.type, t.schema_encoding, t.schema_data = name, senc, sdata

    def _record(self, index, f, fi: FileInfo, op: int, buf, start: int, end: int,
                offset: int) -> None:
        if op == OP_CHUNK:
            self._chunk(index, f, fi, _Stream(buf[start:end]), offset)
            return
        if op not in (OP_HEADER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_METADATA, OP_ATTACHMENT):
            return
        self._inner(index, f, fi, op, _Stream(buf[start:end]), offset)

    def _inner(self, index, f, fi: FileInfo, op: int, s: _Stream, offset: int) -> None:
        if op == OP_MESSAGE:
            cid, seq, log_time, pub_time = s.u16(), s.u32(), s.u64(), s.u64()
            topic = self._channels.get(cid)
            if topic is None:
                self._orphans[cid] = self._orphans.get(cid, 0) + 1
                return
            t = self.topics[topic]
            t.count += 1
            t.first_ns = log_time if t.first_ns is None else min(t.first_ns, log_time)
            t.last_ns = log_time if t.last_ns is None else max(t.last_ns, log_time)
            if self._with_data and (self._keep is None or self._keep(topic)):
                self.messages.append(BagMessage(log_time, topic, bytes(s.buf[s.pos:]), pub_time,
                                                seq))
        elif op == OP_SCHEMA:
            sid, name, enc = s.u16(), s.string(), s.string()
            self._schemas[sid] = (name, enc, s.take(s.u32()))
        elif op == OP_CHANNEL:
            cid, sid = s.u16(), s.u16()
            topic, menc = s.string(), s.string()
            self._channel(index, cid, sid, topic, menc, s.str_map())
        elif op == OP_HEADER:
            fi.profile, fi.library = s.string(), s.string()
        elif op == OP_METADATA:
            name = s.string()
            self.metadata[name] = s.str_map()
        elif op == OP_ATTACHMENT:
            log_time, create_time = s.u64(), s.u64()
            name, media = s.string(), s.string()
            size = s.u64()
            self.attachments.append({'name': name, 'media_type': media, 'size': size,
                                     'log_time': log_time, 'create_time': create_time,
                                     'file': str(f)})

    def _chunk(self, index, f, fi: FileInfo, s: _Stream, offset: int) -> None:
        s.u64(), s.u64()                      # message start/end time
        usize, ucrc = s.u64(), s.u32()
        compression = s.string()
        data = s.take(s.u64())
        fi.chunks += 1
        fi.compression.add(compression or 'none')
        try:
            if compression == 'zstd':
                import zstandard
                raw = zstandard.ZstdDecompressor().decompress(data, max_output_size=usize)
            elif compression == 'lz4':
                import lz4.frame
                raw = lz4.frame.decompress(data)
            elif compression == '':
                raw = data
            else:
                raise ValueError(f'unsupported compression {compression!r}')
        except ImportError as exc:
            raise ValueError(f'{compression} chunk, but {exc.name} is not installed') from exc
        except Exception as exc:  # noqa: BLE001 - zstd/lz4 raise their own error types
            if isinstance(exc, ValueError) and 'unsupported' in str(exc):
                raise
            raise ValueError(f'{compression} data does not decompress ({exc})') from exc
        if len(raw) != usize:
            raise ValueError(f'decompressed to {len(raw)} bytes, the chunk says {usize}')
        if ucrc and zlib.crc32(raw) != ucrc:
            raise ValueError('CRC of the decompressed data does not match')
        pos = 0
        n = len(raw)
        while pos < n:
            if n - pos < RECORD_HEADER:
                raise ValueError(f'{n - pos} stray bytes at the end of the chunk')
            op = raw[pos]
            length = struct.unpack_from('<Q', raw, pos + 1)[0]
            if pos + RECORD_HEADER + length > n:
                raise ValueError(f'record at chunk byte {pos} runs past the chunk end')
            if op in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
                self._inner(index, f, fi, op,
                            _Stream(memoryview(raw)[pos + RECORD_HEADER:pos + RECORD_HEADER
                                                    + length]), offset)
            pos += RECORD_HEADER + length


def human_size(n: int) -> str:
    """Bytes as rosbag2 prints them (KiB, MiB, ...)."""
    v = float(n)
    for unit in ('B', 'KiB', 'MiB', 'GiB', 'TiB'):
        if v < 1024 or unit == 'TiB':
            return f'{v:.0f} {unit}' if unit == 'B' else f'{v:.1f} {unit}'
        v /= 1024
    return f'{n} B'


