"""The registry of capture sources: protocol name → transport, default port and decoder.

CLI choices and (later) Blender enum items are generated from :data:`SOURCES` (CONVENTIONS rule 3).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from facecast.errors import DecodeError, StreamOutOfStep
from facecast.sources import faceshift
from facecast.sources.frame import Frame
from facecast.sources.livelinkface import LiveLinkFaceDecoder
from facecast.sources.openseeface import OpenSeeFaceDecoder
from facecast.sources.vmc import VMCDecoder

__all__ = ["SOURCES", "FaceShiftDatagramDecoder", "FaceShiftStreamDecoder", "SourceSpec"]


class FaceShiftDatagramDecoder:
    """FaceShift over UDP: each datagram is one or more whole messages."""

    def __init__(self) -> None:
        self.messages = faceshift.FaceShiftDecoder()

    def frames(self, data: bytes) -> list[Frame]:
        out = []
        for msg in faceshift.decode_datagram(data):
            out += self.messages.frames(msg)
        return out


class FaceShiftStreamDecoder:
    """FaceShift over TCP: a reassembling stream per connection.

    ``frames(chunk)`` returns the frames completed by the chunk; messages that fail to decode are
    counted in ``errors`` (and the last reason kept in ``last_error``) without losing the stream.
    A desynchronised stream raises :class:`StreamOutOfStep` carrying, in ``frames``, every frame
    of the whole messages before the bad header: keep them, then drop the connection.
    """

    def __init__(self) -> None:
        self.messages = faceshift.FaceShiftDecoder()
        self.stream = faceshift.MessageStream()
        self.errors = 0
        self.last_error = ""

    def reset_stream(self) -> None:
        """Start a new connection (names seen so far are kept)."""
        self.stream = faceshift.MessageStream()

    def frames(self, data: bytes) -> list[Frame]:
        try:
            items = self.stream.feed(data)
        except StreamOutOfStep as e:
            e.frames = self._decode(e.messages)
            raise
        return self._decode(items)

    def _decode(self, items: list) -> list[Frame]:
        out = []
        for item in items:
            if isinstance(item, DecodeError):
                self.errors += 1
                self.last_error = str(item)
                continue
            try:
                out += self.messages.frames(item)
            except DecodeError as e:
                self.errors += 1
                self.last_error = str(e)
        return out


@dataclass(frozen=True)
class SourceSpec:
    """One capture source.

    ``transport`` is ``udp`` (datagrams to our port), ``tcp-client`` (we connect to the tracker,
    FaceShift Studio being the server) or ``tcp-server`` (a sender connects to us).
    """

    name: str
    transport: str
    default_port: int
    decoder: Callable[[], object]
    description: str
    hello: bytes = b""  # sent on connecting (TCP client): FaceShift's names request
    follow: str = ""  # what tells several senders on one port apart: "subject", "face_id", "sender"
    label: str = ""  # a short name for menus (the extension's source list)

    def stream_key(self, frame: Frame) -> str | None:
        """The stream a decoded frame belongs to (None: one stream only, or keyed by sender)."""
        if self.follow in ("subject", "face_id") and frame.info is not None:
            return str(frame.info.get(self.follow))
        return None


SOURCES: dict[str, SourceSpec] = {
    s.name: s
    for s in (
        SourceSpec(
            "faceshift",
            "tcp-client",
            33433,
            FaceShiftStreamDecoder,
            "FaceShift Studio, TCP (Studio is the server); asks for the blendshape names",
            faceshift.encode_command("send_blendshape_names"),
            label="FaceShift (TCP)",
        ),
        SourceSpec(
            "faceshift-tcp-server",
            "tcp-server",
            33433,
            FaceShiftStreamDecoder,
            "FaceShift stream from a sender that connects to facecast",
            label="FaceShift (TCP in)",
        ),
        SourceSpec(
            "faceshift-udp",
            "udp",
            33433,
            FaceShiftDatagramDecoder,
            "FaceShift over UDP",
            label="FaceShift (UDP)",
        ),
        SourceSpec(
            "livelinkface",
            "udp",
            11111,
            LiveLinkFaceDecoder,
            "Epic Live Link Face (ARKit), UDP v6",
            follow="subject",
            label="Live Link Face",
        ),
        SourceSpec(
            "vmc",
            "udp",
            39539,
            VMCDecoder,
            "VMC protocol (OSC over UDP), as Marionette",
            follow="sender",
            label="VMC",
        ),
        SourceSpec(
            "openseeface",
            "udp",
            11573,
            OpenSeeFaceDecoder,
            "OpenSeeFace facetracker.py",
            follow="face_id",
            label="OpenSeeFace",
        ),
    )
}

#: sources that are not network streams: name → what it is (the CLI's record/listen take them)
VIDEO_SOURCES = {"mediapipe": "MediaPipe Face Landmarker on a video file or a webcam"}
