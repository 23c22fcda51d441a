"""The messages of an indexed MCAP file, found through its message indexes.

rosbags reads every record of every chunk that holds a wanted channel to find that channel's
messages. Each MCAP chunk is followed by a message index per channel: the offset of each of
its messages in the chunk. Through those, only the wanted messages are read: the fixes of a
run's source bag no longer cost a walk through its 100-Hz IMU. The messages come in the order
rosbags' ``McapReader.messages`` gives them (by log time; within a chunk in record order,
across chunks in file order), with the same bytes.
"""

import heapq
import struct

from rosbags.rosbag2.storage_mcap import McapReader, decompress

_MESSAGE = struct.Struct('<BQHIQ')  # opcode 0x05, length, channel id, sequence, log time
_MESSAGE_DATA = 1 + 8 + 2 + 4 + 8 + 8  # ... and the publish time: then the message's bytes
_INDEX = struct.Struct('<BQHI')  # opcode 0x07, length, channel id, its entries' byte length
_ENTRY = struct.Struct('<QQ')  # log time, offset in the chunk's records


def indexed(storage):
    """Say whether a rosbags storage reader is an MCAP file with chunk indexes."""
    return isinstance(storage, McapReader) and bool(storage.chunks)


def messages(storage, channels, start=None, stop=None):
    """Yield ``(channel_id, log_time_ns, data)`` of the ``channels`` (ids) in ``storage``.

    ``storage`` is an open rosbags ``McapReader`` (``indexed``); log times in [start, stop).
    Chunks are read as the merge reaches them, one at a time.
    """
    wanted = frozenset(channels)
    sources = [_chunk(storage.bio, chunk, wanted,
                      chunk.message_start_time if start is None else start,
                      chunk.message_end_time + 1 if stop is None else stop)
               for chunk in storage.chunks
               if (start is None or start < chunk.message_end_time + 1)
               and (stop is None or chunk.message_start_time < stop)
               and any(chunk.channel_count.get(c, 0) for c in wanted)]
    for log_time, chunk_offset, channel, data in heapq.merge(*sources):
        if chunk_offset:  # not a chunk's opening mark
            yield channel, log_time, data


def _chunk(bio, chunk, wanted, start, stop):
    """Yield a chunk's opening mark, then its wanted messages as merge keys with their bytes."""
    # Sorts before the chunk's first message: the chunk is read when the merge gets to it.
    yield chunk.message_start_time, 0, 0, b''
    bio.seek(chunk.chunk_start_offset + 9 + 24)
    crc, = struct.unpack('<I', bio.read(4))
    bio.seek(chunk.chunk_start_offset + 9 + 40 + len(chunk.compression))
    raw = decompress(bio.read(chunk.compressed_size), chunk.compression,
                     chunk.uncompressed_size, crc)
    found = []
    for channel, index_offset in chunk.message_index_offsets.items():
        if channel not in wanted:
            continue
        bio.seek(index_offset)
        op, _, indexed_channel, size = _INDEX.unpack(bio.read(_INDEX.size))
        if op != 0x07 or indexed_channel != channel:
            raise ValueError(f'the message index of channel {channel} at {index_offset} is '
                              'not one')
        for _, offset in _ENTRY.iter_unpack(bio.read(size)):
            op, length, message_channel, _, log_time = _MESSAGE.unpack_from(raw, offset)
            if op != 0x05 or message_channel != channel:
                raise ValueError(f'channel {channel}: its index points at {offset} in the '
                                  f'chunk at {chunk.chunk_start_offset}, not at its message')
            if start <= log_time < stop:
                found.append((log_time, offset, channel, length))
    found.sort()
    for log_time, offset, channel, length in found:
        yield (log_time, chunk.chunk_start_offset, channel,
               raw[offset + _MESSAGE_DATA:offset + 9 + length])
