"""Frames in a tracker protocol's bytes: what the demo's tracker and the test peer of every
receiver send.

:func:`encode_frames` turns a FrameBatch into the protocol's packets (converting channels through
the schema tables); :func:`facecast.sources.transport.send_frames` streams them over a socket.
"""

from __future__ import annotations

import math

import numpy as np

from facecast.channels import conversion_matrix, get_schema
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.sources import faceshift, livelinkface, openseeface, vmc
from facecast.sources.registry import SOURCES

__all__ = ["PROTOCOLS", "encode_frames"]

#: protocol → the receiving source it feeds (``facecast.sources.registry``), whose port it uses
_RECEIVER = {
    "faceshift": "faceshift",
    "faceshift-udp": "faceshift-udp",
    "livelinkface": "livelinkface",
    "vmc": "vmc",
    "openseeface": "openseeface",
}
#: protocol → (transport, default port): the port is the receiving source's own
PROTOCOLS = {
    p: ("udp" if SOURCES[r].transport == "udp" else "tcp", SOURCES[r].default_port)
    for p, r in _RECEIVER.items()
}


def _weights(batch: FrameBatch, schema: str) -> np.ndarray:
    if batch.schema.id == schema:
        return batch.weights
    return (batch.weights @ conversion_matrix(batch.schema, schema)).astype(np.float32)


def encode_frames(batch: FrameBatch, protocol: str) -> list[bytes]:
    """One packet (or message) per frame, in the protocol's byte format."""
    t = batch.time - (batch.time[0] if len(batch) else 0.0)
    if protocol in ("faceshift", "faceshift-udp"):
        w = _weights(batch, "faceshift51")
        q = batch.head_rotation
        return [
            faceshift.encode_tracking_state(
                1000.0 * t[i],
                bool(batch.tracked[i]),
                (q[i, 1], q[i, 2], q[i, 3], q[i, 0]),
                batch.head_translation[i],
                w[i],
                batch.eyes[i],
            )
            for i in range(len(batch))
        ]
    if protocol == "livelinkface":
        values = np.zeros((len(batch), 61), dtype=np.float32)
        if batch.schema.id == livelinkface.SCHEMA:
            values[:] = batch.weights
        else:
            values[:, :52] = _weights(batch, livelinkface.SCHEMA)[:, :52]
            values[:, 52:] = livelinkface.angles_from_pose(batch.head_rotation, batch.eyes)
        frames = t * 60.0
        return [
            livelinkface.encode_packet(
                values[i], math.floor(frames[i]), float(frames[i] % 1.0), (60, 1)
            )
            for i in range(len(batch))
        ]
    if protocol == "vmc":
        from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
        from pythonosc.osc_message import OscMessage

        w = _weights(batch, "arkit52")
        names = [n[0].upper() + n[1:] for n in get_schema("arkit52").channels]  # PerfectSync
        out = []
        for i in range(len(batch)):
            b = OscBundleBuilder(IMMEDIATELY)
            b.add_content(OscMessage(vmc.encode_time(float(t[i]))))
            w_, x, y, z = batch.head_rotation[i]
            px, py, pz = batch.head_translation[i]
            b.add_content(OscMessage(vmc.encode_bone("Head", (px, py, -pz), (-x, -y, z, w_))))
            for name, value in zip(names, w[i], strict=True):
                b.add_content(OscMessage(vmc.encode_blend(name, float(value))))
            b.add_content(OscMessage(vmc.encode_apply()))
            out.append(b.build().dgram)
        return out
    if protocol == "openseeface":
        w = _weights(batch, "openseeface16")
        q = batch.head_rotation
        return [
            openseeface.encode_record(
                float(batch.time[i]),
                blink=(1.0 - float(w[i, 1]), 1.0 - float(w[i, 0])),
                success=bool(batch.tracked[i]),
                quaternion=(q[i, 1], q[i, 2], q[i, 3], q[i, 0]),
                translation=tuple(batch.head_translation[i]),
                features=w[i, 2:],
            )
            for i in range(len(batch))
        ]
    raise FacecastError(f"unknown protocol {protocol!r} (protocols: {', '.join(PROTOCOLS)})")
