from pathlib import Path

import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.core.types import DepthSample, ImuSample
from model_aided_nav.io import bagio
from model_aided_nav.io.bagio import BagError, BagReader, BagWriter, jazzy_typestore
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg

KIT = ad.bag_kit()


def imu(t):
    return ad.imu_to_msg(KIT, ImuSample(t=t, omega_ib_b=np.zeros(3),
                                        f_ib_b=np.array([0.0, 0.0, -9.81])), 'imu')


def write_small_bag(path, storage='mcap', n=50):
    """IMU at 10 Hz and pressure at 1 Hz, receive time 20 ms after the stamp."""
    with BagWriter(path, storage=storage) as bag:
        for i in range(n):
            t = 100.0 + 0.1 * i
            bag.write('imu/data_raw', ad.sec_to_ns(t + 0.02), imu(t))
            if i % 10 == 0:
                bag.write('/pressure', ad.sec_to_ns(t + 0.02), ad.depth_to_pressure(
                    KIT, DepthSample(t=t, depth=5.0), 'pressure'))
    return path


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_round_trip_in_receive_order(tmp_path, storage):
    path = write_small_bag(tmp_path / 'small', storage)
    with BagReader(path) as bag:
        assert bag.topics['/imu/data_raw'].count == 50
        assert bag.topics['/pressure'].msgtype == 'sensor_msgs/msg/FluidPressure'
        records = list(bag.records({'imu/data_raw': 'sensor_msgs/msg/Imu', 'pressure': None}))
    assert len(records) == 55
    recv = [r.t_recv_ns for r in records]
    assert recv == sorted(recv)
    assert all(r.t_recv_ns - r.t_stamp_ns == 20_000_000 for r in records)
    sample = ad.imu_from_msg(records[0].msg)
    np.testing.assert_allclose(sample.f_ib_b, [0.0, 0.0, -9.81])


def test_raw_records_are_the_bytes_with_their_stamp(tmp_path):
    path = write_small_bag(tmp_path / 'small')
    with BagReader(path) as bag:
        messages = list(bag.records(['imu/data_raw', 'pressure']))
        raw = list(bag.records(['imu/data_raw', 'pressure'], raw=['imu/data_raw']))
    assert [(r.topic, r.t_recv_ns, r.t_stamp_ns) for r in raw] == \
        [(r.topic, r.t_recv_ns, r.t_stamp_ns) for r in messages]
    for m, r in zip(messages, raw, strict=True):
        if r.topic == '/imu/data_raw':
            assert r.msg == bytes(jazzy_typestore().serialize_cdr(m.msg, 'sensor_msgs/msg/Imu'))
        else:
            assert r.msg == m.msg
    with BagWriter(tmp_path / 'notes') as bag:
        bag.write('notes', 1, KIT.new('std_msgs/msg/String', data='no header'))
    with BagReader(tmp_path / 'notes') as bag, pytest.raises(BagError, match='notes.*no header'):
        next(bag.records(['notes'], raw=['notes']))


def test_bare_storage_file_and_time_window(tmp_path):
    path = write_small_bag(tmp_path / 'small')
    mcap = next(path.glob('*.mcap'))
    with BagReader(mcap) as bag:
        records = list(bag.records(['imu/data_raw'], start_ns=ad.sec_to_ns(101.0),
                                   stop_ns=ad.sec_to_ns(102.0)))
    assert len(records) == 10


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(BagError, match=r'nothere: no such bag$'):
        BagReader(tmp_path / 'nothere')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_truncated_bag_is_one_line_error(tmp_path, storage):
    path = write_small_bag(tmp_path / 'cut', storage, n=2000)
    data_file = next(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
    data = data_file.read_bytes()
    data_file.write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError) as err:
        with BagReader(path) as bag:
            list(bag.records(['imu/data_raw']))
    message = str(err.value)
    assert '\n' not in message and str(path) in message and 'truncated' in message


def test_wrong_type_is_named(tmp_path):
    path = tmp_path / 'wrong'
    with BagWriter(path) as bag:
        bag.write('imu/data_raw', 1, ad.depth_to_pressure(KIT, DepthSample(t=0.0, depth=1.0), ''))
    with BagReader(path) as bag:
        with pytest.raises(BagError, match=r'topic /imu/data_raw has type '
                                           r'sensor_msgs/msg/FluidPressure, expected '
                                           r'sensor_msgs/msg/Imu'):
            bag.check({'imu/data_raw': 'sensor_msgs/msg/Imu'})
        with pytest.raises(BagError, match='required topic /fix'):
            bag.check({'fix': 'sensor_msgs/msg/NavSatFix'}, required={'fix'})
        assert bag.check({'fix': 'sensor_msgs/msg/NavSatFix'}) == ['fix']


def test_custom_types_elsewhere_in_the_log_do_not_matter(tmp_path):
    """A vehicle log holds its own messages too; only the requested topics are decoded."""
    path = tmp_path / 'custom'
    store = jazzy_typestore()
    store.register(get_types_from_msg('float64 battery_v\n', 'vehicle_msgs/msg/Power'))
    power = store.types['vehicle_msgs/msg/Power']
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c_imu = w.add_connection('/imu/data_raw', 'sensor_msgs/msg/Imu', typestore=store)
        c_pow = w.add_connection('/power', 'vehicle_msgs/msg/Power', typestore=store)
        c_bad = w.add_connection('/opaque', 'vehicle_msgs/msg/Opaque', msgdef='',
                                 rihs01='RIHS01_' + '0' * 64)
        w.write(c_imu, 1, store.serialize_cdr(imu(0.0), 'sensor_msgs/msg/Imu'))
        w.write(c_pow, 2, store.serialize_cdr(power(battery_v=24.5), 'vehicle_msgs/msg/Power'))
        w.write(c_bad, 3, b'\x00\x01\x00\x00')
    with BagReader(path) as bag:
        assert len(list(bag.records(['imu/data_raw']))) == 1
        (record,) = bag.records(['/power'])
        assert record.msg.battery_v == 24.5 and record.t_stamp_ns is None
        with pytest.raises(BagError, match='topic /opaque has unknown message type '
                                           'vehicle_msgs/msg/Opaque'):
            list(bag.records(['/opaque']))


def test_writer_leaves_nothing_on_error(tmp_path):
    path = tmp_path / 'out'
    with pytest.raises(RuntimeError):
        with BagWriter(path) as bag:
            bag.write('imu/data_raw', 1, imu(0.0))
            raise RuntimeError('the run failed half way')
    assert list(tmp_path.iterdir()) == []


def test_writer_refuses_to_overwrite_and_checks_types(tmp_path):
    path = write_small_bag(tmp_path / 'exists')
    with pytest.raises(BagError, match='already exists'):
        BagWriter(path)
    with pytest.raises(BagError, match='parent folder'):
        BagWriter(tmp_path / 'no' / 'such' / 'dir')
    with pytest.raises(BagError, match='topic /imu/data_raw is sensor_msgs/msg/Imu'):
        with BagWriter(tmp_path / 'mixed') as bag:
            bag.write('imu/data_raw', 1, imu(0.0))
            bag.write('imu/data_raw', 2, ad.string_msg(KIT, 'x'))
    assert not (tmp_path / 'mixed').exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ['exists']


def test_declared_topic_without_messages_is_in_the_bag(tmp_path):
    path = tmp_path / 'declared'
    with BagWriter(path) as bag:
        bag.add_topic('nav/fix', 'sensor_msgs/msg/NavSatFix')
        bag.write('imu/data_raw', 1, imu(0.0))
    with BagReader(Path(path)) as bag:
        assert bag.topics['/nav/fix'].count == 0


def test_topics_recorded_without_the_leading_slash_are_read(tmp_path):
    """``imu/data_raw`` (as DESIGN's contract names it) reads as ``/imu/data_raw``."""
    typestore = jazzy_typestore()
    path = tmp_path / 'relative'
    writer = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conn = writer.add_connection('imu/data_raw', 'sensor_msgs/msg/Imu', typestore=typestore)
    for i in range(5):
        t = 100.0 + 0.1 * i
        writer.write(conn, ad.sec_to_ns(t), typestore.serialize_cdr(imu(t), conn.msgtype))
    writer.close()
    with BagReader(path) as bag:
        assert list(bag.topics) == ['/imu/data_raw']
        assert bag.check({'imu/data_raw': 'sensor_msgs/msg/Imu'},
                         required=['imu/data_raw']) == []
        records = list(bag.records(['/imu/data_raw']))
        raw = list(bag.records(['imu/data_raw'], raw=['imu/data_raw']))
        played = list(bag.serialized(['imu/data_raw']))
    assert [r.topic for r in records + raw] == ['/imu/data_raw'] * 10
    assert [p[0] for p in played] == ['/imu/data_raw'] * 5


def write_chunked_bag(path, compress=False):
    """Three topics over several MCAP chunks, some messages late and some stamps shared.

    The notes are 100 kB each, so the 1-MiB chunks hold about ten of them; every fifth IMU
    message is recorded 2.5 s late (in a later chunk than its neighbours' times), and the
    pressure shares its receive times with the IMU.
    """
    with BagWriter(path, compress=compress) as bag:
        for i in range(200):
            t = ad.sec_to_ns(100.0 + 0.1 * i)
            bag.write('imu/data_raw', t + (2_500_000_000 if i % 5 == 0 else 0), imu(t * 1e-9))
            if i % 4 == 0:
                bag.write('pressure', t, ad.depth_to_pressure(
                    KIT, DepthSample(t=t * 1e-9, depth=5.0), 'pressure'))
            if i % 2 == 0:
                bag.write('notes', t + 1, KIT.new('std_msgs/msg/String', data=f'{i:05d}' * 20000))
    return path


def rosbags_records(bag, *args, **kwargs):
    """``bag.records`` through rosbags' own reading, record by record."""
    bag._messages = bag._reader.messages
    return [(r.topic, r.t_recv_ns, r.t_stamp_ns, bytes(r.msg) if isinstance(r.msg, bytes) else
             repr(r.msg)) for r in bag.records(*args, **kwargs)]


@pytest.mark.parametrize('compress', [False, True])
def test_the_mcap_indexes_give_what_reading_every_record_gives(tmp_path, compress):
    path = write_chunked_bag(tmp_path / 'chunked', compress)
    with BagReader(path) as bag:
        assert len(bag._reader.storage.storages[0].chunks) > 5
    start = ad.sec_to_ns(103.0)
    for topics, window, raw in ((['imu/data_raw', 'pressure', 'notes'], {}, ()),
                                (['pressure', 'imu/data_raw'], {}, ['imu/data_raw']),
                                (['pressure'], {}, ()),
                                (['imu/data_raw', 'notes'],
                                 {'start_ns': start, 'stop_ns': start + 7_000_000_000}, ())):
        with BagReader(path) as bag:
            indexed = [(r.topic, r.t_recv_ns, r.t_stamp_ns, r.msg if isinstance(r.msg, bytes)
                        else repr(r.msg)) for r in bag.records(topics, raw=raw, **window)]
        with BagReader(path) as bag:
            assert indexed == rosbags_records(bag, topics, raw=raw, **window), topics
        assert indexed and [r[1] for r in indexed] == sorted(r[1] for r in indexed)


@pytest.mark.parametrize('window', [3, 4096])
def test_bulk_records_are_the_raw_ones_decoded(tmp_path, monkeypatch, window):
    monkeypatch.setattr(bagio, 'BULK_WINDOW', window)
    path = write_chunked_bag(tmp_path / 'chunked')
    topics = ['imu/data_raw', 'pressure', 'notes']
    with BagReader(path) as bag:
        raw = list(bag.records(topics, raw=['imu/data_raw']))
    calls = []

    def read_many(raws):  # decodes every other message (stamped with its count), leaves the rest
        first = sum(calls)
        calls.append(len(raws))
        numbers = range(first, first + len(raws))
        return ([i if i % 2 else None for i in numbers],
                [('decoded', r) if i % 2 else r for i, r in zip(numbers, raws, strict=True)])
    with BagReader(path) as bag:
        bulk = list(bag.records(topics, bulk={'/imu/data_raw': read_many}))
    assert [(r.topic, r.t_recv_ns) for r in bulk] == [(r.topic, r.t_recv_ns) for r in raw]
    assert max(calls) <= window and sum(calls) == sum(r.topic == '/imu/data_raw' for r in raw)
    k = 0
    for b, r in zip(bulk, raw, strict=True):
        if r.topic != '/imu/data_raw':
            assert repr(b.msg) == repr(r.msg) and b.t_stamp_ns == r.t_stamp_ns
            continue
        if k % 2:
            assert b.msg == ('decoded', r.msg) and b.t_stamp_ns == k
        else:  # left: the bytes with their own stamp
            assert b.msg == r.msg and b.t_stamp_ns == r.t_stamp_ns
        k += 1


def test_a_message_index_that_points_elsewhere_is_a_bag_error(tmp_path):
    path = write_chunked_bag(tmp_path / 'chunked')
    mcap = next(path.glob('*.mcap'))
    with BagReader(path) as bag:
        chunk = bag._reader.storage.storages[0].chunks[2]
        channel = next(c.id for c in bag._reader.connections if c.topic == '/pressure')
        entry = chunk.message_index_offsets[channel] + 1 + 8 + 2 + 4 + 8  # its first offset
    data = bytearray(mcap.read_bytes())
    data[entry] ^= 0x01  # one byte off: inside the record, not at its start
    mcap.write_bytes(bytes(data))
    with BagReader(path) as bag, pytest.raises(BagError, match=r'chunked: unreadable .*'
                                                              r'channel .* index points at'):
        list(bag.records(['pressure']))
