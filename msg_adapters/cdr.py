"""The CDR framing the byte-level readers and writers share (rclpy and rosbags write the same).

A serialized message is a 4-byte encapsulation header (``00 01``: little-endian, ``00 00``:
big-endian, then two option bytes) and the payload; alignment counts from the payload's start.
"""

import struct

LITTLE_ENDIAN = b'\0\1\0\0'  # the encapsulation of what this package writes
_ORDER = {b'\0\1': '<', b'\0\0': '>'}


def align(offset, size):
    """``offset`` (from the payload start) rounded up to a multiple of ``size``."""
    return -(-offset // size) * size


def string(text, offset):
    """Little-endian CDR of a string at payload ``offset``: padding, length, bytes, NUL."""
    data = text.encode() + b'\0'
    return b'\0' * (align(offset, 4) - offset) + struct.pack('<I', len(data)) + data


def frames_head(*frame_ids):
    """Return the bytes after a header's stamp: each frame name, then padding to 8."""
    head = b''
    for frame_id in frame_ids:
        head += string(frame_id, 8 + len(head))
    return head + b'\0' * (align(8 + len(head), 8) - 8 - len(head))


def stamped(t_ns, head):
    """Return the encapsulation, a header's stamp of ``t_ns``, then ``head`` (``frames_head``)."""
    sec, nanosec = divmod(t_ns, 1_000_000_000)
    return b''.join((LITTLE_ENDIAN, struct.pack('<iI', sec, nanosec), head))


def read_header(raw):
    """``(byte order, sec, nanosec, end)`` of a message that begins with a std_msgs/Header.

    ``byte order`` is ``struct``'s ``'<'`` or ``'>'``; ``end`` is the payload offset after
    ``frame_id``. ``ValueError`` for bytes that are not CDR or too short for a header.
    """
    order = _ORDER.get(bytes(raw[:2]))
    if order is None:
        raise ValueError(f'not a CDR message (encapsulation {bytes(raw[:4])!r})')
    try:
        sec, nanosec, n = struct.unpack_from(order + 'iII', raw, 4)
    except struct.error:
        raise ValueError(f'truncated: {len(raw)} bytes') from None
    return order, sec, nanosec, 12 + n


def layouts(raws):
    """Group messages that begin with a std_msgs/Header by layout, for decoding in bulk.

    Returns ``{(encapsulation, size, frame name's length field): [indices]}``: messages of one
    key have their fields at the same offsets.
    """
    out = {}
    for i, raw in enumerate(raws):
        out.setdefault((bytes(raw[:2]), len(raw), bytes(raw[12:16])), []).append(i)
    return out
