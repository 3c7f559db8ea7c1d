"""
CDR decoding with ``struct`` for the messages on the control path and in the bags.

The generic path from DDS bytes to a Python message (rclpy's deserialization, which builds
the message object field by field) costs tens of microseconds per message here; these
decoders read the few fields the nodes use in a microsecond or two. They import nothing of
ROS, so the bag reader uses them too.

CDR (XCDR1, what rmw_fastrtps sends and rosbag2 stores): a 4-byte encapsulation header whose
second byte is 1 for little endian, then the fields in order, each primitive aligned to its
size counted from the end of that header. A string is a uint32 length (its NUL included)
and the bytes; a sequence a uint32 count and the elements (float64 elements aligned to 8,
an empty sequence not aligned at all).

Every decoder raises :class:`CdrError` (a ValueError) for bytes it cannot read; the nodes
then fall back on the generic path, which gives the same answer or the same error.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

__all__ = ['CdrError', 'STAMP_LABEL', 'label_stamp', 'record_stamp',
           'Stamp', 'Header', 'JointStateRecord', 'JointStateDecoder',
           'decode_joint_state', 'WrenchRecord', 'decode_wrench', 'CommandRecord',
           'decode_command']


#: The label of an effort command's first dimension that carries the sample it answers.
STAMP_LABEL = 'stamp_ns='


def label_stamp(label: str) -> int | None:
    """Return the stamp [ns] a ``stamp_ns=<n>`` label carries, or None."""
    if not label.startswith(STAMP_LABEL):
        return None
    try:
        return int(label[len(STAMP_LABEL):])
    except ValueError:
        return None


def record_stamp(record: 'CommandRecord') -> int | None:
    """Return the sample stamp [ns] a decoded effort command carries, or None if unstamped."""
    return label_stamp(record.labels[0]) if record.labels else None


class CdrError(ValueError):
    """Bytes that are not the expected message's CDR."""


class Stamp(NamedTuple):
    """builtin_interfaces/Time as decoded here."""

    sec: int
    nanosec: int


class Header(NamedTuple):
    """std_msgs/Header as decoded here."""

    stamp: Stamp
    frame_id: str


class JointStateRecord(NamedTuple):
    """sensor_msgs/JointState as decoded by :func:`decode_joint_state`."""

    header: Header
    name: list
    position: tuple
    velocity: tuple
    effort: tuple


class WrenchRecord(NamedTuple):
    """geometry_msgs/WrenchStamped as decoded by :func:`decode_wrench`: the force only."""

    header: Header
    force: tuple  # (x, y, z) [N]


class CommandRecord(NamedTuple):
    """std_msgs/Float64MultiArray as decoded by :func:`decode_command`."""

    labels: tuple  # the layout's dimension labels
    data: tuple


_LE = (struct.Struct('<I'), struct.Struct('<iI'))
_BE = (struct.Struct('>I'), struct.Struct('>iI'))


def _begin(data: bytes):
    """Return (endianness prefix, uint32 struct, header stamp) of a message with a header."""
    if len(data) < 16 or data[0] != 0 or data[1] > 1:
        raise CdrError(f'{len(data)} bytes with encapsulation {bytes(data[:2]).hex()} are not '
                       'plain CDR')
    e, (u32, time) = ('<', _LE) if data[1] == 1 else ('>', _BE)
    return e, u32, time


def _string(data: bytes, u32, off: int) -> tuple[str, int]:
    """Read a string at ``off`` (aligned); return it and the offset after it."""
    (n,) = u32.unpack_from(data, off)
    end = off + 4 + n
    if n < 1 or end > len(data):
        raise CdrError(f'a string of {n} bytes at {off} runs past the {len(data)}-byte message')
    text = data[off + 4:end - 1].decode('utf-8')
    return text, end


def _align(off: int, size: int) -> int:
    return off + (-(off - 4) % size)


def _doubles(data: bytes, e: str, u32, off: int) -> tuple[tuple, int]:
    """Read a float64 sequence at ``off`` (aligned to 4); return it and the offset after."""
    (count,) = u32.unpack_from(data, off)
    off += 4
    if count:
        off = _align(off, 8)
    end = off + 8 * count
    if end > len(data):
        raise CdrError(f'{count} float64 values at {off} run past the {len(data)}-byte '
                       'message')
    return struct.unpack_from(f'{e}{count}d', data, off), end


class JointStateDecoder:
    """
    Decode sensor_msgs/JointState; one per topic or channel.

    The names, the same from message to message on a topic, are parsed once and then only
    compared as bytes.
    """

    def __init__(self) -> None:
        self._names_bytes = None
        self._names = None

    def __call__(self, data: bytes) -> JointStateRecord:
        try:
            return self._decode(data)
        except (struct.error, UnicodeDecodeError) as exc:
            raise CdrError(f'not a sensor_msgs/JointState: {exc}') from None

    def _decode(self, data: bytes) -> JointStateRecord:
        e, u32, time = _begin(data)
        sec, nsec = time.unpack_from(data, 4)
        frame_id, off = _string(data, u32, 12)
        off = _align(off, 4)
        known = self._names_bytes
        if known is not None and data.startswith(known, off):
            names, off = list(self._names), off + len(known)
        else:
            start = off
            (count,) = u32.unpack_from(data, off)
            if 4 + 5 * count > len(data) - off:
                raise CdrError(f'{count} names do not fit in the {len(data)}-byte message')
            off += 4
            names = []
            for _ in range(count):
                name, off = _string(data, u32, _align(off, 4))
                names.append(name)
            self._names_bytes, self._names = bytes(data[start:off]), tuple(names)
        arrays = []
        for _ in range(3):
            values, off = _doubles(data, e, u32, _align(off, 4))
            arrays.append(values)
        return JointStateRecord(Header(Stamp(sec, nsec), frame_id), names, *arrays)


def decode_joint_state(data: bytes) -> JointStateRecord:
    """Decode one sensor_msgs/JointState (see :class:`JointStateDecoder`)."""
    return JointStateDecoder()(data)


def decode_wrench(data: bytes) -> WrenchRecord:
    """Decode a geometry_msgs/WrenchStamped's header and force (the torque is not read)."""
    try:
        e, u32, time = _begin(data)
        sec, nsec = time.unpack_from(data, 4)
        frame_id, off = _string(data, u32, 12)
        off = _align(off, 8)
        if off + 48 > len(data):  # force and torque, though only the force is read
            raise CdrError(f'the wrench at {off} runs past the {len(data)}-byte message')
        force = struct.unpack_from(e + '3d', data, off)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'not a geometry_msgs/WrenchStamped: {exc}') from None
    return WrenchRecord(Header(Stamp(sec, nsec), frame_id), force)


def decode_command(data: bytes) -> CommandRecord:
    """Decode a std_msgs/Float64MultiArray: its dimension labels and its data."""
    try:
        if len(data) < 12 or data[0] != 0 or data[1] > 1:
            raise CdrError(f'{len(data)} bytes are not plain CDR')
        e, (u32, _) = ('<', _LE) if data[1] == 1 else ('>', _BE)
        (dims,) = u32.unpack_from(data, 4)
        if 12 * dims > len(data) - 8:
            raise CdrError(f'{dims} dimensions do not fit in the {len(data)}-byte message')
        off, labels = 8, []
        for _ in range(dims):
            label, off = _string(data, u32, off)
            labels.append(label)
            off = _align(off, 4) + 8  # size, stride
        values, _ = _doubles(data, e, u32, off + 4)  # after data_offset
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'not a std_msgs/Float64MultiArray: {exc}') from None
    return CommandRecord(tuple(labels), values)
