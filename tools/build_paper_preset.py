"""Build the ``paper`` mapping preset from the calibration figures (``tests/data``, copied from the
shared specs).

Usage: ``python tools/build_paper_preset.py [PATH_TO_paper-mapping-faceshift-mhx.json]``.
Writes ``src/facecast/retarget/presets/paper.json``. Only the figures are taken; the steps follow
``specs/mhx-face-panel.md`` §9 (the add-on's behaviour, commit 095a5ea).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SRC = ROOT / "tests" / "data" / "paper-mapping-faceshift-mhx.json"
OUT = ROOT / "src" / "facecast" / "retarget" / "presets" / "paper.json"


def build(src: dict) -> dict:
    """The preset as a dict in the facecast mapping format."""
    entries = [
        {"source": channel, "control": control, "offset": [float(v) for v in offset]}
        for channel, row in src["mapping"].items()
        for control, offset in row.items()
    ]
    return {
        "format": "facecast.mapping",
        "version": 1,
        "id": "paper",
        "description": (
            "The paper's art-directed calibration from FaceShift Studio channels to the MHX face "
            "panel (Nunnari & Heloir 2015, §4), with the post-processing of the authors' add-on."
        ),
        "provenance": src["provenance"],
        "origin": src["source"],
        "notes": {
            "side_swap": (
                "FaceShift *_L channels drive MHX *_R controls and vice versa, consistently for "
                "every sided channel, as in the add-on (mhx-face-panel.md §9.9); kept as data."
            ),
            "rows_48": (
                "JawChew, LipsUpperUp, LipsLowerDown, LipsUpperOpen, LipsLowerOpen and Sneer are "
                "48-name rows; they fire on faceshift48 input only."
            ),
            "input_clamp": (
                "Weights are clamped to [0, 1] before the sum; FaceShift sends values in [0, 1], "
                "so this changes nothing for valid input and bounds out-of-range trackers."
            ),
        },
        "source_schema": "faceshift51",
        "rig": "mhx-panel",
        "entries": entries,
        "steps": {
            "input_clamp": {"enabled": True, "min": 0.0, "max": 1.0},
            "hold_untracked": {"enabled": True},
            "log_compression": {"enabled": True, "base": 3.5},
            "range_gain": {
                "enabled": False,
                "gain": 2.0,
                "controls": ["PBrows", "PBrow_R", "PBrow_L"],
                "note": "the paper: 'the range of movement of the PBrows, PBrow_L and PBrow_R "
                "controllers was doubled before calibrating the matrix M' (§4); here the brow "
                "controls' compressed values are doubled before the rig limits, so a full raise "
                "reaches the authors' travel (mhx-face-panel.md §2). Off by default: the "
                "add-on's offsets already stay within 0.18, and re-tracked renders read worse "
                "with it on (docs/retarget.md)",
            },
            "derived": [
                {
                    "property": "mouth_retraction",
                    "gain": -1.8,
                    "mean_of": ["PMouth_R.z", "PMouth_L.z"],
                }
            ],
            "limits": {"enabled": True},
            "extra_clamps": [
                {
                    "channel": "PLoLipMid.z",
                    "min": -0.15,
                    "enabled": False,
                    "note": "the add-on's 'quick hack to limit lip upraising' ran after the value "
                    "was written and had no effect (mhx-face-panel.md §9.8)",
                }
            ],
            "bone_linear": [{"channel": "Jaw.rot_z", "terms": {"JawLeft": 5.0, "JawRight": -5.0}}],
            "head": {"enabled": True, "bone": "head", "axis_signs": [1.0, -1.0, -1.0]},
            "gaze": {
                "enabled": True,
                "bones": ["eye_L", "eye_R"],
                "source_eye": "left",
                "pitch_sign": 1.0,
                "yaw_sign": -1.0,
            },
        },
    }


def main() -> None:
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_SRC
    OUT.write_text(json.dumps(build(json.loads(src.read_text())), indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
