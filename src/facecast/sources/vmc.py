"""VMC protocol: OSC over UDP from VSeeFace, VirtualMotionCapture, Waidayo, … (capture-protocols
§7), parsed by facecast's bounded OSC parser (:mod:`facecast.sources.osc`); python-osc encodes.

``/VMC/Ext/Blend/Val (s name)(f value)`` messages accumulate until ``/VMC/Ext/Blend/Apply``, which
emits one ``arkit52`` frame. Blend names match ARKit names case-insensitively (PerfectSync
senders: ``EyeBlinkLeft``); the VRM presets ``Blink_L``, ``Blink_R``, ``Blink`` and ``A`` map to the
eye blinks and ``jawOpen`` (judged), other names are counted in ``unknown_names``. The head comes
from ``/VMC/Ext/Bone/Pos "Head"`` and the eyes from ``LeftEye``/``RightEye``; Unity's left-handed
frame is mirrored in z to facecast's tracker frame (inferred: the spec does not state the frame).
``/VMC/Ext/T`` gives the source time. Unknown addresses are ignored; messages with too few or
mistyped arguments are dropped and counted. At most :data:`MAX_UNKNOWN_NAMES` distinct unknown
names are kept (the rest are only counted), so a sender inventing names cannot grow memory.
"""

from __future__ import annotations

import math

import numpy as np
from pythonosc.osc_message_builder import OscMessageBuilder

from facecast.channels import get_schema
from facecast.errors import DecodeError
from facecast.sources import osc
from facecast.sources.frame import IDENTITY, Frame

__all__ = ["VMCDecoder", "encode_apply", "encode_blend", "encode_bone", "encode_time"]

BLEND_VAL = "/VMC/Ext/Blend/Val"
BLEND_APPLY = "/VMC/Ext/Blend/Apply"
BONE_POS = "/VMC/Ext/Bone/Pos"
TIME = "/VMC/Ext/T"
MAX_UNKNOWN_NAMES = 256
_VRM = {
    "blink_l": ("eyeBlinkLeft",),
    "blink_r": ("eyeBlinkRight",),
    "blink": ("eyeBlinkLeft", "eyeBlinkRight"),
    "a": ("jawOpen",),
}


def _message(address: str, *args: object) -> bytes:
    b = OscMessageBuilder(address=address)
    for a in args:
        b.add_arg(a)
    return b.build().dgram


def encode_blend(name: str, value: float) -> bytes:
    """``/VMC/Ext/Blend/Val name value``."""
    return _message(BLEND_VAL, name, float(value))


def encode_apply() -> bytes:
    """``/VMC/Ext/Blend/Apply``."""
    return _message(BLEND_APPLY)


def encode_time(seconds: float) -> bytes:
    """``/VMC/Ext/T seconds``."""
    return _message(TIME, float(seconds))


def encode_bone(name: str, position, rotation_xyzw) -> bytes:
    """``/VMC/Ext/Bone/Pos name px py pz qx qy qz qw`` (Unity frame)."""
    return _message(BONE_POS, name, *(float(v) for v in (*position, *rotation_xyzw)))


def _unity_to_tracker(x: float, y: float, z: float, w: float) -> tuple[float, float, float, float]:
    return (w, -x, -y, z)  # mirror z: left-handed Unity → right-handed tracker frame


def _eye_angles(q: tuple[float, float, float, float]) -> tuple[float, float]:
    """Pitch (about x) and yaw (about y), degrees, of a w x y z quaternion."""
    w, x, y, z = q
    pitch = math.degrees(math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    yaw = math.degrees(math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))))
    return pitch, yaw


class VMCDecoder:
    """OSC datagrams → frames; keeps blend values, head and eyes between datagrams."""

    def __init__(self) -> None:
        schema = get_schema("arkit52")
        self._index = {n.lower(): i for i, n in enumerate(schema.channels)}
        self._weights = np.zeros(len(schema), dtype=np.float32)
        self._head = IDENTITY
        self._translation = (0.0, 0.0, 0.0)
        self._eyes = [0.0, 0.0, 0.0, 0.0]
        self._time: float | None = None
        self.unknown_names: set[str] = set()
        self.unknown_count = 0
        self.bad_messages = 0

    def _blend(self, params: list) -> None:
        if len(params) < 2 or not isinstance(params[0], str) or not isinstance(params[1], float):
            self.bad_messages += 1
            return
        value = params[1]
        if not math.isfinite(value):
            raise DecodeError(f"non-finite blend value for {params[0]!r}")
        key = params[0].lower()
        if key in self._index:
            self._weights[self._index[key]] = value
        elif key in _VRM:
            for name in _VRM[key]:
                self._weights[self._index[name.lower()]] = value
        else:
            self.unknown_count += 1
            if len(self.unknown_names) < MAX_UNKNOWN_NAMES:
                self.unknown_names.add(params[0][:64])

    def _bone(self, params: list) -> None:
        if (
            len(params) < 8
            or not isinstance(params[0], str)
            or not all(isinstance(v, float) for v in params[1:8])
        ):
            self.bad_messages += 1
            return
        if not all(math.isfinite(v) for v in params[1:8]):
            raise DecodeError(f"non-finite pose for bone {params[0]!r}")
        px, py, pz, qx, qy, qz, qw = params[1:8]
        if params[0] == "Head":
            self._head = _unity_to_tracker(qx, qy, qz, qw)
            self._translation = (px, py, -pz)
        elif params[0] in ("LeftEye", "RightEye"):
            pitch, yaw = _eye_angles(_unity_to_tracker(qx, qy, qz, qw))
            at = 0 if params[0] == "LeftEye" else 2
            self._eyes[at : at + 2] = [pitch, yaw]

    def frames(self, data: bytes) -> list[Frame]:
        """Frames completed by one datagram (one per ``Blend/Apply``)."""
        out = []
        for address, params in osc.parse(data):
            if address == BLEND_VAL:
                self._blend(params)
            elif address == BONE_POS:
                self._bone(params)
            elif address == TIME:
                if params and isinstance(params[0], float) and math.isfinite(params[0]):
                    self._time = params[0]
                else:
                    self.bad_messages += 1
            elif address == BLEND_APPLY:
                out.append(
                    Frame(
                        schema="arkit52",
                        weights=self._weights.copy(),
                        source_time=self._time,
                        head_rotation=self._head,
                        head_translation=self._translation,
                        eyes=tuple(self._eyes),
                    )
                )
        return out
