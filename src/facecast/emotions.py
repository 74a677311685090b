"""The six Ekman emotions and their EMFACS prototypes as ARKit weights.

The prototypes (``data/emfacs.json``) list each emotion's action units and the ARKit weights they
stand for at the apex. They are used low in the stack — the mapping error's standard poses
(``facecast.retarget.error``) and the judge's expression recognition
(``facecast.evaluation.retrack``) — and by the demo's synthetic performance
(``facecast.demo.performance``), which is why they live here and not in the demo.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

from facecast.channels import get_schema
from facecast.errors import DataFileError

__all__ = ["EMOTIONS", "prototypes"]

#: The paper's order of the six Ekman emotions.
EMOTIONS = ("happiness", "anger", "disgust", "surprise", "fear", "sadness")


@cache
def prototypes() -> dict[str, dict[str, float]]:
    """ARKit weights at the apex of each emotion, from ``data/emfacs.json``."""
    raw = json.loads(resources.files("facecast.data").joinpath("emfacs.json").read_text("utf-8"))
    arkit = get_schema("arkit52").index
    out = {}
    for name in EMOTIONS:
        weights = raw["emotions"][name]["weights"]
        unknown = set(weights) - set(arkit)
        if unknown:  # a broken package, not user input
            raise DataFileError(
                f"{name} uses unknown ARKit names {sorted(unknown)}", file="emfacs.json"
            )
        out[name] = dict(weights)
    return out
