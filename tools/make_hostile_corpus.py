"""Write the hostile-packet corpus under tests/data/hostile/ (issue 13's cases, one file each).

Each ``NAME.bin`` is one datagram (or, for ``tcp``, one TCP write) that once hung, crashed or
silently emptied a receiver; ``corpus.json`` says which source it is sent to and how the receiver
must count it. The files are facecast's own: made by this script from the protocol specs
(specs/capture-protocols.md), no third-party data. Run ``python tools/make_hostile_corpus.py``
after changing a case; the tests read the files, not this script.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from facecast.sources import faceshift as fs
from facecast.sources import openseeface as osf
from facecast.sources import vmc
from facecast.sources.livelinkface import encode_packet

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "hostile"


def _bundle(*elements: bytes) -> bytes:
    return b"#bundle\x00" + b"\x00" * 8 + b"".join(struct.pack(">i", len(e)) + e for e in elements)


def cases() -> dict[str, tuple[str, str, bytes, str]]:
    """name → (source, counter that must grow, bytes, what it once did)."""
    llf = np.zeros(61, np.float32)
    nested = vmc.encode_apply()
    for _ in range(40):
        nested = _bundle(nested)
    fs_names = fs.encode_names(["EyeBlink_L", "JawOpen"])
    fs_frames = b"".join(
        fs.encode_tracking_state(
            i * 16.0, True, (0, 0, 0, 1), (0, 0, 0), [0.1, i / 100], (0, 0, 0, 0)
        )
        for i in range(100)
    )
    return {
        "vmc_bundle_negative_size": (
            "vmc",
            "decode_errors",
            b"#bundle\x00" + b"\x00" * 8 + struct.pack(">i", -8) + b"\x00" * 8,
            "python-osc looped for good at 77 % CPU; 300 of 400 valid frames lost",
        ),
        "vmc_bundle_size_overrun": (
            "vmc",
            "decode_errors",
            b"#bundle\x00" + b"\x00" * 8 + struct.pack(">i", 4096) + vmc.encode_apply(),
            "an element size beyond the datagram",
        ),
        "vmc_bundle_nested_40": ("vmc", "decode_errors", nested, "bundles nested 40 deep"),
        "vmc_bundle_size_not_multiple_of_4": (
            "vmc",
            "decode_errors",
            b"#bundle\x00" + b"\x00" * 8 + struct.pack(">i", 5) + b"/a\x00\x00,",
            "an element size that breaks OSC's 4-byte alignment",
        ),
        "vmc_markup_name_inf": (
            "vmc",
            "decode_errors",
            vmc.encode_blend("[/x]", float("inf")),
            "Rich markup in the reason of a rejected packet crashed `listen`",
        ),
        "faceshift_udp_timestamp_1e308": (
            "faceshift-udp",
            "time_fallbacks",
            fs.encode_tracking_state(
                1e308, True, (0, 0, 0, 1), (0, 0, 0), [0.0] * 51, (0, 0, 0, 0)
            ),
            "OverflowError in the jitter statistic: record and listen crashed, no take",
        ),
        "livelinkface_rate_0_0": (
            "livelinkface",
            "time_fallbacks",
            encode_packet(llf, 100, 0.0, (0, 0)),
            "wall-clock fallback: a 1.8e9 s take, bake died with MemoryError (402 GiB)",
        ),
        "livelinkface_frame_2_31": (
            "livelinkface",
            "time_fallbacks",
            encode_packet(llf, 2**31 - 1, 0.0, (60, 1)),
            "a frame number of 2^31-1 made an 8 GiB bake",
        ),
        "livelinkface_markup_subject": (
            "livelinkface",
            "ignored",
            encode_packet(llf, 5, 0.0, (60, 1), subject="[/x]"),
            "another subject on the port, its name Rich markup",
        ),
        "openseeface_stray_face": (
            "openseeface",
            "ignored",
            osf.encode_record(1.0, face_id=9),
            "a stray face id: the receiver followed it and kept 1 of 201 frames, 0 drops",
        ),
        "faceshift_tcp_100_frames_then_huge_header": (
            "faceshift-tcp-server",
            "decode_errors",
            fs_names + fs_frames + fs.HEADER.pack(fs.TRACKING_STATE, 1, 0x7FFFFFFF),
            "one write of 100 valid frames and a 0x7FFFFFFF header: `no frames received`",
        ),
    }


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    manifest = {}
    for name, (source, counter, data, history) in cases().items():
        (OUT / f"{name}.bin").write_bytes(data)
        manifest[name] = {
            "source": source,
            "counted_in": counter,
            "bytes": len(data),
            "was": history,
        }
    (OUT / "corpus.json").write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"{len(manifest)} cases -> {OUT}")


if __name__ == "__main__":
    main()
