"""The struct decoders of the control path against rclpy's own deserialization."""

import struct

from arc_force_control.cdr import (CdrError, decode_command, decode_joint_state, decode_wrench,
                                   JointStateDecoder)
from arc_force_control.ros import conversions as cv
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

GEN = np.random.default_rng(11)


def _text(n: int) -> str:
    return ''.join(chr(ord('a') + int(i)) for i in GEN.integers(0, 26, size=n))


def _wrenches(n=100):
    for _ in range(n):
        msg = cv.make_wrench(tuple(GEN.normal(size=2) * 50), _text(int(GEN.integers(0, 12))),
                             int(GEN.integers(0, 2**62)))
        msg.wrench.force.z, msg.wrench.torque.x = float(GEN.normal()), float(GEN.normal())
        yield msg


def _commands(n=100):
    for _ in range(n):
        tau = tuple(float(v) for v in GEN.normal(size=int(GEN.integers(0, 5))) * 100)
        msg = cv.make_effort_command(tau, int(GEN.integers(0, 2**62)))
        if GEN.random() < 0.3:
            msg.layout.dim = []
        elif GEN.random() < 0.3:
            extra = msg.layout.dim[0].__class__(label=_text(int(GEN.integers(0, 9))), size=3,
                                                stride=1)
            msg.layout.dim = list(msg.layout.dim) + [extra]
        msg.layout.data_offset = int(GEN.integers(0, 4))
        yield msg


def test_the_wrench_decoder_reads_what_rclpy_does():
    for msg in _wrenches():
        rec = decode_wrench(serialize_message(msg))
        back = deserialize_message(serialize_message(msg), WrenchStamped)
        assert (rec.header.stamp.sec, rec.header.stamp.nanosec) == \
            (back.header.stamp.sec, back.header.stamp.nanosec)
        assert rec.header.frame_id == back.header.frame_id == msg.header.frame_id
        f = back.wrench.force
        assert rec.force == (f.x, f.y, f.z)
        assert cv.wrench_to_force_xy(rec) == cv.wrench_to_force_xy(back)


def test_the_command_decoder_reads_what_rclpy_does():
    for msg in _commands():
        data = serialize_message(msg)
        rec, back = decode_command(data), deserialize_message(data, Float64MultiArray)
        assert rec.labels == tuple(d.label for d in back.layout.dim)
        assert rec.data == tuple(back.data)
        assert cv.command_stamp(rec) == cv.command_stamp(back)


def test_the_joint_state_decoder_reads_what_rclpy_does():
    decoder = JointStateDecoder()  # its name cache, fed names that change and repeat
    for _ in range(100):
        n = int(GEN.integers(0, 5))
        msg = JointState()
        msg.header.stamp.sec, msg.header.frame_id = int(GEN.integers(0, 2**31)), _text(3)
        msg.name = [_text(int(GEN.integers(0, 7))) for _ in range(n)]
        msg.position = list(GEN.normal(size=n))
        msg.velocity = list(GEN.normal(size=n if GEN.random() < 0.7 else 0))
        data = serialize_message(msg)
        for rec in (decoder(data), decoder(data), decode_joint_state(data)):
            assert rec.name == list(msg.name)
            assert rec.position == tuple(msg.position)
            assert rec.velocity == tuple(msg.velocity) and rec.effort == ()
            assert cv.stamp_to_ns(rec.header.stamp) == cv.stamp_to_ns(msg.header.stamp)
        joints = tuple(msg.name)
        if n == 2 and len(msg.velocity) == 2:
            assert cv.joint_state_to_arrays(rec, joints) == cv.joint_state_to_arrays(msg, joints)


def test_a_big_endian_wrench_is_read_too():
    frame = b'ft\x00'
    data = (b'\x00\x00\x00\x00' + struct.pack('>iI', 7, 9) + struct.pack('>I', 3) + frame
            + b'\x00' + struct.pack('>6d', 1.5, -2.5, 3.5, 0, 0, 0))
    rec = decode_wrench(data)
    assert rec.header == ((7, 9), 'ft') and rec.force == (1.5, -2.5, 3.5)


@pytest.mark.parametrize('decode, messages', [
    (decode_wrench, _wrenches(5)), (decode_command, _commands(5)),
    (JointStateDecoder(), [cv.make_joint_state(['a', 'b'], (1, 2), (3, 4), (5, 6), 9)])])
def test_truncated_bytes_are_refused_never_misread(decode, messages):
    for msg in messages:
        data = serialize_message(msg)
        whole = decode(data)
        for cut in range(len(data)):
            try:
                part = decode(data[:cut])
            except CdrError:
                continue
            # a prefix may only read as the whole when nothing read lies in the cut
            # (CDR's trailing alignment padding, or an empty last sequence)
            assert part == whole, (cut, len(data))


def test_what_the_fast_path_cannot_read_goes_the_generic_way():
    msg = cv.make_wrench((1.0, 2.0), 'base_link', 5)
    data = serialize_message(msg)

    def refuse(_):
        raise CdrError('not read here')
    back = cv.decode_raw(data, refuse, WrenchStamped)
    assert isinstance(back, WrenchStamped) and back.wrench.force.y == 2.0
    assert cv.decode_raw(data, decode_wrench, WrenchStamped).force[:2] == (1.0, 2.0)
    with pytest.raises(cv.InputError, match='undecodable WrenchStamped'):
        cv.decode_raw(b'\x00\x01\x00\x00\x01', refuse, WrenchStamped)


def test_the_recorder_reads_a_command_stamp_straight_from_its_bytes():
    for msg in _commands(50):
        data = serialize_message(msg)
        assert cv.command_stamp_from_cdr(data) == cv.command_stamp(msg)
        assert cv.command_stamp_from_cdr(data[:9]) is None  # cut short: no stamp, no error
