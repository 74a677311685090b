"""Tracker sources: the network codecs (pure decoders and encoders), the source registry, the
receivers and the sender (``sources.transport``, the only socket code) and recording.

Frame files (``.fsb``, ``.gesichter``, take CSVs, ...) are :mod:`facecast.formats`.
"""
