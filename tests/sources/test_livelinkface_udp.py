"""Live Link Face packet v6: spec vector, the real LLV recordings, PyLiveLinkFace as a peer."""

import math
import socket
import time

import numpy as np
import pytest

from facecast.errors import DecodeError
from facecast.formats.gesichter import read_gesichter, write_gesichter
from facecast.sources.livelinkface import (
    LiveLinkFaceDecoder,
    angles_from_pose,
    decode_packet,
    encode_packet,
    pose_from_angles,
)
from facecast.sources.transport import Receiver

DEVICE = "A1B2C3D4-0000-0000-0000-000000000000"


def vector():
    v = np.zeros(61, dtype=np.float32)
    v[0], v[17], v[52] = 1.0, 0.5, -0.25
    return v


def test_spec_test_vector():
    p = encode_packet(vector(), 1337, 0.5, (60, 1), DEVICE, "iPhone")
    assert len(p) == 312
    head = bytes.fromhex(
        "06 00 00 00 24 41 31 42 32 43 33 44 34 2d 30 30 30 30 2d 30 30 30 30 2d"
        " 30 30 30 30 2d 30 30 30 30 30 30 30 30 30 30 30 30 00 00 00 06 69 50 68"
        " 6f 6e 65 00 00 05 39 3f 00 00 00 00 00 00 3c 00 00 00 01 3d 3f 80 00 00"
    )
    assert p[:0x48] == head
    assert p[0x88:0x8C] == bytes.fromhex("3f000000") and p[0x114:0x118] == bytes.fromhex("be800000")
    k = decode_packet(p)
    assert (k.device_id, k.subject, k.frame_number, k.sub_frame) == (DEVICE, "iPhone", 1337, 0.5)
    assert k.seconds == pytest.approx(1337.5 / 60)
    np.testing.assert_array_equal(k.values, vector())


def test_real_recording_decodes_and_reencodes_bit_exactly(testdata):
    packets = read_gesichter(testdata / "llv_dao.gesichter")
    assert len(packets) == 180 and {len(p) for p in packets} == {320}
    for p in packets:
        k = decode_packet(p)
        again = encode_packet(
            k.values, k.frame_number, k.sub_frame, (k.rate_numerator, k.rate_denominator),
            k.device_id, k.subject,
        )  # fmt: skip
        assert again == p
    k = decode_packet(packets[0])
    assert k.device_id == "DEADC0DE-1337-1337-1337-CAFEBABE" and k.subject == "LLV Default Device"
    assert (k.rate_numerator, k.rate_denominator) == (60, 1)
    values = np.stack([decode_packet(p).values for p in packets])
    assert np.abs(values[:, 52:55]).max() > 0.01  # a real performance with head motion


def test_debug_sweep_covers_minus_one_to_one(testdata):
    packets = read_gesichter(testdata / "llv_debug-jawopen.gesichter")
    assert len(packets) == 66
    jaw = np.array([decode_packet(p).values[17] for p in packets])
    np.testing.assert_allclose(jaw[[0, -1]], [-1.0, 1.0], atol=1e-6)
    assert (np.diff(jaw) > 0).all()
    frames = [decode_packet(p).frame_number for p in packets]
    assert frames == list(range(1337, 1403))


def test_gesichter_round_trip(tmp_path):
    packets = [encode_packet(vector() * i, i) for i in range(3)]
    assert read_gesichter(write_gesichter(tmp_path / "x.gesichter", packets)) == packets


def test_pose_angles_round_trip():
    rng = np.random.default_rng(0)
    angles = rng.uniform(-0.6, 0.6, (40, 9))
    angles[:, [5, 8]] = 0.0  # eye roll is not kept in FrameBatch.eyes
    values = np.zeros((40, 61))
    values[:, 52:] = angles
    head, eyes = pose_from_angles(values)
    np.testing.assert_allclose(angles_from_pose(head, eyes), angles, atol=1e-9)
    (frame,) = LiveLinkFaceDecoder().frames(encode_packet(values[3].astype(np.float32)))
    np.testing.assert_allclose(frame.head_rotation, head[3], atol=1e-6)
    np.testing.assert_allclose(frame.eyes, eyes[3], atol=1e-4)


@pytest.mark.parametrize(
    ("mutate", "reason"),
    [
        (lambda p: b"\x05" + p[1:], "packet version 5"),
        (lambda p: p[:1] + b"\x7f\xff\xff\xff" + p[5:], "device id length"),
        (lambda p: p[:-1], "243 value bytes for 61 values"),
        (lambda p: p + b"\x00", "245 value bytes for 61 values"),
        (lambda p: p[:20], "truncated device id"),
        (lambda p: p[:67] + b"\x3e" + p[68:], "count 62 is above 61"),
        (lambda p: p[:72] + b"\x7f\xc0\x00\x00" + p[76:], "non-finite"),
        (lambda p: b"", "empty datagram"),
    ],
)
def test_hostile_packets(mutate, reason):
    p = encode_packet(vector(), 1, 0.0, (60, 1), DEVICE, "iPhone")
    with pytest.raises(DecodeError, match=reason):
        decode_packet(mutate(p))


def test_pylivelinkface_is_a_real_peer_over_loopback():
    from pylivelinkface import FaceBlendShape, PyLiveLinkFace

    peer = PyLiveLinkFace(name="peer", uuid="12345678-1234-1234-1234-123456789abc", fps=60)
    peer.set_blendshape(FaceBlendShape.JawOpen, 0.75, no_filter=True)
    peer.set_blendshape(FaceBlendShape.EyeBlinkLeft, 0.25, no_filter=True)
    with (
        Receiver("livelinkface", port=0) as rx,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s,
    ):
        for _ in range(5):
            s.sendto(peer.encode(), ("127.0.0.1", rx.port))
        deadline = time.time() + 2
        while rx.stats.frames < 5 and time.time() < deadline:
            time.sleep(0.01)
        items = rx.drain()
    assert len(items) == 5 and rx.stats.decode_errors == 0
    f = items[0][1]
    assert (
        f.schema == "livelinkface61"
        and f.info["device_id"] == "12345678-1234-1234-1234-123456789abc"
    )
    assert f.weights[17] == pytest.approx(0.75) and f.weights[0] == pytest.approx(0.25)
    assert math.isfinite(f.source_time)
