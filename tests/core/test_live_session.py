"""The live session a front end polls: preview of the newest frame, every frame recorded, neutral
calibration — over real loopback UDP with Live Link Face datagrams."""

import socket
import time

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.errors import FacecastError
from facecast.live import LiveSession
from facecast.sources.livelinkface import encode_packet
from facecast.takes import load_take

JAW = get_schema("livelinkface61").channels.index("JawOpen")


def _send(port: int, values: list[np.ndarray], start: int = 0) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for i, v in enumerate(values):
            s.sendto(encode_packet(v, frame_number=start + i), ("127.0.0.1", port))
            if i % 50 == 49:
                time.sleep(0.005)  # let the receiver keep up with a burst


def _wait(session: LiveSession, n: int) -> list:
    poses, deadline = [], time.time() + 5
    while sum(p.received for p in poses) < n and time.time() < deadline:
        poses.append(session.poll())
        time.sleep(0.005)
    return poses


def _frame(jaw: float) -> np.ndarray:
    v = np.zeros(61, np.float32)
    v[JAW] = jaw
    return v


def test_poll_previews_the_newest_frame_and_records_every_frame(tmp_path):
    session = LiveSession("livelinkface", port=0, mapping="auto").start()
    try:
        _send(session.receiver.port, [_frame(0.1)] * 3)
        poses = _wait(session, 3)
        shown = [p for p in poses if p.values is not None]
        assert shown and shown[-1].values.shape == (len(session.channels),)
        jaw_col = session.channels.index("PJaw.z")
        assert shown[-1].values[jaw_col] > 0  # the jaw opens on the face board
        assert session.poll().values is None  # nothing new: no pose, no blocking

        take_path = tmp_path / "live.fctake"
        session.start_recording(take_path, {"performer": "test"})
        assert session.recording
        _send(session.receiver.port, [_frame(j) for j in np.linspace(0, 1, 300)], start=10)
        _wait(session, 300)
        take = session.stop_recording()
        assert not session.recording
    finally:
        session.stop()
    assert len(take.frames) == 300 and take.meta["performer"] == "test"
    assert np.allclose(take.frames.weights[:, JAW], np.linspace(0, 1, 300), atol=1e-6)
    assert len(load_take(take_path).frames) == 300  # saved, and the journal is gone
    assert not (tmp_path / "live.fctake.journal").exists()


def test_neutral_calibration_subtracts_the_performers_rest_face(tmp_path):
    session = LiveSession("livelinkface", port=0, mapping="auto").start()
    try:
        with pytest.raises(FacecastError, match="no frame"):
            session.capture_neutral()
        _send(session.receiver.port, [_frame(0.3)])
        _wait(session, 1)
        raw = session.retarget(session._last[1])
        session.capture_neutral()
        _send(session.receiver.port, [_frame(0.3)])
        calibrated = [p for p in _wait(session, 1) if p.values is not None][-1].values
        jaw_col = session.channels.index("PJaw.z")
        assert raw[jaw_col] > 0 and calibrated[jaw_col] == pytest.approx(0.0, abs=1e-6)
        session.start_recording(tmp_path / "c.fctake")
        _send(session.receiver.port, [_frame(0.5)] * 4)
        _wait(session, 4)
        take = session.stop_recording()
    finally:
        session.stop()
    assert take.frames.weights[0, JAW] == pytest.approx(0.5)  # recorded raw
    assert take.meta["neutral"]["weights"][JAW] == pytest.approx(0.3)


def test_recording_errors_are_clear(tmp_path):
    session = LiveSession("livelinkface", port=0).start()
    try:
        with pytest.raises(FacecastError, match="not recording"):
            session.stop_recording()
        with pytest.raises(FacecastError, match="output folder"):
            session.start_recording(tmp_path / "missing" / "t.fctake")
        session.start_recording(tmp_path / "t.fctake")
        with pytest.raises(FacecastError, match="already recording"):
            session.start_recording(tmp_path / "u.fctake")
        with pytest.raises(FacecastError, match="no frames received"):
            session.stop_recording()
    finally:
        session.stop()
    assert not (tmp_path / "t.fctake").exists()


def test_stop_saves_a_recording_in_progress(tmp_path):
    session = LiveSession("livelinkface", port=0).start()
    session.start_recording(tmp_path / "t.fctake")
    _send(session.receiver.port, [_frame(0.2)] * 5)
    _wait(session, 5)
    session.stop()
    assert not session.recording and len(load_take(tmp_path / "t.fctake").frames) == 5
    empty = LiveSession("livelinkface", port=0).start()
    empty.start_recording(tmp_path / "u.fctake")
    empty.stop()  # nothing arrived: no take, no error, no journal left
    assert not empty.recording and not list(tmp_path.glob("u.fctake*"))
