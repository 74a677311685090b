"""VMC over OSC (python-osc as the real sender) and OpenSeeFace records."""

import time

import numpy as np
import pytest
from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder
from pythonosc.udp_client import SimpleUDPClient

from facecast.channels import get_schema
from facecast.errors import DecodeError
from facecast.sources import openseeface as osf
from facecast.sources import vmc
from facecast.sources.transport import Receiver

ARKIT = get_schema("arkit52").index


def test_vmc_spec_vectors():
    assert vmc.encode_blend("EyeBlinkLeft", 0.5) == bytes.fromhex(
        "2f564d432f4578742f426c656e642f56616c00002c736600457965426c696e6b4c656674000000003f000000"
    )
    assert vmc.encode_apply() == bytes.fromhex(
        "2f564d432f4578742f426c656e642f4170706c79000000002c000000"
    )
    assert len(vmc.encode_bone("Head", (0, 0.1, 0), (0, 0, 0, 1))) == 68


def test_vmc_accumulates_until_apply_and_reads_the_head():
    d = vmc.VMCDecoder()
    assert d.frames(vmc.encode_blend("JawOpen", 0.4)) == []
    assert d.frames(vmc.encode_blend("blink_l", 1.0)) == []  # VRM preset
    assert d.frames(vmc.encode_blend("Joy", 1.0)) == []
    d.frames(vmc.encode_time(12.5))
    d.frames(vmc.encode_bone("Head", (0.0, 1.5, 0.2), (0.0, 0.38268343, 0.0, 0.92387953)))
    (f,) = d.frames(vmc.encode_apply())
    assert f.schema == "arkit52" and f.source_time == 12.5
    assert f.weights[ARKIT["jawOpen"]] == pytest.approx(0.4)
    assert f.weights[ARKIT["eyeBlinkLeft"]] == 1.0
    assert d.unknown_names == {"Joy"}
    assert f.head_rotation == pytest.approx((0.92387953, 0.0, -0.38268343, 0.0))  # z mirrored
    assert f.head_translation == pytest.approx((0.0, 1.5, -0.2))


def test_vmc_bad_and_unknown_messages():
    d = vmc.VMCDecoder()
    wrong = OscMessageBuilder(address=vmc.BLEND_VAL)
    wrong.add_arg("JawOpen")
    wrong.add_arg(3)  # int instead of float: dropped
    d.frames(wrong.build().dgram)
    d.frames(OscMessageBuilder(address="/VMC/Ext/Cam").build().dgram)  # unknown: ignored
    assert d.bad_messages == 1
    (f,) = d.frames(vmc.encode_apply())
    assert f.weights[ARKIT["jawOpen"]] == 0.0
    with pytest.raises(DecodeError, match="OSC address"):
        d.frames(b"garbage!")
    with pytest.raises(DecodeError, match="non-finite"):
        d.frames(vmc.encode_blend("JawOpen", float("inf")))


def test_python_osc_client_over_loopback():
    with Receiver("vmc", port=0) as rx:
        client = SimpleUDPClient("127.0.0.1", rx.port)
        for i in range(20):
            b = OscBundleBuilder(IMMEDIATELY)
            for name, value in (("MouthSmileLeft", i / 20), ("EyeBlinkRight", 0.5)):
                m = OscMessageBuilder(address=vmc.BLEND_VAL)
                m.add_arg(name)
                m.add_arg(float(value))
                b.add_content(m.build())
            b.add_content(OscMessageBuilder(address=vmc.BLEND_APPLY).build())
            client.send(b.build())
        client.send_message(vmc.BLEND_VAL, ["JawOpen", 0.9])  # plain messages too
        client.send_message(vmc.BLEND_APPLY, [])
        deadline = time.time() + 2
        while rx.stats.frames < 21 and time.time() < deadline:
            time.sleep(0.01)
        items = rx.drain()
    assert len(items) == 21 and rx.stats.decode_errors == 0
    smile = [f.weights[ARKIT["mouthSmileLeft"]] for _, f in items[:20]]
    np.testing.assert_allclose(smile, np.arange(20) / 20, atol=1e-6)
    assert items[-1][1].weights[ARKIT["jawOpen"]] == pytest.approx(0.9)


def test_openseeface_round_trip_and_faces():
    feats = np.linspace(-1, 1, 14).astype(np.float32)
    a = osf.encode_record(100.25, 7, (0.9, 0.3), True, (0.1, 0.2, 0.3, 0.927), (1, 2, 3), feats)
    b = osf.encode_record(100.25, 8)
    assert [f.info["face_id"] for f in osf.OpenSeeFaceDecoder().frames(a + b)] == [7, 8]
    d = osf.OpenSeeFaceDecoder(face_id=7)
    frames = d.frames(a + b)
    assert len(frames) == 1 and d.other_faces == 1
    f = frames[0]
    assert f.schema == "openseeface16" and f.source_time == 100.25
    assert f.weights[0] == pytest.approx(0.7) and f.weights[1] == pytest.approx(0.1)  # 1 − openness
    np.testing.assert_allclose(f.weights[2:], feats)
    assert f.head_rotation == pytest.approx((0.927, 0.1, 0.2, 0.3)) and f.head_translation == (
        1,
        2,
        3,
    )
    (lost,) = d.frames(osf.encode_record(101.0, 7, success=False))
    assert not lost.tracked


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "not a whole number"),
        (b"\x00" * 1784, "not a whole number"),
        (b"\x00" * 1785 * 41, "41 faces"),
    ],
)
def test_openseeface_bad_datagrams(data, reason):
    with pytest.raises(DecodeError, match=reason):
        osf.decode_datagram(data)


def test_openseeface_nan_is_rejected():
    rec = bytearray(osf.encode_record(1.0))
    rec[0:8] = np.array([np.nan]).tobytes()
    with pytest.raises(DecodeError, match="non-finite time"):
        osf.decode_datagram(bytes(rec))
