"""Reading and writing rosbag2 bags (MCAP or sqlite3) without a ROS install, via rosbags.

Reading gives one stream of ``BagRecord(topic, t_recv_ns, t_stamp_ns, msg)`` in receive-time
order (the order the messages were recorded), restricted to the topics asked for, each checked
against the type expected of it. Only those connections are deserialized, with the ROS 2 Jazzy
type store, so a log that also holds a vehicle's custom messages reads fine. Topic names are
fully qualified (``/imu/data_raw``) whether the recorder wrote them so or without the leading
slash (``imu/data_raw``).

Writing goes to a hidden sibling folder that is renamed to the requested path only when the
writer closes without an error; a failed run leaves nothing that looks like a finished bag.

Every failure is a ``BagError`` whose one-line message names the file and, where it applies,
the topic and the types.
"""

from dataclasses import dataclass
from itertools import islice
from pathlib import Path
import shutil
import tempfile

from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from model_aided_nav.io import mcap_index
from model_aided_nav.io.topics import resolve
from msg_adapters import cdr

WRITE_VERSION = 8
"""rosbag2 metadata version written: 8 is read by Jazzy's rosbag2 and by rosbags."""


class BagError(Exception):
    """A bag cannot be read or written as asked; the message is one line naming the cause."""


@dataclass(frozen=True, slots=True)
class BagRecord:
    """A message with its topic, receive (log) time and header stamp (None if no header), ns."""

    topic: str
    t_recv_ns: int
    t_stamp_ns: int | None
    msg: object


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """A topic in a bag: its message type and number of messages."""

    msgtype: str
    count: int


def jazzy_typestore():
    """Return a fresh ROS 2 Jazzy type store (the interface definitions the package uses)."""
    return get_typestore(Stores.ROS2_JAZZY)


def _stamp_ns(msg):
    header = getattr(msg, 'header', None)
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class BagReader:
    """An open bag. Use as a context manager; ``BagError`` for anything that goes wrong.

    Parameters
    ----------
    path : str or Path
        A rosbag2 folder (with metadata.yaml), or a bare ``.mcap`` / ``.db3`` file.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.typestore = jazzy_typestore()
        if not self.path.exists():
            raise BagError(f'{self.path}: no such bag')
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as err:  # rosbags raises several unrelated types for bad files
            raise BagError(
                f'{self.path}: unreadable or truncated bag ({_one_line(err)})') from None
        self.topics = {}
        self._connections = {}
        for conn in self._reader.connections:
            self._connections.setdefault(resolve(conn.topic), []).append(conn)
        for topic, conns in self._connections.items():
            types = {c.msgtype for c in conns}
            if len(types) > 1:
                raise BagError(f'{self.path}: topic {topic} has several types {sorted(types)}')
            self.topics[topic] = TopicInfo(types.pop(), sum(c.msgcount for c in conns))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        """Close the underlying reader (idempotent)."""
        if self._reader.is_open:
            self._reader.close()

    @property
    def custom_data(self):
        """The bag's ``custom_data`` metadata (a rosbag2 folder's metadata.yaml), or {}."""
        metadata = getattr(self._reader.storage, 'metadata', None)
        return dict(getattr(metadata, 'custom', None) or {})

    @property
    def start_ns(self):
        """Receive time of the first message, ns."""
        return self._reader.start_time

    @property
    def end_ns(self):
        """Receive time just after the last message, ns."""
        return self._reader.end_time

    def check(self, expected, required=()):
        """Check topic types against ``expected`` ({topic: msgtype}); return the missing ones.

        Raises ``BagError`` for a present topic of another type, or a missing topic that is in
        ``required``. Topic names may be relative.
        """
        missing = []
        for name, msgtype in expected.items():
            info = self.topics.get(resolve(name))
            if info is None:
                if name in required or resolve(name) in {resolve(r) for r in required}:
                    raise BagError(f'{self.path}: required topic {resolve(name)} '
                                   f'({msgtype}) is not in the bag')
                missing.append(name)
            elif msgtype is not None and info.msgtype != msgtype:
                raise BagError(f'{self.path}: topic {resolve(name)} has type {info.msgtype}, '
                               f'expected {msgtype}')
        return missing

    def _ensure_type(self, topic, conn):
        if conn.msgtype in self.typestore.types:
            return
        try:
            if conn.msgdef.data:
                self.typestore.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        except Exception:  # a malformed definition is reported as an unknown type below
            pass
        if conn.msgtype not in self.typestore.types:
            raise BagError(f'{self.path}: topic {topic} has unknown message type '
                           f'{conn.msgtype} (no definition in the bag or in ROS 2 Jazzy)')

    def _wanted_connections(self, topics):
        wanted = topics if isinstance(topics, dict) else dict.fromkeys(topics)
        self.check(wanted)
        conns = []
        for name in wanted:
            for conn in self._connections.get(resolve(name), ()):
                self._ensure_type(conn.topic, conn)
                conns.append(conn)
        return conns

    def _messages(self, conns, start_ns, stop_ns):
        """Yield ``rosbags``' ``Reader.messages``, through the MCAP indexes where there are some.

        The same messages in the same order (``mcap_index``); sqlite3 files, MCAP files without
        chunk indexes and per-message compression go through rosbags.
        """
        storage = self._reader.storage
        parts = getattr(storage, 'storages', None)  # a rosbag2 folder's files, read in turn
        compression = getattr(getattr(storage, 'metadata', None), 'compression_mode', None)
        if parts is None:  # a bare file: the connections are its own
            parts = [storage]
        if compression == 'message' or not all(mcap_index.indexed(p) for p in parts):
            yield from self._reader.messages(conns, start_ns, stop_ns)
            return
        for part in parts:
            by_id = {}
            for x in part.connections:  # as rosbags maps a file's connections to the bag's
                match = next((y for y in conns if y.topic == x.topic and y.msgtype == x.msgtype
                              and y.ext == x.ext and (not x.digest or not y.digest
                                                      or y.digest == x.digest)), None)
                if match is not None:
                    by_id[x.id] = match
            if by_id:
                for channel, t_recv, data in mcap_index.messages(part, by_id, start_ns,
                                                                 stop_ns):
                    yield by_id[channel], t_recv, data

    def serialized(self, topics, start_ns=None, stop_ns=None):
        """Yield ``(topic, msgtype, t_recv_ns, cdr_bytes)`` of ``topics``, not deserialized.

        As ``records``, for a player that publishes the bytes as they are.
        """
        conns = self._wanted_connections(topics)
        if not conns:
            return
        try:
            for conn, t_recv, raw in self._messages(conns, start_ns, stop_ns):
                yield resolve(conn.topic), conn.msgtype, t_recv, bytes(raw)
        except Exception as err:
            raise BagError(
                f'{self.path}: unreadable or truncated bag ({_one_line(err)})') from None

    def deserialize(self, topic, msgtype, raw, t_recv_ns):
        """Return the message of a record's CDR bytes; ``BagError`` naming the topic if not."""
        try:
            return self.typestore.deserialize_cdr(raw, msgtype)
        except Exception as err:
            raise BagError(f'{self.path}: topic {topic}: message at {t_recv_ns} ns does not '
                           f'deserialize as {msgtype} ({_one_line(err)})') from None

    def records(self, topics, start_ns=None, stop_ns=None, raw=(), bulk=None):
        """Yield ``BagRecord`` of ``topics`` in receive-time order.

        Parameters
        ----------
        topics : mapping {topic: msgtype or None} or iterable of topics
            Topics to read (relative names allowed); a type is checked first (``check``).
            Topics not in the bag are skipped; call ``check`` to learn which.
        start_ns, stop_ns : int, optional
            Receive-time window [start, stop).
        raw : iterable of topics
            Of these (types that begin with a ``std_msgs/Header``) the record's ``msg`` is the
            CDR bytes, for a consumer that decodes them itself (``fusion_inputs.imu_reader``).
        bulk : mapping {topic: read_many}, optional
            Raw topics decoded many messages at a time: ``read_many(raws)`` gives
            ``(stamps_ns, items)`` for a list of CDR bytes (``msg_adapters``'
            ``imu_cdr_bulk_reader``), and each record's ``msg`` is its item: a decoded value,
            or the bytes where the stamp is None (left for the per-message reader). The
            messages are read ahead in windows of ``BULK_WINDOW``.
        """
        conns = self._wanted_connections(topics)
        if not conns:
            return
        bulk = {resolve(t): read_many for t, read_many in (bulk or {}).items()}
        raw_topics = {resolve(t) for t in raw} | set(bulk)
        names = {conn.id: resolve(conn.topic) for conn in conns}
        for conn in conns:
            fields = self.typestore.fielddefs[conn.msgtype][1]
            if names[conn.id] in raw_topics and fields[0][0] != 'header':
                raise BagError(f'{self.path}: topic {conn.topic}: {conn.msgtype} has no '
                               'header to read raw')
        stream = self._messages(conns, start_ns, stop_ns)
        stream = _decoded(stream, {i: bulk[n] for i, n in names.items() if n in bulk}) \
            if bulk else ((conn, t_recv, raw, None) for conn, t_recv, raw in stream)
        try:
            for conn, t_recv, raw, stamp in stream:
                topic = names[conn.id]
                if topic in raw_topics:
                    if stamp is None:
                        raw = bytes(raw)
                        _, sec, nanosec, _ = cdr.read_header(raw)
                        stamp = sec * 1_000_000_000 + nanosec
                    yield BagRecord(topic, t_recv, stamp, raw)
                    continue
                msg = self.deserialize(topic, conn.msgtype, raw, t_recv)
                yield BagRecord(topic, t_recv, _stamp_ns(msg), msg)
        except BagError:
            raise
        except Exception as err:
            raise BagError(
                f'{self.path}: unreadable or truncated bag ({_one_line(err)})') from None


BULK_WINDOW = 4096
"""Messages ``records`` reads ahead for its bulk decoders."""


def _decoded(messages, decoders):
    """``(conn, t_recv, item, stamp_ns)`` of ``messages``, in their order.

    The messages of a connection in ``decoders`` ({id: read_many}) are decoded a window at a
    time; the others, and those a decoder leaves, come with their bytes and no stamp.
    """
    messages = iter(messages)
    while window := list(islice(messages, BULK_WINDOW)):
        out = [(conn, t_recv, raw, None) for conn, t_recv, raw in window]
        rows = {}
        for k, (conn, _, _) in enumerate(window):
            if conn.id in decoders:
                rows.setdefault(conn.id, []).append(k)
        for conn_id, ks in rows.items():
            stamps, items = decoders[conn_id]([bytes(window[k][2]) for k in ks])
            for k, stamp, item in zip(ks, stamps, items, strict=True):
                out[k] = (window[k][0], window[k][1], item, stamp)
        yield from out


_UNFINISHED = set()  # the temporary folders of writers neither closed nor aborted


def discard_unfinished():
    """Remove the folders of bags whose writing was interrupted (Ctrl-C, SIGTERM).

    A signal can land before a ``with BagWriter(...)`` block is entered, where its exit does
    not run: the tools call this as they stop, so no ``.partial`` folder is left behind.
    """
    for folder in list(_UNFINISHED):
        shutil.rmtree(folder, ignore_errors=True)
        _UNFINISHED.discard(folder)


class BagWriter:
    """Writes a new bag; the bag appears at ``path`` only when the writer closes cleanly.

    Use as a context manager. Messages are rosbags messages (``msg_adapters.bag_kit()``);
    a topic's connection is created on its first message, from the message's own type.
    ``custom_data`` (str -> str) goes into the bag's metadata; ``compress`` turns on zstd
    chunk compression (MCAP only), which ``ros2 bag`` reads as well.
    """

    def __init__(self, path, storage='mcap', typestore=None, custom_data=None, compress=False):
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'{self.path}: already exists; not overwriting')
        if not self.path.parent.is_dir():
            raise BagError(f'{self.path}: parent folder does not exist')
        plugins = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
        if storage not in plugins:
            raise BagError(f'{self.path}: storage must be one of {sorted(plugins)}, '
                           f'got {storage!r}')
        self.typestore = typestore or jazzy_typestore()
        self._tmpdir = Path(tempfile.mkdtemp(prefix=f'.{self.path.name}.', suffix='.partial',
                                             dir=self.path.parent))
        _UNFINISHED.add(self._tmpdir)
        try:
            self._writer = Writer(self._tmpdir / self.path.name, version=WRITE_VERSION,
                                  storage_plugin=plugins[storage])
            if compress:
                if storage != 'mcap':
                    raise BagError(f'{self.path}: compression needs mcap storage')
                self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(str(key), str(value))
            self._writer.open()
        except BaseException:  # the folder of a writer that never opened goes too
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            _UNFINISHED.discard(self._tmpdir)
            raise
        self._connections = {}
        self.counts = {}

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False

    def add_topic(self, topic, msgtype):
        """Declare a topic (so that it is in the bag even if no message is written to it)."""
        topic = resolve(topic)
        if topic not in self._connections:
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self.typestore)
            self.counts[topic] = 0
        return self._connections[topic]

    def write(self, topic, t_recv_ns, msg):
        """Write ``msg`` on ``topic`` with receive (log) time ``t_recv_ns``."""
        conn = self._connection(topic, msg.__msgtype__)
        self._writer.write(conn, int(t_recv_ns), self.typestore.serialize_cdr(msg, conn.msgtype))
        self.counts[conn.topic] += 1

    def write_cdr(self, topic, t_recv_ns, raw, msgtype):
        """Write a message already serialized (``raw``: CDR bytes of a ``msgtype``)."""
        conn = self._connection(topic, msgtype)
        self._writer.write(conn, int(t_recv_ns), raw)
        self.counts[conn.topic] += 1

    def _connection(self, topic, msgtype):
        conn = self.add_topic(topic, msgtype)
        if conn.msgtype != msgtype:
            raise BagError(f'{self.path}: topic {conn.topic} is {conn.msgtype}, got a {msgtype}')
        return conn

    def close(self):
        """Finish the bag and move it to its final path."""
        self._writer.close()
        if self.path.exists():
            self.abort()
            raise BagError(f'{self.path}: appeared while writing; the new bag was discarded')
        (self._tmpdir / self.path.name).rename(self.path)
        shutil.rmtree(self._tmpdir, ignore_errors=True)
        _UNFINISHED.discard(self._tmpdir)

    def abort(self):
        """Discard everything written."""
        self._writer.abort()
        shutil.rmtree(self._tmpdir, ignore_errors=True)
        _UNFINISHED.discard(self._tmpdir)


def _one_line(err):
    text = ' '.join(str(err).split()) or type(err).__name__
    return text if len(text) < 200 else text[:197] + '...'
