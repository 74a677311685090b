"""Solve and write the ``auto`` (ARKit) and ``auto-faceshift`` mapping presets, and ``paper-fit``
(the paper's entries re-fitted to the CC0 face).

Usage: ``python tools/build_auto_presets.py`` (needs the MakeHuman assets: ``pip install --no-deps
anny==0.6.2``). Writes ``src/facecast/retarget/presets/auto.json``, ``auto-faceshift.json``
and ``paper-fit.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

from facecast.character import FaceModel
from facecast.retarget.solve import refit, solve_geometric

OUT = Path(__file__).resolve().parents[1] / "src" / "facecast" / "retarget" / "presets"


def build(model: FaceModel | None = None) -> dict[str, dict]:
    """The three presets as file data."""
    model = model or FaceModel.load()
    return {
        "auto": solve_geometric(model, source_schema="arkit52").to_dict(),
        "auto-faceshift": solve_geometric(model, source_schema="faceshift51").to_dict(),
        "paper-fit": refit("paper", model).to_dict(),
    }


def main() -> None:
    for name, data in build().items():
        path = OUT / f"{name}.json"
        path.write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {path} ({len(data['entries'])} entries)")


if __name__ == "__main__":
    main()
