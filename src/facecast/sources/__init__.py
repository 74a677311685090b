"""Tracker sources: pure decoders and file readers that produce FrameBatch objects.

File readers are registered by what they recognise in a file's header row, so the CLI can take
any supported file without a format flag (CONVENTIONS rule 3).
"""

from facecast.sources.files import read_frames

__all__ = ["read_frames"]
