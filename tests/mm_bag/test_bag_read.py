"""mm-bag info/export on bags written by the project's recorder and by rosbags; truncated and
corrupted files; the command line's exit statuses and one-line errors."""
import csv
import json
import struct

import pytest

from bag_samples import N, RUN_RECORD, T0, write_ours
from mm_bag.bag import Bag, BagError
from mm_bag.cli import main
from mm_bag.export import csv_name, export_csv
from mm_bag.info import format_info, info_dict

COUNTS = {'/clock': N, '/joint_states': N, '/sim/ground_truth/base_pose': N // 5, '/estop': 1}
TYPES = {'/clock': 'rosgraph_msgs/msg/Clock', '/joint_states': 'sensor_msgs/msg/JointState',
         '/sim/ground_truth/base_pose': 'geometry_msgs/msg/PoseStamped',
         '/estop': 'std_msgs/msg/Bool'}
END = T0 + (N - 1) * 10_000_000


def _check_bag(bag: Bag):
    assert bag.problems == []
    assert {t: i.count for t, i in bag.topics.items()} == COUNTS
    assert {t: i.type for t, i in bag.topics.items()} == TYPES
    assert (bag.start_ns, bag.end_ns) == (T0, END)
    assert [m.log_time for m in bag.messages] == sorted(m.log_time for m in bag.messages)
    assert len(bag.messages) == sum(COUNTS.values())
    qos = bag.topics['/estop'].qos
    assert qos and all(str(p['durability']).lower() in ('transient_local', '1') for p in qos)


@pytest.mark.parametrize('which', ['file', 'run_dir'])
def test_info_on_our_recording(our_bag, which, capsys):
    """Counts, types, start/end, QoS, zstd chunks, the run record with its parameters."""
    path = our_bag / 'run.mcap' if which == 'file' else our_bag
    bag = Bag(path)
    _check_bag(bag)
    d = info_dict(bag)
    assert d['compression'] == ['zstd'] and d['chunks'] > 1 and d['indexed']
    assert d['duration_ns'] == END - T0 and d['message_count'] == sum(COUNTS.values())
    assert d['run']['scenario'] == 'unit_bag'
    assert d['run']['params']['sim_bridge']['clock_rate_hz'] == 100.0
    text = format_info(d)
    assert 'Topic: /joint_states | Type: sensor_msgs/msg/JointState | Count: 50' in text
    assert 'reliable, transient_local, keep_last 1' in text          # /estop's stored QoS
    assert 'Start:             1.000000000 (1970-01-01T00:00:01.000000000Z)' in text
    assert 'Duration:          0.490000000s' in text
    assert 'clock_rate_hz: 100.0' in text and 'scenario:        unit_bag' in text

    assert main(['info', str(path)]) == 0
    assert f'Messages:          {sum(COUNTS.values())}' in capsys.readouterr().out
    assert main(['info', str(path), '--json']) == 0
    j = json.loads(capsys.readouterr().out)
    assert j['run']['seed'] == 7 and j['topics'][0]['topic'] == '/clock'


def test_info_on_a_rosbags_bag(rosbags_bag):
    """A rosbag2 directory written by rosbags (metadata.yaml + its .mcap) reads the same."""
    bag = Bag(rosbags_bag)
    assert bag.files[0].parent == rosbags_bag and bag.bag_info is not None
    _check_bag(bag)
    assert info_dict(bag)['run'] == {}
    assert 'Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 50' in format_info(
        info_dict(bag))


def _read_csv(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize('source', ['ours', 'rosbags'])
def test_export_csv(our_bag, rosbags_bag, source, tmp_path, capsys):
    """One CSV per topic: log_time, stamp, dotted fields, indexed arrays; same from both
    writers."""
    path = our_bag if source == 'ours' else rosbags_bag
    out = tmp_path / f'csv_{source}'
    assert main(['export', str(path), '--topics', '/joint_states',
                 '/sim/ground_truth/base_pose', '/clock', '--csv', str(out)]) == 0
    assert '/joint_states -> ' in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [csv_name('/joint_states'), csv_name('/sim/ground_truth/base_pose'),
         csv_name('/clock')])
    js = _read_csv(out / 'joint_states.csv')
    assert len(js) == N
    assert list(js[0])[:4] == ['log_time', 'stamp', 'header.stamp.sec', 'header.stamp.nanosec']
    assert {'name.0', 'name.1', 'position.0', 'position.1', 'velocity.1',
            'header.frame_id'} <= set(js[0])
    assert not any(k.startswith('effort') for k in js[0])               # empty array
    row = js[7]
    assert row['log_time'] == '1.070000000' and row['stamp'] == '1.070000000'
    assert float(row['position.0']) == pytest.approx(0.07)
    assert float(row['position.1']) == pytest.approx(-0.14)
    assert row['name.1'] == 'joint2' and row['header.frame_id'] == 'base'
    pose = _read_csv(out / 'sim__ground_truth__base_pose.csv')
    assert len(pose) == N // 5 and float(pose[1]['pose.position.x']) == pytest.approx(0.5)
    clock = _read_csv(out / 'clock.csv')
    assert 'stamp' not in clock[0] and clock[-1]['clock.nanosec'] == '490000000'


def test_export_all_topics_by_default(our_bag, tmp_path):
    written = export_csv(Bag(our_bag), tmp_path / 'all', log=lambda _: None)
    assert set(written) == set(COUNTS)
    assert _read_csv(written['/estop'])[0]['data'] == 'True'


def _chunk_offsets(path):
    """Byte offsets of the top-level Chunk records (walking the data section)."""
    data = path.read_bytes()
    pos, out = 8, []
    while pos < len(data):
        op = data[pos]
        length = struct.unpack_from('<Q', data, pos + 1)[0]
        if op == 0x06:
            out.append(pos)
        if op == 0x02:
            break
        pos += 9 + length
    return out


def test_truncated_file_lists_and_plays_what_is_readable(our_bag, capsys):
    """A file cut in the middle of a chunk (the writer died): a clear problem naming the file,
    the byte offset and what is missing; every complete chunk before it is read."""
    f = our_bag / 'run.mcap'
    chunks = _chunk_offsets(f)
    assert len(chunks) >= 4
    cut = chunks[3] + 40
    f.write_bytes(f.read_bytes()[:cut])
    (our_bag / 'metadata.yaml').unlink()
    bag = Bag(f)
    assert len(bag.problems) == 1
    p = bag.problems[0]
    assert p.file == str(f) and p.offset == chunks[3] and 'truncated' in p.what
    assert 'Chunk record declares' in p.what
    assert 0 < len(bag.messages) < sum(COUNTS.values())
    assert bag.messages[0].log_time == T0
    assert not info_dict(bag)['indexed']
    # the command line: exit 0, the problem on stderr in one line, the topics still listed
    assert main(['info', str(f)]) == 0
    out, err = capsys.readouterr()
    assert f'{f}: truncated' in err and f'at byte offset {chunks[3]}' in err
    assert 'Topic: /joint_states' in out and 'Problems:' in out


@pytest.mark.parametrize('cut', [7, 20])
def test_file_cut_in_its_header(our_bag, cut, capsys):
    """Fewer bytes than the magic: not an MCAP file (exit 1); a cut header record: a problem."""
    f = our_bag / 'run.mcap'
    f.write_bytes(f.read_bytes()[:cut])
    if cut < 8:
        with pytest.raises(BagError, match='not an MCAP file'):
            Bag(f)
        assert main(['info', str(f)]) == 1
        assert capsys.readouterr().err.strip().count('\n') == 0
    else:
        bag = Bag(f)
        assert bag.messages == [] and 'truncated' in bag.problems[0].what


def test_corrupted_chunk_is_skipped_and_the_rest_read(our_bag, capsys):
    """Bytes overwritten inside one chunk's compressed data: that chunk is reported (file,
    offset, why) and skipped; the chunks after it are still read."""
    f = our_bag / 'run.mcap'
    chunks = _chunk_offsets(f)
    data = bytearray(f.read_bytes())
    k = chunks[1] + 9 + 60
    data[k:k + 16] = b'\xff' * 16
    f.write_bytes(bytes(data))
    bag = Bag(f)
    assert len(bag.problems) == 1
    p = bag.problems[0]
    assert p.offset == chunks[1] and 'corrupted Chunk record' in p.what and 'skipped' in p.what
    full = write_ours(our_bag.parent / 'intact')
    total = len(Bag(full).messages)
    assert 0 < len(bag.messages) < total
    assert bag.messages[-1].log_time == END       # the last chunk was read
    assert main(['info', str(f)]) == 0
    assert f'at byte offset {chunks[1]}' in capsys.readouterr().err


def test_broken_framing_resumes_at_the_next_indexed_chunk(our_bag):
    """A record header overwritten (unknown opcode): with the summary intact, reading resumes at
    the next chunk of the chunk index."""
    f = our_bag / 'run.mcap'
    chunks = _chunk_offsets(f)
    data = bytearray(f.read_bytes())
    data[chunks[1]] = 0x77
    f.write_bytes(bytes(data))
    bag = Bag(f)
    assert any('unknown record opcode 0x77' in p.what and 'resuming' in p.what
               and p.offset == chunks[1] for p in bag.problems)
    assert bag.messages[-1].log_time == END


def test_unknown_type_is_listed_and_exported_from_its_schema(tmp_path):
    """A type this installation does not have: info lists it; export decodes it from the
    stored schema."""
    from mcap.writer import Writer
    f = tmp_path / 'unknown.mcap'
    with open(f, 'wb') as fh:
        w = Writer(fh)
        w.start(profile='ros2', library='test')
        sid = w.register_schema('acme_msgs/msg/Gizmo', 'ros2msg', b'int32 a\nfloat64[] b\n')
        cid = w.register_channel('/gizmo', 'cdr', sid)
        # CDR little endian: int32 a, uint32 length of b, then the doubles (8-aligned)
        body = struct.pack('<i', 5) + struct.pack('<I', 2) + struct.pack('<dd', 1.5, 2.5)
        w.add_message(cid, log_time=10, publish_time=10, data=b'\x00\x01\x00\x00' + body)
        w.finish()
    bag = Bag(f)
    assert bag.topics['/gizmo'].type == 'acme_msgs/msg/Gizmo' and bag.problems == []
    rows = _read_csv(export_csv(bag, tmp_path / 'csv', log=print)['/gizmo'])
    assert rows == [{'log_time': '0.000000010', 'a': '5', 'b.0': '1.5', 'b.1': '2.5'}]


def test_command_line_errors(tmp_path, capsys):
    """Missing file, not an MCAP file, bad arguments: one line each, status 1 or 2."""
    assert main(['info', str(tmp_path / 'nope.mcap')]) == 1
    assert 'no such file' in capsys.readouterr().err
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'this is not an mcap file at all')
    assert main(['info', str(junk)]) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and str(junk) in err and 'no MCAP magic' in err
    (tmp_path / 'empty').mkdir()
    assert main(['info', str(tmp_path / 'empty')]) == 1
    assert 'no run.mcap' in capsys.readouterr().err
    for argv in (['play', 'x', '--rate', '0'], ['play', 'x', '--rate', 'fast'],
                 ['play', 'x', '--clock', '-1'], ['frobnicate'], ['export', 'x']):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2, argv
        assert capsys.readouterr().err.strip().count('\n') == 0, argv
    bad = tmp_path / 'qos.yaml'
    bad.write_text('/a: {reliability: sometimes}\n')
    assert main(['play', str(junk), '--qos-profile-overrides-path', str(bad)]) == 2
    assert "reliability 'sometimes'" in capsys.readouterr().err
    assert main(['play', str(junk), '--exclude', '(']) == 2
    assert main(['play', str(junk), '--remap', 'nothing']) == 2
    capsys.readouterr()
    assert main(['play', str(junk), '--qos-profile-overrides-path',
                 str(tmp_path / 'missing.yaml')]) == 1
    assert 'missing.yaml' in capsys.readouterr().err


def test_run_record_is_the_one_the_recorder_stored(our_bag):
    bag = Bag(our_bag, with_data=False)
    assert bag.messages == [] and bag.metadata['mm_run'] == RUN_RECORD
    assert 'rosbag2' in bag.metadata


def test_a_rosbags_bag_plays_the_same_schedule_and_qos_as_ours(our_bag, rosbags_bag):
    """The player's schedule of the two files of the same messages (topic and log time of every
    message, in order, and where its payload deserializes, the same message) and each topic's
    playback QoS are equal: a rosbags-written bag plays like one of ours."""
    from rclpy.serialization import deserialize_message
    from mm_bag.export import message_class
    from mm_bag.player import PlayerCore, playback_qos
    bags = [Bag(our_bag), Bag(rosbags_bag)]
    cores = [PlayerCore(b.messages, bag_start_ns=b.start_ns) for b in bags]
    sched = [[(i.topic, i.log_time) for i in c.items] for c in cores]
    assert sched[0] == sched[1] and len(sched[0]) == sum(COUNTS.values())
    for a, b in zip(*(c.items for c in cores)):
        cls = message_class(bags[0].topics[a.topic].type)
        assert deserialize_message(a.data, cls) == deserialize_message(b.data, cls), a.topic
    assert {t: playback_qos(t, i.qos) for t, i in bags[0].topics.items()} == \
        {t: playback_qos(t, i.qos) for t, i in bags[1].topics.items()}
