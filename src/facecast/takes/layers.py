"""A take's offset layers as stored in the take file (``curves.meta["layers"]``), typed.

A layer holds offsets keyed per rig channel (``[[frame, value], ...]``, frames increasing) and
the mute and solo flags; :mod:`facecast.anim.edit` edits them. A take file whose layers break
these rules is refused on load with one line naming the field (``curves.meta.layers[0].keys``).
"""

from __future__ import annotations

import itertools
from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field

from facecast.models import Finite, Flag, FrozenModel, Name, Text

__all__ = ["Layer", "LayersMeta"]

Key = tuple[Finite, Finite]


def _increasing(keys: tuple[Key, ...]) -> tuple[Key, ...]:
    frames = [k[0] for k in keys]
    if any(b <= a for a, b in itertools.pairwise(frames)):
        raise ValueError("key frames must increase")
    return keys


class Layer(FrozenModel):
    """One offset layer."""

    name: Name
    mute: Flag = False
    solo: Flag = False
    keys: dict[Text, Annotated[tuple[Key, ...], AfterValidator(_increasing)]] = Field(
        default_factory=dict
    )


class LayersMeta(FrozenModel):
    """The curves' metadata: the layers are typed, everything else (rig, mapping, how the curves
    were made) is kept as it is."""

    model_config = ConfigDict(frozen=True, extra="allow")

    layers: tuple[Layer, ...] = ()
