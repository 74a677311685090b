"""Hostile input: random bytes, truncations at every offset, bit flips and lying sizes never raise
anything but DecodeError, never hang, and keep memory bounded."""

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from facecast.errors import DecodeError
from facecast.sources import faceshift as fs
from facecast.sources import openseeface as osf
from facecast.sources import vmc
from facecast.sources.livelinkface import LiveLinkFaceDecoder, encode_packet
from facecast.sources.registry import FaceShiftDatagramDecoder, FaceShiftStreamDecoder


def vmc_bundle() -> bytes:
    from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
    from pythonosc.osc_message import OscMessage

    b = OscBundleBuilder(IMMEDIATELY)
    b.add_content(OscMessage(vmc.encode_blend("JawOpen", 0.5)))
    b.add_content(OscMessage(vmc.encode_bone("Head", (0, 1, 0), (0, 0, 0, 1))))
    b.add_content(OscMessage(vmc.encode_apply()))
    return b.build().dgram


FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

VALID = {
    "faceshift": fs.encode_names(["EyeBlink_L", "JawOpen"])
    + fs.encode_tracking_state(
        5.0, True, (0, 0, 0, 1), (0, 0, 0), [0.1, 0.2], (1, 2, 3, 4), [[1, 2, 3]]
    ),
    "livelinkface": encode_packet(np.linspace(0, 1, 61).astype(np.float32), 9, 0.25),
    "vmc": vmc_bundle(),
    "openseeface": osf.encode_record(3.0, 1),
}


def decoders():
    return {
        "faceshift": FaceShiftDatagramDecoder(),
        "livelinkface": LiveLinkFaceDecoder(),
        "vmc": vmc.VMCDecoder(),
        "openseeface": osf.OpenSeeFaceDecoder(),
    }


def feed(name, data):
    """Feed ``data`` to a fresh decoder, then the valid packet: (what the bad data gave — the
    string "rejected" or its frames —, the frames of the valid packet after it)."""
    dec = decoders()[name]
    try:
        got = dec.frames(data)
    except DecodeError:
        got = "rejected"
    return got, dec.frames(VALID[name])


def _sane(frames) -> bool:
    """Frames a decoder let through carry finite numbers only (it checks every value)."""
    return all(
        np.isfinite(np.asarray(f.weights, dtype=np.float64)).all()
        and np.isfinite(f.head_rotation).all() and np.isfinite(f.eyes).all()
        for f in frames
    )  # fmt: skip


@pytest.mark.parametrize("name", list(VALID))
@FAST
@given(data=st.binary(max_size=4096))
def test_random_bytes(name, data):
    got, after = feed(name, data)
    assert got == "rejected" or _sane(got)  # rejected, or frames with finite values only
    assert len(after) == 1  # the decoder is not poisoned: the next good packet decodes


@pytest.mark.parametrize("name", list(VALID))
def test_truncation_at_every_offset(name):
    valid = VALID[name]
    rejected = 0
    for cut in range(len(valid)):
        got, after = feed(name, valid[:cut])
        assert got == "rejected" or got == [], (cut, got)  # no truncated packet makes a frame
        assert len(after) == 1, cut
        rejected += got == "rejected"
    assert rejected >= len(valid) - 3  # all but the empty packet and whole-message boundaries


@pytest.mark.parametrize("name", list(VALID))
@FAST
@given(data=st.data())
def test_bit_flips(name, data):
    raw = bytearray(VALID[name])
    for _ in range(data.draw(st.integers(1, 8))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] ^= 1 << data.draw(st.integers(0, 7))
    got, after = feed(name, bytes(raw))
    assert got == "rejected" or _sane(got)
    assert len(after) == 1


@FAST
@given(size=st.integers(0, 2**32 - 1), block=st.integers(0, 2**32 - 1), n=st.integers(0, 2**32 - 1))
def test_lying_size_fields(size, block, n):
    body = (
        struct.pack("<H", 1) + fs.HEADER.pack(103, 1, block) + struct.pack("<I", n) + b"\x00" * 16
    )
    msg = fs.HEADER.pack(33433, 1, size) + body
    try:
        fs.decode_message(msg)
    except DecodeError:
        pass
    s = fs.MessageStream()
    try:
        s.feed(msg)
    except DecodeError:
        pass
    assert s.buffered <= len(msg)  # a lie never makes the buffer grow beyond what was sent


@FAST
@given(chunks=st.lists(st.binary(max_size=512), max_size=20), split=st.integers(1, 64))
def test_stream_reassembler_with_junk(chunks, split):
    dec = FaceShiftStreamDecoder()
    good = VALID["faceshift"]
    stream = b"".join(chunks) + good
    try:
        for i in range(0, len(stream), split):
            dec.frames(stream[i : i + split])
    except DecodeError:
        return  # out of step: the receiver drops the connection
    assert dec.stream.buffered <= fs.MAX_MESSAGE + fs.HEADER.size


def test_valid_examples_decode():
    for name, data in VALID.items():
        assert decoders()[name].frames(data), name
