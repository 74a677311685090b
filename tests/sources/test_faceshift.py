"""FaceShift fsbinarystream: the spec's byte-exact vectors, round trips, reassembly, hostility."""

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.errors import DecodeError, InputFileError
from facecast.formats import read_frames
from facecast.sources import faceshift as fs

NAMES = bytes.fromhex(
    "61 83 01 00 1a 00 00 00 02 00 0a 00 45 79 65 42 6c 69 6e 6b 5f 4c 0a 00 45 79 65 42 6c 69"
    " 6e 6b 5f 52"
)
STATE = bytes.fromhex(
    "99 82 01 00 79 00 00 00 05 00"
    " 65 00 01 00 09 00 00 00 00 00 00 00 00 4a 93 40 01"
    " 66 00 01 00 1c 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 80 3f 00 00 80 3f 00 00"
    " 00 40 00 00 96 c3"
    " 67 00 01 00 0c 00 00 00 02 00 00 00 00 00 80 3e 00 00 00 3f"
    " 68 00 01 00 10 00 00 00 00 00 c0 bf 00 00 00 40 00 00 80 bf 00 00 20 40"
    " 69 00 01 00 0e 00 00 00 01 00 00 00 80 3f 00 00 00 40 00 00 40 40"
)


def state(coeffs, ts=1000.0, ok=True, blocks=(101, 102, 103, 104, 105)):
    return fs.encode_tracking_state(
        ts, ok, (0, 0, 0, 1), (0, 0, 0), coeffs, (1, 2, 3, 4), blocks=blocks
    )


def test_spec_test_vectors_are_byte_exact():
    assert fs.encode_command("calibrate_neutral") == bytes.fromhex("00ae010000000000")
    assert fs.encode_command("send_blendshape_names") == bytes.fromhex("c8ae010000000000")
    assert fs.encode_names(["EyeBlink_L", "EyeBlink_R"]) == NAMES
    got = fs.encode_tracking_state(
        1234.5, True, (0, 0, 0, 1), (1, 2, -300), [0.25, 0.5], (-1.5, 2.0, -1.0, 2.5), [[1, 2, 3]]
    )
    assert len(got) == 129 and got == STATE
    m = fs.decode_message(STATE)
    assert m.timestamp == 1234.5 and m.success and m.rotation == (0, 0, 0, 1)
    assert m.translation == (1, 2, -300) and m.coefficients.tolist() == [0.25, 0.5]
    assert m.eyes == (-1.5, 2.0, -1.0, 2.5) and m.markers.tolist() == [[1, 2, 3]]
    assert fs.decode_message(NAMES) == fs.Names("blendshape", ("EyeBlink_L", "EyeBlink_R"))


def test_every_message_round_trips():
    for name in fs.COMMANDS.values():
        assert fs.decode_message(fs.encode_command(name)) == fs.Command(name)
    markers = fs.encode_names(["nose", "chin"], kind="marker")
    assert fs.decode_message(markers) == fs.Names("marker", ("nose", "chin"))
    rng = np.random.default_rng(0)
    rig = fs.Rig(
        quads=rng.integers(0, 9, (3, 4)).astype(np.int32),
        triangles=rng.integers(0, 9, (2, 3)).astype(np.int32),
        vertices=rng.random((9, 3)).astype(np.float32),
        names=("a", "b"),
        meshes=(rng.random((9, 3)).astype(np.float32), rng.random((9, 3)).astype(np.float32)),
    )
    back = fs.decode_message(fs.encode_rig(rig))
    np.testing.assert_array_equal(back.quads, rig.quads)
    np.testing.assert_array_equal(back.meshes[1], rig.meshes[1])
    assert back.names == ("a", "b")
    coeffs = rng.random(51).astype(np.float32)
    m = fs.decode_message(state(coeffs, ts=77.25, ok=False))
    np.testing.assert_array_equal(m.coefficients, coeffs)
    assert m.timestamp == 77.25 and m.success is False


def test_reassembly_survives_any_split():
    stream = NAMES + STATE + state(np.zeros(2)) + fs.encode_command("stop_tracking")
    whole = fs.MessageStream().feed(stream)
    assert len(whole) == 4
    one = fs.MessageStream()
    pieces = [m for b in stream for m in one.feed(bytes([b]))]
    assert [type(m) for m in pieces] == [type(m) for m in whole]
    rng = np.random.default_rng(1)
    for _ in range(20):
        cuts = sorted(rng.integers(0, len(stream), 5))
        s = fs.MessageStream()
        got = []
        for a, b in zip([0, *cuts], [*cuts, len(stream)], strict=True):
            got += s.feed(stream[a:b])
        assert len(got) == 4 and s.buffered == 0


def test_unknown_ids_and_blocks_are_skipped_by_size():
    unknown_top = fs.HEADER.pack(55355, 1, 4) + b"\x01\x00\x00\x00"
    items = fs.MessageStream().feed(unknown_top + STATE)
    assert items[0] == fs.Unknown(55355, 4) and isinstance(items[1], fs.TrackingState)
    # a sub-block 110 (Unity plugin "presence") inside a tracking state
    extra = fs.HEADER.pack(110, 1, 2) + b"\x01\x00"
    body = STATE[8:]
    n_blocks = int.from_bytes(body[:2], "little") + 1
    patched = n_blocks.to_bytes(2, "little") + body[2:] + extra
    msg = fs.HEADER.pack(33433, 1, len(patched)) + patched
    m = fs.decode_message(msg)
    assert m.skipped_blocks == (110,) and m.coefficients.tolist() == [0.25, 0.5]


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (STATE[:-1], "says 121 payload bytes, has 120"),
        (STATE[:8] + STATE[8:10] + fs.HEADER.pack(101, 1, 8) + STATE[18:], "info block of 8 bytes"),
        (fs.HEADER.pack(33433, 1, 2) + b"\x05\x00", "truncated block header"),
        (fs.HEADER.pack(33633, 1, 4) + b"\x01\x00\x00\x08", "over the 1024-byte cap"),
        (fs.HEADER.pack(44544, 1, 1) + b"\x00", "command calibrate_neutral with a 1-byte payload"),
        (b"\x99\x82", "shorter than a message header"),
    ],
)
def test_bad_messages_raise_decode_error(data, reason):
    with pytest.raises(DecodeError, match=reason):
        fs.decode_message(data)


def test_nan_coefficient_is_rejected():
    with pytest.raises(DecodeError, match="non-finite"):
        fs.decode_message(state([0.1, float("nan")]))


def test_size_cap_desynchronises_the_stream():
    s = fs.MessageStream()
    with pytest.raises(DecodeError, match="over the cap"):
        s.feed(fs.HEADER.pack(33433, 1, 0x7FFFFFFF))
    assert s.buffered == 0
    assert isinstance(s.feed(STATE)[0], fs.TrackingState)  # a fresh start works


def test_stream_keeps_going_after_a_bad_message():
    bad = fs.HEADER.pack(33433, 1, 3) + b"\x01\x00\x00"
    items = fs.MessageStream().feed(bad + STATE)
    assert isinstance(items[0], DecodeError) and isinstance(items[1], fs.TrackingState)


def test_names_message_maps_coefficients_by_name():
    dec = fs.FaceShiftDecoder()
    assert dec.frames(fs.decode_message(fs.encode_names(["JawOpen", "EyeBlink_L", "Custom"]))) == []
    (frame,) = dec.frames(fs.decode_message(state([0.7, 0.2, 0.9], ts=2500.0)))
    s = get_schema("faceshift51")
    assert frame.schema == "faceshift51" and frame.source_time == 2.5
    assert frame.weights[s.index["JawOpen"]] == pytest.approx(0.7)
    assert frame.weights[s.index["EyeBlink_L"]] == pytest.approx(0.2)
    assert dec.unknown_names == 1 and frame.eyes == (1, 2, 3, 4)
    assert frame.head_rotation == (1, 0, 0, 0)  # (x, y, z, w) = (0, 0, 0, 1) → w first


def test_without_names_the_count_selects_the_list():
    dec = fs.FaceShiftDecoder()
    (f51,) = dec.frames(fs.decode_message(state(np.arange(51) / 51)))
    (f48,) = dec.frames(fs.decode_message(state(np.arange(48) / 48)))
    assert (f51.schema, f48.schema) == ("faceshift51", "faceshift48")
    with pytest.raises(DecodeError, match="2 coefficients and no names"):
        dec.frames(fs.decode_message(state([0.1, 0.2])))


def test_missing_blocks_keep_the_last_values():
    dec = fs.FaceShiftDecoder()
    first = fs.encode_tracking_state(
        1.0, True, (0.6, 0, 0, 0.8), (1, 2, 3), np.zeros(51), (5, 6, 7, 8)
    )
    dec.frames(fs.decode_message(first))
    (f,) = dec.frames(fs.decode_message(state(np.zeros(51), blocks=(101, 103))))
    assert f.head_rotation == pytest.approx((0.8, 0.6, 0, 0)) and f.eyes == (5, 6, 7, 8)


def test_fsb_file(tmp_path):
    names = get_schema("faceshift51").channels
    clip = fs.encode_names(names) + b"".join(
        state(np.full(51, i / 10), ts=1000 + 40 * i) for i in range(5)
    )
    p = tmp_path / "clip.fsb"
    p.write_bytes(clip)
    b = read_frames(p)
    assert b.schema.id == "faceshift51" and len(b) == 5
    np.testing.assert_allclose(b.time, [0, 0.04, 0.08, 0.12, 0.16])
    assert b.weights[3, 0] == pytest.approx(0.3)
    p.write_bytes(clip[:-3])
    with pytest.raises(InputFileError, match="ends inside a message"):
        read_frames(p)


def test_fast_and_general_parsers_agree():
    rng = np.random.default_rng(3)
    for n, m in ((51, 0), (48, 2), (2, 1), (0, 0)):
        msg = fs.encode_tracking_state(
            float(rng.random() * 1e4), bool(rng.integers(2)),
            tuple(rng.random(4)), tuple(rng.random(3)),
            rng.random(n), tuple(rng.random(4)), rng.random((m, 3)),
        )  # fmt: skip
        fast = fs._standard_state(msg)
        slow = fs._tracking_state(msg, 8, len(msg))
        assert fast is not None
        for field in ("timestamp", "success", "rotation", "translation", "eyes"):
            assert getattr(fast, field) == pytest.approx(getattr(slow, field)), field
        np.testing.assert_array_equal(fast.coefficients, slow.coefficients)
        np.testing.assert_array_equal(fast.markers, slow.markers)
    reordered = fs.encode_tracking_state(
        1.0, True, (0, 0, 0, 1), (0, 0, 0), [0.5], (0, 0, 0, 0), blocks=(103, 101)
    )
    assert fs._standard_state(reordered) is None
    assert fs.decode_message(reordered).coefficients.tolist() == [0.5]
